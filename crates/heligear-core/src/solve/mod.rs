//! Solving a case: fixed-step RK4 from an initial state through a transient
//! and a record, one case alone or several in the lanes of one kernel.
//!
//! - [`kernel`]: the RK4 kernel of `L` lanes (AVX2 when present);
//! - [`simulate`] / [`simulate_from`]: one case with its full record
//!   ([`Simulation`]);
//! - [`simulate_batch`]: several compatible cases at once, each lane
//!   bit-identical to the one-case path (the one-case path is the kernel
//!   with one lane);
//! - the summary path, which keeps no samples, lives with the measures it
//!   computes (the `measures` layer).
//!
//! ```
//! use heligear_core::solve::{simulate, simulate_batch, BatchCase};
//! use heligear_core::Config;
//!
//! let text = include_str!("../../../../configs/baseline-lumped.toml");
//! let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
//! config.set("solver.transient_mesh_periods", "10").unwrap();
//! config.set("solver.recorded_mesh_periods", "4").unwrap();
//! let cases = config.study().unwrap().into_cases();
//! let lanes: Vec<BatchCase> = cases.iter().map(|c| BatchCase::new(&c.pair, &c.solver)).collect();
//! let batch = simulate_batch(&lanes).unwrap();
//! let one = simulate(&cases[3].pair, &cases[3].solver).unwrap();
//! assert_eq!(batch[3].as_ref().unwrap().acceleration, one.acceleration);
//! ```

pub mod contact;
pub mod kernel;
pub(crate) mod lanes;
pub mod method;
pub(crate) mod record;

use crate::error::SimulationError;
use crate::model::law::{Assembled, PairTopology, PAIR_COORDINATES as P};
use crate::model::Model;
use crate::params::GearPair;
use crate::system::{CoordinateMap, System};
use lanes::run_lanes;
use record::FullRecorder;
use serde::Serialize;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

pub use contact::Contact;
pub use kernel::{instruction_set, lanes, Kernel, LaneState, LANES, WIDE_LANES};
pub use method::Method;

/// Solver settings: the method and its grid, transient and record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SolverSettings {
    /// The method (`solver.method`, RK4 unless given).
    #[serde(skip_serializing_if = "Method::is_default")]
    pub method: Method,
    /// RK4 steps per mesh period.
    pub steps_per_mesh_period: usize,
    /// Mesh periods integrated and discarded before recording.
    pub transient_mesh_periods: usize,
    /// Mesh periods recorded (the steady state analysed).
    pub recorded_mesh_periods: usize,
    /// A displacement beyond this magnitude (m, as integer nanometres to keep
    /// the settings `Eq`) stops the case as diverged.
    pub divergence_limit_nm: u64,
}

impl SolverSettings {
    /// Divergence limit, m.
    pub fn divergence_limit(&self) -> f64 {
        self.divergence_limit_nm as f64 * 1e-9
    }
}

impl Default for SolverSettings {
    /// The baseline's settings: 256 steps per mesh period, 200 periods
    /// discarded, 128 recorded, divergence beyond 10 mm.
    fn default() -> Self {
        SolverSettings {
            method: Method::Rk4,
            steps_per_mesh_period: 256,
            transient_mesh_periods: 200,
            recorded_mesh_periods: 128,
            divergence_limit_nm: 10_000_000,
        }
    }
}

/// Where to start the integration.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum InitialState {
    /// Static equilibrium with mean stiffness, teeth in contact.
    #[default]
    StaticEquilibrium,
    /// A given state of the system's `2 n` entries (for example a
    /// neighbour's final state).
    Given(Arc<[f64]>),
}

impl InitialState {
    /// The given state `s`.
    pub fn given(s: &[f64]) -> Self {
        InitialState::Given(s.into())
    }
}

