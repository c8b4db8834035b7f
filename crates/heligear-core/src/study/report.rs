//! The parameter report of a case: resolved, derived and non-dimensional
//! values and the natural modes, as shown by `heligear params` and written
//! to `run.json`.

use super::config::GeometryReport;
use super::{Case, CaseReport};
use crate::modal::{self, Mode};
use crate::params::{GearPair, Nondimensional};
use serde::Serialize;

/// Values derived from the resolved parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Derived {
    /// Equivalent mass `m_e`, kg.
    pub equivalent_mass_kg: f64,
    /// Gear torque in static balance, N m.
    pub gear_torque_nm: f64,
    /// Static transverse mesh force `F_m = T_p / r_bp`, N.
    pub mean_mesh_force_n: f64,
    /// Static normal mesh force, N.
    pub static_normal_force_n: f64,
    /// Static elastic normal mesh deflection (beyond half backlash), um.
    pub static_mesh_deflection_um: f64,
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Mesh period, s.
    pub mesh_period_s: f64,
    /// `omega_n / (2 pi) = sqrt(k_m/m_e) / (2 pi)`, Hz.
    pub mesh_natural_frequency_hz: f64,
    /// Harmonic magnitudes `sqrt(a_n^2 + c_n^2)/k_m`, `n = 1..=N`.
    pub stiffness_harmonic_magnitudes: Vec<f64>,
    /// Stiffness range over a mesh period, N/m (lower and upper bounds).
    pub stiffness_bounds_n_per_m: [f64; 2],
    /// Pitch-error amplitude `e_r` after any scale, um.
    pub pitch_error_amplitude_um: f64,
    /// RK4 step, s.
    pub step_s: f64,
    /// Whether the mesh damping acts while the teeth are apart
    /// (`mesh.damping_in_separation`; true is the paper's model).
    pub mesh_damping_in_separation: bool,
}

/// Everything `heligear params` shows for one case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterReport {
    /// Resolved parameters, SI.
    pub resolved: GearPair,
    /// Derived values.
    pub derived: Derived,
    /// Non-dimensional set (docs/model/04-dimensionless.md).
    pub nondimensional: Nondimensional,
    /// Natural modes of the linearised model, lowest first.
    pub modes: Vec<Mode>,
    /// Solver settings used.
    pub solver: crate::solve::SolverSettings,
    /// What the step-size guard checked or chose.
    pub step_note: String,
    /// Geometry and the standards' values, for the geometric form.
    pub geometry: Option<GeometryReport>,
    /// Where each model quantity came from.
    pub provenance: Vec<(String, String)>,
    /// The per-tooth pitch deviations, when the pair has them (left out of
    /// the JSON otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tooth_errors: Option<ToothErrorReport>,
    /// Valid inputs where the model means little, each naming its key
    /// (left out of the JSON when there are none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<crate::study::Warning>,
    /// ISO 6336-1 method B dynamic factor `K_v` of the pair at its speed
    /// (always there for the geometric form; left out of the JSON when the
    /// config lacks its inputs, and `dynamic_factor_missing` says why).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_factor: Option<IsoDynamicFactor>,
    /// Why `dynamic_factor` is absent (left out of the JSON when it is there).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dynamic_factor_missing: Option<String>,
    /// The system the config assembles around the pair, when it does (left
    /// out of the JSON for the pair alone, whose modes are `modes`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub system: Option<SystemReport>,
}

/// A system's elements and its natural frequencies, for `heligear params`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SystemReport {
    /// The system, SI.
    pub system: crate::system::System,
    /// The names of its coordinates, in state order.
    pub coordinates: Vec<String>,
    /// Its undamped natural frequencies, Hz, lowest first, with each mesh at
    /// its mean stiffness and the teeth in contact
    /// ([`modal::system_angular_frequencies`]).
    pub natural_frequencies_hz: Vec<f64>,
}

impl SystemReport {
    /// The report of `system`.
    pub fn of(system: &crate::system::System) -> SystemReport {
        let mean = |m: usize| system.meshes[m].excitation.mesh_stiffness.mean;
        SystemReport {
            system: system.clone(),
            coordinates: system
                .map()
                .coordinates
                .iter()
                .map(|c| c.name.clone())
                .collect(),
            natural_frequencies_hz: modal::system_angular_frequencies(system, mean)
                .into_iter()
                .map(|w| w / (2.0 * std::f64::consts::PI))
                .collect(),
        }
    }
}

