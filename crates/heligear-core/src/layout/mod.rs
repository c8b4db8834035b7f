//! The layout of a run folder: its file names, the column schema of each
//! table, and typed records of their rows.
//!
//! This is the one place that names a file or a column. The names come
//! from the study's map of coordinates ([`CoordinateMap`]: its channels,
//! meshes, bodies, supports and state) in its [`Form`]: a physical study's
//! columns carry their SI unit in the name (`time_s`, `torsional_m_s2`,
//! `torsional_rms_g`); the dimensionless form's are dimensionless and hold
//! its one channel only (`tau`, `delta_pp`, `delta_pp_rms`).
//! [`SummarySchema`] carries the map, so that a folder read back knows it
//! from its summary's header.
//!
//! The CSV encoding of the records is in [`csv`], used only where text
//! meets a file: the CLI's CSV sink, the readers of a finished folder
//! (resume, plots), and Python's `Sweep.to_csv`. Everything inside heligear
//! passes the typed records.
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
//! | `statistics.csv` (Monte Carlo) | metric | [`monte_carlo::statistics_header`] |
//! | `exceedance.csv` (Monte Carlo with limits) | limit | [`monte_carlo::EXCEEDANCE_HEADER`] |
//! | `sensitivity.csv` (Monte Carlo) | input and metric | [`monte_carlo::SENSITIVITY_HEADER`] |
//! | `cases/<run>/timeseries.csv` | sample | [`timeseries_header`] |
//! | `cases/<run>/spectrum.csv` | bin | [`spectrum_header`] |
//! | `cases/<run>/poincare.csv` | period of the excitation | [`poincare_header`] |
//! | `run.json` | | the config, its hash, the parameters, progress |

pub mod csv;
pub mod monte_carlo;
pub mod tables;
pub mod units;

use crate::measures::metrics::MetricColumn;
use crate::measures::{Impact, Metrics, Periodicity, Regime};
use crate::study::outcome::{Branch, Outcome, RunKey};
use crate::study::Study;
use crate::system::CoordinateMap;
use crate::vocab::{Form, DIMENSIONLESS};
use std::sync::Arc;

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
/// The files of a run's folder in `cases/`, in the order they are written.
pub const CASE_FILES: [&str; 3] = [TIMESERIES_FILE, SPECTRUM_FILE, POINCARE_FILE];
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

/// Columns of `jumps.csv`: every steep step, its `kind` (`jump` or
/// `steep`), what the kind rests on (`basis`: `coexisting`, `refined`,
/// `not_refined`) and the bisection's last bracket and the share of the
/// step it still carries ([`crate::analysis::refine`]).
pub const JUMPS_HEADER: [&str; 15] = [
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
    "kind",
    "basis",
    "refined_from",
    "refined_to",
    "remaining_fraction",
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

/// A column of a per-run or state table: its name and its unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnSpec {
    /// The name, as in the CSV header (`time_s`, `tau`).
    pub name: String,
    /// The unit: `s`, `m/s^2`, `N`, `m`, `m/s`, `um`, `rad/s^2`, `Hz`, `g`,
    /// `dimensionless` (the scaled quantities of the dimensionless form),
    /// or `1` for orders, counts and shares.
    pub unit: &'static str,
}

impl ColumnSpec {
    fn new(name: impl Into<String>, unit: &'static str) -> Self {
        ColumnSpec {
            name: name.into(),
            unit,
        }
    }
}

fn names(columns: Vec<ColumnSpec>) -> Vec<String> {
    columns.into_iter().map(|c| c.name).collect()
}