/// What one mesh's record holds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MeshRecord {
    /// Dynamic normal mesh force `F_n`, N (in the paper's model the mesh
    /// damping acts, and pulls, while the teeth are apart).
    pub force: Vec<f64>,
    /// Contact force: `F_n` while the teeth are in contact, exactly zero
    /// while they are apart, N.
    pub contact_force: Vec<f64>,
    /// Normal mesh deflection `delta_n`, m.
    pub deflection: Vec<f64>,
    /// Dynamic transmission error `x - e` along the transverse line of
    /// action, m.
    pub transmission_error: Vec<f64>,
    /// The shares of the record with the teeth apart and on the back
    /// flank, and with per-tooth errors each tooth pair's share of its time
    /// in the zone that it carries load ([`Contact`]).
    pub contact: Contact,
    /// With per-tooth errors, the tooth counts `(z_p, z_g)` of its gears;
    /// `None` otherwise.
    pub shaft_teeth: Option<[usize; 2]>,
    /// The static normal mesh force (`T_p / (r_bp cos(beta_b))` for the
    /// pair), N: what the dynamic factors divide the contact force by.
    pub static_normal_force: f64,
    /// The transmission error with the flanks touching and no load, m:
    /// what the static transmission error under load is measured from.
    pub flank_contact_transmission_error: f64,
}

impl MeshRecord {
    /// The dynamic transmission error at each sample of `range`, m: the
    /// transmission error less its mean over the whole record (the static
    /// transmission error under load, with the half backlash).
    pub fn dynamic_transmission_error(&self, range: std::ops::Range<usize>) -> Vec<f64> {
        let n = self.transmission_error.len().max(1) as f64;
        let mean = self.transmission_error.iter().sum::<f64>() / n;
        self.transmission_error[range]
            .iter()
            .map(|x| x - mean)
            .collect()
    }
}

/// A finished simulation: the recorded steady state, its series named and
/// sized by the system's map of coordinates.
///
/// Its measures (amplitudes, spectra) are in the `measures` layer.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The map of the system's coordinates: the names and units of every
    /// series, in the units of its form (in the dimensionless form seconds
    /// are `tau`, metres `b'`).
    pub map: Arc<CoordinateMap>,
    /// Mesh frequency of the first mesh, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Mesh periods after which the excitation repeats (the Poincaré
    /// section is taken once per such period).
    pub period_mesh_periods: usize,
    /// With per-tooth errors on the first mesh, its tooth counts `(z_p,
    /// z_g)`: the record's measures include the shaft orders and
    /// sidebands. `None` otherwise.
    pub shaft_teeth: Option<[usize; 2]>,
    /// Sample times of the record, s (from the start of integration).
    pub time: Vec<f64>,
    /// Accelerations of the map's channels, m/s^2, in its order.
    pub acceleration: Vec<Vec<f64>>,
    /// Each mesh's record.
    pub meshes: Vec<MeshRecord>,
    /// Each body's angular acceleration, rad/s^2, in the map's order.
    pub angular_acceleration: Vec<Vec<f64>>,
    /// The state at each sample (the step's start), in the map's state
    /// order (the coordinates, then their velocities).
    pub state: Vec<Vec<f64>>,
    /// State once per period of the excitation over the record (a Poincaré
    /// section), taken at the start of each recorded period.
    pub poincare: Vec<Vec<f64>>,
    /// State at the end of the run (for continuation).
    pub final_state: Vec<f64>,
    /// What turns the record into support forces, one per support of the
    /// map ([`Simulation::bearing_force`]).
    pub supports: Vec<SupportLaw>,
}

/// A support's force law as a record needs it: the share of each mesh's
/// normal force that its coordinate takes and the body's mass on it (zero
/// where the support is rigid).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SupportLaw {
    /// The coordinate held, which is its channel.
    pub coordinate: usize,
    /// `(mesh, share)`: `+-cos(beta_b)` on a transverse coordinate,
    /// `+-sin(beta_b)` on an axial one.
    pub shares: Vec<(usize, f64)>,
    /// Mass on the coordinate, kg (0 for a rigid support).
    pub mass: f64,
}

