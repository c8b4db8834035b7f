//! What a record measures: mean, RMS, peak and mesh-order amplitudes of each
//! channel, spectra, the contact regime and the periodicity, and the
//! metrics of a summary row.
//!
//! - `stats`: online sums and the record folded, one sample at a time (the
//!   full path replays its record through the same code, so both paths give
//!   the same bits);
//! - [`orders`]: amplitudes at mesh orders, shaft orders and sidebands
//!   from the folds;
//! - [`spectrum`]: single-sided amplitude spectra;
//! - [`regime`]: period-n and impact classification;
//! - [`metrics`]: the typed numbers of a summary row;
//! - [`dynamics`]: the dynamic factor, the dynamic transmission error and
//!   the bearing forces among them;
//! - [`summary`]: the summary path, which keeps no samples.

pub mod dynamics;
pub mod metrics;
pub mod orders;
pub mod regime;
pub mod spectrum;
pub(crate) mod stats;
pub mod summary;

use crate::solve::Simulation;
use orders::RecordPlan;
use serde::Serialize;
use spectrum::{amplitude_spectrum_bins, Spectrum};

pub use dynamics::{BearingMetrics, Dynamics};
pub use metrics::{ChannelMetrics, Measure, MeshMetrics, Metrics, ShaftMeasure};
pub use regime::{classify_impact, classify_period, Impact, Periodicity, Regime};
pub use summary::{
    simulate_summary, simulate_summary_from, summarize_batch, summarize_batch_in, Summary,
};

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
    /// With per-tooth errors, the single-sided spectral amplitudes at the
    /// shaft orders and sidebands of [`orders::SHAFT_MEASURES`]: pinion
    /// shaft orders 1, 2; gear shaft orders 1, 2; mesh order 1 minus and
    /// plus one pinion shaft order; minus and plus one gear shaft order.
    pub shaft_orders: Option<[f64; 8]>,
}

/// Amplitude measures of a record under `plan`: the record replayed
/// through the online measures of [`stats`] that the summary path runs
/// during the integration, so both give the same bits. Spectral amplitudes
/// when the record holds exactly the plan's whole periods.
pub(crate) fn amplitudes_of(a: &[f64], plan: &RecordPlan) -> Amplitudes {
    let mut stats = plan.stats::<1>(1);
    for &v in a {
        stats.push(&[[v]]);
    }
    plan.amplitudes(&stats, plan.bases(a.len()).as_ref())[0][0]
}

/// The smallest of the pairs' contact shares (`NaN` when there is none).
pub(crate) fn min_pair_contact(fractions: &[f64]) -> f64 {
    fractions
        .iter()
        .copied()
        .reduce(f64::min)
        .unwrap_or(f64::NAN)
}

impl Simulation {
    /// Amplitude measures of channel `c` of the map, m/s^2.
    pub fn amplitudes(&self, c: usize) -> Amplitudes {
        amplitudes_of(self.channel(c), &self.plan())
    }

    /// How the record is folded for its spectral measures.
    pub(crate) fn plan(&self) -> RecordPlan {
        RecordPlan {
            spp: self.steps_per_mesh_period,
            recorded: self.recorded_mesh_periods,
            period: self.period_mesh_periods,
            teeth: self.shaft_teeth,
        }
    }

    /// [`amplitudes`](Self::amplitudes) of every channel in the map's
    /// order, in one pass over the record (the same bits).
    pub fn all_amplitudes(&self) -> Vec<Amplitudes> {
        let channels = self.acceleration.len();
        let n = self.acceleration.iter().map(Vec::len).min().unwrap_or(0);
        if self.acceleration.iter().any(|a| a.len() != n) {
            return (0..channels).map(|c| self.amplitudes(c)).collect();
        }
        let plan = self.plan();
        let mut stats = plan.stats::<1>(channels);
        let mut sample = vec![[0.0]; channels];
        for i in 0..n {
            for (c, s) in sample.iter_mut().enumerate() {
                *s = [self.acceleration[c][i]];
            }
            stats.push(&sample);
        }
        let bases = plan.bases(n);
        plan.amplitudes(&stats, bases.as_ref()).swap_remove(0)
    }

