//! Stage two: validation and resolution of a config into SI parameters.
//!
//! - [`assembly`]: rotors and couplings added to the pair, a system;
//! - [`physical`]: the lumped and geometric forms (given values win over
//!   derived ones, and the provenance says which was used);
//! - [`geometric`]: involute geometry, blanks, ISO 6336-1 stiffness and
//!   ISO 1328-1 tolerance;
//! - [`dimensionless`]: the dimensionless study form;
//! - [`harmonics`]: stiffness and pitch-error harmonics;
//! - [`solver`]: steps per mesh period and the step guard, whole
//!   excitation periods;
//! - [`tabulated`]: a transmission error and a stiffness from files;
//! - `tooth_errors`: per-tooth pitch deviations, given or drawn;
//! - [`plausible`]: warnings for valid inputs where the model means little.

pub mod assembly;
pub mod dimensionless;
pub mod geometric;
pub mod harmonics;
pub mod physical;
pub mod plausible;
pub mod solver;
pub mod tabulated;
pub(crate) mod tooth_errors;

use super::check::Checker;
use super::files::Files;
use super::raw::{RawAny, RawOutput};
use crate::error::ConfigError;
use crate::params::GearPair;
use crate::solve::SolverSettings;
use crate::study::{OutputFormat, OutputSettings};
use geometric::GeometryReport;

pub(crate) fn resolve_any(
    raw: &RawAny,
    source: &str,
    files: &Files,
) -> Result<Resolved, ConfigError> {
    match raw {
        RawAny::Physical(r) => physical::resolve(r, source, files),
        RawAny::Dimensionless(r) => dimensionless::resolve_dimensionless(r, source),
    }
}

pub(crate) fn rename_key(e: ConfigError, from: &str, to: &str) -> ConfigError {
    match e {
        ConfigError::Invalid {
            source_name,
            key,
            value,
            message,
        } => ConfigError::Invalid {
            source_name,
            key: key.replacen(from, to, 1),
            value,
            message: message.replace(from, to),
        },
        other => other,
    }
}

pub(crate) fn resolve_output(raw: &RawOutput, source: &str) -> Result<OutputSettings, ConfigError> {
    let c = Checker { source };
    // An empty name is no folder: read as a new one, it would write over
    // the files of the folder heligear is started in.
    if let Some(d) = raw.directory.as_deref().filter(|d| d.trim().is_empty()) {
        return Err(c.err(
            "output.directory",
            format!("{d:?}"),
            "an empty folder name; give a folder (\".\" is the current one), or leave the key out for results/<config name>",
        ));
    }
    Ok(OutputSettings {
        directory: raw.directory.clone(),
        timeseries_mesh_periods: match raw.timeseries_mesh_periods {
            Some(v) => c.count("output.timeseries_mesh_periods", v, 0, 100_000)?,
            None => 16,
        },
        spectrum_max_order: match raw.spectrum_max_order {
            Some(v) => c.count("output.spectrum_max_order", v, 1, 10_000)?,
            None => 20,
        },
        format: match raw.format.as_deref() {
            None => OutputFormat::Csv,
            Some(name) => OutputFormat::from_name(name).ok_or_else(|| {
                c.err(
                    "output.format",
                    format!("{name:?}"),
                    "expected \"csv\" or \"parquet\"",
                )
            })?,
        },
    })
}

pub(crate) struct Resolved {
    pub(crate) pair: GearPair,
    /// The system, when the config assembles more than the pair.
    pub(crate) system: Option<crate::system::System>,
    pub(crate) solver: SolverSettings,
    pub(crate) step_note: String,
    pub(crate) geometry: Option<GeometryReport>,
    pub(crate) provenance: Vec<(String, String)>,
    pub(crate) warnings: Vec<crate::study::Warning>,
}
