//! Analysis of finished sweeps: jump detection along a swept parameter,
//! hysteresis between the up and down branches of a continuation sweep, the
//! inverse estimate of the pitch error from a measured vibration level, and
//! the paper's claims with computed verdicts ([`claims`]). The per-case
//! period and impact classification is a measure of one record
//! ([`crate::measures::regime`]).

pub mod calibration;
pub mod claims;
pub mod monte_carlo;
pub mod refine;
pub mod statistics;

use crate::measures::{Measure, Metrics};
use crate::study::outcome::{Branch, RunKey};
use crate::study::Study;
use crate::system::CoordinateMap;
use crate::vocab::Sig;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};

/// Jump threshold: a step departs from the local trend by more than this
/// multiple of the trend's own step (and by more than [`JUMP_MIN_RELATIVE`]
/// of the level).
pub const JUMP_FACTOR: f64 = 2.0;

/// Smallest step, relative to the mean absolute level of the sweep, that can
/// count as a jump (keeps rounding-level wiggles on flat curves out).
pub const JUMP_MIN_RELATIVE: f64 = 0.05;

/// A step change between neighbouring cases of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Step {
    /// Index of the first case of the step (the step is `i -> i + 1`).
    pub index: usize,
    /// Parameter values at both ends.
    pub x: [f64; 2],
    /// Response values at both ends.
    pub y: [f64; 2],
    /// The step `y[1] - y[0]`.
    pub increment: f64,
    /// The step the local trend predicts (median slope of up to two
    /// neighbouring steps each side, times the parameter step).
    pub expected: f64,
    /// Whether the step is steep: it breaks the local trend (the
    /// criterion of [`steps`]). A steep step is a candidate; whether it is
    /// a jump is [`Jump::kind`]'s verdict.
    pub jump: bool,
}

/// Steps of `y` along `x` with steepness flags. Criterion: step `i` is steep when
/// `|dy_i - e_i| > JUMP_FACTOR * |e_i|` and `|dy_i - e_i| > JUMP_MIN_RELATIVE * mean|y|`,
/// where `e_i` is the step the median slope of the neighbouring steps (up to
/// two each side, step `i` excluded) predicts. A sweep of fewer than three
/// points has no trend and no jumps.
pub fn steps(x: &[f64], y: &[f64]) -> Vec<Step> {
    let n = x.len().min(y.len());
    if n < 2 {
        return Vec::new();
    }
    let level = y[..n].iter().map(|v| v.abs()).sum::<f64>() / n as f64;
    let slopes: Vec<f64> = (0..n - 1)
        .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
        .collect();
    (0..n - 1)
        .map(|i| {
            let mut neighbours: Vec<f64> = (i.saturating_sub(2)..(i + 3).min(n - 1))
                .filter(|&j| j != i)
                .map(|j| slopes[j])
                .collect();
            let dx = x[i + 1] - x[i];
            let dy = y[i + 1] - y[i];
            let (expected, jump) = if neighbours.is_empty() {
                (dy, false)
            } else {
                neighbours.sort_by(f64::total_cmp);
                let m = neighbours.len();
                let median = if !m.is_multiple_of(2) {
                    neighbours[m / 2]
                } else {
                    0.5 * (neighbours[m / 2 - 1] + neighbours[m / 2])
                };
                let e = median * dx;
                let dev = (dy - e).abs();
                (
                    e,
                    dev > JUMP_FACTOR * e.abs() && dev > JUMP_MIN_RELATIVE * level,
                )
            };
            Step {
                index: i,
                x: [x[i], x[i + 1]],
                y: [y[i], y[i + 1]],
                increment: dy,
                expected,
                jump,
            }
        })
        .collect()
}

/// Relative difference above which up and down branches count as different.
pub const HYSTERESIS_TOLERANCE: f64 = 0.02;

/// A parameter range where the up and down branches of a continuation sweep disagree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HysteresisBand {
    /// First and last parameter value of the band.
    pub x: [f64; 2],
    /// Largest relative difference `|up - down| / max(|up|, |down|)` in the band.
    pub max_relative_difference: f64,
}

