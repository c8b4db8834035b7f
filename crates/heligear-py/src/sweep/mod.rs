//! `heligear.Sweep`: the cases of a sweep and their summary.
//!
//! - this module: the class, its rows, columns, statistics and exports;
//! - [`build`]: `heligear.sweep`, a Sweep from a finished run, from its
//!   pickled state, and the assembly of rows shared by all of them;
//! - [`distributed`]: the private functions `heligear.distributed` calls
//!   (the plan, a chunk of cases, a Sweep assembled from the chunks'
//!   columns).

mod build;
mod distributed;

pub(crate) use build::{_sweep_from_state, sweep};
pub(crate) use distributed::{_plan, _run_cases, PyAssembly};

use crate::arrow::{ArrowTable, FieldSpec};
use crate::config::PyConfig;
use crate::convert::{mapping_to_table, summary_text, swept_value, to_python};
use crate::errors::{config_error, invalid, py_str_repr, short_repr, HeligearError};
use crate::pickle::{check_format, state_item, STATE_FORMAT};
use crate::result::{summary_dict, PyResult_};
use crate::run::{jobs_arg, run_study, run_study_of, study_of, Run};
use heligear_core::analysis::{statistics, sweep_analysis};
use heligear_core::layout::{csv, keys_by_name, SummaryRecord, SummarySchema};
use heligear_core::measures::Metrics;
use heligear_core::study::outcome::RunKey;
use heligear_core::study::{Study, SweptValue};
use heligear_core::Config as CoreConfig;
use numpy::PyArray1;
use pyo3::exceptions::{PyImportError, PyIndexError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyIterator, PyList, PyMapping, PySlice, PyString};
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Value;

/// The runs of a sweep and their summary: the CLI's summary.csv, row by
/// row and column by column.
///
/// A Sweep is a sequence of rows: `len(sweep)`, `sweep[0]` and `for row in
/// sweep` give each row as a dict (`case`, `status`, swept values as
/// numbers, metrics as floats). `sweep["torsional_rms_g"]` gives a column
/// (a float64 array for numeric columns, a list of str otherwise), and
/// `columns` lists the names, as in pandas. A continuation sweep has a row
/// per case and branch (`case-003-up`), with a `branch` column after
/// `status`.
///
/// Failed cases do not raise: their `status` holds the message and their
/// metrics are NaN. Sweeps pickle with their results.
#[pyclass(module = "heligear", name = "Sweep", frozen)]
pub(crate) struct PySweep {
    pub(crate) sweep_paths: Vec<String>,
    pub(crate) header: Vec<String>,
    /// Run names (the case's, with the branch of a continuation run).
    pub(crate) cases: Vec<String>,
    /// Per run its continuation branch (`up`, `down`); None without one.
    pub(crate) branches: Vec<Option<String>>,
    pub(crate) values: Vec<Vec<(String, String)>>,
    /// The swept values as numbers (None where a value is not one), from
    /// the core's cases; not pickled (recomputed from `values`).
    pub(crate) numbers: Vec<Vec<Option<f64>>>,
    pub(crate) status: Vec<String>,
    pub(crate) metrics: Vec<Option<Vec<f64>>>,
    pub(crate) rows: Vec<String>,
    pub(crate) results: Option<Vec<Option<Py<PyResult_>>>>,
    /// The jumps along the sweep and the hysteresis bands of a
    /// continuation, as jumps.csv and hysteresis.csv list them.
    pub(crate) jumps: Py<PyAny>,
    pub(crate) hysteresis: Py<PyAny>,
}

impl PySweep {
    /// The metric columns of the header (with the shaft block when the
    /// cases have per-tooth errors).
    fn metric_names(&self) -> &[String] {
        &self.header[self.first_value() + self.sweep_paths.len()..]
    }

    /// Where the swept values start in the header: after `case`, `status`
    /// and, for a continuation, `branch`.
    fn first_value(&self) -> usize {
        2 + usize::from(self.has_branches())
    }

    fn has_branches(&self) -> bool {
        self.header.get(2).map(String::as_str) == Some("branch")
    }

