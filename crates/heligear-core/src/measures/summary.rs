//! The summary path: a case integrated with only its online measures kept.
//!
//! Memory per case is one period of the excitation of the folded record per
//! channel (10 kB at 256 steps per mesh period) and the Poincaré section;
//! no samples are kept, so memory does not grow with the number of steps.
//! The measures are those of the full [`Simulation`](crate::solve::Simulation)
//! of the same case bit for bit.

#![allow(clippy::needless_range_loop)]

use super::dynamics::{Dynamics, ResponseStats};
use super::orders::{Bases, RecordPlan};
use super::stats::RecordStats;
use super::{Amplitudes, Metrics, Regime};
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
use crate::vocab::{Channel, Form};
use serde::Serialize;

/// Amplitude measures of one finished case, without its time series.
///
/// Everything a summary row needs, bit-identical to the measures of the full
/// [`Simulation`](crate::solve::Simulation) of the same case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The form of the pair ([`GearPair::form`]): the units of the metrics.
    pub form: crate::vocab::Form,
    /// Mesh frequency, Hz.
    pub mesh_frequency_hz: f64,
    /// Steps per mesh period of the record.
    pub steps_per_mesh_period: usize,
    /// Recorded mesh periods.
    pub recorded_mesh_periods: usize,
    /// Mesh periods after which the excitation repeats.
    pub period_mesh_periods: usize,
    /// With per-tooth errors, `(z_p, z_g)` (the shaft orders are measured).
    pub shaft_teeth: Option<[usize; 2]>,
    /// Amplitude measures of the five channels, in [`Channel::ALL`] order, m/s^2.
    pub amplitudes: [Amplitudes; 5],
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// Dynamic factors, DTE and bearing forces, in the units of the
    /// summary columns.
    pub dynamics: Dynamics,
    /// With per-tooth errors, each tooth pair's share of its time in the
    /// zone that it carries load ([`Contact`]); empty otherwise.
    pub pair_contact_fractions: Vec<f64>,
    /// State at the end of the run (for continuation).
    pub final_state: [f64; 10],
    /// State once per period of the excitation over the record (a Poincaré section).
    pub poincare: Vec<[f64; 10]>,
}

impl Summary {
    /// Amplitude measures of a channel, m/s^2.
    pub fn amplitudes(&self, channel: Channel) -> Amplitudes {
        self.amplitudes[channel.index()]
    }

    /// The metrics of the summary row: the same numbers as those of the full
    /// simulation of the case.
    pub fn metrics(&self) -> Metrics {
        Metrics::new(
            self.form,
            &self.amplitudes,
            self.separation_fraction,
            self.backside_fraction,
            self.dynamics,
            self.shaft_teeth
                .map(|_| super::min_pair_contact(&self.pair_contact_fractions)),
        )
    }