/// A series of `timeseries.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Series {
    /// Time from the start of the integration: `time_s`, or `tau`.
    Time,
    /// Channel `c`'s acceleration: `<channel>_m_s2`, or `delta_pp`
    /// (`delta''`) for the torsional channel of the dimensionless form.
    Acceleration(usize),
    /// Mesh `m`'s normal force: `mesh_force_n`, or `mesh_force` (in units
    /// of `m_e b' omega_n^2 = k_m b'`).
    MeshForce(usize),
    /// Mesh `m`'s contact force: `contact_force_n`, or `contact_force`.
    ContactForce(usize),
    /// Mesh `m`'s normal deflection, `mesh_deflection_m` (physical form
    /// only: in the dimensionless form it is `delta` itself).
    MeshDeflection(usize),
    /// Mesh `m`'s transmission error `x - e`: `transmission_error_m`, or
    /// `delta` (`delta_5 = (x - e) / b'`).
    TransmissionError(usize),
    /// Body `b`'s angular acceleration, `<body>_angular_acceleration_rad_s2`
    /// (physical form only).
    AngularAcceleration(usize),
    /// Mesh `m`'s transmission error less its record mean:
    /// `dynamic_transmission_error_um`, or `delta_dynamic` (in `b'`).
    DynamicTransmissionError(usize),
    /// Support `i`'s force `k q + c q'`, `<support>_bearing_force_n`
    /// (physical form only: the dimensionless form's supports are rigid).
    BearingForce(usize),
    /// Entry `i` of the state at the sample, named as in
    /// [`state_columns`]: `y_p_m` .. `x_m`, `y_p_m_s` .. `x_m_s`; in the
    /// dimensionless form `x` and `dx_dtau` alone.
    State(usize),
}

impl Series {
    /// The series of `timeseries.csv` of `map`, in column order: time, the
    /// channels, each mesh's force, contact force, deflection and
    /// transmission error, each body's angular acceleration, each mesh's
    /// DTE, each support's force, the state.
    pub fn all(map: &CoordinateMap) -> Vec<Series> {
        let meshes = 0..map.meshes.len();
        let mut s: Vec<Series> = std::iter::once(Series::Time)
            .chain((0..map.channels.len()).map(Series::Acceleration))
            .collect();
        match map.form {
            Form::Physical => {
                for m in meshes.clone() {
                    s.extend([
                        Series::MeshForce(m),
                        Series::ContactForce(m),
                        Series::MeshDeflection(m),
                        Series::TransmissionError(m),
                    ]);
                }
                s.extend((0..map.bodies.len()).map(Series::AngularAcceleration));
                s.extend(meshes.map(Series::DynamicTransmissionError));
                s.extend((0..map.supports.len()).map(Series::BearingForce));
            }
            Form::Dimensionless => {
                for m in meshes.clone() {
                    s.extend([
                        Series::MeshForce(m),
                        Series::ContactForce(m),
                        Series::TransmissionError(m),
                    ]);
                }
                s.extend(meshes.map(Series::DynamicTransmissionError));
            }
        }
        s.extend(
            state_columns(map)
                .into_iter()
                .map(|(i, _)| Series::State(i)),
        );
        s
    }

    /// The column of the series in `map`'s form.
    pub fn column(self, map: &CoordinateMap) -> ColumnSpec {
        let prefix = |m: usize| map.meshes[m].prefix.as_str();
        let dimensionless = |name: String| ColumnSpec::new(name, DIMENSIONLESS);
        match (map.form, self) {
            (Form::Physical, Series::Time) => ColumnSpec::new("time_s", "s"),
            (Form::Dimensionless, Series::Time) => dimensionless("tau".into()),
            (Form::Physical, Series::Acceleration(c)) => {
                ColumnSpec::new(format!("{}_m_s2", map.channels[c].stem), "m/s^2")
            }
            (Form::Dimensionless, Series::Acceleration(c)) => {
                dimensionless(map.channels[c].stem.clone())
            }
            (Form::Physical, Series::MeshForce(m)) => {
                ColumnSpec::new(format!("{}mesh_force_n", prefix(m)), "N")
            }
            (Form::Dimensionless, Series::MeshForce(m)) => {
                dimensionless(format!("{}mesh_force", prefix(m)))
            }
            (Form::Physical, Series::ContactForce(m)) => {
                ColumnSpec::new(format!("{}contact_force_n", prefix(m)), "N")
            }
            (Form::Dimensionless, Series::ContactForce(m)) => {
                dimensionless(format!("{}contact_force", prefix(m)))
            }
            (_, Series::MeshDeflection(m)) => {
                ColumnSpec::new(format!("{}mesh_deflection_m", prefix(m)), "m")
            }
            (Form::Physical, Series::TransmissionError(m)) => {
                ColumnSpec::new(format!("{}transmission_error_m", prefix(m)), "m")
            }
            (Form::Dimensionless, Series::TransmissionError(m)) => {
                dimensionless(format!("{}delta", prefix(m)))
            }
            (_, Series::AngularAcceleration(b)) => ColumnSpec::new(
                format!("{}_angular_acceleration_rad_s2", map.bodies[b].name),
                "rad/s^2",
            ),
            (Form::Physical, Series::DynamicTransmissionError(m)) => {
                ColumnSpec::new(format!("{}dynamic_transmission_error_um", prefix(m)), "um")
            }
            (Form::Dimensionless, Series::DynamicTransmissionError(m)) => {
                dimensionless(format!("{}delta_dynamic", prefix(m)))
            }
            (_, Series::BearingForce(i)) => ColumnSpec::new(bearing_force_column(map, i), "N"),
            (_, Series::State(i)) => state_columns(map)
                .into_iter()
                .find(|(j, _)| *j == i)
                .map(|(_, c)| c)
                .unwrap_or_else(|| ColumnSpec::new(map.state_names()[i].clone(), "")),
        }
    }

