//! pyarrow arrays made from their buffers (`pyarrow.Array.from_buffers`):
//! the Arrow layout written here, byte for byte, so that pyarrow converts
//! no Python objects. Its conversion of Python objects and numpy arrays
//! (`pyarrow.array`, `pyarrow.table` of a dict) imports pandas, when it is
//! installed, the first time a process uses it: 0.2 to 0.3 s, which a Dask
//! worker would spend on its first chunk.

use pyo3::exceptions::PyOverflowError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

/// Builds the columns of one pyarrow Table, with their fields.
pub(crate) struct ArrowTable<'py> {
    pyarrow: Bound<'py, PyModule>,
    arrays: Vec<Bound<'py, PyAny>>,
    fields: Vec<Bound<'py, PyAny>>,
}

/// A column's field: its name, whether it may hold nulls, and its unit
/// (field metadata `unit`), when it has one.
pub(crate) struct FieldSpec<'a> {
    pub(crate) name: &'a str,
    pub(crate) nullable: bool,
    pub(crate) unit: Option<&'a str>,
}

impl<'py> ArrowTable<'py> {
    pub(crate) fn new(pyarrow: Bound<'py, PyModule>) -> Self {
        ArrowTable {
            pyarrow,
            arrays: Vec::new(),
            fields: Vec::new(),
        }
    }

    /// A `double` column; in a nullable field, NaN values are null (as a
    /// value without a number is in summary.parquet).
    pub(crate) fn push_floats(&mut self, field: FieldSpec<'_>, values: &[f64]) -> PyResult<()> {
        let mut data = Vec::with_capacity(8 * values.len());
        for v in values {
            data.extend_from_slice(&v.to_ne_bytes());
        }
        let nulls = if field.nullable {
            values.iter().filter(|v| v.is_nan()).count()
        } else {
            0
        };
        let validity = (nulls > 0).then(|| bitmap(values.iter().map(|v| !v.is_nan())));
        let buffers = vec![self.buffer(validity)?, self.buffer(Some(data))?];
        let array = self.array_of("float64", values.len(), buffers, nulls)?;
        self.push(field, array)
    }

    /// A `string` column (UTF-8, 32-bit offsets); in a nullable field,
    /// None values are null.
    pub(crate) fn push_strings<S: AsRef<str>>(
        &mut self,
        field: FieldSpec<'_>,
        values: &[Option<S>],
    ) -> PyResult<()> {
        let mut offsets = Vec::with_capacity(4 * (values.len() + 1));
        let mut data = Vec::new();
        offsets.extend_from_slice(&0i32.to_ne_bytes());
        for v in values {
            if let Some(v) = v {
                data.extend_from_slice(v.as_ref().as_bytes());
            }
            let end = i32::try_from(data.len()).map_err(|_| {
                PyOverflowError::new_err(
                    "a text column of more than 2 GiB does not fit an Arrow string array",
                )
            })?;
            offsets.extend_from_slice(&end.to_ne_bytes());
        }
        let nulls = values.iter().filter(|v| v.is_none()).count();
        let validity = (nulls > 0).then(|| bitmap(values.iter().map(Option::is_some)));
        let buffers = vec![
            self.buffer(validity)?,
            self.buffer(Some(offsets))?,
            self.buffer(Some(data))?,
        ];
        let array = self.array_of("string", values.len(), buffers, nulls)?;
        self.push(field, array)
    }

    /// Adds `array` as the column of `field` (of the array's type).
    fn push(&mut self, field: FieldSpec<'_>, array: Bound<'py, PyAny>) -> PyResult<()> {
        let py = self.pyarrow.py();
        let metadata = match field.unit {
            Some(u) => {
                let d = PyDict::new(py);
                d.set_item("unit", u)?;
                d.into_any()
            }
            None => py.None().into_bound(py),
        };
        let f = self.pyarrow.getattr("field")?.call1((
            field.name,
            array.getattr("type")?,
            field.nullable,
            metadata,
        ))?;
        self.fields.push(f);
        self.arrays.push(array);
        Ok(())
    }

    /// The Table of the columns pushed, with their fields.
    pub(crate) fn finish(self) -> PyResult<Bound<'py, PyAny>> {
        let py = self.pyarrow.py();
        let schema = self
            .pyarrow
            .getattr("schema")?
            .call1((PyList::new(py, self.fields)?,))?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("schema", schema)?;
        self.pyarrow.getattr("Table")?.call_method(
            "from_arrays",
            (PyList::new(py, self.arrays)?,),
            Some(&kwargs),
        )
    }

    fn buffer(&self, bytes: Option<Vec<u8>>) -> PyResult<Bound<'py, PyAny>> {
        let py = self.pyarrow.py();
        match bytes {
            Some(b) => self
                .pyarrow
                .getattr("py_buffer")?
                .call1((PyBytes::new(py, &b),)),
            None => Ok(py.None().into_bound(py)),
        }
    }

    fn array_of(
        &self,
        type_name: &str,
        len: usize,
        buffers: Vec<Bound<'py, PyAny>>,
        nulls: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let py = self.pyarrow.py();
        let data_type = self.pyarrow.getattr(type_name)?.call0()?;
        self.pyarrow.getattr("Array")?.call_method1(
            "from_buffers",
            (data_type, len, PyList::new(py, buffers)?, nulls),
        )
    }
}

/// An Arrow validity bitmap: bit `i % 8` of byte `i / 8` set where
/// `valid` is true.
fn bitmap(valid: impl ExactSizeIterator<Item = bool>) -> Vec<u8> {
    let mut bits = vec![0u8; valid.len().div_ceil(8)];
    for (i, ok) in valid.enumerate() {
        if ok {
            bits[i / 8] |= 1 << (i % 8);
        }
    }
    bits
}
