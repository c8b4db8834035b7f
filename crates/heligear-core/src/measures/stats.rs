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
/// (the samples of one period of the excitation). The channel count is set
/// by the first sample; every sample has as many.
#[derive(Debug, Clone)]
pub(crate) struct RecordStats<const L: usize> {
    spp: usize,
    /// Channels.
    c: usize,
    /// Samples pushed.
    n: usize,
    /// Position in the current period.
    pos: usize,
    shift: Vec<Lane<L>>,
    sum: Vec<Lane<L>>,
    max: Vec<Lane<L>>,
    min: Vec<Lane<L>>,
    /// Shifted sums of the current period.
    period1: Vec<Lane<L>>,
    period2: Vec<Lane<L>>,
    /// Shifted sums of the finished periods.
    total1: Vec<Lane<L>>,
    total2: Vec<Lane<L>>,
    /// `fold[j * C + c] = sum_p a[p spp + j]`, in period order from `-0.0`.
    fold: Vec<Lane<L>>,
    /// A second fold over another period (the gear's revolution, with
    /// per-tooth errors), with its length and position; empty when not
    /// kept.
    fold2: Vec<Lane<L>>,
    len2: usize,
    pos2: usize,
}

impl<const L: usize> RecordStats<L> {
    /// Empty measures of `c` channels for periods of `spp` samples (`spp
    /// >= 1`).
    #[cfg(test)]
    pub(crate) fn new(c: usize, spp: usize) -> Self {
        Self::try_with_folds(c, spp, 0).unwrap()
    }

    /// Empty measures of `c` channels folded over periods of `spp`
    /// samples and, when `second > 0`, also over periods of `second`
    /// samples.
    pub(crate) fn try_with_folds(
        c: usize,
        spp: usize,
        second: usize,
    ) -> Result<Self, std::collections::TryReserveError> {
        let spp = spp.max(1);
        let lanes = |v: f64| vec![[v; L]; c];
        let folded = |n: usize| super::orders::try_collect(n.saturating_mul(c), |_| [-0.0; L]);
        Ok(RecordStats {
            spp,
            c,
            n: 0,
            pos: 0,
            shift: lanes(0.0),
            sum: lanes(-0.0),
            max: lanes(f64::NEG_INFINITY),
            min: lanes(f64::INFINITY),
            period1: lanes(-0.0),
            period2: lanes(-0.0),
            total1: lanes(-0.0),
            total2: lanes(-0.0),
            fold: folded(spp)?,
            fold2: folded(second)?,
            len2: second,
            pos2: 0,
        })
    }

    /// Channels.
    pub(crate) fn channels(&self) -> usize {
        self.c
    }

    /// Adds one sample of every channel and lane (`a` holds one entry per
    /// channel).
    #[inline(always)]
    pub(crate) fn push(&mut self, a: &[Lane<L>]) {
        let c = a.len();
        debug_assert_eq!(c, self.c);
        if self.n == 0 {
            self.shift[..c].copy_from_slice(a);
        }
        let (sum, max, min) = (&mut self.sum[..c], &mut self.max[..c], &mut self.min[..c]);
        let (p1, p2, shift) = (
            &mut self.period1[..c],
            &mut self.period2[..c],
            &self.shift[..c],
        );
        let fold = &mut self.fold[self.pos * c..self.pos * c + c];
        // Per channel, every accumulator is read into registers before any
        // is written back: the accumulators live in separate buffers the
        // compiler cannot prove apart, and reading all before writing any
        // lets it operate on whole vectors of lanes without that proof.
        for k in 0..c {
            let v = a[k];
            let (s0, hi0, lo0) = (sum[k], max[k], min[k]);
            let (q1, q2, f0, sh) = (p1[k], p2[k], fold[k], shift[k]);
            let (mut s1, mut hi, mut lo) = ([0.0; L], [0.0; L], [0.0; L]);
            let (mut r1, mut r2, mut f1) = ([0.0; L], [0.0; L], [0.0; L]);
            for l in 0..L {
                s1[l] = s0[l] + v[l];
                // Compare-selects rather than f64::max/min, whose NaN
                // fix-ups cost three instructions each: the extremes start
                // at -inf/+inf and take only non-NaN samples, so they are
                // never NaN and give the same values (a NaN sample, which
                // the divergence check never lets through, would be skipped
                // by both).
                hi[l] = if v[l] > hi0[l] { v[l] } else { hi0[l] };
                lo[l] = if v[l] < lo0[l] { v[l] } else { lo0[l] };
                let d = v[l] - sh[l];
                r1[l] = q1[l] + d;
                r2[l] = q2[l] + d * d;
                f1[l] = f0[l] + v[l];
            }
            (sum[k], max[k], min[k]) = (s1, hi, lo);
            (p1[k], p2[k], fold[k]) = (r1, r2, f1);
        }
        if self.len2 > 0 {
            let fold = &mut self.fold2[self.pos2 * c..self.pos2 * c + c];
            for k in 0..c {
                let (v, f0) = (a[k], fold[k]);
                fold[k] = std::array::from_fn(|l| f0[l] + v[l]);
            }
            self.pos2 += 1;
            if self.pos2 == self.len2 {
                self.pos2 = 0;
            }
        }
        self.n += 1;
        self.pos += 1;
        if self.pos == self.spp {
            self.pos = 0;
            let (t1, t2) = (&mut self.total1[..c], &mut self.total2[..c]);
            let (p1, p2) = (&mut self.period1[..c], &mut self.period2[..c]);
            for k in 0..c {
                let (a1, a2, q1, q2) = (t1[k], t2[k], p1[k], p2[k]);
                t1[k] = std::array::from_fn(|l| a1[l] + q1[l]);
                t2[k] = std::array::from_fn(|l| a2[l] + q2[l]);
                (p1[k], p2[k]) = ([-0.0; L], [-0.0; L]);
            }
        }
    }

    /// Samples pushed.
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// The folded record of every channel and lane (the first fold),
    /// `[sample * C + channel]`.
    pub(crate) fn folded(&self) -> &[Lane<L>] {
        &self.fold
    }

    /// The second fold of every channel and lane (empty when not kept).
    pub(crate) fn folded2(&self) -> &[Lane<L>] {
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
            let mut s = RecordStats::<1>::new(1, spp);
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
        let mut one = RecordStats::<1>::new(1, spp);
        let mut many = RecordStats::<4>::new(3, spp);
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