    /// The column's name in `map`.
    pub fn name(self, map: &CoordinateMap) -> String {
        self.column(map).name
    }
}

/// The columns of `timeseries.csv` of `map`, in order.
pub fn timeseries_columns(map: &CoordinateMap) -> Vec<ColumnSpec> {
    Series::all(map)
        .into_iter()
        .map(|s| s.column(map))
        .collect()
}

/// The series of `timeseries.csv`, in order: with their units in the name
/// in the physical form, dimensionless in the dimensionless one.
pub fn timeseries_header(map: &CoordinateMap) -> Vec<String> {
    names(timeseries_columns(map))
}

/// The force column of support `i` of `map` in `timeseries.csv`: `k q + c
/// q'`, N (`pinion_y_bearing_force_n`).
pub fn bearing_force_column(map: &CoordinateMap, i: usize) -> String {
    format!("{}_bearing_force_n", map.supports[i].name)
}

/// A column of `spectrum.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpectrumColumn {
    /// The bin's frequency: `frequency_hz`, or `frequency_ratio`, the bin's
    /// angular frequency over the natural frequency, `omega / omega_n`.
    Frequency,
    /// The bin in mesh orders, `mesh_order`.
    MeshOrder,
    /// The bin in shaft orders of the first mesh's pinion, `pinion_order =
    /// mesh_order z_p` (physical form only).
    PinionOrder,
    /// The bin in shaft orders of the first mesh's gear, `gear_order =
    /// mesh_order z_g` (physical form only).
    GearOrder,
    /// Channel `c`'s single-sided amplitude: `<channel>_g`, or `delta_pp`.
    Amplitude(usize),
}

impl SpectrumColumn {
    /// The columns of `spectrum.csv` of `map`, in order.
    pub fn all(map: &CoordinateMap) -> Vec<SpectrumColumn> {
        let mut s = match map.form {
            Form::Physical => vec![
                SpectrumColumn::Frequency,
                SpectrumColumn::MeshOrder,
                SpectrumColumn::PinionOrder,
                SpectrumColumn::GearOrder,
            ],
            Form::Dimensionless => vec![SpectrumColumn::Frequency, SpectrumColumn::MeshOrder],
        };
        s.extend((0..map.channels.len()).map(SpectrumColumn::Amplitude));
        s
    }

    /// The column in `map`.
    pub fn column(self, map: &CoordinateMap) -> ColumnSpec {
        let form = map.form;
        match (form, self) {
            (Form::Physical, SpectrumColumn::Frequency) => ColumnSpec::new("frequency_hz", "Hz"),
            (Form::Dimensionless, SpectrumColumn::Frequency) => {
                ColumnSpec::new("frequency_ratio", DIMENSIONLESS)
            }
            (_, SpectrumColumn::MeshOrder) => ColumnSpec::new("mesh_order", "1"),
            (_, SpectrumColumn::PinionOrder) => {
                ColumnSpec::new(format!("{}_order", map.meshes[0].bodies[0]), "1")
            }
            (_, SpectrumColumn::GearOrder) => {
                ColumnSpec::new(format!("{}_order", map.meshes[0].bodies[1]), "1")
            }
            (_, SpectrumColumn::Amplitude(c)) => ColumnSpec::new(
                format!("{}{}", map.channels[c].stem, form.acceleration_suffix()),
                form.acceleration_unit(),
            ),
        }
    }

