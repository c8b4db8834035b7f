//! A tabulated loaded transmission error and mesh stiffness over one mesh
//! cycle (`mesh.transmission_error_file`, `mesh.stiffness_file`), from a
//! loaded tooth contact analysis, resampled into the Fourier form of the
//! excitation (docs/model/03-excitation.md).
//!
//! The abscissa is the fraction of the mesh cycle (`cycle_fraction`, from
//! 0 to 1) or the pinion roll angle (`roll_angle_deg`, one mesh cycle
//! being 360/z_p degrees). Each file is fitted by the least-squares
//! Fourier series of `mesh.file_harmonics` harmonics (20 when not given,
//! fewer when the file has too few points), so `e`, `e'` and `e''` are one
//! smooth periodic function.
//!
//! A **loaded** transmission error (the default, `transmission_error_kind
//! = "loaded"`) contains the elastic deflection of the teeth under the
//! operating load; the model adds that deflection itself, so the error it
//! is given is `e(t) = TE(t) - F_m / (k(t) cos^2 beta_b)`, whose quasi-static
//! response under the load (rigid supports) is `TE(t)` again. An
//! **unloaded** (kinematic) transmission error is the error `e(t)` as it is.

use super::harmonics::Harmonics;
use crate::error::ConfigError;
use crate::excitation::MeshStiffness;
use crate::fourier::{self, FourierSeries};
use crate::study::config::check::{num, Checker, MAX_STIFFNESS_N_PER_M};
use crate::study::config::files::{DataTable, Files};
use crate::study::config::raw::RawMesh;

/// Harmonics of a file fit when `mesh.file_harmonics` is not given.
pub const DEFAULT_FILE_HARMONICS: usize = 20;

/// Samples per mesh cycle of the loaded-error correction's resampling.
const CORRECTION_SAMPLES: usize = 1024;

fn harmonics(m: &RawMesh, c: &Checker) -> Result<usize, ConfigError> {
    match m.file_harmonics {
        Some(n) => c.count("mesh.file_harmonics", n, 1, 200),
        None => Ok(DEFAULT_FILE_HARMONICS),
    }
}

/// The abscissa of a table as fractions of the mesh cycle.
fn cycle_fractions(
    t: &DataTable,
    key: &str,
    pinion_teeth: u32,
    c: &Checker,
) -> Result<Vec<f64>, ConfigError> {
    let (column, per_cycle) = match t.first_of(&["cycle_fraction", "roll_angle_deg"]) {
        Some("cycle_fraction") => ("cycle_fraction", 1.0),
        Some(_) => ("roll_angle_deg", 360.0 / f64::from(pinion_teeth)),
        None => {
            return Err(c.err(
                key,
                format!("{:?}", t.path),
                &format!(
                    "{}: no abscissa column: expected cycle_fraction or roll_angle_deg (the header has {:?})",
                    t.path, t.columns
                ),
            ))
        }
    };
    let x: Vec<f64> = t
        .column(column, key, c)?
        .iter()
        .map(|v| v / per_cycle)
        .collect();
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if hi - lo > 1.0 + 1e-9 {
        return Err(c.err(
            key,
            format!("{:?}", t.path),
            &format!(
                "{}: {column} spans {} mesh cycles; give one mesh cycle ({} {})",
                t.path,
                num(hi - lo),
                num(per_cycle),
                if column == "roll_angle_deg" {
                    "deg of pinion roll"
                } else {
                    "as the fraction 0 to 1"
                }
            ),
        ));
    }
    Ok(x.iter().map(|v| v - lo).collect())
}

/// The fit of column `value` of file `name` under `key`.
fn fit_file(
    (key, name, value): (&str, &str, &str),
    pinion_teeth: u32,
    n: usize,
    c: &Checker,
    files: &Files,
    provenance: &mut Vec<(String, String)>,
) -> Result<FourierSeries, ConfigError> {
    let t = files.table(key, name, c)?;
    let x = cycle_fractions(&t, key, pinion_teeth, c)?;
    let v = t.column(value, key, c)?;
    // 2 N + 1 coefficients need as many distinct points.
    let mut distinct = x.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-9 || (*a - *b - 1.0).abs() < 1e-9);
    let n = n.min(distinct.len().saturating_sub(1) / 2);
    if n == 0 {
        return Err(c.err(
            key,
            format!("{name:?}"),
            &format!(
                "{}: {} distinct points over the cycle; at least 3 are needed",
                t.path,
                distinct.len()
            ),
        ));
    }
    let s = fourier::fit(&x, &v, n).ok_or_else(|| {
        c.err(
            key,
            format!("{name:?}"),
            &format!("{}: the points do not determine a Fourier series", t.path),
        )
    })?;
    let residual = (x
        .iter()
        .zip(&v)
        .map(|(x, v)| (s.at(*x) - v).powi(2))
        .sum::<f64>()
        / x.len() as f64)
        .sqrt();
    provenance.push((
        key.to_string(),
        format!(
            "{}; least-squares Fourier series of {n} harmonics, RMS residual {} in {value}",
            t.describe(),
            num(residual)
        ),
    ));
    Ok(s)
}

