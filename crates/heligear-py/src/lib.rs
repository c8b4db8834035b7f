//! # heligear-py
//!
//! Python bindings of `heligear-core`, built by maturin into the extension
//! module `heligear._heligear` (the package `heligear` re-exports it).
//!
//! The bindings hold no physics and no numbers of their own: configs are the
//! core's [`heligear_core::Config`], a run is the core's
//! [`for_each_case`] (the very call the CLI makes, so results agree with the
//! CLI to the last digit), summaries are the core's [`summary_row`] and
//! [`metrics`], parameters the core's [`parameter_report`]. What lives here
//! is conversion, in one place:
//!
//! - Python values to TOML values (`Config.from_dict`, `Config.set`), with
//!   every refusal a `ConfigError` that names the key;
//! - simulations to read-only numpy float64 arrays;
//! - core errors to `HeligearError` subclasses with the CLI's message;
//! - pickling of configs (TOML text and source name), results and sweeps.
//!
//! Every simulation and sweep runs with the GIL released; the waiting thread
//! attaches every 50 ms to let Ctrl-C stop a sweep between cases.

use heligear_core::derived::parameter_report;
use heligear_core::simulate::{Channel, Simulation};
use heligear_core::sweep::{
    for_each_case, for_each_case_summary, metric_names, metrics, summary_header, summary_metrics,
    summary_row,
};
use heligear_core::{Case, Config as CoreConfig, ConfigError as CoreConfigError, SimulationError};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyImportError, PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;
use std::time::Duration;
use toml::{Table, Value};

create_exception!(
    heligear,
    HeligearError,
    PyException,
    "Base class of every error heligear raises."
);
create_exception!(
    heligear,
    ConfigError,
    HeligearError,
    "A config that cannot be read, parsed, converted or validated.\n\n\
     The message is the CLI's (without its `error: ` prefix): source, dotted key, what was \
     expected and the offending value. `key` is the dotted key, or None when the error is \
     about the whole source."
);
create_exception!(
    heligear,
    IntegrationError,
    HeligearError,
    "A simulation that stopped before its end (it diverged).\n\n\
     The message is the status the CLI writes into summary.csv for the case. `time` is the \
     time of the failed check in s, `case` the case name."
);

/// A numpy float64 vector held by a Python object.
type Array1 = Py<PyArray1<f64>>;

/// How often a thread waiting for a run attaches to check for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Deepest nesting of lists and dicts `Config.from_dict` accepts (a
/// self-containing list would otherwise recurse without end).
const MAX_DEPTH: usize = 64;

/// Names of the non-acceleration series of a result, in storage order.
const SERIES: [&str; 6] = [
    "time",
    "mesh_force",
    "mesh_deflection",
    "transmission_error",
    "pinion_angular_acceleration",
    "gear_angular_acceleration",
];

/// Version of the state dicts used for pickling.
const STATE_FORMAT: i64 = 1;

// ---------------------------------------------------------------------------
// Errors

fn config_error(py: Python<'_>, e: &CoreConfigError) -> PyErr {
    let err = ConfigError::new_err(e.to_string());
    // Setting an attribute on a fresh exception instance cannot fail in practice.
    let _ = err.value(py).setattr("key", e.key());
    err
}

fn integration_error(py: Python<'_>, e: &SimulationError, case: &str) -> PyErr {
    let err = IntegrationError::new_err(e.to_string());
    let _ = err.value(py).setattr("time", e.time());
    let _ = err.value(py).setattr("case", case);
    err
}

fn invalid(source: &str, key: &str, value: String, message: String) -> CoreConfigError {
    CoreConfigError::Invalid {
        source_name: source.to_string(),
        key: key.to_string(),
        value,
        message,
    }
}

fn short_repr(obj: &Bound<'_, PyAny>) -> String {
    let s = obj
        .repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<unrepresentable>".into());
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s
    }
}

/// A string as Python's repr writes simple ones: 'text'.
fn py_str_repr(s: &str) -> String {
    format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

// ---------------------------------------------------------------------------
// Python values <-> TOML values

/// Converts a Python value into a TOML value; `key` (dotted, with `[i]` for
/// list items) and `source` name the value in messages.
fn to_toml(
    obj: &Bound<'_, PyAny>,
    key: &str,
    source: &str,
    depth: usize,
) -> Result<Value, CoreConfigError> {
    if depth > MAX_DEPTH {
        return Err(invalid(
            source,
            key,
            String::new(),
            format!("nested too deeply (more than {MAX_DEPTH} levels)"),
        ));
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(Value::Integer).map_err(|_| {
            invalid(
                source,
                key,
                short_repr(obj),
                "expected an integer that fits in 64 bits (TOML integers)".into(),
            )
        });
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Value::Float(f.value()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return s
            .to_str()
            .map(|s| Value::String(s.to_string()))
            .map_err(|_| {
                invalid(
                    source,
                    key,
                    short_repr(obj),
                    "expected text that is valid Unicode".into(),
                )
            });
    }
    if obj.is_none() {
        return Err(invalid(
            source,
            key,
            "None".into(),
            "expected a value (TOML has no null; leave the key out instead)".into(),
        ));
    }
    if let Ok(m) = obj.cast::<PyMapping>() {
        return mapping_to_table(m, key, source, depth).map(Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj
            .try_iter()
            .map_err(|_| unsupported(obj, key, source))?
            .enumerate()
        {
            let item = item.map_err(|_| unsupported(obj, key, source))?;
            items.push(to_toml(&item, &format!("{key}[{i}]"), source, depth + 1)?);
        }
        return Ok(Value::Array(items));
    }
    // numpy arrays and scalars (np.int64, np.float32, np.bool_ ...): their
    // Python equivalents via `tolist()` / `item()`.
    if obj.cast::<PyUntypedArray>().is_ok() {
        let list = obj
            .call_method0("tolist")
            .map_err(|_| unsupported(obj, key, source))?;
        return to_toml(&list, key, source, depth + 1);
    }
    if obj.hasattr("dtype").unwrap_or(false) && obj.hasattr("item").unwrap_or(false) {
        let item = obj
            .call_method0("item")
            .map_err(|_| unsupported(obj, key, source))?;
        if !item.is(obj) {
            return to_toml(&item, key, source, depth + 1);
        }
    }
    Err(unsupported(obj, key, source))
}

fn unsupported(obj: &Bound<'_, PyAny>, key: &str, source: &str) -> CoreConfigError {
    invalid(
        source,
        key,
        short_repr(obj),
        format!(
            "unsupported Python type `{}` (expected bool, int, float, str, a list or a dict)",
            type_name(obj)
        ),
    )
}

fn mapping_to_table(
    m: &Bound<'_, PyMapping>,
    key: &str,
    source: &str,
    depth: usize,
) -> Result<Table, CoreConfigError> {
    let items = m.items().map_err(|e| {
        invalid(
            source,
            key,
            String::new(),
            format!("cannot read the mapping: {e}"),
        )
    })?;
    let mut table = Table::new();
    for item in items.iter() {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract().map_err(|e| {
            invalid(
                source,
                key,
                String::new(),
                format!("cannot read the mapping: {e}"),
            )
        })?;
        let Ok(name) = k
            .cast::<PyString>()
            .map_err(|_| ())
            .and_then(|s| s.to_str().map(str::to_string).map_err(|_| ()))
        else {
            return Err(invalid(
                source,
                key,
                short_repr(&k),
                format!("table keys must be strings, not `{}`", type_name(&k)),
            ));
        };
        let child = if key.is_empty() {
            name.clone()
        } else {
            format!("{key}.{name}")
        };
        let value = to_toml(&v, &child, source, depth + 1)?;
        table.insert(name, value);
    }
    Ok(table)
}

fn from_toml<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => PyFloat::new(py, *f).into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for item in a {
                list.append(from_toml(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(t) => table_to_dict(py, t)?.into_any(),
    })
}

fn table_to_dict<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, from_toml(py, v)?)?;
    }
    Ok(d)
}

