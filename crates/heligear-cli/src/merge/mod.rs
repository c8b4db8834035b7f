//! `heligear merge OUT DIR...`: the folders of `heligear sweep --shard K/N`
//! combined into the run folder of the whole study, the same folder an
//! unsharded run writes.
//!
//! **Checks, before OUT is touched.** Every DIR is a shard folder (its
//! `run.json` names its shard) of one config (the same `config_hash`), of
//! one split (the same N), in one format and with the same
//! `--summary-only`, written with this heligear's results revision; every
//! K of `1..=N` is given once; every shard has finished. The study is
//! rebuilt from the config stored in `run.json` and its fingerprint must be
//! the stored hash; each shard's tables must hold exactly the rows of its
//! slice, of this study's cases (their swept values and parameter hashes),
//! and every finished case its case folder or its part of each dataset.
//!
//! **Writing.** The shard folders are only read. OUT is locked (the
//! folder lock of every run) and must be missing or empty, or hold only
//! heligear's files with `--force`. Then, in this order: `run.json` with
//! `finished: false`; the case folders, hard-linked from the shards' (copied
//! where a link cannot be made, such as across file systems; the shards'
//! files are never moved); for a Parquet folder, each dataset's growing file
//! with the shards' parts in case order; the summary and analysis rows
//! through the run's own sink, as a resume hands it the rows it keeps, so
//! the tables come out as an unsharded run writes them, byte for byte, and
//! the datasets value for value and row group for row group; the derived
//! tables (`run::after::derived_tables`, the same function a run calls);
//! the final tables; and last `run.json` with `finished: true`. A merge
//! that stops on the way leaves a folder whose `run.json` says `finished:
//! false`; merging again with `--force` redoes it.
//!
//! **run.json** is an unsharded run's: no shard, `cases_total` every run,
//! with `wall_time_s` and `case_data_time_s` the sums over the shards (the
//! time the cases took, wherever they ran), `threads` the most any shard
//! used, `memory` the shard's with the highest estimated peak (each shard
//! ran on its own), and `merged_from` listing each shard's folder, shard,
//! wall time and threads.
//!
//! - [`shards`]: the shard folders read and checked, the study rebuilt, their
//!   tables read back, their case folders found and linked;
//! - [`parts`]: the Parquet parts of the shards' datasets found and packed.

mod parts;
mod shards;

use parts::*;
use shards::*;

use crate::files::tmp_name;
use crate::run::lock::FolderLock;
use crate::run::run_json::RunJson;
use crate::run::{after, folder, print, study_hash, ProgressMode, RESULTS_REVISION};
use crate::sink::{self, parquet as pq, Format, Resumed, SinkOptions};
use crate::{BadInput, ConfigArgs, RunArgs};
use anyhow::{anyhow, Context, Result};
use heligear_core::layout::{self, csv, SummarySchema};
use heligear_core::study::outcome::RunKey;
use heligear_core::study::{OutputFormat, Shard};
use heligear_core::{Config, Study};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::fs::{self, File};
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Sums a number over the shards' `run.json`s (`None` when one lacks it).
fn sum(shards: &[ShardFolder], pointer: &str) -> Option<f64> {
    shards
        .iter()
        .map(|s| s.run.pointer(pointer).and_then(Value::as_f64))
        .sum()
}

