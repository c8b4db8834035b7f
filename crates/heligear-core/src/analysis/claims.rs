//! The claims of the paper (docs/model/09-baseline-and-validation.md), each checked against a
//! finished pitch-error study with a verdict computed from the numbers.

use super::{estimate_error, steps, Step};
use crate::measures::{BearingMetrics, Dynamics, Impact, Periodicity};
use crate::system::CoordinateMap;
use crate::vocab::Form;
use crate::{Case, Simulation, STANDARD_GRAVITY};
use serde::Serialize;

/// The paper's validation table, g, in the order of the pair's channels
/// ([`pair_channels`]): `[pinion_y, gear_y, pinion_z, gear_z, torsional]`.
pub const PAPER_EXPERIMENT_G: [f64; 5] = [0.0066, 0.0061, 0.0163, 0.0149, 0.0579];
/// The paper's model values, g, same order.
pub const PAPER_MODEL_G: [f64; 5] = [0.0070, 0.0067, 0.0170, 0.0161, 0.0640];

/// Where the paper's claims find the pair's channels among a point's.
struct PairIndex {
    torsional: usize,
    transverse: [usize; 2],
    axial: [usize; 2],
}

impl PairIndex {
    fn new() -> Self {
        let names = pair_channels();
        let at = |n: &str| names.iter().position(|c| c == n).expect("a pair channel");
        PairIndex {
            torsional: at("torsional"),
            transverse: [at("pinion_y"), at("gear_y")],
            axial: [at("pinion_z"), at("gear_z")],
        }
    }
}

/// The names of the pair's channels, the paper's table's order.
pub fn pair_channels() -> Vec<String> {
    CoordinateMap::of_pair(Form::Physical)
        .channels
        .into_iter()
        .map(|c| c.name)
        .collect()
}

/// Torsional over the largest other channel from which "orders of magnitude" holds.
pub const ORDERS_OF_MAGNITUDE_RATIO: f64 = 10.0;
/// Spread of equal-step increments (max/min - 1) still "nearly equal".
pub const NEARLY_EQUAL_SPREAD: f64 = 0.2;
/// First increment over the median of the later ones that counts as disproportionate.
pub const DISPROPORTIONATE_RATIO: f64 = 1.5;
/// Leave-one-out error of the inverse estimate, relative, that still "holds".
pub const INVERSE_TOLERANCE: f64 = 0.1;
/// Factor within which heligear's level of a channel must lie of the paper's
/// model and experiment values (above or below) for the validation table's
/// absolute levels to "hold".
pub const LEVEL_FACTOR: f64 = 2.0;

/// One case of a pitch-error study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalePoint {
    /// Error scale (0 = perfect gears).
    pub scale: f64,
    /// Pitch-error amplitude after scaling, um.
    pub amplitude_um: f64,
    /// RMS per channel of the map, g, in its order.
    pub rms_g: Vec<f64>,
    /// Spectral amplitude at mesh order 1 per channel, g.
    pub mesh1_g: Vec<f64>,
    /// Whether mesh order 1 is the largest non-zero-frequency line of each channel's spectrum.
    pub mesh1_dominant: Vec<bool>,
    /// Periodicity of the response.
    pub periodicity: Periodicity,
    /// Contact regime.
    pub impact: Impact,
    /// The dynamic factor, the DTE and the bearing forces (the summary's
    /// `kv_*`, `dte_*`, `static_te_um` and `*_bearing_*_n`); `None` in the
    /// dimensionless form, whose units are not these.
    pub dynamics: Option<PointDynamics>,
}

/// What a gear designer reads of one case: the dynamic factor beside ISO
/// 6336-1's, the dynamic transmission error, and the dynamic bearing
/// forces, in the summary's units (um, N).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointDynamics {
    /// Largest contact force over the static normal force.
    pub kv_peak: f64,
    /// RMS contact force over the static normal force.
    pub kv_rms: f64,
    /// ISO 6336-1 method B `K_v` at the case's speed, `None` without the
    /// geometric form.
    pub kv_iso6336: Option<f64>,
    /// RMS of the DTE, um.
    pub dte_rms_um: f64,
    /// Peak-to-peak of the DTE, um.
    pub dte_pp_um: f64,
    /// The DTE at mesh order 1, um.
    pub dte_mesh1_um: f64,
    /// The static transmission error under load, um.
    pub static_te_um: f64,
    /// RMS of the fluctuating support forces, N, in the order of the map's
    /// supports (pinion y, gear y, pinion z, gear z for the pair).
    pub bearing_rms_n: Vec<f64>,
    /// `max |F - mean|` of the support forces, N, same order.
    pub bearing_peak_n: Vec<f64>,
    /// The support forces at mesh order 1, N, same order.
    pub bearing_mesh1_n: Vec<f64>,
}