/// Bands where `up` and `down` (both sampled at the same `x`, ascending)
/// differ by more than [`HYSTERESIS_TOLERANCE`] relative.
pub fn hysteresis_bands(x: &[f64], up: &[f64], down: &[f64]) -> Vec<HysteresisBand> {
    let mut bands: Vec<HysteresisBand> = Vec::new();
    let mut open = false;
    for i in 0..x.len().min(up.len()).min(down.len()) {
        let scale = up[i].abs().max(down[i].abs());
        let d = if scale > 0.0 {
            (up[i] - down[i]).abs() / scale
        } else {
            0.0
        };
        if d > HYSTERESIS_TOLERANCE {
            if open {
                let b = bands.last_mut().unwrap();
                b.x[1] = x[i];
                b.max_relative_difference = b.max_relative_difference.max(d);
            } else {
                bands.push(HysteresisBand {
                    x: [x[i], x[i]],
                    max_relative_difference: d,
                });
                open = true;
            }
        } else {
            open = false;
        }
    }
    bands
}

/// Summary columns checked for jumps and hysteresis after a sweep of a
/// study of `map`: the first mesh's torsional channel's RMS and
/// mesh-order-1 amplitude, `torsional_rms_g` and `torsional_mesh1_g`
/// (`delta_pp_rms` and `delta_pp_mesh1` in the dimensionless form).
pub fn sweep_columns(map: &CoordinateMap) -> [String; 2] {
    [Measure::Rms, Measure::Mesh1].map(|m| m.column(map, map.torsional(0)))
}

/// What a steep step is: a jump of the response, or a steep stretch of a
/// smooth curve sampled coarsely (the flank of a linear resonance).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JumpKind {
    /// The step is a jump: the up and down branches of a continuation
    /// coexist there, or the step stays steep when the interval is bisected.
    Jump,
    /// The step is steep on the sweep's grid but is not shown to be a jump.
    Steep,
}

impl JumpKind {
    /// The name `jumps.csv` writes (`jump`, `steep`).
    pub fn name(self) -> &'static str {
        match self {
            JumpKind::Jump => "jump",
            JumpKind::Steep => "steep",
        }
    }
}

/// What a step's [`JumpKind`] rests on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Basis {
    /// The step touches a hysteresis band of its column: the up and down
    /// branches of the continuation coexist there.
    Coexisting,
    /// The interval was bisected [`refine::LEVELS`] times
    /// ([`refine::refine_jumps`]).
    Refined,
    /// Neither: the step was not refined (beyond [`refine::MAX_CHAINS`],
    /// a refinement case failed, or the parameter cannot be bisected), and
    /// it stays `steep`.
    NotRefined,
}

impl Basis {
    /// The name `jumps.csv` writes.
    pub fn name(self) -> &'static str {
        match self {
            Basis::Coexisting => "coexisting",
            Basis::Refined => "refined",
            Basis::NotRefined => "not_refined",
        }
    }
}

/// The evidence of a step's bisection ([`refine`]): the bracket it ended
/// on and what of the step is left in it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Refinement {
    /// The parameter values of the last bracket.
    pub x: [f64; 2],
    /// The response at both ends of the last bracket.
    pub y: [f64; 2],
    /// Bisections done (fewer than [`refine::LEVELS`] when the
    /// refinement stopped short).
    pub levels: usize,
    /// `|y[1] - y[0]|` over the step between the refinement's own runs at
    /// the step's two ends.
    pub remaining_fraction: f64,
}

/// A steep step along a swept parameter of a finished sweep, with its
/// verdict: a jump, or only steep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Jump {
    /// The swept path the step is along.
    pub parameter: String,
    /// The continuation branch, when there is one.
    pub branch: Option<Branch>,
    /// The other swept values of the curve, `path=value` separated by spaces.
    pub others: String,
    /// The summary column.
    pub column: String,
    /// The step.
    pub step: Step,
    /// Whether the step is a jump or only steep.
    pub kind: JumpKind,
    /// What the kind rests on.
    pub basis: Basis,
    /// The bisection's evidence, when the step was refined.
    pub refinement: Option<Refinement>,
}

