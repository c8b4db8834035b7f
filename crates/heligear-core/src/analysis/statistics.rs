//! Statistics of a Monte Carlo study's samples: per metric the mean, the
//! standard deviation and quantiles, each with a 95 % confidence interval
//! from the sample count, and the probability of exceeding a limit with its
//! confidence interval.
//!
//! - The mean's interval is `mean +- 1.96 s / sqrt(n)` (the normal
//!   approximation of the sample mean).
//! - A quantile is the sample quantile with linear interpolation between
//!   order statistics (numpy's default, Hyndman and Fan type 7); its
//!   interval is distribution-free, the order statistics of ranks
//!   `n p -+ 1.96 sqrt(n p (1 - p))`, rounded outwards and clamped to the
//!   sample.
//! - An exceedance probability `P(metric > limit)` is the share of samples
//!   above the limit; its interval is Wilson's score interval, which stays
//!   inside [0, 1] and is right for shares near 0 or 1, where the normal
//!   approximation is not.

use serde::Serialize;

/// The normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The quantiles reported, as probabilities.
pub const QUANTILES: [f64; 4] = [0.05, 0.5, 0.95, 0.99];

/// A value with its 95 % confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Lower end of the 95 % interval.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

/// The statistics of one metric over the samples that finished.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricStatistics {
    /// Number of samples with a finite value.
    pub n: usize,
    /// The mean, with its interval.
    pub mean: Estimate,
    /// The sample standard deviation (`n - 1` in the denominator).
    pub std: f64,
    /// The quantiles of [`QUANTILES`], with their intervals.
    pub quantiles: Vec<(f64, Estimate)>,
}

/// The statistics of `values` (non-finite values, from failed samples, are
/// left out); None when fewer than two values remain.
pub fn metric_statistics(values: &[f64]) -> Option<MetricStatistics> {
    let mut x: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let n = x.len();
    if n < 2 {
        return None;
    }
    x.sort_by(f64::total_cmp);
    let mean = x.iter().sum::<f64>() / n as f64;
    let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let half = Z95 * std / (n as f64).sqrt();
    let quantiles = QUANTILES
        .iter()
        .map(|&p| (p, quantile_estimate(&x, p)))
        .collect();
    Some(MetricStatistics {
        n,
        mean: Estimate {
            value: mean,
            low: mean - half,
            high: mean + half,
        },
        std,
        quantiles,
    })
}

/// The type-7 sample quantile of sorted `x` at probability `p`.
pub fn quantile(x: &[f64], p: f64) -> f64 {
    let h = (x.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(x.len() - 1);
    x[lo] + (h - lo as f64) * (x[hi] - x[lo])
}

fn quantile_estimate(x: &[f64], p: f64) -> Estimate {
    let n = x.len() as f64;
    let spread = Z95 * (n * p * (1.0 - p)).sqrt();
    // Ranks (1-based) of the order statistics that bound the quantile.
    let lo = ((n * p - spread).floor() as i64).clamp(1, x.len() as i64) as usize;
    let hi = ((n * p + spread).ceil() as i64 + 1).clamp(1, x.len() as i64) as usize;
    Estimate {
        value: quantile(x, p),
        low: x[lo - 1],
        high: x[hi - 1],
    }
}

/// The probability that a metric exceeds a limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Exceedance {
    /// The metric's summary column.
    pub metric: String,
    /// The limit.
    pub limit: f64,
    /// Samples with a finite value.
    pub n: usize,
    /// Samples above the limit.
    pub exceeding: usize,
    /// The share above the limit, with Wilson's 95 % interval.
    pub probability: Estimate,
}

/// `P(value > limit)` over the finite `values`, with Wilson's interval.
pub fn exceedance(metric: &str, values: &[f64], limit: f64) -> Exceedance {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let n = finite.len();
    let k = finite.iter().filter(|&&v| v > limit).count();
    Exceedance {
        metric: metric.to_string(),
        limit,
        n,
        exceeding: k,
        probability: wilson(k, n),
    }
}

