//! Studies: a config validated into its cases, and the runs that turn cases
//! into typed outcomes.
//!
//! - [`config`]: TOML configs, overrides and validation into a [`Study`];
//! - [`sweep`]: every case of a study in parallel, batched, each finished
//!   case handed over as an [`Outcome`];
//! - [`continuation`]: chains of cases along one swept parameter, each
//!   starting from its neighbour's final state;
//! - [`report`]: the parameter report of a case (`heligear params`).

mod cases;
pub mod config;
pub mod continuation;
pub mod footprint;
pub mod outcome;
pub mod report;
pub mod shard;
pub mod sweep;

use crate::params::GearPair;
use crate::solve::{Problem, SolverSettings};
use crate::system::{CoordinateMap, System};
use config::GeometryReport;
use serde::ser::SerializeTuple;
use serde::Serialize;

pub use cases::{CaseShape, HOLD_CASES};
pub use outcome::{Outcome, RunKey, Status};
pub use shard::Shard;

/// Output settings of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputSettings {
    /// Output folder, when the config names one.
    pub directory: Option<String>,
    /// Mesh periods of time series written per case (the last ones recorded).
    pub timeseries_mesh_periods: usize,
    /// Highest mesh order of the spectrum written per case.
    pub spectrum_max_order: usize,
    /// The format of the run folder's tables and per-case data.
    pub format: OutputFormat,
}

/// How a run folder is written (`output.format`, or `--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutputFormat {
    /// CSV tables and a folder of CSV files per case (the default).
    #[default]
    Csv,
    /// The CSV tables, `summary.parquet`, and the per-case data as one
    /// Parquet dataset per table (`timeseries.parquet`, `spectrum.parquet`,
    /// `poincare.parquet`) with a `case` column.
    Parquet,
}

impl OutputFormat {
    /// The format named `csv` or `parquet`.
    pub fn from_name(name: &str) -> Option<OutputFormat> {
        match name {
            "csv" => Some(OutputFormat::Csv),
            "parquet" => Some(OutputFormat::Parquet),
            _ => None,
        }
    }

    /// Its name in configs and `run.json`.
    pub fn name(self) -> &'static str {
        match self {
            OutputFormat::Csv => "csv",
            OutputFormat::Parquet => "parquet",
        }
    }
}

/// Which way a continuation sweep runs along its parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Parameter increasing.
    Up,
    /// Parameter decreasing.
    Down,
    /// Increasing, then back down.
    UpDown,
}

impl Direction {
    /// `up`, `down` or `up-down`, as configs write it.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
            Direction::UpDown => "up-down",
        }
    }

    /// Parses a config's spelling.
    pub fn from_name(name: &str) -> Option<Direction> {
        [Direction::Up, Direction::Down, Direction::UpDown]
            .into_iter()
            .find(|d| d.name() == name)
    }

    /// Whether the sweep runs upward.
    pub fn goes_up(self) -> bool {
        self != Direction::Down
    }

    /// Whether the sweep runs downward.
    pub fn goes_down(self) -> bool {
        self != Direction::Up
    }
}

impl Serialize for Direction {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Continuation along one swept parameter (each case starts from the final
/// state of its neighbour).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Continuation {
    /// The swept path continued along.
    pub parameter: String,
    /// Which way the sweep runs.
    pub direction: Direction,
}

/// One swept value of a case: the path, the value as the config writes it,
/// and the number it is when it is one.
///
/// Serialised as the pair `[path, text]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweptValue {
    /// The swept dotted path.
    pub path: String,
    /// The value as written in TOML (`3000`, `0.5`, `"text"`).
    pub text: String,
    /// The value as a number, for integers and floats.
    pub number: Option<f64>,
}

impl SweptValue {
    /// The swept value `v` of `path`.
    pub fn new(path: &str, v: &toml::Value) -> Self {
        SweptValue {
            path: path.to_string(),
            text: config::value_text(v),
            number: match v {
                toml::Value::Integer(i) => Some(*i as f64),
                toml::Value::Float(f) => Some(*f),
                _ => None,
            },
        }
    }

    /// The swept value of `path` written as `text` in TOML (as
    /// [`text`](Self::text) holds it); text that is not a TOML value is a
    /// string.
    pub fn from_text(path: &str, text: &str) -> Self {
        SweptValue::new(path, &config::parse_value(text))
    }

    /// The value as summaries and labels show it: strings without their quotes.
    pub fn label(&self) -> &str {
        self.text.trim_matches('"')
    }
}