/// A hysteresis band of a continuation sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// The continued path.
    pub parameter: String,
    /// The other swept values of the curve.
    pub others: String,
    /// The summary column.
    pub column: String,
    /// The band.
    pub band: HysteresisBand,
}

/// The other swept values of a case along path `k`, as [`Jump::others`]
/// writes them.
pub(crate) fn others_label(paths: &[String], values: &[Option<f64>], k: usize) -> String {
    paths
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != k)
        .map(|(i, p)| format!("{p}={}", values[i].map_or("?".into(), |v| v.to_string())))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Steep steps along each swept parameter and, for a continuation,
/// hysteresis bands between its branches, from the metrics of the finished
/// runs (runs that failed are left out). Curves are the runs that share the
/// other swept values and the branch, ordered by the parameter. A Monte
/// Carlo study has none: its samples' drawn inputs are not a parameter
/// swept in order.
///
/// A step of a continuation that touches a band of its column (an end
/// inside the band: the branches coexist there) is a `jump`
/// ([`Basis::Coexisting`]); every other steep step is `steep` and
/// [`Basis::NotRefined`] until [`refine::refine_jumps`] bisects it.
pub fn sweep_analysis(
    study: &Study,
    metrics: &BTreeMap<RunKey, Metrics>,
) -> (Vec<Jump>, Vec<Band>) {
    let (mut jumps, mut bands) = (Vec::new(), Vec::new());
    if study.monte_carlo.is_some() {
        return (jumps, bands);
    }
    let paths = &study.sweep_paths;
    let columns = sweep_columns(&study.map());
    // Per run: its swept values (as numbers) and the checked metrics.
    struct Row {
        values: Vec<Option<f64>>,
        branch: Option<Branch>,
        metrics: [f64; 2],
    }
    let rows: Vec<Row> = metrics
        .iter()
        .map(|(key, m)| Row {
            values: study
                .case_values(key.case)
                .iter()
                .map(|v| v.number)
                .collect(),
            branch: key.branch,
            metrics: std::array::from_fn(|c| m.get(&columns[c]).unwrap_or(f64::NAN)),
        })
        .collect();
    for (k, path) in paths.iter().enumerate() {
        // Group by the other swept values and the branch (in the order of
        // their text: `down` before `up`); order by this one.
        let mut groups: BTreeMap<(String, &str), Vec<&Row>> = BTreeMap::new();
        for r in &rows {
            if r.values[k].is_none() {
                continue;
            }
            let others = others_label(paths, &r.values, k);
            let branch = r.branch.map_or("", Branch::name);
            groups.entry((others, branch)).or_default().push(r);
        }
        for ((others, branch), g) in groups.iter_mut() {
            g.sort_by(|a, b| a.values[k].unwrap().total_cmp(&b.values[k].unwrap()));
            let x: Vec<f64> = g.iter().map(|r| r.values[k].unwrap()).collect();
            for (c, column) in columns.iter().enumerate() {
                let y: Vec<f64> = g.iter().map(|r| r.metrics[c]).collect();
                for step in steps(&x, &y).into_iter().filter(|s| s.jump) {
                    jumps.push(Jump {
                        parameter: path.clone(),
                        branch: Branch::from_name(branch),
                        others: others.clone(),
                        column: column.to_string(),
                        step,
                        kind: JumpKind::Steep,
                        basis: Basis::NotRefined,
                        refinement: None,
                    });
                }
            }
        }
        if study
            .continuation
            .as_ref()
            .is_some_and(|c| &c.parameter == path)
        {
            let others: BTreeSet<&String> = groups.keys().map(|(o, _)| o).collect();
            for o in others {
                let (Some(up), Some(down)) = (
                    groups.get(&(o.clone(), Branch::Up.name())),
                    groups.get(&(o.clone(), Branch::Down.name())),
                ) else {
                    continue;
                };
                let x: Vec<f64> = up.iter().map(|r| r.values[k].unwrap()).collect();
                let xd: Vec<f64> = down.iter().map(|r| r.values[k].unwrap()).collect();
                if x != xd {
                    continue;
                }
                for (c, column) in columns.iter().enumerate() {
                    let yu: Vec<f64> = up.iter().map(|r| r.metrics[c]).collect();
                    let yd: Vec<f64> = down.iter().map(|r| r.metrics[c]).collect();
                    for band in hysteresis_bands(&x, &yu, &yd) {
                        bands.push(Band {
                            parameter: path.clone(),
                            others: o.clone(),
                            column: column.to_string(),
                            band,
                        });
                    }
                }
            }
        }
    }
    for j in &mut jumps {
        let coexisting = bands.iter().any(|b| {
            b.parameter == j.parameter
                && b.others == j.others
                && b.column == j.column
                && j.step
                    .x
                    .iter()
                    .any(|&x| b.band.x[0] <= x && x <= b.band.x[1])
        });
        if coexisting {
            j.kind = JumpKind::Jump;
            j.basis = Basis::Coexisting;
        }
    }
    (jumps, bands)
}

