//! The RK4 kernel of `L` lanes: several cases integrated at once, in
//! structure-of-arrays form.
//!
//! The state of a batch is `[[f64; L]; 10]` (entry-major, lane-minor), so
//! that every operation of the right-hand side is a loop over lanes that the
//! compiler turns into vector instructions. Each lane evaluates the one force
//! law of [`crate::model::force`]; the operations are those of
//! [`GearPairModel::derivative_with`] in the same order and without fused
//! multiply-adds, and vector instructions round each lane as scalar ones do,
//! so every lane is bit-identical to the one-case path (tests in
//! `tests/batch.rs`).

// Lane loops index several arrays with the same lane `l`; that is the form
// the vectoriser reads best, so the range loops stay.
#![allow(clippy::needless_range_loop)]

use crate::excitation::MeshInputs;
use crate::model::force::{self, Coefficients};
use crate::model::GearPairModel;

/// Lanes of the kernel on a CPU with AVX2 (and the most without AVX-512):
/// four `f64` fill one 256-bit vector.
pub const LANES: usize = 4;

/// Lanes of the kernel on a CPU with AVX-512: eight `f64` fill one 512-bit
/// vector, and its 32 vector registers hold a whole stage of the state.
pub const WIDE_LANES: usize = 8;

/// The lanes a batch of this CPU integrates together: [`WIDE_LANES`] with
/// AVX-512, else [`LANES`].
pub fn lanes() -> usize {
    if has_avx512() {
        WIDE_LANES
    } else {
        LANES
    }
}

/// The vector instructions the kernel runs on this CPU: `avx512f`, `avx2`
/// or `sse2`.
pub fn instruction_set() -> &'static str {
    if has_avx512() {
        "avx512f"
    } else if has_avx2() {
        "avx2"
    } else {
        "sse2"
    }
}

pub(crate) fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Per-lane values, one array entry per lane.
pub(crate) type Lane<const L: usize> = [f64; L];

/// The state of a batch, `[entry][lane]`, entries as in [`crate::model`].
pub type LaneState<const L: usize> = [Lane<L>; 10];

/// [`Coefficients`] of the force law, one entry per lane.
#[derive(Debug, Clone, Copy)]
struct LaneCoefficients<const L: usize> {
    cos_b: Lane<L>,
    sin_b: Lane<L>,
    half_backlash: Lane<L>,
    mesh_damping: Lane<L>,
    separation_damping: Lane<L>,
    support_damping: [Lane<L>; 4],
    support_stiffness: [Lane<L>; 4],
    inverse_mass: [Lane<L>; 4],
    inverse_equivalent_mass: Lane<L>,
    mean_force: Lane<L>,
}

impl<const L: usize> LaneCoefficients<L> {
    fn new(c: &[&Coefficients; L]) -> Self {
        let lane =
            |f: &dyn Fn(&Coefficients) -> f64| -> Lane<L> { std::array::from_fn(|l| f(c[l])) };
        LaneCoefficients {
            cos_b: lane(&|c| c.cos_b),
            sin_b: lane(&|c| c.sin_b),
            half_backlash: lane(&|c| c.half_backlash),
            mesh_damping: lane(&|c| c.mesh_damping),
            separation_damping: lane(&|c| c.separation_damping),
            support_damping: std::array::from_fn(|i| lane(&|c| c.support_damping[i])),
            support_stiffness: std::array::from_fn(|i| lane(&|c| c.support_stiffness[i])),
            inverse_mass: std::array::from_fn(|i| lane(&|c| c.inverse_mass[i])),
            inverse_equivalent_mass: lane(&|c| c.inverse_equivalent_mass),
            mean_force: lane(&|c| c.mean_force),
        }
    }

    /// The coefficients of lane `l`.
    #[inline(always)]
    fn lane(&self, l: usize) -> Coefficients {
        Coefficients {
            cos_b: self.cos_b[l],
            sin_b: self.sin_b[l],
            half_backlash: self.half_backlash[l],
            mesh_damping: self.mesh_damping[l],
            separation_damping: self.separation_damping[l],
            support_damping: std::array::from_fn(|i| self.support_damping[i][l]),
            support_stiffness: std::array::from_fn(|i| self.support_stiffness[i][l]),
            inverse_mass: std::array::from_fn(|i| self.inverse_mass[i][l]),
            inverse_equivalent_mass: self.inverse_equivalent_mass[l],
            mean_force: self.mean_force[l],
        }
    }
}

