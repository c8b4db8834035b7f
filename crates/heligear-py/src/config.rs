//! `heligear.Config`: a config's TOML table with its overrides.

use crate::convert::{from_toml, mapping_to_table, table_to_dict, to_toml};
use crate::errors::{config_error, py_str_repr, short_repr, type_name};
use heligear_core::study::config::DataFiles;
use heligear_core::{Config as CoreConfig, ConfigError as CoreConfigError};
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyKeyError, PyOSError, PyPermissionError,
};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyMapping, PyString};
use std::path::{Path, PathBuf};
use toml::Value;

/// A heligear config: the TOML table of a file, text or dict, with any
/// overrides applied, and the source name used in every message.
///
/// Build one with `heligear.load_config(path)`, `Config.from_toml(text)` or
/// `Config.from_dict(d)`. Keys carry their units (`speed_rpm`,
/// `face_width_mm`, ...); docs/ and configs/baseline.toml document them.
/// Validation happens when the config is used (`validate`, `simulate`,
/// `sweep`, `params`), exactly as the CLI validates after its `--set`
/// overrides. Configs compare equal when their tables, source names and
/// base folders are equal, and pickle as their TOML text, source name and
/// base folder.
///
/// Data files a config names (`pitch_error.pinion_single_pitch_file`,
/// `mesh.transmission_error_file`, ...) are read when the config is used.
/// Relative names are found in `base_dir`: the file's folder for
/// `load_config`, as the CLI finds them; for `from_toml` and `from_dict`
/// the `base_dir` given, else the current working directory at the time
/// the config is used.
#[pyclass(module = "heligear", name = "Config")]
pub(crate) struct PyConfig {
    pub(crate) inner: CoreConfig,
}

impl PyConfig {
    pub(crate) fn single_case(&self) -> CoreConfig {
        without_sweep(&self.inner)
    }
}

/// The config the CLI's `simulate` and `params` run: no `[sweep]`, no
/// `[continuation]`, no `[monte_carlo]`.
pub(crate) fn without_sweep(config: &CoreConfig) -> CoreConfig {
    config.single_case()
}

