//! The equations of motion: the gear-pair model ready to integrate.
//!
//! State (10 entries): `[y_p, y_g, z_p, z_g, x, y_p', y_g', z_p', z_g', x']`
//! with `x = r_bp theta_p - r_bg theta_g`. The force law is in [`force`],
//! written once for the one-case path, the batched kernel and the modal
//! linearisation; the excitation comes from the pair's
//! [`Excitation`](crate::excitation::Excitation), tabulated on the RK4 grid.

pub mod force;
pub mod nondimensional;

use crate::excitation::{ExcitationTable, MeshInputs};
use crate::integrate::{GridSystem, System};
use crate::params::GearPair;
use force::Coefficients;
use nalgebra::SVector;

pub use crate::vocab::X;
pub use force::backlash;
pub use nondimensional::NondimensionalModel;

/// The 10-entry state vector of the dimensional model.
pub type State = SVector<f64, 10>;

/// Mesh quantities at one state and instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: f64,
    /// Normal mesh force `F_n`, N.
    pub force: f64,
    /// The force while the teeth are in contact, zero while apart, N.
    pub contact_force: f64,
}

/// The dimensional gear-pair model, ready to integrate: the coefficients of
/// the force law precomputed, and the excitation tabulated on the RK4
/// half-step grid of one period of the excitation.
#[derive(Debug, Clone)]
pub struct GearPairModel {
    pair: GearPair,
    coefficients: Coefficients,
    mesh_frequency: f64,
    step: f64,
    table: ExcitationTable,
}

impl GearPairModel {
    /// Builds the model with the excitation tabulated for `steps_per_period`
    /// RK4 steps per mesh period.
    pub fn new(pair: &GearPair, steps_per_period: usize) -> Self {
        let mesh_frequency = pair.mesh_frequency();
        GearPairModel {
            pair: pair.clone(),
            coefficients: Coefficients::of(pair),
            mesh_frequency,
            step: pair.mesh_period() / steps_per_period as f64,
            table: pair.excitation.tabulate(steps_per_period, mesh_frequency),
        }
    }

    /// The constants of the force law.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coefficients
    }

    /// The excitation on the RK4 grid.
    pub fn table(&self) -> &ExcitationTable {
        &self.table
    }

    /// The parameters this model was built from.
    pub fn pair(&self) -> &GearPair {
        &self.pair
    }

    /// RK4 step, s.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Steps per mesh period.
    pub fn steps_per_period(&self) -> usize {
        self.table.steps_per_mesh_period()
    }

    /// Excitation at mesh phase `Omega t` (radians).
    pub fn excitation_at_phase(&self, phase: f64) -> MeshInputs {
        self.pair.excitation.at_phase(phase, self.mesh_frequency)
    }

    /// Excitation at time `t`, s.
    pub fn excitation(&self, t: f64) -> MeshInputs {
        self.excitation_at_phase(self.mesh_frequency * t)
    }

    /// Second time derivative of the pitch error at mesh phase `Omega t`, m/s^2.
    pub fn error_acceleration_at_phase(&self, phase: f64) -> f64 {
        self.pair
            .excitation
            .error_acceleration_at_phase(phase, self.mesh_frequency)
    }

    /// Excitation at half-step grid point `j` of the excitation period.
    #[inline(always)]
    pub fn tabulated(&self, j: usize) -> MeshInputs {
        self.table.at(j)
    }

    /// Normal mesh deflection and force.
    #[inline(always)]
    pub fn mesh(&self, ex: &MeshInputs, y: &State) -> MeshState {
        let y: &[f64; 10] = y.as_ref();
        let (deflection, rate) = force::mesh_deflection(&self.coefficients, ex, y);
        let (force, contact) = force::mesh_forces_in::<1>(
            &self.coefficients,
            &[ex.stiffness],
            &[0.0],
            deflection,
            rate,
        );
        MeshState {
            deflection,
            force,
            contact_force: if contact { force } else { 0.0 },
        }
    }

    /// Right-hand side for a given excitation.
    #[inline(always)]
    pub fn derivative_with(&self, ex: &MeshInputs, y: &State) -> State {
        let a = force::accelerations(&self.coefficients, ex, y.as_ref()).acceleration;
        State::from([y[5], y[6], y[7], y[8], y[9], a[0], a[1], a[2], a[3], a[4]])
    }

    /// Static equilibrium at `t = 0` with the mean stiffness, teeth in
    /// contact on the side the load presses (drive side for a positive
    /// torque, and touching the drive flank when unloaded), zero velocities.
    pub fn static_equilibrium(&self) -> State {
        let p = &self.pair;
        let c = &self.coefficients;
        let fy = c.mean_force;
        let fz = fy * c.sin_b / c.cos_b;
        let fnorm = fy / c.cos_b;
        let [yp, yg, zp, zg] = [
            p.pinion.transverse.static_displacement(fy),
            p.gear.transverse.static_displacement(-fy),
            p.pinion.axial.static_displacement(-fz),
            p.gear.axial.static_displacement(fz),
        ];
        let side = if fnorm < 0.0 { -1.0 } else { 1.0 };
        let delta = side * p.half_backlash + fnorm / p.excitation.mesh_stiffness.mean;
        let mut e0 = self.excitation_at_phase(0.0).error;
        if let Some(teeth) = &p.excitation.tooth_errors {
            // The pairs in the zone at t = 0 in proportion to their shares.
            let (shares, errors) = teeth.pairs_at(0.0);
            e0 += shares.iter().zip(&errors).map(|(s, e)| s * e).sum::<f64>();
        }
        let x = (delta - (zp - zg) * c.sin_b) / c.cos_b + yp - yg + e0;
        let mut s = State::zeros();
        s[0] = yp;
        s[1] = yg;
        s[2] = zp;
        s[3] = zg;
        s[X] = x;
        s
    }

    /// Pinion and gear angular accelerations from the rotation equations,
    /// rad/s^2, for a normal mesh force `F_n`.
    pub fn angular_accelerations(&self, mesh_force: f64) -> (f64, f64) {
        let p = &self.pair;
        let fy = mesh_force * self.coefficients.cos_b;
        (
            (p.pinion_torque - fy * p.pinion.base_radius) / p.pinion.polar_inertia,
            (-p.gear_torque() + fy * p.gear.base_radius) / p.gear.polar_inertia,
        )
    }
}

