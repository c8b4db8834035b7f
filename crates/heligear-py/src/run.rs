//! Running a study with the GIL released: the core's
//! [`run`](heligear_core::study::sweep::run), the very call the CLI makes,
//! with Ctrl-C checked while it goes on.

use crate::errors::{config_error, memory_limit_error, warn_study, HeligearError};
use heligear_core::layout::{csv, SummaryRecord, SummarySchema};
use heligear_core::measures::spectrum::Spectrum;
use heligear_core::measures::Metrics;
use heligear_core::memory::human_bytes;
use heligear_core::study::footprint::Keep;
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::study::report::{parameter_report, ParameterReport};
use heligear_core::study::sweep::{self, RunOptions};
use heligear_core::{
    Config as CoreConfig, ConfigError as CoreConfigError, Simulation, SimulationError, Study,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::sync::Mutex;
use std::time::Duration;

/// How often a thread waiting for a run attaches to check for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// A finished simulation with everything a Result shows, computed on the
/// worker thread.
pub(crate) struct Finished {
    pub(crate) sim: Simulation,
    pub(crate) spectra: Vec<Spectrum>,
    pub(crate) amplitudes: Vec<[f64; 6]>,
    /// With per-tooth errors, per channel the shaft-order amplitudes, m/s^2.
    pub(crate) shaft_amplitudes: Option<Vec<[f64; 8]>>,
    pub(crate) report: ParameterReport,
}

impl Finished {
    fn new(study: &Study, case: usize, sim: Simulation) -> Self {
        let spectra = (0..sim.map.channels.len())
            .map(|c| sim.spectrum(c))
            .collect();
        let all = sim.all_amplitudes();
        let shaft_amplitudes = all.iter().map(|a| a.shaft_orders).collect();
        let amplitudes = all
            .iter()
            .map(|a| {
                [
                    a.mean,
                    a.rms,
                    a.peak,
                    a.mesh_orders[0],
                    a.mesh_orders[1],
                    a.mesh_orders[2],
                ]
            })
            .collect();
        Finished {
            sim,
            spectra,
            amplitudes,
            shaft_amplitudes,
            report: parameter_report(&study.case(case), &study.report(case)),
        }
    }
}

/// One case's outcome: the summary row (with its newline), its metrics and
/// either the finished simulation (when kept) or the error.
pub(crate) struct CaseOutcome {
    pub(crate) row: String,
    pub(crate) metrics: Option<Vec<f64>>,
    /// The metrics as the sweep analysis reads them.
    pub(crate) summary: Option<Metrics>,
    pub(crate) result: Result<Option<Box<Finished>>, SimulationError>,
}

enum RunFailure {
    Config(CoreConfigError),
    /// Ctrl-C (an exception from a signal handler) while the study was
    /// planned.
    Interrupted(PyErr),
    /// The study needs more memory than is available: (message, needed,
    /// available).
    Memory(String, f64, f64),
    Threads(String),
    /// A range of cases that the study does not have.
    Cases(String),
}

/// A validated study and the outcome of each of its runs, in summary
/// order (a continuation's up branch, then its down branch).
pub(crate) struct Run {
    pub(crate) study: Arc<Study>,
    pub(crate) outcomes: Vec<(RunKey, CaseOutcome)>,
}

/// Runs `work` with the GIL released on a worker thread, while this thread
/// attaches every 50 ms to check for Ctrl-C (any exception from a signal
/// handler). On a signal, `work`'s stop flag is raised, and once `work`
/// returns the exception is raised in its place.
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let (value, interrupt) = py.detach(|| {
        let stop = AtomicBool::new(false);
        let mut interrupt: Option<PyErr> = None;
        let value = std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let worker = s.spawn(|| {
                let v = work(&stop);
                drop(tx);
                v
            });
            // The worker drops `tx` when it is done (or panics).
            while let Err(RecvTimeoutError::Timeout) = rx.recv_timeout(SIGNAL_POLL) {
                if interrupt.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        stop.store(true, Ordering::SeqCst);
                        interrupt = Some(e);
                    }
                }
            }
            match worker.join() {
                Ok(v) => v,
                Err(panic) => std::panic::resume_unwind(panic),
            }
        });
        (value, interrupt)
    });
    match interrupt {
        Some(e) => Err(e),
        None => Ok(value),
    }
}

