//! Total contact-line length of a perfect helical mesh and its Fourier series
//! (docs/model/03-excitation.md), the shape of the time-varying mesh stiffness
//! `k(t) = lambda l(t)`.
//!
//! In the plane of action the zone of action is a rectangle `eps_a p_bt` long
//! (along the path of contact) and `b` wide (along the face). Contact lines are
//! inclined at `beta_b` to the face direction, one transverse base pitch `p_bt`
//! apart, and move one base pitch per mesh period `T_z`. Across the face width
//! a line shifts by `b tan(beta_b) = eps_b p_bt` along the path. In units of
//! `p_bt` the zone is `[0, eps_a] x [0, eps_b]` and line `k` is
//! `u = w + c_k(t)`, `c_k = t/T_z - eps_b + k` (`t = 0`: a line enters at the
//! corner `u = 0, w = eps_b`). A line whose face-direction extent inside the
//! zone is `dw` has length `dw b / (eps_b cos(beta_b))`, and the mean total is
//! `l_m = eps_a b / cos(beta_b)`, so `l / l_m = sum_k dw_k / (eps_a eps_b)`.
//!
//! `dw(c)` is the convolution of the indicators of `[0, eps_a]` and
//! `[-eps_b, 0]`; its Fourier transform gives the closed form
//! `l/l_m = 1 + sum_n 2 sinc(n eps_a) sinc(n eps_b) cos(2 pi n t/T_z - pi n (eps_a + eps_b))`.

use std::f64::consts::PI;

use super::{in_range, positive, GeometryError};

/// Normalised sinc, `sin(pi u) / (pi u)`, with `sinc(0) = 1`.
pub fn sinc(u: f64) -> f64 {
    if u == 0.0 {
        1.0
    } else {
        (PI * u).sin() / (PI * u)
    }
}

fn check_ratios(eps_a: f64, eps_b: f64) -> Result<(), GeometryError> {
    positive("transverse contact ratio eps_a", eps_a, 1.0, "")?;
    in_range(
        "overlap ratio eps_b",
        eps_b,
        "",
        0.0,
        false,
        f64::INFINITY,
        true,
        "[0, inf)",
    )
}

/// Closed-form harmonics of the contact-line length relative to its mean,
/// `[(a_n/k_m, c_n/k_m); n = 1..=n_harmonics]` in the series
/// `k(t) = k_m + sum [a_n cos(2 pi n t/T_z) + c_n sin(2 pi n t/T_z)]`:
/// `a_n/k_m = 2 sinc(n eps_a) sinc(n eps_b) cos(pi n (eps_a + eps_b))`,
/// `c_n/k_m = 2 sinc(n eps_a) sinc(n eps_b) sin(pi n (eps_a + eps_b))`
/// (docs/model/03-excitation.md). `eps_b = 0` is a spur mesh. Errors for `eps_a <= 0`,
/// `eps_b < 0` or non-finite ratios.
pub fn contact_line_harmonics(
    eps_a: f64,
    eps_b: f64,
    n_harmonics: usize,
) -> Result<Vec<(f64, f64)>, GeometryError> {
    check_ratios(eps_a, eps_b)?;
    Ok((1..=n_harmonics)
        .map(|n| {
            let n = n as f64;
            let amp = 2.0 * sinc(n * eps_a) * sinc(n * eps_b);
            let phase = PI * n * (eps_a + eps_b);
            (amp * phase.cos(), amp * phase.sin())
        })
        .collect())
}

/// Total contact-line length `l / l_m` at time `t_over_tz = t / T_z` from the
/// contact lines in the zone of action (module docs), summing the exact length
/// of every line segment inside the zone. Periodic in `t_over_tz` (period one).
/// For `eps_b = 0` (spur) it is the number of lines on the path `[0, eps_a)`
/// divided by `eps_a`. Errors as [`contact_line_harmonics`], or for a
/// non-finite time.
pub fn contact_line_length(eps_a: f64, eps_b: f64, t_over_tz: f64) -> Result<f64, GeometryError> {
    check_ratios(eps_a, eps_b)?;
    if !t_over_tz.is_finite() {
        return Err(GeometryError::OutOfRange {
            quantity: "time in mesh periods t/T_z",
            value: t_over_tz,
            unit: "",
            allowed: "(-inf, inf)",
            excess: f64::NAN,
        });
    }
    let s = t_over_tz.rem_euclid(1.0);
    // Lines k >= 0 cover every position c in [-eps_b, eps_a].
    let last = (eps_a + eps_b).ceil() as u64 + 1;
    if eps_b == 0.0 {
        let count = (0..=last).filter(|&k| s + (k as f64) < eps_a).count();
        return Ok(count as f64 / eps_a);
    }
    let total: f64 = (0..=last)
        .map(|k| {
            let c = s - eps_b + k as f64;
            // Face-direction extent of u = w + c inside [0, eps_a] x [0, eps_b].
            (eps_b.min(eps_a - c) - (-c).max(0.0)).max(0.0)
        })
        .sum();
    Ok(total / (eps_a * eps_b))
}

