//! # heligear-py
//!
//! Python bindings of `heligear-core`, built by maturin into the extension
//! module `heligear._heligear` (the package `heligear` re-exports it).
//!
//! The bindings hold no physics and no numbers of their own: configs are the
//! core's [`heligear_core::Config`], a run is the core's study run
//! ([`heligear_core::study::sweep::run`], the very call the CLI makes, so
//! results agree with the CLI to the last digit), summaries are the core's
//! typed metrics written through its layout's CSV encoding, parameters the
//! core's parameter report. This file only registers; each module holds one
//! kind of thing:
//!
//! - `convert`: Python values to TOML values (`Config.from_dict`,
//!   `Config.set`), with every refusal a `ConfigError` that names the key;
//! - `errors`: core errors as `HeligearError` subclasses with the CLI's message;
//! - `config`, `result`, `sweep`: the classes; `run`: a study run with the GIL
//!   released; `params`: parameters and modes; `analysis`: the inverse
//!   estimate and the paper's claims;
//! - `arrow`: pyarrow Tables made from their buffers;
//! - `pickle`: the state of configs (TOML text and source name), results and
//!   sweeps.
//!
//! Every simulation and sweep runs with the GIL released; the waiting thread
//! attaches every 50 ms to let Ctrl-C stop a sweep between cases.

use config::{_config_from_state, load_config, PyConfig};
use errors::{ConfigError, HeligearError, HeligearWarning, IntegrationError};
use heligear_core::layout::state_columns;
use heligear_core::system::CoordinateMap;
use heligear_core::{Form, Metrics};
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use result::{simulate, PyResult_};
use result_state::_result_from_state;
use sweep::{_sweep_from_state, PySweep};

mod analysis;
mod arrow;
mod config;
mod convert;
mod errors;
mod params;
mod pickle;
mod result;
mod result_state;
mod run;
mod sweep;

/// Python bindings of heligear-core (the package `heligear` re-exports them).
#[pymodule]
fn _heligear(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", heligear_core::VERSION)?;
    // The names of the pair's map (physical form), the system the wheel
    // runs: its channels, its summary's metric columns, its state columns.
    let map = CoordinateMap::of_pair(Form::Physical);
    m.add(
        "CHANNELS",
        PyTuple::new(py, map.channels.iter().map(|c| c.name.as_str()))?,
    )?;
    let metrics = Metrics::names(&map, false);
    m.add("METRICS", PyTuple::new(py, &metrics)?)?;
    m.add(
        "STATE_COLUMNS",
        PyTuple::new(py, state_columns(&map).into_iter().map(|(_, c)| c.name))?,
    )?;
    // The shaft block that follows METRICS in the summaries of cases with
    // per-tooth pitch deviations.
    m.add(
        "SHAFT_METRICS",
        PyTuple::new(py, &Metrics::names(&map, true)[metrics.len()..])?,
    )?;
    m.add("HeligearError", py.get_type::<HeligearError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("IntegrationError", py.get_type::<IntegrationError>())?;
    m.add("MemoryLimitError", errors::memory_limit_error_type(py)?)?;
    m.add("HeligearWarning", py.get_type::<HeligearWarning>())?;
    // Defaults of the attributes set on raised instances.
    py.get_type::<ConfigError>().setattr("key", py.None())?;
    py.get_type::<IntegrationError>()
        .setattr("time", f64::NAN)?;
    py.get_type::<IntegrationError>().setattr("case", "")?;
    m.add_class::<PyConfig>()?;
    m.add_class::<PyResult_>()?;
    m.add_class::<PySweep>()?;
    m.add_function(wrap_pyfunction!(load_config, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(params::params, m)?)?;
    m.add_function(wrap_pyfunction!(params::modes, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::estimate, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::report, m)?)?;
    m.add_function(wrap_pyfunction!(_config_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_result_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_sweep_from_state, m)?)?;
    // For heligear.distributed: a study's plan, a run of some of its cases,
    // and a Sweep assembled from the summary columns of its parts.
    m.add_function(wrap_pyfunction!(sweep::_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_run_cases, m)?)?;
    m.add_class::<sweep::PyAssembly>()?;
    // `add` lists every name in `__all__`; the unpickling helpers are private.
    let public: Vec<String> = m
        .getattr("__all__")?
        .extract::<Vec<String>>()?
        .into_iter()
        .filter(|n| !n.starts_with('_') || n.starts_with("__"))
        .collect();
    m.setattr("__all__", public)?;
    Ok(())
}