/// Result of inverting the amplitude-error relation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Estimated pitch-error amplitude (piecewise-linear inverse interpolation
    /// between the simulated points), um.
    pub amplitude_um: f64,
    /// Estimate from the least-squares line through the points, um.
    pub linear_fit_amplitude_um: f64,
    /// One-sigma uncertainty of the estimate, um: the calibration (inverse
    /// regression) prediction error of the line, `s/|slope| sqrt(1 + 1/n +
    /// (e - mean e)^2 / Sxx)`, plus the gap between interpolation and line.
    pub uncertainty_um: f64,
    /// Slope of the line, measured unit per um.
    pub slope_per_um: f64,
    /// Residual standard deviation of the line, measured unit.
    pub residual: f64,
    /// Points used `(amplitude um, response)`.
    pub points: Vec<(f64, f64)>,
}

/// Why an estimate was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EstimateError {
    /// Too few distinct error amplitudes.
    #[error("the sweep has {0} distinct pitch-error amplitudes; at least 3 are needed to fit the relation")]
    TooFewPoints(usize),
    /// The response does not rise monotonically with the error.
    #[error("the response is not monotonic in the pitch error: it falls from {} to {} g between {} and {} um, so a level does not determine one error", Sig(*y0), Sig(*y1), Sig(*e0), Sig(*e1))]
    NotMonotonic {
        /// Amplitudes at both ends of the falling step, um.
        e0: f64,
        /// End amplitude, um.
        e1: f64,
        /// Responses at both ends.
        y0: f64,
        /// End response.
        y1: f64,
    },
    /// The measurement is outside the simulated range.
    #[error("{}", out_of_range(*measured, *lo, *hi, *smallest_error))]
    OutOfRange {
        /// The measurement.
        measured: f64,
        /// Lowest simulated response.
        lo: f64,
        /// Highest simulated response.
        hi: f64,
        /// The smallest swept pitch-error amplitude, um.
        smallest_error: f64,
    },
}

/// The message of a level outside the simulated range, with the advice
/// that can help: below the lowest level (the response at the smallest
/// error) no error explains it; above the highest, a larger one might.
fn out_of_range(measured: f64, lo: f64, hi: f64, smallest_error: f64) -> String {
    let range = format!("the swept range {} to {} g", Sig(lo), Sig(hi));
    if measured < lo && smallest_error > 0.0 {
        format!(
            "the measured level {} g is below {range}: the smallest swept pitch error ({} um) already gives more; sweep smaller errors, down to a scale of 0",
            Sig(measured),
            Sig(smallest_error)
        )
    } else if measured < lo {
        format!(
            "the measured level {} g is below {range}: even with no pitch error the mesh stiffness variation gives more, so no pitch error explains it; check the channel, the measure and the units of the measurement",
            Sig(measured)
        )
    } else {
        format!(
            "the measured level {} g is above {range}; extend the sweep of the pitch error to larger scales",
            Sig(measured)
        )
    }
}

