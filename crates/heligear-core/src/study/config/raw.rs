//! Stage one: the file's shape. `Raw*` structs mirror the TOML (units in
//! key names, unknown keys refused), and serde's messages are turned into
//! the key they are about and words a gear engineer reads.

use super::check::short;
use crate::error::ConfigError;
use serde::Deserialize;
use toml::{Table, Value};

/// Steps per mesh period: a number, or `"auto"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub(crate) enum StepsSetting {
    Count(i64),
    Word(String),
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConfig {
    #[serde(default)]
    pub(crate) title: Option<String>,
    #[serde(default)]
    pub(crate) description: Option<String>,
    #[serde(default)]
    pub(crate) geometry: Option<RawGeometry>,
    #[serde(default)]
    pub(crate) material: Option<RawMaterial>,
    pub(crate) pinion: RawBody,
    pub(crate) gear: RawBody,
    pub(crate) bearings: RawBearings,
    pub(crate) mesh: RawMesh,
    pub(crate) operating: RawOperating,
    #[serde(default)]
    pub(crate) pitch_error: RawPitchError,
    #[serde(default)]
    pub(crate) solver: RawSolver,
    #[serde(default)]
    pub(crate) output: RawOutput,
    /// `[rotors.NAME]`: bodies that only rotate (a motor, a load).
    #[serde(default)]
    pub(crate) rotors: std::collections::BTreeMap<String, RawRotor>,
    /// `[couplings.NAME]`: shafts and rigid joints between two bodies.
    #[serde(default)]
    pub(crate) couplings: std::collections::BTreeMap<String, RawCoupling>,
}

/// `[rotors.NAME]`: a body that only rotates.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRotor {
    pub(crate) polar_inertia_kg_m2: f64,
}

