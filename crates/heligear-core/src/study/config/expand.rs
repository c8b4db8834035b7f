//! The sweep: dotted paths, the `[sweep]` and `[continuation]` tables, and
//! the expansion of a config into the validated cases of a study.

use super::check::short;
use super::files::Files;
use super::monte_carlo::resolve_monte_carlo;
use super::plan::{Plan, StepVerdict};
use super::raw::{deserialize, from_table};
use super::resolve::resolve_output;
use crate::error::ConfigError;
use crate::study::cases::{tail, CasesBuilder};
use crate::study::{Case, CaseReport, Continuation, Direction, Study, HOLD_CASES};
use rayon::prelude::*;
use serde::Deserialize;
use std::sync::Arc;
use toml::{Table, Value};

/// Most cases a sweep may expand to without being refused.
pub const MAX_SWEEP_CASES: usize = 1_000_000;

/// Cases from which a sweep is validated in parallel.
const PARALLEL_VALIDATION: usize = 256;

/// Whether a study holds its cases once validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Hold {
    /// When the validated cases (all, or a chunk's) are at most [`HOLD_CASES`].
    #[default]
    Auto,
    /// Never: every case is made again when it is asked for.
    None,
}

/// How a config is validated into a study.
#[derive(Debug, Clone, Default)]
pub(crate) struct Validation<'a> {
    /// Threads of a large sweep's validation.
    pub(crate) threads: Option<usize>,
    /// Whether the study holds its cases.
    pub(crate) hold: Hold,
    /// The cases to validate (every case when `None`).
    pub(crate) known: Option<std::ops::Range<usize>>,
    /// The step guard's verdict, recorded in every case instead of refusing.
    pub(crate) steps: Option<StepVerdict>,
    /// When set and it becomes true, validation stops before its next
    /// block of cases ([`ConfigError::Interrupted`]).
    pub(crate) stop: Option<&'a std::sync::atomic::AtomicBool>,
}