/// Wilson's score interval (95 %) of `k` successes in `n` trials.
pub fn wilson(k: usize, n: usize) -> Estimate {
    if n == 0 {
        return Estimate {
            value: f64::NAN,
            low: 0.0,
            high: 1.0,
        };
    }
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = Z95 / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    Estimate {
        value: p,
        low: (centre - half).max(0.0),
        high: (centre + half).min(1.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_as_numpy_does() {
        let x = [1.0, 2.0, 3.0, 4.0, 10.0];
        // numpy.quantile([1, 2, 3, 4, 10], [0.05, 0.5, 0.95, 0.99]).
        assert_eq!(quantile(&x, 0.5), 3.0);
        assert!((quantile(&x, 0.05) - 1.2).abs() < 1e-12);
        assert!((quantile(&x, 0.95) - 8.8).abs() < 1e-12);
        assert!((quantile(&x, 0.99) - 9.76).abs() < 1e-12);
    }

    #[test]
    fn the_statistics_of_a_uniform_grid_are_its_closed_forms() {
        // 0, 1/1000, ..., 1: N = 1001 points h = 1/1000 apart have mean
        // 1/2, sample variance h^2 N (N + 1) / 12 and quantiles p.
        let x: Vec<f64> = (0..=1000).map(|k| k as f64 / 1000.0).collect();
        let s = metric_statistics(&x).unwrap();
        assert_eq!(s.n, 1001);
        assert!((s.mean.value - 0.5).abs() < 1e-12);
        let expected_std = (1001.0f64 * 1002.0 / 12.0).sqrt() / 1000.0;
        assert!((s.std - expected_std).abs() < 1e-12, "{}", s.std);
        for (p, q) in &s.quantiles {
            assert!((q.value - p).abs() < 1e-12);
            assert!(q.low <= q.value && q.value <= q.high);
        }
        // The median's interval: ranks 501 -+ 1.96 sqrt(250.25), about +-31.
        let median = s.quantiles[1].1;
        assert!(
            (median.high - median.low - 0.064).abs() < 0.003,
            "{median:?}"
        );
        // NaN (failed samples) are left out.
        let mut with_nan = x.clone();
        with_nan.push(f64::NAN);
        assert_eq!(metric_statistics(&with_nan).unwrap(), s);
        assert!(metric_statistics(&[1.0]).is_none());
    }

    #[test]
    fn exceedance_of_a_linear_response_has_its_closed_form_within_its_interval() {
        // A metric linear in a uniformly drawn input, y = 2 u + 1 with u on
        // [0, 1): P(y > 2.5) = P(u > 0.75) = 0.25. Drawn from the study's
        // own stream, as a Monte Carlo study draws.
        let mut s = crate::geometry::deviations::Stream::new(3, 0);
        let y: Vec<f64> = (0..4000).map(|_| 2.0 * s.uniform() + 1.0).collect();
        let e = exceedance("torsional_rms_g", &y, 2.5);
        assert_eq!(e.n, 4000);
        let p = e.probability;
        assert!(p.low < 0.25 && 0.25 < p.high, "{p:?}");
        // Its width is about 2 z sqrt(p (1 - p) / n) = 0.027.
        assert!((p.high - p.low - 0.0268).abs() < 0.001, "{p:?}");
    }

    #[test]
    fn wilson_stays_in_the_unit_interval_at_the_ends() {
        let none = wilson(0, 50);
        assert_eq!((none.value, none.low), (0.0, 0.0));
        // The "rule of three" neighbourhood: 0 of 50 gives an upper end near 3.7/50.
        assert!((none.high - 0.0714).abs() < 0.001, "{none:?}");
        let all = wilson(50, 50);
        assert_eq!((all.value, all.high), (1.0, 1.0));
        assert!(wilson(0, 0).value.is_nan());
    }
}