/// Inverts `response(amplitude)` at `measured`. `points` are
/// `(pitch-error amplitude um, response)` in any order. The level must be
/// crossed exactly once, on a rising stretch of the relation: the estimate
/// interpolates on that step, and the line is fitted over the whole rising
/// run that contains it. A level the relation reaches more than once (where
/// it is not monotonic) or never is refused.
pub fn estimate_error(points: &[(f64, f64)], measured: f64) -> Result<Estimate, EstimateError> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(e, y)| e.is_finite() && y.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.dedup_by(|a, b| a.0 == b.0);
    if p.len() < 3 {
        return Err(EstimateError::TooFewPoints(p.len()));
    }
    let lo = p.iter().map(|q| q.1).fold(f64::INFINITY, f64::min);
    let hi = p.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max);
    if !(measured >= lo && measured <= hi) {
        let smallest_error = p[0].0;
        return Err(EstimateError::OutOfRange {
            measured,
            lo,
            hi,
            smallest_error,
        });
    }
    let crossings: Vec<usize> = (0..p.len() - 1)
        .filter(|&i| {
            let (a, b) = (p[i].1, p[i + 1].1);
            measured >= a.min(b) && measured <= a.max(b) && !(i > 0 && measured == a)
        })
        .collect();
    let falling = |i: usize| p[i + 1].1 <= p[i].1;
    if crossings.len() != 1 || falling(crossings[0]) {
        let w = (0..p.len() - 1).find(|&i| falling(i)).unwrap_or(0);
        return Err(EstimateError::NotMonotonic {
            e0: p[w].0,
            e1: p[w + 1].0,
            y0: p[w].1,
            y1: p[w + 1].1,
        });
    }
    let k = crossings[0];
    // The rising run around step k.
    let mut first = k;
    while first > 0 && !falling(first - 1) {
        first -= 1;
    }
    let mut last = k + 1;
    while last + 1 < p.len() && !falling(last) {
        last += 1;
    }
    let run = &p[first..=last];
    let (a, b) = (p[k], p[k + 1]);
    let interp = a.0 + (measured - a.1) * (b.0 - a.0) / (b.1 - a.1);
    let n = run.len() as f64;
    let me = run.iter().map(|q| q.0).sum::<f64>() / n;
    let my = run.iter().map(|q| q.1).sum::<f64>() / n;
    let sxx = run.iter().map(|q| (q.0 - me).powi(2)).sum::<f64>();
    let sxy = run.iter().map(|q| (q.0 - me) * (q.1 - my)).sum::<f64>();
    let slope = sxy / sxx;
    let intercept = my - slope * me;
    let residual = if run.len() > 2 {
        (run.iter()
            .map(|q| (q.1 - intercept - slope * q.0).powi(2))
            .sum::<f64>()
            / (n - 2.0))
            .sqrt()
    } else {
        0.0
    };
    let fit = (measured - intercept) / slope;
    let calib = residual / slope.abs() * (1.0 + 1.0 / n + (fit - me).powi(2) / sxx).sqrt();
    Ok(Estimate {
        amplitude_um: interp,
        linear_fit_amplitude_um: fit,
        uncertainty_um: calib + (fit - interp).abs(),
        slope_per_um: slope,
        residual,
        points: run.to_vec(),
    })
}

/// Single-sided amplitude of a uniformly sampled signal at frequency `f_hz`,
/// over the largest whole number of periods of `f_hz` in the record (a DFT at
/// exactly that frequency, exact for a sinusoid on whole periods).
/// Returns `None` when the record holds less than one period or the sampling
/// is not uniform to 1e-6.
pub fn amplitude_at(time: &[f64], signal: &[f64], f_hz: f64) -> Option<f64> {
    let n = time.len().min(signal.len());
    if n < 4 || f_hz <= 0.0 {
        return None;
    }
    let dt = (time[n - 1] - time[0]) / (n - 1) as f64;
    if dt <= 0.0
        || time
            .windows(2)
            .any(|w| ((w[1] - w[0]) / dt - 1.0).abs() > 1e-6)
    {
        return None;
    }
    let periods = ((n as f64 * dt) * f_hz).floor();
    if periods < 1.0 {
        return None;
    }
    let m = ((periods / f_hz) / dt).round() as usize;
    let m = m.min(n);
    let mean = signal[..m].iter().sum::<f64>() / m as f64;
    let w = std::f64::consts::TAU * f_hz;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in signal[..m].iter().enumerate() {
        let t = k as f64 * dt;
        re += (v - mean) * (w * t).cos();
        im -= (v - mean) * (w * t).sin();
    }
    Some(2.0 * re.hypot(im) / m as f64)
}

