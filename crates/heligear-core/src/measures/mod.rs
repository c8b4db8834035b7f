//! What a record measures: mean, RMS, peak and mesh-order amplitudes of each
//! channel, spectra, the contact regime and the periodicity, and the
//! metrics of a summary row.
//!
//! - `stats`: online sums and the record folded over the excitation's
//!   period, one sample at a time (the full path replays its record through
//!   the same code, so both paths give the same bits);
//! - [`spectrum`]: single-sided amplitude spectra;
//! - [`regime`]: period-n and impact classification;
//! - [`metrics`]: the typed numbers of a summary row;
//! - [`summary`]: the summary path, which keeps no samples.

pub mod metrics;
pub mod regime;
pub mod spectrum;
pub(crate) mod stats;
pub mod summary;

use crate::solve::Simulation;
use crate::vocab::Channel;
use serde::Serialize;
use spectrum::{amplitude_spectrum_bins, Spectrum};
use stats::RecordStats;
use std::f64::consts::PI;

pub use metrics::{ChannelMetrics, Measure, Metrics};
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
}

/// Amplitude measures of a record of `recorded` mesh periods of `spp`
/// samples each, the excitation repeating every `period` mesh periods: the
/// record replayed through the online measures of [`stats`] that the
/// summary path runs during the integration, so both give the same bits.
/// Mesh orders from [`MeshOrderBasis`] when the record holds exactly
/// `recorded` whole periods.
pub(crate) fn amplitudes_of(a: &[f64], spp: usize, period: usize, recorded: usize) -> Amplitudes {
    let mut stats = RecordStats::<1, 1>::new(spp * period);
    for &v in a {
        stats.push(&[[v]]);
    }
    stats.amplitudes(
        0,
        0,
        whole_periods_basis(a.len(), spp, period, recorded).as_ref(),
    )
}

fn whole_periods_basis(
    n: usize,
    spp: usize,
    period: usize,
    recorded: usize,
) -> Option<MeshOrderBasis> {
    (spp >= 1 && spp * recorded == n && recorded.is_multiple_of(period.max(1)))
        .then(|| MeshOrderBasis::new(spp, period, recorded))
}

/// Single-sided spectral amplitudes at mesh orders 1, 2, 3 of a record of
/// `recorded` whole mesh periods of `spp` samples, folded over the
/// excitation's period of `period` mesh periods.
///
/// Mesh order `k` is DFT bin `k * recorded` of the `n = spp * recorded`
/// samples, and its kernel `exp(-2 pi i k m / spp)` repeats every mesh
/// period (so every period of the excitation), so
/// `X = sum_j fold[j] exp(-2 pi i k P j / (P spp))` with the record folded
/// over its excitation periods (`fold[j] = sum_c a[c P spp + j]`, kept by
/// [`stats`]): `n + 3 P spp` multiply-adds instead of five full FFTs.
/// Mathematically the same bins as
/// [`amplitude_spectrum`](spectrum::amplitude_spectrum); in floating point
/// they differ from rustfft's by rounding only (the fold adds
/// `recorded / P` terms and the sum `P spp`, so the error is below
/// `(recorded + P spp) * 2^-52` times the mean `|a|`).
#[derive(Debug, Clone)]
pub(crate) struct MeshOrderBasis {
    /// `cos(2 pi k P j / (P spp))` and `sin(...)` for `k = 1, 2, 3`,
    /// `j < P spp`, from the reduced index `k P j mod P spp` so that every
    /// angle is below `2 pi`.
    cos: [Vec<f64>; 3],
    sin: [Vec<f64>; 3],
    /// Whether bin `k * recorded` exists (at most Nyquist) and its scale.
    scale: [f64; 3],
}

impl MeshOrderBasis {
    /// The basis of a record of `recorded` mesh periods of `spp` samples,
    /// folded over `period` mesh periods.
    pub(crate) fn new(spp: usize, period: usize, recorded: usize) -> Self {
        let n = spp * recorded;
        let fold = spp * period;
        let table = |f: fn(f64) -> f64, k: usize| -> Vec<f64> {
            (0..fold)
                .map(|j| f(2.0 * PI * ((k * period * j) % fold) as f64 / fold as f64))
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

impl Simulation {
    /// Amplitude measures of a channel, m/s^2.
    pub fn amplitudes(&self, channel: Channel) -> Amplitudes {
        amplitudes_of(
            self.channel(channel),
            self.steps_per_mesh_period,
            self.period_mesh_periods,
            self.recorded_mesh_periods,
        )
    }

    /// [`amplitudes`](Self::amplitudes) of the five channels in
    /// [`Channel::ALL`] order, in one pass over the record (the same bits).
    pub fn all_amplitudes(&self) -> [Amplitudes; 5] {
        let n = self.acceleration.iter().map(Vec::len).min().unwrap_or(0);
        if self.acceleration.iter().any(|a| a.len() != n) {
            return Channel::ALL.map(|c| self.amplitudes(c));
        }
        let (spp, period) = (self.steps_per_mesh_period, self.period_mesh_periods);
        let mut stats = RecordStats::<5, 1>::new(spp * period);
        for i in 0..n {
            stats.push(&std::array::from_fn(|c| [self.acceleration[c][i]]));
        }
        let basis = whole_periods_basis(n, spp, period, self.recorded_mesh_periods);
        std::array::from_fn(|c| stats.amplitudes(c, 0, basis.as_ref()))
    }

    /// The metrics of the summary row of this simulation.
    pub fn metrics(&self) -> Metrics {
        Metrics::new(
            &self.all_amplitudes(),
            self.separation_fraction,
            self.backside_fraction,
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
