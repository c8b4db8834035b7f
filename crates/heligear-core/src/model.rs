//! The equations of motion of MODEL.md sections 2 and 3.
//!
//! State (10 entries): `[y_p, y_g, z_p, z_g, x, y_p', y_g', z_p', z_g', x']`
//! with `x = r_bp theta_p - r_bg theta_g`. The normal mesh deflection is
//!
//! ```text
//! delta_n = (x - y_p + y_g - e(t)) cos(beta_b) + (z_p - z_g) sin(beta_b)
//! F_n     = k(t) f(delta_n) + c_m delta_n'
//! ```
//!
//! and every generalized force is `-F_n d(delta_n)/dq`, which gives the
//! signs of the paper's dimensional equations exactly.

use crate::integrate::{GridSystem, System};
use crate::params::GearPair;
use nalgebra::SVector;
use std::f64::consts::PI;

/// The 10-entry state vector of the dimensional model.
pub type State = SVector<f64, 10>;

/// Index of `x = r_bp theta_p - r_bg theta_g` in the state.
pub const X: usize = 4;

/// Backlash dead zone with half backlash `b >= 0`: `d - b` above `b`, zero in
/// `[-b, b]`, `d + b` below `-b`.
///
/// Written as `d - clamp(d, -b, b)`, which is exact in floating point (in the
/// gap the result is `d - d = 0`) and free of data-dependent branches. The
/// clamp is two compare-selects, which compile to one `maxsd`/`minsd` each
/// (`f64::max`/`min` would add NaN fix-ups to the critical path of the
/// step); a NaN deflection stays NaN.
#[inline(always)]
pub fn backlash(d: f64, b: f64) -> f64 {
    let lower = if -b > d { -b } else { d };
    let clamped = if b < lower { b } else { lower };
    d - clamped
}

/// Time-dependent inputs of the right-hand side at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excitation {
    /// Mesh stiffness `k(t)`, N/m.
    pub stiffness: f64,
    /// Pitch error `e(t)`, m.
    pub error: f64,
    /// `e'(t)`, m/s.
    pub error_rate: f64,
}

/// Mesh quantities at one state and instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshState {
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: f64,
    /// Normal mesh force `F_n`, N.
    pub force: f64,
}

/// Derived constants of the right-hand side, for the batched kernel.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ModelConsts {
    pub(crate) cos_b: f64,
    pub(crate) sin_b: f64,
    pub(crate) inv_mp: f64,
    pub(crate) inv_mg: f64,
    pub(crate) inv_me: f64,
    pub(crate) mean_force: f64,
}

type Circle = std::rc::Rc<(Vec<f64>, Vec<f64>)>;

thread_local! {
    /// The last angle table built on this thread: the lanes of a batch and
    /// the cases of a sweep share their grid.
    static CIRCLE: std::cell::RefCell<Option<(usize, Circle)>> =
        const { std::cell::RefCell::new(None) };
}

/// `cos` and `sin` of `2 pi m / n` for `m = 0..n` (the same bits whichever
/// thread computes them).
fn unit_circle(n: usize) -> Circle {
    CIRCLE.with(|c| {
        let mut c = c.borrow_mut();
        match &*c {
            Some((size, table)) if *size == n => table.clone(),
            _ => {
                let table: Circle = std::rc::Rc::new(
                    (0..n)
                        .map(|m| {
                            let (s, c) = (2.0 * PI * m as f64 / n as f64).sin_cos();
                            (c, s)
                        })
                        .unzip(),
                );
                *c = Some((n, table.clone()));
                table
            }
        }
    })
}

/// The dimensional gear-pair model, ready to integrate: inverse masses and
/// direction cosines precomputed, and the excitation tabulated on the RK4
/// half-step grid of one mesh period.
#[derive(Debug, Clone)]
pub struct GearPairModel {
    pair: GearPair,
    cos_b: f64,
    sin_b: f64,
    inv_mp: f64,
    inv_mg: f64,
    inv_me: f64,
    mean_force: f64,
    mesh_frequency: f64,
    steps_per_period: usize,
    step: f64,
    table: Vec<Excitation>,
}

