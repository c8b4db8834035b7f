//! Whether a steep step of a sweep is a jump: local refinement by
//! bisection.
//!
//! A step that breaks the local trend of a coarse sweep ([`super::steps`])
//! is either a jump of the response (a discontinuity: the solution the
//! system settles on changes between the two parameter values) or a steep
//! stretch of a smooth curve, such as the flank of a linear resonance
//! sampled at steps as wide as the resonance. The grid alone cannot tell
//! them apart; running cases between the two ends can.
//!
//! Each steep step not already settled by coexisting branches is bisected:
//! the case at the middle of the interval is run (summary only, with the
//! config's solver settings; every other swept value as in the step), and
//! the half whose end values differ more is kept, [`LEVELS`] times, so the
//! last bracket is `2^-LEVELS` of the step wide.
//!
//! **Criterion.** After the bisections, the step is a `jump` when the last
//! bracket still carries at least [`JUMP_FRACTION`] of the step between the
//! two ends; otherwise it is `steep`. Why: a smooth curve splits its change
//! in proportion to the interval, so the change left in a bracket shrinks
//! like `2^-L` times the ratio of the curve's steepest local slope in the
//! interval to its mean slope (a resonance flank sampled at a quarter of
//! its half-power width keeps a few percent after four levels); a
//! discontinuity of size `J` stays whole in one half at every level, so the
//! bracket keeps `J` over the step, which tends to 1 for a pure jump. At
//! least half left after a 16-fold narrowing means the step is mostly a
//! discontinuity; a smooth curve would need a slope 8 times its mean over
//! the step to look so.
//!
//! The refinement runs plain cases, from the solver's initial state. In a
//! continuation it bisects only the steps outside the hysteresis bands,
//! where the up and down branches agree (one solution), and it runs both
//! ends again the same way so that the bracket compares like with like.
//! The cases of one level run in parallel on the runners of
//! [`crate::study::sweep`] (the result does not depend on the thread
//! count), and at most [`MAX_CHAINS`] steps are refined per sweep: at most
//! `MAX_CHAINS * (LEVELS + 2)` extra short cases. Steps beyond the cap, or
//! whose refinement could not run (a case failed, or the parameter cannot
//! be bisected further, such as neighbouring integers), stay `steep` with
//! the basis `not_refined`.

use super::{Basis, Jump, JumpKind, Refinement};
use crate::measures::Metrics;
use crate::study::config::{parse_value, Config};
use crate::study::sweep::for_each_case_summary;
use crate::study::{Case, Study};
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// Bisections per step: the last bracket is 1/16 of the step.
pub const LEVELS: usize = 4;

/// Share of the step the last bracket must still carry for a jump.
pub const JUMP_FRACTION: f64 = 0.5;

/// Most steps (distinct parameter intervals and columns) refined per
/// sweep; the others, in the order of `jumps.csv`, stay `not_refined`.
pub const MAX_CHAINS: usize = 64;

/// One step's bisection: the current bracket and the step it started from.
#[derive(Debug, Clone, PartialEq)]
pub struct Bisection {
    /// The bracket's ends.
    pub x: [f64; 2],
    /// The response at the bracket's ends.
    pub y: [f64; 2],
    /// The step between the two original ends, `y1 - y0`.
    pub increment: f64,
    /// Bisections done.
    pub levels: usize,
}

impl Bisection {
    /// A bisection of the step from `(x0, y0)` to `(x1, y1)`; `None` when
    /// the step is not finite or zero (nothing to refine).
    pub fn new(x: [f64; 2], y: [f64; 2]) -> Option<Bisection> {
        let increment = y[1] - y[0];
        (increment.is_finite() && increment != 0.0 && x[0] < x[1]).then_some(Bisection {
            x,
            y,
            increment,
            levels: 0,
        })
    }

    /// The middle of the bracket.
    pub fn middle(&self) -> f64 {
        0.5 * (self.x[0] + self.x[1])
    }

    /// Keeps the half of the bracket, split at `xm` (strictly inside) with
    /// response `ym`, whose ends differ more.
    pub fn narrow(&mut self, xm: f64, ym: f64) {
        if (ym - self.y[0]).abs() >= (self.y[1] - ym).abs() {
            self.x[1] = xm;
            self.y[1] = ym;
        } else {
            self.x[0] = xm;
            self.y[0] = ym;
        }
        self.levels += 1;
    }

    /// The share of the step the bracket still carries.
    pub fn remaining_fraction(&self) -> f64 {
        (self.y[1] - self.y[0]).abs() / self.increment.abs()
    }

