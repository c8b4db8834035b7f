//! The tables derived from a finished run's summary records: the steep
//! steps along a sweep (each a jump or only steep, settled by the
//! branches of a continuation or by bisecting the step with extra cases
//! of the config), the hysteresis bands, and a Monte Carlo study's
//! statistics, exceedances and sensitivities. A run writes them once every case
//! has finished, and `merge` writes them for the shards it combines, from
//! the same records, so both folders hold the same tables.

use crate::sink::Sink;
use anyhow::Result;
use heligear_core::analysis::monte_carlo::MonteCarloSummary;
use heligear_core::analysis::JumpKind;
use heligear_core::layout::csv::number;
use heligear_core::layout::SummaryRecord;
use heligear_core::study::outcome::RunKey;
use heligear_core::{Config, Metrics, Study};
use std::collections::BTreeMap;
use std::sync::atomic::AtomicBool;

/// Writes the tables derived from every run's summary `records` of
/// `study` into `sink`, and says on stdout what they found. `config` is
/// the config `study` was made from: the refinement of the steep steps
/// runs its cases from it, summary only, on `threads` threads (they are
/// written nowhere but as evidence in `jumps.csv`). When `stop` becomes
/// true during the refinement, it ends there, `jumps.csv` and
/// `hysteresis.csv` are not written, and the answer is
/// [`Derived::Interrupted`]: the run is not finished, and a resume, whose
/// cases are all finished, derives the tables again.
pub(crate) fn derived_tables(
    config: &Config,
    study: &Study,
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    records: &BTreeMap<RunKey, SummaryRecord>,
    sink: &mut dyn Sink,
) -> Result<Derived> {
    let metrics: BTreeMap<RunKey, Metrics> = records
        .iter()
        .filter_map(|(k, r)| r.metrics.clone().map(|m| (*k, m)))
        .collect();
    if let Some(summary) = heligear_core::analysis::monte_carlo::summarize(study, &metrics) {
        sink.monte_carlo(&summary)?;
        print_monte_carlo(&summary);
    }
    // Jumps are steps along a swept parameter; the samples of a Monte Carlo
    // study lie along none.
    if !study.sweep_paths.is_empty() && study.monte_carlo.is_none() {
        let (mut jumps, bands) = heligear_core::analysis::sweep_analysis(study, &metrics);
        let refined = heligear_core::analysis::refine::refine_jumps(
            config, study, &metrics, &mut jumps, threads, stop,
        );
        if refined.interrupted {
            return Ok(Derived::Interrupted);
        }
        sink.sweep_analysis(&jumps, &bands)?;
        let real = jumps.iter().filter(|j| j.kind == JumpKind::Jump).count();
        let steps = format!("{real} jumps and {} steep steps", jumps.len() - real);
        if study.continuation.is_some() {
            println!(
                "{steps} (jumps.csv), {} hysteresis bands where the up and down branches differ (hysteresis.csv)",
                bands.len()
            );
        } else {
            println!("{steps} along the sweep (jumps.csv)");
        }
        if refined.refined + refined.stopped > 0 {
            let mut note = format!(
                "  steep steps bisected {} times: {} refined with {} extra cases",
                heligear_core::analysis::refine::LEVELS,
                refined.refined,
                refined.cases
            );
            if refined.stopped > 0 {
                note.push_str(&format!(
                    ", {} stopped short (not_refined)",
                    refined.stopped
                ));
            }
            println!("{note}");
        }
        if refined.beyond_cap > 0 {
            println!(
                "  {} steep steps beyond the first {} were not refined (not_refined)",
                refined.beyond_cap,
                heligear_core::analysis::refine::MAX_CHAINS
            );
        }
    }
    Ok(Derived::Written)
}

/// What [`derived_tables`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Derived {
    /// Every table was written.
    Written,
    /// The stop flag cut the refinement of the steep steps short.
    Interrupted,
}

/// What a Monte Carlo study found, in a few lines: the sample count, and
/// for each metric with a limit (the first metric when there is none) its
/// mean, 95 % quantile, strongest input and exceedance.
fn print_monte_carlo(s: &MonteCarloSummary) {
    let failed = match s.failed {
        0 => String::new(),
        n => format!(", {n} failed (not counted below)"),
    };
    println!(
        "Monte Carlo: {} of {} samples finished{failed} (statistics.csv, sensitivity.csv{})",
        s.finished,
        s.samples,
        if s.exceedances.is_empty() {
            ""
        } else {
            ", exceedance.csv"
        }
    );
    let mut shown: Vec<&str> = s.exceedances.iter().map(|e| e.metric.as_str()).collect();
    shown.dedup();
    if shown.is_empty() {
        shown.extend(s.statistics.first().map(|(n, _)| n.as_str()));
    }
    for name in shown {
        let Some((_, m)) = s.statistics.iter().find(|(n, _)| n == name) else {
            continue;
        };
        let mut line = format!(
            "  {name}: mean {} (95 % CI {} .. {}), std {}",
            sig(m.mean.value),
            sig(m.mean.low),
            sig(m.mean.high),
            sig(m.std)
        );
        if let Some((_, q)) = m.quantiles.iter().find(|(p, _)| *p == 0.95) {
            line.push_str(&format!(
                ", 95 % quantile {} ({} .. {})",
                sig(q.value),
                sig(q.low),
                sig(q.high)
            ));
        }
        println!("{line}");
        for e in s.exceedances.iter().filter(|e| e.metric == name) {
            println!(
                "    P({name} > {}) = {:.4} ({} of {}; 95 % CI {:.4} .. {:.4})",
                number(e.limit),
                e.probability.value,
                e.exceeding,
                e.n,
                e.probability.low,
                e.probability.high
            );
        }
        if let Some(top) = s.tornado(name).first().filter(|t| t.rho.value.is_finite()) {
            println!(
                "    strongest input: {} (Spearman rho {:+.3}, 95 % CI {:+.3} .. {:+.3})",
                top.input, top.rho.value, top.rho.low, top.rho.high
            );
        }
    }
}

/// Six significant digits.
fn sig(v: f64) -> String {
    heligear_core::vocab::Sig(v).to_string()
}