impl GearPairModel {
    /// Builds the model with the excitation tabulated for `steps_per_period`
    /// RK4 steps per mesh period (`2 * steps_per_period + 1` grid points).
    pub fn new(pair: &GearPair, steps_per_period: usize) -> Self {
        let me = pair.equivalent_mass();
        let mesh_frequency = pair.mesh_frequency();
        let mut model = GearPairModel {
            pair: pair.clone(),
            cos_b: pair.base_helix_angle.cos(),
            sin_b: pair.base_helix_angle.sin(),
            // Rigid supports: no transverse or axial motion at all.
            inv_mp: if pair.rigid_supports {
                0.0
            } else {
                1.0 / pair.pinion.mass
            },
            inv_mg: if pair.rigid_supports {
                0.0
            } else {
                1.0 / pair.gear.mass
            },
            inv_me: 1.0 / me,
            mean_force: pair.mean_mesh_force(),
            mesh_frequency,
            steps_per_period,
            step: pair.mesh_period() / steps_per_period as f64,
            table: Vec::new(),
        };
        model.table = model.grid_table();
        model
    }

    /// The excitation on the half-step grid of one period, `2 steps + 1`
    /// points (the last equal to the first).
    ///
    /// Every period sees the same bits, as the table is indexed by the
    /// integer half step, not by an accumulated time. Harmonic `n` at point
    /// `j` reads `cos` and `sin` of `2 pi ((n j) mod grid) / grid` from one
    /// table of the grid's angles, so each angle is reduced exactly and
    /// there is no trigonometric call per harmonic and point; phase offsets
    /// enter through `sin(a + phi) = sin a cos phi + cos a sin phi`. The
    /// values agree with [`excitation_at_phase`](Self::excitation_at_phase)
    /// to a few units in the last place (the test
    /// `grid_table_agrees_with_the_direct_evaluation`).
    fn grid_table(&self) -> Vec<Excitation> {
        let grid = 2 * self.steps_per_period;
        let circle = unit_circle(grid);
        let (cos, sin) = (&circle.0, &circle.1);
        let k = &self.pair.mesh_stiffness;
        let w = self.mesh_frequency;
        let terms = self.error_terms();
        (0..=grid)
            .map(|j| {
                let j = j % grid;
                let at = |n: usize| {
                    let m = (n * j) % grid;
                    (cos[m], sin[m])
                };
                let mut stiffness = k.mean;
                for (i, (a, c)) in k.cos.iter().zip(&k.sin).enumerate() {
                    let (cn, sn) = at(i + 1);
                    stiffness += a * cn + c * sn;
                }
                let mut error = self.pair.pitch_error.mean;
                let mut error_rate = -0.0;
                for &(n, a, cphi, sphi) in &terms {
                    let (cn, sn) = at(n);
                    error += a * (sn * cphi + cn * sphi);
                    error_rate += a * n as f64 * w * (cn * cphi - sn * sphi);
                }
                Excitation {
                    stiffness,
                    error,
                    error_rate,
                }
            })
            .collect()
    }

    /// `e''` at the full steps `p = 0..steps` of a period (grid point `2 p`),
    /// from the same angle table as [`tabulated`](Self::tabulated), m/s^2.
    pub(crate) fn error_acceleration_table(&self) -> Vec<f64> {
        let grid = 2 * self.steps_per_period;
        let circle = unit_circle(grid);
        let (cos, sin) = (&circle.0, &circle.1);
        let w2 = self.mesh_frequency * self.mesh_frequency;
        let terms = self.error_terms();
        (0..self.steps_per_period)
            .map(|p| {
                let mut acc = -0.0;
                for &(n, a, cphi, sphi) in &terms {
                    let m = (n * 2 * p) % grid;
                    let nf = n as f64;
                    acc -= a * nf * nf * w2 * (sin[m] * cphi + cos[m] * sphi);
                }
                acc
            })
            .collect()
    }

