//! Where the finished runs of a study go: one [`Sink`] per output format.
//!
//! A sink takes each typed [`Outcome`] as it finishes (from the worker
//! threads, in completion order), keeps what an interruption must not lose,
//! and makes its files final when the study has run. The run itself
//! (the `run` module) knows no file format; a new format is one file here and
//! one arm of [`Format`].

mod csv;
mod pack;
pub mod parquet;
mod part;
mod stream;

use anyhow::Result;
use heligear_core::analysis::monte_carlo::MonteCarloSummary;
use heligear_core::analysis::{Band, Jump};
use heligear_core::layout::{AnalysisRecord, SummaryRecord};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::Study;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The output formats of a run folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// CSV tables and per-run CSV files.
    Csv,
    /// The CSV tables, `summary.parquet`, and the per-run data as one
    /// Parquet dataset per table.
    Parquet,
}

impl From<heligear_core::study::OutputFormat> for Format {
    fn from(f: heligear_core::study::OutputFormat) -> Self {
        match f {
            heligear_core::study::OutputFormat::Csv => Format::Csv,
            heligear_core::study::OutputFormat::Parquet => Format::Parquet,
        }
    }
}

/// Runs an interrupted folder already holds, read back and checked, by run.
#[derive(Debug, Clone, Default)]
pub struct Resumed {
    /// Summary rows.
    pub summary: BTreeMap<RunKey, SummaryRecord>,
    /// Analysis rows (`None` for a failed run).
    pub analysis: BTreeMap<RunKey, Option<AnalysisRecord>>,
    /// Final states of a continuation (`None` after a failed run).
    pub states: BTreeMap<RunKey, Option<Vec<f64>>>,
    /// The checksums of the case files (or dataset parts) of the runs that
    /// wrote them, checked against the files (see [`crate::checksums`]).
    pub files: BTreeMap<RunKey, [u32; 3]>,
}

/// What a sink writes besides the tables.
#[derive(Debug, Clone)]
pub struct SinkOptions {
    /// Write each run's time series, spectra and Poincaré section.
    pub case_files: bool,
    /// The study's hash (`run.json`'s `config_hash`), for file metadata.
    pub config_hash: String,
}

/// Where a sink's time goes on the runs' data, in thread-seconds summed
/// over the worker threads: forming the tables from each run's record
/// (the spectra's FFTs included), and writing them (encoding, the files,
/// and making the files final).
#[derive(Debug, Default)]
pub struct DataClock {
    tables: AtomicU64,
    writing: AtomicU64,
}

impl DataClock {
    fn add(counter: &AtomicU64, since: Instant) -> Instant {
        let now = Instant::now();
        let ns = u64::try_from((now - since).as_nanos()).unwrap_or(u64::MAX);
        counter.fetch_add(ns, Ordering::Relaxed);
        now
    }

    /// Counts the time from `since` as forming tables; returns now.
    pub fn tables_since(&self, since: Instant) -> Instant {
        Self::add(&self.tables, since)
    }

    /// Counts the time from `since` as writing; returns now.
    pub fn writing_since(&self, since: Instant) -> Instant {
        Self::add(&self.writing, since)
    }

    /// `(tables, writing)`.
    pub fn totals(&self) -> (Duration, Duration) {
        (
            Duration::from_nanos(self.tables.load(Ordering::Relaxed)),
            Duration::from_nanos(self.writing.load(Ordering::Relaxed)),
        )
    }
}

/// A destination for the outcomes of a study.
pub trait Sink: Sync {
    /// Writes one finished run. The run counts as finished once this
    /// returns: whatever an interruption leaves behind keeps it.
    fn record(&self, outcome: &Outcome) -> Result<()>;

    /// Runs finished so far, those kept from an interrupted run included.
    fn finished(&self) -> usize;

    /// Makes the tables final; returns every summary record, by run.
    fn finish(&mut self) -> Result<BTreeMap<RunKey, SummaryRecord>>;

    /// Writes the jumps and (for a continuation) the hysteresis bands found
    /// along the finished sweep.
    fn sweep_analysis(&mut self, jumps: &[Jump], bands: &[Band]) -> Result<()>;

    /// Writes a Monte Carlo study's statistics, exceedances and
    /// sensitivities.
    fn monte_carlo(&mut self, summary: &MonteCarloSummary) -> Result<()>;

    /// The time spent on the runs' data so far.
    fn clock(&self) -> &DataClock;
}

/// Opens the sink of `format` in `dir` for `study`, starting from the runs
/// `resumed` keeps.
pub fn open<'a>(
    format: Format,
    dir: &Path,
    study: &'a Study,
    resumed: Resumed,
    options: SinkOptions,
) -> Result<Box<dyn Sink + 'a>> {
    match format {
        Format::Csv => Ok(Box::new(csv::CsvSink::open(dir, study, resumed, options)?)),
        Format::Parquet => Ok(Box::new(parquet::ParquetSink::open(
            dir, study, resumed, options,
        )?)),
    }
}