pub(crate) fn split_path(path: &str) -> Option<Vec<&str>> {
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
    /// Relative data file names (CSV files of per-tooth deviations, a
    /// tabulated transmission error or stiffness) are found in `base_dir`,
    /// or in the current working directory at the time the config is used
    /// when it is None.
    ///
    /// Raises ConfigError for invalid TOML or empty text.
    #[staticmethod]
    #[pyo3(signature = (text, source_name = "<string>", *, base_dir = None))]
    fn from_toml(
        py: Python<'_>,
        text: &str,
        source_name: &str,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
        CoreConfig::from_toml_str(text, source_name)
            .map(|inner| PyConfig {
                inner: in_dir(inner, base_dir),
            })
            .map_err(|e| config_error(py, &e))
    }

    /// Builds a config from a dict shaped like the TOML file (nested dicts for
    /// tables). Values may be bool, int, float, str, lists, dicts, numpy
    /// arrays and numpy scalars. A 1-D numpy array is a list (float arrays
    /// of floats, integer arrays of integers), so per-tooth deviations can
    /// be given as arrays: `{"pitch_error": {"pinion_single_pitch_um":
    /// np.array([...])}}`; a 2-D array is accepted only as the values of a
    /// `[sweep]` path (one row per case). `source_name` stands for the file
    /// name in messages. Relative data file names are found in `base_dir`,
    /// or in the current working directory at the time the config is used
    /// when it is None.
    ///
    /// Raises ConfigError for any other type, None, integers beyond 64 bits,
    /// arrays of more dimensions, non-string keys or an empty dict. Ranges,
    /// non-finite values, per-tooth counts and unknown keys are checked
    /// when the config is used, with the CLI's messages.
    #[staticmethod]
    #[pyo3(signature = (d, source_name = "<dict>", *, base_dir = None))]
    fn from_dict(
        py: Python<'_>,
        d: &Bound<'_, PyAny>,
        source_name: &str,
        base_dir: Option<PathBuf>,
    ) -> PyResult<Self> {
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
            inner: in_dir(CoreConfig::from_table(table, source_name), base_dir),
        })
    }

    /// Where the config came from (a path, `<string>`, `<dict>` or the name given).
    #[getter]
    fn source_name(&self) -> String {
        self.inner.source_name().to_string()
    }

    /// The folder relative data file names are found in: the config file's
    /// folder (as given to `load_config`, so a relative one is relative to
    /// the working directory), the `base_dir` given to `from_toml` or
    /// `from_dict`, or None for the current working directory.
    #[getter]
    fn base_dir(&self) -> Option<PathBuf> {
        self.inner.base_dir().map(Path::to_path_buf)
    }

    /// A copy that reads data files (measured deviations, tabulated
    /// stiffness or transmission error) only from inside `base_dir`, links
    /// followed, and whose errors quote none of their content: for a
    /// worker or a service that runs configs it did not write.
    /// `heligear.distributed` runs its chunks with it. A config without a
    /// `base_dir` then names no data file.
    fn confined(&self) -> Self {
        PyConfig {
            inner: self.inner.clone().with_data_files(DataFiles::Confined),
        }
    }

    /// Whether data files are confined to `base_dir` (see `confined`).
    #[getter]
    fn is_confined(&self) -> bool {
        self.inner.data_files() == DataFiles::Confined
    }

    /// Sets the value at a dotted path, creating tables on the way:
    /// `config.set("operating.speed_rpm", 3000)`.
    ///
    /// A str value is read exactly as the CLI reads the text after `=` in
    /// `--set PATH=VALUE`: as a TOML value when it is one (`"3000"`,
    /// `"[1, 2]"`, `"true"`), else as plain text (`"auto"`). Other values
    /// are converted as in `from_dict`. Raises ConfigError with the CLI's
    /// message at once for a malformed path or one that names no key of
    /// the config format (`operating.sped_rpm`: "unknown key (expected
    /// ...)"); the value itself is validated when the config is used.
    fn set(&mut self, py: Python<'_>, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let result = if let Ok(text) = value.cast::<PyString>() {
            self.inner.set(path, &text.to_cow()?)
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
        self.inner = self.inner.with_table(table);
        Ok(())
    }

    /// Validates every case of the config (its `[sweep]` expanded) as the
    /// CLI's `sweep` would, and returns the number of cases.
    ///
    /// Raises ConfigError with the CLI's message.
    fn validate(&self, py: Python<'_>) -> PyResult<usize> {
        let config = self.inner.clone();
        crate::run::planned(py, |stop| {
            config.study_until(None, Some(stop)).map(|s| s.case_count())
        })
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

    /// The source, the form, the operating point and the sweep, at a glance:
    /// `Config(source_name='configs/baseline.toml', title=..., form='geometric',
    /// speed_rpm=1500, pinion_torque_nm=200, sweep={'pitch_error.scale': [0, 1,
    /// 3, 5, 7, 9, 11]})`.
    fn __repr__(&self) -> String {
        let t = self.inner.table();
        let mut parts = vec![format!(
            "source_name={}",
            py_str_repr(self.inner.source_name())
        )];
        if let Some(Value::String(title)) = t.get("title") {
            parts.push(format!("title={}", py_str_repr(title)));
        }
        let form = if t.contains_key("dimensionless") {
            "dimensionless"
        } else if t.contains_key("geometry") {
            "geometric"
        } else {
            "lumped"
        };
        parts.push(format!("form='{form}'"));
        let at = |table: &str, key: &str| t.get(table).and_then(|v| v.get(key));
        for (table, key) in [
            ("operating", "speed_rpm"),
            ("operating", "pinion_torque_nm"),
            ("dimensionless", "omega"),
        ] {
            if let Some(v) = at(table, key) {
                parts.push(format!("{key}={}", repr_value(v)));
            }
        }
        if let Some(Value::Table(sweep)) = t.get("sweep") {
            let mut axes = Vec::new();
            flatten_sweep(sweep, "", &mut axes);
            let axes: Vec<String> = axes
                .iter()
                .map(|(p, v)| format!("{}: {v}", py_str_repr(p)))
                .collect();
            parts.push(format!("sweep={{{}}}", axes.join(", ")));
        }
        if t.contains_key("continuation") {
            parts.push("continuation=True".into());
        }
        format!("Config({})", parts.join(", "))
    }

    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, String, Option<PathBuf>, bool))> {
        let restore = py
            .import("heligear._heligear")?
            .getattr("_config_from_state")?;
        Ok((
            restore,
            (
                self.inner.to_toml_string(),
                self.inner.source_name().to_string(),
                self.base_dir(),
                self.is_confined(),
            ),
        ))
    }
}