/// The value text of a number as the summary writes it, as f64.
fn number(text: &str) -> Option<f64> {
    let doc: Table = format!("v = {text}").parse().ok()?;
    match doc.get("v")? {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// A swept value as the summary row writes it (strings without their quotes).
fn summary_text(text: &str) -> String {
    text.trim_matches('"').to_string()
}

// ---------------------------------------------------------------------------
// Config

/// A heligear config: the TOML table of a file, text or dict, with any
/// overrides applied, and the source name used in every message.
///
/// Build one with `heligear.load_config(path)`, `Config.from_toml(text)` or
/// `Config.from_dict(d)`. Keys carry their units (`speed_rpm`,
/// `face_width_mm`, ...); MODEL.md and configs/baseline.toml document them.
/// Validation happens when the config is used (`validate`, `simulate`,
/// `sweep`, `params`), exactly as the CLI validates after its `--set`
/// overrides. Configs compare equal when their tables are equal, and pickle
/// as their TOML text and source name.
#[pyclass(module = "heligear", name = "Config")]
struct PyConfig {
    inner: CoreConfig,
}

impl PyConfig {
    fn single_case(&self) -> CoreConfig {
        without_sweep(&self.inner)
    }
}

/// The config the CLI's `simulate` and `params` run: no `[sweep]`, no `[continuation]`.
fn without_sweep(config: &CoreConfig) -> CoreConfig {
    let mut t = config.table().clone();
    t.remove("sweep");
    t.remove("continuation");
    CoreConfig::from_table(t, config.source_name())
}

fn split_path(path: &str) -> Option<Vec<&str>> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        None
    } else {
        Some(parts)
    }
}

#[pymethods]
impl PyConfig {
    /// Parses TOML text. `source_name` stands for the file name in messages.
    ///
    /// Raises ConfigError for invalid TOML or empty text.
    #[staticmethod]
    #[pyo3(signature = (text, source_name = "<string>"))]
    fn from_toml(py: Python<'_>, text: &str, source_name: &str) -> PyResult<Self> {
        CoreConfig::from_toml_str(text, source_name)
            .map(|inner| PyConfig { inner })
            .map_err(|e| config_error(py, &e))
    }

    /// Builds a config from a dict shaped like the TOML file (nested dicts for
    /// tables). Values may be bool, int, float, str, lists, dicts, numpy
    /// arrays and numpy scalars. `source_name` stands for the file name in
    /// messages.
    ///
    /// Raises ConfigError for any other type, None, integers beyond 64 bits,
    /// non-string keys or an empty dict. Ranges and unknown keys are checked
    /// when the config is used, with the CLI's messages.
    #[staticmethod]
    #[pyo3(signature = (d, source_name = "<dict>"))]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>, source_name: &str) -> PyResult<Self> {
        let Ok(m) = d.cast::<PyMapping>() else {
            let e = CoreConfigError::Parse {
                source_name: source_name.to_string(),
                message: format!(
                    "expected a dict of the config's tables, got `{}` {}",
                    type_name(d),
                    short_repr(d)
                ),
            };
            return Err(config_error(py, &e));
        };
        let table = mapping_to_table(m, "", source_name, 0).map_err(|e| config_error(py, &e))?;
        if table.is_empty() {
            // The same refusal as an empty file.
            let e = CoreConfig::from_toml_str("", source_name).err();
            if let Some(e) = e {
                return Err(config_error(py, &e));
            }
        }
        Ok(PyConfig {
            inner: CoreConfig::from_table(table, source_name),
        })
    }

    /// Where the config came from (a path, `<string>`, `<dict>` or the name given).
    #[getter]
    fn source_name(&self) -> String {
        self.inner.source_name().to_string()
    }

    /// Sets the value at a dotted path, creating tables on the way:
    /// `config.set("operating.speed_rpm", 3000)`.
    ///
    /// A str value is read exactly as the CLI reads the text after `=` in
    /// `--set PATH=VALUE`: as a TOML value when it is one (`"3000"`,
    /// `"[1, 2]"`, `"true"`), else as plain text (`"auto"`). Other values
    /// are converted as in `from_dict`. Raises ConfigError with the CLI's
    /// message for a malformed path; the value itself is validated when the
    /// config is used.
    fn set(&mut self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let result = if let Ok(text) = value.cast::<PyString>() {
            self.inner.set(path, text.to_str()?)
        } else {
            let v = to_toml(value, path, self.inner.source_name(), 0)
                .map_err(|e| config_error(py, &e))?;
            self.inner.set_value(path, v)
        };
        result.map_err(|e| config_error(py, &e))
    }

    /// The value at a dotted path, as a Python value (tables as dicts).
    ///
    /// Raises KeyError when the path is not in the config.
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let missing = || PyKeyError::new_err(path.to_string());
        let parts = split_path(path).ok_or_else(missing)?;
        let mut v = self.inner.table().get(parts[0]).ok_or_else(missing)?;
        for p in &parts[1..] {
            v = v.as_table().and_then(|t| t.get(*p)).ok_or_else(missing)?;
        }
        from_toml(py, v)
    }

    /// Removes the value at a dotted path (for example to give
    /// `mesh.damping_n_s_per_m` in place of `mesh.damping_ratio`).
    ///
    /// Raises KeyError when the path is not in the config.
    fn remove(&mut self, path: &str) -> PyResult<()> {
        let missing = || PyKeyError::new_err(path.to_string());
        let parts = split_path(path).ok_or_else(missing)?;
        let mut table = self.inner.table().clone();
        let mut t = &mut table;
        for p in &parts[..parts.len() - 1] {
            t = t
                .get_mut(*p)
                .and_then(Value::as_table_mut)
                .ok_or_else(missing)?;
        }
        t.remove(parts[parts.len() - 1]).ok_or_else(missing)?;
        self.inner = CoreConfig::from_table(table, self.inner.source_name());
        Ok(())
    }

    /// Validates every case of the config (its `[sweep]` expanded) as the
    /// CLI's `sweep` would, and returns the number of cases.
    ///
    /// Raises ConfigError with the CLI's message.
    fn validate(&self, py: Python<'_>) -> PyResult<usize> {
        let config = self.inner.clone();
        py.detach(move || config.study().map(|s| s.cases.len()))
            .map_err(|e| config_error(py, &e))
    }

    /// The config as TOML text.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The config as nested dicts (a copy: changing it leaves the config as it is).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_dict(py, self.inner.table())
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        PyConfig {
            inner: self.inner.clone(),
        }
    }

    fn __copy__(&self) -> Self {
        self.copy()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.copy()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    fn __repr__(&self) -> String {
        format!(
            "Config(source_name={})",
            py_str_repr(self.inner.source_name())
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, String))> {
        let restore = py
            .import("heligear._heligear")?
            .getattr("_config_from_state")?;
        Ok((
            restore,
            (
                self.inner.to_toml_string(),
                self.inner.source_name().to_string(),
            ),
        ))
    }
}