    /// The column's name in `map`.
    pub fn name(self, map: &CoordinateMap) -> String {
        self.column(map).name
    }
}

/// The columns of `spectrum.csv` of `map`, in order.
pub fn spectrum_columns(map: &CoordinateMap) -> Vec<ColumnSpec> {
    SpectrumColumn::all(map)
        .into_iter()
        .map(|c| c.column(map))
        .collect()
}

/// Columns of `spectrum.csv`: frequency, mesh order, the shaft orders of
/// the bin (`pinion_order = mesh_order z_p`, `gear_order = mesh_order z_g`:
/// multiples of the pinion's and the gear's rotation frequency), each
/// channel in g. In the dimensionless form: `frequency_ratio`
/// (`omega / omega_n`), `mesh_order`, and the amplitude of `delta''`,
/// `delta_pp`.
pub fn spectrum_header(map: &CoordinateMap) -> Vec<String> {
    names(spectrum_columns(map))
}

/// The entries of the state that the state tables of `map` (`poincare.csv`,
/// `final_states.csv`) hold, as `(index in the state, column)`: every
/// entry with its unit in the physical form; `x` (`x / b'`, that is
/// `delta + e_bar`) and `dx_dtau` in the dimensionless form, whose other
/// entries are held at zero by the rigid supports.
pub fn state_columns(map: &CoordinateMap) -> Vec<(usize, ColumnSpec)> {
    map.state_columns()
        .into_iter()
        .map(|(i, name, unit)| (i, ColumnSpec::new(name, unit)))
        .collect()
}

/// Columns of `final_states.csv`: the run, then the state.
pub fn final_states_header(map: &CoordinateMap) -> Vec<String> {
    std::iter::once("case".to_string())
        .chain(state_columns(map).into_iter().map(|(_, c)| c.name))
        .collect()
}

/// The columns of `poincare.csv` of `map`: the period index, then the
/// state.
pub fn poincare_columns(map: &CoordinateMap) -> Vec<ColumnSpec> {
    std::iter::once(ColumnSpec::new("mesh_period", "1"))
        .chain(state_columns(map).into_iter().map(|(_, c)| c))
        .collect()
}

/// Columns of `poincare.csv`: the period index, then the state.
pub fn poincare_header(map: &CoordinateMap) -> Vec<String> {
    names(poincare_columns(map))
}

