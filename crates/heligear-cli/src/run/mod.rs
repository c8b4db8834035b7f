//! Running a study into an output folder: streaming, atomic, resumable.
//!
//! The run knows no file format: it validates the study, checks its size,
//! prepares or reads back the folder, runs the study through the core
//! ([`heligear_core::study::sweep::run`]) and hands each typed outcome to a
//! [`Sink`](crate::sink::Sink). The layout of the folder is in
//! [`heligear_core::layout`]; the CSV tables and case files in
//! [`crate::sink`].
//!
//! A run is finished when its summary row is in the partial table with its
//! newline. Anything else (a row cut by a kill, a `.NAME.tmp` file or
//! folder) is not finished and is redone by `--resume`, which refuses a
//! folder started with a different resolved config (the hash in `run.json`)
//! or with a different `--summary-only`, before touching any file in it.
//!
//! Faults, and what they leave:
//! - SIGKILL or power loss of the process: the finished runs; resumable;
//! - Ctrl-C, SIGTERM (a batch scheduler's time limit) or SIGHUP: the runs
//!   in flight stop within a mesh period and are dropped, `run.json` says
//!   `finished: false`, exit code 128 + the signal (130, 143, 129), the
//!   resume command printed; resumable (a second signal exits at once, as
//!   a kill);
//! - a diverged case: a summary row with its status (where and when it
//!   diverged) and empty metrics, the sweep goes on, exit code 1;
//! - a full disk or an unwritable folder: the run stops after the runs in
//!   flight, the error names the path and the OS reason, the finished runs
//!   stay, exit code 1 (an environment fault, not bad input, at the start as
//!   well as midway); resumable once there is room.
//!
//! **Shards.** `--shard K/N` runs the K-th of N contiguous slices of the
//! study's cases ([`heligear_core::study::Shard`]) into its own folder: the
//! same tables, holding that slice's runs under their own names, and a
//! `run.json` with the whole study's config and hash, the shard, and the
//! slice's run count as its total. The tables derived from every run
//! (jumps, hysteresis) are left to `heligear merge` (the `merge` module),
//! which combines the N finished folders into the whole run's. A shard is
//! resumed with the same `--shard`; a continuation, whose chains run from
//! one case to the next, is not sharded.

pub(crate) mod after;
pub(crate) mod folder;
mod interrupt;
pub(crate) mod lock;
pub(crate) use progress::ProgressMode;
pub(crate) mod print;
mod progress;
pub(crate) mod run_json;
mod size;

use crate::sink::{self, Format, Resumed, SinkOptions};
use crate::{load, BadInput, RunArgs};
use anyhow::{Context, Result};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::study::sweep::{self, Finished, RunOptions};
use heligear_core::Study;
use std::fs;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

pub use run_json::study_hash;

/// Revision of the numbers heligear writes: raised whenever a change moves
/// any result, even in the last digit, so that a sweep is never resumed with
/// rows from two revisions. 2: online summary measures and the excitation
/// table from one angle table. 3: the static transmission error under load
/// measured from the flanks touching (without the clearance).
pub(crate) const RESULTS_REVISION: u64 = 3;

/// What a finished run leaves for an observer (the report): each outcome,
/// with its record.
pub type Observer<'a> = &'a (dyn Fn(&Study, &Outcome) + Sync);

