//! What a Monte Carlo study reports beside its samples: per metric the
//! statistics of [`statistics`](super::statistics), the exceedance
//! probability of each of the plan's limits, and the sensitivity of each
//! metric to each drawn input as a rank correlation.
//!
//! - The rank correlation is Spearman's `rho` (the correlation of the
//!   ranks, ties given their mean rank): it measures any monotonic
//!   dependence, not only a linear one, and is what a tornado chart ranks.
//!   Its 95 % interval is Fisher's `z = atanh(rho)` with the standard error
//!   `sqrt(1.06 / (n - 3))` of Fieller, Hartley and Pearson (1957), mapped
//!   back with `tanh`.
//! - Only samples that finished count; the failed ones (diverged) are
//!   counted apart, so that a limit's exceedance can be read with them.

use super::statistics::{
    exceedance, metric_statistics, Estimate, Exceedance, MetricStatistics, Z95,
};
use crate::measures::Metrics;
use crate::study::outcome::RunKey;
use crate::study::Study;
use serde::Serialize;
use std::collections::BTreeMap;

/// The rank correlation of one drawn input with one metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Sensitivity {
    /// The drawn input's dotted path.
    pub input: String,
    /// The metric's summary column.
    pub metric: String,
    /// Samples with a finite value of both.
    pub n: usize,
    /// Spearman's rho with its 95 % interval (NaN when either is constant).
    pub rho: Estimate,
}

/// The statistics of a Monte Carlo study's samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarloSummary {
    /// Samples planned.
    pub samples: usize,
    /// Samples that finished, with metrics.
    pub finished: usize,
    /// Samples that failed (diverged).
    pub failed: usize,
    /// Per metric column, in summary order: its statistics (metrics with
    /// fewer than two finite values are left out).
    pub statistics: Vec<(String, MetricStatistics)>,
    /// The exceedance of each of the plan's limits, in the plan's order.
    pub exceedances: Vec<Exceedance>,
    /// Each drawn input against each metric, inputs in path order.
    pub sensitivity: Vec<Sensitivity>,
}

impl MonteCarloSummary {
    /// The sensitivities of `metric`, strongest first (by `|rho|`; NaN last).
    pub fn tornado(&self, metric: &str) -> Vec<&Sensitivity> {
        let mut v: Vec<&Sensitivity> = self
            .sensitivity
            .iter()
            .filter(|s| s.metric == metric)
            .collect();
        v.sort_by(|a, b| {
            let key = |s: &Sensitivity| {
                if s.rho.value.is_nan() {
                    -1.0
                } else {
                    s.rho.value.abs()
                }
            };
            key(b).total_cmp(&key(a))
        });
        v
    }
}

/// The summary of a Monte Carlo `study` from the `metrics` of its finished
/// samples (by run); `None` when the study is no Monte Carlo study.
pub fn summarize(study: &Study, metrics: &BTreeMap<RunKey, Metrics>) -> Option<MonteCarloSummary> {
    let mc = study.monte_carlo.as_ref()?;
    let shaft = study.has_shaft_orders();
    let names = Metrics::names(&study.map(), shaft);
    // Columns of metric values and of inputs, over the finished samples in
    // case order.
    let rows: Vec<(usize, Vec<f64>)> = metrics.iter().map(|(k, m)| (k.case, m.values())).collect();
    let column = |j: usize| -> Vec<f64> { rows.iter().map(|(_, v)| v[j]).collect() };
    let paths = mc.paths();
    let inputs: Vec<Vec<f64>> = paths
        .iter()
        .map(|p| {
            rows.iter()
                .map(|(i, _)| {
                    study
                        .case_values(*i)
                        .iter()
                        .find(|v| &v.path == p)
                        .and_then(|v| v.number)
                        .unwrap_or(f64::NAN)
                })
                .collect()
        })
        .collect();
    let statistics = names
        .iter()
        .enumerate()
        .filter_map(|(j, n)| metric_statistics(&column(j)).map(|s| (n.clone(), s)))
        .collect();
    let exceedances = mc
        .limits
        .iter()
        .filter_map(|(name, limit)| {
            let j = names.iter().position(|n| n == name)?;
            Some(exceedance(name, &column(j), *limit))
        })
        .collect();
    let mut sensitivity = Vec::with_capacity(paths.len() * names.len());
    for (p, x) in paths.iter().zip(&inputs) {
        for (j, name) in names.iter().enumerate() {
            let (n, rho) = spearman(x, &column(j));
            sensitivity.push(Sensitivity {
                input: p.clone(),
                metric: name.clone(),
                n,
                rho,
            });
        }
    }
    let finished = rows.len();
    Some(MonteCarloSummary {
        samples: mc.samples,
        finished,
        failed: study.case_count().saturating_sub(finished),
        statistics,
        exceedances,
        sensitivity,
    })
}

