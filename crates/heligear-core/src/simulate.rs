//! One simulation: static equilibrium, transient, record, outputs.

use crate::batch::{run_lanes, BatchCase, FullRecorder, Recorder, SummaryRecorder};
use crate::error::SimulationError;
use crate::model::State;
use crate::params::GearPair;
use crate::spectrum::{amplitude_spectrum_bins, Spectrum};
use crate::stats::RecordStats;
use serde::Serialize;
use std::f64::consts::PI;

/// Standard gravity, m/s^2, for amplitudes in g.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The five acceleration channels of MODEL.md section 6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Pinion transverse acceleration `y_p''`.
    PinionY,
    /// Gear transverse acceleration `y_g''`.
    GearY,
    /// Pinion axial acceleration `z_p''`.
    PinionZ,
    /// Gear axial acceleration `z_g''`.
    GearZ,
    /// Dynamic transmission-error acceleration `(x - e)''` along the line of action.
    Torsional,
}

impl Channel {
    /// All channels, in output order.
    pub const ALL: [Channel; 5] = [
        Channel::PinionY,
        Channel::GearY,
        Channel::PinionZ,
        Channel::GearZ,
        Channel::Torsional,
    ];

    /// Column name: `pinion_y`, `gear_y`, `pinion_z`, `gear_z`, `torsional`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::PinionY => "pinion_y",
            Channel::GearY => "gear_y",
            Channel::PinionZ => "pinion_z",
            Channel::GearZ => "gear_z",
            Channel::Torsional => "torsional",
        }
    }

    /// Parses a column name.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    fn index(self) -> usize {
        self as usize
    }
}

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

/// Amplitude measures of one channel over the record, m/s^2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Amplitudes {
    /// Mean value.
    pub mean: f64,
    /// RMS of the fluctuating part.
    pub rms: f64,
    /// `max |a - mean|`.
    pub peak: f64,
    /// Single-sided spectral amplitude at mesh orders 1, 2, 3.
    pub mesh_orders: [f64; 3],
}

/// A finished simulation: the recorded steady state and its measures.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Sample times of the record, s (from the start of integration).
    pub time: Vec<f64>,
    /// Accelerations of the five channels, m/s^2, in [`Channel::ALL`] order.
    pub acceleration: [Vec<f64>; 5],
    /// Dynamic normal mesh force `F_n`, N.
    pub mesh_force: Vec<f64>,
    /// Normal mesh deflection `delta_n`, m.
    pub mesh_deflection: Vec<f64>,
    /// Dynamic transmission error `x - e` along the transverse line of action, m.
    pub transmission_error: Vec<f64>,
    /// Pinion angular acceleration, rad/s^2.
    pub pinion_angular_acceleration: Vec<f64>,
    /// Gear angular acceleration, rad/s^2.
    pub gear_angular_acceleration: Vec<f64>,
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// State once per mesh period over the record (a Poincaré section),
    /// taken at the start of each recorded period.
    pub poincare: Vec<[f64; 10]>,
    /// State at the end of the run (for continuation).
    pub final_state: [f64; 10],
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

/// Amplitude measures of one finished case, without its time series.
///
/// Everything [`crate::sweep::summary_metrics`] needs, bit-identical to the
/// measures of the full [`Simulation`] of the same case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Amplitude measures of the five channels, in [`Channel::ALL`] order, m/s^2.
    pub amplitudes: [Amplitudes; 5],
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// State at the end of the run (for continuation).
    pub final_state: [f64; 10],
    /// State once per mesh period over the record (a Poincaré section).
    pub poincare: Vec<[f64; 10]>,
}

impl Summary {
    /// Amplitude measures of a channel, m/s^2.
    pub fn amplitudes(&self, channel: Channel) -> Amplitudes {
        self.amplitudes[channel.index()]
    }
}