    /// The dynamic factors and the DTE of every mesh and the bearing forces
    /// of every support of the record: its response signals replayed
    /// through the online measures the summary path runs during the
    /// integration, so both give the same bits.
    pub fn dynamics(&self) -> (Vec<Dynamics>, Vec<BearingMetrics>) {
        let n = self.time.len();
        let meshes = self.meshes.len();
        let supports = self.map.supports.len();
        let mut r = dynamics::ResponseStats::<1>::new(&self.plan(), meshes, supports);
        let channels: Vec<&[f64]> = self
            .supports
            .iter()
            .map(|s| {
                self.channel(
                    self.map
                        .channel_of(s.coordinate)
                        .expect("a support's coordinate is a channel"),
                )
            })
            .collect();
        let mut signals = vec![[0.0]; 2 * meshes + supports];
        for k in 0..n {
            for (m, record) in self.meshes.iter().enumerate() {
                signals[2 * m] = [record.transmission_error[k]];
                signals[2 * m + 1] = [record.contact_force[k]];
            }
            for ((signal, law), a) in signals[2 * meshes..]
                .iter_mut()
                .zip(&self.supports)
                .zip(&channels)
            {
                *signal = [law.force(|e| self.meshes[e].force[k], a[k])];
            }
            r.push(&signals);
        }
        let statics: Vec<(f64, f64)> = self
            .meshes
            .iter()
            .map(|m| (m.static_normal_force, m.flank_contact_transmission_error))
            .collect();
        r.metrics(&r.amplitudes(), self.form(), 0, &statics)
    }

    /// The metrics of the summary row of this simulation.
    pub fn metrics(&self) -> Metrics {
        let (dynamics, bearings) = self.dynamics();
        let meshes = self
            .meshes
            .iter()
            .zip(dynamics)
            .map(|(m, dynamics)| MeshMetrics {
                separation_fraction: m.contact.separation_fraction,
                backside_fraction: m.contact.backside_fraction,
                dynamics,
                min_pair_contact_fraction: self
                    .shaft_teeth
                    .map(|_| min_pair_contact(&m.contact.pair_contact_fractions)),
            })
            .collect();
        Metrics::new(self.map.clone(), &self.all_amplitudes(), meshes, bearings)
    }

    /// Periodicity and contact regime of the record (its first mesh's
    /// contact).
    pub fn regime(&self) -> Regime {
        let c = &self.meshes[0].contact;
        Regime::new(&self.poincare, c.separation_fraction, c.backside_fraction)
    }

    /// Single-sided amplitude spectrum of channel `c` from 0 Hz to Nyquist,
    /// in m/s^2. Mesh order `k` lies exactly on bin `k * recorded_mesh_periods`.
    pub fn spectrum(&self, c: usize) -> Spectrum {
        self.spectrum_to_order(c, f64::INFINITY)
    }

    /// [`spectrum`](Self::spectrum) from 0 Hz up to mesh order `max_order`
    /// (or Nyquist, whichever is lower), the same bits for the bins it has.
    /// A negative or NaN order gives the 0 Hz bin alone.
    pub fn spectrum_to_order(&self, c: usize, max_order: f64) -> Spectrum {
        // `as usize` saturates (infinity to usize::MAX, NaN to 0).
        let bins = ((max_order.max(0.0) * self.recorded_mesh_periods as f64).floor() as usize)
            .saturating_add(1);
        let amp = amplitude_spectrum_bins(self.channel(c), bins);
        let df = self.mesh_frequency_hz / self.recorded_mesh_periods as f64;
        Spectrum {
            frequency_hz: (0..amp.len()).map(|k| k as f64 * df).collect(),
            amplitude: amp,
        }
    }
}