/// `[couplings.NAME]`: a torsional connection between two bodies.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCoupling {
    pub(crate) between: Vec<String>,
    #[serde(default)]
    pub(crate) kind: Option<String>,
    #[serde(default)]
    pub(crate) torsional_stiffness_nm_per_rad: Option<f64>,
    #[serde(default)]
    pub(crate) torsional_damping_nm_s_per_rad: Option<f64>,
    #[serde(default)]
    pub(crate) damping_ratio: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBody {
    pub(crate) teeth: i64,
    #[serde(default)]
    pub(crate) mass_kg: Option<f64>,
    #[serde(default)]
    pub(crate) polar_inertia_kg_m2: Option<f64>,
    #[serde(default)]
    pub(crate) base_radius_mm: Option<f64>,
    #[serde(default)]
    pub(crate) profile_shift: Option<f64>,
    #[serde(default)]
    pub(crate) addendum_coefficient: Option<f64>,
    #[serde(default)]
    pub(crate) dedendum_coefficient: Option<f64>,
    #[serde(default)]
    pub(crate) bore_diameter_mm: Option<f64>,
    #[serde(default)]
    pub(crate) web_thickness_mm: Option<f64>,
    #[serde(default)]
    pub(crate) rim_thickness_mm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGeometry {
    pub(crate) normal_module_mm: f64,
    pub(crate) normal_pressure_angle_deg: f64,
    pub(crate) helix_angle_deg: f64,
    #[serde(default)]
    pub(crate) hand: Option<String>,
    pub(crate) face_width_mm: f64,
    #[serde(default)]
    pub(crate) centre_distance_mm: Option<f64>,
    #[serde(default)]
    pub(crate) application_factor: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMaterial {
    pub(crate) density_kg_m3: f64,
    #[serde(default)]
    pub(crate) youngs_modulus_gpa: Option<f64>,
    #[serde(default)]
    pub(crate) poisson_ratio: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBearings {
    #[serde(default)]
    pub(crate) damping_ratio: Option<f64>,
    pub(crate) pinion: RawSupport,
    pub(crate) gear: RawSupport,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSupport {
    pub(crate) transverse_stiffness_n_per_m: f64,
    pub(crate) axial_stiffness_n_per_m: f64,
    #[serde(default)]
    pub(crate) damping_ratio: Option<f64>,
    #[serde(default)]
    pub(crate) transverse_damping_n_s_per_m: Option<f64>,
    #[serde(default)]
    pub(crate) axial_damping_n_s_per_m: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMesh {
    #[serde(default)]
    pub(crate) base_helix_angle_deg: Option<f64>,
    #[serde(default)]
    pub(crate) mean_stiffness_n_per_m: Option<f64>,
    #[serde(default)]
    pub(crate) stiffness_cos_relative: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) stiffness_sin_relative: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) transverse_contact_ratio: Option<f64>,
    #[serde(default)]
    pub(crate) overlap_ratio: Option<f64>,
    #[serde(default)]
    pub(crate) stiffness_harmonics: Option<i64>,
    #[serde(default)]
    pub(crate) damping_ratio: Option<f64>,
    #[serde(default)]
    pub(crate) damping_n_s_per_m: Option<f64>,
    /// Whether the mesh damping acts while the teeth are apart (the paper's
    /// model, `true`) or only in contact.
    #[serde(default = "yes")]
    pub(crate) damping_in_separation: bool,
    pub(crate) backlash_um: f64,
    #[serde(default)]
    pub(crate) transmission_error_file: Option<String>,
    #[serde(default)]
    pub(crate) transmission_error_kind: Option<String>,
    #[serde(default)]
    pub(crate) stiffness_file: Option<String>,
    #[serde(default)]
    pub(crate) file_harmonics: Option<i64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOperating {
    pub(crate) pinion_torque_nm: f64,
    pub(crate) speed_rpm: f64,
    /// The body the driving torque acts on (`pinion` unless given).
    #[serde(default)]
    pub(crate) driving: Option<String>,
    /// The body the braking torque acts on (`gear` unless given).
    #[serde(default)]
    pub(crate) braking: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPitchError {
    #[serde(default)]
    pub(crate) amplitude_um: Option<f64>,
    #[serde(default)]
    pub(crate) harmonics_um: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) harmonic_phases_deg: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) accuracy_class: Option<i64>,
    #[serde(default)]
    pub(crate) tolerance_of: Option<String>,
    #[serde(default)]
    pub(crate) mean_um: f64,
    #[serde(default)]
    pub(crate) phase_deg: f64,
    #[serde(default = "one")]
    pub(crate) scale: f64,
    #[serde(default)]
    pub(crate) pinion_single_pitch_um: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) gear_single_pitch_um: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) pinion_cumulative_pitch_um: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) gear_cumulative_pitch_um: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) pinion_single_pitch_file: Option<String>,
    #[serde(default)]
    pub(crate) gear_single_pitch_file: Option<String>,
    #[serde(default)]
    pub(crate) pinion_cumulative_pitch_file: Option<String>,
    #[serde(default)]
    pub(crate) gear_cumulative_pitch_file: Option<String>,
    #[serde(default)]
    pub(crate) single_pitch_closure: Option<String>,
    #[serde(default)]
    pub(crate) random: Option<RawRandomGears>,
}

/// `pitch_error.random`: random gears of an ISO 1328-1 class.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRandomGears {
    pub(crate) class: i64,
    pub(crate) seed: i64,
    #[serde(default)]
    pub(crate) members: Option<String>,
}

pub(crate) fn one() -> f64 {
    1.0
}

