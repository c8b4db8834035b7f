//! Building Sweeps: `heligear.sweep`, a Sweep from a finished run or its
//! pickled state, and the assembly of rows they share.

use super::*;

/// Unpickles a Sweep.
#[pyfunction]
pub(crate) fn _sweep_from_state(state: &Bound<'_, PyDict>) -> PyResult<PySweep> {
    let d = state;
    check_format(d)?;
    let py = d.py();
    let cases: Vec<String> = state_item(d, "cases")?;
    // Sweeps pickled before continuation runs and the sweep analysis have
    // neither.
    let optional = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> { d.get_item(key) };
    let branches = match optional("branches")? {
        Some(b) => b.extract()?,
        None => vec![None; cases.len()],
    };
    let empty = || PyList::empty(py).into_any().unbind();
    let s = PySweep {
        sweep_paths: state_item(d, "sweep_paths")?,
        header: state_item(d, "header")?,
        cases,
        branches,
        values: state_item(d, "values")?,
        numbers: Vec::new(),
        status: state_item(d, "status")?,
        metrics: state_item(d, "metrics")?,
        rows: state_item(d, "rows")?,
        results: state_item(d, "results")?,
        jumps: optional("jumps")?.map_or_else(empty, Bound::unbind),
        hysteresis: optional("hysteresis")?.map_or_else(empty, Bound::unbind),
    };
    let mut s = s;
    s.numbers = s
        .values
        .iter()
        .map(|v| {
            v.iter()
                .map(|(p, t)| SweptValue::from_text(p, t).number)
                .collect()
        })
        .collect();
    let n = s.cases.len();
    // The header is a summary's (with or without the shaft block) for the
    // swept paths.
    let schema = SummarySchema::from_header(&s.header);
    let m = s
        .header
        .len()
        .saturating_sub(s.first_value() + s.sweep_paths.len());
    let ok = schema.is_some_and(|sc| {
        sc.sweep_paths == s.sweep_paths
            && sc.branches == s.has_branches()
            && s.branches.iter().all(|b| b.is_some() == sc.branches)
    }) && [
        s.values.len(),
        s.status.len(),
        s.metrics.len(),
        s.rows.len(),
        s.branches.len(),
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

/// Runs every case of a sweep in parallel (rayon, `jobs` threads; None or 0
/// for one per core, at most 4 per core) with the GIL released, as the
/// CLI's `sweep` does.
///
/// `sweep` maps dotted paths to lists of values (`{"pitch_error.scale":
/// [0, 1, 3]}`) and replaces the config's own `[sweep]` table; None runs
/// the config's `[sweep]`. Cases expand with the first path varying
/// slowest. Results do not depend on `jobs`. `keep_results=True` keeps each
/// case's full Result (`Sweep.results`). `cases=range(start, stop)` runs
/// only the cases of those indices (of a sweep or a Monte Carlo plan), each
/// exactly as in the whole study: the rows are those of the whole study's
/// summary. Ctrl-C skips the cases not started and raises
/// KeyboardInterrupt once those in flight stop (within a mesh period).
///
/// Raises ConfigError (the CLI's message) when any case is invalid; a case
/// that diverges does not raise (see `Sweep.status`).
#[pyfunction]
#[pyo3(signature = (config, sweep = None, *, jobs = None, keep_results = false, cases = None))]
pub(crate) fn sweep(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    sweep: Option<&Bound<'_, PyAny>>,
    jobs: Option<i64>,
    keep_results: bool,
    cases: Option<&Bound<'_, PyAny>>,
) -> PyResult<PySweep> {
    let jobs = jobs_arg(py, jobs)?;
    let cases = cases.map(case_range).transpose()?;
    let core = config.inner.clone();
    drop(config);
    let core = with_sweep(py, core, sweep)?;
    let run = run_study(py, core.clone(), jobs, keep_results, cases.clone())?;
    // A part of a study has no whole curves to refine its steps along.
    let refine = cases.is_none().then_some((&core, jobs));
    sweep_of_run(py, run, keep_results, refine)
}

/// The config and thread count to refine a sweep's steep steps with (see
/// [`refine_jumps`](heligear_core::analysis::refine::refine_jumps)), when
/// the Sweep is of a whole study.
pub(super) type Refine<'a> = Option<(&'a CoreConfig, Option<usize>)>;

/// The Sweep of a finished run.
pub(super) fn sweep_of_run(
    py: Python<'_>,
    run: Run,
    keep_results: bool,
    refine: Refine<'_>,
) -> PyResult<PySweep> {
    let header = SummarySchema::of(&run.study).header();
    let mut entries = Vec::with_capacity(run.outcomes.len());
    let mut results = keep_results.then(|| Vec::with_capacity(run.outcomes.len()));
    for (key, outcome) in run.outcomes {
        let (status, result) = match outcome.result {
            Ok(f) => (
                "ok".to_string(),
                match f {
                    Some(f) => {
                        let m = outcome.metrics.clone().unwrap_or_default();
                        let name = key.name_in(&run.study);
                        let case = run.study.case(key.case);
                        Some(Py::new(
                            py,
                            PyResult_::build(py, &case, name, &header, outcome.row.clone(), m, *f)?,
                        )?)
                    }
                    None => None,
                },
            ),
            Err(e) => (e.to_string(), None),
        };
        if let Some(r) = results.as_mut() {
            r.push(result);
        }
        entries.push(Entry {
            key,
            status,
            metrics: outcome.metrics,
            summary: outcome.summary,
            row: outcome.row,
        });
    }
    PySweep::assemble(py, &run.study, header, entries, results, refine)
}

/// One run of a sweep being assembled: its status, its metrics (as the
/// summary's values and as the analysis reads them) and its summary line.
pub(super) struct Entry {
    pub(super) key: RunKey,
    pub(super) status: String,
    pub(super) metrics: Option<Vec<f64>>,
    pub(super) summary: Option<Metrics>,
    pub(super) row: String,
}

impl PySweep {
    /// The Sweep of these runs of `study` (in summary order), with the jumps
    /// and hysteresis bands over them.
    pub(super) fn assemble(
        py: Python<'_>,
        study: &Study,
        header: Vec<String>,
        entries: Vec<Entry>,
        results: Option<Vec<Option<Py<PyResult_>>>>,
        refine: Refine<'_>,
    ) -> PyResult<PySweep> {
        let n = entries.len();
        let metrics: BTreeMap<RunKey, Metrics> = entries
            .iter()
            .filter_map(|e| e.summary.clone().map(|m| (e.key, m)))
            .collect();
        let (mut jumps, bands) = sweep_analysis(study, &metrics);
        // The steep steps bisected as the CLI bisects them (the same jumps
        // as jumps.csv), with the GIL released while the cases run and
        // Ctrl-C stopping them as it stops the sweep's cases.
        if let Some((config, jobs)) = refine {
            if !jumps.is_empty() {
                crate::run::interruptible(py, |stop| {
                    heligear_core::analysis::refine::refine_jumps(
                        config,
                        study,
                        &metrics,
                        &mut jumps,
                        jobs,
                        Some(stop),
                    )
                })?;
            }
        }
        let analysis =
            |v: Result<Bound<'_, PyAny>, pythonize::PythonizeError>| -> PyResult<Py<PyAny>> {
                Ok(v.map_err(|e| HeligearError::new_err(e.to_string()))?
                    .unbind())
            };
        let mut s = PySweep {
            sweep_paths: study.sweep_paths.clone(),
            header,
            cases: Vec::with_capacity(n),
            branches: Vec::with_capacity(n),
            jumps: analysis(pythonize::pythonize(py, &jumps))?,
            hysteresis: analysis(pythonize::pythonize(py, &bands))?,
            values: Vec::with_capacity(n),
            numbers: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            metrics: Vec::with_capacity(n),
            rows: Vec::with_capacity(n),
            results,
        };
        for e in entries {
            let values = study.case_values(e.key.case);
            s.cases.push(e.key.name_in(study));
            s.branches.push(e.key.branch.map(|b| b.name().to_string()));
            s.numbers.push(values.iter().map(|v| v.number).collect());
            s.values.push(
                values
                    .iter()
                    .map(|v| (v.path.clone(), v.text.clone()))
                    .collect(),
            );
            s.status.push(e.status);
            s.metrics.push(e.metrics);
            s.rows.push(e.row);
        }
        Ok(s)
    }
}