/// Contact-line length of one tooth pair `tau` mesh periods after it
/// entered the zone of action, relative to the mean total `l_m`: the line of
/// [`contact_line_length`] that entered `tau` periods ago (a trapezoid in
/// `tau`, the convolution of `[0, eps_a]` and `[0, eps_b]`, lasting
/// `eps_a + eps_b` periods; for a spur mesh the indicator of `[0, eps_a)`).
/// The lines of every pair in the zone sum to [`contact_line_length`]. Zero
/// outside the pair's engagement. The ratios are assumed checked.
pub fn pair_contact_line_length(eps_a: f64, eps_b: f64, tau: f64) -> f64 {
    if tau < 0.0 {
        return 0.0;
    }
    if eps_b == 0.0 {
        return if tau < eps_a { 1.0 / eps_a } else { 0.0 };
    }
    let c = tau - eps_b;
    (eps_b.min(eps_a - c) - (-c).max(0.0)).max(0.0) / (eps_a * eps_b)
}

#[cfg(test)]
mod tests {
    use super::super::involute::{derive, PairGeometry};
    use super::*;

    fn close(got: f64, want: f64, tol: f64) {
        assert!((got - want).abs() <= tol, "got {got}, want {want} +- {tol}");
    }

    #[test]
    fn the_pairs_in_the_zone_sum_to_the_total_contact_line() {
        // Helical (the baseline's ratios), an integer overlap ratio, and
        // spur: the pairs that entered 0, 1, 2, ... periods ago add up to
        // the direct sum of the lines, to rounding.
        for (ea, eb) in [(1.585717, 1.098462), (1.4, 2.0), (1.6, 0.0)] {
            for j in 0..200 {
                let s = j as f64 / 200.0;
                let pairs: f64 = (0..8)
                    .map(|m| pair_contact_line_length(ea, eb, s + m as f64))
                    .sum();
                close(pairs, contact_line_length(ea, eb, s).unwrap(), 1e-12);
            }
            // One pair's engagement lasts eps_a + eps_b periods.
            assert_eq!(pair_contact_line_length(ea, eb, -1e-9), 0.0);
            assert_eq!(pair_contact_line_length(ea, eb, ea + eb + 1e-9), 0.0);
            assert!(pair_contact_line_length(ea, eb, 0.5 * (ea + eb)) > 0.0);
        }
    }

    /// Discrete Fourier coefficients (mean, [(a_n, c_n)]) of `contact_line_length`
    /// from `samples` equally spaced points over one mesh period.
    fn dft(eps_a: f64, eps_b: f64, n: usize, samples: usize) -> (f64, Vec<(f64, f64)>) {
        let l: Vec<f64> = (0..samples)
            .map(|j| contact_line_length(eps_a, eps_b, j as f64 / samples as f64).unwrap())
            .collect();
        let mean = l.iter().sum::<f64>() / samples as f64;
        let coeffs = (1..=n)
            .map(|k| {
                let (mut a, mut c) = (0.0, 0.0);
                for (j, lj) in l.iter().enumerate() {
                    let arg = 2.0 * PI * (k * j) as f64 / samples as f64;
                    a += lj * arg.cos();
                    c += lj * arg.sin();
                }
                (2.0 * a / samples as f64, 2.0 * c / samples as f64)
            })
            .collect();
        (mean, coeffs)
    }

    #[test]
    fn direct_integration_matches_closed_form() {
        // The direct line sum is continuous and piecewise linear for eps_b > 0,
        // so its coefficients fall as 1/n^2; aliasing in an 8192-point DFT is
        // below ~1e-8, well inside the 1e-6 tolerance.
        for (ea, eb) in [(1.585717, 1.098462), (1.3, 0.4), (1.8, 2.35), (2.2, 0.75)] {
            let (mean, num) = dft(ea, eb, 8, 8192);
            close(mean, 1.0, 1e-6);
            let closed = contact_line_harmonics(ea, eb, 8).unwrap();
            for (k, (nc, cc)) in num.iter().zip(&closed).enumerate() {
                assert!(
                    (nc.0 - cc.0).abs() < 1e-6 && (nc.1 - cc.1).abs() < 1e-6,
                    "eps = ({ea}, {eb}), n = {}: numeric {nc:?}, closed {cc:?}",
                    k + 1
                );
            }
        }
    }