/// A TOML value in a repr: lists of more than 8 values are cut in the middle.
fn repr_value(v: &Value) -> String {
    match v {
        Value::Array(a) if a.len() > 8 => format!(
            "[{}, {}, {}, ..., {}] ({} values)",
            repr_value(&a[0]),
            repr_value(&a[1]),
            repr_value(&a[2]),
            repr_value(&a[a.len() - 1]),
            a.len()
        ),
        Value::Array(a) => format!(
            "[{}]",
            a.iter().map(repr_value).collect::<Vec<_>>().join(", ")
        ),
        Value::String(s) => py_str_repr(s),
        Value::Boolean(b) => if *b { "True" } else { "False" }.into(),
        other => other.to_string(),
    }
}

/// The swept paths of a [sweep] table with their values as a repr shows
/// them (nested tables joined into dotted paths).
fn flatten_sweep(t: &toml::Table, prefix: &str, out: &mut Vec<(String, String)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(inner) => flatten_sweep(inner, &path, out),
            v => out.push((path, repr_value(v))),
        }
    }
}

/// The config with its data files found in `dir`, when given.
fn in_dir(config: CoreConfig, dir: Option<PathBuf>) -> CoreConfig {
    match dir {
        Some(d) => config.with_base_dir(d),
        None => config,
    }
}

/// Unpickles a Config (its TOML text, source name, base folder and whether
/// its data files are confined; pickles of earlier versions lack the last
/// two).
#[pyfunction]
#[pyo3(signature = (text, source_name, base_dir = None, confined = false))]
pub(crate) fn _config_from_state(
    py: Python<'_>,
    text: &str,
    source_name: &str,
    base_dir: Option<PathBuf>,
    confined: bool,
) -> PyResult<PyConfig> {
    let config = PyConfig::from_toml(py, text, source_name, base_dir)?;
    Ok(if confined { config.confined() } else { config })
}

/// Reads a config file (TOML). Messages name the path as given, like the
/// CLI's; data files it names with relative paths are found beside it.
///
/// Raises FileNotFoundError (PermissionError, IsADirectoryError: the
/// OSError that `open()` raises) when the file cannot be opened, and
/// ConfigError when it is not UTF-8 or not TOML.
#[pyfunction]
pub(crate) fn load_config(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyConfig> {
    // A file that cannot be opened is an OSError of its kind, as open() raises.
    // A FIFO or a device is not opened (a FIFO would block): the core refuses
    // it as not a regular file.
    let meta = std::fs::metadata(&path).map_err(|e| os_error(&e, &path))?;
    if meta.is_file() {
        if let Err(e) = std::fs::File::open(&path) {
            return Err(os_error(&e, &path));
        }
    }
    if meta.is_dir() {
        return Err(PyIsADirectoryError::new_err((
            21,
            "Is a directory",
            path.display().to_string(),
        )));
    }
    CoreConfig::from_path(&path)
        .map(|inner| PyConfig { inner })
        .map_err(|e| config_error(py, &e))
}

/// The OSError subclass `open()` raises for `e`, with errno, text and file name.
fn os_error(e: &std::io::Error, path: &Path) -> PyErr {
    use std::io::ErrorKind;
    let errno = e.raw_os_error().unwrap_or(0);
    let text = e.to_string();
    let text = text.split(" (os error").next().unwrap_or(&text).to_string();
    let args = (errno, text, path.display().to_string());
    match e.kind() {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(args),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(args),
        _ => PyOSError::new_err(args),
    }
}
