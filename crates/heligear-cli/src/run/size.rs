//! The size of a study before it runs: steps, bytes of case files and
//! memory for the cases in flight, against limits that only `--force`
//! passes.

use crate::{BadInput, RunArgs};
use anyhow::Result;
use heligear_core::layout;
use heligear_core::study::outcome::RunKey;
use heligear_core::study::OutputFormat;
use heligear_core::Study;

/// Bytes of per-case output beyond which a sweep asks for `--force`.
pub(crate) const MAX_OUTPUT_BYTES: f64 = 20e9;
/// Bytes per number of the per-case tables: CSV text in shortest
/// round-trip form (18.4 measured on the baseline sweep, with separators),
/// and uncompressed Parquet: 8 bytes a double, the run names' dictionary
/// indices and the page headers besides (8.15 measured on the baseline
/// sweep).
const CSV_BYTES_PER_NUMBER: f64 = 19.0;
const PARQUET_BYTES_PER_NUMBER: f64 = 8.2;

/// Per-case output from which the estimate is printed before the run.
pub(crate) const NOTED_OUTPUT_BYTES: f64 = 100e6;

/// The estimated size of a run's per-case output, when it writes one.
#[derive(Debug, Clone, Copy)]
pub(crate) struct OutputEstimate {
    /// Numbers in the per-case tables of every run.
    pub(crate) numbers: f64,
}

impl OutputEstimate {
    pub(crate) fn bytes(&self, format: OutputFormat) -> f64 {
        self.numbers
            * match format {
                OutputFormat::Csv => CSV_BYTES_PER_NUMBER,
                OutputFormat::Parquet => PARQUET_BYTES_PER_NUMBER,
            }
    }

    /// The note printed before a run that writes [`NOTED_OUTPUT_BYTES`] or
    /// more: the estimate in this format and in the other.
    pub(crate) fn note(&self, format: OutputFormat, runs: usize) -> Option<String> {
        (self.bytes(format) >= NOTED_OUTPUT_BYTES).then(|| self.line(format, runs))
    }

    fn line(&self, format: OutputFormat, runs: usize) -> String {
        let other = match format {
            OutputFormat::Csv => OutputFormat::Parquet,
            OutputFormat::Parquet => OutputFormat::Csv,
        };
        format!(
            "note: per-case output of about {} for {runs} runs as {} ({} as {}; --summary-only writes none)",
            human(self.bytes(format)),
            format.name(),
            human(self.bytes(other)),
            other.name()
        )
    }
}

fn human(bytes: f64) -> String {
    if bytes >= 1e9 {
        format!("{:.1} GB", bytes / 1e9)
    } else if bytes >= 1e6 {
        format!("{:.1} MB", bytes / 1e6)
    } else {
        format!("{:.0} kB", (bytes / 1e3).ceil())
    }
}
/// RK4 steps (all cases) beyond which a sweep asks for `--force`.
const MAX_TOTAL_STEPS: f64 = 1e12;
/// Memory for the records of the cases in flight beyond which a sweep asks for `--force`.
const MAX_MEMORY_BYTES: f64 = 16e9;
/// Bytes a simulation keeps per recorded sample: time, five accelerations,
/// mesh force, deflection, transmission error, two angular accelerations.
const RECORD_BYTES_PER_SAMPLE: f64 = 11.0 * 8.0;

/// Refuses (unless `--force`) a study beyond the limits; returns the
/// estimate of its per-case output when it writes one.
pub(crate) fn check_size(
    study: &Study,
    args: &RunArgs,
    summary_path: bool,
    format: OutputFormat,
) -> Result<Option<OutputEstimate>> {
    let mut steps = 0.0;
    let mut numbers = 0.0;
    let runs_per_case = RunKey::all(study).len() as f64 / study.cases.len().max(1) as f64;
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
                .min(s.recorded_mesh_periods * s.steps_per_mesh_period / 2)
                + 1;
            let poincare = s.recorded_mesh_periods / c.pair.excitation.period_mesh_periods().max(1);
            numbers += runs_per_case
                * (ts as f64 * layout::timeseries_header().len() as f64
                    + sp as f64 * layout::spectrum_header().len() as f64
                    + poincare as f64 * layout::poincare_header().len() as f64);
        }
    }
    let estimate = OutputEstimate { numbers };
    let bytes = estimate.bytes(format);
    let output = (!args.summary_only).then_some(estimate);
    if args.force {
        return Ok(output);
    }
    if steps > MAX_TOTAL_STEPS || bytes > MAX_OUTPUT_BYTES || memory > MAX_MEMORY_BYTES {
        return Err(BadInput(format!(
            "{}: the study is far beyond the usual size: {} cases, {:.2e} RK4 steps (limit {:.0e}), about {:.1} GB of case files as {} (limit {:.0} GB), about {:.1} GB of memory for the {} cases in flight (limit {:.0} GB); pass --force to run it anyway, or --summary-only to skip the case files",
            study.source_name,
            study.cases.len(),
            steps,
            MAX_TOTAL_STEPS,
            bytes / 1e9,
            format.name(),
            MAX_OUTPUT_BYTES / 1e9,
            memory / 1e9,
            in_flight,
            MAX_MEMORY_BYTES / 1e9
        ))
        .into());
    }
    Ok(output)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_is_noted_from_100_mb_in_the_format_written() {
        // The baseline sweep: 486,591 numbers in 7 runs (8.96 MB of CSV,
        // 3.97 MB of Parquet measured).
        let small = OutputEstimate { numbers: 486_591.0 };
        assert!((small.bytes(OutputFormat::Csv) / 8.96e6 - 1.0).abs() < 0.05);
        assert!((small.bytes(OutputFormat::Parquet) / 3.97e6 - 1.0).abs() < 0.05);
        assert_eq!(small.note(OutputFormat::Csv, 7), None);
        // A 2000-case sweep of such runs: 2.8 GB of CSV, noted.
        let big = OutputEstimate {
            numbers: 486_591.0 / 7.0 * 2000.0,
        };
        assert_eq!(
            big.note(OutputFormat::Csv, 2000).unwrap(),
            "note: per-case output of about 2.6 GB for 2000 runs as csv (1.1 GB as parquet; --summary-only writes none)"
        );
    }
}