    /// The verdict after [`LEVELS`] bisections (`Steep` before: a step whose
    /// refinement stopped short is not shown to be a jump), and the
    /// evidence.
    pub fn verdict(&self) -> (JumpKind, Refinement) {
        let r = self.remaining_fraction();
        let kind = if self.levels >= LEVELS && r >= JUMP_FRACTION {
            JumpKind::Jump
        } else {
            JumpKind::Steep
        };
        (
            kind,
            Refinement {
                x: self.x,
                y: self.y,
                levels: self.levels,
                remaining_fraction: r,
            },
        )
    }
}

/// What a refinement did, for the line printed after a sweep.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefineSummary {
    /// Steps bisected (distinct intervals and columns).
    pub refined: usize,
    /// Cases run.
    pub cases: usize,
    /// Steps left unrefined beyond [`MAX_CHAINS`].
    pub beyond_cap: usize,
    /// Steps whose refinement stopped short (a case failed, or the
    /// parameter could not be bisected).
    pub stopped: usize,
    /// The stop flag was raised (a signal): the bisection ended where it
    /// was, and the jumps it had not settled are left `not_refined`. A
    /// front that stops on the flag writes none of them.
    pub interrupted: bool,
}

/// A curve of the sweep: the path `k` it runs along and its first case
/// (whose other swept values it shares).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Curve {
    k: usize,
    case: usize,
}

/// A point of a curve: the curve and the parameter value's bits.
type Point = (Curve, u64);

