//! The exceptions of the package and the core's errors as them, and the
//! short texts messages show of Python values.

use heligear_core::{ConfigError as CoreConfigError, SimulationError};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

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

create_exception!(
    heligear,
    HeligearWarning,
    pyo3::exceptions::PyUserWarning,
    "A valid input where the model means little (a speed no gear runs at, a helix angle \
     that looks like radians): the CLI's `warning:` line, naming the key. The run goes on."
);

/// Issues the study's warnings (each distinct one once) as HeligearWarning.
pub(crate) fn warn_study(py: Python<'_>, study: &heligear_core::Study) -> PyResult<()> {
    for w in study.warnings() {
        let text =
            std::ffi::CString::new(format!("{}: {w}", study.source_name)).unwrap_or_default();
        PyErr::warn(py, &py.get_type::<HeligearWarning>(), &text, 1)?;
    }
    Ok(())
}

/// `MemoryLimitError(HeligearError, MemoryError)`, made at import (a class
/// of two bases, which `create_exception!` cannot make).
static MEMORY_LIMIT_ERROR: pyo3::sync::PyOnceLock<Py<pyo3::types::PyType>> =
    pyo3::sync::PyOnceLock::new();

/// Makes `MemoryLimitError` for the module.
pub(crate) fn memory_limit_error_type(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyType>> {
    let t = MEMORY_LIMIT_ERROR.get_or_try_init(py, || -> PyResult<_> {
        let bases = pyo3::types::PyTuple::new(
            py,
            [
                py.get_type::<HeligearError>(),
                py.get_type::<pyo3::exceptions::PyMemoryError>(),
            ],
        )?;
        let dict = pyo3::types::PyDict::new(py);
        dict.set_item("__module__", "heligear")?;
        dict.set_item(
            "__doc__",
            "A run that needs more memory than the machine gives, raised before it              allocates (or when the allocation of its record fails).

             A MemoryError and a HeligearError. `needed` and `available` are in bytes              (`available` is None when the failure came from the allocation itself).",
        )?;
        dict.set_item("needed", f64::NAN)?;
        dict.set_item("available", py.None())?;
        let t = py
            .import("builtins")?
            .getattr("type")?
            .call1(("MemoryLimitError", bases, dict))?;
        Ok(t.cast_into::<pyo3::types::PyType>()?.unbind())
    })?;
    Ok(t.bind(py).clone())
}

/// A `MemoryLimitError` with its message and numbers.
pub(crate) fn memory_limit_error(
    py: Python<'_>,
    message: String,
    needed: f64,
    available: Option<f64>,
) -> PyErr {
    let t = match memory_limit_error_type(py) {
        Ok(t) => t,
        Err(e) => return e,
    };
    let err = PyErr::from_type(t, message);
    let _ = err.value(py).setattr("needed", needed);
    let _ = err.value(py).setattr("available", available);
    err
}

pub(crate) fn config_error(py: Python<'_>, e: &CoreConfigError) -> PyErr {
    let err = ConfigError::new_err(e.to_string());
    // Setting an attribute on a fresh exception instance cannot fail in practice.
    let _ = err.value(py).setattr("key", e.key());
    err
}

pub(crate) fn integration_error(py: Python<'_>, e: &SimulationError, case: &str) -> PyErr {
    if let SimulationError::OutOfMemory { bytes, .. }
    | SimulationError::TablesOutOfMemory { bytes, .. } = e
    {
        return memory_limit_error(py, format!("{case}: {e}"), *bytes, None);
    }
    let err = IntegrationError::new_err(e.to_string());
    let _ = err.value(py).setattr("time", e.time());
    let _ = err.value(py).setattr("case", case);
    err
}

pub(crate) fn invalid(source: &str, key: &str, value: String, message: String) -> CoreConfigError {
    CoreConfigError::Invalid {
        source_name: source.to_string(),
        key: key.to_string(),
        value,
        message,
    }
}

pub(crate) fn short_repr(obj: &Bound<'_, PyAny>) -> String {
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
pub(crate) fn py_str_repr(s: &str) -> String {
    format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
}

pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}
