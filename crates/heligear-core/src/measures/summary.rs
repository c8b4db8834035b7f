//! The summary path: a case integrated with only its online measures kept.
//!
//! Memory per case is one period of the excitation of the folded record per
//! channel (10 kB at 256 steps per mesh period) and the Poincaré section;
//! no samples are kept, so memory does not grow with the number of steps.
//! The measures are those of the full [`Simulation`](crate::solve::Simulation)
//! of the same case bit for bit.

#![allow(clippy::needless_range_loop)]

use super::dynamics::{BearingMetrics, Dynamics, ResponseStats};
use super::orders::{Bases, RecordPlan};
use super::stats::RecordStats;
use super::{Amplitudes, MeshMetrics, Metrics, Regime};
use crate::error::SimulationError;
use crate::model::law::{MeshPoint, MeshStates, Topology};
use crate::model::wide::Wide;
use crate::model::Model;
use crate::params::GearPair;
use crate::solve::kernel::{Lane, LaneState};
use crate::solve::lanes::{Recorder, RecorderFamily};
use crate::solve::{
    lanes, one_lane, run_batch, BatchCase, IncompatibleBatch, InitialState, SolverSettings,
};
use crate::solve::{Contact, SupportLaw};
use crate::system::CoordinateMap;
use std::sync::Arc;

/// Amplitude measures of one finished case, without its time series.
///
/// Everything a summary row needs, bit-identical to the measures of the full
/// [`Simulation`](crate::solve::Simulation) of the same case.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The map of the system's coordinates: the names and units of the
    /// metrics.
    pub map: Arc<CoordinateMap>,
    /// Mesh frequency of the first mesh, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Mesh periods after which the excitation repeats.
    pub period_mesh_periods: usize,
    /// With per-tooth errors, `(z_p, z_g)` (the shaft orders are measured).
    pub shaft_teeth: Option<[usize; 2]>,
    /// Amplitude measures of the map's channels, in its order, m/s^2.
    pub amplitudes: Vec<Amplitudes>,
    /// Each mesh's contact shares ([`Contact`]).
    pub contact: Vec<Contact>,
    /// Each mesh's dynamic factors and DTE, in the units of the summary
    /// columns.
    pub dynamics: Vec<Dynamics>,
    /// Each support's dynamic bearing force measures, N.
    pub bearings: Vec<BearingMetrics>,
    /// State at the end of the run (for continuation).
    pub final_state: Vec<f64>,
    /// State once per period of the excitation over the record (a Poincaré section).
    pub poincare: Vec<Vec<f64>>,
}

impl Summary {
    /// Amplitude measures of channel `c` of the map, m/s^2.
    pub fn amplitudes(&self, c: usize) -> Amplitudes {
        self.amplitudes[c]
    }

    /// The metrics of the summary row: the same numbers as those of the full
    /// simulation of the case.
    pub fn metrics(&self) -> Metrics {
        let meshes = self
            .contact
            .iter()
            .zip(&self.dynamics)
            .map(|(c, &dynamics)| MeshMetrics {
                separation_fraction: c.separation_fraction,
                backside_fraction: c.backside_fraction,
                dynamics,
                min_pair_contact_fraction: self
                    .shaft_teeth
                    .map(|_| super::min_pair_contact(&c.pair_contact_fractions)),
            })
            .collect();
        Metrics::new(
            self.map.clone(),
            &self.amplitudes,
            meshes,
            self.bearings.clone(),
        )
    }

    /// Periodicity and contact regime of the record (its first mesh's
    /// contact).
    pub fn regime(&self) -> Regime {
        let c = &self.contact[0];
        Regime::new(&self.poincare, c.separation_fraction, c.backside_fraction)
    }
}

/// Simulates one case from static equilibrium and keeps only its summary.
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