/// The ISO 6336-1 method B dynamic factor of a case and where its
/// deviations came from (docs/model/05-standards.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IsoDynamicFactor {
    /// Where `f_pb` and `f_falpha` came from, and the running-in and tip
    /// relief assumed.
    pub inputs: String,
    /// The factor with every intermediate.
    #[serde(flatten)]
    pub factor: crate::geometry::DynamicFactor,
}

/// The ISO 6336-1 method B dynamic factor of a case: the resolved pair's
/// inertias, base radii and speed, and the geometric form's ISO 6336-1
/// stiffness, line load and contact ratio. `f_pb` is the larger of the two
/// members' ISO 1328-1 single pitch tolerances (rounded) and `f_falpha` the
/// ISO 1328-1 profile form tolerance of the same class; without a class,
/// `f_pb` is the largest pitch deviation the case excites (per-tooth
/// deviations or the amplitude `e_r`) and `f_falpha = 0`. No running-in
/// allowance (`y_p = y_f = 0`) and no tip relief (`C_a = 0`). `Err` says why
/// it cannot be computed.
pub fn iso_dynamic_factor(case: &Case, report: &CaseReport) -> Result<IsoDynamicFactor, String> {
    use crate::geometry::{dynamic_factor, profile_form_tolerance, DynamicFactorInputs};
    let Some(geo) = report.geometry.as_ref() else {
        return Err(
            "needs the geometric form (a [geometry] table): the lumped and \
                    dimensionless forms give no face width b, reference diameter d_1, \
                    ISO 6336-1 c' or line load F_t K_A / b"
                .to_string(),
        );
    };
    let p = &case.pair;
    let (f_pb, f_fa, inputs) = match &geo.pitch_tolerance {
        Some(t) => {
            let profile = |i: usize| {
                profile_form_tolerance(&geo.tolerance_gears[i], t.class).map(|f| f.rounded)
            };
            let f_fa = profile(0)
                .and_then(|a| profile(1).map(|b| a.max(b)))
                .map_err(|e| e.to_string())?;
            let f_pb = t.pinion_um[1].max(t.gear_um[1]) * 1e-6;
            (
                f_pb,
                f_fa,
                format!(
                    "ISO 1328-1 class {}: f_pb = larger rounded f_pT of pinion and gear, \
                     f_falpha = rounded f_falphaT; y_p = y_f = 0, C_a = 0",
                    t.class
                ),
            )
        }
        None => {
            let f_pb = match report_tooth_deviation(p) {
                Some(d) => d,
                None => p.excitation.pitch_error.amplitude.abs(),
            };
            (
                f_pb,
                0.0,
                "no accuracy class: f_pb = the largest pitch deviation of the case, \
                 f_falpha = 0; y_p = y_f = 0, C_a = 0"
                    .to_string(),
            )
        }
    };
    let iso = &geo.iso6336;
    let inputs_si = DynamicFactorInputs {
        pinion_teeth: p.pinion.teeth,
        gear_teeth: p.gear.teeth,
        pinion_speed_rpm: p.pinion_speed_rpm,
        polar_inertia: [p.pinion.polar_inertia, p.gear.polar_inertia],
        base_radii: [p.pinion.base_radius, p.gear.base_radius],
        face_width: geo.tolerance_gears[0].face_width,
        pinion_reference_diameter: 2.0 * geo.derived.reference_radii[0],
        single_stiffness: iso.single_stiffness * 1e9,
        mesh_stiffness: iso.mesh_stiffness * 1e9,
        line_load: iso.line_load * 1e3,
        total_contact_ratio: geo.derived.total_contact_ratio,
        base_pitch_deviation: f_pb,
        profile_form_deviation: f_fa,
        pitch_running_in: 0.0,
        profile_running_in: 0.0,
        tip_relief: 0.0,
    };
    let factor = dynamic_factor(&inputs_si).map_err(|e| e.to_string())?;
    Ok(IsoDynamicFactor { inputs, factor })
}

