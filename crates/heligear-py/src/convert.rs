//! Python values to TOML values and back, with every refusal a config
//! error that names the key.

use crate::errors::{invalid, short_repr, type_name};
use heligear_core::ConfigError as CoreConfigError;
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};
use toml::{Table, Value};

/// Deepest nesting of lists and dicts `Config.from_dict` accepts (a
/// self-containing list would otherwise recurse without end).
pub(crate) const MAX_DEPTH: usize = 64;

/// Converts a Python value into a TOML value; `key` (dotted, with `[i]` for
/// list items) and `source` name the value in messages.
pub(crate) fn to_toml(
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
            .to_cow()
            .map(|s| Value::String(s.into_owned()))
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
    // Python equivalents via `tolist()` / `item()`. A 1-D array is a TOML
    // array (float arrays of floats, integer arrays of integers, so that
    // integer keys and swept labels stay integers); 0-D arrays are scalars.
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let ndim = arr.ndim();
        if ndim > max_array_ndim(key) {
            return Err(array_shape_error(arr.shape(), key, source));
        }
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

/// The most dimensions a numpy array may have at `key`: 1 (a list of
/// values, such as one deviation per tooth), or 2 directly under `[sweep]`,
/// where each row is the value of one case (a swept per-tooth list).
fn max_array_ndim(key: &str) -> usize {
    if key.starts_with("sweep.") && !key.ends_with(']') {
        2
    } else {
        1
    }
}

fn array_shape_error(shape: &[usize], key: &str, source: &str) -> CoreConfigError {
    let dims = shape
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let shown = if shape.len() == 1 {
        format!("({dims},)")
    } else {
        format!("({dims})")
    };
    let expected = if max_array_ndim(key) == 2 {
        "expected a 1-D numpy array (the swept values) or a 2-D one (one row per case)"
    } else {
        "expected a 1-D numpy array (a list of values, such as one per tooth)"
    };
    invalid(
        source,
        key,
        format!("a numpy array of shape {shown}"),
        format!("{expected}, not a {}-D one", shape.len()),
    )
}

pub(crate) fn unsupported(obj: &Bound<'_, PyAny>, key: &str, source: &str) -> CoreConfigError {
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

pub(crate) fn mapping_to_table(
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
            .and_then(|s| s.to_cow().map(|c| c.into_owned()).map_err(|_| ()))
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

pub(crate) fn from_toml<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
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

pub(crate) fn table_to_dict<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, from_toml(py, v)?)?;
    }
    Ok(d)
}

/// A swept value as the summary row writes it (strings without their quotes).
pub(crate) fn summary_text(text: &str) -> String {
    text.trim_matches('"').to_string()
}

/// A swept value, written as TOML `text`, as a Python value: an int, a
/// float, a bool, or a str (text that is not a TOML value is a str).
pub(crate) fn swept_value<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    match toml::from_str::<Table>(&format!("v = {text}")) {
        Ok(t) if t.contains_key("v") => from_toml(py, &t["v"]),
        _ => Ok(PyString::new(py, &summary_text(text)).into_any()),
    }
}

/// A serializable core value (a report, an estimate, statistics) as Python
/// dicts, lists and numbers.
pub(crate) fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    v: &T,
) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, v).map_err(|e| crate::errors::HeligearError::new_err(e.to_string()))
}