/// Summaries of a batch of compatible cases (amplitudes and contact shares,
/// no time series), [`lanes`] at a time, each bit-identical to
/// [`simulate_summary_from`] and to the measures of the full simulation.
pub fn summarize_batch(
    cases: &[BatchCase<'_>],
) -> Result<Vec<Result<Summary, SimulationError>>, IncompatibleBatch> {
    summarize_batch_in(cases, lanes())
}

/// [`summarize_batch`] integrating `width` cases together (1, 2, 4 or 8):
/// every width gives the same bits.
pub fn summarize_batch_in(
    cases: &[BatchCase<'_>],
    width: usize,
) -> Result<Vec<Result<Summary, SimulationError>>, IncompatibleBatch> {
    run_batch::<Summaries>(cases, width)
}

/// The summary recorders, of every width.
struct Summaries;

impl RecorderFamily for Summaries {
    type Output = Summary;
    type At<const L: usize, const N: usize> = SummaryRecorder<L>;
}

/// Keeps the online measures of the acceleration channels ([`RecordStats`]:
/// sums, extremes and one period of the fold per channel and lane) and of
/// the response signals ([`ResponseStats`]: each mesh's transmission error
/// and contact force, each support's force), the contact counts and the
/// Poincaré section; no sample is kept.
///
/// The measures are those of [`Simulation::amplitudes`](crate::solve::Simulation::amplitudes)
/// bit for bit: that replays the stored record through the same
/// [`RecordStats`], and every `(channel, lane)` entry sees the same
/// operations in the same order.
pub(crate) struct SummaryRecorder<const L: usize> {
    map: Arc<CoordinateMap>,
    stats: RecordStats<L>,
    plan: RecordPlan,
    bases: Option<Bases>,
    recorded_mesh_periods: usize,
    steps_per_mesh_period: usize,
    period_mesh_periods: usize,
    poincare: [Vec<Vec<f64>>; L],
    /// The amplitudes of every lane, once computed.
    amplitudes: Option<Vec<Vec<Amplitudes>>>,
    responses: ResponseStats<L>,
    /// The response amplitudes of every lane, once computed.
    response_amplitudes: Option<Vec<Vec<Amplitudes>>>,
    /// Per support: each mesh's share of its force (`+-cos(beta_b)`,
    /// `+-sin(beta_b)`) and the mass, per lane: [`SupportLaw::force`] as
    /// `sum F_n share - m a`, the same bits (a negation is exact).
    support_shares: Vec<Vec<(usize, Lane<L>)>>,
    support_coordinate: Vec<usize>,
    support_mass: Vec<Lane<L>>,
}

impl<const L: usize, const N: usize> Recorder<L, N> for SummaryRecorder<L> {
    type Output = Summary;
    /// The transmission error needs `x` at the step's start.
    const READS_STATE: bool = true;

    fn new(
        models: &[Model; L],
        solver: &SolverSettings,
        _used: usize,
    ) -> Result<Self, SimulationError> {
        let spp = solver.steps_per_mesh_period;
        let period = models[0].period_mesh_periods();
        let map = models[0].map_arc();
        let plan = RecordPlan {
            spp,
            recorded: solver.recorded_mesh_periods,
            period,
            teeth: models[0].system().shaft_teeth(0),
        };
        let laws: [Vec<SupportLaw>; L] = std::array::from_fn(|l| SupportLaw::of(&models[l]));
        let supports = map.supports.len();
        // With per-tooth errors the folds span a pinion and a gear
        // revolution: allocated fallibly, as the record is.
        let channels = map.channels.len();
        let failed = || SimulationError::TablesOutOfMemory {
            what: "folds of the record",
            bytes: L as f64 * plan.fold_bytes(channels) + plan.bases_bytes(),
        };
        let stats = plan.try_stats(channels).map_err(|_| failed())?;
        let bases = plan
            .try_bases(spp * solver.recorded_mesh_periods)
            .map_err(|_| failed())?;
        Ok(SummaryRecorder {
            stats,
            plan,
            bases,
            recorded_mesh_periods: solver.recorded_mesh_periods,
            steps_per_mesh_period: spp,
            period_mesh_periods: period,
            poincare: std::array::from_fn(|_| {
                Vec::with_capacity(solver.recorded_mesh_periods / period.max(1))
            }),
            amplitudes: None,
            responses: ResponseStats::new(&plan, map.meshes.len(), supports),
            response_amplitudes: None,
            support_shares: (0..supports)
                .map(|i| {
                    (0..laws[0][i].shares.len())
                        .map(|k| {
                            (
                                laws[0][i].shares[k].0,
                                std::array::from_fn(|l| laws[l][i].shares[k].1),
                            )
                        })
                        .collect()
                })
                .collect(),
            support_coordinate: laws[0].iter().map(|s| s.coordinate).collect(),
            support_mass: (0..supports)
                .map(|i| std::array::from_fn(|l| laws[l][i].mass))
                .collect(),
            map,
        })
    }

    fn cycle_start(&mut self, y: &LaneState<L, N>) {
        let n = self.map.len();
        for (l, p) in self.poincare.iter_mut().enumerate() {
            let q = (0..n).map(|i| y[0][i][l]);
            let v = (0..n).map(|i| y[1][i][l]);
            p.push(q.chain(v).collect());
        }
    }

    #[inline(always)]
    fn sample<T: Topology, const S: usize>(
        &mut self,
        topology: &T,
        _models: &[Model; L],
        _step: u64,
        y: &LaneState<L, N>,
        acceleration: &[Lane<L>; N],
        meshes: &MeshStates<L, N>,
        points: &[MeshPoint<L, S>],
        error_acceleration: &[Lane<L>],
    ) {
        let w = |v: &Lane<L>| Wide::<L>::new(*v);
        let ports = topology.meshes();
        let nt = topology.translations();
        let m = ports.len();
        // The channels: every translation (in the physical form), then
        // each mesh's (x - e)''.
        let translations = if self.map.form == crate::vocab::Form::Physical {
            nt
        } else {
            0
        };
        let mut channels = [[0.0; L]; N];
        channels[..translations].copy_from_slice(&acceleration[..translations]);
        for (e, p) in ports.iter().enumerate() {
            channels[translations + e] = (w(&acceleration[p.x]) - w(&error_acceleration[e])).0;
        }
        self.stats.push(&channels[..translations + m]);
        // The responses: each mesh's transmission error and contact
        // force, then each support's force (at most 2 N of them: a mesh
        // has a coordinate and its gears two translations each).
        let supports = self.support_mass.len();
        let mut responses = [[[0.0; L]; N]; 2];
        let signals = responses.as_flattened_mut();
        for (e, p) in ports.iter().enumerate() {
            signals[2 * e] = (w(&y[0][p.x]) - w(&points[e].error)).0;
            signals[2 * e + 1] = meshes.contact_force[e];
        }
        for i in 0..supports {
            let mut f = Wide::<L>::splat(-0.0);
            for (e, share) in &self.support_shares[i] {
                f += w(&meshes.force[*e]) * w(share);
            }
            let a = w(&acceleration[self.support_coordinate[i]]);
            signals[2 * m + i] = (f - w(&self.support_mass[i]) * a).0;
        }
        self.responses.push(&signals[..2 * m + supports]);
    }

    fn finish(
        &mut self,
        l: usize,
        models: &[Model; L],
        final_state: Vec<f64>,
        contact: Vec<Contact>,
    ) -> Summary {
        // The bases hold for a record of all its samples.
        let whole = self.stats.len() == self.steps_per_mesh_period * self.recorded_mesh_periods;
        let bases = if whole { self.bases.as_ref() } else { None };
        // Every lane's amplitudes at the first lane's finish, in one pass
        // over the folds.
        let (plan, stats) = (&self.plan, &self.stats);
        let amplitudes = self
            .amplitudes
            .get_or_insert_with(|| plan.amplitudes(stats, bases))[l]
            .clone();
        let responses = &self.responses;
        let response_amplitudes = self
            .response_amplitudes
            .get_or_insert_with(|| responses.amplitudes());
        let model = &models[l];
        let statics: Vec<(f64, f64)> = (0..self.map.meshes.len())
            .map(|m| {
                (
                    model.static_normal_force(m),
                    model.flank_contact_transmission_error(m),
                )
            })
            .collect();
        let (dynamics, bearings) =
            responses.metrics(response_amplitudes, self.map.form, l, &statics);
        Summary {
            map: self.map.clone(),
            mesh_frequency_hz: model.system().mesh_frequency_hz(0),
            steps_per_mesh_period: self.steps_per_mesh_period,
            recorded_mesh_periods: self.recorded_mesh_periods,
            period_mesh_periods: self.period_mesh_periods,
            shaft_teeth: self.plan.teeth,
            amplitudes,
            contact,
            dynamics,
            bearings,
            final_state,
            poincare: std::mem::take(&mut self.poincare[l]),
        }
    }
}
