//! The inverse estimate run end to end: a study's calibration sweep over the
//! pitch-error amplitude, its amplitude-error relation inverted at a
//! measured level, and the finest ISO 1328-1 class whose single pitch
//! tolerance admits the estimate. The CLI's `estimate` and Python's
//! `heligear.estimate` are this call.

use super::{estimate_error, Estimate, EstimateError};
use crate::geometry::round_tolerance_um;
use crate::measures::Measure;
use crate::study::config::{Member, PitchTolerance};
use crate::study::sweep::for_each_case_summary;
use crate::study::Study;
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

/// An estimate of the pitch-error amplitude from a measured level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Calibration {
    /// The measured level, in the unit of the measure (g).
    pub measured_g: f64,
    /// The channel measured.
    pub channel: String,
    /// The amplitude measure.
    pub measure: &'static str,
    /// The inverse of the simulated amplitude-error relation.
    pub estimate: Estimate,
    /// For a geometric config with a tolerance class: the finest class whose
    /// `f_pT` admits the estimate.
    pub iso_1328: Option<ClassFit>,
}

/// The ISO 1328-1:2013 class of an estimated amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClassFit {
    /// The finest class (1 to 11) whose single pitch tolerance is at least
    /// the estimate; None beyond class 11.
    pub class: Option<u32>,
    /// Whose tolerance the config's amplitude is (pinion, gear, combined).
    pub member: String,
}

/// Why an estimate could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrationError {
    /// The study is not a sweep of the pitch-error amplitude.
    #[error("{0}: sweep: the estimate fits the amplitude-error relation over a [sweep] of \"pitch_error.scale\" or \"pitch_error.amplitude_um\"")]
    NotACalibration(String),
    /// The measured level is not a level.
    #[error("the measured level is an amplitude in g, at least 0 and finite; got {0}")]
    BadLevel(f64),
    /// Cases of the calibration sweep failed.
    #[error("cases of the calibration sweep failed: {}", .0.join("; "))]
    Failed(Vec<String>),
    /// The relation cannot be inverted at the level.
    #[error("{source_name}: cannot estimate from {channel} {measure} = {measured} g: {error}")]
    Estimate {
        /// The config.
        source_name: String,
        /// The channel measured.
        channel: String,
        /// The measure.
        measure: &'static str,
        /// The level, g.
        measured: crate::vocab::Sig,
        /// Why.
        error: EstimateError,
    },
    /// The worker threads could not start.
    #[error("starting the worker threads: {0}")]
    Threads(String),
}

/// Runs the calibration sweep of `study` (summaries only, on `threads`) and
/// inverts the `measure` of its channel `channel` (an index of the study's
/// map) against the amplitude at `measured_g`.
pub fn calibrate(
    study: &Study,
    channel: usize,
    measure: Measure,
    measured_g: f64,
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
) -> Result<Calibration, CalibrationError> {
    if !study
        .sweep_paths
        .iter()
        .any(|p| p == "pitch_error.scale" || p == "pitch_error.amplitude_um")
    {
        return Err(CalibrationError::NotACalibration(study.source_name.clone()));
    }
    if !(0.0..f64::INFINITY).contains(&measured_g) {
        return Err(CalibrationError::BadLevel(measured_g));
    }
    let points: Mutex<Vec<(f64, f64)>> = Mutex::new(Vec::new());
    let failed: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let cases: Vec<crate::study::Case> = study.iter_cases().map(|c| c.into_owned()).collect();
    for_each_case_summary(&cases, threads, stop, |case, r| match r {
        Ok(summary) => points.lock().unwrap_or_else(|p| p.into_inner()).push((
            case.pair.excitation.pitch_error.amplitude * 1e6,
            summary.metrics().channel(channel).value(measure),
        )),
        Err(e) => failed
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(format!("{}: {e}", case.name)),
    })
    .map_err(|e| CalibrationError::Threads(e.to_string()))?;
    let mut failed = failed.into_inner().unwrap_or_else(|p| p.into_inner());
    if !failed.is_empty() {
        failed.sort();
        return Err(CalibrationError::Failed(failed));
    }
    let points = points.into_inner().unwrap_or_else(|p| p.into_inner());
    let estimate =
        estimate_error(&points, measured_g).map_err(|error| CalibrationError::Estimate {
            source_name: study.source_name.clone(),
            channel: study.map().channels[channel].name.clone(),
            measure: measure.name(),
            measured: crate::vocab::Sig(measured_g),
            error,
        })?;
    let iso_1328 = study
        .report(0)
        .geometry
        .as_ref()
        .and_then(|g| g.pitch_tolerance.as_ref())
        .map(|t| ClassFit {
            class: finest_class(t, estimate.amplitude_um),
            member: t.member.to_string(),
        });
    Ok(Calibration {
        measured_g,
        channel: study.map().channels[channel].name.clone(),
        measure: measure.name(),
        estimate,
        iso_1328,
    })
}

/// The finest ISO 1328-1:2013 class (1 to 11) whose single pitch tolerance
/// `f_pT` is at least `amplitude_um`, for the member the config's tolerance
/// is of. `f_pT` grows by sqrt(2) per class: the unrounded value of the
/// config's class gives every other class, then the standard's rounding.
pub fn finest_class(t: &PitchTolerance, amplitude_um: f64) -> Option<u32> {
    (1..=11u32).find(|&c| {
        let k = 2f64.sqrt().powi(c as i32 - t.class as i32);
        let (fp, fg) = (
            round_tolerance_um(t.pinion_um[0] * k),
            round_tolerance_um(t.gear_um[0] * k),
        );
        let f = match t.member {
            Member::Gear => fg,
            Member::Combined => fp.hypot(fg),
            Member::Pinion => fp,
        };
        f >= amplitude_um
    })
}