    /// The pitch-error sinusoids `a sin(n Omega t + phi)`: the fundamental
    /// (`n = 1`) and the higher harmonics, as `(n, a, cos phi, sin phi)`.
    fn error_terms(&self) -> Vec<(usize, f64, f64, f64)> {
        let e = &self.pair.pitch_error;
        std::iter::once((1, e.amplitude, e.phase))
            .chain(
                e.higher_harmonics
                    .iter()
                    .enumerate()
                    .map(|(i, &(a, phi))| (i + 2, a, phi)),
            )
            .map(|(n, a, phi)| (n, a, phi.cos(), phi.sin()))
            .collect()
    }

    /// Derived constants of the right-hand side.
    pub(crate) fn consts(&self) -> ModelConsts {
        ModelConsts {
            cos_b: self.cos_b,
            sin_b: self.sin_b,
            inv_mp: self.inv_mp,
            inv_mg: self.inv_mg,
            inv_me: self.inv_me,
            mean_force: self.mean_force,
        }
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
        self.steps_per_period
    }

    /// Excitation at mesh phase `Omega t` (radians).
    pub fn excitation_at_phase(&self, phase: f64) -> Excitation {
        let e = &self.pair.pitch_error;
        let arg = phase + e.phase;
        let mut error = e.mean + e.amplitude * arg.sin();
        let mut error_rate = e.amplitude * self.mesh_frequency * arg.cos();
        for (k, (a, phi)) in e.higher_harmonics.iter().enumerate() {
            let n = (k + 2) as f64;
            let arg = n * phase + phi;
            error += a * arg.sin();
            error_rate += a * n * self.mesh_frequency * arg.cos();
        }
        Excitation {
            stiffness: self.pair.mesh_stiffness.at_phase(phase),
            error,
            error_rate,
        }
    }

    /// Excitation at time `t`, s.
    pub fn excitation(&self, t: f64) -> Excitation {
        self.excitation_at_phase(self.mesh_frequency * t)
    }

    /// Second time derivative of the pitch error at mesh phase `Omega t`, m/s^2.
    pub fn error_acceleration_at_phase(&self, phase: f64) -> f64 {
        let e = &self.pair.pitch_error;
        let w2 = self.mesh_frequency * self.mesh_frequency;
        let mut acc = -e.amplitude * w2 * (phase + e.phase).sin();
        for (k, (a, phi)) in e.higher_harmonics.iter().enumerate() {
            let n = (k + 2) as f64;
            acc -= a * n * n * w2 * (n * phase + phi).sin();
        }
        acc
    }

    /// Excitation at half-step grid point `j` of a period (`0..=2 * steps`).
    #[inline(always)]
    pub fn tabulated(&self, j: usize) -> Excitation {
        self.table[j]
    }

    /// Normal mesh deflection and force.
    #[inline(always)]
    pub fn mesh(&self, ex: &Excitation, y: &State) -> MeshState {
        let deflection = (y[X] - y[0] + y[1] - ex.error) * self.cos_b + (y[2] - y[3]) * self.sin_b;
        let rate = (y[9] - y[5] + y[6] - ex.error_rate) * self.cos_b + (y[7] - y[8]) * self.sin_b;
        let force = ex.stiffness * backlash(deflection, self.pair.half_backlash)
            + self.pair.mesh_damping * rate;
        MeshState { deflection, force }
    }

    /// Right-hand side for a given excitation.
    #[inline(always)]
    pub fn derivative_with(&self, ex: &Excitation, y: &State) -> State {
        let p = &self.pair;
        let f = self.mesh(ex, y).force;
        let fy = f * self.cos_b;
        let fz = f * self.sin_b;
        State::from([
            y[5],
            y[6],
            y[7],
            y[8],
            y[9],
            (fy - p.pinion.transverse.damping * y[5] - p.pinion.transverse.stiffness * y[0])
                * self.inv_mp,
            (-fy - p.gear.transverse.damping * y[6] - p.gear.transverse.stiffness * y[1])
                * self.inv_mg,
            (-fz - p.pinion.axial.damping * y[7] - p.pinion.axial.stiffness * y[2]) * self.inv_mp,
            (fz - p.gear.axial.damping * y[8] - p.gear.axial.stiffness * y[3]) * self.inv_mg,
            (self.mean_force - fy) * self.inv_me,
        ])
    }