/// Unpickles a Config (its TOML text and source name).
#[pyfunction]
fn _config_from_state(py: Python<'_>, text: &str, source_name: &str) -> PyResult<PyConfig> {
    PyConfig::from_toml(py, text, source_name)
}

/// Reads a config file (TOML). Messages name the path as given, like the CLI's.
///
/// Raises ConfigError when the file cannot be read, is not UTF-8 or not TOML.
#[pyfunction]
fn load_config(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyConfig> {
    CoreConfig::from_path(&path)
        .map(|inner| PyConfig { inner })
        .map_err(|e| config_error(py, &e))
}

// ---------------------------------------------------------------------------
// Running cases

/// A finished simulation with everything a Result shows, computed on the
/// worker thread.
struct Finished {
    sim: Simulation,
    spectra: Vec<heligear_core::spectrum::Spectrum>,
    amplitudes: Vec<[f64; 6]>,
    report: heligear_core::derived::ParameterReport,
}

impl Finished {
    fn new(case: &Case, sim: Simulation) -> Self {
        let spectra = Channel::ALL.iter().map(|&c| sim.spectrum(c)).collect();
        let amplitudes = sim
            .all_amplitudes()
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
            report: parameter_report(case),
        }
    }
}

/// One case's outcome: the summary row (with its newline), its metrics and
/// either the finished simulation (when kept) or the error.
struct Outcome {
    row: String,
    metrics: Option<Vec<f64>>,
    result: Result<Option<Box<Finished>>, SimulationError>,
}

enum RunFailure {
    Config(CoreConfigError),
    Unsupported(String),
    Threads(String),
    Interrupted(PyErr),
}

/// A case's metrics and, when kept, its full result; or why it failed.
type Measured = Result<(Vec<f64>, Option<Box<Finished>>), SimulationError>;

struct Run {
    sweep_paths: Vec<String>,
    cases: Vec<Case>,
    outcomes: Vec<Outcome>,
}

/// Validates `config` and runs every case with the GIL released, through
/// the core's `for_each_case` (`keep`: the full simulations are kept) or
/// `for_each_case_summary` (metrics only), as the CLI does. Ctrl-C (any exception from a signal handler) skips the
/// cases not started and is raised once those in flight finish.
fn run_study(py: Python<'_>, config: CoreConfig, jobs: Option<usize>, keep: bool) -> PyResult<Run> {
    let result = py.detach(move || -> Result<Run, RunFailure> {
        let study = config
            .study_with_threads(jobs)
            .map_err(RunFailure::Config)?;
        if study.continuation.is_some() {
            return Err(RunFailure::Unsupported(format!(
                "{}: continuation sweeps are not available from Python yet; run them with the \
                 CLI, or remove the [continuation] table (config.remove(\"continuation\")) to run \
                 the cases independently",
                study.source_name
            )));
        }
        let cases = study.cases;
        let slots: Mutex<Vec<Option<Outcome>>> =
            Mutex::new((0..cases.len()).map(|_| None).collect());
        let stop = AtomicBool::new(false);
        let mut interrupt: Option<PyErr> = None;
        let pool = std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let worker = s.spawn(|| {
                // One finished case into its slot, in case order.
                let record = |case: &Case, result: Measured| {
                    let outcome = match result {
                        Ok((m, kept)) => Outcome {
                            row: summary_row(case, "ok", Some(&m)),
                            metrics: Some(m),
                            result: Ok(kept),
                        },
                        Err(e) => Outcome {
                            row: summary_row(case, &e.to_string(), None),
                            metrics: None,
                            result: Err(e),
                        },
                    };
                    let mut slots = slots.lock().unwrap_or_else(|p| p.into_inner());
                    if let Some(slot) = slots.get_mut(case.index) {
                        *slot = Some(outcome);
                    }
                };
                // Without kept results, the summary path: the same metrics to
                // the bit, without the time series in memory.
                let r = if keep {
                    for_each_case(&cases, jobs, Some(&stop), |case, result| {
                        let result = result
                            .map(|sim| (metrics(&sim), Some(Box::new(Finished::new(case, sim)))));
                        record(case, result)
                    })
                } else {
                    for_each_case_summary(&cases, jobs, Some(&stop), |case, result| {
                        let result = result.map(|summary| (summary_metrics(&summary), None));
                        record(case, result)
                    })
                };
                drop(tx);
                r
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
                Ok(r) => r,
                Err(panic) => std::panic::resume_unwind(panic),
            }
        });
        if let Some(e) = interrupt {
            return Err(RunFailure::Interrupted(e));
        }
        pool.map_err(|e| RunFailure::Threads(e.to_string()))?;
        let outcomes: Option<Vec<Outcome>> = slots
            .into_inner()
            .unwrap_or_else(|p| p.into_inner())
            .into_iter()
            .collect();
        let outcomes = outcomes.ok_or_else(|| RunFailure::Threads("a case was not run".into()))?;
        Ok(Run {
            sweep_paths: study.sweep_paths,
            cases,
            outcomes,
        })
    });
    result.map_err(|f| match f {
        RunFailure::Config(e) => config_error(py, &e),
        RunFailure::Unsupported(m) => HeligearError::new_err(m),
        RunFailure::Threads(m) => HeligearError::new_err(format!("running the cases: {m}")),
        RunFailure::Interrupted(e) => e,
    })
}

