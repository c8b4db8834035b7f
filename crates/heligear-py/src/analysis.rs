//! The analyses of the CLI's `estimate` and `report`, from Python: the
//! inverse estimate of the pitch error from a measured level, and the
//! paper's claims with their computed verdicts (report.json). Each runs its
//! study with the GIL released; Ctrl-C stops it between cases.

use crate::config::PyConfig;
use crate::convert::to_python;
use crate::errors::{warn_study, HeligearError};
use crate::run::{interruptible, jobs_arg};
use heligear_core::analysis::calibration::{calibrate, CalibrationError};
use heligear_core::analysis::claims::{Findings, ScalePoint};
use heligear_core::measures::Measure;
use heligear_core::study::sweep::for_each_case;
use heligear_core::system::CoordinateMap;
use heligear_core::{Form, Study};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Mutex;

/// The config's study, validated with the GIL released, its warnings issued.
fn validated_study(
    py: Python<'_>,
    config: PyRef<'_, PyConfig>,
    jobs: Option<usize>,
) -> PyResult<Study> {
    let core = config.inner.clone();
    drop(config);
    let study = crate::run::planned(py, |stop| core.study_until(jobs, Some(stop)))?;
    warn_study(py, &study)?;
    Ok(study)
}

/// Estimates the pitch-error amplitude from a measured vibration level, as
/// `heligear estimate CONFIG --measured-g X` does.
///
/// The config sweeps `pitch_error.scale` or `pitch_error.amplitude_um`;
/// its cases are run (summaries only) and the simulated relation between
/// the amplitude and `channel`'s `measure` (g) is inverted at `measured_g`.
/// Returns estimate.json's dict: `measured_g`, `channel`, `measure`,
/// `estimate` (`amplitude_um`, `uncertainty_um` (1 sigma),
/// `linear_fit_amplitude_um`, `slope_per_um`, `residual`, `points`), and
/// `iso_1328` (`class`, `member`: the finest ISO 1328-1 class whose single
/// pitch tolerance admits the estimate) for a geometric config with a
/// tolerance class, else None.
///
/// Raises ConfigError for an invalid config, ValueError when the config is
/// not a calibration sweep or the level cannot be inverted (outside the
/// simulated range, or reached twice), HeligearError when a case fails.
#[pyfunction]
#[pyo3(signature = (config, measured_g, *, channel = "torsional", measure = "mesh1", jobs = None))]
pub(crate) fn estimate<'py>(
    py: Python<'py>,
    config: PyRef<'_, PyConfig>,
    measured_g: f64,
    channel: &str,
    measure: &str,
    jobs: Option<i64>,
) -> PyResult<Bound<'py, PyAny>> {
    // The channel is one of the pair's (`CHANNELS`); which of them the
    // study has is known once it is validated (the dimensionless form has
    // the torsional one alone).
    let unknown = |map: &CoordinateMap| {
        let names: Vec<&str> = map.channels.iter().map(|c| c.name.as_str()).collect();
        PyValueError::new_err(format!(
            "channel: expected one of {}, got {channel:?}",
            names.join(", ")
        ))
    };
    let pair = CoordinateMap::of_pair(Form::Physical);
    if pair.channel(channel).is_none() {
        return Err(unknown(&pair));
    }
    let me = Measure::ALL
        .into_iter()
        .find(|m| m.name() == measure)
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "measure: expected one of {}, got {measure:?}",
                Measure::ALL.map(|m| m.name()).join(", ")
            ))
        })?;
    if measured_g.is_nan() {
        return Err(PyValueError::new_err(
            "measured_g: not a number (NaN); give the measured level in g",
        ));
    }
    let jobs = jobs_arg(py, jobs)?;
    let study = validated_study(py, config, jobs)?;
    let map = study.map();
    let ch = map.channel(channel).ok_or_else(|| unknown(&map))?;
    let cal = interruptible(py, |stop| {
        calibrate(&study, ch, me, measured_g, jobs, Some(stop))
    })?;
    match cal {
        Ok(c) => to_python(py, &c),
        Err(e @ (CalibrationError::Failed(_) | CalibrationError::Threads(_))) => {
            Err(HeligearError::new_err(e.to_string()))
        }
        Err(e) => Err(PyValueError::new_err(e.to_string())),
    }
}

/// The paper's pitch-error study checked claim by claim, as `heligear
/// report` computes it (its report.json; the CLI also writes report.md and
/// the plots).
///
/// The config sweeps `pitch_error.scale`; every case is run. Returns a dict
/// of `points` (per scale: `scale`, `amplitude_um`, `rms_g` and `mesh1_g`
/// per channel, `mesh1_dominant`, `periodicity`, `impact`), `claims` (`id`,
/// `claim`, `evidence`, `verdict`: `holds`, `holds_with_condition` or
/// `does_not_hold`), and the torsional steps between successive scales
/// from scale 1 on (`steps_mesh1`, `steps_rms`). Each point's `dynamics`
/// holds `kv_peak`, `kv_rms`, `kv_iso6336`, `dte_rms_um`, `dte_pp_um`,
/// `dte_mesh1_um`, `static_te_um` and, per support (pinion y, gear y,
/// pinion z, gear z), `bearing_rms_n`, `bearing_peak_n`, `bearing_mesh1_n`
/// (None in the dimensionless form). Failed cases are left out.
///
/// Raises ConfigError for an invalid config, ValueError when it does not
/// sweep `pitch_error.scale`.
#[pyfunction]
#[pyo3(signature = (config, *, jobs = None))]
pub(crate) fn report<'py>(
    py: Python<'py>,
    config: PyRef<'_, PyConfig>,
    jobs: Option<i64>,
) -> PyResult<Bound<'py, PyAny>> {
    let jobs = jobs_arg(py, jobs)?;
    let study = validated_study(py, config, jobs)?;
    if !study.sweep_paths.iter().any(|p| p == "pitch_error.scale") {
        return Err(PyValueError::new_err(format!(
            "{}: sweep: the report runs the paper's pitch-error study and needs a [sweep] over \"pitch_error.scale\" (for example [0, 1, 3, 5, 7, 9, 11])",
            study.source_name
        )));
    }
    let points: Mutex<Vec<ScalePoint>> = Mutex::new(Vec::new());
    interruptible(py, |stop| {
        let cases: Vec<heligear_core::study::Case> =
            study.iter_cases().map(|c| c.into_owned()).collect();
        for_each_case(&cases, jobs, Some(stop), |case, r| {
            if let Ok(sim) = r {
                points
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .push(ScalePoint::of(
                        case,
                        &sim,
                        study.iso_dynamic_factor(case.index),
                    ));
            }
        })
    })?
    .map_err(|e| HeligearError::new_err(format!("starting the worker threads: {e}")))?;
    let findings = Findings::of(points.into_inner().unwrap_or_else(|p| p.into_inner()));
    to_python(py, &findings)
}