/// The largest single pitch deviation of the per-tooth errors, m.
fn report_tooth_deviation(pair: &GearPair) -> Option<f64> {
    use crate::geometry::deviations::largest_single;
    let t = pair.excitation.tooth_errors.as_ref()?;
    Some(largest_single(&t.pinion).max(largest_single(&t.gear)))
}

/// The pitch deviations of one member's teeth, um.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MemberDeviations {
    /// Number of teeth `z`.
    pub teeth: usize,
    /// Largest single pitch deviation `max |f_p,k|`, um.
    pub largest_single_um: f64,
    /// Total cumulative pitch deviation `F_p = max F_p,k - min F_p,k`, um.
    pub cumulative_range_um: f64,
}

/// What the per-tooth pitch deviations of a case are and where they came
/// from (docs/model/10-tooth-errors.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToothErrorReport {
    /// The hunting-tooth cycle `lcm(z_p, z_g)` after which the excitation
    /// repeats, mesh periods.
    pub cycle_mesh_periods: usize,
    /// Pinion and gear revolutions in one cycle.
    pub cycle_revolutions: [usize; 2],
    /// Tooth pairs the mesh force sums in each RK4 stage (the pairs that can
    /// be in the zone at once, `ceil(eps_a + eps_b)`, at least two).
    pub tooth_pairs_per_stage: usize,
    /// The pinion's teeth, as resolved (after any scale).
    pub pinion: MemberDeviations,
    /// The gear's teeth.
    pub gear: MemberDeviations,
    /// The provenance lines of the deviations (`pitch_error.*` keys: each
    /// file read with its rows and hash, the closure of single deviations,
    /// a random draw's tolerances and drawn values), in resolution order.
    pub provenance: Vec<(String, String)>,
}

/// The tooth-error report of a pair, `None` without per-tooth errors.
/// `provenance` is the case's; its `pitch_error.*` lines are kept.
pub fn tooth_error_report(
    pair: &GearPair,
    provenance: &[(String, String)],
) -> Option<ToothErrorReport> {
    use crate::geometry::deviations::{cumulative_range, largest_single};
    let t = pair.excitation.tooth_errors.as_ref()?;
    let member = |cumulative: &[f64]| MemberDeviations {
        teeth: cumulative.len(),
        largest_single_um: largest_single(cumulative) * 1e6,
        cumulative_range_um: cumulative_range(cumulative) * 1e6,
    };
    let cycle = t.cycle_mesh_periods();
    Some(ToothErrorReport {
        cycle_mesh_periods: cycle,
        cycle_revolutions: [cycle / t.pinion.len().max(1), cycle / t.gear.len().max(1)],
        tooth_pairs_per_stage: pair.excitation.slots(),
        pinion: member(&t.pinion),
        gear: member(&t.gear),
        provenance: provenance
            .iter()
            .filter(|(k, _)| k.starts_with("pitch_error"))
            .cloned()
            .collect(),
    })
}

/// Derived values of a resolved pair.
pub fn derived(pair: &GearPair, steps_per_mesh_period: usize) -> Derived {
    Derived {
        equivalent_mass_kg: pair.equivalent_mass(),
        gear_torque_nm: pair.gear_torque(),
        mean_mesh_force_n: pair.mean_mesh_force(),
        static_normal_force_n: pair.static_normal_force(),
        static_mesh_deflection_um: pair.static_mesh_deflection() * 1e6,
        mesh_frequency_hz: pair.mesh_frequency_hz(),
        mesh_period_s: pair.mesh_period(),
        mesh_natural_frequency_hz: pair.mesh_natural_frequency() / (2.0 * std::f64::consts::PI),
        stiffness_harmonic_magnitudes: pair.excitation.mesh_stiffness.relative_magnitudes(),
        stiffness_bounds_n_per_m: [
            pair.excitation.mesh_stiffness.lower_bound(),
            pair.excitation.mesh_stiffness.upper_bound(),
        ],
        pitch_error_amplitude_um: pair.excitation.pitch_error.amplitude * 1e6,
        step_s: pair.mesh_period() / steps_per_mesh_period as f64,
        mesh_damping_in_separation: pair.mesh_damping_scope.in_separation(),
    }
}

