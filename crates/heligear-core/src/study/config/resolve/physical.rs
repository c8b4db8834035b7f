//! The lumped and geometric forms resolved into a gear pair: a quantity
//! given directly wins over its geometric derivation, and the provenance
//! records which one was used.

use super::geometric::resolve_geometry;
use super::harmonics::resolve_error_harmonics;
use super::harmonics::resolve_harmonics;
use super::solver::resolve_solver;
use super::tabulated::{resolve_stiffness_file, resolve_transmission_error_file, Load};
use super::tooth_errors::{has_tooth_errors, resolve_tooth_errors};
use super::Resolved;
use crate::error::ConfigError;
use crate::excitation::{Excitation, MeshStiffness, PitchError};
use crate::params::{Body, DampingScope, GearPair, Support};
use crate::study::config::check::*;
use crate::study::config::files::Files;
use crate::study::config::raw::{RawBody, RawConfig, RawSupport};

pub(crate) fn resolve(
    raw: &RawConfig,
    source: &str,
    files: &Files,
) -> Result<Resolved, ConfigError> {
    let _ = (&raw.title, &raw.description);
    let c = Checker { source };
    let front = match &raw.geometry {
        Some(g) => Some(resolve_geometry(raw, g, &c)?),
        None => {
            for (name, b) in [("pinion", &raw.pinion), ("gear", &raw.gear)] {
                let geometric = [
                    ("profile_shift", b.profile_shift.is_some()),
                    ("addendum_coefficient", b.addendum_coefficient.is_some()),
                    ("dedendum_coefficient", b.dedendum_coefficient.is_some()),
                    ("bore_diameter_mm", b.bore_diameter_mm.is_some()),
                    ("web_thickness_mm", b.web_thickness_mm.is_some()),
                    ("rim_thickness_mm", b.rim_thickness_mm.is_some()),
                ];
                if let Some((k, _)) = geometric.iter().find(|(_, given)| *given) {
                    return Err(c.err(
                        &format!("{name}.{k}"),
                        "",
                        "is a geometric key: it needs a [geometry] table",
                    ));
                }
            }
            if raw.material.is_some() {
                return Err(c.err(
                    "material",
                    "",
                    "[material] is used by the geometric form: it needs a [geometry] table",
                ));
            }
            None
        }
    };
    let geo = front.as_ref();
    let mut provenance: Vec<(String, String)> = Vec::new();
    // A stiffness file gives the mean and the harmonics (checked against
    // the other stiffness keys there).
    let pinion_teeth = raw.pinion.teeth.clamp(1, i64::from(u32::MAX)) as u32;
    let stiffness_file =
        resolve_stiffness_file(&raw.mesh, pinion_teeth, &c, files, &mut provenance)?;
    // A quantity given directly wins over the geometric derivation; the
    // provenance records which one was used (and what the other would give).
    let mut pick =
        |key: &str, given: Option<f64>, derived: Option<(f64, &str)>| -> Result<f64, ConfigError> {
            match (given, derived) {
                (Some(v), d) => {
                    let how = match d {
                        Some((dv, _)) => format!("given (the geometric form would give {dv:.7})"),
                        None => "given".to_string(),
                    };
                    provenance.push((key.to_string(), how));
                    Ok(v)
                }
                (None, Some((v, how))) => {
                    provenance.push((key.to_string(), how.to_string()));
                    Ok(v)
                }
                (None, None) => Err(c.err(
                    key,
                    "",
                    "missing key (give it, or use the geometric form with a [geometry] table)",
                )),
            }
        };
    let mut lumped = |name: &str, i: usize, b: &RawBody| -> Result<(f64, f64, f64), ConfigError> {
        let m = pick(
            &format!("{name}.mass_kg"),
            b.mass_kg,
            geo.map(|g| (g.blank_mass_kg[i], "blank geometry and density")),
        )?;
        let j = pick(
            &format!("{name}.polar_inertia_kg_m2"),
            b.polar_inertia_kg_m2,
            geo.map(|g| (g.blank_inertia_kg_m2[i], "blank geometry and density")),
        )?;
        let r = pick(
            &format!("{name}.base_radius_mm"),
            b.base_radius_mm,
            geo.map(|g| (g.derived.base_radii[i] * 1e3, "involute geometry")),
        )?;
        Ok((m, j, r))
    };
    let (mp, jp, rp) = lumped("pinion", 0, &raw.pinion)?;
    let (mg, jg, rg) = lumped("gear", 1, &raw.gear)?;
    let m = &raw.mesh;
    let beta_deg = pick(
        "mesh.base_helix_angle_deg",
        m.base_helix_angle_deg,
        geo.map(|g| (g.derived.base_helix_angle.to_degrees(), "involute geometry")),
    )?;
    let km = match &stiffness_file {
        Some((km, _)) => *km,
        None => pick(
            "mesh.mean_stiffness_n_per_m",
            m.mean_stiffness_n_per_m,
            geo.map(|g| (g.iso6336.mean_mesh_stiffness, "ISO 6336-1 method B")),
        )?,
    };
    let body = |name: &str,
                teeth: i64,
                (mass, polar_inertia, base_radius): (f64, f64, f64),
                s: &RawSupport|
     -> Result<Body, ConfigError> {
        let teeth = c.count(&format!("{name}.teeth"), teeth, 1, 100_000)? as u32;
        let mass = c.positive_up_to(&format!("{name}.mass_kg"), mass, MAX_MASS_KG, "kg")?;
        let polar_inertia = c.positive_up_to(
            &format!("{name}.polar_inertia_kg_m2"),
            polar_inertia,
            MAX_POLAR_INERTIA_KG_M2,
            "kg m^2",
        )?;
        let base_radius = c.length_mm(
            &format!("{name}.base_radius_mm"),
            base_radius,
            MIN_BASE_RADIUS_MM,
            MAX_BASE_RADIUS_MM,
            "base radius",
        )? * 1e-3;
        let key = |k: &str| format!("bearings.{name}.{k}");
        let kt = c.positive_up_to(
            &key("transverse_stiffness_n_per_m"),
            s.transverse_stiffness_n_per_m,
            MAX_STIFFNESS_N_PER_M,
            "N/m",
        )?;
        let ka = c.positive_up_to(
            &key("axial_stiffness_n_per_m"),
            s.axial_stiffness_n_per_m,
            MAX_STIFFNESS_N_PER_M,
            "N/m",
        )?;
        let ratio = match (s.damping_ratio, raw.bearings.damping_ratio) {
            (Some(r), _) => Some(c.ratio(&key("damping_ratio"), r)?),
            (None, Some(r)) => Some(c.ratio("bearings.damping_ratio", r)?),
            (None, None) => None,
        };
        let damping = |dir: &str, given: Option<f64>, k: f64| -> Result<f64, ConfigError> {
            match (given, ratio) {
                (Some(v), _) => c.non_negative_up_to(
                    &key(&format!("{dir}_damping_n_s_per_m")),
                    v,
                    MAX_DAMPING_N_S_PER_M,
                    "N s/m",
                ),
                (None, Some(r)) => Ok(2.0 * r * (k * mass).sqrt()),
                (None, None) => Err(c.err(
                    &key(&format!("{dir}_damping_n_s_per_m")),
                    "",
                    "missing: give the coefficient, or a damping_ratio for the bearings",
                )),
            }
        };
        Ok(Body {
            teeth,
            mass,
            polar_inertia,
            base_radius,
            transverse: Support::Spring {
                stiffness: kt,
                damping: damping("transverse", s.transverse_damping_n_s_per_m, kt)?,
            },
            axial: Support::Spring {
                stiffness: ka,
                damping: damping("axial", s.axial_damping_n_s_per_m, ka)?,
            },
        })
    };
    let pinion = body(
        "pinion",
        raw.pinion.teeth,
        (mp, jp, rp),
        &raw.bearings.pinion,
    )?;
    let gear = body("gear", raw.gear.teeth, (mg, jg, rg), &raw.bearings.gear)?;
    let mut beta_b = c
        .range("mesh.base_helix_angle_deg", beta_deg, 0.0, 45.0, "deg")?
        .to_radians();
    if let Some(g) = &raw.geometry {
        match g.hand.as_deref() {
            None | Some("right") => {}
            // A left-hand pinion reverses the axial thrust: the axial axis is
            // flipped by a negative base helix angle.
            Some("left") => beta_b = -beta_b,
            Some(other) => {
                return Err(c.err(
                    "geometry.hand",
                    format!("{other:?}"),
                    "expected \"right\" or \"left\" (the pinion's hand)",
                ))
            }
        }
    }
    let km = c.positive_up_to(
        "mesh.mean_stiffness_n_per_m",
        km,
        MAX_STIFFNESS_N_PER_M,
        "N/m",
    )?;
    let pairs = has_tooth_errors(&raw.pitch_error);
    let (cos, sin) = match (geo, resolve_harmonics(m, &c, pairs)?) {
        _ if stiffness_file.is_some() => stiffness_file.map(|(_, h)| h).unwrap_or_default(),
        (_, Some(h)) => {
            provenance.push(("mesh.stiffness_harmonics".into(), "given".into()));
            h
        }
        (Some(g), None) => {
            provenance.push((
                "mesh.stiffness_harmonics".into(),
                "contact-line closed form from the geometry's eps_a, eps_b".into(),
            ));
            g.contact_line_harmonics.iter().copied().unzip()
        }
        (None, None) => (Vec::new(), Vec::new()),
    };
    let mesh_stiffness = MeshStiffness {
        mean: km,
        cos: cos.iter().map(|v| v * km).collect(),
        sin: sin.iter().map(|v| v * km).collect(),
    };
    if mesh_stiffness.lower_bound() <= 0.0 {
        return Err(c.err(
            "mesh.stiffness_cos_relative",
            format!(
                "sum of harmonic magnitudes {:.4}",
                1.0 - mesh_stiffness.lower_bound() / km
            ),
            "the stiffness harmonics would make k(t) negative (their magnitudes must sum below 1)",
        ));
    }
    let half_backlash =
        c.non_negative_up_to("mesh.backlash_um", m.backlash_um, MAX_DISPLACEMENT_UM, "um")?
            * 0.5e-6;
    let pinion_torque = c.positive_up_to(
        "operating.pinion_torque_nm",
        raw.operating.pinion_torque_nm,
        MAX_TORQUE_NM,
        "N m",
    )?;
    let speed = c.positive_up_to(
        "operating.speed_rpm",
        raw.operating.speed_rpm,
        MAX_SPEED_RPM,
        "rpm",
    )?;
    let pe = &raw.pitch_error;
    let scale = c.non_negative_up_to("pitch_error.scale", pe.scale, MAX_PITCH_ERROR_SCALE, "")?;
    let amplitude_um = match (
        pe.amplitude_um,
        geo.and_then(|g| g.pitch_tolerance.as_ref()),
    ) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                "pitch_error.amplitude_um",
                "",
                "give either pitch_error.amplitude_um or pitch_error.accuracy_class, not both",
            ))
        }
        (Some(a), None) => {
            c.non_negative_up_to("pitch_error.amplitude_um", a, MAX_DISPLACEMENT_UM, "um")?
        }
        (None, Some(t)) => {
            provenance.push((
                "pitch_error.amplitude_um".into(),
                format!("ISO 1328-1:2013 f_pT, class {}, {}", t.class, t.member),
            ));
            t.amplitude_um
        }
        (None, None) => {
            if pe.accuracy_class.is_some() {
                return Err(c.err(
                    "pitch_error.accuracy_class",
                    "",
                    "needs the geometric form (a [geometry] table) to compute f_pT",
                ));
            }
            0.0
        }
    };
    if pe.tolerance_of.is_some() && pe.accuracy_class.is_none() {
        return Err(c.err(
            "pitch_error.tolerance_of",
            "",
            "only applies with pitch_error.accuracy_class",
        ));
    }
    let amplitude = amplitude_um * 1e-6 * scale;
    let mean = c.within("pitch_error.mean_um", pe.mean_um, MAX_DISPLACEMENT_UM, "um")? * 1e-6;
    let cos_b = beta_b.cos();
    let load = Load {
        stiffness: &mesh_stiffness,
        transverse_force: pinion_torque / pinion.base_radius,
        cos_b,
    };
    let tabulated =
        resolve_transmission_error_file(m, pinion_teeth, &load, &c, files, &mut provenance)?;
    let pitch_error = match tabulated {
        None => PitchError {
            mean,
            amplitude,
            phase: c
                .within("pitch_error.phase_deg", pe.phase_deg, MAX_PHASE_DEG, "deg")?
                .to_radians(),
            higher_harmonics: resolve_error_harmonics(pe, scale, &c)?,
        },
        Some(e) => {
            for (key, given) in [
                ("pitch_error.amplitude_um", pe.amplitude_um.is_some()),
                ("pitch_error.accuracy_class", pe.accuracy_class.is_some()),
                ("pitch_error.harmonics_um", pe.harmonics_um.is_some()),
            ] {
                if given {
                    return Err(c.err(
                        key,
                        "",
                        "the mesh error comes from mesh.transmission_error_file: give it there or by the pitch-error sinusoid, not both",
                    ));
                }
            }
            let mut h = e.sine_form().into_iter();
            let (a1, p1) = h.next().unwrap_or((0.0, 0.0));
            PitchError {
                mean: mean + e.mean,
                amplitude: a1,
                phase: p1,
                higher_harmonics: h.collect(),
            }
        }
    };
    let tooth_errors = resolve_tooth_errors(
        raw,
        geo,
        [pinion.teeth, gear.teeth],
        scale,
        &c,
        files,
        &mut provenance,
    )?;
    let mut pair = GearPair {
        pinion,
        gear,
        base_helix_angle: beta_b,
        excitation: Excitation {
            mesh_stiffness,
            pitch_error,
            tooth_errors,
        },
        mesh_damping: 0.0,
        mesh_damping_scope: DampingScope::from_in_separation(m.damping_in_separation),
        half_backlash,
        pinion_torque,
        pinion_speed_rpm: speed,
    };
    let me = pair.equivalent_mass();
    pair.mesh_damping = match (m.damping_n_s_per_m, m.damping_ratio) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                "mesh.damping_n_s_per_m",
                "",
                "give either mesh.damping_ratio or mesh.damping_n_s_per_m, not both",
            ))
        }
        (Some(v), None) => {
            c.non_negative_up_to("mesh.damping_n_s_per_m", v, MAX_DAMPING_N_S_PER_M, "N s/m")?
        }
        (None, Some(r)) => 2.0 * c.ratio("mesh.damping_ratio", r)? * (km * me).sqrt(),
        (None, None) => {
            return Err(c.err(
                "mesh.damping_ratio",
                "",
                "missing: give mesh.damping_ratio or mesh.damping_n_s_per_m",
            ))
        }
    };
    let system = super::assembly::resolve_assembly(raw, &pair, &c)?;
    let (solver, step_note) = resolve_solver(&raw.solver, &pair, system.as_ref(), &c)?;
    let warnings = super::plausible::warnings(raw, &pair);
    Ok(Resolved {
        pair,
        system,
        solver,
        step_note,
        geometry: front,
        provenance,
        warnings,
    })
}