/// Simulates one case from static equilibrium and keeps only its summary.
///
/// Memory: online measures of the recorded window (one mesh period of the
/// folded record per channel) and the Poincaré section, one state per
/// recorded period; no samples are kept, so memory does not grow with the
/// number of steps.
pub fn simulate_summary(
    pair: &GearPair,
    solver: &SolverSettings,
) -> Result<Summary, SimulationError> {
    simulate_summary_from(pair, solver, InitialState::StaticEquilibrium)
}

/// [`simulate_summary`] from a chosen initial state.
pub fn simulate_summary_from(
    pair: &GearPair,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<Summary, SimulationError> {
    one_lane::<SummaryRecorder<1>>(pair, solver, initial)
}

fn one_lane<R: Recorder<1>>(
    pair: &GearPair,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<R::Output, SimulationError> {
    let case = BatchCase {
        pair,
        solver,
        initial,
    };
    run_lanes::<1, R>(std::slice::from_ref(&case))
        .pop()
        .expect("one lane gives one result")
}

/// Amplitude measures of a record of `recorded` mesh periods of `spp`
/// samples each: the record replayed through the online measures of
/// [`crate::stats`] that the summary path runs during the integration, so
/// both give the same bits. Mesh orders from [`MeshOrderBasis`] when the
/// record holds exactly `recorded` whole periods.
pub(crate) fn amplitudes_of(a: &[f64], spp: usize, recorded: usize) -> Amplitudes {
    let mut stats = RecordStats::<1, 1>::new(spp);
    for &v in a {
        stats.push(&[[v]]);
    }
    stats.amplitudes(0, 0, whole_periods_basis(a.len(), spp, recorded).as_ref())
}

fn whole_periods_basis(n: usize, spp: usize, recorded: usize) -> Option<MeshOrderBasis> {
    (spp >= 1 && spp * recorded == n).then(|| MeshOrderBasis::new(spp, recorded))
}

/// Single-sided spectral amplitudes at mesh orders 1, 2, 3 of a record of
/// `recorded` whole mesh periods of `spp` samples.
///
/// Mesh order `k` is DFT bin `k * recorded` of the `n = spp * recorded`
/// samples, and its kernel `exp(-2 pi i k m / spp)` repeats every period, so
/// `X = sum_j fold[j] exp(-2 pi i k j / spp)` with the record folded over its
/// periods (`fold[j] = sum_p a[p spp + j]`, kept by [`crate::stats`]): `n + 3 spp` multiply-adds instead of five
/// full FFTs. Mathematically the same bins as
/// [`amplitude_spectrum`](crate::spectrum::amplitude_spectrum); in floating point they differ from rustfft's by
/// rounding only (the fold adds `recorded` terms and the sum `spp`, so the
/// error is below `(recorded + spp) * 2^-52` times the mean `|a|`; on the
/// baseline the largest difference seen is documented in `bench/README.md`).
#[derive(Debug, Clone)]
pub(crate) struct MeshOrderBasis {
    /// `cos(2 pi k j / spp)` and `sin(...)` for `k = 1, 2, 3`, `j < spp`,
    /// from the reduced index `k j mod spp` so that every angle is below `2 pi`.
    cos: [Vec<f64>; 3],
    sin: [Vec<f64>; 3],
    /// Whether bin `k * recorded` exists (at most Nyquist) and its scale.
    scale: [f64; 3],
}

impl MeshOrderBasis {
    /// The basis of a record of `recorded` periods of `spp` samples.
    pub(crate) fn new(spp: usize, recorded: usize) -> Self {
        let n = spp * recorded;
        let table = |f: fn(f64) -> f64, k: usize| -> Vec<f64> {
            (0..spp)
                .map(|j| f(2.0 * PI * ((k * j) % spp) as f64 / spp as f64))
                .collect()
        };
        MeshOrderBasis {
            cos: std::array::from_fn(|i| table(f64::cos, i + 1)),
            sin: std::array::from_fn(|i| table(f64::sin, i + 1)),
            scale: std::array::from_fn(|i| {
                let bin = (i + 1) * recorded;
                if n == 0 || bin > n / 2 {
                    0.0
                } else if n.is_multiple_of(2) && bin == n / 2 {
                    1.0 / n as f64
                } else {
                    2.0 / n as f64
                }
            }),
        }
    }

    /// Amplitudes at mesh orders 1, 2, 3 of a folded record.
    pub(crate) fn amplitudes(&self, fold: &[f64]) -> [f64; 3] {
        std::array::from_fn(|i| {
            if self.scale[i] == 0.0 {
                return 0.0;
            }
            let (mut re, mut im) = (-0.0, -0.0);
            for ((f, c), s) in fold.iter().zip(&self.cos[i]).zip(&self.sin[i]) {
                re += f * c;
                im += f * s;
            }
            re.hypot(im) * self.scale[i]
        })
    }
}

pub(crate) fn check_state(
    y: &State,
    period: usize,
    t: f64,
    limit: f64,
) -> Result<(), SimulationError> {
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(SimulationError::NonFinite {
            time: t,
            mesh_period: period,
            coordinate: STATE_NAMES[i],
        });
    }
    if let Some(i) = y.iter().take(5).position(|v| v.abs() > limit) {
        return Err(SimulationError::DisplacementLimit {
            time: t,
            mesh_period: period,
            coordinate: STATE_NAMES[i],
            value: y[i],
            limit,
        });
    }
    Ok(())
}

/// Names of the state entries, for messages.
pub const STATE_NAMES: [&str; 10] = [
    "y_p", "y_g", "z_p", "z_g", "x", "y_p'", "y_g'", "z_p'", "z_g'", "x'",
];

impl Simulation {
    /// Acceleration record of a channel, m/s^2.
    pub fn channel(&self, channel: Channel) -> &[f64] {
        &self.acceleration[channel.index()]
    }

    /// Amplitude measures of a channel, m/s^2.
    pub fn amplitudes(&self, channel: Channel) -> Amplitudes {
        let a = self.channel(channel);
        amplitudes_of(a, self.steps_per_mesh_period, self.recorded_mesh_periods)
    }

    /// [`amplitudes`](Self::amplitudes) of the five channels in
    /// [`Channel::ALL`] order, in one pass over the record (the same bits).
    pub fn all_amplitudes(&self) -> [Amplitudes; 5] {
        let n = self.acceleration.iter().map(Vec::len).min().unwrap_or(0);
        if self.acceleration.iter().any(|a| a.len() != n) {
            return Channel::ALL.map(|c| self.amplitudes(c));
        }
        let mut stats = RecordStats::<5, 1>::new(self.steps_per_mesh_period);
        for i in 0..n {
            stats.push(&std::array::from_fn(|c| [self.acceleration[c][i]]));
        }
        let basis = whole_periods_basis(n, self.steps_per_mesh_period, self.recorded_mesh_periods);
        std::array::from_fn(|c| stats.amplitudes(c, 0, basis.as_ref()))
    }

    /// Single-sided amplitude spectrum of a channel from 0 Hz to Nyquist,
    /// in m/s^2. Mesh order `k` lies exactly on bin `k * recorded_mesh_periods`.
    pub fn spectrum(&self, channel: Channel) -> Spectrum {
        self.spectrum_to_order(channel, f64::INFINITY)
    }

    /// [`spectrum`](Self::spectrum) from 0 Hz up to mesh order `max_order`
    /// (or Nyquist, whichever is lower), the same bits for the bins it has.
    /// A negative or NaN order gives the 0 Hz bin alone.
    pub fn spectrum_to_order(&self, channel: Channel, max_order: f64) -> Spectrum {
        // `as usize` saturates (infinity to usize::MAX, NaN to 0).
        let bins = ((max_order.max(0.0) * self.recorded_mesh_periods as f64).floor() as usize)
            .saturating_add(1);
        let amp = amplitude_spectrum_bins(self.channel(channel), bins);
        let df = self.mesh_frequency_hz / self.recorded_mesh_periods as f64;
        Spectrum {
            frequency_hz: (0..amp.len()).map(|k| k as f64 * df).collect(),
            amplitude: amp,
        }
    }
}