/// Runs a study into its folder; returns the exit code and the folder.
/// `sweep` false runs the config's base case alone (`simulate`).
pub fn run_observed(
    args: &RunArgs,
    sweep: bool,
    observer: Option<Observer>,
) -> Result<(ExitCode, PathBuf)> {
    let started = Instant::now();
    if let Some(note) = heligear_core::pool::clamp_note(args.jobs) {
        eprintln!("note: {note}");
    }
    let mut config = load(&args.config)?;
    if !sweep {
        config = config.single_case();
    }
    let study = config
        .study_with_threads(args.jobs)
        .map_err(BadInput::from)?;
    print::warnings(&study);
    // The case indices this run covers: a shard's slice, or every case.
    let cases = match args.shard {
        Some(shard) if study.continuation.is_some() => {
            return Err(BadInput(format!(
                "{}: continuation: --shard {shard} slices the cases of a study, and a continuation study runs each chain from one case to the next on one thread, so its cases cannot be run apart; run it without --shard",
                study.source_name
            ))
            .into())
        }
        Some(shard) => shard.range(study.case_count()),
        None => 0..study.case_count(),
    };
    let dir = folder::output_dir(args, &study);
    // The summary path keeps no samples; case files and an observer need
    // the full records.
    let case_files = !args.summary_only;
    let keep_records = case_files || observer.is_some();

    let format = args.data_format.unwrap_or(study.output.format);
    let size = size::check_size(&study, &cases, args, !keep_records, format)?;
    let hash = study_hash(&study);
    let in_slice = |k: &RunKey| cases.contains(&k.case);
    let total = RunKey::all(&study).iter().filter(|k| in_slice(k)).count();

    if dir.exists() && !dir.is_dir() {
        return Err(BadInput(format!(
            "{}: the output path is a file, not a folder; give --out a folder (it is created if missing)",
            dir.display()
        ))
        .into());
    }
    // Held until the run returns: no other run writes this folder meanwhile
    // (a folder to resume that does not exist is refused below).
    let _lock = if args.resume.is_some() && !dir.is_dir() {
        None
    } else {
        Some(lock::FolderLock::take(&dir)?)
    };
    let (resumed, dropped) = match &args.resume {
        Some(resume) => {
            // Every check comes before the first change to the folder.
            folder::check_resumable(resume, &hash, args.summary_only, format, args.shard)?;
            folder::check_case_folders(resume, &study)?;
            let mut back = folder::read_back(resume, &study, case_files, format)?;
            folder::remove_temporaries(resume, &study);
            // A shard keeps only its own runs (the folder holds no other
            // slice's rows unless edited by hand).
            let r = &mut back.resumed;
            r.summary.retain(|k, _| in_slice(k));
            r.analysis.retain(|k, _| in_slice(k));
            r.states.retain(|k, _| in_slice(k));
            (back.resumed, (back.redone, back.stray))
        }
        None => {
            folder::prepare_fresh(&dir, args.force)?;
            (Resumed::default(), (0, 0))
        }
    };
    fs::create_dir_all(&dir)
        .with_context(|| format!("creating output folder {}", dir.display()))?;
    let finished: Finished = resumed
        .summary
        .iter()
        .map(|(k, r)| {
            (
                *k,
                resumed
                    .states
                    .get(k)
                    .cloned()
                    .flatten()
                    .filter(|_| r.is_ok()),
            )
        })
        .collect();
    // Signals are watched before the run writes run.json and its tables:
    // one that comes while the folder is set up stops the run before its
    // first case, and the folder is left as an interrupted one.
    let stop = Arc::new(AtomicBool::new(false));
    let signal = interrupt::watch(stop.clone());
    let mut run_json = run_json::RunJson::new(&dir, &config, &study, &hash, total, args, format);
    if let Some(shard) = args.shard {
        run_json.set_shard(
            &config,
            shard,
            &cases,
            &folder::resume_command(args, sweep, &dir),
        );
    }
    run_json.set_memory(&size);
    run_json.write(false, finished.len(), None)?;
    if let Some(note) = size.output.and_then(|e| e.note(format, total)) {
        eprintln!("{note}");
    }
    let mut sink = sink::open(
        Format::from(format),
        &dir,
        &study,
        resumed,
        SinkOptions {
            case_files,
            config_hash: hash.clone(),
        },
    )?;
    if args.resume.is_some() {
        let (redone, stray) = dropped;
        let mut redone = match redone {
            0 => String::new(),
            1 => "; 1 finished case could not be kept (a row damaged, edited, duplicated, of other parameters, or missing its files) and is redone".to_string(),
            n => format!("; {n} finished cases could not be kept (a row damaged, edited, duplicated, of other parameters, or missing its files) and are redone"),
        };
        if stray > 0 {
            redone.push_str(&format!(
                "; {stray} rows naming no case of this config are left out"
            ));
        }
        eprintln!(
            "resuming {}: {} of {total} cases already finished{redone}",
            dir.display(),
            finished.len(),
        );
    }

    let io_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let progress = progress::Progress::new(total - finished.len(), args.progress);
    let options = RunOptions {
        threads: args.jobs,
        stop: Some(&stop),
        keep_records,
        cases: args.shard.map(|_| cases.clone()),
    };
    let sink_ref = &*sink;
    sweep::run(&study, &finished, &options, |outcome| {
        if let Some(obs) = observer {
            if outcome.result.is_ok() {
                obs(&study, &outcome);
            }
        }
        match sink_ref.record(&outcome) {
            Ok(()) => progress.tick(),
            Err(e) => {
                stop.store(true, Ordering::SeqCst);
                let mut slot = io_error.lock().unwrap_or_else(|p| p.into_inner());
                if slot.is_none() {
                    *slot = Some(e);
                }
            }
        }
    })
    .context("starting the worker threads")?;
    progress.finish();

    let done = sink.finished();
    let resume = || folder::resume_command(args, sweep, &dir);
    if let Some(e) = io_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        let _ = run_json.write(false, done, None);
        return Err(e.context(format!(
            "the sweep stopped after {done} of {total} cases; the finished ones are kept in {} (resume with: {})",
            dir.display(),
            resume()
        )));
    }
    if done < total {
        run_json.write(false, done, None)?;
        eprintln!(
            "interrupted{}: {done} of {total} cases finished and kept in {}; resume with: {}",
            signal.by(),
            dir.display(),
            resume()
        );
        return Ok((ExitCode::from(signal.exit_code()), dir));
    }
    let unfinished = || {
        format!(
            "all {total} cases ran and are kept in {}, but the run could not be marked finished (resume with: {})",
            dir.display(),
            resume()
        )
    };
    let records = sink.finish().with_context(unfinished)?;
    let wall = started.elapsed().as_secs_f64();
    print::print_summary(&study, &records, &dir, wall)?;
    match args.shard {
        // The jumps and bands lie along the whole sweep: the merge finds them.
        Some(shard) => print::shard_note(&study, shard, &cases, &dir),
        None => {
            let derived = after::derived_tables(
                &config,
                &study,
                args.jobs,
                Some(&stop),
                &records,
                &mut *sink,
            )
            .with_context(unfinished)?;
            if derived == after::Derived::Interrupted {
                run_json.write(false, records.len(), None)?;
                eprintln!(
                    "interrupted{} while the steep steps were bisected: all {total} cases finished and kept in {}, jumps.csv and hysteresis.csv not written; resume with: {}",
                    signal.by(),
                    dir.display(),
                    resume()
                );
                return Ok((ExitCode::from(signal.exit_code()), dir));
            }
        }
    }
    // Finished only once every table is written: a run stopped in the
    // derived tables is resumed like one stopped in its cases.
    run_json.set_data_time(sink.clock());
    run_json.set_measured_peak();
    run_json
        .write(true, records.len(), Some(wall))
        .with_context(unfinished)?;
    let failed = records.values().filter(|r| !r.is_ok()).count();
    Ok((
        if failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        },
        dir,
    ))
}
