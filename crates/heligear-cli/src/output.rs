//! Running a study into an output folder: streaming, atomic, resumable.
//!
//! Layout of a folder:
//! - `run.json`: version, config hash, resolved config and parameters,
//!   `finished` (false until the last case is written), wall time;
//! - `summary.partial.csv` while the sweep runs: one flushed row per finished
//!   case, in completion order;
//! - `summary.csv` when it has finished: every row in case order (written to a
//!   temporary name and renamed), the partial file removed;
//! - `cases/<case>/timeseries.csv` and `spectrum.csv` (unless
//!   `--summary-only`), each case folder written under a temporary name and
//!   renamed when complete;
//! - for continuation sweeps, `final_states.partial.csv` (then
//!   `final_states.csv`): the state each run ended in, which its successor on
//!   the branch starts from, so that a resumed chain continues exactly.
//!
//! A case is finished when its summary row is in the file with its newline;
//! its analysis row (and final state) are written before it. Anything else
//! (a row cut by a kill, a `.NAME.tmp` file or folder) is not finished and is
//! redone by `--resume`, which refuses a folder started with a different
//! resolved config (the hash in `run.json`) or with a different
//! `--summary-only`, before touching any file in it.
//!
//! Faults, and what they leave:
//! - SIGKILL or power loss of the process: the finished cases; resumable;
//! - Ctrl-C: the cases in flight finish, `run.json` says `finished: false`,
//!   exit code 130; resumable (a second Ctrl-C exits at once, as a kill);
//! - a diverged case: a summary row with its status (where and when it
//!   diverged) and empty metrics, the sweep goes on, exit code 1;
//! - a full disk or an unwritable folder: the run stops after the cases in
//!   flight, the error names the path and the OS reason, the finished cases
//!   stay, exit code 1 (an environment fault, not bad input, at the start as
//!   well as midway); resumable once there is room.

use crate::{load, BadInput, RunArgs};
use anyhow::{anyhow, Context, Result};
use heligear_core::analysis;
use heligear_core::continuation::{
    self, summary_header_with_branch, summary_row_with_branch, Branch, BranchCase,
};
use heligear_core::simulate::{simulate_from, Channel, InitialState, Simulation, STANDARD_GRAVITY};
use heligear_core::sweep::{
    for_each_case, for_each_case_summary, metrics, summary_header, summary_metrics, summary_row,
};
use heligear_core::{Case, Config, Study};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Bytes of per-case output beyond which a sweep asks for `--force`.
const MAX_OUTPUT_BYTES: f64 = 50e9;
/// RK4 steps (all cases) beyond which a sweep asks for `--force`.
const MAX_TOTAL_STEPS: f64 = 1e12;
/// Memory for the records of the cases in flight beyond which a sweep asks for `--force`.
const MAX_MEMORY_BYTES: f64 = 16e9;
/// Bytes a simulation keeps per recorded sample: time, five accelerations,
/// mesh force, deflection, transmission error, two angular accelerations.
const RECORD_BYTES_PER_SAMPLE: f64 = 11.0 * 8.0;

/// Revision of the numbers heligear writes: raised whenever a change moves
/// any result, even in the last digit, so that a sweep is never resumed with
/// rows from two revisions. 2: online summary measures and the excitation
/// table from one angle table.
const RESULTS_REVISION: u64 = 2;

/// Exit code after Ctrl-C (128 + SIGINT).
const INTERRUPTED: u8 = 130;

/// One run of a study: a case, or a case on a continuation branch.
#[derive(Debug, Clone)]
pub struct Job<'a> {
    /// Ordering key of its summary row.
    pub key: usize,
    /// The case (named for its folder): the study's own, or a renamed copy
    /// for a continuation branch.
    pub case: Cow<'a, Case>,
    /// The continuation branch, when there is one.
    pub branch: Option<Branch>,
}

/// What a finished run leaves for an observer (the report).
pub type Observer<'a> = &'a (dyn Fn(&Job, &Simulation) + Sync);

/// An append-only CSV streamed during the run and rewritten in key order at the end.
struct Stream {
    partial: PathBuf,
    finished: PathBuf,
    header: String,
    file: Mutex<Appender>,
    rows: Mutex<BTreeMap<usize, String>>,
}

/// The open partial file, the length of its whole rows, and whether a write
/// has failed (after which nothing more is appended: a row glued to a cut one
/// would read as a finished case).
struct Appender {
    file: File,
    len: u64,
    failed: bool,
}

