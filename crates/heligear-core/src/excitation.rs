//! The excitation of the mesh: the time-varying mesh stiffness and the pitch
//! error in all its forms, and the period over which they repeat.
//!
//! [`Excitation`] is the one place that knows how the mesh is excited. It
//! evaluates itself at any mesh phase, and it tabulates itself onto the RK4
//! half-step grid of its own period ([`ExcitationTable`]); the integrators
//! read only tables. Everything downstream that folds, samples or classifies
//! a record by the period of the excitation (the record length, the
//! mesh-order basis, the Poincaré section, the period classification) takes
//! that period from [`Excitation::period_mesh_periods`].
//!
//! A new form of excitation (per-tooth errors over the hunting-tooth cycle,
//! a tabulated transmission error) is a new field or variant here, with its
//! term in [`Excitation::at_phase`] and in the tabulation, and its period.

use serde::Serialize;
use std::f64::consts::PI;

/// Time-varying mesh stiffness `k(t) = k_m + sum a_n cos(2 pi n t/T_z) + c_n sin(2 pi n t/T_z)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshStiffness {
    /// Mean mesh stiffness `k_m`, N/m.
    pub mean: f64,
    /// Cosine coefficients `a_n`, N/m, for `n = 1..=N`.
    pub cos: Vec<f64>,
    /// Sine coefficients `c_n`, N/m, for `n = 1..=N`.
    pub sin: Vec<f64>,
}

impl MeshStiffness {
    /// Stiffness at mesh phase `phase = 2 pi t / T_z` (radians), N/m.
    pub fn at_phase(&self, phase: f64) -> f64 {
        let mut k = self.mean;
        for (n, (a, c)) in self.cos.iter().zip(&self.sin).enumerate() {
            let arg = (n + 1) as f64 * phase;
            k += a * arg.cos() + c * arg.sin();
        }
        k
    }

    /// Upper bound of the stiffness over a mesh period, `k_m + sum |a_n + i c_n|`, N/m.
    pub fn upper_bound(&self) -> f64 {
        self.mean
            + self
                .cos
                .iter()
                .zip(&self.sin)
                .map(|(a, c)| a.hypot(*c))
                .sum::<f64>()
    }

    /// Lower bound of the stiffness over a mesh period, `k_m - sum |a_n + i c_n|`, N/m.
    pub fn lower_bound(&self) -> f64 {
        2.0 * self.mean - self.upper_bound()
    }

    /// Harmonic magnitudes `sqrt(a_n^2 + c_n^2) / k_m`, `n = 1..=N`.
    pub fn relative_magnitudes(&self) -> Vec<f64> {
        self.cos
            .iter()
            .zip(&self.sin)
            .map(|(a, c)| a.hypot(*c) / self.mean)
            .collect()
    }
}

/// Sinusoidal pitch error `e(t) = e_0 + e_r sin(Omega t + phi)` along the
/// transverse line of action, with optional higher mesh harmonics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PitchError {
    /// Mean error `e_0`, m.
    pub mean: f64,
    /// Amplitude `e_r` (already multiplied by any sweep scale), m.
    pub amplitude: f64,
    /// Phase `phi`, rad.
    pub phase: f64,
    /// Higher mesh harmonics of the error (a static transmission error with
    /// several mesh orders): `(amplitude m, phase rad)` of orders 2, 3, ...,
    /// added as `A_n sin(n Omega t + phi_n)`. Empty for the paper's sinusoid.
    pub higher_harmonics: Vec<(f64, f64)>,
}

impl PitchError {
    /// The sinusoids `a sin(n Omega t + phi)`: the fundamental (`n = 1`) and
    /// the higher harmonics, as `(n, a, cos phi, sin phi)`.
    fn terms(&self) -> Vec<(usize, f64, f64, f64)> {
        std::iter::once((1, self.amplitude, self.phase))
            .chain(
                self.higher_harmonics
                    .iter()
                    .enumerate()
                    .map(|(i, &(a, phi))| (i + 2, a, phi)),
            )
            .map(|(n, a, phi)| (n, a, phi.cos(), phi.sin()))
            .collect()
    }
}