impl SupportLaw {
    /// The laws of the supports of `model`'s map.
    pub fn of(model: &crate::model::Model) -> Vec<SupportLaw> {
        let c = model.coefficients();
        let ports = crate::model::law::Topology::meshes(model.topology());
        model
            .map()
            .supports
            .iter()
            .map(|s| {
                let i = s.coordinate;
                let mut shares = Vec::new();
                for (e, p) in ports.iter().enumerate() {
                    let (cos, sin) = (c.meshes[e].cos_b, c.meshes[e].sin_b);
                    for (port, share) in [(p.ya, cos), (p.yb, -cos), (p.za, -sin), (p.zb, sin)] {
                        if port == i {
                            shares.push((e, share));
                        }
                    }
                }
                let inv = c.inverse_mass[i];
                SupportLaw {
                    coordinate: i,
                    shares,
                    mass: if inv == 0.0 { 0.0 } else { 1.0 / inv },
                }
            })
            .collect()
    }

    /// The force the support exerts on its body, reversed: `k q + c q'`,
    /// N, from the meshes' normal forces `f_n(e)` and the body's
    /// acceleration `a` along it. The body's equation `m q'' = F - (k q + c
    /// q')`, with `F` the meshes' forces along it (`F_n cos(beta_b)` on y,
    /// `F_n sin(beta_b)` on z, opposite on the two bodies), gives it as
    /// `F - m q''`; a rigid support carries `F`. The sum starts from `-0.0`,
    /// so one mesh's share is that product exactly.
    #[inline(always)]
    pub fn force(&self, f_n: impl Fn(usize) -> f64, a: f64) -> f64 {
        let mut f = -0.0;
        for &(e, share) in &self.shares {
            f += f_n(e) * share;
        }
        f - self.mass * a
    }
}

impl Simulation {
    /// Series of doubles a record of `map` keeps per sample: time, the
    /// channels, each mesh's force, contact force, deflection and
    /// transmission error, each body's angular acceleration, the state
    /// (22 for the pair).
    pub fn series(map: &CoordinateMap) -> usize {
        1 + map.channels.len() + 4 * map.meshes.len() + map.bodies.len() + map.state_len()
    }

    /// Bytes of the record of one run of `map` with these solver settings,
    /// whose excitation repeats every `cycle` mesh periods: its series and
    /// its Poincaré section (buffers are reserved exactly, so this is what
    /// is allocated).
    pub fn record_bytes(map: &CoordinateMap, solver: &SolverSettings, cycle: usize) -> f64 {
        Self::record_bytes_for(
            map,
            solver.steps_per_mesh_period,
            solver.recorded_mesh_periods,
            cycle,
        )
    }

    /// [`record_bytes`](Self::record_bytes) of a record of
    /// `recorded_mesh_periods` at `steps_per_mesh_period`.
    pub fn record_bytes_for(
        map: &CoordinateMap,
        steps_per_mesh_period: usize,
        recorded_mesh_periods: usize,
        cycle: usize,
    ) -> f64 {
        let n = (steps_per_mesh_period * recorded_mesh_periods) as f64;
        let sections = (recorded_mesh_periods / cycle.max(1)) as f64;
        n * (Self::series(map) * 8) as f64 + sections * (map.state_len() * 8) as f64
    }

    /// The form whose units the record is in.
    pub fn form(&self) -> crate::vocab::Form {
        self.map.form
    }

    /// Acceleration record of channel `c` of the map, m/s^2.
    pub fn channel(&self, c: usize) -> &[f64] {
        &self.acceleration[c]
    }

    /// The dynamic force of support `i` of the map at each sample of
    /// `range`, N: `k q + c q'`, what the support passes to the housing
    /// ([`SupportLaw::force`]).
    pub fn bearing_force(&self, i: usize, range: std::ops::Range<usize>) -> Vec<f64> {
        let law = &self.supports[i];
        let a = &self.acceleration[self.map.channel_of(law.coordinate).expect("a channel")];
        range
            .map(|k| law.force(|e| self.meshes[e].force[k], a[k]))
            .collect()
    }
}

/// Simulates one case from static equilibrium.
pub fn simulate(pair: &GearPair, solver: &SolverSettings) -> Result<Simulation, SimulationError> {
    simulate_from(pair, solver, InitialState::StaticEquilibrium)
}

