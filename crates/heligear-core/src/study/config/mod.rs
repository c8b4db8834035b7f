//! Configs: TOML text, dotted-path overrides, validation into resolved cases.
//!
//! Two stages. The TOML table (after any `--set` overrides) is deserialized
//! into `Raw*` structs that mirror the file, with unknown keys refused; those
//! are then validated and resolved into SI [`GearPair`](crate::GearPair) values, one per case
//! of the `[sweep]` table. Every message names the source, the key and the
//! value.
//!
//! - `raw`: the file's shape and serde's messages made plain;
//! - `check`: single values checked under their keys, and the upper bounds;
//! - `expand`: dotted paths, `[sweep]` and `[continuation]`, and the
//!   expansion into the cases of a [`Study`];
//! - [`monte_carlo`]: `[monte_carlo]`, the drawn cases of a tolerance study;
//! - [`resolve`]: validation of one case into SI parameters.

mod check;
mod expand;
mod files;
mod keys;
pub mod monte_carlo;
pub(crate) mod plan;
pub(crate) mod raw;
pub mod resolve;

use crate::error::ConfigError;
use crate::study::Study;
pub(crate) use expand::parse_value;
use expand::set_path;
use std::sync::atomic::AtomicBool;
use toml::{Table, Value};

pub use check::value_text;
pub use check::{
    MAX_BASE_RADIUS_MM, MAX_DAMPING_N_S_PER_M, MAX_DENSITY_KG_M3, MAX_DISPLACEMENT_UM,
    MAX_LENGTH_MM, MAX_MASS_KG, MAX_MODULE_MM, MAX_PHASE_DEG, MAX_PITCH_ERROR_SCALE,
    MAX_POLAR_INERTIA_KG_M2, MAX_SPEED_RPM, MAX_STIFFNESS_N_PER_M, MAX_TORQUE_NM,
    MAX_YOUNGS_MODULUS_GPA, MIN_BASE_RADIUS_MM, MIN_LENGTH_MM, MIN_MODULE_MM,
};
pub use resolve::geometric::{GeometryReport, Member, PitchTolerance, STEEL_YOUNGS_MODULUS_GPA};
pub use resolve::harmonics::contact_line_coefficients;
pub use resolve::solver::{AUTO_STEPS_PER_NATURAL_PERIOD, MIN_STEPS_PER_NATURAL_PERIOD};

pub use expand::MAX_SWEEP_CASES;
pub use files::DataFiles;

/// A config: the TOML table of a file (or text) and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    source_name: String,
    table: Table,
    /// Where the data files it names are found (the file's folder).
    base_dir: Option<std::path::PathBuf>,
    /// Which data files it may name.
    data_files: DataFiles,
}