fn jobs_arg(jobs: Option<i64>) -> PyResult<Option<usize>> {
    match jobs {
        None => Ok(None),
        Some(n) if n >= 1 => Ok(Some(n as usize)),
        Some(n) => Err(PyValueError::new_err(format!(
            "jobs must be a positive number of threads (or None for all cores), got {n}"
        ))),
    }
}

// ---------------------------------------------------------------------------
// Result

fn frozen<'py, T>(arr: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    arr.as_any().getattr("flags")?.setattr("writeable", false)?;
    Ok(arr)
}

fn channel_index(channel: &str) -> PyResult<usize> {
    Channel::ALL
        .iter()
        .position(|c| c.name() == channel)
        .ok_or_else(|| {
            let names: Vec<&str> = Channel::ALL.iter().map(|c| c.name()).collect();
            PyValueError::new_err(format!(
                "unknown channel {}: expected one of {}",
                py_str_repr(channel),
                names.join(", ")
            ))
        })
}

/// The outcome of one simulated case: the recorded steady state as
/// read-only numpy float64 arrays, its summary and its parameters.
///
/// Arrays are shared, not copied, on every access; take `numpy.array(x)` for
/// a writable copy. Results pickle with all their arrays.
#[pyclass(module = "heligear", name = "Result", frozen)]
struct PyResult_ {
    case: String,
    values: Vec<(String, String)>,
    header: Vec<String>,
    row: String,
    metrics: Vec<f64>,
    mesh_frequency_hz: f64,
    steps_per_mesh_period: usize,
    recorded_mesh_periods: usize,
    separation_fraction: f64,
    backside_fraction: f64,
    series: Vec<Py<PyArray1<f64>>>,
    acceleration: Vec<Py<PyArray1<f64>>>,
    poincare: Py<PyArray2<f64>>,
    final_state: Py<PyArray1<f64>>,
    spectrum_frequency: Py<PyArray1<f64>>,
    spectrum_amplitude: Vec<Py<PyArray1<f64>>>,
    amplitudes: Vec<[f64; 6]>,
    parameters: Py<PyAny>,
}

impl PyResult_ {
    fn build(
        py: Python<'_>,
        case: &Case,
        header: &[String],
        row: String,
        metrics: Vec<f64>,
        f: Finished,
    ) -> PyResult<Self> {
        let Finished {
            sim,
            spectra,
            amplitudes,
            report,
        } = f;
        let arr = |v: Vec<f64>| -> PyResult<Py<PyArray1<f64>>> {
            Ok(frozen(PyArray1::from_vec(py, v))?.unbind())
        };
        let n_poincare = sim.poincare.len();
        let flat: Vec<f64> = sim.poincare.iter().flatten().copied().collect();
        let poincare = frozen(PyArray1::from_vec(py, flat).reshape([n_poincare, 10])?)?.unbind();
        let mut spectrum_frequency = None;
        let mut spectrum_amplitude = Vec::with_capacity(spectra.len());
        for s in spectra {
            if spectrum_frequency.is_none() {
                spectrum_frequency = Some(arr(s.frequency_hz)?);
            }
            spectrum_amplitude.push(arr(s.amplitude)?);
        }
        let parameters = pythonize::pythonize(py, &report)
            .map_err(|e| HeligearError::new_err(e.to_string()))?
            .unbind();
        let [a0, a1, a2, a3, a4] = sim.acceleration;
        Ok(PyResult_ {
            case: case.name.clone(),
            values: case.values.clone(),
            header: header.to_vec(),
            row,
            metrics,
            mesh_frequency_hz: sim.mesh_frequency_hz,
            steps_per_mesh_period: sim.steps_per_mesh_period,
            recorded_mesh_periods: sim.recorded_mesh_periods,
            separation_fraction: sim.separation_fraction,
            backside_fraction: sim.backside_fraction,
            series: vec![
                arr(sim.time)?,
                arr(sim.mesh_force)?,
                arr(sim.mesh_deflection)?,
                arr(sim.transmission_error)?,
                arr(sim.pinion_angular_acceleration)?,
                arr(sim.gear_angular_acceleration)?,
            ],
            acceleration: vec![arr(a0)?, arr(a1)?, arr(a2)?, arr(a3)?, arr(a4)?],
            poincare,
            final_state: arr(sim.final_state.to_vec())?,
            spectrum_frequency: spectrum_frequency
                .ok_or_else(|| HeligearError::new_err("no spectrum"))?,
            spectrum_amplitude,
            amplitudes,
            parameters,
        })
    }

    fn series_at(&self, py: Python<'_>, i: usize) -> Py<PyArray1<f64>> {
        self.series[i].clone_ref(py)
    }

    fn summary_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(
            py,
            &self.header,
            &self.case,
            "ok",
            &self.values,
            Some(&self.metrics),
        )
    }
}

fn summary_dict<'py>(
    py: Python<'py>,
    header: &[String],
    case: &str,
    status: &str,
    values: &[(String, String)],
    metrics: Option<&[f64]>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(&header[0], case)?;
    d.set_item(&header[1], status)?;
    for (path, v) in values {
        d.set_item(path, summary_text(v))?;
    }
    let names = &header[2 + values.len()..];
    for (k, name) in names.iter().enumerate() {
        d.set_item(name, metrics.map_or(f64::NAN, |m| m[k]))?;
    }
    Ok(d)
}

#[pymethods]
impl PyResult_ {
    /// Case name, as in summary.csv (`case-000`).
    #[getter]
    fn case(&self) -> String {
        self.case.clone()
    }

