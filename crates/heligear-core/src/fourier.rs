//! Periodic data as a Fourier series: the least-squares trigonometric fit
//! that turns a tabulated transmission error or mesh stiffness over one mesh
//! cycle into the harmonics the excitation is made of.
//!
//! A finite Fourier series is smooth and periodic, so the error `e`, its
//! rate `e'` and its acceleration `e''` (which the torsional channel needs)
//! are one consistent function with exact derivatives; a spline would give
//! a piecewise-linear `e''` with kinks at the knots. For data sampled
//! uniformly over the cycle with `2 N + 1 <= n`, the fit is the discrete
//! Fourier transform truncated at `N` harmonics (trigonometric
//! interpolation when `2 N + 1 = n`); for other samples it is the
//! least-squares series of order `N`, solved by SVD.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// A Fourier series over one period: `v(x) = mean + sum_n cos_n cos(2 pi n
/// x) + sin_n sin(2 pi n x)` with `x` the fraction of the period.
#[derive(Debug, Clone, PartialEq)]
pub struct FourierSeries {
    /// The mean.
    pub mean: f64,
    /// Cosine coefficients, `n = 1..=N`.
    pub cos: Vec<f64>,
    /// Sine coefficients, `n = 1..=N`.
    pub sin: Vec<f64>,
}

impl FourierSeries {
    /// The value at fraction `x` of the period.
    pub fn at(&self, x: f64) -> f64 {
        let mut v = self.mean;
        for (n, (a, b)) in self.cos.iter().zip(&self.sin).enumerate() {
            let arg = 2.0 * PI * (n + 1) as f64 * x;
            v += a * arg.cos() + b * arg.sin();
        }
        v
    }

    /// Harmonics `n >= 1` as `(amplitude, phase)` of `A_n sin(2 pi n x + phi_n)`.
    pub fn sine_form(&self) -> Vec<(f64, f64)> {
        self.cos
            .iter()
            .zip(&self.sin)
            .map(|(a, b)| (a.hypot(*b), a.atan2(*b)))
            .collect()
    }

    /// Number of harmonics.
    pub fn harmonics(&self) -> usize {
        self.cos.len()
    }
}

/// The least-squares Fourier series of order `harmonics` through the points
/// `(x_i, v_i)`, `x` the fraction of the period. `None` when the points do
/// not determine it (fewer than `2 harmonics + 1` distinct abscissae).
pub fn fit(x: &[f64], v: &[f64], harmonics: usize) -> Option<FourierSeries> {
    let n = x.len().min(v.len());
    let cols = 2 * harmonics + 1;
    let mut distinct: Vec<f64> = x[..n].iter().map(|t| t.rem_euclid(1.0)).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    if distinct.len() < cols {
        return None;
    }
    let a = DMatrix::from_fn(n, cols, |i, j| {
        if j == 0 {
            1.0
        } else {
            let k = j.div_ceil(2);
            let arg = 2.0 * PI * k as f64 * x[i];
            if j % 2 == 1 {
                arg.cos()
            } else {
                arg.sin()
            }
        }
    });
    let b = DVector::from_column_slice(&v[..n]);
    let c = a.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(FourierSeries {
        mean: c[0],
        cos: (0..harmonics).map(|k| c[2 * k + 1]).collect(),
        sin: (0..harmonics).map(|k| c[2 * k + 2]).collect(),
    })
}

/// The series of order `harmonics` of the function `f` on one period,
/// from `samples` uniform samples (the discrete Fourier transform, exact
/// for a series of lower order than `samples / 2`).
pub fn of_function(f: impl Fn(f64) -> f64, samples: usize, harmonics: usize) -> FourierSeries {
    let values: Vec<f64> = (0..samples).map(|i| f(i as f64 / samples as f64)).collect();
    let m = samples as f64;
    let coef = |k: usize, trig: fn(f64) -> f64| -> f64 {
        values
            .iter()
            .enumerate()
            .map(|(i, v)| v * trig(2.0 * PI * ((k * i) % samples) as f64 / m))
            .sum::<f64>()
            * 2.0
            / m
    };
    FourierSeries {
        mean: values.iter().sum::<f64>() / m,
        cos: (1..=harmonics).map(|k| coef(k, f64::cos)).collect(),
        sin: (1..=harmonics).map(|k| coef(k, f64::sin)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_is_recovered_from_its_samples() {
        let s = FourierSeries {
            mean: 2.0,
            cos: vec![0.5, 0.0, -0.1],
            sin: vec![1.0, 0.25, 0.0],
        };
        // Uniform samples with the end point repeated, and uneven ones.
        let uniform: Vec<f64> = (0..=40).map(|i| i as f64 / 40.0).collect();
        let uneven: Vec<f64> = (0..37).map(|i| (i as f64 / 37.0).powf(1.3)).collect();
        for x in [uniform, uneven] {
            let v: Vec<f64> = x.iter().map(|&t| s.at(t)).collect();
            let f = fit(&x, &v, 5).unwrap();
            assert!((f.mean - 2.0).abs() < 1e-12);
            for k in 0..3 {
                assert!((f.cos[k] - s.cos[k]).abs() < 1e-12, "{f:?}");
                assert!((f.sin[k] - s.sin[k]).abs() < 1e-12, "{f:?}");
            }
            assert!(f.cos[3].abs() < 1e-12 && f.sin[4].abs() < 1e-12);
        }
        let g = of_function(|t| s.at(t), 64, 4);
        assert!((g.cos[0] - 0.5).abs() < 1e-13 && (g.sin[1] - 0.25).abs() < 1e-13);
        // a sin(x) + b cos(x) = A sin(x + phi).
        let (amp, phi) = s.sine_form()[0];
        assert!((amp - 0.5f64.hypot(1.0)).abs() < 1e-15);
        assert!((amp * phi.sin() - 0.5).abs() < 1e-15 && (amp * phi.cos() - 1.0).abs() < 1e-15);
        assert!(fit(&[0.0, 0.5], &[1.0, 2.0], 1).is_none());
    }
}