impl Stream {
    /// Starts `NAME.partial.csv` afresh with `rows` (those kept from an
    /// interrupted run, or none): written to a temporary name and renamed, so
    /// that appends start after whole rows.
    fn open(
        dir: &Path,
        name: &str,
        header: String,
        rows: BTreeMap<usize, String>,
    ) -> Result<Stream> {
        let partial = dir.join(format!("{name}.partial.csv"));
        let finished = dir.join(format!("{name}.csv"));
        let mut text = format!("{header}\n");
        for r in rows.values() {
            text.push_str(r);
        }
        atomic_write(&partial, text.as_bytes())?;
        let file = OpenOptions::new()
            .append(true)
            .open(&partial)
            .with_context(|| format!("opening {}", partial.display()))?;
        Ok(Stream {
            partial,
            finished,
            header,
            file: Mutex::new(Appender {
                file,
                len: text.len() as u64,
                failed: false,
            }),
            rows: Mutex::new(rows),
        })
    }

    fn push(&self, key: usize, row: String) -> Result<()> {
        let mut a = self.file.lock().unwrap_or_else(|p| p.into_inner());
        if a.failed {
            return Err(anyhow!(
                "{}: an earlier write failed; nothing more is appended",
                self.partial.display()
            ));
        }
        if let Err(e) = a
            .file
            .write_all(row.as_bytes())
            .and_then(|_| a.file.flush())
        {
            a.failed = true;
            // Cut off any part of the row that made it (a full disk accepts a
            // prefix); a resume skips a cut row anyway.
            let len = a.len;
            let _ = a.file.set_len(len);
            return Err(anyhow!(e).context(format!("writing {}", self.partial.display())));
        }
        a.len += row.len() as u64;
        drop(a);
        self.rows
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key, row);
        Ok(())
    }

    fn len(&self) -> usize {
        self.rows.lock().unwrap_or_else(|p| p.into_inner()).len()
    }

    fn finish(self) -> Result<BTreeMap<usize, String>> {
        let rows = self.rows.into_inner().unwrap_or_else(|p| p.into_inner());
        let mut text = String::with_capacity(rows.len() * 600);
        text.push_str(&self.header);
        text.push('\n');
        for row in rows.values() {
            text.push_str(row);
        }
        durable_write(&self.finished, text.as_bytes())?;
        let _ = fs::remove_file(&self.partial);
        Ok(rows)
    }
}

/// The jobs of a study in summary order.
pub fn jobs(study: &Study) -> (Vec<Job<'_>>, Option<Vec<Vec<BranchCase>>>) {
    match continuation::chains(study) {
        Some(chains) => {
            let mut jobs: Vec<Job> = chains
                .iter()
                .flatten()
                .map(|r| Job {
                    key: r.key,
                    case: Cow::Owned(r.case.clone()),
                    branch: Some(r.branch),
                })
                .collect();
            jobs.sort_by_key(|j| j.key);
            (jobs, Some(chains))
        }
        None => (
            study
                .cases
                .iter()
                .map(|c| Job {
                    key: c.index,
                    case: Cow::Borrowed(c),
                    branch: None,
                })
                .collect(),
            None,
        ),
    }
}

