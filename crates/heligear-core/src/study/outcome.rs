//! Typed outcomes: what a finished run of a study yields, for every front
//! and every output format to write as it likes.

use super::{Case, Study};
use crate::error::SimulationError;
use crate::measures::{Metrics, Regime};
use crate::solve::Simulation;
use serde::Serialize;
use std::borrow::Cow;

/// Direction of a continuation branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Branch {
    /// Parameter increasing.
    Up,
    /// Parameter decreasing.
    Down,
}

impl Branch {
    /// `up` or `down`.
    pub fn name(self) -> &'static str {
        match self {
            Branch::Up => "up",
            Branch::Down => "down",
        }
    }

    /// Parses `up` or `down`.
    pub fn from_name(name: &str) -> Option<Branch> {
        [Branch::Up, Branch::Down]
            .into_iter()
            .find(|b| b.name() == name)
    }
}

/// Which run of a study: a case, or a case on a continuation branch.
///
/// Keys order as a study's summary lists its rows: by branch (none, then
/// up, then down), then by case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct RunKey {
    /// The continuation branch, when the study has one.
    pub branch: Option<Branch>,
    /// Index of the case in the study.
    pub case: usize,
}

impl RunKey {
    /// The run's name: the case's (`case-003`), with the branch for a
    /// continuation run (`case-003-up`).
    pub fn name<'a>(&self, case: &'a Case) -> Cow<'a, str> {
        match self.branch {
            None => Cow::Borrowed(&case.name),
            Some(b) => Cow::Owned(format!("{}-{}", case.name, b.name())),
        }
    }

    /// The run's name in `study`, without making its case.
    pub fn name_in(&self, study: &Study) -> String {
        let name = study.case_name(self.case);
        match self.branch {
            None => name,
            Some(b) => format!("{name}-{}", b.name()),
        }
    }

    /// Every run of a study, in summary order: one per case, or one per
    /// case and branch of a continuation.
    pub fn all(study: &Study) -> Vec<RunKey> {
        let cases = 0..study.case_count();
        match &study.continuation {
            None => cases.map(|case| RunKey { branch: None, case }).collect(),
            Some(c) => {
                let mut keys = Vec::with_capacity(2 * study.case_count());
                for (go, branch) in [
                    (c.direction.goes_up(), Branch::Up),
                    (c.direction.goes_down(), Branch::Down),
                ] {
                    if go {
                        keys.extend(cases.clone().map(|case| RunKey {
                            branch: Some(branch),
                            case,
                        }));
                    }
                }
                keys
            }
        }
    }
}

/// What a run that went to its end measured.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The numbers of its summary row.
    pub metrics: Metrics,
    /// Periodicity and contact regime.
    pub regime: Regime,
    /// The state it ended in (where a continuation successor starts).
    pub final_state: Vec<f64>,
    /// The whole record, when the run keeps it.
    pub record: Option<Simulation>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status<'a> {
    /// It went to its end.
    Ok,
    /// It stopped (diverged), and why.
    Failed(&'a SimulationError),
}

impl Status<'_> {
    /// `ok`, or the message of the failure.
    pub fn text(&self) -> Cow<'static, str> {
        match self {
            Status::Ok => Cow::Borrowed("ok"),
            Status::Failed(e) => Cow::Owned(e.to_string()),
        }
    }
}

/// A finished run of a study.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Which run.
    pub key: RunKey,
    /// What it measured, or why it stopped.
    pub result: Result<Measured, SimulationError>,
}

impl Outcome {
    /// How the run ended.
    pub fn status(&self) -> Status<'_> {
        match &self.result {
            Ok(_) => Status::Ok,
            Err(e) => Status::Failed(e),
        }
    }

    /// The metrics, when the run went to its end.
    pub fn metrics(&self) -> Option<&Metrics> {
        self.result.as_ref().ok().map(|m| &m.metrics)
    }

    /// The final state, when the run went to its end.
    pub fn final_state(&self) -> Option<&[f64]> {
        self.result.as_ref().ok().map(|m| m.final_state.as_slice())
    }

    /// The outcome with the ISO 6336-1 method B `K_v` of its case in its
    /// metrics ([`Study::iso_dynamic_factors`](super::Study::iso_dynamic_factors)).
    pub fn with_iso_dynamic_factor(mut self, kv: Option<f64>) -> Outcome {
        if let Ok(m) = &mut self.result {
            m.metrics = m.metrics.clone().with_iso_dynamic_factor(kv);
        }
        self
    }

    /// The outcome of a full simulation (its record kept when `keep`).
    pub fn of_simulation(
        key: RunKey,
        result: Result<Simulation, SimulationError>,
        keep: bool,
    ) -> Outcome {
        Outcome {
            key,
            result: result.map(|sim| Measured {
                metrics: sim.metrics(),
                regime: sim.regime(),
                final_state: sim.final_state.clone(),
                record: keep.then_some(sim),
            }),
        }
    }

    /// The outcome of a summary-path run.
    pub fn of_summary(
        key: RunKey,
        result: Result<crate::measures::Summary, SimulationError>,
    ) -> Outcome {
        Outcome {
            key,
            result: result.map(|s| Measured {
                metrics: s.metrics(),
                regime: s.regime(),
                final_state: s.final_state,
                record: None,
            }),
        }
    }
}
