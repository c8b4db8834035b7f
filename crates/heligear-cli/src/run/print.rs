//! What a run prints at its end: the summary table.

use anyhow::Result;
use heligear_core::layout::{SummaryRecord, SummarySchema};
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
    let mut picks = vec![
        "torsional_rms_g",
        "torsional_mesh1_g",
        "pinion_y_rms_g",
        "pinion_z_rms_g",
        "separation_fraction",
    ];
    // With per-tooth errors: the torsional shaft orders 1 and the pairs'
    // least contact share.
    if SummarySchema::of(study).shaft_orders {
        picks.extend([
            "torsional_pinion1_g",
            "torsional_gear1_g",
            "min_pair_contact_fraction",
        ]);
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
            line.push_str(&match r.metrics.and_then(|m| m.get(p)) {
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