impl Serialize for SweptValue {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(2)?;
        t.serialize_element(&self.path)?;
        t.serialize_element(&self.text)?;
        t.end()
    }
}

/// One case of a study: what is integrated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Position in the sweep (0-based).
    pub index: usize,
    /// Name (`case-003`), used for folders and the summary.
    pub name: String,
    /// The swept values of this case, in sweep order.
    pub values: Vec<SweptValue>,
    /// Resolved parameters of the pair: the system's one mesh and its two
    /// gears.
    pub pair: GearPair,
    /// The system the config assembles around the pair (rotors, couplings,
    /// the drive on other bodies); `None` for the pair alone, which runs on
    /// the pair's own fast path.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub system: Option<System>,
    /// Solver settings (the step count already chosen when it was `auto`).
    pub solver: SolverSettings,
}

impl Case {
    /// What the case integrates: its system, or the pair alone.
    pub fn problem(&self) -> Problem<'_> {
        match &self.system {
            Some(s) => Problem::System(s),
            None => Problem::Pair(&self.pair),
        }
    }

    /// Its map of coordinates: the system's, or the pair's as a system.
    pub fn map(&self) -> CoordinateMap {
        match &self.system {
            Some(s) => s.map(),
            None => System::of_pair(&self.pair).map(),
        }
    }

    /// The swept value of `path`, when the case has one.
    pub fn value(&self, path: &str) -> Option<&SweptValue> {
        self.values.iter().find(|v| v.path == path)
    }
}

/// What validation found out about a case, for the record: how the step
/// count was chosen, the geometry and standards' values, where each model
/// quantity came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseReport {
    /// What the step guard chose or checked.
    pub step_note: String,
    /// Geometry, ISO 6336-1 stiffness and ISO 1328-1 tolerance, when the
    /// config gives the geometric form.
    pub geometry: Option<GeometryReport>,
    /// Where each model quantity came from (`given` or the derivation).
    pub provenance: Vec<(String, String)>,
    /// Valid inputs where the model means little (a speed no gear runs at,
    /// a helix angle that looks like radians), each naming its key.
    pub warnings: Vec<Warning>,
}

/// A valid input the results of which should not be trusted as they stand.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Warning {
    /// The dotted key it is about.
    pub key: String,
    /// What is unusual and why it matters.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

/// A validated study: the cases of the sweep (one case without a sweep).
///
/// Its cases are reached by index ([`case`](Study::case),
/// [`case_count`](Study::case_count)); a large study makes each again from
/// its plan when it is asked for rather than holding them all (see
/// [`HOLD_CASES`]).
#[derive(Debug, Clone)]
pub struct Study {
    /// File or source name.
    pub source_name: String,
    /// Swept paths, in config order.
    pub sweep_paths: Vec<String>,
    /// Output settings.
    pub output: OutputSettings,
    /// Continuation, when the config asks for it.
    pub continuation: Option<Continuation>,
    /// The Monte Carlo plan whose samples are the cases, when the config
    /// has `[monte_carlo]` (the drawn inputs are the cases' values).
    pub monte_carlo: Option<config::monte_carlo::MonteCarlo>,
    /// The cases, in sweep order (first path varying slowest), and their
    /// reports.
    cases: cases::Cases,
}

impl Study {
    /// The fingerprint of one case's resolved parameters (`params_hash` in
    /// `analysis.csv`): its gear pair and solver settings, with the study's
    /// continuation and the output settings that shape its results. Two
    /// cases with the same physics have the same fingerprint whatever their
    /// names and positions; a resumed row is kept only when its fingerprint
    /// is the plan's.
    pub fn case_fingerprint(&self, case: usize) -> String {
        let c = self.case(case);
        let (t, s) = (
            self.output.timeseries_mesh_periods,
            self.output.spectrum_max_order,
        );
        match &c.system {
            // The pair's fingerprint is what it was before systems.
            None => fingerprint(&(&c.pair, &c.solver, &self.continuation, t, s)),
            Some(system) => fingerprint(&(&c.pair, system, &c.solver, &self.continuation, t, s)),
        }
    }
}

/// FNV-1a (64 bit, as 16 hex digits) of a value's JSON, hashed as it is
/// serialised (a large study is never held as text). Stable across runs,
/// platforms and thread counts; a check against mistakes, not a seal
/// against forgery.
pub fn fingerprint<T: Serialize + ?Sized>(value: &T) -> String {
    let mut h = cases::Fnv::new();
    let _ = serde_json::to_writer(&mut h, value);
    h.finish()
}