    /// Static equilibrium at `t = 0` with the mean stiffness, teeth in
    /// contact on the side the load presses (drive side for a positive
    /// torque, and touching the drive flank when unloaded), zero velocities.
    pub fn static_equilibrium(&self) -> State {
        let p = &self.pair;
        let fy = self.mean_force;
        let fz = fy * self.sin_b / self.cos_b;
        let fnorm = fy / self.cos_b;
        let (yp, yg, zp, zg) = if p.rigid_supports {
            (0.0, 0.0, 0.0, 0.0)
        } else {
            (
                fy / p.pinion.transverse.stiffness,
                -fy / p.gear.transverse.stiffness,
                -fz / p.pinion.axial.stiffness,
                fz / p.gear.axial.stiffness,
            )
        };
        let side = if fnorm < 0.0 { -1.0 } else { 1.0 };
        let delta = side * p.half_backlash + fnorm / p.mesh_stiffness.mean;
        let e0 = self.excitation_at_phase(0.0).error;
        let x = (delta - (zp - zg) * self.sin_b) / self.cos_b + yp - yg + e0;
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
        let fy = mesh_force * self.cos_b;
        (
            (p.pinion_torque - fy * p.pinion.base_radius) / p.pinion.polar_inertia,
            (-p.gear_torque() + fy * p.gear.base_radius) / p.gear.polar_inertia,
        )
    }
}

impl System<10> for GearPairModel {
    fn derivative(&self, t: f64, y: &State) -> State {
        self.derivative_with(&self.excitation(t), y)
    }
}

impl GridSystem<10> for GearPairModel {
    #[inline(always)]
    fn derivative_on_grid(&self, j: usize, y: &State) -> State {
        self.derivative_with(&self.table[j], y)
    }
}

/// The non-dimensional form of MODEL.md section 4, integrated in
/// `tau = omega_n t` with state `[delta_1..delta_5, their tau-derivatives]`,
/// `delta_5 = (x - e)/b'`.
///
/// It is the same model as [`GearPairModel`] in other variables; it exists
/// so that the two can be checked against each other and so that studies
/// given in non-dimensional parameters can be run directly.
#[derive(Debug, Clone)]
pub struct NondimensionalModel {
    /// The parameters.
    pub params: crate::params::Nondimensional,
    /// `cos(beta_b)`.
    pub cos_b: f64,
    /// `sin(beta_b)`.
    pub sin_b: f64,
    /// Phase of the pitch error, rad.
    pub error_phase: f64,
    /// When true the supports are rigid: `delta_1..delta_4` stay zero and
    /// only the torsional coordinate moves.
    pub rigid_supports: bool,
}

impl NondimensionalModel {
    /// Non-dimensional model of a resolved gear pair.
    pub fn from_pair(pair: &GearPair) -> Self {
        NondimensionalModel {
            params: pair.nondimensional(),
            cos_b: pair.base_helix_angle.cos(),
            sin_b: pair.base_helix_angle.sin(),
            error_phase: pair.pitch_error.phase,
            rigid_supports: false,
        }
    }

    /// Relative stiffness `k(tau)/k_m`.
    pub fn relative_stiffness(&self, tau: f64) -> f64 {
        let phase = self.params.omega * tau;
        let mut k = 1.0;
        for (n, (a, c)) in self
            .params
            .stiffness_cos
            .iter()
            .zip(&self.params.stiffness_sin)
            .enumerate()
        {
            let arg = (n + 1) as f64 * phase;
            k += a * arg.cos() + c * arg.sin();
        }
        k
    }
}