    #[test]
    fn model_section_8_harmonics() {
        // The baseline table (docs, chapter 9) lumped values (7 significant digits: +-1e-8 absolute). They
        // follow from the unrounded baseline ratios (eps_a = 1.5857165...):
        // the 7-digit 1.585717 moves c_1 by 8e-8, so use the derived values.
        let a = [
            -1.866937e-2,
            3.476807e-3,
            -7.052725e-3,
            -4.095926e-3,
            -2.545900e-4,
        ];
        let c = [
            2.858186e-2,
            7.922007e-3,
            -1.174714e-3,
            4.452940e-3,
            -1.003242e-3,
        ];
        let pair = PairGeometry::new(3e-3, [25, 40], 20.0 * PI / 180.0, 15.0 * PI / 180.0, 40e-3);
        let g = derive(&pair).unwrap();
        let (ea, eb) = (g.transverse_contact_ratio, g.overlap_ratio);
        let h = contact_line_harmonics(ea, eb, 5).unwrap();
        assert_eq!(h.len(), 5);
        for n in 0..5 {
            close(h[n].0, a[n], 1e-8);
            close(h[n].1, c[n], 1e-8);
        }
        // The baseline table (docs, chapter 9): magnitudes 0.0341, 0.0087, 0.0071, 0.0061, 0.0010 (+-5e-5).
        for (n, m) in [0.0341, 0.0087, 0.0071, 0.0061, 0.0010].iter().enumerate() {
            close(h[n].0.hypot(h[n].1), *m, 5e-5);
        }
    }

    #[test]
    fn integer_overlap_ratio_gives_constant_stiffness() {
        // sinc(n eps_b) = 0 for integer eps_b: every harmonic vanishes
        // (rounding of sin(pi n eps_b) is ~1e-15).
        for eb in [1.0, 2.0, 3.0] {
            for (a, c) in contact_line_harmonics(1.585717, eb, 10).unwrap() {
                assert!(a.abs() < 1e-12 && c.abs() < 1e-12, "eps_b = {eb}: {a}, {c}");
            }
            // The direct line sum is constant too.
            for j in 0..100 {
                let l = contact_line_length(1.585717, eb, j as f64 / 100.0).unwrap();
                close(l, 1.0, 1e-12);
            }
        }
    }

    #[test]
    fn spur_and_phase_convention() {
        // Spur eps_a = 1.6: two pairs in contact for t/T_z in [0, 0.6), one
        // pair after (hand count), l/l_m = 2/1.6 and 1/1.6.
        close(
            contact_line_length(1.6, 0.0, 0.3).unwrap(),
            2.0 / 1.6,
            1e-15,
        );
        close(
            contact_line_length(1.6, 0.0, 0.7).unwrap(),
            1.0 / 1.6,
            1e-15,
        );
        // Helical (1.3, 0.4) at t = 0: the entering line has zero length; the
        // line one pitch ahead at c = 0.6 has extent min(0.4, 0.7) - 0 = 0.4,
        // the next (c = 1.6) is outside. l/l_m = 0.4/(1.3*0.4) = 1/1.3.
        close(
            contact_line_length(1.3, 0.4, 0.0).unwrap(),
            1.0 / 1.3,
            1e-15,
        );
        // Periodic in t/T_z.
        close(
            contact_line_length(1.3, 0.4, 2.25).unwrap(),
            contact_line_length(1.3, 0.4, 0.25).unwrap(),
            1e-14,
        );
        // Closed form at the same point: 1 + sum over many harmonics tends to
        // the same value (the series converges as 1/n^2; 2000 terms: < 1e-4).
        let h = contact_line_harmonics(1.3, 0.4, 2000).unwrap();
        let series = 1.0 + h.iter().map(|(a, _)| a).sum::<f64>();
        close(series, 1.0 / 1.3, 1e-4);
    }

    #[test]
    fn rejects_bad_ratios() {
        let m = contact_line_harmonics(0.0, 1.0, 3).unwrap_err().to_string();
        assert!(m.contains("transverse contact ratio eps_a = 0"), "{m}");
        let m = contact_line_length(1.5, -0.1, 0.0).unwrap_err().to_string();
        assert!(m.contains("overlap ratio eps_b = -0.1"), "{m}");
        assert!(contact_line_length(1.5, 1.0, f64::NAN).is_err());
    }
}
