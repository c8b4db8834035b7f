//! The solver settings of a case: the step count per mesh period (given,
//! or chosen by `"auto"`), checked against the highest natural frequency
//! of the linearised model.

use super::super::check::{hz, num, Checker};
use crate::error::ConfigError;
use crate::modal;
use crate::params::GearPair;
use crate::solve::{Method, SolverSettings};
use crate::study::config::raw::{RawSolver, StepsSetting};
use crate::system::System;
use std::f64::consts::PI;

/// Fewest RK4 steps allowed per period of the highest natural frequency.
///
/// RK4 is stable for `omega h < 2.83` (2.2 steps per period); 8 steps per
/// period keeps its numerical damping of that mode below about 2 % per cycle.
pub const MIN_STEPS_PER_NATURAL_PERIOD: f64 = 8.0;

/// Steps per natural period that `steps_per_mesh_period = "auto"` aims for.
pub const AUTO_STEPS_PER_NATURAL_PERIOD: f64 = 16.0;

/// The most RK4 steps per mesh period a run may take.
const MAX_STEPS_PER_MESH_PERIOD: usize = 1 << 20;

pub(crate) fn resolve_solver(
    raw: &RawSolver,
    pair: &GearPair,
    system: Option<&System>,
    c: &Checker,
) -> Result<(SolverSettings, String), ConfigError> {
    let method = match raw.method.as_deref() {
        None => Method::default(),
        Some(name) => Method::from_name(name).ok_or_else(|| {
            c.err(
                "solver.method",
                format!("{name:?}"),
                &format!(
                    "expected one of {}",
                    Method::NAMES.map(|n| format!("{n:?}")).join(", ")
                ),
            )
        })?,
    };
    let transient = c.count(
        "solver.transient_mesh_periods",
        raw.transient_mesh_periods,
        0,
        10_000_000,
    )?;
    let recorded = c.count(
        "solver.recorded_mesh_periods",
        raw.recorded_mesh_periods,
        1,
        1_000_000,
    )?;
    let limit_mm = c.positive("solver.divergence_limit_mm", raw.divergence_limit_mm)?;
    let limit_mm = c.range("solver.divergence_limit_mm", limit_mm, 1e-6, 1e6, "mm")?;
    // The eigensolver is only asked about a finite, representable problem:
    // the trace of M^-1 K bounds the largest eigenvalue w_max^2 from above.
    let (mass, bearings, g) = modal::matrices(pair);
    let free = modal::free_coordinates(pair);
    let k_max = pair.excitation.mesh_stiffness.upper_bound();
    let trace: f64 = (0..5)
        .filter(|&i| free[i])
        .map(|i| (bearings[(i, i)] + g[i] * g[i] * k_max) / mass[(i, i)])
        .sum();
    if !(trace.is_finite() && trace <= 1e200) {
        return Err(c.err(
            "model",
            num(trace),
            "the stiffnesses, masses, inertias and radii give no finite natural frequency (sum of k/m in 1/s^2)",
        ));
    }
    // A system's rotors and shafts add modes of their own: the highest of
    // its own coordinates limits the step.
    let w_max = match system {
        None => modal::highest_angular_frequency(pair),
        Some(s) => modal::system_highest_angular_frequency(s),
    };
    if system.is_some() && !(w_max.is_finite() && w_max > 0.0) {
        return Err(c.err(
            "model",
            num(w_max),
            "the stiffnesses, masses and inertias give no finite natural frequency",
        ));
    }
    let mesh_hz = pair.mesh_frequency_hz();
    let w_hz = hz(w_max / (2.0 * PI));
    // Steps per period of the highest natural frequency for `spp` steps per mesh period.
    let per_natural = |spp: usize| spp as f64 * mesh_hz * 2.0 * PI / w_max;
    let (spp, note) = match &raw.steps_per_mesh_period {
        StepsSetting::Count(n) => {
            let spp = c.count(
                "solver.steps_per_mesh_period",
                *n,
                4,
                MAX_STEPS_PER_MESH_PERIOD as i64,
            )?;
            let per = per_natural(spp);
            // A NaN frequency is refused too.
            if per.is_nan() || per < MIN_STEPS_PER_NATURAL_PERIOD {
                let need = (MIN_STEPS_PER_NATURAL_PERIOD * w_max / (2.0 * PI * mesh_hz)).ceil();
                // Advice the solver can follow: a count within its bound,
                // else the inputs that put the frequency out of reach.
                let advice = if need <= MAX_STEPS_PER_MESH_PERIOD as f64 {
                    format!("use {} or more, or \"auto\"", hz(need))
                } else {
                    format!(
                        "that needs more than the most allowed, {MAX_STEPS_PER_MESH_PERIOD}: check the masses, inertias and stiffnesses for a unit mistake"
                    )
                };
                return Err(c.err(
                    "solver.steps_per_mesh_period",
                    spp,
                    &format!(
                        "too few for RK4 at the highest natural frequency {w_hz} Hz: {per:.2} steps per its period, at least {MIN_STEPS_PER_NATURAL_PERIOD} needed ({advice})",
                    ),
                ));
            }
            (spp, format!("{spp} steps per mesh period ({per:.1} per period of the highest natural frequency {w_hz} Hz)"))
        }
        StepsSetting::Word(w) if w == "auto" => {
            let mut spp = 32usize;
            while per_natural(spp) < AUTO_STEPS_PER_NATURAL_PERIOD
                && spp < MAX_STEPS_PER_MESH_PERIOD
            {
                spp *= 2;
            }
            let per = per_natural(spp);
            if per.is_nan() || per < MIN_STEPS_PER_NATURAL_PERIOD {
                return Err(c.err(
                    "solver.steps_per_mesh_period",
                    "\"auto\"",
                    &format!(
                        "the highest natural frequency {w_hz} Hz needs more steps than the most allowed: {spp} steps per mesh period give {per:.2} per its period, at least {MIN_STEPS_PER_NATURAL_PERIOD} needed (check the masses and stiffnesses against the speed)",
                    ),
                ));
            }
            (spp, format!("auto: chose {spp} steps per mesh period ({:.1} per period of the highest natural frequency {:.0} Hz, target {AUTO_STEPS_PER_NATURAL_PERIOD})", per_natural(spp), w_max / (2.0 * PI)))
        }
        StepsSetting::Word(w) => {
            return Err(c.err(
                "solver.steps_per_mesh_period",
                format!("{w:?}"),
                "expected a whole number of steps or \"auto\"",
            ))
        }
    };
    // The excitation repeats every `period` mesh periods (the hunting-tooth
    // cycle with per-tooth errors): the transient and the record are whole
    // periods, so that the record starts at the cycle's start, its spectrum
    // has every shaft order on a bin, and its Poincaré section is taken
    // once per cycle.
    let period = pair.excitation.period_mesh_periods();
    let (transient, recorded, note) = if period > 1 {
        let up = |n: usize| n.div_ceil(period) * period;
        let (t, r) = (up(transient), up(recorded).max(period));
        let slots = pair.excitation.slots();
        let table = pair.excitation.table_bytes(spp);
        let record = 8 * 12 * spp * r;
        (
            t,
            r,
            format!(
                "{note}; per-tooth errors repeat every {period} mesh periods (the hunting-tooth cycle lcm(z_p, z_g)): transient {transient} -> {t} and record {recorded} -> {r} mesh periods, whole cycles; {slots} tooth pairs per stage; excitation table {} per case, full record {}",
                bytes(table as usize),
                bytes(record)
            ),
        )
    } else {
        (transient, recorded, note)
    };
    if crate::integrate::step_count((transient + recorded) as u64, spp as u64).is_none() {
        return Err(c.err(
            "solver.transient_mesh_periods",
            transient,
            "the total step count overflows",
        ));
    }
    Ok((
        SolverSettings {
            steps_per_mesh_period: spp,
            transient_mesh_periods: transient,
            recorded_mesh_periods: recorded,
            divergence_limit_nm: (limit_mm * 1e6).round() as u64,
            method,
        },
        note,
    ))
}

/// A byte count in kB, MB or GB.
fn bytes(n: usize) -> String {
    let n = n as f64;
    if n < 1e6 {
        format!("{:.1} kB", n / 1e3)
    } else if n < 1e9 {
        format!("{:.1} MB", n / 1e6)
    } else {
        format!("{:.2} GB", n / 1e9)
    }
}
