//! Single-sided amplitude spectra (a real-input FFT: realfft on rustfft).

use realfft::RealFftPlanner;
use serde::Serialize;

/// A single-sided amplitude spectrum.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Amplitudes, in the unit of the signal.
    pub amplitude: Vec<f64>,
}

/// A real-input FFT plan and its buffers, for one size.
struct Transform {
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<realfft::num_complex::Complex<f64>>,
    scratch: Vec<realfft::num_complex::Complex<f64>>,
}

thread_local! {
    /// The plan and buffers of the last size transformed on this thread:
    /// a sweep's records of one length are planned once per thread. A new
    /// length gets a new plan from a fresh planner, and the old one is
    /// freed, so that a sweep over many record lengths (a speed sweep with
    /// `auto` steps) keeps one plan per thread, not one per length. The plan
    /// of a size does not depend on the planner's history or the thread, so
    /// neither do the bits of a spectrum.
    static TRANSFORM: std::cell::RefCell<Option<Transform>> =
        const { std::cell::RefCell::new(None) };
}

/// Single-sided amplitude spectrum of a real record of `N` samples: bins
/// `0..=N/2`, `|X_0|/N` at 0 Hz, `2|X_k|/N` elsewhere (and `|X_{N/2}|/N` at
/// Nyquist for even `N`), so that a sinusoid of amplitude `A` on an exact bin
/// reads `A`.
pub fn amplitude_spectrum(signal: &[f64]) -> Vec<f64> {
    amplitude_spectrum_bins(signal, usize::MAX)
}

/// The first `bins` bins of [`amplitude_spectrum`] (all of them when `bins`
/// exceeds `N/2 + 1`), the same bits: the whole transform is taken, and only
/// the amplitudes asked for are formed.
pub fn amplitude_spectrum_bins(signal: &[f64], bins: usize) -> Vec<f64> {
    let n = signal.len();
    if n == 0 {
        return Vec::new();
    }
    TRANSFORM.with(|t| {
        let mut t = t.borrow_mut();
        if t.as_ref().is_none_or(|t| t.fft.len() != n) {
            // The old plan and buffers go before the new ones are made.
            *t = None;
            let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
            *t = Some(Transform {
                input: fft.make_input_vec(),
                output: fft.make_output_vec(),
                scratch: fft.make_scratch_vec(),
                fft,
            });
        }
        let Transform {
            fft,
            input,
            output,
            scratch,
        } = t.as_mut().expect("made above");
        input.copy_from_slice(signal);
        fft.process_with_scratch(input, output, scratch)
            .expect("buffers made by the plan have its lengths");
        let scale = 1.0 / n as f64;
        output
            .iter()
            .take(bins)
            .enumerate()
            .map(|(k, x)| {
                let m = magnitude(x.re, x.im) * scale;
                if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                    m
                } else {
                    2.0 * m
                }
            })
            .collect()
    })
}

/// `|re + i im|`: `sqrt(re^2 + im^2)` (within an ulp of the exact value)
/// where the squares can neither overflow nor underflow, else `hypot`.
#[inline]
fn magnitude(re: f64, im: f64) -> f64 {
    let big = re.abs().max(im.abs());
    if big < 1e150 && big > 1e-150 {
        (re * re + im * im).sqrt()
    } else {
        re.hypot(im)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_on_an_exact_bin_reads_its_amplitude() {
        // 0.3 + 2 sin(2 pi 5 n/64) + 0.5 cos(2 pi 12 n/64): bins 0, 5, 12 read
        // 0.3, 2 and 0.5 to rounding (1e-12), every other bin ~0.
        let n = 64;
        let s: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                0.3 + 2.0 * (std::f64::consts::TAU * 5.0 * t).sin()
                    + 0.5 * (std::f64::consts::TAU * 12.0 * t).cos()
            })
            .collect();
        let a = amplitude_spectrum(&s);
        assert_eq!(a.len(), 33);
        assert!((a[0] - 0.3).abs() < 1e-12);
        assert!((a[5] - 2.0).abs() < 1e-12);
        assert!((a[12] - 0.5).abs() < 1e-12);
        assert!(a[7] < 1e-12);
        assert_eq!(amplitude_spectrum_bins(&s, 13), a[..13]);
        assert_eq!(amplitude_spectrum_bins(&s, 1000), a);
    }

    #[test]
    fn magnitude_is_hypot_to_an_ulp_and_safe_at_the_extremes() {
        for (re, im) in [(3.0, 4.0), (1e-3, 2e5), (-7.5, 0.0), (1.0, 1e-9)] {
            let (m, h) = (magnitude(re, im), f64::hypot(re, im));
            assert!((m - h).abs() <= h * f64::EPSILON, "{re} {im}");
        }
        assert_eq!(magnitude(3e200, 4e200), f64::hypot(3e200, 4e200));
        assert_eq!(magnitude(3e-200, 4e-200), f64::hypot(3e-200, 4e-200));
        assert_eq!(magnitude(0.0, 0.0), 0.0);
        assert!(magnitude(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn odd_lengths_and_the_nyquist_bin() {
        // 45 samples: bins 0..=22, no Nyquist bin; 10 samples of (-1)^n: the
        // Nyquist bin reads 1.
        let s: Vec<f64> = (0..45)
            .map(|i| 1.5 * (std::f64::consts::TAU * 4.0 * i as f64 / 45.0).cos())
            .collect();
        let a = amplitude_spectrum(&s);
        assert_eq!(a.len(), 23);
        assert!((a[4] - 1.5).abs() < 1e-12);
        let alt: Vec<f64> = (0..10)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let b = amplitude_spectrum(&alt);
        assert_eq!(b.len(), 6);
        assert!((b[5] - 1.0).abs() < 1e-12 && b[0] < 1e-12);
    }
}