impl PointDynamics {
    /// The engineering view of `d` and the bearings `b`, with the ISO `K_v`
    /// of the case when `d` has none; `None` in the dimensionless form.
    pub fn of(form: Form, d: &Dynamics, b: &[BearingMetrics], iso_kv: Option<f64>) -> Option<Self> {
        (form == Form::Physical).then(|| PointDynamics {
            kv_peak: d.kv_peak,
            kv_rms: d.kv_rms,
            kv_iso6336: d.kv_iso6336.or(iso_kv),
            dte_rms_um: d.dte_rms,
            dte_pp_um: d.dte_pp,
            dte_mesh1_um: d.dte_mesh[0],
            static_te_um: d.static_te,
            bearing_rms_n: b.iter().map(|b| b.rms_n).collect(),
            bearing_peak_n: b.iter().map(|b| b.peak_n).collect(),
            bearing_mesh1_n: b.iter().map(|b| b.mesh_n[0]).collect(),
        })
    }
}

impl ScalePoint {
    /// The point of one finished case of the study, whose ISO 6336-1 `K_v`
    /// is `iso_kv` ([`Study::iso_dynamic_factor`](crate::Study::iso_dynamic_factor)).
    pub fn of(case: &Case, sim: &Simulation, iso_kv: Option<f64>) -> Self {
        let channels = sim.map.channels.len();
        let mut rms = vec![0.0; channels];
        let mut mesh1 = vec![0.0; channels];
        let mut dom = vec![false; channels];
        for ch in 0..channels {
            let c = ch;
            let a = sim.amplitudes(ch);
            rms[c] = a.rms / STANDARD_GRAVITY;
            mesh1[c] = a.mesh_orders[0] / STANDARD_GRAVITY;
            let spec = sim.spectrum(ch);
            let k1 = sim.recorded_mesh_periods;
            let max_other = spec
                .amplitude
                .iter()
                .enumerate()
                .skip(1)
                .filter(|(k, _)| *k != k1)
                .map(|(_, v)| *v)
                .fold(0.0, f64::max);
            dom[c] = spec.amplitude.get(k1).is_some_and(|v| *v >= max_other);
        }
        let regime = sim.regime();
        ScalePoint {
            scale: case
                .value("pitch_error.scale")
                .and_then(|v| v.number)
                .unwrap_or(f64::NAN),
            amplitude_um: case.pair.excitation.pitch_error.amplitude * 1e6,
            rms_g: rms,
            mesh1_g: mesh1,
            mesh1_dominant: dom,
            periodicity: regime.periodicity,
            impact: regime.impact,
            dynamics: {
                let (d, b) = sim.dynamics();
                PointDynamics::of(sim.form(), &d[0], &b, iso_kv)
            },
        }
    }
}

/// What a pitch-error study's report computes (`report.json`): the points
/// in scale order, the claims with their verdicts, and the torsional steps
/// between successive scales from scale 1 on (mesh order 1 and RMS).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Findings {
    /// The finished cases, by scale.
    pub points: Vec<ScalePoint>,
    /// The paper's claims with their verdicts.
    pub claims: Vec<Claim>,
    /// Steps of the torsional mesh-order-1 amplitude.
    pub steps_mesh1: Vec<Step>,
    /// Steps of the torsional RMS.
    pub steps_rms: Vec<Step>,
}

