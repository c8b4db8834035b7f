//! Several cases integrated at once, lane by lane, in structure-of-arrays form.
//!
//! A batch holds `L` cases (lanes) that share the step grid: the same steps
//! per mesh period, transient and recorded mesh periods. Lanes may differ in
//! every physical parameter, in the step size and in the initial state. The
//! state of the batch is `[[f64; L]; 10]` (entry-major, lane-minor), so that
//! every operation of the right-hand side is a loop over lanes that the
//! compiler turns into vector instructions.
//!
//! **Bit-identical to the one-case path.** Every lane performs exactly the
//! floating-point operations of [`simulate`](crate::simulate::simulate), in
//! the same order and without fused multiply-adds; vector instructions round
//! each lane as the scalar ones do. The one-case path is itself this kernel
//! with one lane, and a test keeps both in agreement with the textbook RK4 of
//! [`integrate::rk4_grid_step`](crate::integrate::rk4_grid_step) on
//! [`GearPairModel`] to the last bit.
//!
//! ```
//! use heligear_core::batch::{simulate_batch, BatchCase};
//! use heligear_core::{simulate, Config};
//!
//! let text = include_str!("../../../configs/baseline-lumped.toml");
//! let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
//! config.set("solver.transient_mesh_periods", "10").unwrap();
//! config.set("solver.recorded_mesh_periods", "4").unwrap();
//! let study = config.study().unwrap();
//! let lanes: Vec<BatchCase> = study.cases.iter().map(BatchCase::from).collect();
//! let batch = simulate_batch(&lanes).unwrap();
//! let one = simulate(&study.cases[3].pair, &study.cases[3].solver).unwrap();
//! assert_eq!(batch[3].as_ref().unwrap().acceleration, one.acceleration);
//! ```

// Lane loops index several arrays with the same lane `l`; that is the form
// the vectoriser reads best, so the range loops stay.
#![allow(clippy::needless_range_loop)]

use crate::config::Case;
use crate::error::SimulationError;
use crate::model::{backlash, GearPairModel, State, X};
use crate::params::GearPair;
use crate::simulate::{
    check_state, Amplitudes, InitialState, MeshOrderBasis, Simulation, SolverSettings, Summary,
};
use crate::stats::RecordStats;

/// Lanes of the wide kernel that sweeps use (cases integrated together on
/// one core). Four `f64` lanes fill two 128-bit or one 256-bit vector.
pub const LANES: usize = 4;

/// One case of a batch: parameters, solver settings and initial state.
#[derive(Debug, Clone, Copy)]
pub struct BatchCase<'a> {
    /// Resolved parameters.
    pub pair: &'a GearPair,
    /// Solver settings. Every case of a batch must have the same
    /// `steps_per_mesh_period`, `transient_mesh_periods` and
    /// `recorded_mesh_periods` (see [`compatible`]).
    pub solver: &'a SolverSettings,
    /// Where the integration starts.
    pub initial: InitialState,
}

impl<'a> From<&'a Case> for BatchCase<'a> {
    fn from(case: &'a Case) -> Self {
        BatchCase {
            pair: &case.pair,
            solver: &case.solver,
            initial: InitialState::StaticEquilibrium,
        }
    }
}

/// Whether two solver settings can share a batch (same step grid and record).
pub fn compatible(a: &SolverSettings, b: &SolverSettings) -> bool {
    a.steps_per_mesh_period == b.steps_per_mesh_period
        && a.transient_mesh_periods == b.transient_mesh_periods
        && a.recorded_mesh_periods == b.recorded_mesh_periods
}

/// Error of a batch whose cases cannot be integrated together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IncompatibleBatch {
    /// Index of the first case whose solver settings differ from case 0.
    pub case: usize,
}

impl std::fmt::Display for IncompatibleBatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "case {} of the batch has other steps per mesh period, transient or recorded periods than case 0",
            self.case
        )
    }
}

impl std::error::Error for IncompatibleBatch {}

