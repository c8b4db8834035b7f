//! The parameters and natural modes of a config's base case.

use crate::config::PyConfig;
use crate::errors::{warn_study, HeligearError};
use heligear_core::study::report::{parameter_report, ParameterReport};
use pyo3::prelude::*;

/// The report of the base case, as the CLI's `params`: the whole config
/// (sweep included) validates first, then the base case is resolved alone.
pub(crate) fn base_report(py: Python<'_>, config: &PyConfig) -> PyResult<ParameterReport> {
    let whole = config.inner.clone();
    // A Monte Carlo study's base case is its nominal values, nothing drawn.
    let single = config.single_case();
    let study = crate::run::planned(py, |stop| {
        whole
            .study_noting_step_guard_until(Some(stop))
            .and_then(|_| single.study_noting_step_guard_until(Some(stop)))
    })?;
    warn_study(py, &study)?;
    Ok(parameter_report(&study.case(0), &study.report(0)))
}

/// The parameters of the config's base case, as `heligear params --json`
/// prints them: `resolved` (SI: kg, kg m^2, m, N/m, N s/m, rad, N m, rpm),
/// `derived` (units in the key names), `nondimensional`,
/// `modes`, `solver`, `step_note`, and for a config that assembles a system
/// around its pair `system` (its elements, `coordinates` and
/// `natural_frequencies_hz`).
///
/// Raises ConfigError with the CLI's message.
#[pyfunction]
pub(crate) fn params<'py>(
    py: Python<'py>,
    config: PyRef<'_, PyConfig>,
) -> PyResult<Bound<'py, PyAny>> {
    let report = base_report(py, &config)?;
    pythonize::pythonize(py, &report).map_err(|e| HeligearError::new_err(e.to_string()))
}

/// Natural modes of the linearised model of the base case (mean mesh
/// stiffness, teeth in contact, no damping), lowest first: `frequency_hz`,
/// mass-normalised `shape` in `[y_p, y_g, z_p, z_g, x]` (m/sqrt(kg)), energy
/// shares, `dominant` direction and the pinion `resonance_speeds_rpm` at which
/// mesh orders 1-3 meet the mode.
///
/// Raises ConfigError with the CLI's message.
#[pyfunction]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    config: PyRef<'_, PyConfig>,
) -> PyResult<Bound<'py, PyAny>> {
    let report = base_report(py, &config)?;
    pythonize::pythonize(py, &report.modes).map_err(|e| HeligearError::new_err(e.to_string()))
}
