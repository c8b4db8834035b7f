//! `run.json`: what was run (the config, its hash, the derived parameters
//! of the base case, the cases) and how far it got.

use super::RESULTS_REVISION;
use crate::files::{atomic_write, durable_write};
use crate::RunArgs;
use anyhow::Result;
use heligear_core::study::report::parameter_report;
use heligear_core::study::OutputFormat;
use heligear_core::{Config, Study};
use std::path::{Path, PathBuf};

/// The resolved study's fingerprint ([`Study::fingerprint`]).
pub fn study_hash(study: &Study) -> String {
    study.fingerprint()
}

/// `run.json`: what was run (the config, its hash, the derived parameters
/// of the base case, the cases) and how far it got. The fixed part is built
/// once per run; each write fills in the progress.
pub(crate) struct RunJson {
    path: PathBuf,
    value: serde_json::Value,
}

impl RunJson {
    pub(crate) fn new(
        dir: &Path,
        config: &Config,
        study: &Study,
        hash: &str,
        total: usize,
        args: &RunArgs,
        format: OutputFormat,
    ) -> Self {
        let base = &study.case(0);
        let config_json = serde_json::to_value(config.table()).unwrap_or(serde_json::Value::Null);
        let value = serde_json::json!({
            "heligear_version": heligear_core::VERSION,
            "results_revision": RESULTS_REVISION,
            "config_source": study.source_name,
            "config_hash": hash,
            "config": config_json,
            "sweep_paths": study.sweep_paths,
            "cases_total": total,
            "continuation": study.continuation,
            "monte_carlo": study.monte_carlo,
            "cases_finished": 0,
            "finished": false,
            "summary_only": args.summary_only,
            "format": format.name(),
            "threads": heligear_core::pool::thread_count(args.jobs),
            "wall_time_s": null,
            "parameters": parameter_report(base, &study.report(0)),
            "warnings": study.warnings(),
            "units": units(study),
            "cases": (0..study.case_count()).map(|i| serde_json::json!({"name": study.case_name(i), "values": study.case_values(i), "step_note": study.step_note(i)})).collect::<Vec<_>>(),
        });
        RunJson {
            path: dir.join("run.json"),
            value,
        }
    }

    /// Writes the progress; a finished run's file is flushed to the disk.
    pub(crate) fn write(&mut self, finished: bool, done: usize, wall: Option<f64>) -> Result<()> {
        self.value["finished"] = finished.into();
        self.value["cases_finished"] = done.into();
        self.value["wall_time_s"] = wall.into();
        self.flush(finished)
    }

    /// Marks the run as shard `shard` of its study, running the cases
    /// `cases`: `"shard": "K/N"`, the slice (`shard_cases`, first index and
    /// end), the command that resumes it (which `heligear merge` names for
    /// an unfinished shard), and only the slice's cases in `cases`.
    /// `config` and `config_hash` stay the whole study's; the config is
    /// also kept as TOML text (`config_toml`), with the absolute folder its
    /// data files are found in (`config_dir`), from which the merge
    /// rebuilds the study (the JSON reader rounds some decimals to a
    /// neighbouring double, which would move the study's hash).
    pub(crate) fn set_shard(
        &mut self,
        config: &Config,
        shard: heligear_core::study::Shard,
        cases: &std::ops::Range<usize>,
        resume_command: &str,
    ) {
        self.value["config_toml"] = config.to_toml_string().into();
        // The folder its data files are found in, as an absolute path: a
        // merge run from another folder finds them too.
        if let Some(dir) = config.base_dir() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(abs) = dir.canonicalize() {
                self.value["config_dir"] = abs.display().to_string().into();
            }
        }
        self.value["shard"] = shard.to_string().into();
        self.value["shard_cases"] = serde_json::json!({"start": cases.start, "end": cases.end});
        self.value["resume_command"] = resume_command.into();
        if let Some(all) = self.value["cases"].as_array_mut() {
            let kept: Vec<serde_json::Value> = all.drain(cases.clone()).collect();
            *all = kept;
        }
    }

    /// Sets one key of the file (the merge's record of its shards, the
    /// totals it sums over them).
    pub(crate) fn set(&mut self, key: &str, value: serde_json::Value) {
        self.value[key] = value;
    }

    /// Records the memory the run was estimated to need at its peak, and
    /// the limit it was checked against.
    pub(crate) fn set_memory(&mut self, size: &super::size::SizeCheck) {
        let (limit, what) = size.memory_limit;
        self.value["memory"] = serde_json::json!({
            "estimated_peak_bytes": size.memory.bytes.round(),
            "runs_in_flight": size.memory.in_flight,
            "limit_bytes": limit.round(),
            "limit_from": what,
        });
    }

    /// Records the peak resident memory the run reached (Linux), beside its
    /// estimate.
    pub(crate) fn set_measured_peak(&mut self) {
        if let Some(peak) = heligear_core::memory::peak_resident_bytes() {
            self.value["memory"]["measured_peak_bytes"] = peak.into();
        }
    }

    /// Records where the time of the runs' data went (thread-seconds).
    pub(crate) fn set_data_time(&mut self, clock: &crate::sink::DataClock) {
        let (tables, writing) = clock.totals();
        self.value["case_data_time_s"] = serde_json::json!({
            "tables": tables.as_secs_f64(),
            "writing": writing.as_secs_f64(),
        });
    }

    fn flush(&mut self, finished: bool) -> Result<()> {
        let text = serde_json::to_string_pretty(&self.value)?;
        if finished {
            durable_write(&self.path, text.as_bytes())
        } else {
            atomic_write(&self.path, text.as_bytes())
        }
    }
}

/// `run.json`'s `units`: per table (by file stem), each column's unit.
fn units(study: &Study) -> serde_json::Value {
    let mut tables = serde_json::Map::new();
    for (table, columns) in heligear_core::layout::units::units(study) {
        let columns: serde_json::Map<String, serde_json::Value> = columns
            .into_iter()
            .map(|c| (c.column, c.unit.into()))
            .collect();
        tables.insert(table.to_string(), columns.into());
    }
    tables.into()
}