    /// The swept values of this case (empty for `simulate`), as summary.csv writes them.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (p, v) in &self.values {
            d.set_item(p, summary_text(v))?;
        }
        Ok(d)
    }

    /// Sample times of the record, s (from the start of integration).
    #[getter]
    fn time(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 0)
    }

    /// Accelerations by channel (`pinion_y`, `gear_y`, `pinion_z`, `gear_z`,
    /// `torsional`), m/s^2; `torsional` is the dynamic transmission-error
    /// acceleration `(x - e)''` along the line of action.
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (c, a) in Channel::ALL.iter().zip(&self.acceleration) {
            d.set_item(c.name(), a.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Dynamic normal mesh force `F_n`, N.
    #[getter]
    fn mesh_force(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 1)
    }

    /// Normal mesh deflection `delta_n`, m.
    #[getter]
    fn mesh_deflection(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 2)
    }

    /// Dynamic transmission error `x - e` along the transverse line of action, m.
    #[getter]
    fn transmission_error(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 3)
    }

    /// Pinion angular acceleration, rad/s^2.
    #[getter]
    fn pinion_angular_acceleration(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 4)
    }

    /// Gear angular acceleration, rad/s^2.
    #[getter]
    fn gear_angular_acceleration(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.series_at(py, 5)
    }

    /// State `[y_p, y_g, z_p, z_g, x, and their velocities]` (m, m/s) at the
    /// start of each recorded mesh period: a Poincaré section, shape (periods, 10).
    #[getter]
    fn poincare(&self, py: Python<'_>) -> Py<PyArray2<f64>> {
        self.poincare.clone_ref(py)
    }

    /// State at the end of the run (m, m/s), shape (10,).
    #[getter]
    fn final_state(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.final_state.clone_ref(py)
    }

    /// Share of recorded samples with the teeth apart.
    #[getter]
    fn separation_fraction(&self) -> f64 {
        self.separation_fraction
    }

    /// Share of recorded samples in back-side contact.
    #[getter]
    fn backside_fraction(&self) -> f64 {
        self.backside_fraction
    }

    /// Mesh frequency, Hz.
    #[getter]
    fn mesh_frequency_hz(&self) -> f64 {
        self.mesh_frequency_hz
    }

    /// RK4 steps per mesh period (samples per period of the record).
    #[getter]
    fn steps_per_mesh_period(&self) -> usize {
        self.steps_per_mesh_period
    }

    /// Recorded mesh periods.
    #[getter]
    fn recorded_mesh_periods(&self) -> usize {
        self.recorded_mesh_periods
    }

    /// The CLI's summary.csv row as a dict: `case`, `status`, the swept
    /// values (str), then the metrics (float): per channel `C_rms_g`,
    /// `C_peak_g`, `C_mesh1_g`..`C_mesh3_g` in g, `separation_fraction`,
    /// `backside_fraction`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.summary_dict(py)
    }

    /// The CLI's summary.csv line for this case, byte for byte (without the newline).
    #[getter]
    fn summary_row(&self) -> String {
        self.row.trim_end_matches('\n').to_string()
    }

    /// Single-sided amplitude spectrum of a channel from 0 Hz to Nyquist:
    /// `(frequency_hz, amplitude_m_s2)`. Mesh order k lies exactly on bin
    /// `k * recorded_mesh_periods`.
    fn spectrum(&self, py: Python<'_>, channel: &str) -> PyResult<(Array1, Array1)> {
        let i = channel_index(channel)?;
        Ok((
            self.spectrum_frequency.clone_ref(py),
            self.spectrum_amplitude[i].clone_ref(py),
        ))
    }

    /// Amplitude measures of a channel over the record, m/s^2: `mean`, `rms`
    /// (of the fluctuating part), `peak` (`max |a - mean|`) and `mesh1`..`mesh3`
    /// (spectral amplitudes at mesh orders 1-3).
    fn amplitudes<'py>(&self, py: Python<'py>, channel: &str) -> PyResult<Bound<'py, PyDict>> {
        let a = self.amplitudes[channel_index(channel)?];
        let d = PyDict::new(py);
        for (name, v) in ["mean", "rms", "peak", "mesh1", "mesh2", "mesh3"]
            .iter()
            .zip(a)
        {
            d.set_item(name, v)?;
        }
        Ok(d)
    }

    /// The parameter report of the case, as `heligear params --json` prints
    /// it: `resolved` (SI), `derived`, `nondimensional`, `modes`, `solver`,
    /// `step_note`. A fresh copy on each access.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("copy")?
            .call_method1("deepcopy", (self.parameters.bind(py),))
    }

    fn __repr__(&self) -> String {
        let torsional = metric_names()
            .iter()
            .position(|n| n == "torsional_rms_g")
            .map(|i| self.metrics[i]);
        format!(
            "Result(case={}, samples={}, torsional_rms_g={})",
            py_str_repr(&self.case),
            self.recorded_mesh_periods * self.steps_per_mesh_period,
            torsional.unwrap_or(f64::NAN)
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let restore = py
            .import("heligear._heligear")?
            .getattr("_result_from_state")?;
        let d = PyDict::new(py);
        d.set_item("format", STATE_FORMAT)?;
        d.set_item("case", &self.case)?;
        d.set_item("values", self.values.clone())?;
        d.set_item("header", self.header.clone())?;
        d.set_item("row", &self.row)?;
        d.set_item("metrics", self.metrics.clone())?;
        d.set_item("mesh_frequency_hz", self.mesh_frequency_hz)?;
        d.set_item("steps_per_mesh_period", self.steps_per_mesh_period)?;
        d.set_item("recorded_mesh_periods", self.recorded_mesh_periods)?;
        d.set_item("separation_fraction", self.separation_fraction)?;
        d.set_item("backside_fraction", self.backside_fraction)?;
        for (name, a) in SERIES.iter().zip(&self.series) {
            d.set_item(name, a.clone_ref(py))?;
        }
        d.set_item(
            "acceleration",
            self.acceleration
                .iter()
                .map(|a| a.clone_ref(py))
                .collect::<Vec<_>>(),
        )?;
        d.set_item("poincare", self.poincare.clone_ref(py))?;
        d.set_item("final_state", self.final_state.clone_ref(py))?;
        d.set_item(
            "spectrum_frequency_hz",
            self.spectrum_frequency.clone_ref(py),
        )?;
        d.set_item(
            "spectrum_amplitude",
            self.spectrum_amplitude
                .iter()
                .map(|a| a.clone_ref(py))
                .collect::<Vec<_>>(),
        )?;
        d.set_item(
            "amplitudes",
            self.amplitudes
                .iter()
                .map(|a| a.to_vec())
                .collect::<Vec<_>>(),
        )?;
        d.set_item("parameters", self.parameters.clone_ref(py))?;
        Ok((restore, (d,)))
    }
}