/// Bisects every steep step of `jumps` that is `not_refined` (up to
/// [`MAX_CHAINS`]), running the cases it needs from `config` (the config
/// `study` was made from) on `threads` threads, and sets each one's kind,
/// basis and evidence. `metrics` are the sweep's own runs: a plain sweep's
/// ends are taken from them (a plain case run again gives the same bits);
/// a continuation's ends are run again from the initial state. When `stop`
/// becomes true the cases not started are skipped, those in flight stop
/// within a mesh period, and the bisection ends at once
/// ([`RefineSummary::interrupted`]).
pub fn refine_jumps(
    config: &Config,
    study: &Study,
    metrics: &BTreeMap<crate::study::outcome::RunKey, Metrics>,
    jumps: &mut [Jump],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
) -> RefineSummary {
    let mut summary = RefineSummary::default();
    let paths = &study.sweep_paths;
    let numbers = |i: usize| {
        study
            .case_values(i)
            .iter()
            .map(|v| v.number)
            .collect::<Vec<_>>()
    };
    // Each curve (a path and the other swept values) by its first case.
    let mut curves: HashMap<(usize, String), usize> = HashMap::new();
    for i in 0..study.case_count() {
        let values = numbers(i);
        for k in (0..values.len()).filter(|&k| values[k].is_some()) {
            let others = super::others_label(paths, &values, k);
            curves.entry((k, others)).or_insert(i);
        }
    }
    // The distinct steps (a continuation's up and down rows of one step
    // share one): the curve, the interval and the column.
    type ChainKey = (Curve, u64, u64, String);
    let mut keys: Vec<ChainKey> = Vec::new();
    let mut row_chain: Vec<Option<usize>> = vec![None; jumps.len()];
    let mut index: BTreeMap<ChainKey, usize> = BTreeMap::new();
    for (r, j) in jumps.iter().enumerate() {
        if j.basis != Basis::NotRefined || j.others.contains('?') {
            continue;
        }
        let Some(k) = paths.iter().position(|p| *p == j.parameter) else {
            continue;
        };
        let Some(&case) = curves.get(&(k, j.others.clone())) else {
            continue;
        };
        let key = (
            Curve { k, case },
            j.step.x[0].to_bits(),
            j.step.x[1].to_bits(),
            j.column.clone(),
        );
        if let Some(&c) = index.get(&key) {
            row_chain[r] = Some(c);
        } else if keys.len() < MAX_CHAINS {
            index.insert(key.clone(), keys.len());
            row_chain[r] = Some(keys.len());
            keys.push(key);
        } else {
            summary.beyond_cap += 1;
        }
    }
    if keys.is_empty() {
        return summary;
    }
    let mut points: HashMap<Point, Option<Metrics>> = HashMap::new();
    // A plain sweep's own runs are the refinement's ends.
    if study.continuation.is_none() {
        for (key, m) in metrics.iter().filter(|(key, _)| key.branch.is_none()) {
            let values = numbers(key.case);
            for (k, x) in values.iter().enumerate() {
                let Some(x) = x else { continue };
                let others = super::others_label(paths, &values, k);
                if let Some(&case) = curves.get(&(k, others)) {
                    points.insert((Curve { k, case }, x.to_bits()), Some(m.clone()));
                }
            }
        }
    }
    let mut base = config.table().clone();
    base.remove("sweep");
    base.remove("continuation");
    let base = config.with_table(base);
    let runner = Runner {
        base: &base,
        study,
        threads,
        stop,
    };
    let stopped_by_signal = || stop.is_some_and(|s| s.load(Ordering::SeqCst));

    // The ends.
    let mut wanted: Vec<(Curve, f64)> = Vec::new();
    for (curve, x0, x1, _) in &keys {
        wanted.push((*curve, f64::from_bits(*x0)));
        wanted.push((*curve, f64::from_bits(*x1)));
    }
    summary.cases += runner.run(&wanted, &mut points);
    summary.interrupted = stopped_by_signal();
    let value = |points: &HashMap<Point, Option<Metrics>>, curve: Curve, x: f64, column: &str| {
        points
            .get(&(curve, x.to_bits()))
            .and_then(|m| m.as_ref())
            .and_then(|m| m.get(column))
    };
    let mut chains: Vec<Option<Bisection>> = keys
        .iter()
        .map(|(curve, x0, x1, column)| {
            let x = [f64::from_bits(*x0), f64::from_bits(*x1)];
            let y0 = value(&points, *curve, x[0], column)?;
            let y1 = value(&points, *curve, x[1], column)?;
            Bisection::new(x, [y0, y1])
        })
        .collect();
    let mut stopped = vec![false; keys.len()];
    for (c, chain) in chains.iter().enumerate() {
        stopped[c] = chain.is_none();
    }
    for _ in 0..LEVELS {
        if summary.interrupted {
            break;
        }
        // The middle of each bracket still going, as a value the config
        // takes (an integer parameter is bisected on integers).
        let mut middles: Vec<(usize, f64)> = Vec::new();
        for (c, chain) in chains.iter().enumerate() {
            let Some(b) = chain.as_ref().filter(|_| !stopped[c]) else {
                continue;
            };
            match runner.middle(keys[c].0, b) {
                Some(x) => middles.push((c, x)),
                None => stopped[c] = true,
            }
        }
        let wanted: Vec<(Curve, f64)> = middles.iter().map(|&(c, x)| (keys[c].0, x)).collect();
        summary.cases += runner.run(&wanted, &mut points);
        summary.interrupted = stopped_by_signal();
        for (c, x) in middles {
            let (curve, _, _, column) = &keys[c];
            match value(&points, *curve, x, column) {
                Some(y) => chains[c].as_mut().unwrap().narrow(x, y),
                None => stopped[c] = true,
            }
        }
    }
    summary.refined = stopped.iter().filter(|s| !**s).count();
    summary.stopped = stopped.len() - summary.refined;
    for (j, chain) in jumps.iter_mut().zip(&row_chain) {
        let Some(c) = *chain else { continue };
        let Some(b) = &chains[c] else { continue };
        let (kind, evidence) = b.verdict();
        j.kind = kind;
        j.basis = if stopped[c] {
            Basis::NotRefined
        } else {
            Basis::Refined
        };
        j.refinement = Some(evidence);
    }
    summary
}

/// Builds and runs the refinement's cases.
struct Runner<'a> {
    /// The config without its sweep and continuation.
    base: &'a Config,
    study: &'a Study,
    threads: Option<usize>,
    stop: Option<&'a AtomicBool>,
}

