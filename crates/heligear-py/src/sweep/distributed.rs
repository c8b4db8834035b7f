//! The private functions of `heligear.distributed`: the plan of a study,
//! one chunk of its cases, and the Sweep assembled from the chunks' summary
//! columns.

use super::build::{sweep_of_run, with_sweep, Entry};
use super::*;
use std::sync::Arc;

/// Runs the cases `start..stop` of `config`'s study (its summaries only, on
/// `jobs` threads; None or 0 for one per core): a chunk of a distributed
/// study. The study is built once per process for the same config (text,
/// source name and folder), so that a worker running many chunks of it
/// does not expand every case each time.
#[pyfunction]
#[pyo3(signature = (config, start, stop, *, jobs = None))]
pub(crate) fn _run_cases(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    start: usize,
    stop: usize,
    jobs: Option<i64>,
) -> PyResult<PySweep> {
    let jobs = jobs_arg(py, jobs)?;
    let core = config.inner.clone();
    drop(config);
    let run = run_study_of(py, core, jobs, false, Some(start..stop), true)?;
    sweep_of_run(py, run, false, None)
}

/// The study of `config` with `sweep` applied, validated (ConfigError as
/// `sweep` raises it; built once per process, as for `_run_cases`): the
/// config to run, the number of cases (runs are selected by case index),
/// whether it is a continuation study (whose chains run whole, so that it
/// is not split by case), how many cases the kernel integrates at once on
/// this machine, and the RK4 steps of all its cases (the work of a run).
#[pyfunction]
#[pyo3(signature = (config, sweep = None))]
pub(crate) fn _plan(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    sweep: Option<&Bound<'_, PyAny>>,
) -> PyResult<(PyConfig, usize, bool, usize, u64)> {
    let core = with_sweep(py, config.inner.clone(), sweep)?;
    drop(config);
    let study = study_of(py, core.clone(), None, true)?;
    Ok((
        PyConfig { inner: core },
        study.case_count(),
        study.continuation.is_some(),
        heligear_core::solve::lanes(),
        (0..study.case_count())
            .map(|i| {
                let s = study.shape(i);
                (s.steps_per_mesh_period * (s.transient_mesh_periods + s.recorded_mesh_periods))
                    as u64
            })
            .sum(),
    ))
}

/// The Sweep of a distributed study, assembled from its chunks' summary
/// columns as they arrive (`add`, in any order), then made whole
/// (`finish`): equal to the Sweep of a local run of the whole study. The
/// rows are put in summary order and written again by the core (`to_csv()`
/// is `summary.csv`), and the jumps and bands are found over all of them.
///
/// Refuses columns that are not this study's summary, a run given twice or
/// missing, and swept values that differ from the study's.
#[pyclass(module = "heligear._heligear", name = "_Assembly")]
pub(crate) struct PyAssembly {
    core: CoreConfig,
    study: Arc<Study>,
    schema: SummarySchema,
    header: Vec<String>,
    /// The study's runs by name.
    keys: BTreeMap<String, RunKey>,
    /// The runs added so far, in summary order.
    entries: BTreeMap<RunKey, Entry>,
}

#[pymethods]
impl PyAssembly {
    /// The assembly of `config`'s study (the config `_plan` returned), with
    /// no runs yet.
    #[new]
    fn new(py: Python<'_>, config: PyRef<'_, PyConfig>) -> PyResult<Self> {
        let core = config.inner.clone();
        drop(config);
        let study = study_of(py, core.clone(), None, true)?;
        let schema = SummarySchema::of(&study);
        Ok(PyAssembly {
            core,
            header: schema.header(),
            keys: keys_by_name(&study),
            schema,
            study,
            entries: BTreeMap::new(),
        })
    }

    /// Adds the runs of one chunk: a dict of column name to values, as
    /// `pyarrow.Table.to_pydict()` gives them for the table of
    /// `Sweep.to_arrow()` of a part of the study. Nothing is added when the
    /// columns are refused.
    fn add(&mut self, columns: &Bound<'_, PyDict>) -> PyResult<()> {
        let rows = self.entries_of(columns)?;
        if let Some(e) = rows.iter().find(|e| self.entries.contains_key(&e.key)) {
            return Err(self.twice(e.key));
        }
        self.entries.extend(rows.into_iter().map(|e| (e.key, e)));
        Ok(())
    }

    /// The number of runs added.
    fn __len__(&self) -> usize {
        self.entries.len()
    }

    /// The Sweep of the whole study, once every run is added (the
    /// assembly is then empty).
    fn finish(&mut self, py: Python<'_>) -> PyResult<PySweep> {
        let all = RunKey::all(&self.study);
        if self.entries.len() != all.len() {
            let missing: Vec<String> = all
                .iter()
                .filter(|k| !self.entries.contains_key(k))
                .take(5)
                .map(|k| k.name_in(&self.study))
                .collect();
            return Err(PyValueError::new_err(format!(
                "{}: {} of the study's {} runs are missing (first: {})",
                self.study.source_name,
                all.len() - self.entries.len(),
                all.len(),
                missing.join(", ")
            )));
        }
        let entries = std::mem::take(&mut self.entries);
        PySweep::assemble(
            py,
            &self.study,
            self.header.clone(),
            entries.into_values().collect(),
            None,
            Some((&self.core, None)),
        )
    }
}

