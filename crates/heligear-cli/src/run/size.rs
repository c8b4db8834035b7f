//! The size of a study before it runs: steps, bytes of case files and
//! memory for the cases in flight, against limits that only `--force`
//! passes.

use crate::{BadInput, RunArgs};
use anyhow::Result;
use heligear_core::layout;
use heligear_core::study::footprint::{Keep, MemoryEstimate};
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
    heligear_core::memory::human_bytes(bytes)
}
/// RK4 steps (all cases) beyond which a sweep asks for `--force`.
const MAX_TOTAL_STEPS: f64 = 1e12;
/// The memory limit where the available memory cannot be read.
const FALLBACK_MEMORY_BYTES: f64 = 16e9;

/// What a study needs, checked before it runs.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SizeCheck {
    /// The per-case output, when the run writes case files.
    pub(crate) output: Option<OutputEstimate>,
    /// The memory at the peak.
    pub(crate) memory: MemoryEstimate,
    /// The memory limit it was checked against (what is available, or
    /// 16 GB where that is unknown), with what sets it.
    pub(crate) memory_limit: (f64, &'static str),
}

/// Refuses (unless `--force`) a study beyond the limits: 10^12 RK4 steps,
/// 20 GB of case files, and more memory at its peak than the machine has
/// available (its `MemAvailable`, a container's limit or `ulimit -v`).
/// Only the cases of `cases` run (a shard's slice, or all of them): the
/// steps, the case files and the runs in flight are theirs, while the plan
/// of every case is held in memory.
pub(crate) fn check_size(
    study: &Study,
    cases: &std::ops::Range<usize>,
    args: &RunArgs,
    summary_path: bool,
    format: OutputFormat,
) -> Result<SizeCheck> {
    let mut steps = 0.0;
    let mut numbers = 0.0;
    let runs_per_case = RunKey::all(study).len() as f64 / study.case_count().max(1) as f64;
    let keep = if summary_path {
        Keep::Summary
    } else {
        Keep::UntilWritten
    };
    let mut memory = study.memory_estimate_of(cases.clone(), args.jobs, keep);
    if !args.summary_only && format == OutputFormat::Parquet {
        // The footers of the datasets, formed once every run is in.
        memory.bytes += crate::sink::parquet::footer_bytes(&study.map(), memory.runs);
    }
    let memory_limit = heligear_core::memory::available_bytes().unwrap_or((
        FALLBACK_MEMORY_BYTES,
        "a fixed 16 GB (the available memory is unknown here)",
    ));
    let map = study.map();
    // The longest excitation period (a hunting-tooth cycle), for advice.
    let mut cycle = 1;
    for i in cases.clone() {
        let s = study.shape(i);
        cycle = cycle.max(s.period_mesh_periods);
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
            let poincare = s.recorded_mesh_periods / s.period_mesh_periods;
            numbers += runs_per_case
                * (ts as f64 * layout::timeseries_header(&map).len() as f64
                    + sp as f64 * layout::spectrum_header(&map).len() as f64
                    + poincare as f64 * layout::poincare_header(&map).len() as f64);
        }
    }
    let estimate = OutputEstimate { numbers };
    let bytes = estimate.bytes(format);
    let checked = SizeCheck {
        output: (!args.summary_only).then_some(estimate),
        memory,
        memory_limit,
    };
    if args.force {
        return Ok(checked);
    }
    let (limit, what) = memory_limit;
    if memory.bytes > limit {
        // Advice that fits: --summary-only only where it is not given; with
        // a hunting-tooth cycle of per-tooth errors, its tables.
        let advice = if cycle > 1 && args.summary_only {
            format!("with per-tooth errors its tables grow with the hunting-tooth cycle ({cycle} mesh periods here, lcm(z_p, z_g)), the tooth counts and the steps per mesh period: use fewer steps per mesh period, tooth counts with a common factor, fewer --jobs, or pass --force to run it anyway")
        } else if args.summary_only {
            "run fewer cases (fewer samples or swept values, or the study in shards, --shard K/N, on several machines), record fewer mesh periods, use fewer --jobs, or pass --force to run it anyway".to_string()
        } else {
            "pass --summary-only (memory independent of the record's length), record fewer mesh periods, use fewer --jobs, or pass --force to run it anyway".to_string()
        };
        return Err(BadInput(format!(
            "{}: the study needs about {} of memory at its peak ({} runs in flight on {} threads), and {what} is {}; {advice}",
            study.source_name,
            human(memory.bytes),
            memory.in_flight,
            memory.threads,
            human(limit),
        ))
        .into());
    }
    if args.summary_only && steps > MAX_TOTAL_STEPS {
        return Err(BadInput(format!(
            "{}: the study is far beyond the usual size: {} cases, {:.2e} RK4 steps (limit {:.0e}); pass --force to run it anyway, or run it in shards on several machines (--shard K/N)",
            study.source_name,
            cases.len(),
            steps,
            MAX_TOTAL_STEPS,
        ))
        .into());
    }
    if steps > MAX_TOTAL_STEPS || bytes > MAX_OUTPUT_BYTES {
        return Err(BadInput(format!(
            "{}: the study is far beyond the usual size: {} cases, {:.2e} RK4 steps (limit {:.0e}), about {:.1} GB of case files as {} (limit {:.0} GB); pass --force to run it anyway, or --summary-only to skip the case files",
            study.source_name,
            cases.len(),
            steps,
            MAX_TOTAL_STEPS,
            bytes / 1e9,
            format.name(),
            MAX_OUTPUT_BYTES / 1e9,
        ))
        .into());
    }
    Ok(checked)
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
