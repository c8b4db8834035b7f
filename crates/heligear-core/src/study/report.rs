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
    }
}