/// Excitation at one half-step grid point, one entry per lane: the error
/// and its rate common to the mesh, and the stiffness of each of the `S`
/// terms of the mesh force (`S = 1`: `k(t)`; with per-tooth errors, the
/// share of each pair in the zone).
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridPoint<const L: usize, const S: usize> {
    pub(crate) stiffness: [Lane<L>; S],
    pub(crate) error: Lane<L>,
    error_rate: Lane<L>,
}

impl<const L: usize, const S: usize> GridPoint<L, S> {
    #[inline(always)]
    fn lane(&self, l: usize) -> MeshInputs {
        MeshInputs {
            stiffness: self.stiffness[0][l],
            error: self.error[l],
            error_rate: self.error_rate[l],
        }
    }
}

/// Mesh deflection and force of the first RK4 stage (at the step's start).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StageMesh<const L: usize> {
    pub(crate) deflection: Lane<L>,
    pub(crate) force: Lane<L>,
    /// The force while the teeth are in contact, zero while apart.
    pub(crate) contact_force: Lane<L>,
}

/// The RK4 kernel of `L` lanes and `S` terms of the mesh force: the
/// right-hand-side coefficients, the excitation grid of one mesh period and
/// the pair openings of each mesh period of the excitation's cycle,
/// lane-minor. `S = 1` is the paper's mesh; `S > 1` the tooth pairs of
/// per-tooth pitch deviations.
///
/// Public for benchmarks and for embedding; sweeps use it through
/// [`simulate_batch`](crate::solve::simulate_batch) and
/// `summarize_batch` of the `measures` layer.
///
/// ```
/// use heligear_core::solve::{Kernel, LaneState};
/// use heligear_core::model::GearPairModel;
/// use heligear_core::Config;
///
/// let text = include_str!("../../../../configs/baseline-lumped.toml");
/// let study = Config::from_toml_str(text, "baseline-lumped.toml").unwrap().study().unwrap();
/// let models: [GearPairModel; 2] =
///     std::array::from_fn(|l| GearPairModel::new(&study.case(l).pair, 256));
/// let kernel: Kernel<2> = Kernel::new(&models);
/// let mut y: LaneState<2> = kernel.static_equilibrium(&models);
/// kernel.period(&mut y);
/// assert!(y[4][0].is_finite() && y[4][1].is_finite());
/// ```
#[derive(Debug, Clone)]
pub struct Kernel<const L: usize, const S: usize = 1> {
    coef: LaneCoefficients<L>,
    /// `h / 2` as `0.5 * h`, `h` and the weight `h / 6`, as in `rk4_grid_step`.
    half: Lane<L>,
    step: Lane<L>,
    sixth: Lane<L>,
    pub(crate) grid: Vec<GridPoint<L, S>>,
    /// Per mesh period of the cycle: each term's opening along the normal
    /// line of action (`e_pair cos(beta_b)`), m (zeros for `S = 1`).
    pub(crate) openings: Vec<[Lane<L>; S]>,
    /// `e''` at the full steps of a mesh period, for the torsional channel.
    pub(crate) error_acceleration: Vec<Lane<L>>,
    steps_per_mesh_period: usize,
    cycle: usize,
    /// Whether some lane's mesh damping differs in separation
    /// (`mesh.damping_in_separation = false`): the force law then chooses
    /// the damping per stage; otherwise it has no choice to make.
    scoped: bool,
}

impl<const L: usize, const S: usize> Kernel<L, S> {
    /// Builds the kernel from one model per lane (all with the grid of lane
    /// 0: the same steps per mesh period, excitation period and terms).
    pub fn new(models: &[GearPairModel; L]) -> Self {
        let table = models[0].table();
        let spp = table.steps_per_mesh_period();
        let cycle = table.period_mesh_periods();
        assert_eq!(table.slots(), S, "the kernel's terms are the excitation's");
        let lane = |f: &dyn Fn(&GearPairModel) -> f64| -> Lane<L> {
            std::array::from_fn(|l| f(&models[l]))
        };
        let grid = (0..=2 * spp)
            .map(|j| GridPoint {
                stiffness: std::array::from_fn(|m| {
                    if S == 1 {
                        lane(&|md| md.tabulated(j).stiffness)
                    } else {
                        lane(&|md| md.table().slot_stiffness(j, m))
                    }
                }),
                error: lane(&|m| m.tabulated(j).error),
                error_rate: lane(&|m| m.tabulated(j).error_rate),
            })
            .collect();
        let openings = (0..if S == 1 { 1 } else { cycle })
            .map(|n| {
                std::array::from_fn(|m| {
                    if S == 1 {
                        [0.0; L]
                    } else {
                        lane(&|md| md.table().opening(n, m) * md.coefficients().cos_b)
                    }
                })
            })
            .collect();
        let error_acceleration = (0..spp)
            .map(|p| lane(&|m| m.table().error_acceleration(p)))
            .collect();
        Kernel {
            coef: LaneCoefficients::new(&std::array::from_fn(|l| models[l].coefficients())),
            half: lane(&|m| 0.5 * m.step()),
            step: lane(&|m| m.step()),
            sixth: lane(&|m| m.step() / 6.0),
            grid,
            openings,
            error_acceleration,
            steps_per_mesh_period: spp,
            cycle,
            scoped: models.iter().any(|m| {
                let c = m.coefficients();
                c.separation_damping != c.mesh_damping
            }),
        }
    }