/// The largest config file read, bytes.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// A multi-line message on one line, each line cut to 160 characters (a
/// parse error quotes its source line, which can be kilobytes long).
fn clipped_lines(message: &str) -> String {
    const MAX: usize = 160;
    message
        .trim_end()
        .lines()
        .map(|l| match l.char_indices().nth(MAX) {
            Some((at, _)) => format!("{}...", &l[..at]),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join(" ")
}

impl Config {
    /// Reads a config file. Non-UTF-8 bytes are refused with their offset.
    pub fn from_path(path: &std::path::Path) -> Result<Config, ConfigError> {
        let name = path.display().to_string();
        // A config is a few kB; a file beyond the cap is not read to its
        // end, and a FIFO or a device (/dev/zero) not at all.
        let bytes = crate::input::read_capped(path, MAX_CONFIG_BYTES).map_err(|message| {
            ConfigError::Read {
                source_name: name.clone(),
                message: message.replace("not a file heligear reads", "not a config file"),
            }
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ConfigError::Read {
            source_name: name.clone(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        let mut config = Config::from_toml_str(&text, &name)?;
        config.base_dir = path.parent().map(std::path::Path::to_path_buf);
        Ok(config)
    }

    /// Parses TOML text; `source_name` is used in messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Config, ConfigError> {
        let table: Table = text
            .parse()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                source_name: source_name.to_string(),
                message: format!("invalid TOML: {}", clipped_lines(&e.to_string())),
            })?;
        if table.is_empty() {
            return Err(ConfigError::Parse {
                source_name: source_name.to_string(),
                message: "the config is empty".into(),
            });
        }
        Ok(Config {
            source_name: source_name.to_string(),
            table,
            base_dir: None,
            data_files: DataFiles::default(),
        })
    }

    /// Builds a config from a table (for example one converted from JSON or a Python dict).
    pub fn from_table(table: Table, source_name: &str) -> Config {
        Config {
            source_name: source_name.to_string(),
            table,
            base_dir: None,
            data_files: DataFiles::default(),
        }
    }

    /// The same config (its source and folder) with another table.
    pub fn with_table(&self, table: Table) -> Config {
        Config {
            source_name: self.source_name.clone(),
            table,
            base_dir: self.base_dir.clone(),
            data_files: self.data_files,
        }
    }

    /// Finds the data files the config names (measured deviations, a
    /// tabulated transmission error or stiffness) relative to `dir`
    /// instead of the working folder; [`from_path`](Self::from_path) sets
    /// the file's own folder.
    pub fn with_base_dir(mut self, dir: impl Into<std::path::PathBuf>) -> Self {
        self.base_dir = Some(dir.into());
        self
    }

    /// The folder data files are found in, when set.
    pub fn base_dir(&self) -> Option<&std::path::Path> {
        self.base_dir.as_deref()
    }

    /// The same config, naming only the data files `policy` allows:
    /// [`DataFiles::Confined`] for a worker or a service that runs configs
    /// it did not write (see [`DataFiles`]).
    pub fn with_data_files(mut self, policy: DataFiles) -> Self {
        self.data_files = policy;
        self
    }

    /// Which data files the config may name.
    pub fn data_files(&self) -> DataFiles {
        self.data_files
    }

    /// Where the config came from.
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// The TOML table, with any overrides applied.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// The config as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.table).unwrap_or_default()
    }

    /// Applies `PATH=VALUE` (the CLI's `--set`): the value is read as a TOML
    /// value (`3000`, `0.5`, `"text"`, `[1, 2]`, `true`), and as a plain
    /// string when it is not one.
    pub fn set_assignment(&mut self, assignment: &str) -> Result<(), ConfigError> {
        let (path, value) = assignment
            .split_once('=')
            .ok_or_else(|| ConfigError::Invalid {
                source_name: self.source_name.clone(),
                key: assignment.trim().to_string(),
                value: String::new(),
                message: "an override must be PATH=VALUE, for example operating.speed_rpm=3000"
                    .into(),
            })?;
        self.set(path.trim(), value.trim())
    }

    /// The config of one case, as `simulate` and `params` run it: without
    /// its `[sweep]`, `[continuation]` and `[monte_carlo]` (a Monte Carlo
    /// study's nominal values, nothing drawn).
    pub fn single_case(&self) -> Config {
        let mut t = self.table.clone();
        for plan in ["sweep", "continuation", "monte_carlo"] {
            t.remove(plan);
        }
        self.with_table(t)
    }

    /// Sets the value at a dotted path (see [`Config::set_assignment`]).
    pub fn set(&mut self, path: &str, value: &str) -> Result<(), ConfigError> {
        let v = expand::parse_override(value).map_err(|message| ConfigError::Invalid {
            source_name: self.source_name.clone(),
            key: path.to_string(),
            value: String::new(),
            message,
        })?;
        self.set_value(path, v)
    }

    /// Sets a TOML value at a dotted path, creating tables on the way. A
    /// path that names no key of the config format is refused here, with
    /// the keys that exist; the value itself is judged when the config is
    /// used ([`study`](Self::study)).
    pub fn set_value(&mut self, path: &str, value: Value) -> Result<(), ConfigError> {
        keys::check_key(&self.table, &self.source_name, path, &value)?;
        set_path(&mut self.table, path, value).map_err(|message| ConfigError::Invalid {
            source_name: self.source_name.clone(),
            key: path.to_string(),
            value: String::new(),
            message,
        })
    }

    /// Validates the config into a study: every case of the sweep resolved.
    /// Nothing is returned unless every case validates.
    pub fn study(&self) -> Result<Study, ConfigError> {
        self.study_with_threads(None)
    }

    /// The study as `params` shows it: a step count that the step guard
    /// refuses (too few RK4 steps per period of the highest natural
    /// frequency) does not refuse the config; each case keeps the given
    /// count, and its step note gives the guard's verdict ("a run refuses
    /// this step count: ..."). Every other check refuses as in
    /// [`study`](Self::study).
    pub fn study_noting_step_guard(&self) -> Result<Study, ConfigError> {
        self.study_noting_step_guard_until(None)
    }

    /// [`study_noting_step_guard`](Self::study_noting_step_guard), stopping
    /// when `stop` becomes true ([`study_until`](Self::study_until)).
    pub fn study_noting_step_guard_until(
        &self,
        stop: Option<&AtomicBool>,
    ) -> Result<Study, ConfigError> {
        const KEY: &str = "solver.steps_per_mesh_period";
        let refused = match self.study_until(None, stop) {
            Err(e @ ConfigError::Invalid { .. })
                if e.key() == Some(KEY) && e.to_string().contains("highest natural frequency") =>
            {
                e
            }
            other => return other,
        };
        let ConfigError::Invalid {
            message: verdict, ..
        } = &refused
        else {
            return Err(refused);
        };
        let given = self
            .table
            .get("solver")
            .and_then(|s| s.get("steps_per_mesh_period"))
            .and_then(|v| v.as_integer());
        let mut relaxed = self.clone();
        relaxed.set_value(KEY, toml::Value::String("auto".into()))?;
        let verdict = plan::StepVerdict {
            given: given.and_then(|n| usize::try_from(n).ok()),
            note: format!("a run refuses this step count: {verdict}"),
        };
        // Where no step count would do (the frequency is out of reach), the
        // refusal stands as it was given.
        match relaxed.validate(expand::Validation {
            steps: Some(verdict),
            stop,
            ..expand::Validation::default()
        }) {
            Err(e) if e.key() == Some(KEY) => Err(refused),
            other => other,
        }
    }

    /// [`study`](Self::study) validating large sweeps on at most `threads`
    /// threads (all cores when `None`); the result does not depend on it.
    pub fn study_with_threads(&self, threads: Option<usize>) -> Result<Study, ConfigError> {
        self.study_until(threads, None)
    }

    /// [`study_with_threads`](Self::study_with_threads), stopping when
    /// `stop` becomes true: validation reads it before each block of 1024
    /// cases and then returns [`ConfigError::Interrupted`] (the planning of
    /// a million Monte Carlo samples takes about a minute).
    pub fn study_until(
        &self,
        threads: Option<usize>,
        stop: Option<&AtomicBool>,
    ) -> Result<Study, ConfigError> {
        self.validate(expand::Validation {
            threads,
            stop,
            ..expand::Validation::default()
        })
    }

    /// [`study_with_threads`](Self::study_with_threads), holding none of the
    /// cases whatever their number: each is made again from the config when
    /// it is asked for (what a study of more than
    /// [`HOLD_CASES`](crate::study::HOLD_CASES) cases does). Every case is
    /// the same as the held study's, and so is every result.
    pub fn study_unheld(&self, threads: Option<usize>) -> Result<Study, ConfigError> {
        self.validate(expand::Validation {
            threads,
            hold: expand::Hold::None,
            ..expand::Validation::default()
        })
    }

    /// The study validating only the cases of `cases` (which it holds when
    /// they are few enough), for a worker that runs just those: the plan is
    /// checked whole (its sweep or draws, its count), but a fault of a case
    /// outside `cases` is not found. Its fingerprint is taken from every
    /// case when it is first asked for.
    pub fn study_of(
        &self,
        cases: std::ops::Range<usize>,
        threads: Option<usize>,
    ) -> Result<Study, ConfigError> {
        self.validate(expand::Validation {
            threads,
            known: Some(cases),
            ..expand::Validation::default()
        })
    }

    fn validate(&self, how: expand::Validation<'_>) -> Result<Study, ConfigError> {
        expand::study(
            &self.source_name,
            &self.table,
            self.base_dir.as_deref(),
            self.data_files,
            how,
        )
    }
}