/// `work` (a validation, given the stop flag) with the GIL released and
/// Ctrl-C watched ([`interruptible`]): the signal stops it before its next
/// block of cases and is raised; a config fault is raised as ConfigError.
pub(crate) fn planned<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<T, CoreConfigError> + Send,
) -> PyResult<T> {
    interruptible(py, work)?.map_err(|e| config_error(py, &e))
}

/// Validates `config` and runs every case with the GIL released, through
/// the core's study run (`keep`: the full simulations are kept; without it,
/// the summary path, with the same metrics to the bit). `cases`: only the
/// cases of these indices, each exactly as in the whole study (a plain
/// sweep or a Monte Carlo plan; a continuation runs its chains whole).
/// Ctrl-C (any exception from a signal handler) skips the cases not
/// started and is raised once those in flight stop (within a mesh period).
pub(crate) fn run_study(
    py: Python<'_>,
    config: CoreConfig,
    jobs: Option<usize>,
    keep: bool,
    cases: Option<Range<usize>>,
) -> PyResult<Run> {
    run_study_of(py, config, jobs, keep, cases, false)
}

/// The studies built for runs of parts of a study (the chunks of a
/// distributed one), by config text, source name and folder: a worker runs
/// many chunks of one study and builds it once.
static STUDIES: Mutex<Vec<(StudyKey, Arc<Study>)>> = Mutex::new(Vec::new());
/// How many built studies are kept.
const STUDIES_KEPT: usize = 2;
type StudyKey = (String, String, Option<PathBuf>);

/// The validated study of `config`; with `reuse`, the one already built for
/// the same config text, source name and folder, when there is one (the
/// data files a config names are read when it is first built).
pub(crate) fn study_of(
    py: Python<'_>,
    config: CoreConfig,
    jobs: Option<usize>,
    reuse: bool,
) -> PyResult<Arc<Study>> {
    build_study(py, config, jobs, reuse).map_err(|f| failure(py, f))
}

fn build_study(
    py: Python<'_>,
    config: CoreConfig,
    jobs: Option<usize>,
    reuse: bool,
) -> Result<Arc<Study>, RunFailure> {
    let key: StudyKey = (
        config.to_toml_string(),
        config.source_name().to_string(),
        config.base_dir().map(Path::to_path_buf),
    );
    let kept = || STUDIES.lock().unwrap_or_else(|p| p.into_inner());
    if reuse {
        if let Some((_, s)) = kept().iter().find(|(k, _)| *k == key) {
            return Ok(Arc::clone(s));
        }
    }
    let study = interruptible(py, |stop| config.study_until(jobs, Some(stop)))
        .map_err(RunFailure::Interrupted)?
        .map_err(RunFailure::Config)?;
    let study = Arc::new(study);
    if reuse {
        let mut kept = kept();
        kept.retain(|(k, _)| *k != key);
        if kept.len() >= STUDIES_KEPT {
            kept.remove(0);
        }
        kept.push((key, Arc::clone(&study)));
    }
    Ok(study)
}