    /// Static equilibrium of every lane ([`GearPairModel::static_equilibrium`]).
    pub fn static_equilibrium(&self, models: &[GearPairModel; L]) -> LaneState<L> {
        let mut y = [[0.0; L]; 10];
        for (l, m) in models.iter().enumerate() {
            let s = m.static_equilibrium();
            for i in 0..10 {
                y[i][l] = s[i];
            }
        }
        y
    }

    /// Accelerations (entries 5..10 of the derivative; entries 0..5 are the
    /// velocities of `y`) at half-step grid point `j` of the first mesh
    /// period, for benchmarks.
    pub fn accelerations(&self, j: usize, y: &LaneState<L>) -> [[f64; L]; 5] {
        self.rhs::<true>(&self.grid[j], &self.openings[0], y).0
    }

    /// Accelerations at grid point `g` with the pair openings `o`, and the
    /// mesh state: the force law of [`force::accelerations_in`], lane by lane.
    #[inline(always)]
    fn rhs<const SCOPED: bool>(
        &self,
        g: &GridPoint<L, S>,
        o: &[Lane<L>; S],
        y: &LaneState<L>,
    ) -> ([Lane<L>; 5], StageMesh<L>) {
        let mut a = [[0.0; L]; 5];
        let mut mesh = StageMesh {
            deflection: [0.0; L],
            force: [0.0; L],
            contact_force: [0.0; L],
        };
        for l in 0..L {
            let state: [f64; 10] = std::array::from_fn(|i| y[i][l]);
            let r = if S == 1 {
                let ex = g.lane(l);
                force::accelerations_with::<1, SCOPED>(
                    &self.coef.lane(l),
                    &ex,
                    &[ex.stiffness],
                    &[0.0],
                    &state,
                )
            } else {
                let stiffness: [f64; S] = std::array::from_fn(|m| g.stiffness[m][l]);
                let opening: [f64; S] = std::array::from_fn(|m| o[m][l]);
                force::accelerations_with::<S, SCOPED>(
                    &self.coef.lane(l),
                    &g.lane(l),
                    &stiffness,
                    &opening,
                    &state,
                )
            };
            for i in 0..5 {
                a[i][l] = r.acceleration[i];
            }
            mesh.deflection[l] = r.deflection;
            mesh.force[l] = r.force;
            mesh.contact_force[l] = r.contact_force;
        }
        (a, mesh)
    }

    /// One RK4 step `p` of the first mesh period of the cycle (grid points
    /// `2p`, `2p + 1`, `2p + 2`), in place.
    pub fn step(&self, p: usize, y: &mut LaneState<L>) {
        self.step_with_mesh(p, 0, y);
    }

    /// RK4 step `p` of mesh period `n` of the cycle, in place, returning the
    /// first stage's accelerations and mesh state. With tooth pairs the last
    /// step of a period ends on the first point of the next, whose pairs
    /// have moved up a slot (the same force, the same pairs: the period's
    /// last grid point is never read for them).
    #[inline(always)]
    pub(crate) fn step_with_mesh(
        &self,
        p: usize,
        n: usize,
        y: &mut LaneState<L>,
    ) -> ([Lane<L>; 5], StageMesh<L>) {
        if self.scoped {
            self.step_as::<true>(p, n, y)
        } else {
            self.step_as::<false>(p, n, y)
        }
    }

