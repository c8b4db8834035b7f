//! Pickling: the format of the state dicts of results and sweeps, and
//! reading their items back with a clear refusal of anything else.

use crate::errors::type_name;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Makes a numpy array read-only.
pub(crate) fn frozen<'py, T>(arr: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    arr.as_any().getattr("flags")?.setattr("writeable", false)?;
    Ok(arr)
}

/// Version of the state dicts used for pickling.
pub(crate) const STATE_FORMAT: i64 = 1;

pub(crate) fn state_item<'py, T>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    let bad = |why: String| PyValueError::new_err(format!("not a heligear state: `{key}` {why}"));
    let item = d.get_item(key)?.ok_or_else(|| bad("is missing".into()))?;
    item.extract::<T>()
        .map_err(|_| bad(format!("has the wrong type `{}`", type_name(&item))))
}

/// [`state_item`], or `default` when the state has no `key` (states of
/// earlier versions lack the items added since).
pub(crate) fn state_item_or<'py, T>(d: &Bound<'py, PyDict>, key: &str, default: T) -> PyResult<T>
where
    T: for<'a> FromPyObject<'a, 'py>,
{
    if d.contains(key)? {
        state_item(d, key)
    } else {
        Ok(default)
    }
}

pub(crate) fn check_format(d: &Bound<'_, PyDict>) -> PyResult<()> {
    let format: i64 = state_item(d, "format")?;
    if format != STATE_FORMAT {
        return Err(PyValueError::new_err(format!(
            "not a heligear state of this version: format {format}, this heligear reads {STATE_FORMAT}"
        )));
    }
    Ok(())
}

pub(crate) fn state_array<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Py<PyArray1<f64>>> {
    let a: Bound<'py, PyArray1<f64>> = state_item(d, key)?;
    Ok(frozen(a)?.unbind())
}

pub(crate) fn state_arrays<'py>(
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
