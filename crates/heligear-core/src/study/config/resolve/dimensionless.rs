//! The dimensionless study form: the parameters of the non-dimensional set
//! given directly, the torsional coordinate alone (rigid supports), a spur
//! mesh.

use super::harmonics::{resolve_harmonics, sinusoids};
use super::solver::resolve_solver;
use super::{rename_key, Resolved};
use crate::error::ConfigError;
use crate::excitation::{Excitation, MeshStiffness, PitchError};
use crate::params::{Body, DampingScope, GearPair, Support};
use crate::study::config::check::Checker;
use crate::study::config::raw::{RawDimensionlessConfig, RawMesh};
use std::f64::consts::PI;

/// Resolves the dimensionless form into the equivalent gear pair with unit
/// scales: `b' = 1 m`, `omega_n = 1 rad/s`, `m_e = 1 kg`, so that every
/// displacement in metres is the non-dimensional `delta`, every time in
/// seconds is `tau`, and an acceleration in m/s^2 is `delta''`.
pub(crate) fn resolve_dimensionless(
    raw: &RawDimensionlessConfig,
    source: &str,
) -> Result<Resolved, ConfigError> {
    let _ = (&raw.title, &raw.description);
    let c = Checker { source };
    let d = &raw.dimensionless;
    if !d.rigid_supports {
        return Err(c.err(
            "dimensionless.rigid_supports",
            "false",
            "the dimensionless form models the torsional coordinate alone; give the lumped or geometric form for flexible supports",
        ));
    }
    let omega = c.positive("dimensionless.omega", d.omega)?;
    let omega = c.range("dimensionless.omega", omega, 1e-3, 1e3, "")?;
    let zeta = c.ratio("dimensionless.damping_ratio", d.damping_ratio)?;
    // The mean load, positive as the torque of the other forms.
    let f_n = c.positive("dimensionless.f_n", d.f_n)?;
    let scale = c.non_negative("dimensionless.error_scale", d.error_scale)?;
    let mesh = RawMesh {
        base_helix_angle_deg: Some(0.0),
        mean_stiffness_n_per_m: Some(1.0),
        stiffness_cos_relative: d.stiffness_cos_relative.clone(),
        stiffness_sin_relative: d.stiffness_sin_relative.clone(),
        transverse_contact_ratio: None,
        overlap_ratio: None,
        stiffness_harmonics: None,
        damping_ratio: None,
        damping_n_s_per_m: Some(2.0 * zeta),
        damping_in_separation: d.damping_in_separation,
        backlash_um: 2e6,
        transmission_error_file: None,
        transmission_error_kind: None,
        stiffness_file: None,
        file_harmonics: None,
    };
    let (cos, sin) = resolve_harmonics(&mesh, &c, false)
        .map_err(|e| rename_key(e, "mesh.", "dimensionless."))?
        .unwrap_or_default();
    let stiffness = MeshStiffness {
        mean: 1.0,
        cos,
        sin,
    };
    if stiffness.lower_bound() <= 0.0 {
        return Err(c.err(
            "dimensionless.stiffness_cos_relative",
            format!(
                "sum of harmonic magnitudes {:.4}",
                1.0 - stiffness.lower_bound()
            ),
            "the stiffness harmonics would make k(t) negative (their magnitudes must sum below 1)",
        ));
    }
    // Static transmission error in units of b'; 1e6 b' is far beyond any study.
    let harmonics = sinusoids(
        &c,
        [
            "dimensionless.error_amplitudes",
            "dimensionless.error_phases_deg",
        ],
        &d.error_amplitudes.clone().unwrap_or_default(),
        d.error_phases_deg.as_deref(),
        (1e6, "b'"),
        scale,
    )?;
    let (first, rest) = match harmonics.split_first() {
        Some((f, r)) => (*f, r.to_vec()),
        None => ((0.0, 0.0), Vec::new()),
    };
    // Rigid supports: the bodies do not translate, only the torsional
    // coordinate moves. Unit masses, and inertias of 2 kg m^2 on unit base
    // radii so that m_e = 1 kg.
    let body = Body {
        teeth: 1,
        mass: 1.0,
        polar_inertia: 2.0,
        base_radius: 1.0,
        transverse: Support::Rigid,
        axial: Support::Rigid,
    };
    let pair = GearPair {
        pinion: body,
        gear: body,
        base_helix_angle: 0.0,
        excitation: Excitation {
            mesh_stiffness: stiffness,
            pitch_error: PitchError {
                mean: 0.0,
                amplitude: first.0,
                phase: first.1,
                higher_harmonics: rest,
            },
            tooth_errors: None,
        },
        mesh_damping: 2.0 * zeta,
        mesh_damping_scope: DampingScope::from_in_separation(d.damping_in_separation),
        half_backlash: 1.0,
        pinion_torque: f_n,
        // z_p = 1 and omega_n = 1 rad/s: the mesh frequency Omega = omega.
        pinion_speed_rpm: 60.0 * omega / (2.0 * PI),
    };
    let (mut solver, step_note) = resolve_solver(&raw.solver, &pair, None, &c)?;
    let limit = match d.divergence_limit {
        Some(v) => c.range("dimensionless.divergence_limit", v, 1.0, 1e9, "b'")?,
        None => 1e3,
    };
    // In metres of the unit-scaled pair, i.e. in b'.
    solver.divergence_limit_nm = (limit * 1e9).round() as u64;
    let provenance = vec![(
        "model".to_string(),
        "dimensionless form: b' = 1 m, omega_n = 1 rad/s, m_e = 1 kg, rigid supports".to_string(),
    )];
    Ok(Resolved {
        pair,
        solver,
        step_note,
        geometry: None,
        provenance,
        warnings: Vec::new(),
        system: None,
    })
}