/// Simulates one case from a chosen initial state.
pub fn simulate_from(
    pair: &GearPair,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<Simulation, SimulationError> {
    one_lane::<FullRecorder<1>>(pair, solver, initial)
}

/// One case through the one-lane kernel with the recorder `R`.
pub(crate) fn one_lane<R: lanes::Recorder<1, 5>>(
    pair: &GearPair,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<R::Output, SimulationError> {
    let case = BatchCase {
        initial,
        ..BatchCase::new(pair, solver)
    };
    let one = std::slice::from_ref(&case);
    let t = &PairTopology;
    let Method::Rk4 = solver.method;
    match pair.excitation.slots() {
        1 => run_lanes::<1, 1, P, _, R>(one, t),
        2 => run_lanes::<1, 2, P, _, R>(one, t),
        3 => run_lanes::<1, 3, P, _, R>(one, t),
        4 => run_lanes::<1, 4, P, _, R>(one, t),
        5 => run_lanes::<1, 5, P, _, R>(one, t),
        _ => run_lanes::<1, MAX_SLOTS, P, _, R>(one, t),
    }
    .pop()
    .expect("one lane gives one result")
}

/// Simulates one system (any assembly of bodies, meshes, supports and
/// couplings) from `initial`, with its full record.
///
/// The pair as a system ([`System::of_pair`]) gives what [`simulate_from`]
/// gives within rounding; [`simulate_from`] runs it on the pair's topology
/// known at compile time, this on the topology read from the system.
pub fn simulate_system(
    system: &System,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<Simulation, SimulationError> {
    let case = BatchCase {
        initial,
        ..BatchCase::of_system(system, solver)
    };
    run_batch::<record::Full>(std::slice::from_ref(&case), 1)
        .expect("one case is compatible with itself")
        .pop()
        .expect("one lane gives one result")
}

/// What a case integrates: the problem side of the seam between the
/// problem and the method.
#[derive(Debug, Clone, Copy)]
pub enum Problem<'a> {
    /// The pair, integrated on its topology known at compile time (five
    /// coordinates): the fast path of every shipped config.
    Pair(&'a GearPair),
    /// Any system, integrated on the topology read from it, its
    /// coordinates padded to the kernel's capacity
    /// ([`MAX_SYSTEM_COORDINATES`]; padding coordinates have no mass, no
    /// force and stay zero).
    System(&'a System),
}

/// The most coordinates a system integrated by the kernel has.
pub const MAX_SYSTEM_COORDINATES: usize = 16;

impl Problem<'_> {
    /// Its model on the RK4 grid of `steps_per_period` steps per period of
    /// its first mesh.
    pub fn model(&self, steps_per_period: usize) -> Model {
        match self {
            Problem::Pair(p) => Model::of_pair(p, steps_per_period),
            Problem::System(s) => Model::new(s, steps_per_period),
        }
    }

    /// [`model`](Self::model), its excitation tables allocated fallibly.
    pub fn try_model(
        &self,
        steps_per_period: usize,
    ) -> Result<Model, std::collections::TryReserveError> {
        match self {
            Problem::Pair(p) => Model::try_new(&System::of_pair(p), steps_per_period),
            Problem::System(s) => Model::try_new(s, steps_per_period),
        }
    }

    /// Mesh periods after which its excitation repeats.
    pub fn period_mesh_periods(&self) -> usize {
        match self {
            Problem::Pair(p) => p.excitation.period_mesh_periods(),
            Problem::System(s) => s.meshes[0].excitation.period_mesh_periods(),
        }
    }

    /// Terms of its mesh forces: the most tooth pairs a mesh has at once.
    pub fn slots(&self) -> usize {
        match self {
            Problem::Pair(p) => p.excitation.slots(),
            Problem::System(s) => s
                .meshes
                .iter()
                .map(|m| m.excitation.slots())
                .max()
                .unwrap_or(1),
        }
    }

    /// With per-tooth errors on its first mesh, that mesh's tooth counts.
    pub fn shaft_teeth(&self) -> Option<[usize; 2]> {
        match self {
            Problem::Pair(p) => p.shaft_teeth(),
            Problem::System(s) => s.shaft_teeth(0),
        }
    }

    /// The system's topology and map, which every case of its batch must
    /// share; `None` for the pair.
    /// (`Some(None)` for a system whose elements make no system.)
    fn shape(&self) -> Option<Option<(Assembled, CoordinateMap)>> {
        match self {
            Problem::Pair(_) => None,
            Problem::System(s) => Some(s.check().ok().map(|_| (Assembled::of(s), s.map()))),
        }
    }

    /// Why the kernel cannot integrate it, before any step: elements that
    /// make no system, meshes of other frequencies, too many coordinates.
    fn unsupported(&self) -> Option<SimulationError> {
        let Problem::System(s) = self else {
            return None;
        };
        let reason = if let Err(e) = s.check() {
            e.0
        } else if s.meshes.is_empty() {
            "it has no mesh".into()
        } else if let Err(e) = Model::supports(s) {
            e
        } else if s.map().len() > MAX_SYSTEM_COORDINATES {
            format!(
                "it has {} coordinates, more than the kernel's {MAX_SYSTEM_COORDINATES}",
                s.map().len()
            )
        } else {
            return None;
        };
        Some(SimulationError::Unsupported { reason })
    }
}

/// One case of a batch: its problem, solver settings and initial state.
#[derive(Debug, Clone)]
pub struct BatchCase<'a> {
    /// What it integrates.
    pub problem: Problem<'a>,
    /// Solver settings. Every case of a batch must share the step grid and
    /// the record (see [`compatible`]).
    pub solver: &'a SolverSettings,
    /// Where the integration starts.
    pub initial: InitialState,
    /// A request to stop, checked after every mesh period of the batch
    /// (the batch's first case's is the one read): once it is true, every
    /// lane ends with [`SimulationError::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
}

impl<'a> BatchCase<'a> {
    /// A case of `problem` starting from static equilibrium.
    pub fn of(problem: Problem<'a>, solver: &'a SolverSettings) -> Self {
        BatchCase {
            problem,
            solver,
            initial: InitialState::StaticEquilibrium,
            stop: None,
        }
    }

    /// A case of the pair starting from static equilibrium.
    pub fn new(pair: &'a GearPair, solver: &'a SolverSettings) -> Self {
        BatchCase {
            problem: Problem::Pair(pair),
            solver,
            initial: InitialState::StaticEquilibrium,
            stop: None,
        }
    }

    /// A case of a system starting from static equilibrium.
    pub fn of_system(system: &'a System, solver: &'a SolverSettings) -> Self {
        BatchCase {
            problem: Problem::System(system),
            solver,
            initial: InitialState::StaticEquilibrium,
            stop: None,
        }
    }

    /// The case, stopped early when `stop` becomes true.
    pub fn with_stop(self, stop: Option<&'a AtomicBool>) -> Self {
        BatchCase { stop, ..self }
    }
}

/// Whether two cases can share a batch: the same steps per mesh period,
/// transient and record, excitations of the same period and terms, and
/// both the pair or both systems of one topology and map.
pub fn compatible(a: &BatchCase<'_>, b: &BatchCase<'_>) -> bool {
    let (s, t) = (a.solver, b.solver);
    let (p, q) = (&a.problem, &b.problem);
    s.method == t.method
        && s.steps_per_mesh_period == t.steps_per_mesh_period
        && s.transient_mesh_periods == t.transient_mesh_periods
        && s.recorded_mesh_periods == t.recorded_mesh_periods
        && p.period_mesh_periods() == q.period_mesh_periods()
        && p.slots() == q.slots()
        && p.shaft_teeth() == q.shaft_teeth()
        && p.shape() == q.shape()
}

pub use crate::excitation::MAX_SLOTS;

/// Error of a batch whose cases cannot be integrated together.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IncompatibleBatch {
    /// Index of the first case whose grid or record differs from case 0's.
    pub case: usize,
}

impl std::fmt::Display for IncompatibleBatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "case {} of the batch has other steps per mesh period, transient or recorded periods, or another excitation period, number of tooth pairs or tooth counts of per-tooth errors, than case 0",
            self.case
        )
    }
}

