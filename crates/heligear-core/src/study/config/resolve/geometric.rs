//! The geometric form: involute geometry, blank masses and inertias, the
//! ISO 6336-1 method B mesh stiffness and the ISO 1328-1 single pitch
//! tolerance.

use crate::error::ConfigError;
use crate::geometry::{self, Blank, PairGeometry, StiffnessInputs, ToleranceGear, WebbedBlank};
use crate::study::config::check::{
    Checker, MAX_DENSITY_KG_M3, MAX_LENGTH_MM, MAX_MODULE_MM, MAX_TORQUE_NM,
    MAX_YOUNGS_MODULUS_GPA, MIN_LENGTH_MM, MIN_MODULE_MM,
};
use crate::study::config::raw::{RawConfig, RawGeometry};
use serde::Serialize;

/// The geometric front of a case: derived geometry and the standards' values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryReport {
    /// Involute geometry of the pair (SI).
    pub derived: geometry::DerivedGeometry,
    /// Blank masses `[pinion, gear]`, kg.
    pub blank_mass_kg: [f64; 2],
    /// Blank polar moments of inertia `[pinion, gear]`, kg m^2.
    pub blank_inertia_kg_m2: [f64; 2],
    /// ISO 6336-1 method B stiffness with its intermediates.
    pub iso6336: geometry::MeshStiffness,
    /// Young's modulus factor applied to `c'` (1 for steel, 206 GPa).
    pub material_factor: f64,
    /// Stiffness harmonics from the contact-line closed form, `(a_n/k_m, c_n/k_m)`.
    pub contact_line_harmonics: Vec<(f64, f64)>,
    /// ISO 1328-1:2013 single pitch tolerance used for the pitch error.
    pub pitch_tolerance: Option<PitchTolerance>,
    /// The data of pinion and gear that ISO 1328-1's tolerances need.
    #[serde(skip)]
    pub tolerance_gears: [ToleranceGear; 2],
}

/// Whose single pitch tolerance sets the pitch-error amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Member {
    /// The pinion's.
    Pinion,
    /// The gear's.
    Gear,
    /// Both, as two independent deviations along the same line of action
    /// (root sum of squares).
    Combined,
}

impl Member {
    /// `pinion`, `gear` or `combined`, as configs write it.
    pub fn name(self) -> &'static str {
        match self {
            Member::Pinion => "pinion",
            Member::Gear => "gear",
            Member::Combined => "combined",
        }
    }

    /// Parses a config's spelling.
    pub fn from_name(name: &str) -> Option<Member> {
        [Member::Pinion, Member::Gear, Member::Combined]
            .into_iter()
            .find(|m| m.name() == name)
    }
}

