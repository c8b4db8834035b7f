//! The layout of a run folder: its file names, the column schema of each
//! table, and typed records of their rows.
//!
//! This is the one place that names a file or a column. The CSV encoding of
//! the records is in [`csv`], used only where text meets a file: the CLI's
//! CSV sink, the readers of a finished folder (resume, plots), and Python's
//! `Sweep.to_csv`. Everything inside heligear passes the typed records.
//!
//! A folder holds:
//!
//! | file | one row per | columns |
//! |---|---|---|
//! | `summary.csv` | run | [`SummarySchema::header`] |
//! | `analysis.csv` | run | [`ANALYSIS_HEADER`] |
//! | `final_states.csv` (continuation) | run | [`final_states_header`] |
//! | `jumps.csv` | jump | [`JUMPS_HEADER`] |
//! | `hysteresis.csv` (continuation) | band | [`HYSTERESIS_HEADER`] |
//! | `cases/<run>/timeseries.csv` | sample | [`timeseries_header`] |
//! | `cases/<run>/spectrum.csv` | bin | [`spectrum_header`] |
//! | `cases/<run>/poincare.csv` | period of the excitation | [`poincare_header`] |
//! | `run.json` | | the config, its hash, the parameters, progress |

pub mod csv;
pub mod tables;

use crate::measures::{Impact, Metrics, Periodicity, Regime};
use crate::study::outcome::{Branch, Outcome, RunKey};
use crate::study::Study;
use crate::vocab::{Channel, STATE_COLUMNS};

/// Stem of the summary table (`summary.csv`, `summary.partial.csv`).
pub const SUMMARY: &str = "summary";
/// Stem of the per-run analysis table.
pub const ANALYSIS: &str = "analysis";
/// Stem of the final states of a continuation.
pub const FINAL_STATES: &str = "final_states";
/// The jumps found along the swept parameters.
pub const JUMPS_FILE: &str = "jumps.csv";
/// The hysteresis bands of a continuation.
pub const HYSTERESIS_FILE: &str = "hysteresis.csv";
/// What was run and how far it got.
pub const RUN_JSON: &str = "run.json";
/// The folder of the per-run files.
pub const CASES_DIR: &str = "cases";
/// A run's time series.
pub const TIMESERIES_FILE: &str = "timeseries.csv";
/// A run's spectra.
pub const SPECTRUM_FILE: &str = "spectrum.csv";
/// A run's Poincaré section.
pub const POINCARE_FILE: &str = "poincare.csv";
/// The folder of the plots.
pub const PLOTS_DIR: &str = "plots";

/// The finished table of a stem: `summary.csv`.
pub fn finished_file(stem: &str) -> String {
    format!("{stem}.csv")
}

/// The table of a stem while its run goes on: `summary.partial.csv`.
pub fn partial_file(stem: &str) -> String {
    format!("{stem}.partial.csv")
}

/// Columns of `analysis.csv`: the run, its regime, and the fingerprint of
/// the case's resolved parameters ([`Study::case_fingerprint`]) that a
/// resume checks against its plan.
pub const ANALYSIS_HEADER: [&str; 6] = [
    "case",
    "periodicity",
    "impact",
    "separation_fraction",
    "backside_fraction",
    "params_hash",
];

/// Columns of `jumps.csv`.
pub const JUMPS_HEADER: [&str; 10] = [
    "parameter",
    "branch",
    "others",
    "column",
    "from",
    "to",
    "value_from",
    "value_to",
    "increment",
    "trend",
];

/// Columns of `hysteresis.csv`.
pub const HYSTERESIS_HEADER: [&str; 6] = [
    "parameter",
    "others",
    "column",
    "from",
    "to",
    "max_relative_difference",
];

/// Columns of `final_states.csv`: the run, then the state with units.
pub fn final_states_header() -> Vec<String> {
    std::iter::once("case".to_string())
        .chain(STATE_COLUMNS.iter().map(|s| s.to_string()))
        .collect()
}

/// The series of `timeseries.csv`, in order, with their units in the name.
pub fn timeseries_header() -> Vec<String> {
    let mut h = vec!["time_s".to_string()];
    h.extend(Channel::ALL.iter().map(|c| format!("{}_m_s2", c.name())));
    h.extend(
        [
            "mesh_force_n",
            "contact_force_n",
            "mesh_deflection_m",
            "transmission_error_m",
            "pinion_angular_acceleration_rad_s2",
            "gear_angular_acceleration_rad_s2",
            "dynamic_transmission_error_um",
        ]
        .map(String::from),
    );
    h.extend(BEARING_FORCE_COLUMNS.map(String::from));
    h
}

/// The support force columns of `timeseries.csv`, in support order (pinion
/// y, gear y, pinion z, gear z): `k q + c q'`, N.
pub const BEARING_FORCE_COLUMNS: [&str; 4] = [
    "pinion_y_bearing_force_n",
    "gear_y_bearing_force_n",
    "pinion_z_bearing_force_n",
    "gear_z_bearing_force_n",
];

/// Columns of `spectrum.csv`: frequency, mesh order, the shaft orders of
/// the bin (`pinion_order = mesh_order z_p`, `gear_order = mesh_order z_g`:
/// multiples of the pinion's and the gear's rotation frequency), each
/// channel in g.
pub fn spectrum_header() -> Vec<String> {
    let mut h = ["frequency_hz", "mesh_order", "pinion_order", "gear_order"]
        .map(String::from)
        .to_vec();
    h.extend(Channel::ALL.iter().map(|c| format!("{}_g", c.name())));
    h
}

