//! Spectral amplitudes at chosen orders from a folded record: mesh orders,
//! and with per-tooth errors the shaft orders and the sidebands of the mesh
//! frequency.
//!
//! A DFT bin whose kernel repeats every `F` samples needs only the record
//! folded over `F` samples (`fold[j] = sum_c a[c F + j]`): `n + F`
//! multiply-adds instead of an FFT. Mesh order `k` repeats every mesh
//! period; pinion shaft order `k` (frequency `k f_m / z_p`) and the
//! sidebands `f_m +- f_p` every revolution of the pinion, `z_p` mesh
//! periods; the gear's every `z_g`. So the paper's excitation folds over
//! one mesh period, and per-tooth errors fold over a pinion revolution and
//! a gear revolution.

use super::stats::RecordStats;
use super::Amplitudes;
use std::f64::consts::PI;

/// Shaft-order measures, in the order of the summary columns: pinion shaft
/// orders 1 and 2, gear shaft orders 1 and 2, then the sidebands of mesh
/// order 1 at minus and plus one pinion shaft order, and at minus and plus
/// one gear shaft order.
pub const SHAFT_MEASURES: usize = 8;

/// How a record of whole mesh periods is folded and measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct RecordPlan {
    /// Samples per mesh period.
    pub(crate) spp: usize,
    /// Recorded mesh periods.
    pub(crate) recorded: usize,
    /// Mesh periods of the excitation's period.
    pub(crate) period: usize,
    /// With per-tooth errors, `(z_p, z_g)`: shaft orders are measured.
    pub(crate) teeth: Option<[usize; 2]>,
}

impl RecordPlan {
    /// Mesh periods of the first and second folds.
    fn folds(&self) -> (usize, usize) {
        match self.teeth {
            None => (self.period.max(1), 0),
            Some([zp, zg]) => (zp, zg),
        }
    }

    /// Online measures of `C` channels of `L` lanes for this plan.
    pub(crate) fn stats<const C: usize, const L: usize>(&self) -> RecordStats<C, L> {
        let (a, b) = self.folds();
        RecordStats::with_folds(self.spp * a, self.spp * b)
    }

    /// The bases of the spectral measures, when the record holds `n`
    /// samples of whole folds; `None` otherwise (the amplitudes are then 0).
    pub(crate) fn bases(&self, n: usize) -> Option<Bases> {
        let (a, b) = self.folds();
        let whole = self.spp >= 1
            && self.spp * self.recorded == n
            && self.recorded.is_multiple_of(a)
            && (b == 0 || self.recorded.is_multiple_of(b));
        if !whole {
            return None;
        }
        let basis = |periods: usize, ks: &[usize]| {
            FoldBasis::new(self.spp * periods, self.spp * self.recorded, periods, ks)
        };
        Some(Bases {
            mesh: basis(a, &[a, 2 * a, 3 * a]),
            shaft: self.teeth.map(|[zp, zg]| {
                [
                    basis(zp, &[1, 2, zp - 1, zp + 1]),
                    basis(zg, &[1, 2, zg - 1, zg + 1]),
                ]
            }),
        })
    }

    /// The amplitudes of channel `c`, lane `l` of `stats`.
    pub(crate) fn amplitudes<const C: usize, const L: usize>(
        &self,
        stats: &RecordStats<C, L>,
        bases: Option<&Bases>,
        c: usize,
        l: usize,
    ) -> Amplitudes {
        let mut a = stats.moments(c, l);
        if let Some(b) = bases {
            let fold = stats.fold(c, l);
            let m = b.mesh.amplitudes(&fold);
            a.mesh_orders = [m[0], m[1], m[2]];
            if let Some([p, g]) = &b.shaft {
                let p = p.amplitudes(&fold);
                let g = g.amplitudes(&stats.fold2(c, l));
                a.shaft_orders = Some([p[0], p[1], g[0], g[1], p[2], p[3], g[2], g[3]]);
            }
        } else if self.teeth.is_some() {
            a.shaft_orders = Some([0.0; SHAFT_MEASURES]);
        }
        a
    }
}

/// The bases of one plan: mesh orders 1 to 3 over the first fold, and
/// with per-tooth errors the shaft orders and sidebands over the pinion
/// and gear folds.
#[derive(Debug, Clone)]
pub(crate) struct Bases {
    mesh: FoldBasis,
    shaft: Option<[FoldBasis; 2]>,
}

/// DFT bins of a record of `n` samples whose kernels repeat every `F`
/// samples (the fold), as harmonics `k` of the fold: bin `k n / F`.
///
/// `X = sum_j fold[j] exp(-2 pi i k j / F)`. Mathematically the bins of
/// [`amplitude_spectrum`](super::spectrum::amplitude_spectrum); in floating
/// point they differ from rustfft's by rounding only (the fold adds `n / F`
/// terms and the sum `F`, so the error is below `(n / F + F) 2^-52` times
/// the mean `|a|`).
#[derive(Debug, Clone)]
pub(crate) struct FoldBasis {
    /// `cos(2 pi k j / F)` and `sin(...)` per harmonic, from the reduced
    /// index `k j mod F` so that every angle is below `2 pi`.
    cos: Vec<Vec<f64>>,
    sin: Vec<Vec<f64>>,
    /// Whether the bin exists (above 0 Hz and at most Nyquist) and its scale.
    scale: Vec<f64>,
}

impl FoldBasis {
    /// Harmonics `ks` of a fold of `fold` samples that spans `periods` mesh
    /// periods, in a record of `n` samples.
    fn new(fold: usize, n: usize, periods: usize, ks: &[usize]) -> Self {
        let table = |f: fn(f64) -> f64, k: usize| -> Vec<f64> {
            (0..fold)
                .map(|j| f(2.0 * PI * ((k * j) % fold) as f64 / fold as f64))
                .collect()
        };
        let recorded = n.checked_div(fold).unwrap_or(0) * periods;
        FoldBasis {
            cos: ks.iter().map(|&k| table(f64::cos, k)).collect(),
            sin: ks.iter().map(|&k| table(f64::sin, k)).collect(),
            scale: ks
                .iter()
                .map(|&k| {
                    // Bin k n / F = k (recorded / periods).
                    let bin = (k * recorded).checked_div(periods).unwrap_or(0);
                    if n == 0 || bin == 0 || bin > n / 2 {
                        0.0
                    } else if n.is_multiple_of(2) && bin == n / 2 {
                        1.0 / n as f64
                    } else {
                        2.0 / n as f64
                    }
                })
                .collect(),
        }
    }

    /// The single-sided amplitudes of a folded record, one per harmonic.
    fn amplitudes(&self, fold: &[f64]) -> Vec<f64> {
        (0..self.scale.len())
            .map(|i| {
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
            .collect()
    }
}