    /// [`step_with_mesh`](Self::step_with_mesh) with the force law's
    /// damping choice fixed at compile time.
    #[inline(always)]
    fn step_as<const SCOPED: bool>(
        &self,
        p: usize,
        n: usize,
        y: &mut LaneState<L>,
    ) -> ([Lane<L>; 5], StageMesh<L>) {
        let (g0, g1) = (&self.grid[2 * p], &self.grid[2 * p + 1]);
        // One term reads no openings (its only entry, zero, stands in).
        let o = if S == 1 {
            &self.openings[0]
        } else {
            &self.openings[n]
        };
        let (g2, o2) = if S > 1 && p + 1 == self.steps_per_mesh_period {
            (&self.grid[0], &self.openings[(n + 1) % self.cycle])
        } else {
            (&self.grid[2 * p + 2], o)
        };
        // k_s = [velocities of stage s, accelerations of stage s]; the
        // velocities of stage 1 are those of y itself.
        let (a1, mesh) = self.rhs::<SCOPED>(g0, o, y);
        let y2 = stage_state(y, y, &a1, &self.half);
        let (a2, _) = self.rhs::<SCOPED>(g1, o, &y2);
        let y3 = stage_state(y, &y2, &a2, &self.half);
        let (a3, _) = self.rhs::<SCOPED>(g1, o, &y3);
        let y4 = stage_state(y, &y3, &a3, &self.step);
        let (a4, _) = self.rhs::<SCOPED>(g2, o2, &y4);
        for i in 0..5 {
            for l in 0..L {
                // Position entries: k_s = velocity of stage s.
                y[i][l] += (y[5 + i][l] + (y2[5 + i][l] + y3[5 + i][l]) * 2.0 + y4[5 + i][l])
                    * self.sixth[l];
            }
        }
        for i in 0..5 {
            for l in 0..L {
                y[5 + i][l] += (a1[i][l] + (a2[i][l] + a3[i][l]) * 2.0 + a4[i][l]) * self.sixth[l];
            }
        }
        (a1, mesh)
    }

    /// Integrates one whole period of the excitation in place (in the
    /// AVX-512 copy of the kernel for eight lanes or more, the AVX2 one for
    /// more than two, when the CPU has them).
    pub fn period(&self, y: &mut LaneState<L>) {
        #[cfg(target_arch = "x86_64")]
        {
            if L >= WIDE_LANES && has_avx512() {
                // SAFETY: the CPU supports AVX-512F, checked just above.
                return unsafe { self.period_avx512(y) };
            }
            if L > 2 && has_avx2() {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { self.period_avx2(y) };
            }
        }
        self.cycle_inline(y)
    }

    #[cfg(target_arch = "x86_64")]
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    unsafe fn period_avx2(&self, y: &mut LaneState<L>) {
        self.cycle_inline(y)
    }

    #[cfg(target_arch = "x86_64")]
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    unsafe fn period_avx512(&self, y: &mut LaneState<L>) {
        self.cycle_inline(y)
    }

    #[inline(always)]
    fn cycle_inline(&self, y: &mut LaneState<L>) {
        if S == 1 {
            // One term: the excitation repeats every mesh period. One flat
            // loop keeps the register allocation of the paper's kernel.
            return self.mesh_period_inline(0, y);
        }
        for n in 0..self.cycle {
            self.mesh_period_inline(n, y);
        }
    }

    /// Integrates mesh period `n` of the excitation's cycle in place.
    #[inline(always)]
    pub(crate) fn mesh_period_inline(&self, n: usize, y: &mut LaneState<L>) {
        for p in 0..self.steps_per_mesh_period {
            self.step_with_mesh(p, n, y);
        }
    }

    /// Steps per mesh period.
    pub fn steps_per_period(&self) -> usize {
        self.steps_per_mesh_period
    }

    /// Mesh periods in one period of the excitation.
    pub fn period_mesh_periods(&self) -> usize {
        self.cycle
    }
}

/// `y + k * w` for the stage whose derivative is `k = [v.velocities, a]`.
#[inline(always)]
fn stage_state<const L: usize>(
    y: &LaneState<L>,
    v: &LaneState<L>,
    a: &[Lane<L>; 5],
    w: &Lane<L>,
) -> LaneState<L> {
    let mut out = [[0.0; L]; 10];
    for i in 0..5 {
        for l in 0..L {
            out[i][l] = y[i][l] + v[5 + i][l] * w[l];
            out[5 + i][l] = y[5 + i][l] + a[i][l] * w[l];
        }
    }
    out
}