impl Findings {
    /// The findings of the points (any order; those without a finite scale
    /// are left out).
    pub fn of(points: Vec<ScalePoint>) -> Self {
        let mut points: Vec<ScalePoint> =
            points.into_iter().filter(|p| p.scale.is_finite()).collect();
        points.sort_by(|a, b| a.scale.total_cmp(&b.scale));
        let claims = paper_claims(&points);
        let from_one: Vec<ScalePoint> = points.iter().filter(|p| p.scale >= 1.0).cloned().collect();
        Findings {
            steps_mesh1: torsional_steps(&from_one, false),
            steps_rms: torsional_steps(&from_one, true),
            claims,
            points,
        }
    }
}

/// Verdict on a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// The run supports the claim.
    Holds,
    /// The run supports it only under the stated condition.
    HoldsWithCondition,
    /// The run contradicts it.
    DoesNotHold,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "holds",
            Verdict::HoldsWithCondition => "holds with a condition",
            Verdict::DoesNotHold => "does not hold",
        })
    }
}

/// A claim with its evidence and verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short identifier.
    pub id: &'static str,
    /// The paper's claim, paraphrased (with the amplitude measure checked).
    pub claim: String,
    /// What the run measured.
    pub evidence: String,
    /// The verdict.
    pub verdict: Verdict,
}

/// Increments of the torsional amplitude between successive scales, with jumps flagged.
pub fn torsional_steps(points: &[ScalePoint], rms: bool) -> Vec<Step> {
    let t = PairIndex::new().torsional;
    let x: Vec<f64> = points.iter().map(|p| p.scale).collect();
    let y: Vec<f64> = points
        .iter()
        .map(|p| if rms { p.rms_g[t] } else { p.mesh1_g[t] })
        .collect();
    steps(&x, &y)
}