/// Validates the table of a config into a study: every case of the sweep
/// (or of `how.known`) resolved, on at most `how.threads` threads for a
/// large sweep. Nothing is returned unless every case validates.
pub(crate) fn study(
    source_name: &str,
    table: &Table,
    base_dir: Option<&std::path::Path>,
    data_files: super::DataFiles,
    how: Validation<'_>,
) -> Result<Study, ConfigError> {
    let Validation {
        threads,
        hold,
        known,
        steps,
        stop,
    } = how;
    let files = Files::new(base_dir, data_files);
    let mut base = table.clone();
    let sweep = base.remove("sweep");
    let continuation = base.remove("continuation");
    let monte_carlo = base.remove("monte_carlo");
    let invalid = |key: &str, value: String, message: String| ConfigError::Invalid {
        source_name: source_name.to_string(),
        key: key.to_string(),
        value,
        message,
    };
    // The base case validates on its own first, so that its messages are
    // not blamed on a sweep value.
    let raw = deserialize(&base, source_name)?;
    let output = resolve_output(raw.output(), source_name)?;

    let mut axes: Vec<(String, Vec<Value>)> = Vec::new();
    if let Some(sweep) = sweep {
        let Value::Table(t) = sweep else {
            return Err(invalid(
                "sweep",
                short(&sweep),
                "expected a table of PATH = [values]".into(),
            ));
        };
        flatten_sweep(&t, "", &mut axes)
            .map_err(|(k, v, m)| invalid(&format!("sweep.{k}"), v, m))?;
    }
    let mut count: usize = 1;
    for (path, values) in &axes {
        if let Some(why) = unsweepable(path) {
            return Err(invalid(
                &format!("sweep.\"{path}\""),
                short_list(values),
                why,
            ));
        }
        if values.is_empty() {
            return Err(invalid(
                &format!("sweep.\"{path}\""),
                "[]".into(),
                "expected a non-empty list of values".into(),
            ));
        }
        count = count
            .checked_mul(values.len())
            .filter(|&c| c <= MAX_SWEEP_CASES)
            .ok_or_else(|| {
                invalid(
                    "sweep",
                    format!("{} paths", axes.len()),
                    format!("the sweep expands to more than {MAX_SWEEP_CASES} cases"),
                )
            })?;
    }
    let continuation = match continuation {
        None => None,
        Some(v) => Some(resolve_continuation(&v, &axes, source_name)?),
    };
    // A Monte Carlo study's samples are its cases, each input drawn for it.
    let monte_carlo = match monte_carlo {
        None => None,
        Some(v) => {
            if !axes.is_empty() || continuation.is_some() {
                return Err(invalid(
                    "monte_carlo",
                    String::new(),
                    "a Monte Carlo study draws its cases; give it without [sweep] and [continuation] (run one study per swept value)".into(),
                ));
            }
            let mc = resolve_monte_carlo(&v, source_name, MAX_SWEEP_CASES)?;
            for (path, _) in &mc.vary {
                let key = format!("monte_carlo.vary.\"{path}\"");
                if let Some(why) = unsweepable(path) {
                    return Err(invalid(&key, String::new(), why.replace("swept", "drawn")));
                }
                super::keys::check_key(&base, source_name, path, &Value::Float(0.0)).map_err(
                    |e| match e {
                        ConfigError::Invalid { message, .. } => {
                            invalid(&key, String::new(), message)
                        }
                        other => other,
                    },
                )?;
            }
            count = mc.samples;
            Some(mc)
        }
    };
    if let Some(r) = &known {
        if r.start >= r.end || r.end > count {
            return Err(invalid(
                "cases",
                format!("{}..{}", r.start, r.end),
                format!("expected a non-empty range of the study's {count} cases"),
            ));
        }
    }
    let sweep_paths = match &monte_carlo {
        Some(mc) => mc.paths(),
        None => axes.iter().map(|(p, _)| p.clone()).collect(),
    };
    let plan = Plan::new(
        source_name,
        base,
        raw,
        axes,
        monte_carlo.clone(),
        files,
        count,
    );
    let plan = Arc::new(match steps {
        Some(v) => plan.with_step_verdict(v),
        None => plan,
    });
    let known = known.unwrap_or(0..count);
    let hold = match hold {
        Hold::Auto => known.len() <= HOLD_CASES,
        Hold::None => false,
    };
    let mut built = CasesBuilder::new(
        plan.clone(),
        known.clone(),
        hold,
        tail(
            &continuation,
            output.timeseries_mesh_periods,
            output.spectrum_max_order,
        ),
    );
    // Large sweeps are validated and derived in parallel, a block at a
    // time, on a pool of this call's own; the first failing case in sweep
    // order is the one reported, as in a serial pass, and no work is done
    // past its block. Only the block is alive at once, besides what the
    // study keeps.
    let pool = if known.len() >= PARALLEL_VALIDATION && crate::pool::thread_count(threads) > 1 {
        crate::pool::build(threads, known.len()).ok()
    } else {
        None
    };
    let block = 1024;
    let make = |i: usize| plan.make(i);
    let mut first_is_system = false;
    for start in known.clone().step_by(block) {
        if stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed)) {
            return Err(ConfigError::Interrupted {
                source_name: source_name.to_string(),
                validated: start - known.start,
                cases: known.len(),
            });
        }
        let range = start..(start + block).min(known.end);
        let made: Vec<Result<(Case, CaseReport), ConfigError>> = match &pool {
            Some(pool) => pool.install(|| range.into_par_iter().map(make).collect()),
            None => range.map(make).collect(),
        };
        for made in made {
            let (case, report) = made?;
            if built.first().is_none() {
                first_is_system = case.system.is_some();
            }
            // One summary schema per study: every case has per-tooth
            // errors or none.
            if let Some((map, teeth)) = built.first() {
                if case.pair.shaft_teeth().is_some() != teeth {
                    return Err(invalid(
                        "sweep",
                        format!("case {}", case.index),
                        "the sweep turns per-tooth pitch deviations on for some cases and off for others; run them as two studies".into(),
                    ));
                }
                // One set of columns per study: every case has the first
                // one's coordinates (a swept coupling kind changes them).
                if (case.system.is_some() || first_is_system) && *map != case.map() {
                    return Err(invalid(
                        "sweep",
                        format!("case {}", case.index),
                        "the sweep changes the system's coordinates (a coupling made rigid or a shaft, a support made rigid); run them as separate studies".into(),
                    ));
                }
            }
            built.push(case, report);
        }
    }
    // A limit names a summary column of the study's form.
    if let (Some(mc), Some((map, teeth))) = (&monte_carlo, built.first()) {
        let names = crate::Metrics::names(&map, teeth);
        if let Some((name, v)) = mc.limits.iter().find(|(n, _)| !names.contains(n)) {
            return Err(invalid(
                &format!("monte_carlo.limits.{name}"),
                super::check::plain(*v),
                format!(
                    "no summary column is named {name:?}; the metrics are {}",
                    names.join(", ")
                ),
            ));
        }
    }
    Ok(Study {
        source_name: source_name.to_string(),
        sweep_paths,
        output,
        continuation,
        monte_carlo,
        cases: built.finish(),
    })
}

