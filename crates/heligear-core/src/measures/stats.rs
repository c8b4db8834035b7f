//! Online measures of a record: mean, RMS about the mean, peak and the record
//! folded over its mesh periods, one sample at a time.
//!
//! The same code serves the full path (a finished record replayed through a
//! one-channel, one-lane accumulator) and the summary path (five channels of
//! `L` lanes fed as the integration runs), so both give the same bits by
//! construction: every `(channel, lane)` entry goes through the same
//! floating-point operations in the same order, and Rust neither reorders nor
//! fuses them.
//!
//! The record is folded over the period its spectral measures need (one
//! mesh period for the paper's excitation; with per-tooth errors one
//! revolution of the pinion and, in a second fold, one of the gear), so
//! memory is one such period per fold, channel and lane, whatever the
//! length of the record.
//!
//! **RMS.** The variance is taken from sums shifted by the record's first
//! sample `K`: `d = a - K`, `var = S2/n - (S1/n)^2` with `S1 = sum d` and
//! `S2 = sum d^2`. The sums are accumulated per mesh period and the period
//! sums added up, so each carries a rounding error of about
//! `(spp + periods) * 2^-53` relative (spp: samples per period of the fold). The subtraction loses
//! `log10(1 + (mean - K)^2 / var)` digits at most; as `K` is a sample of the
//! record, `|mean - K|` is at most the peak, which for the responses of this
//! model is a few RMS (about one digit). The test `rms_agrees_with_two_pass`
//! bounds the difference from the two-pass variance.

use super::Amplitudes;

/// Per-lane values.
type Lane<const L: usize> = [f64; L];

/// Online measures of `C` channels of `L` lanes, in periods of `spp` samples
/// (the samples of one period of the excitation).
#[derive(Debug, Clone)]
pub(crate) struct RecordStats<const C: usize, const L: usize> {
    spp: usize,
    /// Samples pushed.
    n: usize,
    /// Position in the current period.
    pos: usize,
    shift: [Lane<L>; C],
    sum: [Lane<L>; C],
    max: [Lane<L>; C],
    min: [Lane<L>; C],
    /// Shifted sums of the current period.
    period1: [Lane<L>; C],
    period2: [Lane<L>; C],
    /// Shifted sums of the finished periods.
    total1: [Lane<L>; C],
    total2: [Lane<L>; C],
    /// `fold[j] = sum_p a[p spp + j]`, in period order from `-0.0`.
    fold: Vec<[Lane<L>; C]>,
    /// A second fold over another period (the gear's revolution, with
    /// per-tooth errors), with its position; empty when not kept.
    fold2: Vec<[Lane<L>; C]>,
    pos2: usize,
}

impl<const C: usize, const L: usize> RecordStats<C, L> {
    /// Empty measures for periods of `spp` samples (`spp >= 1`).
    #[cfg(test)]
    pub(crate) fn new(spp: usize) -> Self {
        Self::with_folds(spp, 0)
    }

    /// Empty measures folded over periods of `spp` samples and, when
    /// `second > 0`, also over periods of `second` samples.
    pub(crate) fn with_folds(spp: usize, second: usize) -> Self {
        let spp = spp.max(1);
        RecordStats {
            spp,
            n: 0,
            pos: 0,
            shift: [[0.0; L]; C],
            sum: [[-0.0; L]; C],
            max: [[f64::NEG_INFINITY; L]; C],
            min: [[f64::INFINITY; L]; C],
            period1: [[-0.0; L]; C],
            period2: [[-0.0; L]; C],
            total1: [[-0.0; L]; C],
            total2: [[-0.0; L]; C],
            fold: vec![[[-0.0; L]; C]; spp],
            fold2: vec![[[-0.0; L]; C]; second],
            pos2: 0,
        }
    }

    /// Adds one sample of every channel and lane.
    #[inline(always)]
    pub(crate) fn push(&mut self, a: &[Lane<L>; C]) {
        if self.n == 0 {
            self.shift = *a;
        }
        let fold = &mut self.fold[self.pos];
        for c in 0..C {
            for l in 0..L {
                let v = a[c][l];
                self.sum[c][l] += v;
                // Compare-selects rather than f64::max/min, whose NaN
                // fix-ups cost three instructions each: the extremes start
                // at -inf/+inf and take only non-NaN samples, so they are
                // never NaN and give the same values (a NaN sample, which
                // the divergence check never lets through, would be skipped
                // by both).
                let (hi, lo) = (self.max[c][l], self.min[c][l]);
                self.max[c][l] = if v > hi { v } else { hi };
                self.min[c][l] = if v < lo { v } else { lo };
                let d = v - self.shift[c][l];
                self.period1[c][l] += d;
                self.period2[c][l] += d * d;
                fold[c][l] += v;
            }
        }
        if !self.fold2.is_empty() {
            let fold = &mut self.fold2[self.pos2];
            for c in 0..C {
                for l in 0..L {
                    fold[c][l] += a[c][l];
                }
            }
            self.pos2 += 1;
            if self.pos2 == self.fold2.len() {
                self.pos2 = 0;
            }
        }
        self.n += 1;
        self.pos += 1;
        if self.pos == self.spp {
            self.pos = 0;
            for c in 0..C {
                for l in 0..L {
                    self.total1[c][l] += self.period1[c][l];
                    self.total2[c][l] += self.period2[c][l];
                    self.period1[c][l] = -0.0;
                    self.period2[c][l] = -0.0;
                }
            }
        }
    }