/// The time-dependent inputs of the force law at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshInputs {
    /// Mesh stiffness `k(t)`, N/m.
    pub stiffness: f64,
    /// Pitch error `e(t)`, m.
    pub error: f64,
    /// `e'(t)`, m/s.
    pub error_rate: f64,
}

/// The excitation of the mesh: stiffness and pitch error.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Excitation {
    /// Mesh stiffness along the normal line of action.
    pub mesh_stiffness: MeshStiffness,
    /// Pitch error.
    pub pitch_error: PitchError,
}

impl Excitation {
    /// Mesh periods after which the excitation repeats. The Fourier
    /// stiffness and the sinusoidal pitch error with its mesh harmonics
    /// repeat every mesh period.
    pub fn period_mesh_periods(&self) -> usize {
        1
    }

    /// Mesh inputs at mesh phase `Omega t` (radians), for mesh frequency
    /// `mesh_frequency` (rad/s).
    pub fn at_phase(&self, phase: f64, mesh_frequency: f64) -> MeshInputs {
        let e = &self.pitch_error;
        let arg = phase + e.phase;
        let mut error = e.mean + e.amplitude * arg.sin();
        let mut error_rate = e.amplitude * mesh_frequency * arg.cos();
        for (k, (a, phi)) in e.higher_harmonics.iter().enumerate() {
            let n = (k + 2) as f64;
            let arg = n * phase + phi;
            error += a * arg.sin();
            error_rate += a * n * mesh_frequency * arg.cos();
        }
        MeshInputs {
            stiffness: self.mesh_stiffness.at_phase(phase),
            error,
            error_rate,
        }
    }

    /// Second time derivative of the pitch error at mesh phase `Omega t`, m/s^2.
    pub fn error_acceleration_at_phase(&self, phase: f64, mesh_frequency: f64) -> f64 {
        let e = &self.pitch_error;
        let w2 = mesh_frequency * mesh_frequency;
        let mut acc = -e.amplitude * w2 * (phase + e.phase).sin();
        for (k, (a, phi)) in e.higher_harmonics.iter().enumerate() {
            let n = (k + 2) as f64;
            acc -= a * n * n * w2 * (n * phase + phi).sin();
        }
        acc
    }

    /// The excitation on the RK4 grid of `steps_per_mesh_period` steps per
    /// mesh period, over one period of the excitation.
    ///
    /// Every period sees the same bits, as the table is indexed by the
    /// integer half step, not by an accumulated time. Harmonic `n` at point
    /// `j` reads `cos` and `sin` of `2 pi ((n j) mod grid) / grid` from one
    /// table of the grid's angles, so each angle is reduced exactly and
    /// there is no trigonometric call per harmonic and point; phase offsets
    /// enter through `sin(a + phi) = sin a cos phi + cos a sin phi`. The
    /// values agree with [`at_phase`](Self::at_phase) to a few units in the
    /// last place (the test `table_agrees_with_the_direct_evaluation`).
    pub fn tabulate(&self, steps_per_mesh_period: usize, mesh_frequency: f64) -> ExcitationTable {
        let spp = steps_per_mesh_period;
        let period = self.period_mesh_periods();
        let grid = 2 * spp;
        let circle = unit_circle(grid);
        let (cos, sin) = (&circle.0, &circle.1);
        let k = &self.mesh_stiffness;
        let w = mesh_frequency;
        let terms = self.pitch_error.terms();
        let points = (0..=grid * period)
            .map(|j| {
                // The mesh-periodic terms repeat every `grid` half steps.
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
                let mut error = self.pitch_error.mean;
                let mut error_rate = -0.0;
                for &(n, a, cphi, sphi) in &terms {
                    let (cn, sn) = at(n);
                    error += a * (sn * cphi + cn * sphi);
                    error_rate += a * n as f64 * w * (cn * cphi - sn * sphi);
                }
                MeshInputs {
                    stiffness,
                    error,
                    error_rate,
                }
            })
            .collect();
        let w2 = w * w;
        let error_acceleration = (0..spp * period)
            .map(|p| {
                let mut acc = -0.0;
                for &(n, a, cphi, sphi) in &terms {
                    let m = (n * 2 * p) % grid;
                    let nf = n as f64;
                    acc -= a * nf * nf * w2 * (sin[m] * cphi + cos[m] * sphi);
                }
                acc
            })
            .collect();
        ExcitationTable {
            steps_per_mesh_period: spp,
            period_mesh_periods: period,
            points,
            error_acceleration,
        }
    }
}

