//! What a run prints at its end: the summary table.

use anyhow::Result;
use heligear_core::layout::{SummaryRecord, SummarySchema};
use heligear_core::measures::{Measure, ShaftMeasure};
use heligear_core::study::outcome::RunKey;
use heligear_core::Study;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

/// Rows of the summary table printed at the end of a run, at most.
const SHOWN_ROWS: usize = 40;

pub(crate) fn print_summary(
    study: &Study,
    records: &BTreeMap<RunKey, SummaryRecord>,
    dir: &Path,
    wall: f64,
) -> Result<()> {
    // The first mesh's torsional RMS and mesh-order-1 amplitude, its
    // driving gear's transverse and axial RMS where the form has them, the
    // separation share.
    let schema = SummarySchema::of(study);
    let map = &*schema.map;
    let torsional = map.torsional(0);
    let mut picks = vec![
        Measure::Rms.column(map, torsional),
        Measure::Mesh1.column(map, torsional),
    ];
    let pinion = &map.meshes[0].bodies[0];
    for direction in ["y", "z"] {
        if let Some(c) = map.channel(&format!("{pinion}_{direction}")) {
            picks.push(Measure::Rms.column(map, c));
        }
    }
    picks.push("separation_fraction".into());
    // With per-tooth errors: the torsional shaft orders 1 and the pairs'
    // least contact share.
    if schema.shaft_orders {
        for m in [ShaftMeasure::Pinion1, ShaftMeasure::Gear1] {
            picks.push(m.column(map, torsional));
        }
        picks.push("min_pair_contact_fraction".into());
    }
    let mut out = std::io::stdout().lock();
    let mut head = format!("{:<14}", "case");
    for p in &study.sweep_paths {
        head.push_str(&format!(" {:>18}", p));
    }
    for p in &picks {
        head.push_str(&format!(" {:>19}", p));
    }
    head.push_str("  status");
    writeln!(out, "{head}")?;
    // A long sweep shows its first and last rows and its first 40 failed
    // cases; summary.csv has them all.
    let n = records.len();
    let mut failed_shown = 0;
    let mut shown = |i: usize, r: &SummaryRecord| {
        let edge = n <= SHOWN_ROWS || i < SHOWN_ROWS - 5 || i >= n - 5;
        let failure = !edge && !r.is_ok() && failed_shown < SHOWN_ROWS;
        failed_shown += usize::from(failure);
        edge || failure
    };
    let mut hidden = 0;
    for (i, r) in records.values().enumerate() {
        if !shown(i, r) {
            hidden += 1;
            continue;
        }
        if hidden > 0 {
            writeln!(out, "... {hidden} more rows in summary.csv")?;
            hidden = 0;
        }
        let mut line = format!("{:<14}", r.name);
        for v in &r.values {
            line.push_str(&format!(" {:>18}", v));
        }
        for p in &picks {
            line.push_str(&match r.metrics.as_ref().and_then(|m| m.get(p)) {
                Some(v) => format!(" {:>19.6}", v),
                None => format!(" {:>19}", "-"),
            });
        }
        line.push_str(&format!("  {}", r.status));
        writeln!(out, "{line}")?;
    }
    writeln!(
        out,
        "{n} cases in {wall:.2} s; results in {}",
        dir.display()
    )?;
    Ok(())
}

/// Warnings shown on stderr, at most; run.json keeps them all.
const SHOWN_WARNINGS: usize = 10;

/// The study's warnings on stderr, each once (run.json keeps them too).
pub(crate) fn warnings(study: &Study) {
    let all = study.warnings();
    for w in all.iter().take(SHOWN_WARNINGS) {
        eprintln!("warning: {}: {w}", study.source_name);
    }
    if all.len() > SHOWN_WARNINGS {
        eprintln!(
            "warning: ... and {} more warnings in run.json",
            all.len() - SHOWN_WARNINGS
        );
    }
}

/// What a shard's run says at its end: which cases of the study it holds,
/// and how its folder joins the others.
pub(crate) fn shard_note(
    study: &Study,
    shard: heligear_core::study::Shard,
    cases: &std::ops::Range<usize>,
    dir: &Path,
) {
    let all = study.case_count();
    let held = match cases.end.checked_sub(1) {
        Some(_) if cases.len() == 1 && cases.start < all => {
            format!("case {}", study.case_name(cases.start))
        }
        Some(last) if !cases.is_empty() && last < all => format!(
            "cases {} to {}",
            study.case_name(cases.start),
            study.case_name(last)
        ),
        _ => "no cases (there are fewer cases than shards)".to_string(),
    };
    println!(
        "shard {shard} of {all} cases: {held} in {}; when all {} shards have finished, combine them with: heligear merge OUT DIR...",
        dir.display(),
        shard.count
    );
}
