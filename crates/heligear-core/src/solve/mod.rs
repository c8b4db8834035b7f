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
pub(crate) mod record;

use crate::error::SimulationError;
use crate::model::law::PairTopology;
use crate::params::GearPair;
use lanes::run_lanes;
use record::FullRecorder;
use serde::Serialize;
use std::sync::atomic::AtomicBool;

pub use contact::Contact;
pub use kernel::{instruction_set, lanes, Kernel, LaneState, LANES, WIDE_LANES};

/// Fixed-step RK4 settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SolverSettings {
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
            steps_per_mesh_period: 256,
            transient_mesh_periods: 200,
            recorded_mesh_periods: 128,
            divergence_limit_nm: 10_000_000,
        }
    }
}

/// Where to start the integration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum InitialState {
    /// Static equilibrium with mean stiffness, teeth in contact.
    #[default]
    StaticEquilibrium,
    /// A given state (for example a neighbour's final state).
    Given([f64; 10]),
}

/// A finished simulation: the recorded steady state.
///
/// Its measures (amplitudes, spectra) are in the `measures` layer.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// The form of the pair ([`GearPair::form`](crate::GearPair::form)):
    /// the units its record is read in (in the dimensionless form seconds
    /// are `tau`, metres `b'`) and the columns of its tables.
    pub form: crate::vocab::Form,
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Mesh periods after which the excitation repeats (the Poincaré
    /// section is taken once per such period).
    pub period_mesh_periods: usize,
    /// With per-tooth errors, the tooth counts `(z_p, z_g)`: the record's
    /// measures include the shaft orders and sidebands. `None` otherwise.
    pub shaft_teeth: Option<[usize; 2]>,
    /// Sample times of the record, s (from the start of integration).
    pub time: Vec<f64>,
    /// Accelerations of the five channels, m/s^2, in
    /// [`Channel::ALL`](crate::Channel::ALL) order.
    pub acceleration: [Vec<f64>; 5],
    /// Dynamic normal mesh force `F_n`, N (in the paper's model the mesh
    /// damping acts, and pulls, while the teeth are apart).
    pub mesh_force: Vec<f64>,
    /// Contact force: `F_n` while the teeth are in contact, exactly zero
    /// while they are apart, N.
    pub contact_force: Vec<f64>,
    /// Normal mesh deflection `delta_n`, m.
    pub mesh_deflection: Vec<f64>,
    /// Dynamic transmission error `x - e` along the transverse line of action, m.
    pub transmission_error: Vec<f64>,
    /// Pinion angular acceleration, rad/s^2.
    pub pinion_angular_acceleration: Vec<f64>,
    /// Gear angular acceleration, rad/s^2.
    pub gear_angular_acceleration: Vec<f64>,
    /// The state at each sample (the step's start), in state order
    /// `[y_p, y_g, z_p, z_g, x, their velocities]`, m and m/s.
    pub state: [Vec<f64>; 10],
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// With per-tooth errors, each tooth pair's share of its time in the
    /// zone that it carries load ([`Contact`]); empty otherwise.
    pub pair_contact_fractions: Vec<f64>,
    /// State once per period of the excitation over the record (a Poincaré
    /// section), taken at the start of each recorded period.
    pub poincare: Vec<[f64; 10]>,
    /// State at the end of the run (for continuation).
    pub final_state: [f64; 10],
    /// What turns the record into support forces
    /// ([`Simulation::bearing_force`]).
    pub supports: SupportLaw,
    /// The static normal mesh force `T_p / (r_bp cos(beta_b))`, N: what the
    /// dynamic factors divide the contact force by.
    pub static_normal_force: f64,
    /// The transmission error with the flanks touching and no load, m
    /// ([`GearPair::flank_contact_transmission_error`](crate::GearPair::flank_contact_transmission_error)):
    /// what the static transmission error under load is measured from.
    pub flank_contact_transmission_error: f64,
}