/// Whether two validation errors are about the same key, value and problem
/// (whatever their source names).
pub(crate) fn same_fault(a: &ConfigError, b: &ConfigError) -> bool {
    match (a, b) {
        (
            ConfigError::Invalid {
                key,
                value,
                message,
                ..
            },
            ConfigError::Invalid {
                key: k,
                value: v,
                message: m,
                ..
            },
        ) => key == k && value == v && message == m,
        _ => false,
    }
}

pub(crate) fn parse_value(text: &str) -> Value {
    parse_override(text).unwrap_or_else(|_| Value::String(text.to_string()))
}

/// An override's value as TOML: a number, boolean, list, inline table or
/// quoted string; other text is a bare string (`--set title=Run 3`). Text
/// that opens a list, table or quoted string and does not close it is an
/// error naming what is wrong and where (column 1 is the value's first
/// character).
pub(crate) fn parse_override(text: &str) -> Result<Value, String> {
    const PREFIX: &str = "v = ";
    let doc = format!("{PREFIX}{text}");
    match doc.parse::<Table>() {
        // Text past the value (`3000\npinion.teeth = 3`) would be keys of
        // their own, dropped without a word: one override is one value.
        Ok(t) if t.len() > 1 || !t.contains_key("v") => Err(format!(
            "more than one TOML value in `{}`: give one PATH=VALUE per override",
            text.escape_debug()
        )),
        Ok(mut t) => Ok(t
            .remove("v")
            .unwrap_or_else(|| Value::String(text.to_string()))),
        Err(e) if text.trim_start().starts_with(['[', '{', '"', '\'']) => {
            let column = e
                .span()
                .map_or(1, |s| s.start.saturating_sub(PREFIX.len()) + 1);
            Err(format!(
                "not a TOML value: {} at column {column} of `{text}`",
                e.message()
                    .lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty())
                    .collect::<Vec<_>>()
                    .join(", ")
                    .trim_end_matches('.')
            ))
        }
        Err(_) => Ok(Value::String(text.to_string())),
    }
}

pub(crate) fn set_path(table: &mut Table, path: &str, value: Value) -> Result<(), String> {
    // In [sweep] the rest of the path is one key: `sweep.operating.speed_rpm`
    // sets the list swept over `operating.speed_rpm`.
    if let Some(rest) = path.strip_prefix("sweep.") {
        let sweep = table
            .entry("sweep")
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(sweep) = sweep else {
            return Err("`sweep` is a value, not a table".into());
        };
        remove_nested(sweep, rest);
        sweep.insert(rest.to_string(), value);
        return Ok(());
    }
    // So in [monte_carlo.vary]: `monte_carlo.vary.mesh.backlash_um` draws
    // `mesh.backlash_um` (quotes around the path are optional).
    if let Some(rest) = path.strip_prefix("monte_carlo.vary.") {
        let rest = rest.trim_matches('"');
        let mc = table
            .entry("monte_carlo")
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(mc) = mc else {
            return Err("`monte_carlo` is a value, not a table".into());
        };
        let vary = mc
            .entry("vary")
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(vary) = vary else {
            return Err("`monte_carlo.vary` is a value, not a table".into());
        };
        remove_nested(vary, rest);
        vary.insert(rest.to_string(), value);
        return Ok(());
    }
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("expected a dotted path such as operating.speed_rpm".into());
    }
    let mut t = table;
    for part in &parts[..parts.len() - 1] {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            _ => return Err(format!("`{part}` is a value, not a table")),
        };
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Removes a nested spelling (`[sweep.operating] speed_rpm = ...`) of a swept path.
pub(crate) fn remove_nested(sweep: &mut Table, path: &str) {
    if let Some((head, tail)) = path.split_once('.') {
        if let Some(Value::Table(inner)) = sweep.get_mut(head) {
            inner.remove(tail);
            remove_nested(inner, tail);
            if inner.is_empty() {
                sweep.remove(head);
            }
        }
    }
}

