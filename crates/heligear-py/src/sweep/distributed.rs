//! The private functions of `heligear.distributed`: the plan of a study,
//! one chunk of its cases, and the Sweep of the chunks' summary columns.

use super::build::{sweep_of_run, with_sweep, Entry};
use super::*;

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

/// The Sweep of `config`'s study from summary columns (a dict of column
/// name to values, as `pyarrow.Table.to_pydict()` gives them: the columns
/// of `Sweep.to_arrow()` of the parts of the study, concatenated), equal to
/// the Sweep of a local run of the whole study: the rows are put in
/// summary order and written again by the core (`to_csv()` is
/// `summary.csv`), and the jumps and bands are found over all of them.
///
/// Refuses columns that are not this study's summary, a run missing or
/// given twice, and swept values that differ from the study's.
#[pyfunction]
pub(crate) fn _sweep_from_columns(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    columns: &Bound<'_, PyDict>,
) -> PyResult<PySweep> {
    let core = config.inner.clone();
    drop(config);
    let study = study_of(py, core.clone(), None, true)?;
    let schema = SummarySchema::of(&study);
    let header = schema.header();
    let names: Vec<String> = columns.keys().extract()?;
    if names != header {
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
        column(name)?
            .extract()
            .map_err(|_| PyValueError::new_err(format!("column {name}: expected a list of str")))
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
    if status.len() != n
        || swept.iter().any(|c| c.len() != n)
        || metric_columns.iter().any(|c| c.len() != n)
    {
        return Err(PyValueError::new_err(
            "the columns are not all of the same length",
        ));
    }
    let keys = keys_by_name(&study);
    let mut by_key: BTreeMap<RunKey, Entry> = BTreeMap::new();
    for i in 0..n {
        let name = &run_names[i];
        let Some(&key) = keys.get(name) else {
            return Err(PyValueError::new_err(format!(
                "{}: row {i}: {name:?} is not a run of this study",
                study.source_name
            )));
        };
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
                .zip(&metric_names)
                .map(|(c, m)| {
                    c[i].ok_or_else(|| {
                        PyValueError::new_err(format!("{name}: {m} is missing in a run that is ok"))
                    })
                })
                .collect::<PyResult<_>>()?;
            Some(
                Metrics::from_values_in(schema.form, &values)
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
        let entry = Entry {
            key,
            row: csv::summary_line(&schema, &record),
            status: record.status,
            metrics: metrics.map(|m| m.values()),
            summary: metrics,
        };
        if by_key.insert(key, entry).is_some() {
            return Err(PyValueError::new_err(format!(
                "{}: {name} is given twice",
                study.source_name
            )));
        }
    }
    let all = RunKey::all(&study);
    if by_key.len() != all.len() {
        let missing: Vec<String> = all
            .iter()
            .filter(|k| !by_key.contains_key(k))
            .take(5)
            .map(|k| k.name_in(&study))
            .collect();
        return Err(PyValueError::new_err(format!(
            "{}: {} of the study's {} runs are missing (first: {})",
            study.source_name,
            all.len() - by_key.len(),
            all.len(),
            missing.join(", ")
        )));
    }
    PySweep::assemble(
        py,
        &study,
        header,
        by_key.into_values().collect(),
        None,
        Some((&core, None)),
    )
}