impl std::fmt::Display for Member {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The ISO 1328-1 single pitch tolerance behind a pitch-error amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PitchTolerance {
    /// Flank tolerance class.
    pub class: u32,
    /// Whose tolerance.
    pub member: Member,
    /// `f_pT` of the pinion before and after the standard's rounding, um.
    pub pinion_um: [f64; 2],
    /// `f_pT` of the gear before and after rounding, um.
    pub gear_um: [f64; 2],
    /// The amplitude used (before any sweep scale), um.
    pub amplitude_um: f64,
}

/// Young's modulus of steel that ISO 6336-1's `c'_th` assumes, GPa.
pub const STEEL_YOUNGS_MODULUS_GPA: f64 = 206.0;

pub(crate) fn resolve_geometry(
    raw: &RawConfig,
    g: &RawGeometry,
    c: &Checker,
) -> Result<GeometryReport, ConfigError> {
    let geo_err = |key: &str, e: geometry::GeometryError| c.err(key, "", &e.to_string());
    let mn = c.length_mm(
        "geometry.normal_module_mm",
        g.normal_module_mm,
        MIN_MODULE_MM,
        MAX_MODULE_MM,
        "module",
    )? * 1e-3;
    let alpha_n = c.range(
        "geometry.normal_pressure_angle_deg",
        g.normal_pressure_angle_deg,
        0.0,
        45.0,
        "deg",
    )?;
    if alpha_n <= 0.0 {
        return Err(c.err(
            "geometry.normal_pressure_angle_deg",
            alpha_n,
            "expected a positive angle",
        ));
    }
    let beta = c.range(
        "geometry.helix_angle_deg",
        g.helix_angle_deg,
        0.0,
        45.0,
        "deg",
    )?;
    let b = c.length_mm(
        "geometry.face_width_mm",
        g.face_width_mm,
        MIN_LENGTH_MM,
        MAX_LENGTH_MM,
        "face width",
    )? * 1e-3;
    let teeth = |name: &str, t: i64| -> Result<u32, ConfigError> {
        Ok(c.count(&format!("{name}.teeth"), t, 5, 100_000)? as u32)
    };
    let coef =
        |key: String, v: Option<f64>, default: f64, lo: f64, hi: f64| -> Result<f64, ConfigError> {
            match v {
                Some(v) => c.range(&key, v, lo, hi, ""),
                None => Ok(default),
            }
        };
    let bodies = [&raw.pinion, &raw.gear];
    let mut pg = PairGeometry::new(
        mn,
        [
            teeth("pinion", raw.pinion.teeth)?,
            teeth("gear", raw.gear.teeth)?,
        ],
        alpha_n.to_radians(),
        beta.to_radians(),
        b,
    );
    for (i, (name, body)) in ["pinion", "gear"].iter().zip(bodies).enumerate() {
        pg.profile_shift[i] = coef(
            format!("{name}.profile_shift"),
            body.profile_shift,
            0.0,
            -2.0,
            3.0,
        )?;
        pg.addendum_coefficient[i] = coef(
            format!("{name}.addendum_coefficient"),
            body.addendum_coefficient,
            1.0,
            0.0,
            3.0,
        )?;
        pg.dedendum_coefficient[i] = coef(
            format!("{name}.dedendum_coefficient"),
            body.dedendum_coefficient,
            1.25,
            0.0,
            3.0,
        )?;
    }
    if let Some(a) = g.centre_distance_mm {
        pg.centre_distance =
            Some(c.positive_up_to("geometry.centre_distance_mm", a, MAX_LENGTH_MM, "mm")? * 1e-3);
    }
    let derived = geometry::derive(&pg).map_err(|e| geo_err("geometry", e))?;
    let material = raw.material.as_ref().ok_or_else(|| {
        c.err(
            "material.density_kg_m3",
            "",
            "missing: the geometric form needs [material] density_kg_m3 for the blank masses",
        )
    })?;
    let density = c.positive_up_to(
        "material.density_kg_m3",
        material.density_kg_m3,
        MAX_DENSITY_KG_M3,
        "kg/m^3",
    )?;
    let youngs = match material.youngs_modulus_gpa {
        Some(e) => c.positive_up_to(
            "material.youngs_modulus_gpa",
            e,
            MAX_YOUNGS_MODULUS_GPA,
            "GPa",
        )?,
        None => STEEL_YOUNGS_MODULUS_GPA,
    };
    if let Some(nu) = material.poisson_ratio {
        c.range("material.poisson_ratio", nu, 0.0, 0.5, "")?;
    }
    let mut mass = [0.0; 2];
    let mut inertia = [0.0; 2];
    let mut web: Option<WebbedBlank> = None;
    for (i, (name, body)) in ["pinion", "gear"].iter().zip(bodies).enumerate() {
        let blank = match body.bore_diameter_mm {
            None => Blank::SolidDisc,
            Some(d) => Blank::DiscWithBore {
                bore_diameter: c.positive_up_to(
                    &format!("{name}.bore_diameter_mm"),
                    d,
                    MAX_LENGTH_MM,
                    "mm",
                )? * 1e-3,
            },
        };
        let (m, j) = geometry::mass_and_inertia(&blank, derived.reference_radii[i], b, density)
            .map_err(|e| geo_err(&format!("{name}.bore_diameter_mm"), e))?;
        mass[i] = m;
        inertia[i] = j;
        match (body.web_thickness_mm, body.rim_thickness_mm) {
            (Some(w), Some(r)) => {
                let w = WebbedBlank {
                    web_thickness: c.positive_up_to(
                        &format!("{name}.web_thickness_mm"),
                        w,
                        MAX_LENGTH_MM,
                        "mm",
                    )? * 1e-3,
                    rim_thickness: c.positive_up_to(
                        &format!("{name}.rim_thickness_mm"),
                        r,
                        MAX_LENGTH_MM,
                        "mm",
                    )? * 1e-3,
                };
                // One C_R for the pair: the thinner web (the more flexible blank) governs.
                if web.is_none_or(|o| w.web_thickness < o.web_thickness) {
                    web = Some(w);
                }
            }
            (None, None) => {}
            _ => {
                return Err(c.err(
                    &format!("{name}.web_thickness_mm"),
                    "",
                    "give both web_thickness_mm and rim_thickness_mm for a webbed blank, or neither for a solid one",
                ))
            }
        }
    }
    let torque = c.positive_up_to(
        "operating.pinion_torque_nm",
        raw.operating.pinion_torque_nm,
        MAX_TORQUE_NM,
        "N m",
    )?;
    let mut inputs = StiffnessInputs::new(torque);
    if let Some(ka) = g.application_factor {
        inputs.application_factor = c.range("geometry.application_factor", ka, 1.0, 10.0, "")?;
    }
    inputs.web = web;
    let mut iso = geometry::mean_mesh_stiffness(&pg, &inputs)
        .map_err(|e| geo_err("mesh.mean_stiffness_n_per_m (ISO 6336-1)", e))?;
    // ISO 6336-1: c'_th holds for steel on steel; other materials scale c' by E / E_steel.
    let material_factor = youngs / STEEL_YOUNGS_MODULUS_GPA;
    iso.single_stiffness *= material_factor;
    iso.mesh_stiffness *= material_factor;
    iso.mean_mesh_stiffness *= material_factor;
    let n = match raw.mesh.stiffness_harmonics {
        Some(n) => c.count("mesh.stiffness_harmonics", n, 0, 100)?,
        None => 5,
    };
    let harmonics = geometry::contact_line_harmonics(
        derived.transverse_contact_ratio,
        derived.overlap_ratio,
        n,
    )
    .map_err(|e| geo_err("mesh.stiffness_harmonics", e))?;
    let pe = &raw.pitch_error;
    let pitch_tolerance = match pe.accuracy_class {
        None => None,
        Some(class) => {
            let class = c.count("pitch_error.accuracy_class", class, 1, 11)? as u32;
            let tol = |i: usize| -> Result<[f64; 2], ConfigError> {
                let gear = ToleranceGear::of_member(&pg, i).map_err(|e| geo_err("geometry", e))?;
                let t = geometry::single_pitch_tolerance(&gear, class)
                    .map_err(|e| geo_err("pitch_error.accuracy_class (ISO 1328-1:2013)", e))?;
                Ok([t.unrounded * 1e6, t.rounded * 1e6])
            };
            let (p, q) = (tol(0)?, tol(1)?);
            let member = match pe.tolerance_of.as_deref() {
                None => Member::Pinion,
                Some(name) => Member::from_name(name).ok_or_else(|| {
                    c.err(
                        "pitch_error.tolerance_of",
                        format!("{name:?}"),
                        "expected \"pinion\", \"gear\" or \"combined\"",
                    )
                })?,
            };
            let amplitude_um = match member {
                Member::Pinion => p[1],
                Member::Gear => q[1],
                // Two independent single pitch deviations along the same line of action.
                Member::Combined => p[1].hypot(q[1]),
            };
            Some(PitchTolerance {
                class,
                member,
                pinion_um: p,
                gear_um: q,
                amplitude_um,
            })
        }
    };
    Ok(GeometryReport {
        derived,
        blank_mass_kg: mass,
        blank_inertia_kg_m2: inertia,
        iso6336: iso,
        material_factor,
        contact_line_harmonics: harmonics,
        pitch_tolerance,
        tolerance_gears: [
            ToleranceGear::of_member(&pg, 0).map_err(|e| geo_err("geometry", e))?,
            ToleranceGear::of_member(&pg, 1).map_err(|e| geo_err("geometry", e))?,
        ],
    })
}
