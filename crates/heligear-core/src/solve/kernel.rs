//! The RK4 kernel of `L` lanes: several cases integrated at once, in
//! structure-of-arrays form.
//!
//! The state of a batch is `[[[f64; L]; N]; 2]` (positions and velocities,
//! coordinate-major, lane-minor), so that every operation of the
//! right-hand side is one operation on all the lanes. Each lane evaluates
//! the one force law of [`crate::model::law`], in the same order and
//! without fused multiply-adds, and vector instructions round each lane as
//! scalar ones do, so every lane is bit-identical to the one-case path
//! (tests in `tests/batch.rs`). The kernel's copies compiled for AVX2 and
//! AVX-512 evaluate the law on explicit 256- and 512-bit vectors
//! ([`crate::model::wide::Isa`]); the portable copy leaves the vectors to
//! the compiler.

// Lane loops index several arrays with the same lane `l`; that is the form
// the vectoriser reads best, so the range loops stay.
#![allow(clippy::needless_range_loop)]

use crate::model::law::{self, LaneLaw, MeshPoint, MeshStates, PairTopology, Topology};
#[cfg(target_arch = "x86_64")]
use crate::model::wide::{Avx2, Avx512};
use crate::model::wide::{Isa, Portable};
use crate::model::Model;

/// Lanes of the narrow kernel: four `f64` fill one 256-bit vector. A sweep
/// with too few cases to give every thread a wide batch runs them, and a
/// CPU without AVX2.
pub const LANES: usize = 4;

/// Lanes of the wide kernel. With AVX-512, eight `f64` fill one 512-bit
/// vector and its 32 vector registers hold a whole stage of the state. With
/// AVX2 they are two 256-bit vectors interleaved, so that two independent
/// chains of each RK4 stage's operations are in flight and hide each
/// other's latency (with one vector, each stage is one dependent chain):
/// 19.4 ns per step per case on the summary path against 23.0 for four
/// lanes and 24.6 for sixteen on an AMD EPYC (Zen 3, AVX2), `bench/README.md`.
pub const WIDE_LANES: usize = 8;

/// Bytes of the tables of a kernel of `lanes` lanes, `terms` terms and
/// `meshes` meshes on a grid of `spp` steps per mesh period, for an
/// excitation of `cycle` mesh periods: the grid's points, `e''` at the
/// steps and, with several terms, each mesh period's openings.
pub fn table_bytes(lanes: usize, terms: usize, spp: usize, cycle: usize, meshes: usize) -> f64 {
    let openings = if terms == 1 { 1 } else { cycle };
    (meshes * lanes * 8) as f64
        * ((2 * spp + 1) as f64 * (terms + 2) as f64 + openings as f64 * terms as f64 + spp as f64)
}

