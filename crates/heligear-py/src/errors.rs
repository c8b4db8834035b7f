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

pub(crate) fn config_error(py: Python<'_>, e: &CoreConfigError) -> PyErr {
    let err = ConfigError::new_err(e.to_string());
    // Setting an attribute on a fresh exception instance cannot fail in practice.
    let _ = err.value(py).setattr("key", e.key());
    err
}

pub(crate) fn integration_error(py: Python<'_>, e: &SimulationError, case: &str) -> PyErr {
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