impl PyAssembly {
    fn twice(&self, key: RunKey) -> PyErr {
        PyValueError::new_err(format!(
            "{}: {} is given twice",
            self.study.source_name,
            key.name_in(&self.study)
        ))
    }

    /// The runs of one chunk's columns, checked against the study.
    fn entries_of(&self, columns: &Bound<'_, PyDict>) -> PyResult<Vec<Entry>> {
        let (study, schema, header) = (&self.study, &self.schema, &self.header);
        let names: Vec<String> = columns.keys().extract()?;
        if names != *header {
            return Err(PyValueError::new_err(format!(
                "{}: the columns are not this study's summary: got [{}], expected [{}]",
                study.source_name,
                names.join(", "),
                header.join(", ")
            )));
        }
        let column = |name: &str| -> PyResult<Bound<'_, PyAny>> {
            columns
                .get_item(name)?
                .ok_or_else(|| PyKeyError::new_err(name.to_string()))
        };
        let texts = |name: &str| -> PyResult<Vec<String>> {
            column(name)?.extract().map_err(|_| {
                PyValueError::new_err(format!("column {name}: expected a list of str"))
            })
        };
        let run_names = texts("case")?;
        let status = texts("status")?;
        let n = run_names.len();
        let first = 2 + usize::from(schema.branches);
        let swept: Vec<Vec<Bound<'_, PyAny>>> = header[first..first + schema.sweep_paths.len()]
            .iter()
            .map(|p| column(p)?.try_iter()?.collect::<PyResult<Vec<_>>>())
            .collect::<PyResult<_>>()?;
        let metric_names = schema.metric_names();
        let metric_columns: Vec<Vec<Option<f64>>> = metric_names
            .iter()
            .map(|name| {
                column(name)?.extract().map_err(|_| {
                    PyValueError::new_err(format!("column {name}: expected a list of float"))
                })
            })
            .collect::<PyResult<_>>()?;
        // A metric that may have no value (the ISO dynamic factor of a
        // config that cannot give it) is null in an ok run too.
        let absent: Vec<bool> = metric_names
            .iter()
            .map(|m| Metrics::may_be_absent(m))
            .collect();
        if status.len() != n
            || swept.iter().any(|c| c.len() != n)
            || metric_columns.iter().any(|c| c.len() != n)
        {
            return Err(PyValueError::new_err(
                "the columns are not all of the same length",
            ));
        }
        let mut rows = Vec::with_capacity(n);
        let mut seen = std::collections::BTreeSet::new();
        for i in 0..n {
            let name = &run_names[i];
            let Some(&key) = self.keys.get(name) else {
                return Err(PyValueError::new_err(format!(
                    "{}: row {i}: {name:?} is not a run of this study",
                    study.source_name
                )));
            };
            if !seen.insert(key) {
                return Err(self.twice(key));
            }
            let values = study.case_values(key.case);
            for (k, v) in values.iter().enumerate() {
                let given = &swept[k][i];
                let same = match (v.number, given.extract::<f64>()) {
                    (Some(x), Ok(y)) => x == y,
                    _ => given.extract::<String>().ok().as_deref() == Some(v.label()),
                };
                if !same {
                    return Err(PyValueError::new_err(format!(
                        "{}: {name}: {} is {} in the columns and {} in this study: the columns are of another config",
                        study.source_name,
                        v.path,
                        given.repr()?,
                        v.label()
                    )));
                }
            }
            let metrics = if status[i] == "ok" {
                let values: Vec<f64> = metric_columns
                    .iter()
                    .zip(metric_names.iter().zip(&absent))
                    .map(|(c, (m, &absent))| match c[i] {
                        Some(v) => Ok(v),
                        None if absent => Ok(f64::NAN),
                        None => Err(PyValueError::new_err(format!(
                            "{name}: {m} is missing in a run that is ok"
                        ))),
                    })
                    .collect::<PyResult<_>>()?;
                Some(
                    Metrics::from_values(schema.map.clone(), &values)
                        .ok_or_else(|| PyValueError::new_err("not one value per metric column"))?,
                )
            } else {
                None
            };
            let record = SummaryRecord {
                name: name.clone(),
                status: status[i].clone(),
                branch: key.branch,
                values: values.iter().map(|v| v.label().to_string()).collect(),
                metrics,
            };
            rows.push(Entry {
                key,
                row: csv::summary_line(schema, &record),
                metrics: record.metrics.as_ref().map(|m| m.values()),
                status: record.status,
                summary: record.metrics,
            });
        }
        Ok(rows)
    }
}