/// Runs a study into its folder; returns the exit code and the folder.
pub fn run_observed(
    args: &RunArgs,
    sweep: bool,
    observer: Option<Observer>,
) -> Result<(ExitCode, PathBuf)> {
    let started = Instant::now();
    let mut config = load(&args.config)?;
    if !sweep {
        let mut t = config.table().clone();
        t.remove("sweep");
        t.remove("continuation");
        config = Config::from_table(t, config.source_name());
    }
    let study = config
        .study_with_threads(args.jobs)
        .map_err(BadInput::from)?;
    let dir = output_dir(args, &study);
    // The summary path keeps no samples; an observer needs the full records.
    check_size(&study, args, args.summary_only && observer.is_none())?;
    let hash = study_hash(&study);
    let (jobs, chains) = jobs(&study);
    let header = if chains.is_some() {
        summary_header_with_branch(&study.sweep_paths).join(",")
    } else {
        summary_header(&study.sweep_paths).join(",")
    };
    let analysis_header =
        "case,periodicity,impact,separation_fraction,backside_fraction".to_string();

    let states_header = format!("case,{}", STATE_NAMES.join(","));

    let (mut done_rows, mut done_analysis, mut done_states) =
        (BTreeMap::new(), BTreeMap::new(), BTreeMap::new());
    // Continuation runs already finished, with the state each ended in.
    let mut resumed_states: BTreeMap<usize, Option<[f64; 10]>> = BTreeMap::new();
    if let Some(resume) = &args.resume {
        // Every check comes before the first change to the folder.
        check_resumable(resume, &hash, args.summary_only)?;
        let names: BTreeMap<&str, usize> =
            jobs.iter().map(|j| (j.case.name.as_str(), j.key)).collect();
        done_rows = read_rows(resume, "summary", &header, &names)?;
        done_analysis = read_rows(resume, "analysis", &analysis_header, &names)?;
        done_analysis.retain(|k, _| done_rows.contains_key(k));
        done_rows.retain(|k, _| done_analysis.contains_key(k));
        if let Some(chains) = &chains {
            done_states = read_rows(resume, "final_states", &states_header, &names)?;
            resumed_states = finished_prefixes(chains, &done_rows, &done_states);
            done_rows.retain(|k, _| resumed_states.contains_key(k));
            done_analysis.retain(|k, _| resumed_states.contains_key(k));
            done_states.retain(|k, _| resumed_states.contains_key(k));
        }
        remove_temporaries(resume);
    } else {
        prepare_fresh(&dir, args.force)?;
    }
    fs::create_dir_all(&dir)
        .with_context(|| format!("creating output folder {}", dir.display()))?;
    let mut run_json = RunJson::new(&dir, &config, &study, &hash, jobs.len(), args);
    run_json.write(false, done_rows.len(), None)?;
    let summary = Stream::open(&dir, "summary", header, done_rows)?;
    let analysis = Stream::open(&dir, "analysis", analysis_header, done_analysis)?;
    let states = match &chains {
        Some(_) => Some(Stream::open(
            &dir,
            "final_states",
            states_header,
            done_states,
        )?),
        None => None,
    };
    let finished: std::collections::BTreeSet<usize> =
        summary.rows.lock().unwrap().keys().copied().collect();
    if args.resume.is_some() {
        eprintln!(
            "resuming {}: {} of {} cases already finished",
            dir.display(),
            finished.len(),
            jobs.len()
        );
    }
    // A finished run's summary files now live on in the partial ones, and
    // come back when the run finishes again.
    for name in ["summary", "analysis", "final_states"] {
        let _ = fs::remove_file(dir.join(format!("{name}.csv")));
    }

    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C exits at once.
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(INTERRUPTED as i32);
            }
        });
    }
    let io_error: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    let progress = Progress::new(jobs.len() - finished.len());
    let write_cases = !args.summary_only;
    let out = &study.output;
    // One finished case, from the full path (a Simulation) or the
    // summary-only path (a Summary): the rows are the same bytes either way.
    // `state` is the final state of a continuation run (None when it failed).
    let record = |job: &Job, row: String, arow: String, state: Option<&[f64; 10]>| {
        // The final state and analysis row first: a summary row is the mark
        // of a finished case.
        let state = match &states {
            Some(states) => states.push(job.key, state_row(&job.case.name, state)),
            None => Ok(()),
        };
        if let Err(e) = state
            .and_then(|_| analysis.push(job.key, arow))
            .and_then(|_| summary.push(job.key, row))
        {
            record_io(&io_error, &stop, e);
            return;
        }
        progress.tick();
    };
    let analysis_row = |job: &Job, poincare: &[[f64; 10]], sep: f64, back: f64| {
        let period = analysis::classify_period(poincare);
        let impact = analysis::classify_impact(sep, back);
        format!("{},{period},{impact},{sep:e},{back:e}\n", job.case.name)
    };
    let failed_rows = |job: &Job, e: &heligear_core::SimulationError| {
        (
            row_for(job, &e.to_string(), None),
            format!("{},,,,\n", job.case.name),
        )
    };
    let handle = |job: &Job, result: Result<Simulation, heligear_core::SimulationError>| {
        let (row, arow) = match &result {
            Ok(sim) => {
                if let Some(obs) = observer {
                    obs(job, sim);
                }
                if write_cases {
                    if let Err(e) = write_case(
                        &dir,
                        &job.case,
                        sim,
                        out.timeseries_mesh_periods,
                        out.spectrum_max_order,
                    ) {
                        record_io(&io_error, &stop, e);
                        return;
                    }
                }
                (
                    row_for(job, "ok", Some(&metrics(sim))),
                    analysis_row(
                        job,
                        &sim.poincare,
                        sim.separation_fraction,
                        sim.backside_fraction,
                    ),
                )
            }
            Err(e) => failed_rows(job, e),
        };
        record(job, row, arow, result.as_ref().ok().map(|s| &s.final_state));
    };
    let handle_summary =
        |job: &Job, result: Result<heligear_core::Summary, heligear_core::SimulationError>| {
            let (row, arow) = match &result {
                Ok(s) => (
                    row_for(job, "ok", Some(&summary_metrics(s))),
                    analysis_row(job, &s.poincare, s.separation_fraction, s.backside_fraction),
                ),
                Err(e) => failed_rows(job, e),
            };
            record(job, row, arow, None);
        };
    match &chains {
        Some(chains) => {
            let by_key: BTreeMap<usize, &Job> = jobs.iter().map(|j| (j.key, j)).collect();
            let done = |r: &BranchCase, result| handle(by_key[&r.key], result);
            if resumed_states.is_empty() {
                continuation::run_chains(chains, args.jobs, Some(&stop), &|_| false, done)
            } else {
                run_chains_resumed(chains, args.jobs, &stop, &resumed_states, done)
            }
            .context("starting the worker threads")?;
        }
        None => {
            // A fresh run uses the study's cases as they are; a resumed one
            // copies those still to do.
            let todo: Cow<[Case]> = if finished.is_empty() {
                Cow::Borrowed(&study.cases)
            } else {
                Cow::Owned(
                    study
                        .cases
                        .iter()
                        .filter(|c| !finished.contains(&c.index))
                        .cloned()
                        .collect(),
                )
            };
            let by_key: BTreeMap<usize, &Job> = jobs.iter().map(|j| (j.key, j)).collect();
            if args.summary_only && observer.is_none() {
                // Memory per case independent of the record's length.
                for_each_case_summary(&todo, args.jobs, Some(&stop), |case, result| {
                    handle_summary(by_key[&case.index], result)
                })
                .context("starting the worker threads")?;
            } else {
                for_each_case(&todo, args.jobs, Some(&stop), |case, result| {
                    handle(by_key[&case.index], result)
                })
                .context("starting the worker threads")?;
            }
        }
    }
    progress.finish();

    let done = summary.len();
    if let Some(e) = io_error.into_inner().unwrap() {
        let _ = run_json.write(false, done, None);
        return Err(e.context(format!(
            "the sweep stopped after {done} of {} cases; the finished ones are kept in {} (resume with: {})",
            jobs.len(),
            dir.display(),
            resume_command(args, sweep, &dir)
        )));
    }
    if done < jobs.len() {
        run_json.write(false, done, None)?;
        eprintln!(
            "interrupted: {done} of {} cases finished and kept in {}; resume with: {}",
            jobs.len(),
            dir.display(),
            resume_command(args, sweep, &dir)
        );
        return Ok((ExitCode::from(INTERRUPTED), dir));
    }
    let unfinished = || {
        format!(
            "all {} cases ran and are kept in {}, but the run could not be marked finished (resume with: {})",
            jobs.len(),
            dir.display(),
            resume_command(args, sweep, &dir)
        )
    };
    // summary.csv last: its presence means the others are complete.
    if let Some(states) = states {
        states.finish().with_context(unfinished)?;
    }
    analysis.finish().with_context(unfinished)?;
    let rows = summary.finish().with_context(unfinished)?;
    let wall = started.elapsed().as_secs_f64();
    run_json
        .write(true, rows.len(), Some(wall))
        .with_context(unfinished)?;
    print_summary(&study, &rows, &dir, wall, chains.is_some())?;
    let header_fields = if chains.is_some() {
        summary_header_with_branch(&study.sweep_paths)
    } else {
        summary_header(&study.sweep_paths)
    };
    if let Some(line) = crate::nonlinear::post_process(&dir, &study, &header_fields, &rows)? {
        println!("{line}");
    }
    let failed = rows.values().filter(|r| !row_ok(r)).count();
    Ok((
        if failed > 0 {
            ExitCode::from(1)
        } else {
            ExitCode::SUCCESS
        },
        dir,
    ))
}