/// Splits cases into batches of at most `lanes` compatible cases, keeping
/// case order inside each batch and ordering batches by their first case.
/// Returns indices into `solvers`.
pub fn plan_batches(solvers: &[&SolverSettings], lanes: usize) -> Vec<Vec<usize>> {
    let lanes = lanes.max(1);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, s) in solvers.iter().enumerate() {
        match groups.iter_mut().find(|g| compatible(solvers[g[0]], s)) {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    let mut batches: Vec<Vec<usize>> = groups
        .into_iter()
        .flat_map(|g| g.chunks(lanes).map(<[usize]>::to_vec).collect::<Vec<_>>())
        .collect();
    batches.sort_by_key(|b| b[0]);
    batches
}

/// Full simulations of a batch of compatible cases, each bit-identical to
/// [`simulate_from`](crate::simulate::simulate_from) of the same case.
pub fn simulate_batch(
    cases: &[BatchCase<'_>],
) -> Result<Vec<Result<Simulation, SimulationError>>, IncompatibleBatch> {
    check_compatible(cases)?;
    let mut out = Vec::with_capacity(cases.len());
    for chunk in cases.chunks(LANES) {
        match chunk.len() {
            1 => out.extend(run_lanes::<1, FullRecorder<1>>(chunk)),
            2 => out.extend(run_lanes::<2, FullRecorder<2>>(chunk)),
            _ => out.extend(run_lanes::<LANES, FullRecorder<LANES>>(chunk)),
        }
    }
    Ok(out)
}

/// Summaries of a batch of compatible cases (amplitudes and contact shares,
/// no time series), each bit-identical to
/// [`simulate_summary_from`](crate::simulate::simulate_summary_from) and to
/// the measures of the full simulation. Memory per case: online measures
/// with one mesh period of the folded record per channel (10 kB at 256
/// steps per period) and the Poincaré section; no samples.
pub fn summarize_batch(
    cases: &[BatchCase<'_>],
) -> Result<Vec<Result<Summary, SimulationError>>, IncompatibleBatch> {
    check_compatible(cases)?;
    let mut out = Vec::with_capacity(cases.len());
    for chunk in cases.chunks(LANES) {
        match chunk.len() {
            1 => out.extend(run_lanes::<1, SummaryRecorder<1>>(chunk)),
            2 => out.extend(run_lanes::<2, SummaryRecorder<2>>(chunk)),
            _ => out.extend(run_lanes::<LANES, SummaryRecorder<LANES>>(chunk)),
        }
    }
    Ok(out)
}

fn check_compatible(cases: &[BatchCase<'_>]) -> Result<(), IncompatibleBatch> {
    match cases
        .iter()
        .position(|c| !compatible(c.solver, cases[0].solver))
    {
        Some(case) => Err(IncompatibleBatch { case }),
        None => Ok(()),
    }
}

/// Per-lane values, one array entry per lane.
type Lane<const L: usize> = [f64; L];

/// The state of a batch, `[entry][lane]`, entries as in [`crate::model`].
pub type LaneState<const L: usize> = [Lane<L>; 10];

/// Constants of the right-hand side, one entry per lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Coefficients<const L: usize> {
    cos_b: Lane<L>,
    sin_b: Lane<L>,
    half_backlash: Lane<L>,
    mesh_damping: Lane<L>,
    c_py: Lane<L>,
    k_py: Lane<L>,
    c_gy: Lane<L>,
    k_gy: Lane<L>,
    c_pz: Lane<L>,
    k_pz: Lane<L>,
    c_gz: Lane<L>,
    k_gz: Lane<L>,
    inv_mp: Lane<L>,
    inv_mg: Lane<L>,
    inv_me: Lane<L>,
    mean_force: Lane<L>,
    half: Lane<L>,
    step: Lane<L>,
    sixth: Lane<L>,
}

/// Excitation at one half-step grid point, one entry per lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GridPoint<const L: usize> {
    stiffness: Lane<L>,
    error: Lane<L>,
    error_rate: Lane<L>,
}

/// Mesh deflection and force of the first RK4 stage (at the step's start).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StageMesh<const L: usize> {
    pub(crate) deflection: Lane<L>,
    pub(crate) force: Lane<L>,
}

/// The RK4 kernel of `L` lanes: right-hand-side coefficients and the
/// excitation grid of one mesh period, lane-minor.
///
/// Public for benchmarks and for embedding; sweeps use it through
/// [`simulate_batch`] and [`summarize_batch`].
///
/// ```
/// use heligear_core::batch::{Kernel, LaneState};
/// use heligear_core::model::GearPairModel;
/// use heligear_core::Config;
///
/// let text = include_str!("../../../configs/baseline-lumped.toml");
/// let study = Config::from_toml_str(text, "baseline-lumped.toml").unwrap().study().unwrap();
/// let models: [GearPairModel; 2] =
///     std::array::from_fn(|l| GearPairModel::new(&study.cases[l].pair, 256));
/// let kernel = Kernel::new(&models);
/// let mut y: LaneState<2> = kernel.static_equilibrium(&models);
/// kernel.period(&mut y);
/// assert!(y[4][0].is_finite() && y[4][1].is_finite());
/// ```
#[derive(Debug, Clone)]
pub struct Kernel<const L: usize> {
    coef: Coefficients<L>,
    grid: Vec<GridPoint<L>>,
    /// `e''` at the full steps of a period, for the torsional channel.
    error_acceleration: Vec<Lane<L>>,
    steps_per_period: usize,
}

impl<const L: usize> Kernel<L> {
    /// Builds the kernel from one model per lane (all with the same steps per
    /// period as lane 0).
    pub fn new(models: &[GearPairModel; L]) -> Self {
        let spp = models[0].steps_per_period();
        let lane = |f: &dyn Fn(&GearPairModel) -> f64| -> Lane<L> {
            std::array::from_fn(|l| f(&models[l]))
        };
        let coef = Coefficients {
            cos_b: lane(&|m| m.consts().cos_b),
            sin_b: lane(&|m| m.consts().sin_b),
            half_backlash: lane(&|m| m.pair().half_backlash),
            mesh_damping: lane(&|m| m.pair().mesh_damping),
            c_py: lane(&|m| m.pair().pinion.transverse.damping),
            k_py: lane(&|m| m.pair().pinion.transverse.stiffness),
            c_gy: lane(&|m| m.pair().gear.transverse.damping),
            k_gy: lane(&|m| m.pair().gear.transverse.stiffness),
            c_pz: lane(&|m| m.pair().pinion.axial.damping),
            k_pz: lane(&|m| m.pair().pinion.axial.stiffness),
            c_gz: lane(&|m| m.pair().gear.axial.damping),
            k_gz: lane(&|m| m.pair().gear.axial.stiffness),
            inv_mp: lane(&|m| m.consts().inv_mp),
            inv_mg: lane(&|m| m.consts().inv_mg),
            inv_me: lane(&|m| m.consts().inv_me),
            mean_force: lane(&|m| m.consts().mean_force),
            // As in `rk4_grid_step`: `h / 2` as `0.5 * h` and the weight `h / 6`.
            half: lane(&|m| 0.5 * m.step()),
            step: lane(&|m| m.step()),
            sixth: lane(&|m| m.step() / 6.0),
        };
        let grid = (0..=2 * spp)
            .map(|j| GridPoint {
                stiffness: lane(&|m| m.tabulated(j).stiffness),
                error: lane(&|m| m.tabulated(j).error),
                error_rate: lane(&|m| m.tabulated(j).error_rate),
            })
            .collect();
        let tables: Vec<Vec<f64>> = models
            .iter()
            .map(|m| m.error_acceleration_table())
            .collect();
        let error_acceleration = (0..spp)
            .map(|p| std::array::from_fn(|l| tables[l][p]))
            .collect();
        Kernel {
            coef,
            grid,
            error_acceleration,
            steps_per_period: spp,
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
    /// velocities of `y`) at half-step grid point `j`, for benchmarks.
    pub fn accelerations(&self, j: usize, y: &LaneState<L>) -> [[f64; L]; 5] {
        self.rhs(&self.grid[j], y).0
    }

    /// Accelerations at grid point `g`, and the mesh state. The operations
    /// are those of [`GearPairModel::derivative_with`], lane by lane.
    #[inline(always)]
    fn rhs(&self, g: &GridPoint<L>, y: &LaneState<L>) -> ([Lane<L>; 5], StageMesh<L>) {
        let c = &self.coef;
        let mut a = [[0.0; L]; 5];
        let mut mesh = StageMesh {
            deflection: [0.0; L],
            force: [0.0; L],
        };
        for l in 0..L {
            let deflection = (y[X][l] - y[0][l] + y[1][l] - g.error[l]) * c.cos_b[l]
                + (y[2][l] - y[3][l]) * c.sin_b[l];
            let rate = (y[9][l] - y[5][l] + y[6][l] - g.error_rate[l]) * c.cos_b[l]
                + (y[7][l] - y[8][l]) * c.sin_b[l];
            let f = g.stiffness[l] * backlash(deflection, c.half_backlash[l])
                + c.mesh_damping[l] * rate;
            let fy = f * c.cos_b[l];
            let fz = f * c.sin_b[l];
            a[0][l] = (fy - c.c_py[l] * y[5][l] - c.k_py[l] * y[0][l]) * c.inv_mp[l];
            a[1][l] = (-fy - c.c_gy[l] * y[6][l] - c.k_gy[l] * y[1][l]) * c.inv_mg[l];
            a[2][l] = (-fz - c.c_pz[l] * y[7][l] - c.k_pz[l] * y[2][l]) * c.inv_mp[l];
            a[3][l] = (fz - c.c_gz[l] * y[8][l] - c.k_gz[l] * y[3][l]) * c.inv_mg[l];
            a[4][l] = (c.mean_force[l] - fy) * c.inv_me[l];
            mesh.deflection[l] = deflection;
            mesh.force[l] = f;
        }
        (a, mesh)
    }

    /// One RK4 step `p` of the period (grid points `2p`, `2p + 1`, `2p + 2`),
    /// in place.
    pub fn step(&self, p: usize, y: &mut LaneState<L>) {
        self.step_with_mesh(p, y);
    }

    /// [`Kernel::step`], returning the first stage's accelerations and mesh state.
    #[inline(always)]
    pub(crate) fn step_with_mesh(
        &self,
        p: usize,
        y: &mut LaneState<L>,
    ) -> ([Lane<L>; 5], StageMesh<L>) {
        let c = &self.coef;
        let (g0, g1, g2) = (
            &self.grid[2 * p],
            &self.grid[2 * p + 1],
            &self.grid[2 * p + 2],
        );
        // k_s = [velocities of stage s, accelerations of stage s]; the
        // velocities of stage 1 are those of y itself.
        let (a1, mesh) = self.rhs(g0, y);
        let y2 = stage_state(y, y, &a1, &c.half);
        let (a2, _) = self.rhs(g1, &y2);
        let y3 = stage_state(y, &y2, &a2, &c.half);
        let (a3, _) = self.rhs(g1, &y3);
        let y4 = stage_state(y, &y3, &a3, &c.step);
        let (a4, _) = self.rhs(g2, &y4);
        for i in 0..5 {
            for l in 0..L {
                // Position entries: k_s = velocity of stage s.
                y[i][l] +=
                    (y[5 + i][l] + (y2[5 + i][l] + y3[5 + i][l]) * 2.0 + y4[5 + i][l]) * c.sixth[l];
            }
        }
        for i in 0..5 {
            for l in 0..L {
                y[5 + i][l] += (a1[i][l] + (a2[i][l] + a3[i][l]) * 2.0 + a4[i][l]) * c.sixth[l];
            }
        }
        (a1, mesh)
    }

    /// Integrates one whole mesh period in place (in the AVX2 copy of the
    /// kernel for more than two lanes, when the CPU has it).
    pub fn period(&self, y: &mut LaneState<L>) {
        #[cfg(target_arch = "x86_64")]
        {
            if L > 2 && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU supports AVX2, checked just above.
                return unsafe { self.period_avx2(y) };
            }
        }
        self.period_inline(y)
    }

    #[cfg(target_arch = "x86_64")]
    /// # Safety
    /// The CPU must support AVX2.
    #[target_feature(enable = "avx2")]
    unsafe fn period_avx2(&self, y: &mut LaneState<L>) {
        self.period_inline(y)
    }

    #[inline(always)]
    fn period_inline(&self, y: &mut LaneState<L>) {
        for p in 0..self.steps_per_period {
            self.step_with_mesh(p, y);
        }
    }

    /// Steps per mesh period.
    pub fn steps_per_period(&self) -> usize {
        self.steps_per_period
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

/// What a run keeps of the record.
pub(crate) trait Recorder<const L: usize>: Sized {
    /// What one lane yields at the end.
    type Output;
    /// A recorder for the lanes' models and solver settings.
    fn new(models: &[GearPairModel; L], solver: &SolverSettings) -> Self;
    /// Called at the start of each recorded period.
    fn period_start(&mut self, y: &LaneState<L>);
    /// One recorded sample: state at step start, first-stage accelerations
    /// (torsional already less `e''`), mesh state, grid point of the step.
    #[allow(clippy::too_many_arguments)]
    fn sample(
        &mut self,
        models: &[GearPairModel; L],
        step: u64,
        y: &LaneState<L>,
        acceleration: &[Lane<L>; 5],
        mesh: &StageMesh<L>,
        error: &Lane<L>,
    );
    /// The result of lane `l`, with its final state.
    fn finish(
        &mut self,
        l: usize,
        models: &[GearPairModel; L],
        final_state: [f64; 10],
    ) -> Self::Output;
}

fn lane_state<const L: usize>(y: &LaneState<L>, l: usize) -> State {
    State::from(std::array::from_fn::<f64, 10, _>(|i| y[i][l]))
}

/// Runs `cases` (1..=L of them; missing lanes repeat the last case and are
/// dropped) through the L-lane kernel.
///
/// Wide batches run in a copy of the kernel compiled for AVX2 when the CPU
/// has it (4 lanes per instruction instead of SSE2's 2). The copy has no
/// fused multiply-add (the `fma` feature is not enabled and Rust never
/// contracts `a * b + c`), so its lanes round exactly as the SSE2 and the
/// scalar code do.
pub(crate) fn run_lanes<const L: usize, R: Recorder<L>>(
    cases: &[BatchCase<'_>],
) -> Vec<Result<R::Output, SimulationError>> {
    #[cfg(target_arch = "x86_64")]
    {
        if L > 2 && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { run_lanes_avx2::<L, R>(cases) };
        }
    }
    run_lanes_impl::<L, R>(cases)
}

#[cfg(target_arch = "x86_64")]
/// # Safety
/// The CPU must support AVX2 (an `unsafe fn` rather than a safe
/// `#[target_feature]` one, which needs Rust 1.86 and the MSRV is older).
#[target_feature(enable = "avx2")]
unsafe fn run_lanes_avx2<const L: usize, R: Recorder<L>>(
    cases: &[BatchCase<'_>],
) -> Vec<Result<R::Output, SimulationError>> {
    run_lanes_impl::<L, R>(cases)
}

#[inline(always)]
fn run_lanes_impl<const L: usize, R: Recorder<L>>(
    cases: &[BatchCase<'_>],
) -> Vec<Result<R::Output, SimulationError>> {
    assert!(!cases.is_empty() && cases.len() <= L);
    let solver = *cases[0].solver;
    let spp = solver.steps_per_mesh_period;
    let case = |l: usize| &cases[l.min(cases.len() - 1)];
    let models: [GearPairModel; L] = std::array::from_fn(|l| GearPairModel::new(case(l).pair, spp));
    let kernel = Kernel::<L>::new(&models);
    let h: Lane<L> = std::array::from_fn(|l| models[l].step());
    let limit: Lane<L> = std::array::from_fn(|l| case(l).solver.divergence_limit());
    let mut status: [Option<SimulationError>; L] = std::array::from_fn(|_| None);
    let mut y: LaneState<L> = [[0.0; L]; 10];
    for l in 0..L {
        let s = match case(l).initial {
            InitialState::StaticEquilibrium => models[l].static_equilibrium(),
            InitialState::Given(s) => State::from(s),
        };
        for i in 0..10 {
            y[i][l] = s[i];
        }
    }
    // A lane that fails keeps its error and continues on a harmless zero
    // state (its numbers are dropped), so that the others are unaffected.
    let check = |y: &mut LaneState<L>,
                 period: usize,
                 step: u64,
                 status: &mut [Option<SimulationError>; L]| {
        for l in 0..L {
            if status[l].is_none() {
                if let Err(e) = check_state(&lane_state(y, l), period, step as f64 * h[l], limit[l])
                {
                    status[l] = Some(e);
                    for entry in y.iter_mut() {
                        entry[l] = 0.0;
                    }
                }
            }
        }
        status.iter().all(Option::is_some)
    };
    let finish_failed = |status: [Option<SimulationError>; L]| {
        status
            .into_iter()
            .take(cases.len())
            .map(|e| Err(e.expect("failed lane")))
            .collect()
    };
    // `h * 0.0` as in the one-case path: the start time of the check.
    if check(&mut y, 0, 0, &mut status) {
        return finish_failed(status);
    }
    let mut step: u64 = 0;
    for period in 0..solver.transient_mesh_periods {
        kernel.period_inline(&mut y);
        step += spp as u64;
        if check(&mut y, period + 1, step, &mut status) {
            return finish_failed(status);
        }
    }
    let mut rec = R::new(&models, &solver);
    for period in 0..solver.recorded_mesh_periods {
        rec.period_start(&y);
        for p in 0..spp {
            let start = y;
            let (mut acc, mesh) = kernel.step_with_mesh(p, &mut y);
            for l in 0..L {
                acc[4][l] -= kernel.error_acceleration[p][l];
            }
            rec.sample(
                &models,
                step + p as u64,
                &start,
                &acc,
                &mesh,
                &kernel.grid[2 * p].error,
            );
        }
        step += spp as u64;
        if check(
            &mut y,
            solver.transient_mesh_periods + period + 1,
            step,
            &mut status,
        ) {
            return finish_failed(status);
        }
    }
    (0..cases.len())
        .map(|l| match status[l].take() {
            Some(e) => Err(e),
            None => Ok(rec.finish(l, &models, lane_state(&y, l).into())),
        })
        .collect()
}

/// Keeps everything [`Simulation`] holds.
pub(crate) struct FullRecorder<const L: usize> {
    sims: [Simulation; L],
    apart: [usize; L],
    back: [usize; L],
}

impl<const L: usize> Recorder<L> for FullRecorder<L> {
    type Output = Simulation;

    fn new(models: &[GearPairModel; L], solver: &SolverSettings) -> Self {
        let spp = solver.steps_per_mesh_period;
        let n = spp * solver.recorded_mesh_periods;
        FullRecorder {
            sims: std::array::from_fn(|l| Simulation {
                mesh_frequency_hz: models[l].pair().mesh_frequency_hz(),
                steps_per_mesh_period: spp,
                recorded_mesh_periods: solver.recorded_mesh_periods,
                time: Vec::with_capacity(n),
                acceleration: std::array::from_fn(|_| Vec::with_capacity(n)),
                mesh_force: Vec::with_capacity(n),
                mesh_deflection: Vec::with_capacity(n),
                transmission_error: Vec::with_capacity(n),
                pinion_angular_acceleration: Vec::with_capacity(n),
                gear_angular_acceleration: Vec::with_capacity(n),
                separation_fraction: 0.0,
                backside_fraction: 0.0,
                poincare: Vec::with_capacity(solver.recorded_mesh_periods),
                final_state: [0.0; 10],
            }),
            apart: [0; L],
            back: [0; L],
        }
    }

    fn period_start(&mut self, y: &LaneState<L>) {
        for (l, sim) in self.sims.iter_mut().enumerate() {
            sim.poincare.push(std::array::from_fn(|i| y[i][l]));
        }
    }

    #[inline(always)]
    fn sample(
        &mut self,
        models: &[GearPairModel; L],
        step: u64,
        y: &LaneState<L>,
        acceleration: &[Lane<L>; 5],
        mesh: &StageMesh<L>,
        error: &Lane<L>,
    ) {
        for l in 0..L {
            let sim = &mut self.sims[l];
            let model = &models[l];
            sim.time.push(step as f64 * model.step());
            for (c, a) in acceleration.iter().enumerate() {
                sim.acceleration[c].push(a[l]);
            }
            let (force, deflection) = (mesh.force[l], mesh.deflection[l]);
            sim.mesh_force.push(force);
            sim.mesh_deflection.push(deflection);
            sim.transmission_error.push(y[X][l] - error[l]);
            let (ap, ag) = model.angular_accelerations(force);
            sim.pinion_angular_acceleration.push(ap);
            sim.gear_angular_acceleration.push(ag);
            let b = model.pair().half_backlash;
            if deflection.abs() <= b {
                self.apart[l] += 1;
            } else if deflection < -b {
                self.back[l] += 1;
            }
        }
    }

    fn finish(
        &mut self,
        l: usize,
        _models: &[GearPairModel; L],
        final_state: [f64; 10],
    ) -> Simulation {
        let mut sim = std::mem::replace(&mut self.sims[l], empty_simulation());
        let n = sim.time.len();
        sim.separation_fraction = self.apart[l] as f64 / n as f64;
        sim.backside_fraction = self.back[l] as f64 / n as f64;
        sim.final_state = final_state;
        sim
    }
}

fn empty_simulation() -> Simulation {
    Simulation {
        mesh_frequency_hz: 0.0,
        steps_per_mesh_period: 0,
        recorded_mesh_periods: 0,
        time: Vec::new(),
        acceleration: Default::default(),
        mesh_force: Vec::new(),
        mesh_deflection: Vec::new(),
        transmission_error: Vec::new(),
        pinion_angular_acceleration: Vec::new(),
        gear_angular_acceleration: Vec::new(),
        separation_fraction: 0.0,
        backside_fraction: 0.0,
        poincare: Vec::new(),
        final_state: [0.0; 10],
    }
}

/// Keeps the online measures of the five acceleration channels
/// ([`RecordStats`]: sums, extremes and one mesh period of the fold per
/// channel and lane), the contact counts and the Poincaré section; no
/// sample is kept.
///
/// The measures are those of [`Simulation::amplitudes`] bit for bit: that
/// replays the stored record through the same [`RecordStats`], and every
/// `(channel, lane)` entry sees the same operations in the same order.
pub(crate) struct SummaryRecorder<const L: usize> {
    stats: RecordStats<5, L>,
    basis: MeshOrderBasis,
    half_backlash: Lane<L>,
    apart: [usize; L],
    back: [usize; L],
    recorded_mesh_periods: usize,
    steps_per_mesh_period: usize,
    poincare: [Vec<[f64; 10]>; L],
}

impl<const L: usize> Recorder<L> for SummaryRecorder<L> {
    type Output = Summary;

    fn new(models: &[GearPairModel; L], solver: &SolverSettings) -> Self {
        let spp = solver.steps_per_mesh_period;
        SummaryRecorder {
            stats: RecordStats::new(spp),
            basis: MeshOrderBasis::new(spp, solver.recorded_mesh_periods),
            half_backlash: std::array::from_fn(|l| models[l].pair().half_backlash),
            apart: [0; L],
            back: [0; L],
            recorded_mesh_periods: solver.recorded_mesh_periods,
            steps_per_mesh_period: spp,
            poincare: std::array::from_fn(|_| Vec::with_capacity(solver.recorded_mesh_periods)),
        }
    }

    fn period_start(&mut self, y: &LaneState<L>) {
        for (l, p) in self.poincare.iter_mut().enumerate() {
            p.push(std::array::from_fn(|i| y[i][l]));
        }
    }

    #[inline(always)]
    fn sample(
        &mut self,
        _models: &[GearPairModel; L],
        _step: u64,
        _y: &LaneState<L>,
        acceleration: &[Lane<L>; 5],
        mesh: &StageMesh<L>,
        _error: &Lane<L>,
    ) {
        self.stats.push(acceleration);
        for l in 0..L {
            let (d, b) = (mesh.deflection[l], self.half_backlash[l]);
            self.apart[l] += (d.abs() <= b) as usize;
            self.back[l] += (d < -b) as usize;
        }
    }

    fn finish(&mut self, l: usize, models: &[GearPairModel; L], final_state: [f64; 10]) -> Summary {
        let nf = self.stats.len() as f64;
        let whole = self.stats.len() == self.steps_per_mesh_period * self.recorded_mesh_periods;
        let basis = whole.then_some(&self.basis);
        let amplitudes: [Amplitudes; 5] =
            std::array::from_fn(|c| self.stats.amplitudes(c, l, basis));
        Summary {
            mesh_frequency_hz: models[l].pair().mesh_frequency_hz(),
            steps_per_mesh_period: self.steps_per_mesh_period,
            recorded_mesh_periods: self.recorded_mesh_periods,
            amplitudes,
            separation_fraction: self.apart[l] as f64 / nf,
            backside_fraction: self.back[l] as f64 / nf,
            final_state,
            poincare: std::mem::take(&mut self.poincare[l]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_grid_step;
    use crate::simulate::{simulate_from, simulate_summary_from};
    use crate::sweep::{for_each_case, for_each_case_summary, metrics, summary_metrics};
    use crate::Config;
    use std::sync::Mutex;

    /// The textbook path, as `simulate_from` was written before the batched
    /// kernel: `rk4_grid_step` on `GearPairModel`, outputs from
    /// `GearPairModel::mesh`. Kept here as the reference of the kernel.
    fn reference(
        pair: &GearPair,
        solver: &SolverSettings,
        initial: InitialState,
    ) -> Result<Simulation, SimulationError> {
        let spp = solver.steps_per_mesh_period;
        let model = GearPairModel::new(pair, spp);
        let h = model.step();
        let limit = solver.divergence_limit();
        let mut y = match initial {
            InitialState::StaticEquilibrium => model.static_equilibrium(),
            InitialState::Given(s) => State::from(s),
        };
        check_state(&y, 0, h * 0.0, limit)?;
        let mut step: u64 = 0;
        for period in 0..solver.transient_mesh_periods {
            for p in 0..spp {
                y = rk4_grid_step(&model, 2 * p, h, &y).0;
            }
            step += spp as u64;
            check_state(&y, period + 1, step as f64 * h, limit)?;
        }
        let mut sim = empty_simulation();
        sim.mesh_frequency_hz = pair.mesh_frequency_hz();
        sim.steps_per_mesh_period = spp;
        sim.recorded_mesh_periods = solver.recorded_mesh_periods;
        let error_acc = model.error_acceleration_table();
        let b = pair.half_backlash;
        let (mut apart, mut back) = (0usize, 0usize);
        for period in 0..solver.recorded_mesh_periods {
            sim.poincare.push(y.into());
            for p in 0..spp {
                let (next, dy) = rk4_grid_step(&model, 2 * p, h, &y);
                let ex = model.tabulated(2 * p);
                let mesh = model.mesh(&ex, &y);
                sim.time.push((step + p as u64) as f64 * h);
                for c in 0..4 {
                    sim.acceleration[c].push(dy[5 + c]);
                }
                sim.acceleration[4].push(dy[9] - error_acc[p]);
                sim.mesh_force.push(mesh.force);
                sim.mesh_deflection.push(mesh.deflection);
                sim.transmission_error.push(y[X] - ex.error);
                let (ap, ag) = model.angular_accelerations(mesh.force);
                sim.pinion_angular_acceleration.push(ap);
                sim.gear_angular_acceleration.push(ag);
                if mesh.deflection.abs() <= b {
                    apart += 1;
                } else if mesh.deflection < -b {
                    back += 1;
                }
                y = next;
            }
            step += spp as u64;
            check_state(
                &y,
                solver.transient_mesh_periods + period + 1,
                step as f64 * h,
                limit,
            )?;
        }
        let n = sim.time.len();
        sim.separation_fraction = apart as f64 / n as f64;
        sim.backside_fraction = back as f64 / n as f64;
        sim.final_state = y.into();
        Ok(sim)
    }

    /// Bit patterns, so that `-0.0 != 0.0` and NaNs compare.
    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn assert_same(a: &Simulation, b: &Simulation, what: &str) {
        assert_eq!(bits(&a.time), bits(&b.time), "{what}: time");
        for c in 0..5 {
            assert_eq!(
                bits(&a.acceleration[c]),
                bits(&b.acceleration[c]),
                "{what}: channel {c}"
            );
        }
        assert_eq!(
            bits(&a.mesh_force),
            bits(&b.mesh_force),
            "{what}: mesh force"
        );
        assert_eq!(
            bits(&a.mesh_deflection),
            bits(&b.mesh_deflection),
            "{what}: deflection"
        );
        assert_eq!(
            bits(&a.transmission_error),
            bits(&b.transmission_error),
            "{what}: transmission error"
        );
        assert_eq!(
            bits(&a.pinion_angular_acceleration),
            bits(&b.pinion_angular_acceleration),
            "{what}: pinion"
        );
        assert_eq!(
            bits(&a.gear_angular_acceleration),
            bits(&b.gear_angular_acceleration),
            "{what}: gear"
        );
        assert_eq!(
            bits(&a.final_state),
            bits(&b.final_state),
            "{what}: final state"
        );
        let pa: Vec<f64> = a.poincare.iter().flatten().copied().collect();
        let pb: Vec<f64> = b.poincare.iter().flatten().copied().collect();
        assert_eq!(bits(&pa), bits(&pb), "{what}: poincare");
        assert_eq!(
            a.separation_fraction.to_bits(),
            b.separation_fraction.to_bits(),
            "{what}"
        );
        assert_eq!(
            a.backside_fraction.to_bits(),
            b.backside_fraction.to_bits(),
            "{what}"
        );
    }

    /// Seven lanes that differ in every way a sweep varies them: pitch-error
    /// scale (0 to 11, two of them with teeth separating), speed (so the
    /// step size), backlash, damping, and one given initial state.
    fn lanes() -> (Vec<Case>, Vec<InitialState>) {
        let text = include_str!("../../../configs/baseline-lumped.toml");
        let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
        config.set("solver.steps_per_mesh_period", "128").unwrap();
        config.set("solver.transient_mesh_periods", "12").unwrap();
        config.set("solver.recorded_mesh_periods", "4").unwrap();
        let mut cases = config.study().unwrap().cases;
        cases[2].pair.pinion_speed_rpm = 2300.0;
        cases[3].pair.half_backlash = 0.0;
        cases[4].pair.mesh_damping *= 0.2;
        cases[5].pair.pitch_error.amplitude *= 8.0;
        cases[6].pair.pinion_torque = 20.0;
        let mut initial = vec![InitialState::StaticEquilibrium; cases.len()];
        let mut given = GearPairModel::new(&cases[1].pair, 128).static_equilibrium();
        given[9] = 0.05;
        initial[1] = InitialState::Given(given.into());
        (cases, initial)
    }

    #[test]
    fn one_case_path_is_bit_identical_to_textbook_rk4() {
        let (cases, initial) = lanes();
        for (c, init) in cases.iter().zip(&initial) {
            let fast = simulate_from(&c.pair, &c.solver, *init).unwrap();
            let slow = reference(&c.pair, &c.solver, *init).unwrap();
            assert_same(&fast, &slow, &c.name);
        }
    }

    #[test]
    fn batched_lanes_are_bit_identical_to_one_case_path() {
        let (cases, initial) = lanes();
        let one: Vec<Simulation> = cases
            .iter()
            .zip(&initial)
            .map(|(c, i)| reference(&c.pair, &c.solver, *i).unwrap())
            .collect();
        // Every batch width the dispatcher uses: 1, 2, LANES, and a padded one.
        for width in [1, 2, 3, LANES, cases.len()] {
            let batch: Vec<BatchCase> = cases
                .iter()
                .zip(&initial)
                .map(|(c, &i)| BatchCase {
                    pair: &c.pair,
                    solver: &c.solver,
                    initial: i,
                })
                .collect();
            let mut got = Vec::new();
            for chunk in batch.chunks(width) {
                got.extend(simulate_batch(chunk).unwrap());
            }
            for (k, (g, r)) in got.iter().zip(&one).enumerate() {
                assert_same(g.as_ref().unwrap(), r, &format!("width {width}, lane {k}"));
            }
        }
    }

    #[test]
    fn summary_metrics_are_bit_identical_to_full_metrics() {
        let (cases, initial) = lanes();
        let batch: Vec<BatchCase> = cases
            .iter()
            .zip(&initial)
            .map(|(c, &i)| BatchCase {
                pair: &c.pair,
                solver: &c.solver,
                initial: i,
            })
            .collect();
        let summaries = summarize_batch(&batch).unwrap();
        for ((c, init), s) in cases.iter().zip(&initial).zip(&summaries) {
            let full = reference(&c.pair, &c.solver, *init).unwrap();
            let s = s.as_ref().unwrap();
            assert_eq!(
                bits(&summary_metrics(s)),
                bits(&metrics(&full)),
                "{}",
                c.name
            );
            let one = simulate_summary_from(&c.pair, &c.solver, *init).unwrap();
            assert_eq!(&one, s, "{}", c.name);
            assert_eq!(bits(&one.final_state), bits(&full.final_state));
            let all = full.all_amplitudes();
            for (k, ch) in crate::Channel::ALL.into_iter().enumerate() {
                let (x, y, z) = (s.amplitudes(ch), full.amplitudes(ch), all[k]);
                for (a, b) in [(x, y), (y, z)] {
                    assert_eq!(a.mean.to_bits(), b.mean.to_bits());
                    assert_eq!(a.rms.to_bits(), b.rms.to_bits());
                    assert_eq!(a.peak.to_bits(), b.peak.to_bits());
                    assert_eq!(bits(&a.mesh_orders), bits(&b.mesh_orders));
                }
            }
        }
        // The lanes really differ: the separating and back-side cases.
        assert!(summaries
            .iter()
            .any(|s| s.as_ref().unwrap().separation_fraction > 0.0));
    }

    #[test]
    fn a_diverging_lane_fails_alone_with_the_one_case_error() {
        let (mut cases, _) = lanes();
        // Negative mesh damping: the mesh mode grows until the 10 mm guard.
        cases[2].pair.mesh_damping = -2.0e4;
        cases[3].solver.divergence_limit_nm = 1;
        let batch: Vec<BatchCase> = cases[..LANES].iter().map(BatchCase::from).collect();
        let got = simulate_batch(&batch).unwrap();
        for (c, g) in cases[..LANES].iter().zip(&got) {
            let r = reference(&c.pair, &c.solver, InitialState::StaticEquilibrium);
            match (g, &r) {
                (Ok(g), Ok(r)) => assert_same(g, r, &c.name),
                (Err(g), Err(r)) => assert_eq!(g, r, "{}", c.name),
                _ => panic!(
                    "{}: batch {:?} vs one-case {:?}",
                    c.name,
                    g.is_ok(),
                    r.is_ok()
                ),
            }
        }
        assert!(got[2].is_err() && got[3].is_err() && got[0].is_ok() && got[1].is_ok());
    }

    #[test]
    fn sweep_results_do_not_depend_on_thread_count() {
        let (cases, _) = lanes();
        let run = |threads| {
            let out = Mutex::new(vec![Vec::new(); cases.len()]);
            for_each_case_summary(&cases, Some(threads), None, |c, r| {
                out.lock().unwrap()[c.index] = bits(&summary_metrics(&r.unwrap()));
            })
            .unwrap();
            out.into_inner().unwrap()
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
        let full = Mutex::new(vec![Vec::new(); cases.len()]);
        for_each_case(&cases, Some(2), None, |c, r| {
            full.lock().unwrap()[c.index] = bits(&metrics(&r.unwrap()));
        })
        .unwrap();
        assert_eq!(one, full.into_inner().unwrap());
    }

    #[test]
    fn folded_mesh_orders_agree_with_the_fft_to_rounding() {
        // The documented bound of `MeshOrderBasis`: the fold adds `recorded`
        // terms and the DFT `spp`, rustfft's error grows as log2(n); the
        // difference stays below (recorded + spp + log2 n) eps mean|a|.
        let (cases, _) = lanes();
        for c in &cases {
            let sim = simulate_from(&c.pair, &c.solver, InitialState::StaticEquilibrium).unwrap();
            let (spp, rec) = (sim.steps_per_mesh_period, sim.recorded_mesh_periods);
            let n = spp * rec;
            for ch in crate::Channel::ALL {
                let a = sim.channel(ch);
                let fft = crate::spectrum::amplitude_spectrum(a);
                let mean_abs = a.iter().map(|v| v.abs()).sum::<f64>() / n as f64;
                let bound = (rec + spp + n.ilog2() as usize) as f64 * f64::EPSILON * mean_abs;
                let got = sim.amplitudes(ch).mesh_orders;
                for k in 1..=3 {
                    let want = fft[k * rec];
                    assert!(
                        (got[k - 1] - want).abs() <= bound,
                        "{} {ch:?} order {k}: {} vs {want}",
                        c.name,
                        got[k - 1]
                    );
                }
            }
        }
    }

    #[test]
    fn batches_group_compatible_cases_in_case_order() {
        let a = SolverSettings::default();
        let b = SolverSettings {
            recorded_mesh_periods: 64,
            ..a
        };
        let c = SolverSettings {
            divergence_limit_nm: 5,
            ..a
        };
        let solvers = [&a, &b, &a, &c, &b, &a, &a, &a];
        assert_eq!(
            plan_batches(&solvers, 4),
            vec![vec![0, 2, 3, 5], vec![1, 4], vec![6, 7]]
        );
        let lanes = [BatchCase {
            pair: &lanes().0[0].pair,
            solver: &a,
            initial: InitialState::StaticEquilibrium,
        }];
        let mixed = [
            lanes[0],
            BatchCase {
                solver: &b,
                ..lanes[0]
            },
        ];
        assert_eq!(
            simulate_batch(&mixed).unwrap_err(),
            IncompatibleBatch { case: 1 }
        );
    }
}