fn state_item<'py, T>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    let bad = |why: String| PyValueError::new_err(format!("not a heligear state: `{key}` {why}"));
    let item = d.get_item(key)?.ok_or_else(|| bad("is missing".into()))?;
    item.extract::<T>()
        .map_err(|_| bad(format!("has the wrong type `{}`", type_name(&item))))
}

fn check_format(d: &Bound<'_, PyDict>) -> PyResult<()> {
    let format: i64 = state_item(d, "format")?;
    if format != STATE_FORMAT {
        return Err(PyValueError::new_err(format!(
            "not a heligear state of this version: format {format}, this heligear reads {STATE_FORMAT}"
        )));
    }
    Ok(())
}

fn state_array<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Py<PyArray1<f64>>> {
    let a: Bound<'py, PyArray1<f64>> = state_item(d, key)?;
    Ok(frozen(a)?.unbind())
}

fn state_arrays<'py>(
    d: &Bound<'py, PyDict>,
    key: &str,
    n: usize,
) -> PyResult<Vec<Py<PyArray1<f64>>>> {
    let v: Vec<Bound<'py, PyArray1<f64>>> = state_item(d, key)?;
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "not a heligear state: `{key}` has {} arrays, expected {n}",
            v.len()
        )));
    }
    v.into_iter().map(|a| Ok(frozen(a)?.unbind())).collect()
}

/// Unpickles a Result.
#[pyfunction]
fn _result_from_state(py: Python<'_>, state: &Bound<'_, PyDict>) -> PyResult<PyResult_> {
    let d = state;
    check_format(d)?;
    let series = SERIES
        .iter()
        .map(|k| state_array(d, k))
        .collect::<PyResult<Vec<_>>>()?;
    let n = series[0].bind(py).shape()[0];
    let acceleration = state_arrays(d, "acceleration", Channel::ALL.len())?;
    let header: Vec<String> = state_item(d, "header")?;
    let values: Vec<(String, String)> = state_item(d, "values")?;
    let metrics: Vec<f64> = state_item(d, "metrics")?;
    let amplitudes: Vec<[f64; 6]> = state_item(d, "amplitudes")?;
    let lengths_ok = series
        .iter()
        .chain(&acceleration)
        .all(|a| a.bind(py).shape()[0] == n)
        && header.len() == 2 + values.len() + metrics.len()
        && metrics.len() == metric_names().len()
        && amplitudes.len() == Channel::ALL.len();
    if !lengths_ok {
        return Err(PyValueError::new_err(
            "not a heligear state: inconsistent lengths",
        ));
    }
    let poincare: Bound<'_, PyArray2<f64>> = state_item(d, "poincare")?;
    Ok(PyResult_ {
        case: state_item(d, "case")?,
        values,
        header,
        row: state_item(d, "row")?,
        metrics,
        mesh_frequency_hz: state_item(d, "mesh_frequency_hz")?,
        steps_per_mesh_period: state_item(d, "steps_per_mesh_period")?,
        recorded_mesh_periods: state_item(d, "recorded_mesh_periods")?,
        separation_fraction: state_item(d, "separation_fraction")?,
        backside_fraction: state_item(d, "backside_fraction")?,
        series,
        acceleration,
        poincare: frozen(poincare)?.unbind(),
        final_state: state_array(d, "final_state")?,
        spectrum_frequency: state_array(d, "spectrum_frequency_hz")?,
        spectrum_amplitude: state_arrays(d, "spectrum_amplitude", Channel::ALL.len())?,
        amplitudes,
        parameters: state_item::<Bound<'_, PyDict>>(d, "parameters")?
            .into_any()
            .unbind(),
    })
}

/// Simulates the config's base case (its `[sweep]` and `[continuation]`
/// left out, as the CLI's `simulate` does), from static equilibrium through
/// the transient to the recorded steady state. The GIL is released while it
/// runs.
///
/// Raises ConfigError for an invalid config and IntegrationError when the
/// integration diverges, both with the CLI's message.
#[pyfunction]
fn simulate(py: Python<'_>, config: PyRef<'_, PyConfig>) -> PyResult<PyResult_> {
    let single = config.single_case();
    drop(config);
    let run = run_study(py, single, Some(1), true)?;
    let header = summary_header(&run.sweep_paths);
    let case = &run.cases[0];
    let Some(outcome) = run.outcomes.into_iter().next() else {
        return Err(HeligearError::new_err("the config has no case"));
    };
    match outcome.result {
        Ok(Some(f)) => PyResult_::build(
            py,
            case,
            &header,
            outcome.row,
            outcome.metrics.unwrap_or_default(),
            *f,
        ),
        Ok(None) => Err(HeligearError::new_err("the simulation was not kept")),
        Err(e) => Err(integration_error(py, &e, &case.name)),
    }
}

// ---------------------------------------------------------------------------
// Sweep

/// The cases of a sweep and their summary: the CLI's summary.csv as columns.
///
/// Failed cases do not raise: their `status` holds the message and their
/// metrics are NaN. Sweeps pickle with their results.
#[pyclass(module = "heligear", name = "Sweep", frozen)]
struct PySweep {
    sweep_paths: Vec<String>,
    header: Vec<String>,
    cases: Vec<String>,
    values: Vec<Vec<(String, String)>>,
    status: Vec<String>,
    metrics: Vec<Option<Vec<f64>>>,
    rows: Vec<String>,
    results: Option<Vec<Option<Py<PyResult_>>>>,
}

impl PySweep {
    /// Column `name` as f64 when it is numeric (metrics, numeric swept values).
    fn column(&self, name: &str) -> Option<Vec<f64>> {
        if let Some(k) = self.sweep_paths.iter().position(|p| p == name) {
            return self.values.iter().map(|v| number(&v[k].1)).collect();
        }
        let k = metric_names().iter().position(|n| n == name)?;
        Some(
            self.metrics
                .iter()
                .map(|m| m.as_ref().map_or(f64::NAN, |m| m[k]))
                .collect(),
        )
    }

    fn numeric_columns(&self) -> Vec<(String, Vec<f64>)> {
        self.header[2..]
            .iter()
            .filter_map(|name| self.column(name).map(|c| (name.clone(), c)))
            .collect()
    }
}