/// An [`Excitation`] on the RK4 half-step grid of one period of the
/// excitation: `2 s + 1` points for `s` steps per period (the last equal
/// to the first), and `e''` at the `s` full steps.
#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationTable {
    steps_per_mesh_period: usize,
    period_mesh_periods: usize,
    points: Vec<MeshInputs>,
    error_acceleration: Vec<f64>,
}

impl ExcitationTable {
    /// Steps per mesh period of the grid.
    pub fn steps_per_mesh_period(&self) -> usize {
        self.steps_per_mesh_period
    }

    /// Mesh periods the table covers (one period of the excitation).
    pub fn period_mesh_periods(&self) -> usize {
        self.period_mesh_periods
    }

    /// RK4 steps in one period of the excitation.
    pub fn period_steps(&self) -> usize {
        self.steps_per_mesh_period * self.period_mesh_periods
    }

    /// Mesh inputs at half-step grid point `j` (`0..=2 * period_steps()`).
    #[inline(always)]
    pub fn at(&self, j: usize) -> MeshInputs {
        self.points[j]
    }

    /// `e''` at full step `p` of the period (grid point `2 p`), m/s^2.
    #[inline(always)]
    pub fn error_acceleration(&self, p: usize) -> f64 {
        self.error_acceleration[p]
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_agrees_with_the_direct_evaluation() {
        // The baseline pair's stiffness with a phase and two higher error
        // harmonics, at 256 and 37 steps per period (a grid of 74 points,
        // not a power of two). The direct evaluation rounds the angle
        // n * phase before its sin/cos (error up to n * 2 pi * 2^-53 in the
        // angle); the table reduces n j mod grid exactly. Bound: 1e-14 of
        // each quantity's scale, about 50 ulp, against differences of a few
        // ulp.
        let km = 738400640.330499;
        let rel_cos = [
            -0.018669374539170135,
            0.0034768069255081773,
            -0.007052724901054289,
        ];
        let rel_sin = [
            0.02858185661522972,
            0.007922007160364692,
            -0.0011747135673805687,
        ];
        let ex = Excitation {
            mesh_stiffness: MeshStiffness {
                mean: km,
                cos: rel_cos.iter().map(|a| a * km).collect(),
                sin: rel_sin.iter().map(|c| c * km).collect(),
            },
            pitch_error: PitchError {
                mean: 0.0,
                amplitude: 19.5e-6,
                phase: 0.7,
                higher_harmonics: vec![(2e-6, 0.3), (1e-6, -1.1)],
            },
        };
        let e = &ex.pitch_error;
        let error_scale = e.amplitude + 3e-6;
        let k_scale = ex.mesh_stiffness.upper_bound();
        let w = 2.0 * PI * 625.0;
        for spp in [256, 37] {
            let table = ex.tabulate(spp, w);
            assert_eq!(table.period_steps(), spp);
            let grid = 2 * spp;
            for j in 0..=grid {
                let phase = 2.0 * PI * (j % grid) as f64 / grid as f64;
                let (a, b) = (table.at(j), ex.at_phase(phase, w));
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
            for p in 0..spp {
                let phase = 2.0 * PI * (2 * p) as f64 / grid as f64;
                let direct = ex.error_acceleration_at_phase(phase, w);
                assert!(
                    (table.error_acceleration(p) - direct).abs()
                        <= 1e-14 * 9.0 * w * w * error_scale,
                    "e'' at {p}"
                );
            }
        }
    }
}