/// Mean ranks (1-based) of `x`, ties sharing the mean of their ranks.
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rho of the pairs where both values are finite, with its 95 %
/// interval; the pair count first.
pub fn spearman(x: &[f64], y: &[f64]) -> (usize, Estimate) {
    let (xs, ys): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .unzip();
    let n = xs.len();
    let nan = Estimate {
        value: f64::NAN,
        low: f64::NAN,
        high: f64::NAN,
    };
    if n < 4 {
        return (n, nan);
    }
    let (rx, ry) = (ranks(&xs), ranks(&ys));
    let mean = (n as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        sxy += (a - mean) * (b - mean);
        sxx += (a - mean) * (a - mean);
        syy += (b - mean) * (b - mean);
    }
    if sxx == 0.0 || syy == 0.0 {
        return (n, nan);
    }
    let rho = (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0);
    let half = Z95 * (1.06 / (n as f64 - 3.0)).sqrt();
    let z = rho.atanh();
    (
        n,
        Estimate {
            value: rho,
            low: (z - half).tanh(),
            high: (z + half).tanh(),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn spearman_of_a_monotonic_map_is_one_and_of_a_reversal_minus_one() {
        let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.37).collect();
        let y: Vec<f64> = x.iter().map(|v| v.powi(3) + 1.0).collect();
        let (n, r) = spearman(&x, &y);
        assert_eq!(n, 50);
        assert_eq!(r.value, 1.0);
        let z: Vec<f64> = x.iter().map(|v| -v.exp()).collect();
        assert_eq!(spearman(&x, &z).1.value, -1.0);
        // A constant has no rank order.
        assert!(spearman(&x, &vec![2.0; 50]).1.value.is_nan());
    }

    #[test]
    fn spearman_matches_the_textbook_formula_without_ties() {
        // rho = 1 - 6 sum d^2 / (n (n^2 - 1)) when no value is tied.
        let x = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0];
        let y = [1.0, 3.0, 2.0, 6.0, 4.0, 5.0];
        let d2: f64 = [0.0f64, 1.0, -1.0, 2.0, -1.0, -1.0]
            .iter()
            .map(|d| d * d)
            .sum();
        let expected = 1.0 - 6.0 * d2 / (6.0 * 35.0);
        let r = spearman(&x, &y).1;
        assert!(
            (r.value - expected).abs() < 1e-15,
            "{} vs {expected}",
            r.value
        );
        assert!(r.low < r.value && r.value < r.high);
    }

    #[test]
    fn independent_inputs_have_intervals_that_cover_zero() {
        let mut s = crate::geometry::deviations::Stream::new(5, 0);
        let x: Vec<f64> = (0..2000).map(|_| s.uniform()).collect();
        let y: Vec<f64> = (0..2000).map(|_| s.normal()).collect();
        let r = spearman(&x, &y).1;
        assert!(r.low < 0.0 && r.high > 0.0, "{r:?}");
        // The interval's half width is 1.96 sqrt(1.06 / 1997) in z.
        assert!((r.high - r.low - 2.0 * Z95 * (1.06f64 / 1997.0).sqrt()).abs() < 1e-3);
    }
}