/// The strongest tone of a uniformly sampled record between `lo_hz` and
/// `hi_hz`: its frequency, Hz, and its Hann-windowed DFT magnitude (in the
/// signal's unit, for comparing tones of one record): the largest Hann-windowed DFT
/// amplitude on a grid of a quarter of the record's resolution, refined by
/// a parabola through its neighbours (a tone is found to a small fraction
/// of `1 / T`). `None` for fewer than 16 samples, or fewer than three bins
/// of that grid in the band below the Nyquist frequency (a record sampled
/// at less than about twice `lo_hz`). Time and memory grow as n log n and
/// 64 n bytes; a record's length has no other limit.
pub fn strongest_tone(time: &[f64], signal: &[f64], lo_hz: f64, hi_hz: f64) -> Option<(f64, f64)> {
    let n = time.len().min(signal.len());
    if n < 16 || !(lo_hz > 0.0 && hi_hz > lo_hz) {
        return None;
    }
    let dt = (time[n - 1] - time[0]) / (n - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        return None;
    }
    // One real FFT of the windowed record zero-padded to a power of two of
    // at least 4 n samples: its bins are the DFT on a grid of a quarter of
    // the resolution 1 / (n dt) or finer, at O(n log n) (a 30 s record at
    // 10 kHz takes milliseconds).
    let m = (4 * n).next_power_of_two();
    let df = 1.0 / (m as f64 * dt);
    let first = (lo_hz / df).ceil();
    let last = (hi_hz / df).floor().min((m / 2) as f64);
    if last < first + 2.0 {
        return None;
    }
    let (first, last) = (first as usize, last as usize);
    let mean = signal[..n].iter().sum::<f64>() / n as f64;
    let fft = realfft::RealFftPlanner::<f64>::new().plan_fft_forward(m);
    let mut input = fft.make_input_vec();
    for (k, x) in input.iter_mut().take(n).enumerate() {
        let hann = 0.5 - 0.5 * (std::f64::consts::TAU * k as f64 / (n - 1) as f64).cos();
        *x = hann * (signal[k] - mean);
    }
    let mut output = fft.make_output_vec();
    fft.process(&mut input, &mut output).ok()?;
    let values: Vec<f64> = output[first..=last].iter().map(|c| c.norm()).collect();
    let (j, _) = values
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    let f = (first + j) as f64 * df;
    let peak = values[j] / (0.25 * n as f64);
    if j == 0 || j == values.len() - 1 {
        return Some((f, peak));
    }
    let (a, b, c) = (values[j - 1], values[j], values[j + 1]);
    let denom = a - 2.0 * b + c;
    let shift = if denom != 0.0 {
        0.5 * (a - c) / denom
    } else {
        0.0
    };
    Some((f + shift.clamp(-0.5, 0.5) * df, peak))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_that_breaks_a_linear_trend_is_a_jump_and_the_trend_is_not() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [1.0, 2.0, 3.0, 9.0, 10.0, 11.0, 12.0];
        let s = steps(&x, &y);
        let jumps: Vec<usize> = s.iter().filter(|s| s.jump).map(|s| s.index).collect();
        assert_eq!(jumps, [2]);
        let linear: Vec<f64> = x.iter().map(|v| 2.0 * v + 1.0).collect();
        assert!(steps(&x, &linear).iter().all(|s| !s.jump));
    }

    #[test]
    fn estimate_inverts_a_known_relation_and_refuses_outside_it() {
        // y = 0.5 + 0.2 e: measured 1.5 -> e = 5 exactly.
        let p: Vec<(f64, f64)> = [0.0, 2.0, 4.0, 6.0, 8.0]
            .iter()
            .map(|&e| (e, 0.5 + 0.2 * e))
            .collect();
        let est = estimate_error(&p, 1.5).unwrap();
        assert!((est.amplitude_um - 5.0).abs() < 1e-12 && est.uncertainty_um < 1e-9);
        assert!(matches!(
            estimate_error(&p, 3.0),
            Err(EstimateError::OutOfRange { .. })
        ));
        // 0.9 is reached twice (falling from 1.0 to 0.8, rising to 1.5): refused;
        // 1.2 only on the rising step: estimated there.
        let bent = [(0.0, 1.0), (1.0, 0.8), (2.0, 1.5), (3.0, 2.2)];
        assert!(matches!(
            estimate_error(&bent, 0.9),
            Err(EstimateError::NotMonotonic { .. })
        ));
        let e = estimate_error(&bent, 1.2).unwrap();
        assert!((e.amplitude_um - (1.0 + 0.4 / 0.7)).abs() < 1e-12);
    }

    #[test]
    fn amplitude_at_reads_a_sinusoid_on_whole_periods() {
        // 3 sin(2 pi 50 t) + 1 sampled at 10 kHz over 0.0517 s: 2.585 periods
        // of 50 Hz, the DFT over the 2 whole ones reads 3 to rounding.
        let t: Vec<f64> = (0..517).map(|k| k as f64 * 1e-4).collect();
        let s: Vec<f64> = t
            .iter()
            .map(|t| 1.0 + 3.0 * (std::f64::consts::TAU * 50.0 * t).sin())
            .collect();
        assert!((amplitude_at(&t, &s, 50.0).unwrap() - 3.0).abs() < 1e-9);
    }

    #[test]
    fn hysteresis_bands_cover_the_disagreeing_range() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let up = [1.0, 2.0, 5.0, 6.0, 1.0];
        let down = [1.0, 2.0, 2.5, 3.0, 1.0];
        let b = hysteresis_bands(&x, &up, &down);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].x, [3.0, 4.0]);
        assert!(hysteresis_bands(&x, &up, &up).is_empty());
    }

    #[test]
    fn the_strongest_tone_is_found_to_a_fraction_of_the_resolution() {
        // 200 periods of 625 Hz sampled at 64 per period, with a weaker
        // second harmonic and an offset: found within 0.05 / T.
        let f0 = 625.0;
        let dt = 1.0 / (64.0 * f0);
        let t: Vec<f64> = (0..12_800).map(|k| k as f64 * dt).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&t| {
                3.0 + (std::f64::consts::TAU * f0 * 1.003 * t).sin()
                    + 0.4 * (std::f64::consts::TAU * 2.0 * f0 * t).cos()
            })
            .collect();
        let (f, amp) = strongest_tone(&t, &a, 0.6 * f0, 1.6 * f0).unwrap();
        // The Hann window's coherent gain is 1/2: a unit sine reads about 1.
        assert!((amp - 1.0).abs() < 0.1, "{amp}");
        let resolution = 1.0 / (t.len() as f64 * dt);
        assert!((f - 1.003 * f0).abs() < 0.05 * resolution, "{f}");
    }

    #[test]
    fn a_long_finely_sampled_record_is_resolved_and_a_coarse_one_refused() {
        // 30 s at 10 kHz (300,000 samples): a tone at 625.37 Hz with noise
        // of ten times its amplitude spread over the band is found within
        // 0.05 / T. The grid of quarter resolutions of that record has
        // 384,000 points in 0.3..3.5 x 625 Hz, past the old DFT's cap.
        let dt = 1e-4;
        let n = 300_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let mut seed = 1u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a: Vec<f64> = t
            .iter()
            .map(|&t| 0.5 * (std::f64::consts::TAU * 625.37 * t).sin() + 10.0 * noise())
            .collect();
        let (f, amp) = strongest_tone(&t, &a, 0.3 * 625.0, 3.5 * 625.0).unwrap();
        assert!((f - 625.37).abs() < 0.05 / 30.0, "{f}");
        assert!((amp - 0.5).abs() < 0.05, "{amp}");
        // Sampled at 300 Hz, the band from 187.5 Hz lies above Nyquist.
        let t: Vec<f64> = (0..3000).map(|k| k as f64 / 300.0).collect();
        let a: Vec<f64> = t
            .iter()
            .map(|&t| (std::f64::consts::TAU * 100.0 * t).sin())
            .collect();
        assert_eq!(strongest_tone(&t, &a, 187.5, 2187.5), None);
        assert!(strongest_tone(&t, &a, 50.0, 140.0).is_some());
    }
}
