//! Harmonics: the mesh stiffness's Fourier coefficients (given, or from the
//! contact-line closed form of a perfect helical pair) and the pitch
//! error's higher mesh orders.

use crate::error::ConfigError;
use crate::study::config::check::{Checker, MAX_DISPLACEMENT_UM, MAX_PHASE_DEG};
use crate::study::config::raw::{RawMesh, RawPitchError};
use std::f64::consts::PI;

/// Higher mesh harmonics of the error, `(amplitude m, phase rad)` for orders 2, 3, ...
pub(crate) fn resolve_error_harmonics(
    pe: &RawPitchError,
    scale: f64,
    c: &Checker,
) -> Result<Vec<(f64, f64)>, ConfigError> {
    sinusoids(
        c,
        [
            "pitch_error.harmonics_um",
            "pitch_error.harmonic_phases_deg",
        ],
        &pe.harmonics_um.clone().unwrap_or_default(),
        pe.harmonic_phases_deg.as_deref(),
        (MAX_DISPLACEMENT_UM, "um"),
        1e-6 * scale,
    )
}

/// A list of sinusoids from their amplitudes and phases (deg; zero when not
/// given): `(amplitude * to_si, phase rad)`, each value checked under its key.
pub(crate) fn sinusoids(
    c: &Checker,
    [amp_key, phase_key]: [&str; 2],
    amps: &[f64],
    phases: Option<&[f64]>,
    (max_amp, unit): (f64, &str),
    to_si: f64,
) -> Result<Vec<(f64, f64)>, ConfigError> {
    let zeros = vec![0.0; amps.len()];
    let phases = phases.unwrap_or(&zeros);
    if phases.len() != amps.len() {
        return Err(c.err(
            phase_key,
            format!("{} values", phases.len()),
            &format!("expected as many values as {amp_key} ({})", amps.len()),
        ));
    }
    amps.iter()
        .zip(phases)
        .enumerate()
        .map(|(i, (a, p))| {
            let a = c.non_negative_up_to(&format!("{amp_key}[{i}]"), *a, max_amp, unit)?;
            let p = c.within(&format!("{phase_key}[{i}]"), *p, MAX_PHASE_DEG, "deg")?;
            Ok((a * to_si, p.to_radians()))
        })
        .collect()
}

/// Relative stiffness harmonics `(a_n/k_m, c_n/k_m)`.
pub(crate) type Harmonics = (Vec<f64>, Vec<f64>);

/// The stiffness harmonics of the lumped form: given as coefficients, or
/// from the contact ratios. With `pairs` (per-tooth errors, whose pair
/// shares need the contact ratios) the ratios may come with coefficients,
/// which then give `k(t)`.
pub(crate) fn resolve_harmonics(
    m: &RawMesh,
    c: &Checker,
    pairs: bool,
) -> Result<Option<Harmonics>, ConfigError> {
    let coefficients = m.stiffness_cos_relative.is_some() || m.stiffness_sin_relative.is_some();
    let ratios = m.transverse_contact_ratio.is_some() || m.overlap_ratio.is_some();
    if coefficients && ratios && !pairs {
        return Err(c.err(
            "mesh.transverse_contact_ratio",
            "",
            "give the stiffness harmonics either as coefficients (stiffness_cos_relative, stiffness_sin_relative) or from contact ratios, not both",
        ));
    }
    if coefficients {
        let cos = m.stiffness_cos_relative.clone().unwrap_or_default();
        let sin = m.stiffness_sin_relative.clone().unwrap_or_default();
        if cos.len() != sin.len() {
            return Err(c.err(
                "mesh.stiffness_sin_relative",
                format!("{} values", sin.len()),
                &format!(
                    "expected as many values as mesh.stiffness_cos_relative ({})",
                    cos.len()
                ),
            ));
        }
        for (i, v) in cos.iter().enumerate() {
            c.finite(&format!("mesh.stiffness_cos_relative[{i}]"), *v)?;
        }
        for (i, v) in sin.iter().enumerate() {
            c.finite(&format!("mesh.stiffness_sin_relative[{i}]"), *v)?;
        }
        return Ok(Some((cos, sin)));
    }
    if ratios {
        let ea = c.range(
            "mesh.transverse_contact_ratio",
            m.transverse_contact_ratio.unwrap_or(f64::NAN),
            1.0,
            10.0,
            "",
        )?;
        let eb = c.range(
            "mesh.overlap_ratio",
            m.overlap_ratio.unwrap_or(f64::NAN),
            0.0,
            20.0,
            "",
        )?;
        let n = c.count(
            "mesh.stiffness_harmonics",
            m.stiffness_harmonics.unwrap_or(5),
            0,
            100,
        )?;
        return Ok(Some(contact_line_coefficients(ea, eb, n)));
    }
    Ok(None)
}

/// Relative stiffness harmonics `(a_n/k_m, c_n/k_m)` of a perfect helical
/// gear from the contact-line closed form of docs/model/03-excitation.md:
/// `l(t)/l_m = 1 + sum 2 sinc(n eps_a) sinc(n eps_b) cos(2 pi n t/T_z - pi n (eps_a + eps_b))`.
pub fn contact_line_coefficients(eps_a: f64, eps_b: f64, harmonics: usize) -> (Vec<f64>, Vec<f64>) {
    let sinc = |u: f64| {
        if u == 0.0 {
            1.0
        } else {
            (PI * u).sin() / (PI * u)
        }
    };
    (1..=harmonics)
        .map(|n| {
            let n = n as f64;
            let mag = 2.0 * sinc(n * eps_a) * sinc(n * eps_b);
            let psi = PI * n * (eps_a + eps_b);
            (mag * psi.cos(), mag * psi.sin())
        })
        .unzip()
}