/// The parameter report of a case, with what its validation found out.
pub fn parameter_report(case: &Case, report: &CaseReport) -> ParameterReport {
    let dynamic = iso_dynamic_factor(case, report);
    ParameterReport {
        resolved: case.pair.clone(),
        derived: derived(&case.pair, case.solver.steps_per_mesh_period),
        nondimensional: case.pair.nondimensional(),
        modes: modal::modes(&case.pair),
        solver: case.solver,
        step_note: report.step_note.clone(),
        warnings: report.warnings.clone(),
        geometry: report.geometry.clone(),
        provenance: report.provenance.clone(),
        tooth_errors: tooth_error_report(&case.pair, &report.provenance),
        dynamic_factor: dynamic.as_ref().ok().cloned(),
        dynamic_factor_missing: dynamic.err(),
        system: case.system.as_ref().map(SystemReport::of),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    /// The base case of a shipped config (no sweep), with `edit` applied to its table.
    fn base(text: &str, edit: impl FnOnce(&mut toml::Table)) -> ParameterReport {
        let config = Config::from_toml_str(text, "c.toml").unwrap();
        let mut table = config.table().clone();
        table.remove("sweep");
        edit(&mut table);
        let study = Config::from_table(table, "c.toml").study().unwrap();
        parameter_report(&study.case(0), &study.report(0))
    }

    #[test]
    fn geometric_baseline_reports_the_iso_dynamic_factor() {
        let r = base(include_str!("../../../../configs/baseline.toml"), |_| {});
        let d = r.dynamic_factor.as_ref().expect("geometric form has K_v");
        assert!(r.dynamic_factor_missing.is_none());
        // The worked example of geometry::dynamic_factor (ISO 6336-1:2006 6.3.4,
        // formula 13): K_v = 1.0505061470036705, N = 0.11291493673912559.
        let f = &d.factor;
        assert!((f.k_v - 1.0505061470036705).abs() <= 1e-9 * 1.0505061470036705);
        assert!((f.resonance_ratio - 0.11291493673912559).abs() <= 1e-9 * 0.113);
        assert_eq!(f.deviations_um, [6.5, 6.5]);
        assert!(d.inputs.contains("ISO 1328-1 class 5"), "{}", d.inputs);
        // n_E1 is the mesh resonance of the lumped model: 60 f_n / z_1.
        let f_n = r.derived.mesh_natural_frequency_hz;
        assert!((f.resonance_speed_rpm - 60.0 * f_n / 25.0).abs() < 1e-9 * f.resonance_speed_rpm);
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["dynamic_factor"]["range"], "subcritical");
        assert!(json["dynamic_factor"]["k_v"].is_f64());
        assert!(json.get("dynamic_factor_missing").is_none());
    }

    #[test]
    fn lumped_baseline_says_why_there_is_no_dynamic_factor() {
        let r = base(
            include_str!("../../../../configs/baseline-lumped.toml"),
            |_| {},
        );
        assert!(r.dynamic_factor.is_none());
        let why = r.dynamic_factor_missing.as_deref().unwrap();
        assert!(why.contains("geometric form"), "{why}");
        let json = serde_json::to_value(&r).unwrap();
        assert!(json.get("dynamic_factor").is_none());
        assert!(json["dynamic_factor_missing"].is_string());
    }

    #[test]
    fn without_a_class_the_excited_deviation_is_f_pb() {
        let r = base(include_str!("../../../../configs/baseline.toml"), |t| {
            let pe = t["pitch_error"].as_table_mut().unwrap();
            pe.remove("accuracy_class");
            pe.remove("tolerance_of");
            pe.insert("amplitude_um".into(), toml::Value::Float(4.0));
        });
        let d = r.dynamic_factor.as_ref().unwrap();
        assert!((d.factor.deviations_um[0] - 4.0).abs() < 1e-12);
        assert_eq!(d.factor.deviations_um[1], 0.0);
        assert!(d.inputs.contains("no accuracy class"), "{}", d.inputs);
        // B_p scales with f_pb: 4 / 6.5 of the baseline's 0.64731459486958880.
        assert!((d.factor.b_p - 0.6473145948695888 * 4.0 / 6.5).abs() < 1e-12);
    }
}