    /// Periodicity and contact regime of the record.
    pub fn regime(&self) -> Regime {
        Regime::new(
            &self.poincare,
            self.separation_fraction,
            self.backside_fraction,
        )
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

/// Keeps the online measures of the five acceleration channels
/// ([`RecordStats`]: sums, extremes and one period of the fold per channel
/// and lane) and of the response signals ([`ResponseStats`]: transmission
/// error, contact force, support forces), the contact counts and the
/// Poincaré section; no sample is kept.
///
/// The measures are those of [`Simulation::amplitudes`](crate::solve::Simulation::amplitudes)
/// bit for bit: that replays the stored record through the same
/// [`RecordStats`], and every `(channel, lane)` entry sees the same
/// operations in the same order.
pub(crate) struct SummaryRecorder<const L: usize> {
    stats: RecordStats<5, L>,
    plan: RecordPlan,
    bases: Option<Bases>,
    recorded_mesh_periods: usize,
    steps_per_mesh_period: usize,
    period_mesh_periods: usize,
    poincare: [Vec<[f64; 10]>; L],
    /// The amplitudes of every lane, once computed.
    amplitudes: Option<Vec<[Amplitudes; 5]>>,
    responses: ResponseStats<L>,
    /// Each support's share of the mesh force (`+-cos(beta_b)`,
    /// `+-sin(beta_b)`) and mass, per lane: [`SupportLaw::force`] as
    /// `f_n share - m a`, the same bits (a negation is exact).
    support_share: [Lane<L>; 4],
    support_mass: [Lane<L>; 4],
    /// The response metrics of every lane, once computed.
    dynamics: Option<[Dynamics; L]>,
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
        let plan = RecordPlan {
            spp,
            recorded: solver.recorded_mesh_periods,
            period,
            teeth: models[0].system().shaft_teeth(0),
        };
        Ok(SummaryRecorder {
            stats: plan.stats(),
            plan,
            bases: plan.bases(spp * solver.recorded_mesh_periods),
            recorded_mesh_periods: solver.recorded_mesh_periods,
            steps_per_mesh_period: spp,
            period_mesh_periods: period,
            poincare: std::array::from_fn(|_| {
                Vec::with_capacity(solver.recorded_mesh_periods / period.max(1))
            }),
            amplitudes: None,
            responses: ResponseStats::new(&plan),
            support_share: std::array::from_fn(|i| {
                std::array::from_fn(|l| SupportLaw::of(models[l].coefficients()).share(i))
            }),
            support_mass: std::array::from_fn(|i| {
                std::array::from_fn(|l| SupportLaw::of(models[l].coefficients()).mass[i])
            }),
            dynamics: None,
        })
    }

    fn cycle_start(&mut self, y: &LaneState<L, N>) {
        for (l, p) in self.poincare.iter_mut().enumerate() {
            p.push(std::array::from_fn(|i| {
                if i < 5 {
                    y[0][i][l]
                } else {
                    y[1][i - 5][l]
                }
            }));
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
        let x = topology.meshes()[0].x;
        let w = |v: &Lane<L>| Wide(*v);
        let mut channels = [[0.0; L]; 5];
        channels[..4].copy_from_slice(&acceleration[..4]);
        channels[4] = (w(&acceleration[x]) - w(&error_acceleration[0])).0;
        self.stats.push(&channels);
        let te = (w(&y[0][x]) - w(&points[0].error)).0;
        let (share, mass) = (&self.support_share, &self.support_mass);
        let force = w(&meshes.force[0]);
        let support =
            |i: usize| -> Lane<L> { (force * w(&share[i]) - w(&mass[i]) * w(&acceleration[i])).0 };
        let signals = [
            te,
            meshes.contact_force[0],
            support(0),
            support(1),
            support(2),
            support(3),
        ];
        self.responses.push(&signals);
    }

    fn finish(
        &mut self,
        l: usize,
        models: &[Model; L],
        final_state: Vec<f64>,
        contact: Vec<Contact>,
    ) -> Summary {
        let contact = contact.into_iter().next().expect("a mesh");
        let final_state: [f64; 10] = final_state.try_into().expect("the pair's state");
        // The bases hold for a record of all its samples.
        let whole = self.stats.len() == self.steps_per_mesh_period * self.recorded_mesh_periods;
        let bases = if whole { self.bases.as_ref() } else { None };
        // Every lane's amplitudes at the first lane's finish, in one pass
        // over the folds.
        let (plan, stats) = (&self.plan, &self.stats);
        let amplitudes: [Amplitudes; 5] = self
            .amplitudes
            .get_or_insert_with(|| plan.amplitudes(stats, bases))[l];
        let responses = &self.responses;
        let dynamics = self.dynamics.get_or_insert_with(|| {
            let forms: [Form; L] = std::array::from_fn(|k| models[k].system().form);
            let forces: [f64; L] = std::array::from_fn(|k| models[k].static_normal_force(0));
            let contact: [f64; L] =
                std::array::from_fn(|k| models[k].flank_contact_transmission_error(0));
            responses.dynamics(&forms, &forces, &contact)
        })[l];
        Summary {
            form: models[l].system().form,
            mesh_frequency_hz: models[l].system().mesh_frequency_hz(0),
            steps_per_mesh_period: self.steps_per_mesh_period,
            recorded_mesh_periods: self.recorded_mesh_periods,
            period_mesh_periods: self.period_mesh_periods,
            shaft_teeth: self.plan.teeth,
            amplitudes,
            separation_fraction: contact.separation_fraction,
            backside_fraction: contact.backside_fraction,
            dynamics,
            pair_contact_fractions: contact.pair_contact_fractions,
            final_state,
            poincare: std::mem::take(&mut self.poincare[l]),
        }
    }
}