#[pymethods]
impl PySweep {
    /// The swept dotted paths, in config order (first varying slowest).
    #[getter]
    fn sweep_paths(&self) -> Vec<String> {
        self.sweep_paths.clone()
    }

    /// Column names of summary.csv: `case`, `status`, the swept paths, the metrics.
    #[getter]
    fn header(&self) -> Vec<String> {
        self.header.clone()
    }

    /// Case names, in sweep order.
    #[getter]
    fn cases(&self) -> Vec<String> {
        self.cases.clone()
    }

    /// Per case `ok` or the CLI's message for a failed case.
    #[getter]
    fn status(&self) -> Vec<String> {
        self.status.clone()
    }

    /// Per case the swept values, as summary.csv writes them.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.values
            .iter()
            .map(|vals| {
                let d = PyDict::new(py);
                for (p, v) in vals {
                    d.set_item(p, summary_text(v))?;
                }
                Ok(d)
            })
            .collect()
    }

    /// The numeric columns as numpy float64 arrays (fresh copies): the swept
    /// paths whose values are all numbers, then every metric (accelerations
    /// in g; NaN for failed cases).
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, c) in self.numeric_columns() {
            d.set_item(name, PyArray1::from_vec(py, c))?;
        }
        Ok(d)
    }

    /// The summary rows as dicts (see `Result.summary`).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        (0..self.cases.len())
            .map(|i| {
                summary_dict(
                    py,
                    &self.header,
                    &self.cases[i],
                    &self.status[i],
                    &self.values[i],
                    self.metrics[i].as_deref(),
                )
            })
            .collect()
    }

    /// The CLI's summary.csv lines (without newlines), in case order.
    #[getter]
    fn rows(&self) -> Vec<String> {
        self.rows
            .iter()
            .map(|r| r.trim_end_matches('\n').to_string())
            .collect()
    }

    /// The text of the CLI's summary.csv for the same config, byte for byte.
    fn to_csv(&self) -> String {
        let mut text = self.header.join(",");
        text.push('\n');
        for r in &self.rows {
            text.push_str(r);
        }
        text
    }

    /// Per case its Result, None for a failed case. Only when the sweep ran
    /// with `keep_results=True` (else ValueError).
    #[getter]
    fn results(&self, py: Python<'_>) -> PyResult<Vec<Option<Py<PyResult_>>>> {
        match &self.results {
            Some(r) => Ok(r
                .iter()
                .map(|r| r.as_ref().map(|r| r.clone_ref(py)))
                .collect()),
            None => Err(PyValueError::new_err(
                "this sweep kept no per-case results: run heligear.sweep(..., keep_results=True)",
            )),
        }
    }

    /// The summary as a pandas DataFrame, columns as in summary.csv (numeric
    /// swept values as float). Needs pandas (not a dependency of heligear).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pandas = py.import("pandas").map_err(|e| {
            PyImportError::new_err(format!(
                "Sweep.to_pandas needs pandas (pip install pandas): {e}"
            ))
        })?;
        let d = PyDict::new(py);
        d.set_item("case", self.cases.clone())?;
        d.set_item("status", self.status.clone())?;
        for name in &self.header[2..] {
            match self.column(name) {
                Some(c) => d.set_item(name, PyArray1::from_vec(py, c))?,
                None => {
                    let k = self.sweep_paths.iter().position(|p| p == name).unwrap_or(0);
                    d.set_item(
                        name,
                        self.values
                            .iter()
                            .map(|v| summary_text(&v[k].1))
                            .collect::<Vec<_>>(),
                    )?
                }
            }
        }
        pandas.getattr("DataFrame")?.call1((d,))
    }

    /// Numeric column `name` as a numpy float64 array (see `columns`).
    fn __getitem__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.column(name) {
            Some(c) => Ok(PyArray1::from_vec(py, c)),
            None => Err(PyKeyError::new_err(name.to_string())),
        }
    }

    fn __len__(&self) -> usize {
        self.cases.len()
    }

    fn __repr__(&self) -> String {
        let failed = self.status.iter().filter(|s| s.as_str() != "ok").count();
        format!(
            "Sweep(cases={}, failed={}, sweep_paths=[{}])",
            self.cases.len(),
            failed,
            self.sweep_paths
                .iter()
                .map(|p| py_str_repr(p))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let restore = py
            .import("heligear._heligear")?
            .getattr("_sweep_from_state")?;
        let d = PyDict::new(py);
        d.set_item("format", STATE_FORMAT)?;
        d.set_item("sweep_paths", self.sweep_paths.clone())?;
        d.set_item("header", self.header.clone())?;
        d.set_item("cases", self.cases.clone())?;
        d.set_item("values", self.values.clone())?;
        d.set_item("status", self.status.clone())?;
        d.set_item("metrics", self.metrics.clone())?;
        d.set_item("rows", self.rows.clone())?;
        let results = self.results.as_ref().map(|r| {
            r.iter()
                .map(|r| r.as_ref().map(|r| r.clone_ref(py)))
                .collect::<Vec<_>>()
        });
        d.set_item("results", results)?;
        Ok((restore, (d,)))
    }
}

/// Unpickles a Sweep.
#[pyfunction]
fn _sweep_from_state(state: &Bound<'_, PyDict>) -> PyResult<PySweep> {
    let d = state;
    check_format(d)?;
    let s = PySweep {
        sweep_paths: state_item(d, "sweep_paths")?,
        header: state_item(d, "header")?,
        cases: state_item(d, "cases")?,
        values: state_item(d, "values")?,
        status: state_item(d, "status")?,
        metrics: state_item(d, "metrics")?,
        rows: state_item(d, "rows")?,
        results: state_item(d, "results")?,
    };
    let n = s.cases.len();
    let m = metric_names().len();
    let ok = s.header.len() == 2 + s.sweep_paths.len() + m
        && [
            s.values.len(),
            s.status.len(),
            s.metrics.len(),
            s.rows.len(),
        ]
        .iter()
        .all(|&l| l == n)
        && s.values.iter().all(|v| v.len() == s.sweep_paths.len())
        && s.metrics.iter().flatten().all(|v| v.len() == m)
        && s.results.as_ref().is_none_or(|r| r.len() == n);
    if !ok {
        return Err(PyValueError::new_err(
            "not a heligear state: inconsistent lengths",
        ));
    }
    Ok(s)
}

