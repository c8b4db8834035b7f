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

/// The most tooth pairs in the zone at once that the kernel integrates
/// (`ceil(eps_a + eps_b) <= 6`); resolving a case checks it.
pub const MAX_SLOTS: usize = 6;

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

/// Per-tooth pitch deviations: the error each tooth pair brings to the mesh,
/// over the hunting-tooth cycle.
///
/// Pair `k` enters the zone of action at mesh period `k` (time `k T_z`) and
/// meshes pinion tooth `k mod z_p` with gear tooth `k mod z_g`; the same
/// pair of teeth meets again after `lcm(z_p, z_g)` mesh periods. Its
/// stiffness is its share of the mesh stiffness `k(t)`, in proportion to its
/// contact-line length among the pairs in the zone, and its error is that of
/// its two teeth.
///
/// **Sign.** A cumulative pitch deviation is negative when the tooth's
/// working flank lies behind its nominal place (material missing): the pair
/// meets its mate late, so a negative deviation opens that pair's mesh.
/// Both members count alike, so the pair's opening along the transverse
/// line of action is `-(F_p,pinion + F_p,gear)`, the `e` of the sinusoidal
/// pitch error for that pair.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToothErrors {
    /// Cumulative pitch deviation `F_p,i` of each pinion tooth (`z_p`
    /// values, from tooth 0), m, along the transverse line of action.
    pub pinion: Vec<f64>,
    /// Cumulative pitch deviation of each gear tooth (`z_g` values), m.
    pub gear: Vec<f64>,
    /// Transverse contact ratio `eps_a`: with `eps_b`, how long each pair
    /// stays in the zone and its share of the contact lines.
    pub transverse_contact_ratio: f64,
    /// Overlap ratio `eps_b`.
    pub overlap_ratio: f64,
}

impl ToothErrors {
    /// The hunting-tooth cycle, `lcm(z_p, z_g)` mesh periods.
    pub fn cycle_mesh_periods(&self) -> usize {
        lcm(self.pinion.len().max(1), self.gear.len().max(1))
    }

    /// Pairs that can be in the zone at once: `ceil(eps_a + eps_b)` (at
    /// least two).
    pub fn slots(&self) -> usize {
        ((self.transverse_contact_ratio + self.overlap_ratio).ceil() as usize).max(2)
    }

    /// Opening error of pair `k` (entered at mesh period `k`) along the
    /// transverse line of action, m: `-(F_p,pinion + F_p,gear)` of its teeth.
    pub fn pair_error(&self, k: usize) -> f64 {
        -(self.pinion[k % self.pinion.len()] + self.gear[k % self.gear.len()])
    }

    /// Shares of the mesh stiffness of the pairs that entered `0, 1, ...,
    /// slots - 1` periods ago, at phase `s` (fraction of a mesh period, `0 <=
    /// s <= 1`) of the current period: each pair's contact-line length over
    /// the sum of all of them. They sum to one.
    pub fn shares(&self, s: f64) -> Vec<f64> {
        let (ea, eb) = (self.transverse_contact_ratio, self.overlap_ratio);
        let lines: Vec<f64> = (0..self.slots())
            .map(|m| crate::geometry::pair_contact_line_length(ea, eb, s + m as f64))
            .collect();
        let total: f64 = lines.iter().sum();
        lines.iter().map(|l| l / total).collect()
    }
}

impl ToothErrors {
    /// The pairs in the zone at time `t` (in mesh periods from the start):
    /// for each slot `m` (the pair that entered `m` periods ago), its share
    /// of the stiffness and its opening error along the transverse line of
    /// action, m. The same pairs as the tabulated kernel's at the grid
    /// points.
    pub fn pairs_at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let cycle = self.cycle_mesh_periods();
        let n = t.floor();
        let s = t - n;
        let n = (n as i64).rem_euclid(cycle as i64) as usize;
        let openings = (0..self.slots())
            .map(|m| self.pair_error((n + cycle - m % cycle) % cycle))
            .collect();
        (self.shares(s), openings)
    }
}