impl std::error::Error for IncompatibleBatch {}

/// Splits cases into batches of at most `lanes` compatible cases, keeping
/// case order inside each batch and ordering batches by their first case.
/// Returns indices into `cases`.
pub fn plan_batches(cases: &[BatchCase<'_>], lanes: usize) -> Vec<Vec<usize>> {
    let lanes = lanes.max(1);
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        match groups.iter_mut().find(|g| compatible(&cases[g[0]], c)) {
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

/// Checks that every case of a batch is [`compatible`] with the first.
pub(crate) fn check_compatible(cases: &[BatchCase<'_>]) -> Result<(), IncompatibleBatch> {
    match cases.iter().position(|c| !compatible(c, &cases[0])) {
        Some(case) => Err(IncompatibleBatch { case }),
        None => Ok(()),
    }
}

/// Runs compatible cases through the kernel `width` at a time (1, 2, 4 or
/// 8; a chunk of 3 runs padded in the 4-lane kernel, one of 5 to 7 in the
/// 8-lane one) with the recorder `R` of each width. Tooth-pair kernels
/// (per-tooth errors) come in widths 1, 4 and 8.
pub(crate) fn run_batch<F: lanes::RecorderFamily>(
    cases: &[BatchCase<'_>],
    width: usize,
) -> Result<Vec<Result<F::Output, SimulationError>>, IncompatibleBatch> {
    check_compatible(cases)?;
    let Some(first) = cases.first() else {
        return Ok(Vec::new());
    };
    // A case the kernel cannot integrate fails alone, before any step.
    let refused: Vec<Option<SimulationError>> =
        cases.iter().map(|c| c.problem.unsupported()).collect();
    if refused.iter().any(Option::is_some) {
        let kept: Vec<BatchCase> = cases
            .iter()
            .zip(&refused)
            .filter(|(_, r)| r.is_none())
            .map(|(c, _)| c.clone())
            .collect();
        let mut run = run_batch::<F>(&kept, width)?.into_iter();
        return Ok(refused
            .into_iter()
            .map(|r| match r {
                Some(e) => Err(e),
                None => run.next().expect("one result per kept case"),
            })
            .collect());
    }
    match first.solver.method {
        Method::Rk4 => Ok(rk4_batch::<F>(cases, width)),
    }
}

/// Compatible cases the kernel integrates, through RK4.
fn rk4_batch<F: lanes::RecorderFamily>(
    cases: &[BatchCase<'_>],
    width: usize,
) -> Vec<Result<F::Output, SimulationError>> {
    let first = &cases[0];
    let slots = first.problem.slots();
    let mut out = Vec::with_capacity(cases.len());
    if let Problem::System(system) = first.problem {
        let topology = Assembled::of(system);
        for chunk in cases.chunks(width.clamp(1, WIDE_LANES)) {
            if slots == 1 {
                out.extend(run_system_chunk::<F, 1>(chunk, &topology));
            } else {
                out.extend(run_system_chunk::<F, MAX_SLOTS>(chunk, &topology));
            }
        }
        return out;
    }
    for chunk in cases.chunks(width.clamp(1, WIDE_LANES)) {
        match slots {
            1 => out.extend(run_chunk::<F, 1>(chunk)),
            2 => out.extend(run_pairs_chunk::<F, 2>(chunk)),
            3 => out.extend(run_pairs_chunk::<F, 3>(chunk)),
            4 => out.extend(run_pairs_chunk::<F, 4>(chunk)),
            5 => out.extend(run_pairs_chunk::<F, 5>(chunk)),
            _ => out.extend(run_pairs_chunk::<F, MAX_SLOTS>(chunk)),
        }
    }
    out
}

/// A chunk of systems of `topology`: one lane alone, or the wide kernel
/// (its missing lanes padded), with the capacity of
/// [`MAX_SYSTEM_COORDINATES`] and `S` terms (1, or the most a mesh can
/// have). One capacity and the portable build of the kernel keep the code
/// generated for systems small; the pair keeps its own kernels.
fn run_system_chunk<F: lanes::RecorderFamily, const S: usize>(
    chunk: &[BatchCase<'_>],
    topology: &Assembled,
) -> Vec<Result<F::Output, SimulationError>> {
    const N: usize = MAX_SYSTEM_COORDINATES;
    if chunk.len() == 1 {
        lanes::run_lanes_portable::<1, S, N, _, F::At<1, N>>(chunk, topology)
    } else {
        lanes::run_lanes_portable::<WIDE_LANES, S, N, _, F::At<WIDE_LANES, N>>(chunk, topology)
    }
}

fn run_chunk<F: lanes::RecorderFamily, const S: usize>(
    chunk: &[BatchCase<'_>],
) -> Vec<Result<F::Output, SimulationError>> {
    let t = &PairTopology;
    match chunk.len() {
        1 => run_lanes::<1, S, P, _, F::At<1, P>>(chunk, t),
        2 => run_lanes::<2, S, P, _, F::At<2, P>>(chunk, t),
        3 | 4 => run_lanes::<LANES, S, P, _, F::At<LANES, P>>(chunk, t),
        _ => run_lanes::<WIDE_LANES, S, P, _, F::At<WIDE_LANES, P>>(chunk, t),
    }
}

fn run_pairs_chunk<F: lanes::RecorderFamily, const S: usize>(
    chunk: &[BatchCase<'_>],
) -> Vec<Result<F::Output, SimulationError>> {
    let t = &PairTopology;
    match chunk.len() {
        1 => run_lanes::<1, S, P, _, F::At<1, P>>(chunk, t),
        2..=4 => run_lanes::<LANES, S, P, _, F::At<LANES, P>>(chunk, t),
        _ => run_lanes::<WIDE_LANES, S, P, _, F::At<WIDE_LANES, P>>(chunk, t),
    }
}

/// Full simulations of a batch of compatible cases, [`lanes`] at a time,
/// each bit-identical to [`simulate_from`] of the same case.
pub fn simulate_batch(
    cases: &[BatchCase<'_>],
) -> Result<Vec<Result<Simulation, SimulationError>>, IncompatibleBatch> {
    simulate_batch_in(cases, lanes())
}

/// [`simulate_batch`] integrating `width` cases together (1, 2, 4 or 8):
/// every width gives the same bits; this chooses which kernel runs them.
pub fn simulate_batch_in(
    cases: &[BatchCase<'_>],
    width: usize,
) -> Result<Vec<Result<Simulation, SimulationError>>, IncompatibleBatch> {
    run_batch::<record::Full>(cases, width)
}

/// The names a divergence check gives the entries of a state, and which
/// coordinates the displacement limit holds (those in metres; a shaft's
/// twist, in radians, is only checked to be finite).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateNames {
    /// The names of the `2 n` entries ([`CoordinateMap::state_names`](crate::system::CoordinateMap::state_names)).
    pub names: Vec<String>,
    /// Per coordinate, whether it is a displacement.
    pub limited: Vec<bool>,
}

impl StateNames {
    /// The names of `map`'s state.
    pub fn of(map: &crate::system::CoordinateMap) -> Self {
        StateNames {
            names: map.state_names(),
            limited: map.coordinates.iter().map(|c| c.unit == "m").collect(),
        }
    }
}

/// Checks a state for divergence: every entry finite and every displacement
/// within `limit` (m). `entry(i)` is entry `i` of the `2 n` of the state;
/// `period` and `t` say when, for the message.
pub fn check_state(
    entry: impl Fn(usize) -> f64,
    names: &StateNames,
    period: usize,
    t: f64,
    limit: f64,
) -> Result<(), SimulationError> {
    let n = names.limited.len();
    if let Some(i) = (0..2 * n).find(|&i| !entry(i).is_finite()) {
        return Err(SimulationError::NonFinite {
            time: t,
            mesh_period: period,
            coordinate: names.names[i].clone(),
        });
    }
    if let Some(i) = (0..n).find(|&i| names.limited[i] && entry(i).abs() > limit) {
        return Err(SimulationError::DisplacementLimit {
            time: t,
            mesh_period: period,
            coordinate: names.names[i].clone(),
            value: entry(i),
            limit,
        });
    }
    Ok(())
}