fn row_for(job: &Job, status: &str, metrics: Option<&[f64]>) -> String {
    match job.branch {
        Some(branch) => summary_row_with_branch(
            &BranchCase {
                key: job.key,
                case: job.case.clone().into_owned(),
                branch,
            },
            status,
            metrics,
        ),
        None => summary_row(&job.case, status, metrics),
    }
}

fn row_ok(row: &str) -> bool {
    row.split(',').nth(1) == Some("ok")
}

fn record_io(slot: &Mutex<Option<anyhow::Error>>, stop: &AtomicBool, e: anyhow::Error) {
    stop.store(true, Ordering::SeqCst);
    let mut s = slot.lock().unwrap();
    if s.is_none() {
        *s = Some(e);
    }
}

fn output_dir(args: &RunArgs, study: &Study) -> PathBuf {
    if let Some(r) = &args.resume {
        return r.clone();
    }
    if let Some(o) = &args.out {
        return o.clone();
    }
    if let Some(d) = &study.output.directory {
        return PathBuf::from(d);
    }
    let stem = args
        .config
        .config
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "heligear".into());
    PathBuf::from("results").join(stem)
}

fn check_size(study: &Study, args: &RunArgs, summary_path: bool) -> Result<()> {
    if args.force {
        return Ok(());
    }
    let mut steps = 0.0;
    let mut bytes = 0.0;
    // Each worker integrates a batch of LANES cases (one run at a time on a
    // continuation chain) and keeps their whole records until they are written.
    let threads = args.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let lanes = if study.continuation.is_some() {
        1
    } else {
        heligear_core::batch::LANES
    };
    let in_flight = study.cases.len().min(threads * lanes) as f64;
    // The summary path (not continuation's) keeps no samples: one mesh
    // period of the folded record per channel, the mesh-order basis and the
    // Poincaré section.
    let summary_path = summary_path && study.continuation.is_none();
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

/// Files heligear writes into an output folder.
const OWN_FILES: [&str; 10] = [
    "summary.csv",
    "summary.partial.csv",
    "analysis.csv",
    "analysis.partial.csv",
    "final_states.csv",
    "final_states.partial.csv",
    "run.json",
    "cases",
    "jumps.csv",
    "hysteresis.csv",
];

fn prepare_fresh(dir: &Path, force: bool) -> Result<()> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e.count(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(anyhow!(e).context(format!("reading output folder {}", dir.display())))
        }
    };
    if entries == 0 {
        return Ok(());
    }
    if !force {
        return Err(BadInput(format!(
            "{}: the output folder is not empty; pass --force to replace heligear's files in it, --resume to finish an interrupted sweep, or --out to choose another folder",
            dir.display()
        ))
        .into());
    }
    for name in OWN_FILES.iter().chain(["plots", "report.md"].iter()) {
        let p = dir.join(name);
        if p.is_dir() {
            fs::remove_dir_all(&p).with_context(|| format!("removing {}", p.display()))?;
        } else if p.exists() {
            fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    Ok(())
}

/// Refuses to resume a folder that is not a heligear run of this config.
fn check_resumable(dir: &Path, hash: &str, summary_only: bool) -> Result<()> {
    let run_json = dir.join("run.json");
    let text = fs::read_to_string(&run_json)
        .map_err(|e| BadInput(format!("{}: cannot resume: {e}", run_json.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        BadInput(format!(
            "{}: cannot resume: not a heligear run.json ({e})",
            run_json.display()
        ))
    })?;
    let revision = v
        .get("results_revision")
        .and_then(|r| r.as_u64())
        .unwrap_or(0);
    if revision != RESULTS_REVISION {
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was written by a heligear whose numbers differ in the last digits (results revision {revision}, this one {RESULTS_REVISION}); rerun it without --resume, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    let old = v.get("config_hash").and_then(|h| h.as_str()).unwrap_or("");
    if old != hash {
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was started with a different config (hash {old}, this config {hash}); give the same config and --set overrides, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    let was = v
        .get("summary_only")
        .and_then(|b| b.as_bool())
        .unwrap_or(false);
    if was != summary_only {
        let (then, now) = if was {
            ("with --summary-only", "without it")
        } else {
            ("without --summary-only", "with it")
        };
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was started {then} and is resumed {now}; give the same option, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    Ok(())
}

/// The whole rows of `NAME.partial.csv` (or `NAME.csv` of a finished run) by
/// job key. A row cut by an interruption (no newline, or fewer fields than
/// the header) or naming no case of this study is left out: its case runs
/// again.
fn read_rows(
    dir: &Path,
    name: &str,
    header: &str,
    names: &BTreeMap<&str, usize>,
) -> Result<BTreeMap<usize, String>> {
    let mut rows = BTreeMap::new();
    let mut source = dir.join(format!("{name}.partial.csv"));
    if !source.exists() {
        source = dir.join(format!("{name}.csv"));
    }
    let text = match fs::read(&source) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(rows),
        Err(e) => {
            return Err(anyhow!(e).context(format!("cannot resume: reading {}", source.display())))
        }
    };
    let mut lines = text.split_inclusive('\n');
    match lines.next() {
        Some(first) if first.trim_end_matches('\n') == header => {}
        // A header cut by the interruption: no row was written after it.
        Some(first) if !first.ends_with('\n') && header.starts_with(first) => return Ok(rows),
        None => return Ok(rows),
        Some(_) => {
            return Err(BadInput(format!(
                "{}: cannot resume: its columns are not the ones this config gives; use a new --out folder",
                source.display()
            ))
            .into())
        }
    }
    let width = split_csv(header).len();
    for line in lines {
        if !line.ends_with('\n') {
            continue;
        }
        let fields = split_csv(line.trim_end_matches('\n'));
        if fields.len() != width || fields.get(1).is_some_and(|f| f.is_empty()) && width > 2 {
            continue;
        }
        if let Some(&k) = names.get(fields[0].as_str()) {
            rows.insert(k, line.to_string());
        }
    }
    Ok(rows)
}

/// Names of the state entries in `final_states.csv`.
const STATE_NAMES: [&str; 10] = [
    "y_p_m", "y_g_m", "z_p_m", "z_g_m", "x_m", "y_p_m_s", "y_g_m_s", "z_p_m_s", "z_g_m_s", "x_m_s",
];

/// A row of `final_states.csv`: the state in shortest round-trip form (so
/// that a resumed successor starts from the same doubles), empty after a
/// failed run.
fn state_row(case: &str, state: Option<&[f64; 10]>) -> String {
    let mut row = case.to_string();
    for k in 0..10 {
        row.push(',');
        if let Some(s) = state {
            row.push_str(&format!("{:e}", s[k]));
        }
    }
    row.push('\n');
    row
}

fn parse_state(row: &str) -> Option<Option<[f64; 10]>> {
    let fields = split_csv(row.trim_end_matches('\n'));
    if fields[1..].iter().all(|f| f.is_empty()) {
        return Some(None);
    }
    let mut s = [0.0; 10];
    for (k, f) in fields[1..].iter().enumerate() {
        s[k] = f.parse().ok()?;
    }
    Some(Some(s))
}

/// The runs of each continuation chain that a resume can skip: the chain's
/// finished prefix (a chain runs in order, so an interruption leaves one),
/// each with the state its successor starts from (none after a failed run,
/// as in an uninterrupted chain).
fn finished_prefixes(
    chains: &[Vec<BranchCase>],
    rows: &BTreeMap<usize, String>,
    states: &BTreeMap<usize, String>,
) -> BTreeMap<usize, Option<[f64; 10]>> {
    let mut out = BTreeMap::new();
    for chain in chains {
        for run in chain {
            let Some(row) = rows.get(&run.key) else { break };
            let Some(state) = states.get(&run.key).and_then(|s| parse_state(s)) else {
                break;
            };
            if row_ok(row) != state.is_some() {
                break;
            }
            out.insert(run.key, state);
        }
    }
    out
}

/// Runs continuation chains whose finished prefixes are known: those runs
/// are skipped and the next one starts from the state the last one ended in,
/// as [`continuation::run_chains`] would have started it.
fn run_chains_resumed<F>(
    chains: &[Vec<BranchCase>],
    threads: Option<usize>,
    stop: &AtomicBool,
    finished: &BTreeMap<usize, Option<[f64; 10]>>,
    done: F,
) -> std::result::Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(&BranchCase, Result<Simulation, heligear_core::SimulationError>) + Sync,
{
    use rayon::prelude::*;
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        builder = builder.num_threads(n.max(1));
    }
    builder.build()?.install(|| {
        chains.par_iter().with_max_len(1).for_each(|chain| {
            let mut previous: Option<[f64; 10]> = None;
            for run in chain {
                if stop.load(Ordering::SeqCst) {
                    return;
                }
                if let Some(state) = finished.get(&run.key) {
                    previous = *state;
                    continue;
                }
                let start = previous.map_or(InitialState::StaticEquilibrium, InitialState::Given);
                let result = simulate_from(&run.case.pair, &run.case.solver, start);
                previous = result.as_ref().ok().map(|s| s.final_state);
                done(run, result);
            }
        })
    });
    Ok(())
}

/// Removes what an interrupted run left under temporary names (`.NAME.tmp`).
fn remove_temporaries(dir: &Path) {
    for folder in [dir.to_path_buf(), dir.join("cases")] {
        let Ok(entries) = fs::read_dir(&folder) else {
            continue;
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.ends_with(".tmp") {
                let p = e.path();
                let _ = if p.is_dir() {
                    fs::remove_dir_all(&p)
                } else {
                    fs::remove_file(&p)
                };
            }
        }
    }
}

/// The command that resumes this run, as the user would type it.
fn resume_command(args: &RunArgs, sweep: bool, dir: &Path) -> String {
    let mut words = vec![
        "heligear".to_string(),
        if sweep { "sweep" } else { "simulate" }.to_string(),
        shell_word(&args.config.config.display().to_string()),
    ];
    for s in &args.config.set {
        words.push("--set".into());
        words.push(shell_word(s));
    }
    if args.summary_only {
        words.push("--summary-only".into());
    }
    words.push("--resume".into());
    words.push(shell_word(&dir.display().to_string()));
    words.join(" ")
}

fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// FNV-1a (64 bit) of the resolved study: the cases, the continuation and
/// the output settings that shape the case files (not the folder name).
/// Stable across runs and platforms.
pub fn study_hash(study: &Study) -> String {
    /// FNV-1a over the bytes written, so that the JSON of a large study is
    /// hashed as it is serialised, never held in memory.
    struct Fnv(u64);
    impl Write for Fnv {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            for b in buf {
                self.0 ^= *b as u64;
                self.0 = self.0.wrapping_mul(0x100000001b3);
            }
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut h = Fnv(0xcbf29ce484222325);
    let _ = serde_json::to_writer(
        &mut h,
        &(
            &study.cases,
            &study.continuation,
            study.output.timeseries_mesh_periods,
            study.output.spectrum_max_order,
        ),
    );
    format!("{:016x}", h.0)
}

/// `run.json`: what was run (the config, its hash, the derived parameters
/// of the base case, the cases) and how far it got. The fixed part is built
/// once per run; each write fills in the progress.
struct RunJson {
    path: PathBuf,
    value: serde_json::Value,
}

impl RunJson {
    fn new(
        dir: &Path,
        config: &Config,
        study: &Study,
        hash: &str,
        total: usize,
        args: &RunArgs,
    ) -> Self {
        let base = &study.cases[0];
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
            "cases_finished": 0,
            "finished": false,
            "summary_only": args.summary_only,
            "threads": args.jobs.unwrap_or_else(rayon::current_num_threads),
            "wall_time_s": null,
            "parameters": heligear_core::derived::parameter_report(base),
            "cases": study.cases.iter().map(|c| serde_json::json!({"name": c.name, "values": c.values, "step_note": c.step_note})).collect::<Vec<_>>(),
        });
        RunJson {
            path: dir.join("run.json"),
            value,
        }
    }

    /// Writes the progress; a finished run's file is flushed to the disk.
    fn write(&mut self, finished: bool, done: usize, wall: Option<f64>) -> Result<()> {
        self.value["finished"] = finished.into();
        self.value["cases_finished"] = done.into();
        self.value["wall_time_s"] = wall.into();
        let text = serde_json::to_string_pretty(&self.value)?;
        if finished {
            durable_write(&self.path, text.as_bytes())
        } else {
            atomic_write(&self.path, text.as_bytes())
        }
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename, so that
/// `path` holds either its old or its new content, never a part, whatever
/// happens to the process. Not flushed to the disk (see [`durable_write`]):
/// a killed process loses nothing the kernel has accepted.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    write_via_temporary(path, bytes, false)
}

/// [`atomic_write`] with the content flushed to the disk (fsync) before the
/// rename makes it visible: for the finished summary files and run.json, so
/// that after a crash of the machine a visible file is a complete one. Each
/// flush costs about 0.3 ms on the project's machines.
pub fn durable_write(path: &Path, bytes: &[u8]) -> Result<()> {
    write_via_temporary(path, bytes, true)
}

fn write_via_temporary(path: &Path, bytes: &[u8], durable: bool) -> Result<()> {
    let tmp = tmp_name(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.sync_all()?;
        }
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(anyhow!(e).context(format!("writing {}", path.display())));
    }
    Ok(())
}

fn tmp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

fn write_case(
    dir: &Path,
    case: &Case,
    sim: &Simulation,
    ts_periods: usize,
    max_order: usize,
) -> Result<()> {
    let cases = dir.join("cases");
    fs::create_dir_all(&cases).with_context(|| format!("creating {}", cases.display()))?;
    let final_dir = cases.join(&case.name);
    let tmp = cases.join(format!(".{}.tmp", case.name));
    let result = (|| -> std::io::Result<()> {
        if tmp.exists() {
            fs::remove_dir_all(&tmp)?;
        }
        fs::create_dir(&tmp)?;
        // Each file is built in memory with a shortest round-trip float
        // formatter (zmij: the digits of ryu, exponents written e+16, about twice as
        // fast) and written in one call: formatting dominates the cost of
        // the case files. The rename below makes the folder appear whole; no
        // fsync, since a killed process loses nothing the kernel has
        // accepted.
        let mut b = Vec::with_capacity(1 << 20);
        b.extend_from_slice(b"time_s,pinion_y_m_s2,gear_y_m_s2,pinion_z_m_s2,gear_z_m_s2,torsional_m_s2,mesh_force_n,mesh_deflection_m,transmission_error_m,pinion_angular_acceleration_rad_s2,gear_angular_acceleration_rad_s2\n");
        let n = sim.time.len();
        let keep = (ts_periods.min(sim.recorded_mesh_periods) * sim.steps_per_mesh_period).min(n);
        let mut f = zmij::Buffer::new();
        let mut put = |b: &mut Vec<u8>, v: f64, sep: u8| {
            b.extend_from_slice(f.format(v).as_bytes());
            b.push(sep);
        };
        for i in n - keep..n {
            put(&mut b, sim.time[i], b',');
            for c in Channel::ALL {
                put(&mut b, sim.channel(c)[i], b',');
            }
            put(&mut b, sim.mesh_force[i], b',');
            put(&mut b, sim.mesh_deflection[i], b',');
            put(&mut b, sim.transmission_error[i], b',');
            put(&mut b, sim.pinion_angular_acceleration[i], b',');
            put(&mut b, sim.gear_angular_acceleration[i], b'\n');
        }
        fs::write(tmp.join("timeseries.csv"), &b)?;
        b.clear();
        // Only the written bins are formed (the transform is whole).
        let spectra: Vec<_> = Channel::ALL
            .iter()
            .map(|&c| sim.spectrum_to_order(c, max_order as f64))
            .collect();
        b.extend_from_slice(b"frequency_hz,mesh_order");
        for c in Channel::ALL {
            b.extend_from_slice(format!(",{}_g", c.name()).as_bytes());
        }
        b.push(b'\n');
        let bins = (max_order * sim.recorded_mesh_periods + 1).min(spectra[0].amplitude.len());
        for k in 0..bins {
            put(&mut b, spectra[0].frequency_hz[k], b',');
            put(&mut b, k as f64 / sim.recorded_mesh_periods as f64, b',');
            for (j, s) in spectra.iter().enumerate() {
                put(
                    &mut b,
                    s.amplitude[k] / STANDARD_GRAVITY,
                    if j + 1 == spectra.len() { b'\n' } else { b',' },
                );
            }
        }
        fs::write(tmp.join("spectrum.csv"), &b)?;
        b.clear();
        b.extend_from_slice(
            b"mesh_period,y_p_m,y_g_m,z_p_m,z_g_m,x_m,y_p_m_s,y_g_m_s,z_p_m_s,z_g_m_s,x_m_s\n",
        );
        for (k, p) in sim.poincare.iter().enumerate() {
            b.extend_from_slice(k.to_string().as_bytes());
            b.push(b',');
            for (j, v) in p.iter().enumerate() {
                put(&mut b, *v, if j + 1 == p.len() { b'\n' } else { b',' });
            }
        }
        fs::write(tmp.join("poincare.csv"), &b)?;
        if final_dir.exists() {
            fs::remove_dir_all(&final_dir)?;
        }
        fs::rename(&tmp, &final_dir)
    })();
    if let Err(e) = result {
        let _ = fs::remove_dir_all(&tmp);
        return Err(anyhow!(e).context(format!("writing case files in {}", final_dir.display())));
    }
    Ok(())
}

/// Rows of the summary table printed at the end of a run, at most.
const SHOWN_ROWS: usize = 40;

fn print_summary(
    study: &Study,
    rows: &BTreeMap<usize, String>,
    dir: &Path,
    wall: f64,
    branches: bool,
) -> Result<()> {
    let names = if branches {
        summary_header_with_branch(&study.sweep_paths)
    } else {
        summary_header(&study.sweep_paths)
    };
    let off = usize::from(branches);
    let col = |n: &str| names.iter().position(|x| x == n);
    let picks = [
        "torsional_rms_g",
        "torsional_mesh1_g",
        "pinion_y_rms_g",
        "pinion_z_rms_g",
        "separation_fraction",
    ];
    let mut out = std::io::stdout().lock();
    let mut head = format!("{:<14}", "case");
    for p in &study.sweep_paths {
        head.push_str(&format!(" {:>18}", p));
    }
    for p in picks {
        head.push_str(&format!(" {:>19}", p));
    }
    head.push_str("  status");
    writeln!(out, "{head}")?;
    // A long sweep shows its first and last rows and its first 40 failed
    // cases; summary.csv has them all.
    let mut failed_shown = 0;
    let mut shown = |i: usize, row: &str| {
        let edge = rows.len() <= SHOWN_ROWS || i < SHOWN_ROWS - 5 || i >= rows.len() - 5;
        let failure = !edge && !row_ok(row) && failed_shown < SHOWN_ROWS;
        failed_shown += usize::from(failure);
        edge || failure
    };
    let mut hidden = 0;
    for (i, row) in rows.values().enumerate() {
        if !shown(i, row) {
            hidden += 1;
            continue;
        }
        if hidden > 0 {
            writeln!(out, "... {hidden} more rows in summary.csv")?;
            hidden = 0;
        }
        let f = split_csv(row.trim_end());
        let mut line = format!("{:<14}", f[0]);
        for k in 0..study.sweep_paths.len() {
            line.push_str(&format!(" {:>18}", f[2 + off + k]));
        }
        for p in picks {
            let v = col(p)
                .and_then(|i| f.get(i))
                .and_then(|s| s.parse::<f64>().ok());
            line.push_str(&match v {
                Some(v) => format!(" {:>19.6}", v),
                None => format!(" {:>19}", "-"),
            });
        }
        line.push_str(&format!("  {}", f[1]));
        writeln!(out, "{line}")?;
    }
    writeln!(
        out,
        "{} cases in {:.2} s; results in {}",
        rows.len(),
        wall,
        dir.display()
    )?;
    Ok(())
}

/// Splits one CSV line (quoted fields allowed).
pub fn split_csv(line: &str) -> Vec<String> {
    if !line.contains('"') {
        return line.split(',').map(str::to_string).collect();
    }
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A progress line on stderr when it is a terminal; silent otherwise.
struct Progress {
    total: usize,
    done: AtomicUsize,
    start: Instant,
    enabled: bool,
}

impl Progress {
    fn new(total: usize) -> Self {
        Progress {
            total,
            done: AtomicUsize::new(0),
            start: Instant::now(),
            enabled: std::io::stderr().is_terminal() && total > 1,
        }
    }

    fn tick(&self) {
        let done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
        if !self.enabled {
            return;
        }
        let t = self.start.elapsed().as_secs_f64();
        let rate = done as f64 / t.max(1e-9);
        let left = (self.total - done) as f64 / rate;
        let width = 30;
        let filled = width * done / self.total.max(1);
        eprint!(
            "\r[{}{}] {done}/{} cases, {rate:.1} cases/s, {left:.0} s left   ",
            "#".repeat(filled),
            " ".repeat(width - filled),
            self.total
        );
    }

    fn finish(&self) {
        if self.enabled && self.done.load(Ordering::SeqCst) > 0 {
            eprintln!();
        }
    }
}