/// The columns of a study's summary table: `case, status, [branch,]` the
/// swept paths, the metrics of the study's map.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SummarySchema {
    /// The map of the study: the names and units of every column of its
    /// folder (the per-run tables' too), in its form.
    pub map: Arc<CoordinateMap>,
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
            map: study.map(),
            sweep_paths: study.sweep_paths.clone(),
            branches: study.continuation.is_some(),
            shaft_orders: study.has_shaft_orders(),
        }
    }

    /// The form of the study's units.
    pub fn form(&self) -> Form {
        self.map.form
    }

    /// The metric columns of this schema, with their units.
    pub fn metric_columns(&self) -> Vec<MetricColumn> {
        Metrics::columns(&self.map, self.shaft_orders)
    }

    /// The names of the metric columns of this schema.
    pub fn metric_names(&self) -> Vec<String> {
        Metrics::names(&self.map, self.shaft_orders)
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

    /// The schema of a header read back from a file, of one of `maps`: the
    /// map is the one whose metric columns end it, the swept paths are the
    /// columns between `status` (or `branch`) and the first metric. `None`
    /// when the header is not a summary's of any of them.
    pub fn from_header_of(maps: &[Arc<CoordinateMap>], header: &[String]) -> Option<Self> {
        if header.first().map(String::as_str) != Some("case")
            || header.get(1).map(String::as_str) != Some("status")
        {
            return None;
        }
        let branches = header.get(2).map(String::as_str) == Some("branch");
        let first = 2 + usize::from(branches);
        // With the shaft block the header ends in its last column.
        let shaft_orders = header
            .last()
            .is_some_and(|h| h.ends_with("min_pair_contact_fraction"));
        maps.iter().find_map(|map| {
            let metrics = Metrics::names(map, shaft_orders);
            let paths = header.len().checked_sub(metrics.len())?;
            (paths >= first && header[paths..] == metrics[..]).then(|| SummarySchema {
                map: map.clone(),
                sweep_paths: header[first..paths].to_vec(),
                branches,
                shaft_orders,
            })
        })
    }

    /// [`from_header_of`](Self::from_header_of) the pair's maps, physical
    /// and dimensionless: the schema of a pair's summary.
    pub fn from_header(header: &[String]) -> Option<Self> {
        Self::from_header_of(&pair_maps(), header)
    }

    /// For a header that is not a summary's of this heligear
    /// ([`from_header`](Self::from_header) gives `None`) but holds a part
    /// of one form's metric columns and no column that is not one: the
    /// metric columns it lacks, in order (a summary written before they
    /// were added). `None` otherwise.
    pub fn missing_metrics(header: &[String]) -> Option<Vec<String>> {
        let shaft_orders = header.last().map(String::as_str) == Some("min_pair_contact_fraction");
        pair_maps()
            .into_iter()
            .filter_map(|map| {
                let metrics = Metrics::names(&map, shaft_orders);
                let at = header.iter().position(|h| *h == metrics[0])?;
                let tail = &header[at..];
                let known = tail.iter().all(|h| metrics.contains(h));
                let missing: Vec<String> = metrics
                    .iter()
                    .filter(|m| !tail.contains(m))
                    .cloned()
                    .collect();
                (known && !missing.is_empty()).then_some(missing)
            })
            .min_by_key(Vec::len)
    }
}

/// The maps of every pair, physical and dimensionless.
fn pair_maps() -> Vec<Arc<CoordinateMap>> {
    [Form::Physical, Form::Dimensionless]
        .map(|f| Arc::new(CoordinateMap::of_pair(f)))
        .to_vec()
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
        SummaryRecord {
            name: outcome.key.name_in(study),
            status: outcome.status().text().into_owned(),
            branch: outcome.key.branch,
            values: study
                .case_values(outcome.key.case)
                .iter()
                .map(|v| v.label().to_string())
                .collect(),
            metrics: outcome.metrics().cloned(),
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
            separation_fraction: m.metrics.meshes[0].separation_fraction,
            backside_fraction: m.metrics.meshes[0].backside_fraction,
        })
    }
}

/// The run keys of a study by run name, for reading rows back.
pub fn keys_by_name(study: &Study) -> std::collections::BTreeMap<String, RunKey> {
    RunKey::all(study)
        .into_iter()
        .map(|k| (k.name_in(study), k))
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

#[cfg(test)]
mod form_tests {
    use super::*;

    fn study(text: &str, name: &str) -> Study {
        crate::Config::from_toml_str(text, name)
            .unwrap()
            .study()
            .unwrap()
    }

    #[test]
    fn the_form_of_a_study_names_its_summary_and_reads_back_from_its_header() {
        let sdof = study(
            include_str!("../../../../configs/sdof-backlash.toml"),
            "sdof-backlash.toml",
        );
        let schema = SummarySchema::of(&sdof);
        assert_eq!(schema.form(), Form::Dimensionless);
        assert_eq!(
            schema.header()[2..5],
            ["branch", "dimensionless.omega", "delta_pp_rms"]
        );
        assert_eq!(SummarySchema::from_header(&schema.header()), Some(schema));
        let lumped = study(
            include_str!("../../../../configs/baseline-lumped.toml"),
            "baseline-lumped.toml",
        );
        let schema = SummarySchema::of(&lumped);
        assert_eq!(schema.form(), Form::Physical);
        assert_eq!(
            schema.metric_names(),
            Metrics::names(&CoordinateMap::of_pair(Form::Physical), false)
        );
        assert_eq!(SummarySchema::from_header(&schema.header()), Some(schema));
        // The same pair scaled to physical units is a physical pair.
        let pair = &sdof.case(0).pair;
        assert_eq!(pair.scaled(1.0 / 50e-6, 1.0, 1.0).form(), Form::Physical);
    }
}