/// `core` with its `[sweep]` replaced by the mapping `sweep`, when given.
pub(super) fn with_sweep(
    py: Python<'_>,
    core: CoreConfig,
    sweep: Option<&Bound<'_, PyAny>>,
) -> PyResult<CoreConfig> {
    let Some(sweep) = sweep else {
        return Ok(core);
    };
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
    Ok(core.with_table(t))
}

/// The `cases` argument: a `range` of case indices with step 1.
pub(super) fn case_range(cases: &Bound<'_, PyAny>) -> PyResult<Range<usize>> {
    let py = cases.py();
    let range_type = py.import("builtins")?.getattr("range")?;
    if !cases.is_instance(&range_type)? {
        return Err(PyTypeError::new_err(format!(
            "cases must be a range of case indices (cases=range(0, 100)), not {}",
            cases.get_type().name()?
        )));
    }
    let part = |name: &str| -> PyResult<i64> { cases.getattr(name)?.extract() };
    let (start, stop, step) = (part("start")?, part("stop")?, part("step")?);
    if step != 1 || start < 0 || stop < start {
        return Err(PyValueError::new_err(format!(
            "cases must be a range of case indices from 0 with step 1, got {}",
            cases.repr()?
        )));
    }
    Ok(start as usize..stop as usize)
}
