//! Running the cases of a study in parallel, and the summary row of a case.

use crate::batch::{
    plan_batches, simulate_batch, summarize_batch, BatchCase, IncompatibleBatch, LANES,
};
use crate::config::Case;
use crate::error::SimulationError;
use crate::simulate::{Amplitudes, Channel, Simulation, SolverSettings, Summary, STANDARD_GRAVITY};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Names of the metric columns of a summary row, in order: for each channel
/// `C`: `C_rms_g, C_peak_g, C_mesh1_g, C_mesh2_g, C_mesh3_g`; then
/// `separation_fraction, backside_fraction`.
pub fn metric_names() -> Vec<String> {
    let mut names = Vec::with_capacity(27);
    for c in Channel::ALL {
        for m in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
            names.push(format!("{}_{m}_g", c.name()));
        }
    }
    names.push("separation_fraction".into());
    names.push("backside_fraction".into());
    names
}

/// Metric values of a finished case, in the order of [`metric_names`]
/// (accelerations in g).
pub fn metrics(sim: &Simulation) -> Vec<f64> {
    let all = sim.all_amplitudes();
    metric_values(
        |c| all[c as usize],
        sim.separation_fraction,
        sim.backside_fraction,
    )
}

fn metric_values(
    amplitudes: impl Fn(Channel) -> Amplitudes,
    separation: f64,
    backside: f64,
) -> Vec<f64> {
    let mut v = Vec::with_capacity(27);
    for c in Channel::ALL {
        let a = amplitudes(c);
        v.push(a.rms / STANDARD_GRAVITY);
        v.push(a.peak / STANDARD_GRAVITY);
        for m in a.mesh_orders {
            v.push(m / STANDARD_GRAVITY);
        }
    }
    v.push(separation);
    v.push(backside);
    v
}

/// Column names of `summary.csv` for a sweep over `sweep_paths`.
pub fn summary_header(sweep_paths: &[String]) -> Vec<String> {
    let mut h = vec!["case".to_string(), "status".to_string()];
    h.extend(sweep_paths.iter().cloned());
    h.extend(metric_names());
    h
}

/// Runs every case on a pool of `threads` threads (all cores when `None`),
/// calling `done` from the worker as each case finishes. Each case runs on
/// one thread from start to end, so its result does not depend on the
/// thread count.
///
/// Cases with the same steps per mesh period, transient and recorded
/// periods are integrated [`crate::batch::LANES`] at a time in the
/// batched kernel of [`crate::batch`], whose lanes are bit-identical to
/// [`simulate`](crate::simulate::simulate); `done` is called for the cases of
/// a batch in case order when the batch finishes.
///
/// When `stop` is given and becomes true, cases not yet started are skipped
/// (cases in flight finish and are reported).
pub fn for_each_case<F>(
    cases: &[Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(&Case, Result<Simulation, SimulationError>) + Sync,
{
    run_batches(cases, threads, stop, simulate_batch, done)
}

/// [`for_each_case`] keeping only the [`Summary`] of each case: memory per
/// case in flight is one mesh period of the folded record per channel and
/// the Poincaré section, whatever the number of steps, and nothing is kept
/// once `done` returns.
/// `summary_metrics` of each summary equals `metrics` of the full simulation
/// bit for bit.
pub fn for_each_case_summary<F>(
    cases: &[Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(&Case, Result<Summary, SimulationError>) + Sync,
{
    run_batches(cases, threads, stop, summarize_batch, done)
}

fn run_batches<T, B, F>(
    cases: &[Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    run: B,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    T: Send,
    B: Fn(&[BatchCase<'_>]) -> Result<Vec<Result<T, SimulationError>>, IncompatibleBatch> + Sync,
    F: Fn(&Case, Result<T, SimulationError>) + Sync,
{
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    let pool = builder.build()?;
    let solvers: Vec<&SolverSettings> = cases.iter().map(|c| &c.solver).collect();
    let batches = plan_batches(&solvers, LANES);
    pool.install(|| {
        batches.par_iter().with_max_len(1).for_each(|batch| {
            if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                return;
            }
            let lanes: Vec<BatchCase<'_>> =
                batch.iter().map(|&i| BatchCase::from(&cases[i])).collect();
            let results = run(&lanes).expect("batches are planned from compatible cases");
            for (&i, result) in batch.iter().zip(results) {
                done(&cases[i], result);
            }
        })
    });
    Ok(())
}

/// Metric values of a case's [`Summary`], in the order of [`metric_names`]:
/// the same numbers as [`metrics`] of its full simulation.
pub fn summary_metrics(summary: &Summary) -> Vec<f64> {
    metric_values(
        |c| summary.amplitudes(c),
        summary.separation_fraction,
        summary.backside_fraction,
    )
}

/// Quotes a CSV field when it holds a comma, a quote or a newline.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// One line of `summary.csv` (with its newline): case, status, the swept
/// values as written in the config, then the metrics in shortest
/// round-trip exponent notation (empty for a failed case).
pub fn summary_row(case: &Case, status: &str, metrics: Option<&[f64]>) -> String {
    let mut fields = vec![case.name.clone(), csv_field(status)];
    for (_, v) in &case.values {
        fields.push(csv_field(v.trim_matches('"')));
    }
    match metrics {
        Some(m) => fields.extend(m.iter().map(|v| format!("{v:e}"))),
        None => fields.extend(std::iter::repeat_n(String::new(), metric_names().len())),
    }
    let mut row = fields.join(",");
    row.push('\n');
    row
}