/// Columns of `poincare.csv`: the period index, then the state with units.
pub fn poincare_header() -> Vec<String> {
    std::iter::once("mesh_period".to_string())
        .chain(STATE_COLUMNS.iter().map(|s| s.to_string()))
        .collect()
}

/// The columns of a study's summary table: `case, status, [branch,]` the
/// swept paths, the metrics.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SummarySchema {
    /// The swept paths, in config order.
    pub sweep_paths: Vec<String>,
    /// Whether rows carry a continuation branch.
    pub branches: bool,
    /// Whether the metrics have the shaft block (per-tooth errors; every
    /// case of a study has them or none does).
    pub shaft_orders: bool,
}

impl SummarySchema {
    /// The schema of a study's summary.
    pub fn of(study: &Study) -> Self {
        SummarySchema {
            sweep_paths: study.sweep_paths.clone(),
            branches: study.continuation.is_some(),
            shaft_orders: study
                .cases
                .first()
                .is_some_and(|c| c.pair.shaft_teeth().is_some()),
        }
    }

    /// The metric columns of this schema.
    pub fn metric_names(&self) -> Vec<String> {
        Metrics::names_for(self.shaft_orders)
    }

    /// The column names.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["case".to_string(), "status".to_string()];
        if self.branches {
            h.push("branch".into());
        }
        h.extend(self.sweep_paths.iter().cloned());
        h.extend(self.metric_names());
        h
    }

    /// The schema of a header read back from a file: the swept paths are
    /// the columns between `status` (or `branch`) and the first metric.
    /// `None` when the header is not a summary's.
    pub fn from_header(header: &[String]) -> Option<Self> {
        if header.first().map(String::as_str) != Some("case")
            || header.get(1).map(String::as_str) != Some("status")
        {
            return None;
        }
        let branches = header.get(2).map(String::as_str) == Some("branch");
        let first = 2 + usize::from(branches);
        // With the shaft block the header ends in its last column.
        let shaft_orders = header.last().map(String::as_str) == Some("min_pair_contact_fraction");
        let metrics = Metrics::names_for(shaft_orders);
        let paths = header.len().checked_sub(metrics.len())?;
        if paths < first || header[paths..] != metrics[..] {
            return None;
        }
        Some(SummarySchema {
            sweep_paths: header[first..paths].to_vec(),
            branches,
            shaft_orders,
        })
    }
}

/// One row of the summary table.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRecord {
    /// The run's name (`case-003`, `case-003-up`).
    pub name: String,
    /// `ok`, or the message of the failure.
    pub status: String,
    /// The continuation branch, in a continuation's summary.
    pub branch: Option<Branch>,
    /// The swept values as the summary shows them (strings without quotes).
    pub values: Vec<String>,
    /// The metrics; `None` for a failed run.
    pub metrics: Option<Metrics>,
}

impl SummaryRecord {
    /// The record of a finished run of `study`.
    pub fn of(study: &Study, outcome: &Outcome) -> Self {
        let case = &study.cases[outcome.key.case];
        SummaryRecord {
            name: outcome.key.name(case).into_owned(),
            status: outcome.status().text().into_owned(),
            branch: outcome.key.branch,
            values: case.values.iter().map(|v| v.label().to_string()).collect(),
            metrics: outcome.metrics().copied(),
        }
    }

    /// Whether the run went to its end.
    pub fn is_ok(&self) -> bool {
        self.status == "ok"
    }
}

/// One row of `analysis.csv`: the regime of a finished run, or nothing for
/// a failed one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisRecord {
    /// Periodicity and contact regime.
    pub regime: Regime,
    /// Share of the record with the teeth apart.
    pub separation_fraction: f64,
    /// Share of the record in back-side contact.
    pub backside_fraction: f64,
}

impl AnalysisRecord {
    /// The analysis of a finished run, `None` for a failed one.
    pub fn of(outcome: &Outcome) -> Option<Self> {
        let m = outcome.result.as_ref().ok()?;
        Some(AnalysisRecord {
            regime: m.regime,
            separation_fraction: m.metrics.separation_fraction,
            backside_fraction: m.metrics.backside_fraction,
        })
    }
}

/// The run keys of a study by run name, for reading rows back.
pub fn keys_by_name(study: &Study) -> std::collections::BTreeMap<String, RunKey> {
    RunKey::all(study)
        .into_iter()
        .map(|k| (k.name(&study.cases[k.case]).into_owned(), k))
        .collect()
}

/// Parses the periodicity as `analysis.csv` writes it.
pub fn parse_periodicity(text: &str) -> Option<Periodicity> {
    match text {
        "aperiodic" => return Some(Periodicity::Aperiodic),
        "undetermined" => return Some(Periodicity::Undetermined),
        _ => {}
    }
    text.strip_prefix("period-")?
        .parse()
        .ok()
        .filter(|&n| n >= 1)
        .map(Periodicity::Period)
}

/// Parses the contact regime as `analysis.csv` writes it.
pub fn parse_impact(text: &str) -> Option<Impact> {
    [
        Impact::NoImpact,
        Impact::SingleSided,
        Impact::DoubleSided,
        Impact::BackSide,
    ]
    .into_iter()
    .find(|i| i.to_string() == text)
}

#[cfg(test)]
mod impact_tests {
    use super::*;

    #[test]
    fn every_contact_regime_reads_back_as_written() {
        for i in [
            Impact::NoImpact,
            Impact::SingleSided,
            Impact::DoubleSided,
            Impact::BackSide,
        ] {
            assert_eq!(parse_impact(&i.to_string()), Some(i));
        }
    }
}
