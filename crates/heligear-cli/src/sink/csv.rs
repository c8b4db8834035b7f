//! The CSV sink: `summary.csv`, `analysis.csv`, `final_states.csv` (for a
//! continuation), `jumps.csv`, `hysteresis.csv`, and per run
//! `cases/<run>/{timeseries,spectrum,poincare}.csv`.
//!
//! A run is finished when its summary row is in the partial file with its
//! newline, and its line of checksums after it (see [`crate::checksums`]);
//! its case files, final state and analysis row are written before it.
//! Each case folder is written under a temporary name and renamed when
//! complete.

use super::stream::Stream;
use super::{DataClock, Resumed, Sink, SinkOptions};
use crate::checksums::{self, RunSums};
use crate::files::{atomic_write, remove_case_folder, tmp_name};
use anyhow::{anyhow, Context, Result};
use heligear_core::analysis::monte_carlo::MonteCarloSummary;
use heligear_core::analysis::{Band, Jump};
use heligear_core::layout::{self, csv, tables, AnalysisRecord, SummaryRecord, SummarySchema};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::{Simulation, Study};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub(super) struct CsvSink<'a> {
    dir: PathBuf,
    study: &'a Study,
    schema: SummarySchema,
    options: SinkOptions,
    summary: Stream,
    analysis: Stream,
    states: Option<Stream>,
    checksums: Stream,
    records: Mutex<BTreeMap<RunKey, SummaryRecord>>,
    clock: DataClock,
}

impl<'a> CsvSink<'a> {
    pub(super) fn open(
        dir: &Path,
        study: &'a Study,
        resumed: Resumed,
        options: SinkOptions,
    ) -> Result<Self> {
        let schema = SummarySchema::of(study);
        let name = |k: &RunKey| k.name(&study.case(k.case)).into_owned();
        let summary_rows: BTreeMap<RunKey, String> = resumed
            .summary
            .iter()
            .map(|(k, r)| (*k, csv::summary_line(&schema, r)))
            .collect();
        let analysis_rows: BTreeMap<RunKey, String> = resumed
            .analysis
            .iter()
            .map(|(k, r)| {
                let hash = study.case_fingerprint(k.case);
                (*k, csv::analysis_line(&name(k), r.as_ref(), &hash))
            })
            .collect();
        let state_rows: Option<BTreeMap<RunKey, String>> = study.continuation.as_ref().map(|_| {
            resumed
                .states
                .iter()
                .map(|(k, s)| {
                    (
                        *k,
                        csv::final_state_line(&schema.map, &name(k), s.as_deref()),
                    )
                })
                .collect()
        });
        // The kept runs' checksums, of their rows as written again.
        let checksum_rows = summary_rows
            .iter()
            .filter_map(|(k, summary)| {
                let analysis = analysis_rows.get(k)?;
                let state = match &state_rows {
                    Some(rows) => Some(rows.get(k)?.as_str()),
                    None => None,
                };
                let files = resumed.files.get(k).copied();
                let sums = RunSums::of_rows(summary, analysis, state, files);
                Some((*k, sums.line(&name(k))))
            })
            .collect();
        let summary = Stream::open(dir, layout::SUMMARY, &schema.header(), summary_rows)?;
        let analysis = Stream::open(
            dir,
            layout::ANALYSIS,
            &layout::ANALYSIS_HEADER,
            analysis_rows,
        )?;
        let states = match state_rows {
            Some(rows) => Some(Stream::open(
                dir,
                layout::FINAL_STATES,
                &layout::final_states_header(&schema.map),
                rows,
            )?),
            None => None,
        };
        let checksums = Stream::open(dir, checksums::STEM, &checksums::HEADER, checksum_rows)?;
        // A finished run's tables now live on in the partial ones, and come
        // back when the run finishes again.
        for stem in [
            layout::SUMMARY,
            layout::ANALYSIS,
            layout::FINAL_STATES,
            checksums::STEM,
        ] {
            let _ = fs::remove_file(dir.join(layout::finished_file(stem)));
        }
        Ok(CsvSink {
            dir: dir.to_path_buf(),
            study,
            schema,
            options,
            summary,
            analysis,
            states,
            checksums,
            records: Mutex::new(resumed.summary),
            clock: DataClock::default(),
        })
    }
}

impl CsvSink<'_> {
    /// Every summary record so far, by run (those kept from an
    /// interrupted run included).
    pub(super) fn records(&self) -> BTreeMap<RunKey, SummaryRecord> {
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    /// Writes the rows of one finished run whose case data (written by the
    /// caller) has the checksums `files`: the final state and analysis row
    /// first, then the summary row that marks the run finished, then its
    /// checksums.
    pub(super) fn record_rows(&self, outcome: &Outcome, files: Option<[u32; 3]>) -> Result<()> {
        let key = outcome.key;
        let name = key.name_in(self.study);
        let state = match &self.states {
            Some(states) => {
                let line = csv::final_state_line(&self.schema.map, &name, outcome.final_state());
                states.push(key, line.clone())?;
                Some(line)
            }
            None => None,
        };
        let analysis = AnalysisRecord::of(outcome);
        let hash = self.study.case_fingerprint(key.case);
        let analysis = csv::analysis_line(&name, analysis.as_ref(), &hash);
        self.analysis.push(key, analysis.clone())?;
        let record = SummaryRecord::of(self.study, outcome);
        let summary = csv::summary_line(&self.schema, &record);
        self.summary.push(key, summary.clone())?;
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key, record);
        let sums = RunSums::of_rows(&summary, &analysis, state.as_deref(), files);
        self.checksums.push(key, sums.line(&name))
    }
}