impl System<10> for NondimensionalModel {
    fn derivative(&self, tau: f64, d: &SVector<f64, 10>) -> SVector<f64, 10> {
        let p = &self.params;
        let k = self.relative_stiffness(tau);
        let dn = (d[4] - d[0] + d[1]) * self.cos_b + (d[2] - d[3]) * self.sin_b;
        let dn_rate = (d[9] - d[5] + d[6]) * self.cos_b + (d[7] - d[8]) * self.sin_b;
        // Half backlash is 1 in units of b'.
        let fe = k * backlash(dn, 1.0);
        let w = p.omega;
        let e_forcing = w * w * p.e_bar_amplitude * (w * tau + self.error_phase).sin();
        let acc5 = p.f_n + e_forcing - self.cos_b * (p.kappa_0 * fe + 2.0 * p.epsilon_0 * dn_rate);
        if self.rigid_supports {
            let mut out = SVector::<f64, 10>::zeros();
            out[4] = d[9];
            out[9] = acc5;
            return out;
        }
        let m1 = p.kappa_10 * fe + 2.0 * p.epsilon_10 * dn_rate;
        let m2 = p.kappa_20 * fe + 2.0 * p.epsilon_20 * dn_rate;
        SVector::<f64, 10>::from([
            d[5],
            d[6],
            d[7],
            d[8],
            d[9],
            -2.0 * p.eta_11 * d[5] - p.kappa_11 * d[0] + self.cos_b * m1,
            -2.0 * p.eta_21 * d[6] - p.kappa_21 * d[1] - self.cos_b * m2,
            -2.0 * p.eta_12 * d[7] - p.kappa_12 * d[2] - self.sin_b * m1,
            -2.0 * p.eta_22 * d[8] - p.kappa_22 * d[3] + self.sin_b * m2,
            acc5,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::backlash;

    #[test]
    fn backlash_dead_zone_matches_its_three_branches() {
        let b = 50e-6;
        // Drive side, gap, back side, and the two edges, against the
        // piecewise definition of MODEL.md section 3.
        assert_eq!(backlash(80e-6, b), 80e-6 - b);
        assert_eq!(backlash(10e-6, b), 0.0);
        assert_eq!(backlash(-10e-6, b), 0.0);
        assert_eq!(backlash(-80e-6, b), -80e-6 + b);
        assert_eq!(backlash(b, b), 0.0);
        assert_eq!(backlash(-b, b), 0.0);
        assert_eq!(backlash(3.0, 0.0), 3.0);
        assert!(backlash(f64::NAN, b).is_nan());
    }

    #[test]
    fn grid_table_agrees_with_the_direct_evaluation() {
        // The baseline pair with a phase and two higher error harmonics, at
        // 256 and 37 steps per period (a grid of 74 points, not a power of
        // two). The direct evaluation
        // rounds the angle n * phase before its sin/cos (error up to
        // n * 2 pi * 2^-53 in the angle); the table reduces n j mod grid
        // exactly. Bound: 1e-14 of each quantity's scale, about 50 ulp,
        // against differences of a few ulp.
        let text = include_str!("../../../configs/baseline-lumped.toml");
        let study = crate::Config::from_toml_str(text, "baseline-lumped.toml")
            .unwrap()
            .study()
            .unwrap();
        let mut pair = study.cases[3].pair.clone();
        pair.pitch_error.phase = 0.7;
        pair.pitch_error.higher_harmonics = vec![(2e-6, 0.3), (1e-6, -1.1)];
        let e = &pair.pitch_error;
        let error_scale = e.amplitude + 3e-6;
        let k_scale = pair.mesh_stiffness.upper_bound();
        for spp in [256, 37] {
            let model = super::GearPairModel::new(&pair, spp);
            let w = pair.mesh_frequency();
            let grid = 2 * spp;
            for j in 0..=grid {
                let phase = 2.0 * std::f64::consts::PI * (j % grid) as f64 / grid as f64;
                let (a, b) = (model.tabulated(j), model.excitation_at_phase(phase));
                assert!(
                    (a.stiffness - b.stiffness).abs() <= 1e-14 * k_scale,
                    "k at {j}"
                );
                assert!((a.error - b.error).abs() <= 1e-14 * error_scale, "e at {j}");
                assert!(
                    (a.error_rate - b.error_rate).abs() <= 1e-14 * 4.0 * w * error_scale,
                    "e' at {j}"
                );
            }
            for (p, acc) in model.error_acceleration_table().iter().enumerate() {
                let phase = 2.0 * std::f64::consts::PI * (2 * p) as f64 / grid as f64;
                let direct = model.error_acceleration_at_phase(phase);
                assert!(
                    (acc - direct).abs() <= 1e-14 * 9.0 * w * w * error_scale,
                    "e'' at {p}"
                );
            }
        }
    }
}