impl Default for RawPitchError {
    fn default() -> Self {
        RawPitchError {
            amplitude_um: None,
            harmonics_um: None,
            harmonic_phases_deg: None,
            accuracy_class: None,
            tolerance_of: None,
            mean_um: 0.0,
            phase_deg: 0.0,
            scale: 1.0,
            pinion_single_pitch_um: None,
            gear_single_pitch_um: None,
            pinion_cumulative_pitch_um: None,
            gear_cumulative_pitch_um: None,
            pinion_single_pitch_file: None,
            gear_single_pitch_file: None,
            pinion_cumulative_pitch_file: None,
            gear_cumulative_pitch_file: None,
            single_pitch_closure: None,
            random: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    #[serde(default = "default_steps")]
    pub(crate) steps_per_mesh_period: StepsSetting,
    #[serde(default = "default_transient")]
    pub(crate) transient_mesh_periods: i64,
    #[serde(default = "default_recorded")]
    pub(crate) recorded_mesh_periods: i64,
    #[serde(default = "default_limit")]
    pub(crate) divergence_limit_mm: f64,
    #[serde(default)]
    pub(crate) method: Option<String>,
}

pub(crate) fn default_steps() -> StepsSetting {
    StepsSetting::Count(256)
}
pub(crate) fn default_transient() -> i64 {
    200
}
pub(crate) fn default_recorded() -> i64 {
    128
}
pub(crate) fn default_limit() -> f64 {
    10.0
}

impl Default for RawSolver {
    fn default() -> Self {
        RawSolver {
            steps_per_mesh_period: default_steps(),
            transient_mesh_periods: default_transient(),
            recorded_mesh_periods: default_recorded(),
            divergence_limit_mm: default_limit(),
            method: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOutput {
    #[serde(default)]
    pub(crate) directory: Option<String>,
    #[serde(default)]
    pub(crate) timeseries_mesh_periods: Option<i64>,
    #[serde(default)]
    pub(crate) spectrum_max_order: Option<i64>,
    #[serde(default)]
    pub(crate) format: Option<String>,
}

pub(crate) fn from_table<T: for<'de> Deserialize<'de>>(
    table: &Table,
    source: &str,
) -> Result<T, ConfigError> {
    let value = Value::Table(table.clone());
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        // toml appends the table ("in `pinion`") on further lines; the key
        // path says it already.
        let inner = e.into_inner().to_string();
        let inner = inner.lines().next().unwrap_or("").trim().to_string();
        let (key, mut message) = explain_serde(&path, &inner);
        let value = value_at(table, &key).map(short).unwrap_or_default();
        // "wrong type: string \"3000rpm\", expected a number" would be
        // followed by ", got \"3000rpm\"": the value is shown once, after
        // what was expected.
        if !value.is_empty() {
            if let Some((_, expected)) = message
                .strip_prefix("wrong type: ")
                .and_then(|m| m.split_once(", expected "))
            {
                message = format!("wrong type: expected {expected}");
            }
        }
        ConfigError::Invalid {
            source_name: source.to_string(),
            key,
            value,
            message,
        }
    })
}

/// A config of either form: physical (lumped or geometric) or dimensionless.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum RawAny {
    Physical(Box<RawConfig>),
    Dimensionless(Box<RawDimensionlessConfig>),
}

impl RawAny {
    pub(crate) fn output(&self) -> &RawOutput {
        match self {
            RawAny::Physical(r) => &r.output,
            RawAny::Dimensionless(r) => &r.output,
        }
    }
}

/// [`deserialize`] of a table given away, without tracking where in it a
/// fault lies: `None` where `deserialize` would refuse it (the same
/// deserialisation; the path only names the key in the message). A sweep's
/// cases take this path, and only a refused case pays for the message.
pub(crate) fn deserialize_quick(table: Table) -> Option<RawAny> {
    if table.contains_key("dimensionless") {
        RawDimensionlessConfig::deserialize(Value::Table(table))
            .ok()
            .map(|r| RawAny::Dimensionless(Box::new(r)))
    } else {
        RawConfig::deserialize(Value::Table(table))
            .ok()
            .map(|r| RawAny::Physical(Box::new(r)))
    }
}

pub(crate) fn deserialize(table: &Table, source: &str) -> Result<RawAny, ConfigError> {
    if table.contains_key("dimensionless") {
        Ok(RawAny::Dimensionless(Box::new(from_table(table, source)?)))
    } else {
        Ok(RawAny::Physical(Box::new(from_table(table, source)?)))
    }
}

/// The dimensionless study form: the non-dimensional parameters given
/// directly, torsional coordinate only (rigid supports), spur mesh.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDimensionlessConfig {
    #[serde(default)]
    pub(crate) title: Option<String>,
    #[serde(default)]
    pub(crate) description: Option<String>,
    pub(crate) dimensionless: RawDimensionless,
    #[serde(default)]
    pub(crate) solver: RawSolver,
    #[serde(default)]
    pub(crate) output: RawOutput,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDimensionless {
    pub(crate) omega: f64,
    pub(crate) damping_ratio: f64,
    pub(crate) f_n: f64,
    #[serde(default)]
    pub(crate) stiffness_cos_relative: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) stiffness_sin_relative: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) error_amplitudes: Option<Vec<f64>>,
    #[serde(default)]
    pub(crate) error_phases_deg: Option<Vec<f64>>,
    #[serde(default = "one")]
    pub(crate) error_scale: f64,
    #[serde(default = "yes")]
    pub(crate) rigid_supports: bool,
    /// As `mesh.damping_in_separation`.
    #[serde(default = "yes")]
    pub(crate) damping_in_separation: bool,
    #[serde(default)]
    pub(crate) divergence_limit: Option<f64>,
}