/// `mesh.stiffness_file`: the mean stiffness and its relative harmonics.
pub(crate) fn resolve_stiffness_file(
    m: &RawMesh,
    pinion_teeth: u32,
    c: &Checker,
    files: &Files,
    provenance: &mut Vec<(String, String)>,
) -> Result<Option<(f64, Harmonics)>, ConfigError> {
    let Some(name) = &m.stiffness_file else {
        return Ok(None);
    };
    let key = "mesh.stiffness_file";
    for (other, given) in [
        (
            "mesh.stiffness_cos_relative",
            m.stiffness_cos_relative.is_some(),
        ),
        (
            "mesh.stiffness_sin_relative",
            m.stiffness_sin_relative.is_some(),
        ),
        ("mesh.stiffness_harmonics", m.stiffness_harmonics.is_some()),
        (
            "mesh.mean_stiffness_n_per_m",
            m.mean_stiffness_n_per_m.is_some(),
        ),
    ] {
        if given {
            return Err(c.err(
                other,
                "",
                &format!("give the stiffness by {key} or by {other}, not both"),
            ));
        }
    }
    let s = fit_file(
        (key, name, "stiffness_n_per_m"),
        pinion_teeth,
        harmonics(m, c)?,
        c,
        files,
        provenance,
    )?;
    let km = c.positive_up_to(
        &format!("{key} (mean)"),
        s.mean,
        MAX_STIFFNESS_N_PER_M,
        "N/m",
    )?;
    Ok(Some((
        km,
        (
            s.cos.iter().map(|a| a / km).collect(),
            s.sin.iter().map(|b| b / km).collect(),
        ),
    )))
}

/// The operating load a loaded transmission error was computed at.
pub(crate) struct Load<'a> {
    /// The mesh stiffness `k(t)`.
    pub(crate) stiffness: &'a MeshStiffness,
    /// The static transverse mesh force `F_m = T_p / r_bp`, N.
    pub(crate) transverse_force: f64,
    /// `cos(beta_b)`.
    pub(crate) cos_b: f64,
}

/// `mesh.transmission_error_file`: the error `e(t)` (m, over the fraction
/// of the mesh cycle) for the operating load `load`.
pub(crate) fn resolve_transmission_error_file(
    m: &RawMesh,
    pinion_teeth: u32,
    load: &Load,
    c: &Checker,
    files: &Files,
    provenance: &mut Vec<(String, String)>,
) -> Result<Option<FourierSeries>, ConfigError> {
    let Some(name) = &m.transmission_error_file else {
        return Ok(None);
    };
    let key = "mesh.transmission_error_file";
    let loaded = match m.transmission_error_kind.as_deref() {
        None | Some("loaded") => true,
        Some("unloaded") => false,
        Some(other) => {
            return Err(c.err(
                "mesh.transmission_error_kind",
                format!("{other:?}"),
                "expected \"loaded\" (at the operating load: its elastic part is taken out) or \"unloaded\" (the error itself)",
            ))
        }
    };
    let n = harmonics(m, c)?;
    let te = fit_file(
        (key, name, "transmission_error_um"),
        pinion_teeth,
        n,
        c,
        files,
        provenance,
    )?;
    let e = if loaded {
        // e = TE - F_m / (k cos^2 beta_b), resampled into n harmonics.
        let static_part = |x: f64| {
            let k = load.stiffness.at_phase(2.0 * std::f64::consts::PI * x);
            load.transverse_force / (k * load.cos_b * load.cos_b)
        };
        let e = fourier::of_function(|x| te.at(x) * 1e-6 - static_part(x), CORRECTION_SAMPLES, n);
        provenance.push((
            "mesh.transmission_error_kind".into(),
            format!(
                "loaded: the static deflection F_m / (k(t) cos^2 beta_b) (mean {} um) is taken out, so that the quasi-static response is the file's transmission error",
                num(fourier::of_function(static_part, CORRECTION_SAMPLES, 0).mean * 1e6)
            ),
        ));
        e
    } else {
        provenance.push((
            "mesh.transmission_error_kind".into(),
            "unloaded: the file is the error e(t)".into(),
        ));
        FourierSeries {
            mean: te.mean * 1e-6,
            cos: te.cos.iter().map(|v| v * 1e-6).collect(),
            sin: te.sin.iter().map(|v| v * 1e-6).collect(),
        }
    };
    Ok(Some(e))
}