/// `heligear merge OUT DIR...`.
pub(crate) fn merge(out: &Path, dirs: &[PathBuf], force: bool) -> Result<ExitCode> {
    // The shard folders are only read (two merges of the same shards may
    // run at once); a shard being resumed says finished: false.
    let given: Vec<ShardFolder> = dirs.iter().map(|d| read_shard(d)).collect::<Result<_>>()?;
    for s in &given {
        if same_folder(out, &s.dir) {
            return Err(bad(format!(
                "{}: OUT is the shard folder {} itself; merge into a new folder",
                out.display(),
                s.dir.display()
            )));
        }
    }
    let shards = check_set(given)?;
    let (config, study) = rebuild(&shards[0])?;
    let resumed = read_tables(&shards, &study)?;
    let format = match shards[0].format() {
        "parquet" => OutputFormat::Parquet,
        _ => OutputFormat::Csv,
    };
    let summary_only = shards[0].summary_only();
    let hash = shards[0].hash.clone();
    // Each shard's finished runs with data, in case order, and where their
    // data lies: every file checked before OUT is touched.
    let with_data: Vec<Vec<String>> = shards
        .iter()
        .map(|s| {
            let range = s.shard.range(study.case_count());
            resumed
                .summary
                .iter()
                .filter(|(k, r)| range.contains(&k.case) && r.is_ok())
                .map(|(_, r)| r.name.clone())
                .collect()
        })
        .collect();
    let mut datasets: Vec<(&str, Vec<Located>)> = Vec::new();
    let keys = layout::keys_by_name(&study);
    // A run's checksum of its part in `table`.
    let sums_of = |table: &str, name: &str| -> Option<u32> {
        let i = pq::TABLES.iter().position(|t| *t == table)?;
        keys.get(name)
            .and_then(|k| resumed.files.get(k))
            .map(|f| f[i])
    };
    if !summary_only {
        for (s, names) in shards.iter().zip(&with_data) {
            if format == OutputFormat::Csv {
                for name in names {
                    let sums = keys.get(name).and_then(|k| resumed.files.get(k)).copied();
                    check_case_folder(
                        &s.dir.join(layout::CASES_DIR).join(name),
                        s.shard,
                        &study,
                        sums,
                    )?;
                }
            }
        }
        if format == OutputFormat::Parquet {
            for table in pq::TABLES {
                let located = shards
                    .iter()
                    .zip(&with_data)
                    .map(|(s, names)| locate_parts(s, table, names, &sums_of))
                    .collect::<Result<_>>()?;
                datasets.push((table, located));
            }
        }
    }

    if out.exists() && !out.is_dir() {
        return Err(bad(format!(
            "{}: OUT is a file, not a folder; give a folder (it is created if missing)",
            out.display()
        )));
    }
    let _lock = FolderLock::take(out)?;
    let entries = fs::read_dir(out)
        .with_context(|| format!("reading {}", out.display()))?
        .flatten()
        .filter(|e| e.file_name() != crate::run::lock::LOCK_FILE)
        .count();
    if entries > 0 && !force {
        return Err(bad(format!(
            "{}: OUT is not empty; pass --force to replace heligear's files in it, or give another folder",
            out.display()
        )));
    }
    folder::prepare_fresh(out, force)?;

    // run.json first, unfinished: the folder is heligear's (a --force
    // merge can replace it) and does not look finished until the end.
    let run_args = RunArgs {
        config: ConfigArgs {
            config: PathBuf::from(study.source_name.clone()),
            set: Vec::new(),
            confine_data_files: false,
        },
        out: Some(out.to_path_buf()),
        jobs: None,
        summary_only,
        force,
        resume: None,
        plot: false,
        progress: ProgressMode::Off,
        data_format: Some(format),
        shard: None,
    };
    let runs = RunKey::all(&study).len();
    let mut run_json = RunJson::new(out, &config, &study, &hash, runs, &run_args, format);
    let threads = shards
        .iter()
        .filter_map(|s| s.run.get("threads").and_then(Value::as_u64))
        .max();
    if let Some(t) = threads {
        run_json.set("threads", t.into());
    }
    let memory = shards
        .iter()
        .filter_map(|s| s.run.get("memory"))
        .max_by(|a, b| {
            let peak = |m: &Value| m["estimated_peak_bytes"].as_f64().unwrap_or(0.0);
            peak(a).total_cmp(&peak(b))
        });
    if let Some(m) = memory {
        run_json.set("memory", m.clone());
    }
    run_json.set(
        "merged_from",
        shards
            .iter()
            .map(|s| {
                serde_json::json!({
                    "folder": s.dir.display().to_string(),
                    "shard": s.shard.to_string(),
                    "wall_time_s": s.run.get("wall_time_s"),
                    "threads": s.run.get("threads"),
                })
            })
            .collect(),
    );
    run_json.write(false, 0, None)?;

    // The case data, before the tables that mark the runs finished.
    if !summary_only && format == OutputFormat::Csv {
        let cases = out.join(layout::CASES_DIR);
        fs::create_dir_all(&cases).with_context(|| format!("creating {}", cases.display()))?;
        for (s, names) in shards.iter().zip(&with_data) {
            for name in names {
                link_case(&s.dir.join(layout::CASES_DIR).join(name), &cases.join(name))?;
            }
        }
    }
    for (table, located) in &datasets {
        pack_dataset(out, table, located)?;
    }

    // The tables through the run's sink, handed every row as a resume
    // hands it the rows it keeps.
    let records = resumed.summary.clone();
    let mut sink = sink::open(
        Format::from(format),
        out,
        &study,
        resumed,
        SinkOptions {
            case_files: !summary_only,
            config_hash: hash.clone(),
        },
    )?;
    let unfinished = || {
        format!(
            "the merge into {} did not finish (its run.json says finished: false); merge again with --force",
            out.display()
        )
    };
    // The derived tables before the final ones: a folder with summary.csv
    // has them.
    after::derived_tables(&config, &study, None, None, &records, &mut *sink)
        .with_context(unfinished)?;
    let records = sink.finish().with_context(unfinished)?;
    let wall = sum(&shards, "/wall_time_s");
    if let (Some(tables), Some(writing)) = (
        sum(&shards, "/case_data_time_s/tables"),
        sum(&shards, "/case_data_time_s/writing"),
    ) {
        run_json.set(
            "case_data_time_s",
            serde_json::json!({"tables": tables, "writing": writing}),
        );
    }
    run_json
        .write(true, records.len(), wall)
        .with_context(unfinished)?;
    print::print_summary(&study, &records, out, wall.unwrap_or(0.0))?;
    let cases = match records.len() {
        1 => "1 case".to_string(),
        n => format!("{n} cases"),
    };
    println!(
        "merged {} shards ({cases}) into {}",
        shards.len(),
        out.display()
    );
    let failed = records.values().filter(|r| !r.is_ok()).count();
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}