pub(crate) fn yes() -> bool {
    true
}

/// Turns serde's wording into the key it is about and a message for a gear engineer.
pub(crate) fn explain_serde(path: &str, inner: &str) -> (String, String) {
    let base = if path == "." {
        String::new()
    } else {
        path.to_string()
    };
    let join = |k: &str| {
        if base.is_empty() {
            k.to_string()
        } else {
            format!("{base}.{k}")
        }
    };
    if let Some(rest) = inner.strip_prefix("unknown field `") {
        let name = rest.split('`').next().unwrap_or("");
        let expected = rest.split_once(", expected ").map(|x| x.1).unwrap_or("");
        let key = if base.ends_with(name) {
            base.clone()
        } else {
            join(name)
        };
        return (key, format!("unknown key (expected {expected})"));
    }
    if let Some(rest) = inner.strip_prefix("missing field `") {
        let name = rest.split('`').next().unwrap_or("");
        return (join(name), "missing key".into());
    }
    (
        base,
        plain_types(&inner.replace("invalid type: ", "wrong type: ")),
    )
}

/// serde names Rust types (`i64`, `struct RawOperating`, `untagged enum`);
/// a config's reader knows TOML's.
pub(crate) fn plain_types(message: &str) -> String {
    if message.contains("untagged enum StepsSetting") {
        return "wrong type: expected a whole number of steps or \"auto\"".into();
    }
    let mut m = message
        .replace("wrong type: map,", "wrong type: a table,")
        .replace("wrong type: sequence,", "wrong type: a list,")
        .replace("expected i64", "expected a whole number")
        .replace("expected f64", "expected a number")
        .replace("expected a sequence", "expected a list")
        .replace("expected a map", "expected a table");
    while let Some(at) = m.find("expected struct ") {
        let end = m[at + 16..]
            .find(|ch: char| !(ch.is_alphanumeric() || ch == '_'))
            .map_or(m.len(), |e| at + 16 + e);
        m.replace_range(at..end, "expected a table");
    }
    m
}

/// The value at a key path as serde names it (`a.b`, `a.b[2]`), for messages.
pub(crate) fn value_at<'a>(table: &'a Table, path: &str) -> Option<&'a Value> {
    let mut current: Option<&Value> = None;
    for part in path.split('.') {
        let (name, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let mut v = match current {
            None => table.get(name)?,
            Some(v) => v.as_table()?.get(name)?,
        };
        for index in indices.split(['[', ']']).filter(|x| !x.is_empty()) {
            v = v.as_array()?.get(index.parse::<usize>().ok()?)?;
        }
        current = Some(v);
    }
    current
}