/// The four supports' force law as a record needs it: `cos(beta_b)`,
/// `sin(beta_b)` and the mass on each support coordinate `[y_p, y_g, z_p,
/// z_g]` (zero where the support is rigid).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SupportLaw {
    /// `cos(beta_b)`.
    pub cos_b: f64,
    /// `sin(beta_b)`.
    pub sin_b: f64,
    /// Mass on each support coordinate, kg (0 for a rigid support).
    pub mass: [f64; 4],
}

impl SupportLaw {
    /// The law of a pair model's coefficients.
    pub fn of(c: &crate::model::law::Coefficients) -> Self {
        SupportLaw {
            cos_b: c.meshes[0].cos_b,
            sin_b: c.meshes[0].sin_b,
            mass: std::array::from_fn(|i| {
                let inv = c.inverse_mass[i];
                if inv == 0.0 {
                    0.0
                } else {
                    1.0 / inv
                }
            }),
        }
    }

    /// The force support `i` (`0..4`: pinion y, gear y, pinion z, gear z)
    /// exerts on its body, reversed: `k q + c q'`, N, from the mesh force
    /// `f_n` and the body's acceleration `a` along it. The body's equation
    /// `m q'' = F_i - (k q + c q')`, with `F_i` the mesh force's component
    /// (`F_n cos(beta_b)` on y, `F_n sin(beta_b)` on z, opposite on the two
    /// bodies), gives it as `F_i - m q''`; a rigid support carries `F_i`.
    #[inline(always)]
    pub fn force(&self, i: usize, f_n: f64, a: f64) -> f64 {
        f_n * self.share(i) - self.mass[i] * a
    }

    /// The share of the normal mesh force `F_n` that support `i` takes:
    /// `cos(beta_b)`, `-cos(beta_b)`, `-sin(beta_b)`, `sin(beta_b)` (the
    /// product rounds as the negated product does, so the summary path
    /// can hold the shares per lane and give the same bits).
    #[inline(always)]
    pub fn share(&self, i: usize) -> f64 {
        [self.cos_b, -self.cos_b, -self.sin_b, self.sin_b][i]
    }
}

impl Simulation {
    /// Series of doubles a record keeps per sample: time, five
    /// accelerations, mesh force, contact force, deflection, transmission
    /// error, two angular accelerations, the ten entries of the state.
    pub const SERIES: usize = 22;

    /// Bytes of the record of one run with these solver settings, whose
    /// excitation repeats every `cycle` mesh periods: its series and its
    /// Poincaré section (buffers are reserved exactly, so this is what is
    /// allocated).
    pub fn record_bytes(solver: &SolverSettings, cycle: usize) -> f64 {
        Self::record_bytes_for(
            solver.steps_per_mesh_period,
            solver.recorded_mesh_periods,
            cycle,
        )
    }

    /// [`record_bytes`](Self::record_bytes) of a record of
    /// `recorded_mesh_periods` at `steps_per_mesh_period`.
    pub fn record_bytes_for(
        steps_per_mesh_period: usize,
        recorded_mesh_periods: usize,
        cycle: usize,
    ) -> f64 {
        let n = (steps_per_mesh_period * recorded_mesh_periods) as f64;
        let sections = (recorded_mesh_periods / cycle.max(1)) as f64;
        n * (Self::SERIES * 8) as f64 + sections * 80.0
    }

    /// A simulation with no record.
    pub(crate) fn empty() -> Simulation {
        Simulation {
            form: crate::vocab::Form::Physical,
            mesh_frequency_hz: 0.0,
            steps_per_mesh_period: 0,
            recorded_mesh_periods: 0,
            period_mesh_periods: 1,
            shaft_teeth: None,
            time: Vec::new(),
            acceleration: Default::default(),
            mesh_force: Vec::new(),
            contact_force: Vec::new(),
            mesh_deflection: Vec::new(),
            transmission_error: Vec::new(),
            pinion_angular_acceleration: Vec::new(),
            gear_angular_acceleration: Vec::new(),
            state: Default::default(),
            separation_fraction: 0.0,
            backside_fraction: 0.0,
            pair_contact_fractions: Vec::new(),
            poincare: Vec::new(),
            final_state: [0.0; 10],
            supports: SupportLaw::default(),
            static_normal_force: 0.0,
            flank_contact_transmission_error: 0.0,
        }
    }

