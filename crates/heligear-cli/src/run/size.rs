//! The size of a study before it runs: steps, bytes of case files and
//! memory for the cases in flight, against limits that only `--force`
//! passes.

use crate::{BadInput, RunArgs};
use anyhow::Result;
use heligear_core::Study;

/// Bytes of per-case output beyond which a sweep asks for `--force`.
const MAX_OUTPUT_BYTES: f64 = 50e9;
/// RK4 steps (all cases) beyond which a sweep asks for `--force`.
const MAX_TOTAL_STEPS: f64 = 1e12;
/// Memory for the records of the cases in flight beyond which a sweep asks for `--force`.
const MAX_MEMORY_BYTES: f64 = 16e9;
/// Bytes a simulation keeps per recorded sample: time, five accelerations,
/// mesh force, deflection, transmission error, two angular accelerations.
const RECORD_BYTES_PER_SAMPLE: f64 = 11.0 * 8.0;

pub(crate) fn check_size(study: &Study, args: &RunArgs, summary_path: bool) -> Result<()> {
    if args.force {
        return Ok(());
    }
    let mut steps = 0.0;
    let mut bytes = 0.0;
    // Each worker integrates a batch of LANES cases (one run at a time on a
    // continuation chain) and keeps their whole records until they are written.
    let threads = heligear_core::pool::thread_count(args.jobs);
    let lanes = if study.continuation.is_some() {
        1
    } else {
        heligear_core::solve::lanes()
    };
    let in_flight = study.cases.len().min(threads * lanes) as f64;
    // The summary path keeps no samples: one mesh period of the folded
    // record per channel, the mesh-order basis and the Poincaré section.
    let largest_case = study
        .cases
        .iter()
        .map(|c| {
            let (spp, recorded) = (
                c.solver.steps_per_mesh_period as f64,
                c.solver.recorded_mesh_periods as f64,
            );
            if summary_path {
                spp * (5.0 + 6.0) * 8.0 + recorded * 10.0 * 8.0
            } else {
                spp * recorded * RECORD_BYTES_PER_SAMPLE
            }
        })
        .fold(0.0, f64::max);
    let memory = in_flight * largest_case;
    for c in &study.cases {
        let s = &c.solver;
        steps +=
            ((s.transient_mesh_periods + s.recorded_mesh_periods) * s.steps_per_mesh_period) as f64;
        if !args.summary_only {
            let ts = study
                .output
                .timeseries_mesh_periods
                .min(s.recorded_mesh_periods)
                * s.steps_per_mesh_period;
            let sp = (study.output.spectrum_max_order * s.recorded_mesh_periods)
                .min(s.recorded_mesh_periods * s.steps_per_mesh_period / 2);
            bytes += ts as f64 * 11.0 * 24.0 + sp as f64 * 7.0 * 24.0;
        }
    }
    if steps > MAX_TOTAL_STEPS || bytes > MAX_OUTPUT_BYTES || memory > MAX_MEMORY_BYTES {
        return Err(BadInput(format!(
            "{}: the study is far beyond the usual size: {} cases, {:.2e} RK4 steps (limit {:.0e}), about {:.1} GB of case files (limit {:.0} GB), about {:.1} GB of memory for the {} cases in flight (limit {:.0} GB); pass --force to run it anyway, or --summary-only to skip the case files",
            study.source_name,
            study.cases.len(),
            steps,
            MAX_TOTAL_STEPS,
            bytes / 1e9,
            MAX_OUTPUT_BYTES / 1e9,
            memory / 1e9,
            in_flight,
            MAX_MEMORY_BYTES / 1e9
        ))
        .into());
    }
    Ok(())
}
