//! The unit of every column a run folder's tables hold, by table: what
//! `run.json` records under `units`, so that a reader needs no other
//! document to know what a number means.

use super::monte_carlo::{statistics_header, EXCEEDANCE_HEADER, SENSITIVITY_HEADER};
use super::{
    poincare_columns, spectrum_columns, state_columns, timeseries_columns, SummarySchema,
    HYSTERESIS_HEADER, JUMPS_HEADER,
};
use crate::study::Study;
use serde::Serialize;

/// One column and its unit: `s`, `m/s^2`, `N`, `m`, `m/s`, `um`, `rad/s^2`,
/// `Hz`, `g`, `dimensionless`, `1` (orders, counts, shares), `text`, or
/// `as its key` (a swept or drawn input, in the unit its key names:
/// `speed_rpm`, `backlash_um`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ColumnUnit {
    /// The column's name, as in the table's header.
    pub column: String,
    /// Its unit.
    pub unit: String,
}

/// The columns of each table of `study`'s folder with their units, tables
/// by file stem (`summary`, `timeseries`, `spectrum`, `poincare`, `jumps`
/// for a sweep, `hysteresis` and `final_states` for a continuation, and
/// `statistics`, `exceedance` and `sensitivity` for a Monte Carlo study,
/// whose values are in the unit of the metric of their row).
pub fn units(study: &Study) -> Vec<(&'static str, Vec<ColumnUnit>)> {
    let schema = SummarySchema::of(study);
    let map = &*schema.map;
    let unit = |column: &str, unit: &str| ColumnUnit {
        column: column.to_string(),
        unit: unit.to_string(),
    };
    let mut summary = vec![unit("case", "text"), unit("status", "text")];
    if schema.branches {
        summary.push(unit("branch", "text"));
    }
    summary.extend(schema.sweep_paths.iter().map(|p| unit(p, "as its key")));
    summary.extend(
        schema
            .metric_columns()
            .iter()
            .map(|m| unit(&m.name, m.unit)),
    );
    let specs = |v: Vec<super::ColumnSpec>| v.iter().map(|c| unit(&c.name, c.unit)).collect();
    let mut tables = vec![
        ("summary", summary),
        ("timeseries", specs(timeseries_columns(map))),
        ("spectrum", specs(spectrum_columns(map))),
        ("poincare", specs(poincare_columns(map))),
    ];
    // A jump's values are in the unit of its column (a metric) and of its
    // parameter (a swept input).
    let step_unit = |c: &str| match c {
        "parameter" | "branch" | "others" | "column" | "kind" | "basis" => "text",
        "from" | "to" | "refined_from" | "refined_to" => "as its key",
        "value_from" | "value_to" | "increment" | "trend" => "the column's",
        _ => "1",
    };
    if !study.sweep_paths.is_empty() && study.monte_carlo.is_none() {
        tables.push((
            "jumps",
            JUMPS_HEADER
                .iter()
                .map(|&c| unit(c, step_unit(c)))
                .collect(),
        ));
    }
    if study.continuation.is_some() {
        tables.push((
            "hysteresis",
            HYSTERESIS_HEADER
                .iter()
                .map(|&c| unit(c, step_unit(c)))
                .collect(),
        ));
        let mut states = vec![unit("case", "text")];
        states.extend(
            state_columns(map)
                .iter()
                .map(|(_, c)| unit(&c.name, c.unit)),
        );
        tables.push(("final_states", states));
    }
    if study.monte_carlo.is_some() {
        let of_metric = "the metric's";
        let mut stats: Vec<ColumnUnit> = statistics_header()
            .iter()
            .map(|c| match c.as_str() {
                "metric" => unit(c, "text"),
                "samples" => unit(c, "1"),
                _ => unit(c, of_metric),
            })
            .collect();
        stats.shrink_to_fit();
        tables.push(("statistics", stats));
        tables.push((
            "exceedance",
            EXCEEDANCE_HEADER
                .iter()
                .map(|&c| match c {
                    "metric" => unit(c, "text"),
                    "limit" => unit(c, of_metric),
                    _ => unit(c, "1"),
                })
                .collect(),
        ));
        tables.push((
            "sensitivity",
            SENSITIVITY_HEADER
                .iter()
                .map(|&c| match c {
                    "input" | "metric" => unit(c, "text"),
                    _ => unit(c, "1"),
                })
                .collect(),
        ));
    }
    tables
}
