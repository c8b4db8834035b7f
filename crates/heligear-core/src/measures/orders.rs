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
use std::collections::TryReserveError;
use std::f64::consts::PI;

/// `n` values of `f(j)`, allocated fallibly.
pub(crate) fn try_collect<T>(
    n: usize,
    f: impl FnMut(usize) -> T,
) -> Result<Vec<T>, TryReserveError> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)?;
    v.extend((0..n).map(f));
    Ok(v)
}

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

    /// The plan of signals measured at mesh orders only: folded over one
    /// mesh period whatever the excitation's period, no shaft orders.
    pub(crate) fn mesh_only(&self) -> RecordPlan {
        RecordPlan {
            period: 1,
            teeth: None,
            ..*self
        }
    }

    /// Online measures of `c` channels of `L` lanes for this plan.
    pub(crate) fn stats<const L: usize>(&self, c: usize) -> RecordStats<L> {
        self.try_stats(c).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`stats`](Self::stats), its folds allocated fallibly (with per-tooth
    /// errors they span a pinion and a gear revolution).
    pub(crate) fn try_stats<const L: usize>(
        &self,
        c: usize,
    ) -> Result<RecordStats<L>, TryReserveError> {
        let (a, b) = self.folds();
        RecordStats::try_with_folds(c, self.spp * a, self.spp * b)
    }

    /// Bytes per lane of the folds of `c` channels ([`stats`](Self::stats)).
    pub(crate) fn fold_bytes(&self, c: usize) -> f64 {
        let (a, b) = self.folds();
        8.0 * c as f64 * (self.spp * (a + b)) as f64
    }

    /// Bytes of the bases ([`bases`](Self::bases)), shared by the lanes:
    /// per harmonic a cosine and a sine table of its fold, and while a
    /// basis is made, the angles of its fold (two tables more, freed after).
    pub(crate) fn bases_bytes(&self) -> f64 {
        let (a, b) = self.folds();
        let table = |periods: usize| 8.0 * (self.spp * periods) as f64;
        let kept = match self.teeth {
            Some(_) => table(a) * 6.0 + table(a) * 8.0 + table(b) * 8.0,
            None => table(a) * 6.0,
        };
        kept + 2.0 * table(a.max(b))
    }

    /// The bases of the spectral measures, when the record holds `n`
    /// samples of whole folds; `None` otherwise (the amplitudes are then 0).
    pub(crate) fn bases(&self, n: usize) -> Option<Bases> {
        self.try_bases(n).unwrap_or_else(|e| panic!("{e}"))
    }

    /// [`bases`](Self::bases), its tables allocated fallibly.
    pub(crate) fn try_bases(&self, n: usize) -> Result<Option<Bases>, TryReserveError> {
        let (a, b) = self.folds();
        let whole = self.spp >= 1
            && self.spp * self.recorded == n
            && self.recorded.is_multiple_of(a)
            && (b == 0 || self.recorded.is_multiple_of(b));
        if !whole {
            return Ok(None);
        }
        let basis = |periods: usize, ks: &[usize]| {
            FoldBasis::try_new(self.spp * periods, self.spp * self.recorded, periods, ks)
        };
        Ok(Some(Bases {
            mesh: basis(a, &[a, 2 * a, 3 * a])?,
            shaft: match self.teeth {
                Some([zp, zg]) => Some([
                    basis(zp, &[1, 2, zp - 1, zp + 1])?,
                    basis(zg, &[1, 2, zg - 1, zg + 1])?,
                ]),
                None => None,
            },
        }))
    }

    /// The amplitudes of every channel `c` and lane `l` of `stats`, as
    /// `[l][c]`. The spectral bins are summed over the folds for all
    /// channels and lanes at once (each `(c, l)` entry in the same order
    /// as alone, so the same bits for every width).
    pub(crate) fn amplitudes<const L: usize>(
        &self,
        stats: &RecordStats<L>,
        bases: Option<&Bases>,
    ) -> Vec<Vec<Amplitudes>> {
        let channels = stats.channels();
        let mut out: Vec<Vec<Amplitudes>> = (0..L)
            .map(|l| (0..channels).map(|c| stats.moments(c, l)).collect())
            .collect();
        if let Some(b) = bases {
            let m = b.mesh.amplitudes(stats.folded(), channels);
            let shaft = b.shaft.as_ref().map(|[p, g]| {
                (
                    p.amplitudes(stats.folded(), channels),
                    g.amplitudes(stats.folded2(), channels),
                )
            });
            for (l, a) in out.iter_mut().enumerate() {
                for (c, a) in a.iter_mut().enumerate() {
                    a.mesh_orders = [m[0][c][l], m[1][c][l], m[2][c][l]];
                    if let Some((p, g)) = &shaft {
                        a.shaft_orders = Some(
                            [&p[0], &p[1], &g[0], &g[1], &p[2], &p[3], &g[2], &g[3]]
                                .map(|h| h[c][l]),
                        );
                    }
                }
            }
        } else if self.teeth.is_some() {
            for a in out.iter_mut().flatten() {
                a.shaft_orders = Some([0.0; SHAFT_MEASURES]);
            }
        }
        out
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
    /// index `k j mod F` so that every angle is below `2 pi` (read from one
    /// table of `2 pi j / F`).
    cos: Vec<Vec<f64>>,
    sin: Vec<Vec<f64>>,
    /// Whether the bin exists (above 0 Hz and at most Nyquist) and its scale.
    scale: Vec<f64>,
}

impl FoldBasis {
    /// Harmonics `ks` of a fold of `fold` samples that spans `periods` mesh
    /// periods, in a record of `n` samples.
    /// Its tables are allocated fallibly (`8 F` bytes each, two per
    /// harmonic and the angles).
    fn try_new(
        fold: usize,
        n: usize,
        periods: usize,
        ks: &[usize],
    ) -> Result<Self, TryReserveError> {
        let angle = |j: usize| 2.0 * PI * j as f64 / fold as f64;
        let cos = try_collect(fold, |j| angle(j).cos())?;
        let sin = try_collect(fold, |j| angle(j).sin())?;
        // Entry `k j mod F`, advanced without a division.
        let table = |t: &[f64], k: usize| -> Result<Vec<f64>, TryReserveError> {
            let k = k % fold.max(1);
            let mut at = 0;
            try_collect(fold, |_| {
                let v = t[at];
                at += k;
                if at >= fold {
                    at -= fold;
                }
                v
            })
        };
        let recorded = n.checked_div(fold).unwrap_or(0) * periods;
        Ok(FoldBasis {
            cos: ks
                .iter()
                .map(|&k| table(&cos, k))
                .collect::<Result<_, _>>()?,
            sin: ks
                .iter()
                .map(|&k| table(&sin, k))
                .collect::<Result<_, _>>()?,
            // Bin k n / F = k (recorded / periods).
            scale: ks
                .iter()
                .map(|&k| bin_scale((k * recorded).checked_div(periods).unwrap_or(0), n))
                .collect(),
        })
    }

    /// The single-sided amplitudes of a folded record of `channels`
    /// channels (`fold[sample * channels + c]`), `[harmonic][c][l]`.
    fn amplitudes<const L: usize>(&self, fold: &[[f64; L]], channels: usize) -> Vec<Vec<[f64; L]>> {
        (0..self.scale.len())
            .map(|i| {
                if self.scale[i] == 0.0 {
                    return vec![[0.0; L]; channels];
                }
                let (mut re, mut im) = (vec![[-0.0; L]; channels], vec![[-0.0; L]; channels]);
                for ((f, &cv), &sv) in fold
                    .chunks_exact(channels.max(1))
                    .zip(&self.cos[i])
                    .zip(&self.sin[i])
                {
                    for c in 0..channels {
                        for l in 0..L {
                            re[c][l] += f[c][l] * cv;
                            im[c][l] += f[c][l] * sv;
                        }
                    }
                }
                (0..channels)
                    .map(|c| std::array::from_fn(|l| re[c][l].hypot(im[c][l]) * self.scale[i]))
                    .collect()
            })
            .collect()
    }
}

/// The single-sided scale of DFT bin `bin` of `n` samples: 0 where the bin
/// does not exist (0 Hz or above Nyquist), `1/n` at Nyquist, `2/n` else.
fn bin_scale(bin: usize, n: usize) -> f64 {
    if n == 0 || bin == 0 || bin > n / 2 {
        0.0
    } else if n.is_multiple_of(2) && bin == n / 2 {
        1.0 / n as f64
    } else {
        2.0 / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shaft-order and mesh-order bins from the folds against a direct
    /// DFT of the whole record, for tooth counts down to 1 (where the
    /// sidebands and shaft orders of a member fall on mesh orders).
    #[test]
    fn folds_give_the_dft_bins_of_the_record() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut noise = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for teeth in [[7, 5], [3, 2], [4, 1], [25, 40]] {
            let spp = 12;
            // A multiple of the hunting-tooth cycle lcm(z_p, z_g).
            let cycle = teeth[0] * teeth[1];
            let recorded = 2 * cycle;
            let plan = RecordPlan {
                spp,
                recorded,
                period: cycle,
                teeth: Some(teeth),
            };
            let n = spp * recorded;
            let a: Vec<f64> = (0..n).map(|_| noise() + 0.3).collect();
            let mut stats = plan.stats::<1>(1);
            for v in &a {
                stats.push(&[[*v]]);
            }
            let bases = plan.bases(n).expect("whole cycles");
            let got = plan.amplitudes(&stats, Some(&bases))[0][0];
            let dft = |mesh_order_num: usize, den: usize| {
                // bin = mesh order x recorded
                let bin = mesh_order_num * recorded / den;
                let (mut re, mut im) = (0.0f64, 0.0f64);
                for (j, v) in a.iter().enumerate() {
                    let t = 2.0 * PI * ((bin * j) % n) as f64 / n as f64;
                    re += v * t.cos();
                    im -= v * t.sin();
                }
                re.hypot(im) * bin_scale(bin, n)
            };
            let [zp, zg] = teeth;
            let want = [
                dft(1, zp),
                dft(2, zp),
                dft(1, zg),
                dft(2, zg),
                dft(zp - 1, zp),
                dft(zp + 1, zp),
                dft(zg - 1, zg),
                dft(zg + 1, zg),
            ];
            let shaft = got.shaft_orders.expect("shaft orders");
            let mesh = [dft(1, 1), dft(2, 1), dft(3, 1)];
            // Noise of unit size: every bin is about 1/sqrt(n); rounding of
            // sums of n terms is far below 1e-12 of that.
            let tol = 1e-12;
            for (k, (g, w)) in shaft.iter().zip(want).enumerate() {
                assert!(
                    (g - w).abs() <= tol,
                    "{teeth:?} measure {k}: {g:e} against {w:e}"
                );
            }
            for (g, w) in got.mesh_orders.iter().zip(mesh) {
                assert!((g - w).abs() <= tol, "{teeth:?} mesh: {g:e} against {w:e}");
            }
        }
    }
}