    /// Acceleration record of a channel, m/s^2.
    pub fn channel(&self, channel: crate::Channel) -> &[f64] {
        &self.acceleration[channel.index()]
    }

    /// The dynamic force of support `i` (`0..4`: pinion y, gear y, pinion z,
    /// gear z) at each sample of `range`, N: `k q + c q'`, what the support
    /// passes to the housing ([`SupportLaw::force`]).
    pub fn bearing_force(&self, i: usize, range: std::ops::Range<usize>) -> Vec<f64> {
        range
            .map(|k| {
                self.supports
                    .force(i, self.mesh_force[k], self.acceleration[i][k])
            })
            .collect()
    }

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
        pair,
        solver,
        initial,
        stop: None,
    };
    let one = std::slice::from_ref(&case);
    let t = &PairTopology;
    match pair.excitation.slots() {
        1 => run_lanes::<1, 1, 5, _, R>(one, t),
        2 => run_lanes::<1, 2, 5, _, R>(one, t),
        3 => run_lanes::<1, 3, 5, _, R>(one, t),
        4 => run_lanes::<1, 4, 5, _, R>(one, t),
        5 => run_lanes::<1, 5, 5, _, R>(one, t),
        _ => run_lanes::<1, MAX_SLOTS, 5, _, R>(one, t),
    }
    .pop()
    .expect("one lane gives one result")
}

/// One case of a batch: parameters, solver settings and initial state.
#[derive(Debug, Clone, Copy)]
pub struct BatchCase<'a> {
    /// Resolved parameters.
    pub pair: &'a GearPair,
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
    /// A case starting from static equilibrium.
    pub fn new(pair: &'a GearPair, solver: &'a SolverSettings) -> Self {
        BatchCase {
            pair,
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
/// transient and record, and excitations of the same period.
pub fn compatible(a: &BatchCase<'_>, b: &BatchCase<'_>) -> bool {
    let (s, t) = (a.solver, b.solver);
    s.steps_per_mesh_period == t.steps_per_mesh_period
        && s.transient_mesh_periods == t.transient_mesh_periods
        && s.recorded_mesh_periods == t.recorded_mesh_periods
        && a.pair.excitation.period_mesh_periods() == b.pair.excitation.period_mesh_periods()
        && a.pair.excitation.slots() == b.pair.excitation.slots()
        && a.pair.shaft_teeth() == b.pair.shaft_teeth()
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
    let slots = first.pair.excitation.slots();
    let mut out = Vec::with_capacity(cases.len());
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
    Ok(out)
}

fn run_chunk<F: lanes::RecorderFamily, const S: usize>(
    chunk: &[BatchCase<'_>],
) -> Vec<Result<F::Output, SimulationError>> {
    let t = &PairTopology;
    match chunk.len() {
        1 => run_lanes::<1, S, 5, _, F::At<1, 5>>(chunk, t),
        2 => run_lanes::<2, S, 5, _, F::At<2, 5>>(chunk, t),
        3 | 4 => run_lanes::<LANES, S, 5, _, F::At<LANES, 5>>(chunk, t),
        _ => run_lanes::<WIDE_LANES, S, 5, _, F::At<WIDE_LANES, 5>>(chunk, t),
    }
}

fn run_pairs_chunk<F: lanes::RecorderFamily, const S: usize>(
    chunk: &[BatchCase<'_>],
) -> Vec<Result<F::Output, SimulationError>> {
    let t = &PairTopology;
    match chunk.len() {
        1 => run_lanes::<1, S, 5, _, F::At<1, 5>>(chunk, t),
        2..=4 => run_lanes::<LANES, S, 5, _, F::At<LANES, 5>>(chunk, t),
        _ => run_lanes::<WIDE_LANES, S, 5, _, F::At<WIDE_LANES, 5>>(chunk, t),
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