/// The lanes a batch of this CPU integrates together: [`WIDE_LANES`] with
/// AVX2 or AVX-512, else [`LANES`].
pub fn lanes() -> usize {
    if has_avx512() || has_avx2() {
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
pub(crate) use crate::model::law::Lane;

/// The state of a batch: `[positions, velocities][coordinate][lane]`, the
/// coordinates in the order of the system's map, in arrays of capacity
/// `N` (the pair's five exactly; a larger system's entries past its own are
/// zero and stay so).
pub type LaneState<const L: usize, const N: usize = 5> = [[Lane<L>; N]; 2];

/// The RK4 kernel of `L` lanes, `S` terms of each mesh force and `N`
/// coordinates of topology `T`: the right-hand-side coefficients of every
/// lane, each mesh's excitation grid of one mesh period and the pair
/// openings of each mesh period of the excitation's cycle, lane-minor.
/// `S = 1` is the paper's mesh; `S > 1` the tooth pairs of per-tooth pitch
/// deviations. The pair is `T = PairTopology` with `N = 5`.
///
/// Public for benchmarks and for embedding; sweeps use it through
/// [`simulate_batch`](crate::solve::simulate_batch) and
/// `summarize_batch` of the `measures` layer.
///
/// ```
/// use heligear_core::solve::{Kernel, LaneState};
/// use heligear_core::model::Model;
/// use heligear_core::Config;
///
/// let text = include_str!("../../../../configs/baseline-lumped.toml");
/// let study = Config::from_toml_str(text, "baseline-lumped.toml").unwrap().study().unwrap();
/// let models: [Model; 2] = std::array::from_fn(|l| Model::of_pair(&study.case(l).pair, 256));
/// let kernel: Kernel<2> = Kernel::new(&models);
/// let mut y: LaneState<2> = kernel.static_equilibrium(&models);
/// kernel.period(&mut y);
/// assert!(y[0][4][0].is_finite() && y[0][4][1].is_finite());
/// ```
#[derive(Debug, Clone)]
pub struct Kernel<
    const L: usize,
    const S: usize = 1,
    const N: usize = 5,
    T: Topology = PairTopology,
> {
    topology: T,
    law: LaneLaw<L, N>,
    /// `h / 2` as `0.5 * h`, `h` and the weight `h / 6`.
    half: Lane<L>,
    step: Lane<L>,
    sixth: Lane<L>,
    /// Meshes of the topology.
    meshes: usize,
    /// `[point][mesh]`: each mesh's excitation at the half steps of a mesh
    /// period (`2 spp + 1` points).
    pub(crate) grid: Vec<MeshPoint<L, S>>,
    /// `[mesh period of the cycle][mesh]`: each term's opening along the
    /// normal line of action (`e_pair cos(beta_b)`), m (zeros for `S = 1`,
    /// one period).
    pub(crate) openings: Vec<[Lane<L>; S]>,
    /// `[step][mesh]`: `e''` at the full steps of a mesh period, for the
    /// torsional channels.
    pub(crate) error_acceleration: Vec<Lane<L>>,
    steps_per_mesh_period: usize,
    cycle: usize,
    /// Whether some lane's mesh damping differs in separation
    /// (`mesh.damping_in_separation = false`): the force law then chooses
    /// the damping per stage; otherwise it has no choice to make.
    scoped: bool,
}

impl<const L: usize, const S: usize, const N: usize, T: Topology + Default> Kernel<L, S, N, T> {
    /// Builds the kernel from one model per lane, of the topology `T`
    /// (all with the grid of lane 0: the same steps per mesh period,
    /// excitation period and terms).
    pub fn new(models: &[Model; L]) -> Self {
        Self::with_topology(models, T::default())
    }
}

impl<const L: usize, const S: usize, const N: usize, T: Topology> Kernel<L, S, N, T> {
    /// Builds the kernel from one model per lane, each of `topology`.
    ///
    /// Panics when its tables cannot be allocated; see
    /// [`try_with_topology`](Self::try_with_topology).
    pub fn with_topology(models: &[Model; L], topology: T) -> Self {
        Self::try_with_topology(models, topology).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The free function `table_bytes` of this kernel's lanes and terms.
    pub fn table_bytes(spp: usize, cycle: usize, meshes: usize) -> f64 {
        table_bytes(L, S, spp, cycle, meshes)
    }

    /// [`with_topology`](Self::with_topology), the openings of the cycle
    /// (`L * S * 8` bytes a mesh period: the one table that grows with the
    /// hunting-tooth cycle) reserved fallibly.
    pub fn try_with_topology(
        models: &[Model; L],
        topology: T,
    ) -> Result<Self, std::collections::TryReserveError> {
        let spp = models[0].steps_per_period();
        let cycle = models[0].period_mesh_periods();
        assert!(
            topology.coordinates() <= N,
            "the kernel's capacity is too small"
        );
        assert!(
            models[0].slots() <= S,
            "the kernel's terms are the excitation's"
        );
        let meshes = topology.meshes().len();
        let lane =
            |f: &dyn Fn(&Model) -> f64| -> Lane<L> { std::array::from_fn(|l| f(&models[l])) };
        let mut grid = Vec::with_capacity((2 * spp + 1) * meshes);
        for j in 0..=2 * spp {
            for e in 0..meshes {
                grid.push(MeshPoint {
                    stiffness: std::array::from_fn(|m| {
                        if S == 1 {
                            lane(&|md| md.table(e).at(j).stiffness)
                        } else if m < models[0].table(e).slots() {
                            lane(&|md| md.table(e).slot_stiffness(j, m))
                        } else {
                            [0.0; L]
                        }
                    }),
                    error: lane(&|md| md.table(e).at(j).error),
                    error_rate: lane(&|md| md.table(e).at(j).error_rate),
                });
            }
        }
        let mut openings = Vec::new();
        let periods = if S == 1 { 1 } else { cycle };
        openings.try_reserve_exact(periods.saturating_mul(meshes))?;
        for n in 0..periods {
            for e in 0..meshes {
                openings.push(std::array::from_fn(|m| {
                    let tooth_pairs = models[0].table(e).slots() > 1;
                    if S == 1 || !tooth_pairs || m >= models[0].table(e).slots() {
                        [0.0; L]
                    } else {
                        lane(&|md| md.table(e).opening(n, m) * md.coefficients().meshes[e].cos_b)
                    }
                }));
            }
        }
        let mut error_acceleration = Vec::with_capacity(spp * meshes);
        for p in 0..spp {
            for e in 0..meshes {
                error_acceleration.push(lane(&|md| md.table(e).error_acceleration(p)));
            }
        }
        Ok(Kernel {
            law: LaneLaw::new(&std::array::from_fn(|l| models[l].coefficients())),
            topology,
            half: lane(&|m| 0.5 * m.step()),
            step: lane(&|m| m.step()),
            sixth: lane(&|m| m.step() / 6.0),
            meshes,
            grid,
            openings,
            error_acceleration,
            steps_per_mesh_period: spp,
            cycle,
            scoped: models.iter().any(|m| m.coefficients().scoped()),
        })
    }

    /// The topology.
    pub fn topology(&self) -> &T {
        &self.topology
    }

    /// The lanes' force law.
    pub fn law(&self) -> &LaneLaw<L, N> {
        &self.law
    }

    /// Static equilibrium of every lane ([`Model::static_equilibrium`]).
    pub fn static_equilibrium(&self, models: &[Model; L]) -> LaneState<L, N> {
        let mut y = [[[0.0; L]; N]; 2];
        let n = self.topology.coordinates();
        for (l, m) in models.iter().enumerate() {
            let s = m.static_equilibrium();
            for i in 0..n {
                y[0][i][l] = s[i];
                y[1][i][l] = s[n + i];
            }
        }
        y
    }

    /// Accelerations of every coordinate at half-step grid point `j` of
    /// the first mesh period, for benchmarks.
    pub fn accelerations(&self, j: usize, y: &LaneState<L, N>) -> [Lane<L>; N] {
        let mut meshes = MeshStates::default();
        self.rhs::<true, false, Portable>(self.points(j), self.period_openings(0), y, &mut meshes)
    }

    /// The meshes' excitation at grid point `j`.
    #[inline(always)]
    pub(crate) fn points(&self, j: usize) -> &[MeshPoint<L, S>] {
        let m = self.meshes_count();
        &self.grid[j * m..j * m + m]
    }

    /// The meshes' openings in mesh period `n` of the cycle.
    #[inline(always)]
    pub(crate) fn period_openings(&self, n: usize) -> &[[Lane<L>; S]] {
        let m = self.meshes_count();
        let n = if S == 1 { 0 } else { n };
        &self.openings[n * m..n * m + m]
    }

    /// The meshes' `e''` at full step `p` of a mesh period.
    #[inline(always)]
    pub(crate) fn error_accelerations(&self, p: usize) -> &[Lane<L>] {
        let m = self.meshes_count();
        &self.error_acceleration[p * m..p * m + m]
    }

    /// The number of meshes (a constant of the pair's topology).
    #[inline(always)]
    fn meshes_count(&self) -> usize {
        let m = self.topology.meshes().len();
        debug_assert_eq!(m, self.meshes);
        m
    }

    /// Accelerations at grid point `g` with the pair openings `o` (and with
    /// `RECORD` the mesh states, into `meshes`): the force law of
    /// [`law::accelerations`].
    #[inline(always)]
    fn rhs<const SCOPED: bool, const RECORD: bool, I: Isa>(
        &self,
        g: &[MeshPoint<L, S>],
        o: &[[Lane<L>; S]],
        y: &LaneState<L, N>,
        meshes: &mut MeshStates<L, N>,
    ) -> [Lane<L>; N] {
        law::accelerations::<T, L, N, S, SCOPED, RECORD, I>(
            &self.topology,
            &self.law,
            g,
            o,
            &y[0],
            &y[1],
            meshes,
        )
    }

    /// One RK4 step `p` of the first mesh period of the cycle (grid points
    /// `2p`, `2p + 1`, `2p + 2`), in place.
    pub fn step(&self, p: usize, y: &mut LaneState<L, N>) {
        let mut meshes = MeshStates::default();
        self.step_with_mesh::<false, Portable>(p, 0, y, &mut meshes);
    }

    /// RK4 step `p` of mesh period `n` of the cycle, in place, returning the
    /// first stage's accelerations (and with `RECORD` its mesh states, into
    /// `meshes`). With tooth pairs the last step of a period ends on the
    /// first point of the next, whose pairs have moved up a slot (the same
    /// force, the same pairs: the period's last grid point is never read
    /// for them).
    #[inline(always)]
    pub(crate) fn step_with_mesh<const RECORD: bool, I: Isa>(
        &self,
        p: usize,
        n: usize,
        y: &mut LaneState<L, N>,
        meshes: &mut MeshStates<L, N>,
    ) -> [Lane<L>; N] {
        if self.scoped {
            self.step_as::<true, RECORD, I>(p, n, y, meshes)
        } else {
            self.step_as::<false, RECORD, I>(p, n, y, meshes)
        }
    }

    /// [`step_with_mesh`](Self::step_with_mesh) with the force law's
    /// damping choice fixed at compile time.
    #[inline(always)]
    fn step_as<const SCOPED: bool, const RECORD: bool, I: Isa>(
        &self,
        p: usize,
        n: usize,
        y: &mut LaneState<L, N>,
        meshes: &mut MeshStates<L, N>,
    ) -> [Lane<L>; N] {
        let (g0, g1) = (self.points(2 * p), self.points(2 * p + 1));
        // One term reads no openings (its only entry, zero, stands in).
        let o = self.period_openings(n);
        let (g2, o2) = if S > 1 && p + 1 == self.steps_per_mesh_period {
            (self.points(0), self.period_openings((n + 1) % self.cycle))
        } else {
            (self.points(2 * p + 2), o)
        };
        // k_s = [velocities of stage s, accelerations of stage s]; the
        // velocities of stage 1 are those of y itself. Every entry of the
        // capacity is stepped: those past the system's coordinates are
        // zero and stay zero.
        let a1 = self.rhs::<SCOPED, RECORD, I>(g0, o, y, meshes);
        let y2 = stage_state(y, &y[1], &a1, &self.half);
        let a2 = self.rhs::<SCOPED, false, I>(g1, o, &y2, meshes);
        let y3 = stage_state(y, &y2[1], &a2, &self.half);
        let a3 = self.rhs::<SCOPED, false, I>(g1, o, &y3, meshes);
        let y4 = stage_state(y, &y3[1], &a3, &self.step);
        let a4 = self.rhs::<SCOPED, false, I>(g2, o2, &y4, meshes);
        for i in 0..N {
            for l in 0..L {
                // Position entries: k_s = velocity of stage s.
                y[0][i][l] +=
                    (y[1][i][l] + (y2[1][i][l] + y3[1][i][l]) * 2.0 + y4[1][i][l]) * self.sixth[l];
            }
        }
        for i in 0..N {
            for l in 0..L {
                y[1][i][l] += (a1[i][l] + (a2[i][l] + a3[i][l]) * 2.0 + a4[i][l]) * self.sixth[l];
            }
        }
        a1
    }

    /// Integrates one whole period of the excitation in place (in the
    /// AVX-512 copy of the kernel for eight lanes or more, the AVX2 one for
    /// more than two, when the CPU has them).
    pub fn period(&self, y: &mut LaneState<L, N>) {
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
        self.cycle_inline::<Portable>(y)
    }

    #[cfg(target_arch = "x86_64")]
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    unsafe fn period_avx2(&self, y: &mut LaneState<L, N>) {
        self.cycle_inline::<Avx2>(y)
    }

    #[cfg(target_arch = "x86_64")]
    /// # Safety
    /// The CPU must support AVX-512F.
    #[target_feature(enable = "avx512f")]
    unsafe fn period_avx512(&self, y: &mut LaneState<L, N>) {
        self.cycle_inline::<Avx512>(y)
    }

    #[inline(always)]
    fn cycle_inline<I: Isa>(&self, y: &mut LaneState<L, N>) {
        if S == 1 {
            // One term: the excitation repeats every mesh period. One flat
            // loop keeps the register allocation of the paper's kernel.
            return self.mesh_period_inline::<I>(0, y);
        }
        for n in 0..self.cycle {
            self.mesh_period_inline::<I>(n, y);
        }
    }

    /// Integrates mesh period `n` of the excitation's cycle in place.
    #[inline(always)]
    pub(crate) fn mesh_period_inline<I: Isa>(&self, n: usize, y: &mut LaneState<L, N>) {
        let mut meshes = MeshStates::default();
        for p in 0..self.steps_per_mesh_period {
            self.step_with_mesh::<false, I>(p, n, y, &mut meshes);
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

/// `y + k * w` for the stage whose derivative is `k = [v, a]`.
#[inline(always)]
fn stage_state<const L: usize, const N: usize>(
    y: &LaneState<L, N>,
    v: &[Lane<L>; N],
    a: &[Lane<L>; N],
    w: &Lane<L>,
) -> LaneState<L, N> {
    let mut out = [[[0.0; L]; N]; 2];
    for i in 0..N {
        for l in 0..L {
            out[0][i][l] = y[0][i][l] + v[i][l] * w[l];
            out[1][i][l] = y[1][i][l] + a[i][l] * w[l];
        }
    }
    out
}