/// [`run_study`] of a chunk of a distributed run when `chunk`: only the
/// cases of `cases` are validated (the client validated the whole study
/// before it split it), so that a worker makes no case but its chunk's.
pub(crate) fn run_study_of(
    py: Python<'_>,
    config: CoreConfig,
    jobs: Option<usize>,
    keep: bool,
    cases: Option<Range<usize>>,
    chunk: bool,
) -> PyResult<Run> {
    let built = match (&cases, chunk) {
        (Some(r), true) => {
            let r = r.clone();
            let made = py.detach(move || config.study_of(r, jobs));
            Arc::new(made.map_err(|e| config_error(py, &e))?)
        }
        _ => build_study(py, config, jobs, false).map_err(|f| failure(py, f))?,
    };
    let range = cases.clone();
    let result = py.detach(move || -> Result<Arc<Study>, RunFailure> {
        let study = built;
        if let Some(r) = &range {
            check_cases(&study, r).map_err(RunFailure::Cases)?;
        }
        // The memory check comes before any allocation of a record.
        let keep_as = if keep { Keep::All } else { Keep::Summary };
        let need = study.memory_estimate_of(
            range.clone().unwrap_or(0..study.case_count()),
            jobs,
            keep_as,
        );
        if let Some((available, what)) = heligear_core::memory::available_bytes() {
            if need.bytes > available {
                return Err(RunFailure::Memory(
                    format!(
                        "{}: the run needs about {} of memory at its peak ({} records kept, {} threads), and {what} is {}; record fewer mesh periods, use fewer steps per mesh period, or keep only the summaries (keep_results=False)",
                        study.source_name,
                        human_bytes(need.bytes),
                        need.in_flight,
                        need.threads,
                        human_bytes(available),
                    ),
                    need.bytes,
                    available,
                ));
            }
        }
        Ok(study)
    });
    let study = result.map_err(|f| failure(py, f))?;
    warn_study(py, &study)?;
    let schema = SummarySchema::of(&study);
    let slots: Mutex<BTreeMap<RunKey, CaseOutcome>> = Mutex::new(BTreeMap::new());
    let pool = interruptible(py, |stop| {
        let options = RunOptions {
            threads: jobs,
            stop: Some(stop),
            keep_records: keep,
            cases: cases.clone(),
        };
        let record = |outcome: Outcome| {
            let row = csv::summary_line(&schema, &SummaryRecord::of(&study, &outcome));
            let case = CaseOutcome {
                row,
                metrics: outcome.metrics().map(|m| m.values()),
                summary: outcome.metrics().cloned(),
                result: outcome.result.map(|m| {
                    m.record
                        .map(|sim| Box::new(Finished::new(&study, outcome.key.case, sim)))
                }),
            };
            slots
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .insert(outcome.key, case);
        };
        sweep::run(&study, &Default::default(), &options, record)
    })?;
    pool.map_err(|e| failure(py, RunFailure::Threads(e.to_string())))?;
    let outcomes: Vec<(RunKey, CaseOutcome)> = slots
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .collect();
    let expected = match &cases {
        Some(r) => r.len(),
        None => RunKey::all(&study).len(),
    };
    if outcomes.len() != expected {
        return Err(failure(
            py,
            RunFailure::Threads("a case was not run".into()),
        ));
    }
    Ok(Run { study, outcomes })
}

fn failure(py: Python<'_>, f: RunFailure) -> PyErr {
    match f {
        RunFailure::Config(e) => config_error(py, &e),
        RunFailure::Interrupted(e) => e,
        RunFailure::Memory(m, needed, available) => {
            memory_limit_error(py, m, needed, Some(available))
        }
        RunFailure::Threads(m) => HeligearError::new_err(format!("running the cases: {m}")),
        RunFailure::Cases(m) => PyValueError::new_err(m),
    }
}

/// Whether `range` selects cases of `study` that run on their own: indices
/// within its cases, of a study without `[continuation]` (whose chains run
/// whole).
fn check_cases(study: &Study, range: &Range<usize>) -> Result<(), String> {
    let n = study.case_count();
    if study.continuation.is_some() {
        return Err(format!(
            "{}: cases= selects cases of a sweep or a Monte Carlo plan; a [continuation] study runs its chains whole (run it without cases=)",
            study.source_name
        ));
    }
    if range.start > range.end || range.end > n {
        return Err(format!(
            "{}: cases=range({}, {}) is not within the study's {n} cases (range(0, {n}) is all of them)",
            study.source_name, range.start, range.end
        ));
    }
    Ok(())
}

/// The `jobs` argument: a number of threads, None or 0 for one per core.
/// More than the bound of threads per core are not started: a
/// RuntimeWarning names what is used instead.
pub(crate) fn jobs_arg(py: Python<'_>, jobs: Option<i64>) -> PyResult<Option<usize>> {
    match jobs {
        None | Some(0) => Ok(None),
        Some(n) if n >= 1 => {
            let n = usize::try_from(n).unwrap_or(usize::MAX);
            if let Some(note) = heligear_core::pool::clamp_note(Some(n)) {
                let c = std::ffi::CString::new(note).unwrap_or_default();
                PyErr::warn(
                    py,
                    &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
                    &c,
                    1,
                )?;
            }
            Ok(Some(heligear_core::pool::thread_count(Some(n))))
        }
        Some(n) => Err(PyValueError::new_err(format!(
            "jobs must be a number of threads, or 0 or None for one per core; got {n}"
        ))),
    }
}