impl System<10> for GearPairModel {
    /// The right-hand side at time `t`, evaluating the excitation (and with
    /// per-tooth errors each pair in the zone) directly.
    fn derivative(&self, t: f64, y: &State) -> State {
        let ex = self.excitation(t);
        match &self.pair.excitation.tooth_errors {
            None => self.derivative_with(&ex, y),
            Some(teeth) => {
                let (shares, errors) = teeth.pairs_at(t * self.pair.mesh_frequency_hz());
                let k: Vec<f64> = shares.iter().map(|s| ex.stiffness * s).collect();
                let o: Vec<f64> = errors.iter().map(|e| e * self.coefficients.cos_b).collect();
                let a = force::accelerations_of_pairs(&self.coefficients, &ex, &k, &o, y.as_ref())
                    .acceleration;
                State::from([y[5], y[6], y[7], y[8], y[9], a[0], a[1], a[2], a[3], a[4]])
            }
        }
    }
}

impl GridSystem<10> for GearPairModel {
    /// The right-hand side at half-step grid point `j` of the excitation's
    /// period (`0..=2 spp P`): point `j mod 2 spp` of mesh period
    /// `j / 2 spp`, from the table the kernel reads.
    #[inline(always)]
    fn derivative_on_grid(&self, j: usize, y: &State) -> State {
        let grid = 2 * self.table.steps_per_mesh_period();
        let ex = self.table.at(j % grid);
        if self.pair.excitation.tooth_errors.is_none() {
            return self.derivative_with(&ex, y);
        }
        let n = (j / grid) % self.table.period_mesh_periods();
        let slots = self.table.slots();
        let k: Vec<f64> = (0..slots)
            .map(|m| self.table.slot_stiffness(j % grid, m))
            .collect();
        let o: Vec<f64> = (0..slots)
            .map(|m| self.table.opening(n, m) * self.coefficients.cos_b)
            .collect();
        let a =
            force::accelerations_of_pairs(&self.coefficients, &ex, &k, &o, y.as_ref()).acceleration;
        State::from([y[5], y[6], y[7], y[8], y[9], a[0], a[1], a[2], a[3], a[4]])
    }
}