/// Least common multiple.
pub fn lcm(a: usize, b: usize) -> usize {
    fn gcd(a: usize, b: usize) -> usize {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    a / gcd(a, b) * b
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
    /// Pitch error of the mesh (the sinusoid and its mesh harmonics, or a
    /// transmission error resampled into them), common to every pair.
    pub pitch_error: PitchError,
    /// Per-tooth pitch deviations, when given: each tooth pair then carries
    /// its own share of the stiffness and its own error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tooth_errors: Option<ToothErrors>,
}

impl Excitation {
    /// Mesh periods after which the excitation repeats: the hunting-tooth
    /// cycle with per-tooth errors; otherwise one (the Fourier stiffness and
    /// the pitch error with its mesh harmonics repeat every mesh period).
    pub fn period_mesh_periods(&self) -> usize {
        self.tooth_errors
            .as_ref()
            .map_or(1, ToothErrors::cycle_mesh_periods)
    }

    /// Terms of the mesh force: one (`k(t) f(delta_n)`) without per-tooth
    /// errors, else the pairs that can be in the zone at once.
    pub fn slots(&self) -> usize {
        self.tooth_errors.as_ref().map_or(1, ToothErrors::slots)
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
    ///
    /// The stiffness and the pitch error repeat every mesh period, so the
    /// grid covers one (`2 spp + 1` points, the last equal to the first).
    /// With per-tooth errors the table also holds each pair's share of the
    /// stiffness on that grid, and each mesh period's pair errors over the
    /// hunting-tooth cycle.
    ///
    /// Panics when the table's memory cannot be allocated; see
    /// [`try_tabulate`](Self::try_tabulate).
    pub fn tabulate(&self, steps_per_mesh_period: usize, mesh_frequency: f64) -> ExcitationTable {
        self.try_tabulate(steps_per_mesh_period, mesh_frequency)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Bytes of its table on a grid of `steps_per_mesh_period` steps
    /// ([`ExcitationTable::bytes_for`]).
    pub fn table_bytes(&self, steps_per_mesh_period: usize) -> f64 {
        ExcitationTable::bytes_for(
            steps_per_mesh_period,
            self.period_mesh_periods(),
            self.slots(),
        )
    }

    /// [`tabulate`](Self::tabulate), with the pair errors of the cycle (the
    /// table's one buffer that grows with the hunting-tooth cycle, 8 bytes
    /// per mesh period and tooth pair: 240 GB for 99,991/99,989 teeth)
    /// reserved fallibly: memory that is not there is an error, not an
    /// abort.
    pub fn try_tabulate(
        &self,
        steps_per_mesh_period: usize,
        mesh_frequency: f64,
    ) -> Result<ExcitationTable, std::collections::TryReserveError> {
        let spp = steps_per_mesh_period;
        let period = self.period_mesh_periods();
        let grid = 2 * spp;
        let circle = unit_circle(grid);
        let (cos, sin) = (&circle.0, &circle.1);
        let k = &self.mesh_stiffness;
        let w = mesh_frequency;
        let terms = self.pitch_error.terms();
        let points: Vec<MeshInputs> = (0..=grid)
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
        let slots = self.slots();
        let (slot_stiffness, openings) = match &self.tooth_errors {
            None => (Vec::new(), Vec::new()),
            Some(t) => {
                // Shares at the half steps of a period; the end of a period
                // is the start of the next (with its pairs moved up a slot).
                let stiffness = (0..=grid)
                    .flat_map(|j| {
                        let k = points[j].stiffness;
                        t.shares((j % grid) as f64 / grid as f64)
                            .into_iter()
                            .map(move |s| k * s)
                    })
                    .collect();
                let mut openings = Vec::new();
                openings.try_reserve_exact(period.saturating_mul(slots))?;
                openings.extend((0..period).flat_map(|n| {
                    (0..slots).map(move |m| t.pair_error((n + period - m % period) % period))
                }));
                (stiffness, openings)
            }
        };
        let error_acceleration = (0..spp)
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
        Ok(ExcitationTable {
            steps_per_mesh_period: spp,
            period_mesh_periods: period,
            slots,
            points,
            slot_stiffness,
            openings,
            error_acceleration,
        })
    }
}

/// An [`Excitation`] on the RK4 half-step grid of one mesh period: `2 s + 1`
/// points for `s` steps per mesh period (the last equal to the first), `e''`
/// at the `s` full steps, and with per-tooth errors each pair's stiffness at
/// the points and each mesh period's pair errors over the cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct ExcitationTable {
    steps_per_mesh_period: usize,
    period_mesh_periods: usize,
    slots: usize,
    points: Vec<MeshInputs>,
    /// `[point][slot]`: the stiffness of the pair in each slot, N/m.
    slot_stiffness: Vec<f64>,
    /// `[mesh period][slot]`: the opening error of the pair in each slot, m.
    openings: Vec<f64>,
    error_acceleration: Vec<f64>,
}

impl ExcitationTable {
    /// Bytes of the table of `spp` steps per mesh period, an excitation
    /// period of `period` mesh periods and `slots` tooth pairs: the grid's
    /// `2 spp + 1` points (three values and each pair's stiffness), `e''`
    /// at the `spp` steps, and with per-tooth errors the pair errors of
    /// every mesh period of the cycle.
    pub fn bytes_for(spp: usize, period: usize, slots: usize) -> f64 {
        let pairs = if slots > 1 { slots } else { 0 };
        8.0 * ((2 * spp + 1) as f64 * (3 + pairs) as f64
            + period as f64 * pairs as f64
            + spp as f64)
    }

    /// Steps per mesh period of the grid.
    pub fn steps_per_mesh_period(&self) -> usize {
        self.steps_per_mesh_period
    }

    /// Mesh periods of one period of the excitation (the cycle of the pair
    /// errors).
    pub fn period_mesh_periods(&self) -> usize {
        self.period_mesh_periods
    }

    /// RK4 steps in one period of the excitation.
    pub fn period_steps(&self) -> usize {
        self.steps_per_mesh_period * self.period_mesh_periods
    }

    /// Terms of the mesh force (1 without per-tooth errors).
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// Mesh inputs at half-step grid point `j` of a mesh period (`0..=2 spp`).
    #[inline(always)]
    pub fn at(&self, j: usize) -> MeshInputs {
        self.points[j]
    }

    /// Stiffness of the pair in `slot` at grid point `j`, N/m (per-tooth errors).
    #[inline(always)]
    pub fn slot_stiffness(&self, j: usize, slot: usize) -> f64 {
        self.slot_stiffness[j * self.slots + slot]
    }

    /// Opening error of the pair in `slot` during mesh period `n` of the
    /// cycle, m along the transverse line of action (per-tooth errors).
    #[inline(always)]
    pub fn opening(&self, n: usize, slot: usize) -> f64 {
        self.openings[n * self.slots + slot]
    }

    /// `e''` at full step `p` of a mesh period (grid point `2 p`), m/s^2.
    #[inline(always)]
    pub fn error_acceleration(&self, p: usize) -> f64 {
        self.error_acceleration[p]
    }

    /// Bytes the table holds for one case.
    pub fn bytes(&self) -> usize {
        8 * (3 * self.points.len()
            + self.slot_stiffness.len()
            + self.openings.len()
            + self.error_acceleration.len())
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
            tooth_errors: None,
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
