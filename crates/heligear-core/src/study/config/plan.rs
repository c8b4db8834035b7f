//! The plan of a study: the base config, its swept axes or Monte Carlo
//! draws, and what makes case `i` of them when it is asked for.
//!
//! A plan holds no case. Case `i` is made from the base table, the values
//! it picks on each axis (the first axis varying slowest) or the inputs
//! drawn from sample `i`'s own stream, resolved as any config is; the same
//! index gives the same case every time it is made, in any order, on any
//! thread. The data files a config names are read once per plan.

use super::check::value_text;
use super::expand::{same_fault, set_path};
use super::files::Files;
use super::monte_carlo::{MonteCarlo, GEAR_SEED_PATH};
use super::raw::{deserialize, deserialize_quick, RawAny};
use super::resolve::resolve_any;
use crate::error::ConfigError;
use crate::study::{Case, CaseReport, SweptValue};
use toml::{Table, Value};

/// What a case's step note says, and the step count it keeps, when the
/// step guard's verdict is recorded rather than enforced (`params`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StepVerdict {
    /// The step count the config gives, kept by every case.
    pub(crate) given: Option<usize>,
    /// The step note of every case.
    pub(crate) note: String,
}

/// The cases of a study, made on demand.
#[derive(Debug)]
pub(crate) struct Plan {
    source_name: String,
    base: Table,
    raw: RawAny,
    axes: Vec<(String, Vec<Value>)>,
    monte_carlo: Option<MonteCarlo>,
    files: Files,
    count: usize,
    width: usize,
    steps: Option<StepVerdict>,
}

impl Plan {
    /// The plan of `count` cases over `axes` (or the samples of
    /// `monte_carlo`), each from `base` (`raw` is `base` deserialised).
    pub(crate) fn new(
        source_name: &str,
        base: Table,
        raw: RawAny,
        axes: Vec<(String, Vec<Value>)>,
        monte_carlo: Option<MonteCarlo>,
        files: Files,
        count: usize,
    ) -> Plan {
        Plan {
            source_name: source_name.to_string(),
            width: format!("{}", count.saturating_sub(1)).len().max(3),
            base,
            raw,
            axes,
            monte_carlo,
            files,
            count,
            steps: None,
        }
    }

    /// The plan with the step guard's verdict recorded in every case.
    pub(crate) fn with_step_verdict(mut self, verdict: StepVerdict) -> Plan {
        self.steps = Some(verdict);
        self
    }

    /// Number of cases.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// The name of case `index` (`case-003`): as wide as the largest index,
    /// three digits at least.
    pub(crate) fn name(&self, index: usize) -> String {
        format!("case-{index:0w$}", w = self.width)
    }

    /// What case `index` sets: the value it picks on each axis, then the
    /// inputs drawn for it, each with its path.
    fn assignments(&self, index: usize) -> Vec<(String, Value)> {
        let mut picks = vec![0usize; self.axes.len()];
        let mut rem = index;
        for (k, (_, vals)) in self.axes.iter().enumerate().rev() {
            picks[k] = rem % vals.len();
            rem /= vals.len();
        }
        let mut set: Vec<(String, Value)> = self
            .axes
            .iter()
            .zip(picks)
            .map(|((path, vals), k)| (path.clone(), vals[k].clone()))
            .collect();
        if let Some(mc) = &self.monte_carlo {
            set.extend(mc.sample(index));
        }
        set
    }

    /// The swept (or drawn) values of case `index`, without resolving it.
    pub(crate) fn values(&self, index: usize) -> Vec<SweptValue> {
        self.assignments(index)
            .iter()
            .map(|(path, v)| SweptValue::new(path, v))
            .collect()
    }

    /// The config table of case `index`, with its values.
    fn table(&self, index: usize) -> Result<(Table, Vec<SweptValue>), ConfigError> {
        let source_name = self.source_name.as_str();
        let invalid = |key: &str, value: String, message: String| ConfigError::Invalid {
            source_name: source_name.to_string(),
            key: key.to_string(),
            value,
            message,
        };
        let mut table = self.base.clone();
        let mut values = Vec::new();
        let drawn = |path: &str| {
            if path == GEAR_SEED_PATH {
                "monte_carlo.random_gears".to_string()
            } else {
                format!("monte_carlo.vary.\"{path}\"")
            }
        };
        if let Some(gears) = self
            .monte_carlo
            .as_ref()
            .and_then(|m| m.random_gears_table())
        {
            set_path(&mut table, "pitch_error.random", gears)
                .map_err(|m| invalid(&drawn(GEAR_SEED_PATH), String::new(), m))?;
        }
        for (path, v) in self.assignments(index) {
            values.push(SweptValue::new(&path, &v));
            let key = if self.monte_carlo.is_some() {
                drawn(&path)
            } else {
                format!("sweep.\"{path}\"")
            };
            set_path(&mut table, &path, v.clone()).map_err(|m| invalid(&key, value_text(&v), m))?;
        }
        Ok((table, values))
    }

    /// Case `index`, validated and resolved, with its report.
    pub(crate) fn make(&self, index: usize) -> Result<(Case, CaseReport), ConfigError> {
        let source_name = self.source_name.as_str();
        let (table, values) = self.table(index)?;
        let case_source = if values.is_empty() {
            source_name.to_string()
        } else {
            let desc: Vec<String> = values
                .iter()
                .map(|v| format!("{} = {}", v.path, v.text))
                .collect();
            let what = if self.monte_carlo.is_some() {
                "sample"
            } else {
                "sweep case"
            };
            format!("{source_name} ({what} {index}: {})", desc.join(", "))
        };
        let case_raw = if values.is_empty() {
            self.raw.clone()
        } else {
            // The table is given away to the quick path; a refused case's
            // table is made again for the message.
            match deserialize_quick(table) {
                Some(raw) => raw,
                None => deserialize(&self.table(index)?.0, &case_source)?,
            }
        };
        let r = resolve_any(&case_raw, &case_source, &self.files).map_err(|e| {
            // A fault of the base values is reported as the file's, not
            // as the first sweep case's: the sweep is not what is wrong.
            if values.is_empty() {
                return e;
            }
            match resolve_any(&self.raw, source_name, &self.files) {
                Err(base) if same_fault(&base, &e) => base,
                _ => e,
            }
        })?;
        let mut case = Case {
            index,
            name: self.name(index),
            values,
            pair: r.pair,
            system: r.system,
            solver: r.solver,
        };
        let mut report = CaseReport {
            step_note: r.step_note,
            geometry: r.geometry,
            provenance: r.provenance,
            warnings: r.warnings,
        };
        if let Some(v) = &self.steps {
            if let Some(n) = v.given {
                case.solver.steps_per_mesh_period = n;
            }
            report.step_note = v.note.clone();
        }
        Ok((case, report))
    }
}