impl Runner<'_> {
    /// The case of `curve` at parameter value `x`: the config with every
    /// other swept value of the curve's case and the parameter set to `x`
    /// (as a float; as an integer, as the sweep writes it, when the config
    /// takes only an integer there). `None` when the config refuses it.
    fn case(&self, curve: Curve, x: f64) -> Option<Case> {
        let c = self.study.case(curve.case);
        let build = |v: toml::Value| -> Option<Case> {
            let mut config = self.base.clone();
            for (i, s) in c.values.iter().enumerate() {
                let value = if i == curve.k {
                    v.clone()
                } else {
                    parse_value(&s.text)
                };
                config.set_value(&s.path, value).ok()?;
            }
            Some(
                config
                    .study_with_threads(Some(1))
                    .ok()?
                    .case(0)
                    .into_owned(),
            )
        };
        let integer = matches!(
            parse_value(&c.values[curve.k].text),
            toml::Value::Integer(_)
        );
        if integer && x == x.trunc() && x.abs() < 9.0e15 {
            build(toml::Value::Integer(x as i64))
        } else {
            build(toml::Value::Float(x))
        }
    }

    /// The middle of bracket `b` of `curve`, as a value its case takes:
    /// the float middle, or for an integer parameter the integer below it
    /// when the config takes only integers; `None` when no value lies
    /// strictly inside.
    fn middle(&self, curve: Curve, b: &Bisection) -> Option<f64> {
        let m = b.middle();
        if m > b.x[0] && m < b.x[1] && self.case(curve, m).is_some() {
            return Some(m);
        }
        let f = m.floor();
        (f > b.x[0] && f < b.x[1] && self.case(curve, f).is_some()).then_some(f)
    }

    /// Runs the points of `wanted` not yet in `points` (in parallel), and
    /// stores their metrics (`None` for a case that failed or could not be
    /// built). Returns the number of cases run.
    fn run(&self, wanted: &[(Curve, f64)], points: &mut HashMap<Point, Option<Metrics>>) -> usize {
        let mut todo: Vec<Point> = wanted
            .iter()
            .map(|&(curve, x)| (curve, x.to_bits()))
            .filter(|p| !points.contains_key(p))
            .collect();
        todo.sort();
        todo.dedup();
        let mut cases: Vec<Case> = Vec::new();
        let mut of_case: Vec<Point> = Vec::new();
        for &p in &todo {
            match self.case(p.0, f64::from_bits(p.1)) {
                Some(mut case) => {
                    case.index = cases.len();
                    cases.push(case);
                    of_case.push(p);
                }
                None => {
                    points.insert(p, None);
                }
            }
        }
        let results: Mutex<Vec<Option<Metrics>>> = Mutex::new(vec![None; cases.len()]);
        let ran = for_each_case_summary(&cases, self.threads, self.stop, |case, result| {
            if let Ok(s) = result {
                results.lock().unwrap()[case.index] = Some(s.metrics());
            }
        });
        let results = results.into_inner().unwrap();
        for (p, m) in of_case.into_iter().zip(results) {
            points.insert(p, if ran.is_ok() { m } else { None });
        }
        cases.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bisects the step of `f` from `x0` to `x1` as [`refine_jumps`] does.
    fn bisect(f: impl Fn(f64) -> f64, x0: f64, x1: f64) -> (JumpKind, Refinement) {
        let mut b = Bisection::new([x0, x1], [f(x0), f(x1)]).unwrap();
        for _ in 0..LEVELS {
            let m = b.middle();
            b.narrow(m, f(m));
        }
        b.verdict()
    }

    #[test]
    fn a_coarsely_sampled_resonance_flank_is_steep_and_a_step_function_a_jump() {
        // The amplitude of a linear oscillator (damping ratio 0.05) against
        // the frequency ratio, sampled every 0.1 (one half-power width):
        // the steps up to the peak and down from it break the trend.
        let h = |r: f64| 1.0 / ((1.0 - r * r).powi(2) + (0.1 * r).powi(2)).sqrt();
        let x: Vec<f64> = (0..16).map(|i| 0.5 + 0.1 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|&r| h(r)).collect();
        let steep: Vec<super::super::Step> = super::super::steps(&x, &y)
            .into_iter()
            .filter(|s| s.jump)
            .collect();
        assert!(!steep.is_empty());
        for s in &steep {
            let (kind, e) = bisect(h, s.x[0], s.x[1]);
            assert_eq!(kind, JumpKind::Steep, "{s:?} {e:?}");
            assert!(e.remaining_fraction < JUMP_FRACTION / 2.0, "{e:?}");
            assert!((e.x[1] - e.x[0] - (s.x[1] - s.x[0]) / 16.0).abs() < 1e-12);
        }
        // A step function on a slope: the jump at 1.234 stays in the bracket.
        let g = |x: f64| 0.3 * x + if x < 1.234 { 1.0 } else { 4.0 };
        let (kind, e) = bisect(g, 1.2, 1.3);
        assert_eq!(kind, JumpKind::Jump);
        assert!(e.x[0] < 1.234 && 1.234 <= e.x[1], "{e:?}");
        assert!(e.remaining_fraction > 0.9, "{e:?}");
        // Stopped short of the levels, a step is not shown to be a jump.
        let mut short = Bisection::new([1.2, 1.3], [g(1.2), g(1.3)]).unwrap();
        short.narrow(1.25, g(1.25));
        assert_eq!(short.verdict().0, JumpKind::Steep);
        assert!(Bisection::new([0.0, 1.0], [2.0, 2.0]).is_none());
    }
}