/// Runs every case of a sweep in parallel (rayon, `jobs` threads; None for
/// all cores) with the GIL released, as the CLI's `sweep` does.
///
/// `sweep` maps dotted paths to lists of values (`{"pitch_error.scale":
/// [0, 1, 3]}`) and replaces the config's own `[sweep]` table; None runs
/// the config's `[sweep]`. Cases expand with the first path varying
/// slowest. Results do not depend on `jobs`. `keep_results=True` keeps each
/// case's full Result (`Sweep.results`). Ctrl-C skips the cases not started
/// and raises KeyboardInterrupt once those in flight finish.
///
/// Raises ConfigError (the CLI's message) when any case is invalid; a case
/// that diverges does not raise (see `Sweep.status`).
#[pyfunction]
#[pyo3(signature = (config, sweep = None, *, jobs = None, keep_results = false))]
fn sweep(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    sweep: Option<&Bound<'_, PyAny>>,
    jobs: Option<i64>,
    keep_results: bool,
) -> PyResult<PySweep> {
    let jobs = jobs_arg(jobs)?;
    let mut core = config.inner.clone();
    drop(config);
    if let Some(sweep) = sweep {
        let source = core.source_name().to_string();
        let Ok(m) = sweep.cast::<PyMapping>() else {
            let e = invalid(
                &source,
                "sweep",
                short_repr(sweep),
                "expected a dict of PATH: [values]".into(),
            );
            return Err(config_error(py, &e));
        };
        let table = mapping_to_table(m, "sweep", &source, 0).map_err(|e| config_error(py, &e))?;
        let mut t = core.table().clone();
        t.insert("sweep".into(), Value::Table(table));
        core = CoreConfig::from_table(t, &source);
    }
    let run = run_study(py, core, jobs, keep_results)?;
    let header = summary_header(&run.sweep_paths);
    let n = run.cases.len();
    let mut s = PySweep {
        sweep_paths: run.sweep_paths,
        header: header.clone(),
        cases: Vec::with_capacity(n),
        values: Vec::with_capacity(n),
        status: Vec::with_capacity(n),
        metrics: Vec::with_capacity(n),
        rows: Vec::with_capacity(n),
        results: keep_results.then(|| Vec::with_capacity(n)),
    };
    for (case, outcome) in run.cases.iter().zip(run.outcomes) {
        s.cases.push(case.name.clone());
        s.values.push(case.values.clone());
        let result = match outcome.result {
            Ok(f) => {
                s.status.push("ok".into());
                match f {
                    Some(f) => {
                        let m = outcome.metrics.clone().unwrap_or_default();
                        Some(Py::new(
                            py,
                            PyResult_::build(py, case, &header, outcome.row.clone(), m, *f)?,
                        )?)
                    }
                    None => None,
                }
            }
            Err(e) => {
                s.status.push(e.to_string());
                None
            }
        };
        if let Some(r) = s.results.as_mut() {
            r.push(result);
        }
        s.metrics.push(outcome.metrics);
        s.rows.push(outcome.row);
    }
    Ok(s)
}

// ---------------------------------------------------------------------------
// Parameters

/// The report of the base case, as the CLI's `params`: the whole config
/// (sweep included) validates first, then the base case is resolved alone.
fn base_report(
    py: Python<'_>,
    config: &PyConfig,
) -> PyResult<heligear_core::derived::ParameterReport> {
    let whole = config.inner.clone();
    let single = config.single_case();
    let study = py
        .detach(move || whole.study().and_then(|_| single.study()))
        .map_err(|e| config_error(py, &e))?;
    Ok(parameter_report(&study.cases[0]))
}

/// The parameters of the config's base case, as `heligear params --json`
/// prints them: `resolved` (SI: kg, kg m^2, m, N/m, N s/m, rad, N m, rpm),
/// `derived` (units in the key names), `nondimensional` (MODEL.md section 4),
/// `modes`, `solver`, `step_note`.
///
/// Raises ConfigError with the CLI's message.
#[pyfunction]
fn params<'py>(py: Python<'py>, config: PyRef<'_, PyConfig>) -> PyResult<Bound<'py, PyAny>> {
    let report = base_report(py, &config)?;
    pythonize::pythonize(py, &report).map_err(|e| HeligearError::new_err(e.to_string()))
}

/// Natural modes of the linearised model of the base case (mean mesh
/// stiffness, teeth in contact, no damping), lowest first: `frequency_hz`,
/// mass-normalised `shape` in `[y_p, y_g, z_p, z_g, x]` (m/sqrt(kg)), energy
/// shares, `dominant` direction and the pinion `resonance_speeds_rpm` at which
/// mesh orders 1-3 meet the mode.
///
/// Raises ConfigError with the CLI's message.
#[pyfunction]
fn modes<'py>(py: Python<'py>, config: PyRef<'_, PyConfig>) -> PyResult<Bound<'py, PyAny>> {
    let report = base_report(py, &config)?;
    pythonize::pythonize(py, &report.modes).map_err(|e| HeligearError::new_err(e.to_string()))
}

// ---------------------------------------------------------------------------
// Module

/// Python bindings of heligear-core (the package `heligear` re-exports them).
#[pymodule]
fn _heligear(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", heligear_core::VERSION)?;
    m.add(
        "CHANNELS",
        PyTuple::new(py, Channel::ALL.iter().map(|c| c.name()))?,
    )?;
    m.add("METRICS", PyTuple::new(py, metric_names())?)?;
    m.add("HeligearError", py.get_type::<HeligearError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    // Defaults of the attributes set on raised instances.
    py.get_type::<ConfigError>().setattr("key", py.None())?;
    py.get_type::<IntegrationError>()
        .setattr("time", f64::NAN)?;
    py.get_type::<IntegrationError>().setattr("case", "")?;
    m.add_class::<PyConfig>()?;
    m.add_class::<PyResult_>()?;
    m.add_class::<PySweep>()?;
    m.add_function(wrap_pyfunction!(load_config, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(params, m)?)?;
    m.add_function(wrap_pyfunction!(modes, m)?)?;
    m.add_function(wrap_pyfunction!(_config_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_result_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_from_state, m)?)?;
    // `add` lists every name in `__all__`; the unpickling helpers are private.
    let public: Vec<String> = m
        .getattr("__all__")?
        .extract::<Vec<String>>()?
        .into_iter()
        .filter(|n| !n.starts_with('_') || n.starts_with("__"))
        .collect();
    m.setattr("__all__", public)?;
    Ok(())
}
