//! Error types of the core.

use thiserror::Error;

/// A config that cannot be read, parsed or validated.
///
/// Every message names the file (or the source the text came from); parse
/// and validation messages name the key and the offending value too.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The file could not be read, or is not UTF-8.
    #[error("{source_name}: {message}")]
    Read {
        /// File or source name.
        source_name: String,
        /// What went wrong.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("{source_name}: {message}")]
    Parse {
        /// File or source name.
        source_name: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A key has a value of the wrong type or out of range, is unknown or missing.
    #[error("{source_name}: {key}: {message}{}", got(.value))]
    Invalid {
        /// File or source name.
        source_name: String,
        /// Dotted key path, e.g. `mesh.damping_ratio`.
        key: String,
        /// The offending value as written (empty when missing).
        value: String,
        /// What was expected.
        message: String,
    },
    /// Validation was asked to stop (a signal) before every case was
    /// validated.
    #[error("{source_name}: interrupted after validating {validated} of {cases} cases")]
    Interrupted {
        /// File or source name.
        source_name: String,
        /// Cases validated by then.
        validated: usize,
        /// Cases to validate.
        cases: usize,
    },
}

fn got(value: &str) -> String {
    if value.is_empty() {
        String::new()
    } else {
        format!(", got {value}")
    }
}

impl ConfigError {
    /// The dotted key the error is about, when there is one.
    pub fn key(&self) -> Option<&str> {
        match self {
            ConfigError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }

    /// The same error about another key: `f` of its key (errors without a
    /// key are returned as they are).
    pub fn map_key(self, f: impl FnOnce(String) -> String) -> Self {
        match self {
            ConfigError::Invalid {
                source_name,
                key,
                value,
                message,
            } => ConfigError::Invalid {
                source_name,
                key: f(key),
                value,
                message,
            },
            other => other,
        }
    }
}

/// A simulation that stopped before its end.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SimulationError {
    /// A state entry became NaN or infinite.
    #[error(
        "diverged: {coordinate} is not finite at t = {time:.6e} s (mesh period {mesh_period})"
    )]
    NonFinite {
        /// Time of the check that failed, s.
        time: f64,
        /// Mesh periods integrated when the check failed.
        mesh_period: usize,
        /// Name of the first non-finite state entry.
        coordinate: String,
    },
    /// A displacement grew beyond the physical bound of the solver settings.
    #[error("diverged: {coordinate} = {value:.3e} m is beyond the divergence limit of +-{limit:.3e} m at t = {time:.6e} s (mesh period {mesh_period})")]
    DisplacementLimit {
        /// Time of the check that failed, s.
        time: f64,
        /// Mesh periods integrated when the check failed.
        mesh_period: usize,
        /// Name of the displacement.
        coordinate: String,
        /// Its value, m.
        value: f64,
        /// The limit, m.
        limit: f64,
    },
    /// The run was asked to stop (Ctrl-C, SIGTERM) before it finished: not
    /// a result, and redone by a resume.
    #[error("interrupted at t = {time:.6e} s (mesh period {mesh_period})")]
    Interrupted {
        /// Time of the check that saw the request, s.
        time: f64,
        /// Mesh periods integrated by then.
        mesh_period: usize,
    },
    /// The memory for the record could not be allocated (before the
    /// integration started): the machine, a container limit or an
    /// address-space limit does not give it.
    #[error("the record of {samples} samples needs about {} of memory, which could not be allocated; record fewer mesh periods, use fewer steps per mesh period, or keep only the summary (--summary-only)", crate::memory::human_bytes(*bytes))]
    OutOfMemory {
        /// Recorded samples of the run.
        samples: usize,
        /// Bytes asked for.
        bytes: f64,
    },
    /// The tables of a run (its excitation on the RK4 grid, the kernel's
    /// copy of them, and the record's folds over the shafts' turns) could
    /// not be allocated, before the integration started. With per-tooth
    /// errors they grow with the hunting-tooth cycle `lcm(z_p, z_g)`.
    #[error("the run's {what} need about {} of memory, which could not be allocated: with per-tooth errors they grow with the hunting-tooth cycle lcm(z_p, z_g) and the gears' tooth counts (tooth counts with a common factor shorten the cycle), and with the steps per mesh period", crate::memory::human_bytes(*bytes))]
    TablesOutOfMemory {
        /// Which tables: `"excitation tables"` or `"folds of the record"`.
        what: &'static str,
        /// Bytes they need, every lane of the batch.
        bytes: f64,
    },
    /// The system cannot be integrated as it is (before any step): its
    /// elements do not make a system, or the RK4 grid cannot carry it.
    #[error("the system cannot be integrated: {reason}")]
    Unsupported {
        /// What is missing or out of reach.
        reason: String,
    },
}

impl SimulationError {
    /// Time at which the divergence was detected, s.
    pub fn time(&self) -> f64 {
        match self {
            SimulationError::NonFinite { time, .. }
            | SimulationError::DisplacementLimit { time, .. }
            | SimulationError::Interrupted { time, .. } => *time,
            SimulationError::OutOfMemory { .. }
            | SimulationError::TablesOutOfMemory { .. }
            | SimulationError::Unsupported { .. } => 0.0,
        }
    }
}