    /// Samples pushed.
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// The folded record of every channel and lane (the first fold).
    pub(crate) fn folded(&self) -> &[[Lane<L>; C]] {
        &self.fold
    }

    /// The second fold of every channel and lane (empty when not kept).
    pub(crate) fn folded2(&self) -> &[[Lane<L>; C]] {
        &self.fold2
    }

    /// The smallest and the largest sample of channel `c`, lane `l`
    /// (`+inf`, `-inf` for an empty record).
    pub(crate) fn extremes(&self, c: usize, l: usize) -> (f64, f64) {
        (self.min[c][l], self.max[c][l])
    }

    /// Mean, RMS and peak of channel `c`, lane `l` (`NaN` for an empty
    /// record); the spectral amplitudes are left at zero for the caller.
    pub(crate) fn moments(&self, c: usize, l: usize) -> Amplitudes {
        let nf = self.n as f64;
        if self.n == 0 {
            return Amplitudes {
                mean: f64::NAN,
                rms: f64::NAN,
                peak: f64::NAN,
                mesh_orders: [0.0; 3],
                shaft_orders: None,
            };
        }
        let mean = self.sum[c][l] / nf;
        // The current period's sums are -0.0 when the record ends on a whole
        // period, and `x + -0.0 == x` for every x.
        let m1 = (self.total1[c][l] + self.period1[c][l]) / nf;
        let m2 = (self.total2[c][l] + self.period2[c][l]) / nf;
        let var = (m2 - m1 * m1).max(0.0);
        Amplitudes {
            mean,
            rms: var.sqrt(),
            // max |a - mean|, exact from the extremes: rounded subtraction is
            // monotonic.
            peak: (self.max[c][l] - mean)
                .abs()
                .max((mean - self.min[c][l]).abs()),
            mesh_orders: [0.0; 3],
            shaft_orders: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two-pass variance with compensated sums: the reference.
    fn two_pass(a: &[f64]) -> (f64, f64) {
        let n = a.len() as f64;
        let mean = a.iter().sum::<f64>() / n;
        let (mut s, mut comp) = (0.0f64, 0.0f64);
        for v in a {
            let d = (v - mean) * (v - mean);
            let y = d - comp;
            let t = s + y;
            comp = (t - s) - y;
            s = t;
        }
        (mean, (s / n).sqrt())
    }

    #[test]
    fn rms_agrees_with_two_pass() {
        // A periodic signal with an offset far larger than its amplitude
        // (hard for unshifted sums: the shift K = a[0] removes it), an
        // impulsive one whose first sample is its peak (the hard case for
        // the shift: (mean - K)^2 / var is about 280), and noise-like values;
        // 64 periods of 256.
        let spp = 256;
        let n = spp * 64;
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut noise = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let signals: Vec<Vec<f64>> = vec![
            (0..n)
                .map(|i| 1e3 + (std::f64::consts::TAU * i as f64 / spp as f64).sin())
                .collect(),
            (0..n)
                .map(|i| {
                    if i % spp == 0 {
                        50.0
                    } else {
                        0.1 * (i as f64).cos()
                    }
                })
                .collect(),
            (0..n).map(|_| noise()).collect(),
        ];
        for a in &signals {
            let mut s = RecordStats::<1, 1>::new(spp);
            for v in a {
                s.push(&[[*v]]);
            }
            let got = s.moments(0, 0);
            let (mean, rms) = two_pass(a);
            assert_eq!(got.mean, a.iter().sum::<f64>() / n as f64);
            // (spp + periods) * eps, times the cancellation 1 + (mean-K)^2/var.
            let cancel = 1.0 + (mean - a[0]).powi(2) / (rms * rms);
            let bound = 4.0 * (spp + 64) as f64 * f64::EPSILON * cancel;
            assert!(
                (got.rms - rms).abs() <= bound * rms,
                "rms {} against {rms}: {:e} > {bound:e}",
                got.rms,
                (got.rms - rms).abs() / rms
            );
        }
    }

    #[test]
    fn lanes_and_channels_are_independent_to_the_bit() {
        // The same samples in lane 2 of channel 1 of a 3x4 accumulator and
        // alone in a 1x1 one.
        let spp = 7;
        let a: Vec<f64> = (0..spp * 5 + 3)
            .map(|i| (i as f64 * 0.37).sin() * 3.0 + 0.2)
            .collect();
        let mut one = RecordStats::<1, 1>::new(spp);
        let mut many = RecordStats::<3, 4>::new(spp);
        for (i, v) in a.iter().enumerate() {
            one.push(&[[*v]]);
            let mut s = [[i as f64; 4]; 3];
            s[1][2] = *v;
            many.push(&s);
        }
        let (x, y) = (one.moments(0, 0), many.moments(1, 2));
        assert_eq!(x.mean.to_bits(), y.mean.to_bits());
        assert_eq!(x.rms.to_bits(), y.rms.to_bits());
        assert_eq!(x.peak.to_bits(), y.peak.to_bits());
    }
}