impl Sink for CsvSink<'_> {
    fn record(&self, outcome: &Outcome) -> Result<()> {
        let key = outcome.key;
        let mut files = None;
        if self.options.case_files {
            if let Ok(m) = &outcome.result {
                let sim = m
                    .record
                    .as_ref()
                    .expect("a run that writes case files keeps its record");
                let pair = &self.study.case(key.case).pair;
                let teeth = [pair.pinion.teeth, pair.gear.teeth].map(|z| z as usize);
                files = Some(write_case(
                    &self.dir,
                    &key.name_in(self.study),
                    sim,
                    teeth,
                    &self.study.output,
                    &self.clock,
                )?);
            }
        }
        self.record_rows(outcome, files)
    }

    fn finished(&self) -> usize {
        self.summary.len()
    }

    fn finish(&mut self) -> Result<BTreeMap<RunKey, SummaryRecord>> {
        // summary.csv last: its presence means the others are complete.
        if let Some(states) = &self.states {
            states.finish()?;
        }
        self.checksums.finish()?;
        self.analysis.finish()?;
        self.summary.finish()?;
        Ok(std::mem::take(
            &mut *self.records.lock().unwrap_or_else(|p| p.into_inner()),
        ))
    }

    fn clock(&self) -> &DataClock {
        &self.clock
    }

    fn sweep_analysis(&mut self, jumps: &[Jump], bands: &[Band]) -> Result<()> {
        let mut text = csv::header_line(&layout::JUMPS_HEADER);
        for j in jumps {
            text.push_str(&csv::jump_line(j));
        }
        atomic_write(&self.dir.join(layout::JUMPS_FILE), text.as_bytes())?;
        if self.study.continuation.is_some() {
            let mut text = csv::header_line(&layout::HYSTERESIS_HEADER);
            for b in bands {
                text.push_str(&csv::band_line(b));
            }
            atomic_write(&self.dir.join(layout::HYSTERESIS_FILE), text.as_bytes())?;
        }
        Ok(())
    }

    fn monte_carlo(&mut self, summary: &MonteCarloSummary) -> Result<()> {
        for (file, text) in heligear_core::layout::monte_carlo::tables(summary) {
            atomic_write(&self.dir.join(file), text.as_bytes())?;
        }
        Ok(())
    }
}

/// Writes `cases/<name>/` under a temporary name, then renames it; returns
/// the CRC-32 of each file, in [`layout::CASE_FILES`] order. `teeth` are
/// `(z_p, z_g)`, for the shaft orders of the spectrum's bins.
///
/// Each file is built in memory with a shortest round-trip float formatter
/// (zmij: the digits of ryu, exponents written e+16, about twice as fast)
/// and written in one call: formatting dominates the cost of the case
/// files. The rename makes the folder appear whole; no fsync, since a
/// killed process loses nothing the kernel has accepted.
fn write_case(
    dir: &Path,
    name: &str,
    sim: &Simulation,
    teeth: [usize; 2],
    output: &heligear_core::study::OutputSettings,
    clock: &DataClock,
) -> Result<[u32; 3]> {
    let started = std::time::Instant::now();
    let tables = [
        (layout::TIMESERIES_FILE, tables::timeseries(sim, output)),
        (layout::SPECTRUM_FILE, tables::spectrum(sim, teeth, output)),
        (layout::POINCARE_FILE, tables::poincare(sim)),
    ];
    let formed = clock.tables_since(started);
    let cases = dir.join(layout::CASES_DIR);
    fs::create_dir_all(&cases).with_context(|| format!("creating {}", cases.display()))?;
    let final_dir = cases.join(name);
    let tmp = tmp_name(&final_dir);
    let result = (|| -> std::io::Result<[u32; 3]> {
        remove_case_folder(&tmp)?;
        fs::create_dir(&tmp)?;
        let mut b = Vec::with_capacity(1 << 20);
        let mut sums = [0; 3];
        for ((file, t), sum) in tables.iter().zip(&mut sums) {
            b.clear();
            table_csv(t, &mut b);
            *sum = checksums::crc(&b);
            fs::write(tmp.join(file), &b)?;
        }
        remove_case_folder(&final_dir)?;
        fs::rename(&tmp, &final_dir)?;
        Ok(sums)
    })();
    match result {
        Ok(sums) => {
            clock.writing_since(formed);
            Ok(sums)
        }
        Err(e) => {
            let _ = remove_case_folder(&tmp);
            Err(anyhow!(e).context(format!("writing case files in {}", final_dir.display())))
        }
    }
}

/// A table as CSV text: its header, then one line per row; real numbers in
/// shortest round-trip form, indices as integers.
fn table_csv(t: &tables::Table, b: &mut Vec<u8>) {
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    b.extend_from_slice(csv::header_line(&names).as_bytes());
    let mut f = zmij::Buffer::new();
    let last = t.columns.len().saturating_sub(1);
    for r in 0..t.rows() {
        for (j, c) in t.columns.iter().enumerate() {
            match &c.values {
                tables::Values::Real(v) => b.extend_from_slice(f.format(v[r]).as_bytes()),
                tables::Values::Index(v) => b.extend_from_slice(v[r].to_string().as_bytes()),
            }
            b.push(if j == last { b'\n' } else { b',' });
        }
    }
}