fn verdict_of(all: bool, some: bool) -> Verdict {
    if all {
        Verdict::Holds
    } else if some {
        Verdict::HoldsWithCondition
    } else {
        Verdict::DoesNotHold
    }
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|s| format!("{s}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Ratios of heligear's levels at the nominal error to the paper's table,
/// per channel in the order of [`pair_channels`]: `(measure, [over model,
/// over experiment] per channel)` for the RMS and the mesh-order-1
/// amplitude.
pub fn level_ratios(p: &ScalePoint) -> [(&'static str, [[f64; 2]; 5]); 2] {
    let of = |v: &[f64]| {
        std::array::from_fn(|c| [v[c] / PAPER_MODEL_G[c], v[c] / PAPER_EXPERIMENT_G[c]])
    };
    [("RMS", of(&p.rms_g)), ("mesh-order-1", of(&p.mesh1_g))]
}

/// The validation table's absolute levels: heligear's level over the
/// paper's model and experiment values in every channel, at scale 1 (`p`).
/// It holds when, in the RMS or in the mesh-order-1 amplitude, every
/// channel lies within [`LEVEL_FACTOR`] of both paper values.
fn validation_level(p: &ScalePoint) -> Claim {
    let names = pair_channels();
    let within = |r: f64| r.is_finite() && r > 0.0 && (r.ln().abs() <= LEVEL_FACTOR.ln());
    let mut parts = Vec::new();
    let mut ranges = Vec::new();
    let mut any_measure = false;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (measure, r) in level_ratios(p) {
        let flat = || r.iter().flatten().copied();
        let (a, b) = (
            flat().fold(f64::INFINITY, f64::min),
            flat().fold(f64::NEG_INFINITY, f64::max),
        );
        lo = lo.min(a);
        hi = hi.max(b);
        any_measure |= flat().all(within);
        parts.push(format!(
            "{measure} {}",
            (0..r.len())
                .map(|c| format!("{} {} / {}", names[c], ratio(r[c][0]), ratio(r[c][1])))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        ranges.push(format!("{measure} {} to {}", ratio(a), ratio(b)));
    }
    Claim {
        id: "validation_level",
        claim: format!(
            "Validation table, absolute level: heligear's level of each channel at scale 1 matches the paper's model and experiment values (within a factor of {LEVEL_FACTOR}, in the RMS or in the mesh-order-1 amplitude)."
        ),
        evidence: format!(
            "heligear at scale 1 over the paper's model / experiment, per channel: {}. Ratios from {} to {} ({}); within a factor of {LEVEL_FACTOR} means from {} to {LEVEL_FACTOR} in every channel.",
            parts.join("; "),
            ratio(lo),
            ratio(hi),
            ranges.join(", "),
            1.0 / LEVEL_FACTOR
        ),
        verdict: if any_measure { Verdict::Holds } else { Verdict::DoesNotHold },
    }
}

/// A ratio with two significant digits (at least the integer part).
fn ratio(r: f64) -> String {
    if !r.is_finite() || r == 0.0 {
        return format!("{r}");
    }
    let decimals = (1 - r.abs().log10().floor() as i32).max(0) as usize;
    format!("{r:.decimals$}")
}

/// Every claim of docs/model/09-baseline-and-validation.md checked on `points` (sorted by scale;
/// scale 0 is the perfect pair and scale 1 the nominal error).
pub fn paper_claims(points: &[ScalePoint]) -> Vec<Claim> {
    let mut out = Vec::new();
    let names = pair_channels();
    let ix = PairIndex::new();
    let t = ix.torsional;

    // 1. Periodicity and mesh-frequency dominance.
    let periodic: Vec<&ScalePoint> = points
        .iter()
        .filter(|p| p.periodicity == Periodicity::Period(1))
        .collect();
    let dominated: Vec<(f64, Vec<&str>)> = points
        .iter()
        .map(|p| {
            (
                p.scale,
                (0..names.len())
                    .filter(|&c| !p.mesh1_dominant[c])
                    .map(|c| names[c].as_str())
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let not_dominated: Vec<String> = dominated
        .iter()
        .filter(|(_, v)| !v.is_empty())
        .map(|(s, v)| format!("scale {s}: {}", v.join(", ")))
        .collect();
    let all_periodic = periodic.len() == points.len();
    let all_dominant = not_dominated.is_empty();
    out.push(Claim {
        id: "periodic",
        claim: "The response is periodic at the mesh period and the mesh frequency dominates every spectrum.".into(),
        evidence: format!(
            "{} of {} cases are period-1 at the mesh period; mesh order 1 is the largest spectral line {}.",
            periodic.len(),
            points.len(),
            if all_dominant { "in every channel of every case".to_string() } else { format!("except in {}", not_dominated.join("; ")) }
        ),
        verdict: verdict_of(all_periodic && all_dominant, !periodic.is_empty() && dominated.iter().any(|(_, v)| v.len() < names.len())),
    });

    // 2. Torsional orders of magnitude above the others.
    let ratios: Vec<f64> = points
        .iter()
        .map(|p| {
            let others = (0..p.rms_g.len()).filter(|&c| c != t);
            p.rms_g[t] / others.map(|c| p.rms_g[c]).fold(0.0, f64::max)
        })
        .collect();
    let min_ratio = ratios.iter().copied().fold(f64::INFINITY, f64::min);
    let max_ratio = ratios.iter().copied().fold(0.0, f64::max);
    out.push(Claim {
        id: "torsional_dominant",
        claim: "The torsional acceleration is orders of magnitude above the transverse and axial ones.".into(),
        evidence: format!(
            "torsional RMS over the largest other channel: {min_ratio:.2} to {max_ratio:.2} across the scales (orders of magnitude means at least {ORDERS_OF_MAGNITUDE_RATIO})."
        ),
        verdict: if min_ratio >= ORDERS_OF_MAGNITUDE_RATIO {
            Verdict::Holds
        } else if min_ratio > 1.0 {
            Verdict::HoldsWithCondition
        } else {
            Verdict::DoesNotHold
        },
    });
    if let Some(last) = out.last_mut() {
        if last.verdict == Verdict::HoldsWithCondition {
            last.evidence.push_str(
                " Torsional is the largest channel, but by a factor, not by orders of magnitude.",
            );
        }
    }

    // 3. Pitch error raises every channel, torsional most, then axial, transverse least.
    let base = points.iter().find(|p| p.scale == 0.0);
    if let Some(base) = base {
        let mut raised_all = Vec::new();
        let mut ordered = Vec::new();
        let mut detail = Vec::new();
        for p in points.iter().filter(|p| p.scale > 0.0) {
            let d: Vec<f64> = (0..names.len())
                .map(|c| p.rms_g[c] - base.rms_g[c])
                .collect();
            let transverse = 0.5 * (d[ix.transverse[0]] + d[ix.transverse[1]]);
            let axial = 0.5 * (d[ix.axial[0]] + d[ix.axial[1]]);
            if d.iter().all(|v| *v > 0.0) {
                raised_all.push(p.scale);
            }
            if d[t] > axial && axial > transverse {
                ordered.push(p.scale);
            }
            detail.push(format!(
                "scale {}: torsional {:+.4}, axial {:+.4}, transverse {:+.4} g",
                p.scale, d[t], axial, transverse
            ));
        }
        let n = points.iter().filter(|p| p.scale > 0.0).count();
        let both: Vec<f64> = raised_all
            .iter()
            .copied()
            .filter(|s| ordered.contains(s))
            .collect();
        let mut evidence = format!(
            "RMS rise over the perfect pair (scale 0): {}. Every channel rises at scales [{}]; torsional > axial > transverse at scales [{}].",
            detail.join("; "),
            list(&raised_all),
            list(&ordered)
        );
        let verdict = verdict_of(both.len() == n && n > 0, !both.is_empty());
        if verdict == Verdict::HoldsWithCondition {
            evidence.push_str(&format!(" It holds at scales [{}] only.", list(&both)));
        }
        out.push(Claim {
            id: "error_raises_all",
            claim: "Adding pitch error raises every channel: most the torsional, then the axial, least the transverse.".into(),
            evidence,
            verdict,
        });
    }

    // 4. Monotonic rise, equal increments, disproportionate first step.
    let errored: Vec<ScalePoint> = points.iter().filter(|p| p.scale >= 1.0).cloned().collect();
    for rms in [false, true] {
        let measure = if rms { "RMS" } else { "mesh-order-1 amplitude" };
        let st = torsional_steps(&errored, rms);
        if st.is_empty() {
            continue;
        }
        let rising = st.iter().all(|s| s.increment > 0.0);
        out.push(Claim {
            id: if rms { "monotonic_rms" } else { "monotonic_mesh1" },
            claim: format!("The torsional amplitude rises monotonically with the error scale 1, 3, ..., 11 ({measure})."),
            evidence: format!(
                "torsional {measure} increments between successive scales: {} g.",
                st.iter().map(|s| format!("{:+.4}", s.increment)).collect::<Vec<_>>().join(", ")
            ),
            verdict: if rising { Verdict::Holds } else { Verdict::DoesNotHold },
        });
        // Equal steps of scale give nearly equal increments (away from jumps).
        let per_unit: Vec<f64> = st
            .iter()
            .filter(|s| !s.jump)
            .map(|s| s.increment / (s.x[1] - s.x[0]))
            .collect();
        if per_unit.len() >= 2 {
            let lo = per_unit.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = per_unit.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let spread = if lo > 0.0 {
                hi / lo - 1.0
            } else {
                f64::INFINITY
            };
            let later = &per_unit[1..];
            let lo2 = later.iter().copied().fold(f64::INFINITY, f64::min);
            let hi2 = later.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let spread_later = if lo2 > 0.0 {
                hi2 / lo2 - 1.0
            } else {
                f64::INFINITY
            };
            let verdict = if spread <= NEARLY_EQUAL_SPREAD {
                Verdict::Holds
            } else if later.len() >= 2 && spread_later <= NEARLY_EQUAL_SPREAD {
                Verdict::HoldsWithCondition
            } else {
                Verdict::DoesNotHold
            };
            let mut evidence = format!(
                "torsional {measure} increment per unit scale, steps without a jump: {} g; spread max/min - 1 = {:.1} % (nearly equal: at most {:.0} %).",
                per_unit.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", "),
                100.0 * spread,
                100.0 * NEARLY_EQUAL_SPREAD
            );
            if verdict == Verdict::HoldsWithCondition {
                evidence.push_str(&format!(
                    " Without the first step the spread is {:.1} %: it holds from scale 3 on.",
                    100.0 * spread_later
                ));
            }
            out.push(Claim {
                id: if rms { "equal_increments_rms" } else { "equal_increments_mesh1" },
                claim: format!("Equal steps of the error scale give nearly equal increments of the torsional amplitude, unless a jump occurs ({measure})."),
                evidence,
                verdict,
            });
        }
        if st.len() >= 2 {
            let first = st[0].increment;
            let mut later: Vec<f64> = st[1..].iter().map(|s| s.increment).collect();
            later.sort_by(f64::total_cmp);
            let median = later[later.len() / 2];
            let ratio = first / median;
            let jumps: Vec<String> = st
                .iter()
                .filter(|s| s.jump)
                .map(|s| format!("{} to {}", s.x[0], s.x[1]))
                .collect();
            out.push(Claim {
                id: if rms { "first_step_jump_rms" } else { "first_step_jump_mesh1" },
                claim: format!("The first step (scale 1 to 3) can be disproportionately large: a nonlinear jump ({measure})."),
                evidence: format!(
                    "torsional {measure}: the step from {} to {} is {ratio:.2} times the median later step (disproportionate: above {DISPROPORTIONATE_RATIO}); jumps detected: {}.",
                    st[0].x[0],
                    st[0].x[1],
                    if jumps.is_empty() { "none".to_string() } else { jumps.join(", ") }
                ),
                verdict: if st[0].jump || ratio > DISPROPORTIONATE_RATIO { Verdict::Holds } else { Verdict::DoesNotHold },
            });
        }
    }

    // 5. The validation table at the nominal error (scale 1): the ranking of
    // the channels, and their absolute levels.
    if let Some(p) = points.iter().find(|p| p.scale == 1.0) {
        let order = |v: &[f64]| {
            let mut idx: Vec<usize> = (0..PAPER_MODEL_G.len()).collect();
            idx.sort_by(|&a, &b| v[b].total_cmp(&v[a]));
            idx
        };
        let paper = order(&PAPER_MODEL_G);
        let ours_rms = order(&p.rms_g);
        let ours_mesh1 = order(&p.mesh1_g);
        let fmt = |o: &[usize]| {
            o.iter()
                .map(|&i| names[i].as_str())
                .collect::<Vec<_>>()
                .join(" > ")
        };
        let same = ours_rms == paper || ours_mesh1 == paper;
        let top = ours_rms[0] == t || ours_mesh1[0] == t;
        out.push(Claim {
            id: "validation_ranking",
            claim: "Validation table, channel ranking: torsional > axial > transverse, pinion above gear in each direction (paper's model and experiment). The order alone, not the levels.".into(),
            evidence: format!(
                "paper: {}; heligear RMS at scale 1: {}; mesh-order-1 amplitude: {}.",
                fmt(&paper),
                fmt(&ours_rms),
                fmt(&ours_mesh1)
            ),
            verdict: if same { Verdict::Holds } else if top { Verdict::HoldsWithCondition } else { Verdict::DoesNotHold },
        });
        if let Some(last) = out.last_mut() {
            if last.verdict == Verdict::HoldsWithCondition {
                last.evidence.push_str(
                    " Torsional is the largest channel, but the order of the others differs.",
                );
            }
        }
        out.push(validation_level(p));
    }

    // 6. The relation can be inverted, over the errored range (scale >= 1).
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.scale >= 1.0)
        .map(|p| (p.amplitude_um, p.mesh1_g[t]))
        .collect();
    let mut errors = Vec::new();
    let mut refused = None;
    for i in 1..pts.len().saturating_sub(1) {
        let others: Vec<(f64, f64)> = pts
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, p)| *p)
            .collect();
        match estimate_error(&others, pts[i].1) {
            Ok(e) => errors.push(((e.amplitude_um - pts[i].0) / pts[i].0.max(1e-12)).abs()),
            Err(e) => {
                refused = Some(e.to_string());
                break;
            }
        }
    }
    if errors.is_empty() && refused.is_none() {
        refused = Some("fewer than three error scales of 1 or more".into());
    }
    let worst = errors.iter().copied().fold(0.0, f64::max);
    let mut note = String::new();
    if let (Some(p0), Some(p1)) = (
        points.iter().find(|p| p.scale == 0.0),
        points.iter().find(|p| p.scale == 1.0),
    ) {
        if p1.mesh1_g[t] <= p0.mesh1_g[t] {
            note = format!(
                " Below scale 1 the relation is not monotonic: the torsional mesh-order-1 amplitude falls from {:.4} g (perfect gears) to {:.4} g at scale 1, where the error and the stiffness variation partly cancel; the inversion applies from scale 1 up.",
                p0.mesh1_g[t], p1.mesh1_g[t]
            );
        }
    }
    out.push(Claim {
        id: "inverse_estimate",
        claim: "The near-linear amplitude-error relation can be inverted to estimate the pitch error from a measured vibration level.".into(),
        evidence: match &refused {
            Some(reason) => format!("leave-one-out inversion of the torsional mesh-order-1 amplitude over scales >= 1 refused: {reason}.{note}"),
            None => format!(
                "leave-one-out inversion of the torsional mesh-order-1 amplitude over scales >= 1 recovers each interior amplitude to within {:.1} % (tolerance {:.0} %).{note}",
                100.0 * worst,
                100.0 * INVERSE_TOLERANCE
            ),
        },
        verdict: match refused {
            Some(_) => Verdict::DoesNotHold,
            None if worst <= INVERSE_TOLERANCE && note.is_empty() => Verdict::Holds,
            None if worst <= INVERSE_TOLERANCE => Verdict::HoldsWithCondition,
            None => Verdict::DoesNotHold,
        },
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(scale: f64, rms_g: [f64; 5], mesh1_g: [f64; 5]) -> ScalePoint {
        ScalePoint {
            scale,
            amplitude_um: 6.5 * scale,
            rms_g: rms_g.to_vec(),
            mesh1_g: mesh1_g.to_vec(),
            mesh1_dominant: vec![true; 5],
            periodicity: Periodicity::Period(1),
            impact: Impact::NoImpact,
            dynamics: None,
        }
    }

    fn claim<'a>(claims: &'a [Claim], id: &str) -> &'a Claim {
        claims
            .iter()
            .find(|c| c.id == id)
            .unwrap_or_else(|| panic!("no claim {id}"))
    }

    #[test]
    fn the_validation_table_gives_a_ranking_and_a_level_claim() {
        // The paper's own model values: the ranking and the levels hold.
        let claims = paper_claims(&[point(1.0, PAPER_MODEL_G, PAPER_MODEL_G)]);
        assert!(claims.iter().all(|c| c.id != "validation_hierarchy"));
        assert_eq!(claim(&claims, "validation_ranking").verdict, Verdict::Holds);
        let level = claim(&claims, "validation_level");
        assert_eq!(level.verdict, Verdict::Holds, "{}", level.evidence);

        // The same order ten times higher: the ranking holds, the level does not.
        let ten = PAPER_MODEL_G.map(|v| 10.0 * v);
        let claims = paper_claims(&[point(1.0, ten, ten)]);
        assert_eq!(claim(&claims, "validation_ranking").verdict, Verdict::Holds);
        let level = claim(&claims, "validation_level");
        assert_eq!(level.verdict, Verdict::DoesNotHold);
        // 10 over the model's values, 10 * 0.0640 / 0.0579 = 11 over the experiment's.
        assert!(
            level.evidence.contains("Ratios from 10 to 11"),
            "{}",
            level.evidence
        );
    }

    #[test]
    fn a_level_within_the_factor_in_one_measure_holds() {
        // RMS 1.5 times the paper's, mesh order 1 a hundred times: within a
        // factor of 2 in the RMS is enough.
        let rms = PAPER_EXPERIMENT_G.map(|v| 1.5 * v);
        let mesh1 = PAPER_MODEL_G.map(|v| 100.0 * v);
        let claims = paper_claims(&[point(1.0, rms, mesh1)]);
        assert_eq!(claim(&claims, "validation_level").verdict, Verdict::Holds);
        // One channel 2.5 times the paper's in both measures: it does not.
        let mut off = rms;
        off[3] = 2.5 * PAPER_MODEL_G[3];
        let claims = paper_claims(&[point(1.0, off, off)]);
        assert_eq!(
            claim(&claims, "validation_level").verdict,
            Verdict::DoesNotHold
        );
        // Without a scale-1 point neither claim is made.
        let claims = paper_claims(&[point(3.0, rms, rms)]);
        assert!(claims.iter().all(|c| !c.id.starts_with("validation")));
    }
}