    fn row_dict<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        summary_dict(
            py,
            &self.header,
            &self.cases[i],
            &self.status[i],
            self.branches[i].as_deref(),
            &self.values[i],
            self.metrics[i].as_deref(),
        )
    }

    fn row_dicts<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        (0..self.cases.len())
            .map(|i| self.row_dict(py, i))
            .collect()
    }

    /// Column `name` as Python: a float64 array when numeric, else a list of str.
    fn any_column<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        if let Some(c) = self.column(name) {
            return Ok(Some(PyArray1::from_vec(py, c).into_any()));
        }
        let texts: Vec<String> = match name {
            "case" => self.cases.clone(),
            "status" => self.status.clone(),
            "branch" if self.has_branches() => self
                .branches
                .iter()
                .map(|b| b.clone().unwrap_or_default())
                .collect(),
            _ => match self.sweep_paths.iter().position(|p| p == name) {
                Some(k) => self.values.iter().map(|v| summary_text(&v[k].1)).collect(),
                None => return Ok(None),
            },
        };
        Ok(Some(texts.into_pyobject(py)?.into_any()))
    }

    /// Column `name` as f64 when it is numeric (metrics, numeric swept values).
    fn column(&self, name: &str) -> Option<Vec<f64>> {
        if let Some(k) = self.sweep_paths.iter().position(|p| p == name) {
            return self.numbers.iter().map(|v| v[k]).collect();
        }
        let k = self.metric_names().iter().position(|n| n == name)?;
        Some(
            self.metrics
                .iter()
                .map(|m| m.as_ref().map_or(f64::NAN, |m| m[k]))
                .collect(),
        )
    }

    fn numeric_columns(&self) -> Vec<(String, Vec<f64>)> {
        self.header[self.first_value()..]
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

    /// Per run the swept values: numbers as int or float, as the config
    /// gives them; other values as str.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.values
            .iter()
            .map(|vals| {
                let d = PyDict::new(py);
                for (p, v) in vals {
                    d.set_item(p, swept_value(py, v)?)?;
                }
                Ok(d)
            })
            .collect()
    }

    /// Per run its continuation branch (`up` or `down`); None for a sweep
    /// without `[continuation]`.
    #[getter]
    fn branches(&self) -> Vec<Option<String>> {
        self.branches.clone()
    }

    /// The column names, in summary.csv's order (as `header`), as pandas'
    /// `DataFrame.columns` lists them.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.header.clone()
    }

    /// The numeric columns as numpy float64 arrays (fresh copies): the swept
    /// paths whose values are all numbers, then every metric (accelerations
    /// in g; NaN for failed cases), with the shaft-order block
    /// (`C_pinion1_g` .. `min_pair_contact_fraction`) when the cases have
    /// per-tooth pitch deviations.
    fn to_numpy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, c) in self.numeric_columns() {
            d.set_item(name, PyArray1::from_vec(py, c))?;
        }
        Ok(d)
    }

    /// Every column by name, in order: numeric ones as float64 arrays, the
    /// others (`case`, `status`, `branch`, swept text) as lists of str;
    /// `pandas.DataFrame(sweep.to_dict())` is `sweep.to_pandas()`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.columns_dict(py)
    }

    /// The summary rows as dicts (see `Result.summary`); `list(sweep)`.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.row_dicts(py)
    }

    /// The steps along the sweep that count as jumps, as jumps.csv lists
    /// them: dicts of `parameter`, `branch`, `others` (the curve's other
    /// swept values), `column` and `step` (`from`, `to`, the values
    /// before and after, and how steep).
    #[getter]
    fn jumps(&self, py: Python<'_>) -> Py<PyAny> {
        self.jumps.clone_ref(py)
    }

    /// Per metric over the runs that finished: `n`, `mean` (`value`, and
    /// `low`, `high`: its 95 % confidence interval), `std`, and `quantiles`
    /// (5, 50, 95 and 99 %, each with its distribution-free 95 % interval):
    /// what a Monte Carlo study (`[monte_carlo]`) reports of its samples.
    /// Metrics with fewer than two finite values are left out.
    fn statistics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for name in self.metric_names() {
            let Some(column) = self.column(name) else {
                continue;
            };
            if let Some(st) = statistics::metric_statistics(&column) {
                d.set_item(name, to_python(py, &st)?)?;
            }
        }
        Ok(d)
    }

    /// The probability that `metric` exceeds `limit` over the runs that
    /// finished, with Wilson's 95 % interval: a dict of `metric`, `limit`,
    /// `n`, `exceeding` and `probability` (`value`, `low`, `high`).
    fn exceedance<'py>(
        &self,
        py: Python<'py>,
        metric: &str,
        limit: f64,
    ) -> PyResult<Bound<'py, PyAny>> {
        if !self.metric_names().iter().any(|n| n == metric) {
            return Err(PyKeyError::new_err(metric.to_string()));
        }
        // As monte_carlo.limits refuses it: no run exceeds a limit that is
        // no number, and no probability describes it.
        if !limit.is_finite() {
            return Err(PyValueError::new_err(format!(
                "limit: expected a finite number, the limit of {metric}, got {limit}"
            )));
        }
        let column = self.column(metric).unwrap_or_default();
        to_python(py, &statistics::exceedance(metric, &column, limit))
    }

    /// Spearman's rank correlation of each numeric swept or drawn input with
    /// each metric over the runs where both are finite, with its 95 %
    /// interval (Fisher's z): a list of dicts of `input`, `metric`, `n` and
    /// `rho` (`value`, `low`, `high`; NaN when either is constant), inputs in
    /// path order: the rows of a Monte Carlo run's sensitivity.csv.
    fn sensitivity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        let metrics: Vec<(String, Vec<f64>)> = self
            .metric_names()
            .iter()
            .filter_map(|n| self.column(n).map(|c| (n.clone(), c)))
            .collect();
        for path in &self.sweep_paths {
            let Some(x) = self.column(path) else {
                continue;
            };
            if x.iter().all(|v| v.is_nan()) {
                continue;
            }
            for (name, y) in &metrics {
                let (n, rho) = heligear_core::analysis::monte_carlo::spearman(&x, y);
                let row = heligear_core::analysis::monte_carlo::Sensitivity {
                    input: path.clone(),
                    metric: name.clone(),
                    n,
                    rho,
                };
                out.append(to_python(py, &row)?)?;
            }
        }
        Ok(out)
    }

    /// For a continuation sweep, the bands of the parameter where the up and
    /// down branches differ, as hysteresis.csv lists them (empty otherwise).
    #[getter]
    fn hysteresis(&self, py: Python<'_>) -> Py<PyAny> {
        self.hysteresis.clone_ref(py)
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
        let pandas = import(py, "pandas", "Sweep.to_pandas", "pandas")?;
        pandas
            .getattr("DataFrame")?
            .call1((self.columns_dict(py)?,))
    }

    /// The summary as a polars DataFrame, columns as in summary.csv.
    /// Needs polars (`pip install heligear[polars]`).
    fn to_polars<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let polars = import(py, "polars", "Sweep.to_polars", "heligear[polars]")?;
        polars
            .getattr("DataFrame")?
            .call1((self.columns_dict(py)?,))
    }

    /// The summary as a pyarrow Table: the columns, fields and values of
    /// the CLI's summary.parquet (its metric columns carry their units as
    /// field metadata `unit`). Needs pyarrow (`pip install heligear[arrow]`).
    fn to_arrow<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pyarrow = import(py, "pyarrow", "Sweep.to_arrow", "heligear[arrow]")?;
        let units: BTreeMap<String, &'static str> = SummarySchema::from_header(&self.header)
            .map(|s| s.metric_columns())
            .unwrap_or_default()
            .into_iter()
            .map(|c| (c.name, c.unit))
            .collect();
        fn field<'a>(
            units: &BTreeMap<String, &'static str>,
            name: &'a str,
            nullable: bool,
        ) -> FieldSpec<'a> {
            FieldSpec {
                name,
                nullable,
                unit: units.get(name).copied(),
            }
        }
        fn all(v: &[String]) -> Vec<Option<&str>> {
            v.iter().map(|t| Some(t.as_str())).collect()
        }
        let mut table = ArrowTable::new(pyarrow);
        for name in &self.header {
            let f = |nullable| field(&units, name, nullable);
            match name.as_str() {
                "case" => table.push_strings(f(false), &all(&self.cases))?,
                "status" => table.push_strings(f(false), &all(&self.status))?,
                "branch" if self.has_branches() => {
                    let branches: Vec<Option<&str>> =
                        self.branches.iter().map(|b| b.as_deref()).collect();
                    table.push_strings(f(true), &branches)?
                }
                // A metric without a value (NaN here, an empty field in
                // summary.csv) is null, as in summary.parquet.
                _ => match (
                    self.column(name),
                    self.sweep_paths.iter().position(|p| p == name),
                ) {
                    (Some(c), swept) => table.push_floats(f(swept.is_none()), &c)?,
                    (None, Some(k)) => {
                        let texts: Vec<Option<String>> = self
                            .values
                            .iter()
                            .map(|v| Some(summary_text(&v[k].1)))
                            .collect();
                        table.push_strings(f(false), &texts)?
                    }
                    (None, None) => unreachable!("{name} is a column of the header"),
                },
            }
        }
        table.finish()
    }

    /// `sweep[i]`: row i as a dict (negative i counts from the end);
    /// `sweep[a:b]`: a list of rows; `sweep["name"]`: a column, a float64
    /// array when numeric, else a list of str.
    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Ok(name) = key.cast::<PyString>() {
            let name = name.to_cow()?;
            return self
                .any_column(py, &name)?
                .ok_or_else(|| PyKeyError::new_err(name.into_owned()));
        }
        if let Ok(slice) = key.cast::<PySlice>() {
            let n = self.cases.len();
            let idx = slice.indices(n as isize)?;
            let mut rows = Vec::with_capacity(idx.slicelength);
            let mut i = idx.start;
            for _ in 0..idx.slicelength {
                rows.push(self.row_dict(py, i as usize)?);
                i += idx.step;
            }
            return Ok(PyList::new(py, rows)?.into_any());
        }
        let Ok(i) = key.extract::<isize>() else {
            return Err(PyTypeError::new_err(format!(
                "a Sweep is indexed by a row number, a slice or a column name, not {}",
                key.get_type().name()?
            )));
        };
        let n = self.cases.len() as isize;
        let k = if i < 0 { i + n } else { i };
        if !(0..n).contains(&k) {
            return Err(PyIndexError::new_err(format!(
                "row {i} of a sweep of {n} rows"
            )));
        }
        Ok(self.row_dict(py, k as usize)?.into_any())
    }

    /// The rows, as dicts.
    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyIterator>> {
        PyList::new(py, self.row_dicts(py)?)?.try_iter()
    }

    /// Whether `name` is a column, as for a pandas DataFrame.
    fn __contains__(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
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
        d.set_item("branches", self.branches.clone())?;
        d.set_item("jumps", self.jumps.clone_ref(py))?;
        d.set_item("hysteresis", self.hysteresis.clone_ref(py))?;
        let results = self.results.as_ref().map(|r| {
            r.iter()
                .map(|r| r.as_ref().map(|r| r.clone_ref(py)))
                .collect::<Vec<_>>()
        });
        d.set_item("results", results)?;
        Ok((restore, (d,)))
    }
}

impl PySweep {
    /// The summary's columns by name, in order: case and status as str,
    /// numeric columns as float64 arrays, other swept values as str.
    fn columns_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("case", self.cases.clone())?;
        d.set_item("status", self.status.clone())?;
        if self.has_branches() {
            d.set_item(
                "branch",
                self.branches
                    .iter()
                    .map(|b| b.clone().unwrap_or_default())
                    .collect::<Vec<_>>(),
            )?;
        }
        for name in &self.header[self.first_value()..] {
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
        Ok(d)
    }
}

/// Imports an optional package, or says which install gives it.
fn import<'py>(
    py: Python<'py>,
    module: &str,
    method: &str,
    install: &str,
) -> PyResult<Bound<'py, PyModule>> {
    py.import(module).map_err(|e| {
        PyImportError::new_err(format!(
            "{method} needs {module} (pip install {install}): {e}"
        ))
    })
}