/// Why `path` cannot be swept, if it cannot: what applies to the whole run
/// (the output settings, the run's title and description, the
/// continuation that orders the sweep) would label the cases differently
/// and give them the same results.
fn unsweepable(path: &str) -> Option<String> {
    let head = path.split('.').next().unwrap_or(path);
    match head {
        "output" => Some(format!(
            "the output settings apply to the whole run and cannot be swept; set {path} once, or run one sweep per value"
        )),
        "title" | "description" => Some(format!(
            "{head} names the whole run and cannot be swept"
        )),
        "continuation" => Some(
            "[continuation] orders the sweep itself and cannot be swept; run one sweep per setting".into(),
        ),
        _ => None,
    }
}

/// A list of values as the message shows it.
fn short_list(values: &[Value]) -> String {
    short(&Value::Array(values.to_vec()))
}

pub(crate) fn flatten_sweep(
    t: &Table,
    prefix: &str,
    out: &mut Vec<(String, Vec<Value>)>,
) -> Result<(), (String, String, String)> {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Array(a) => {
                if out.iter().any(|(p, _)| p == &path) {
                    return Err((format!("\"{path}\""), String::new(), "swept twice".into()));
                }
                out.push((path, a.clone()))
            }
            Value::Table(inner) => flatten_sweep(inner, &path, out)?,
            other => {
                return Err((
                    format!("\"{path}\""),
                    short(other),
                    "expected a list of values to sweep".into(),
                ))
            }
        }
    }
    Ok(())
}

pub(crate) fn resolve_continuation(
    v: &Value,
    axes: &[(String, Vec<Value>)],
    source: &str,
) -> Result<Continuation, ConfigError> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Raw {
        parameter: String,
        #[serde(default = "up_down")]
        direction: String,
    }
    fn up_down() -> String {
        "up-down".into()
    }
    let mut t = Table::new();
    t.insert("continuation".into(), v.clone());
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Wrap {
        continuation: Raw,
    }
    let w: Wrap = from_table(&t, source)?;
    let raw = w.continuation;
    if !axes.iter().any(|(p, _)| p == &raw.parameter) {
        return Err(ConfigError::Invalid {
            source_name: source.into(),
            key: "continuation.parameter".into(),
            value: format!("{:?}", raw.parameter),
            message: "expected one of the swept paths of [sweep]".into(),
        });
    }
    let direction = Direction::from_name(&raw.direction).ok_or_else(|| ConfigError::Invalid {
        source_name: source.into(),
        key: "continuation.direction".into(),
        value: format!("{:?}", raw.direction),
        message: "expected \"up\", \"down\" or \"up-down\"".into(),
    })?;
    Ok(Continuation {
        parameter: raw.parameter,
        direction,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_override_is_one_value_and_text_past_it_is_refused() {
        assert_eq!(parse_override("3000"), Ok(Value::Integer(3000)));
        assert_eq!(parse_override("Run 3"), Ok(Value::String("Run 3".into())));
        for text in [
            "3000\npinion.teeth=3",
            "3000\n[pinion]\nteeth = 3",
            "1\r\nx = 2",
        ] {
            let e = parse_override(text).unwrap_err();
            assert!(
                e.starts_with(&format!(
                    "more than one TOML value in `{}`",
                    text.escape_debug()
                )),
                "{e}"
            );
            assert!(e.ends_with("give one PATH=VALUE per override"), "{e}");
        }
    }
}
