//! Configs: TOML text, dotted-path overrides, validation into resolved cases.
//!
//! Two stages. The TOML table (after any `--set` overrides) is deserialized
//! into `Raw*` structs that mirror the file, with unknown keys refused; those
//! are then validated and resolved into SI [`GearPair`] values, one per case
//! of the `[sweep]` table. Every message names the source, the key and the
//! value.

use crate::error::ConfigError;
use crate::geometry::{self, Blank, PairGeometry, StiffnessInputs, ToleranceGear, WebbedBlank};
use crate::modal;
use crate::params::{Body, GearPair, MeshStiffness, PitchError, Support};
use crate::simulate::SolverSettings;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use toml::{Table, Value};

/// Fewest RK4 steps allowed per period of the highest natural frequency.
///
/// RK4 is stable for `omega h < 2.83` (2.2 steps per period); 8 steps per
/// period keeps its numerical damping of that mode below about 2 % per cycle.
pub const MIN_STEPS_PER_NATURAL_PERIOD: f64 = 8.0;

/// Steps per natural period that `steps_per_mesh_period = "auto"` aims for.
pub const AUTO_STEPS_PER_NATURAL_PERIOD: f64 = 16.0;

/// Most cases a sweep may expand to without being refused.
pub const MAX_SWEEP_CASES: usize = 1_000_000;

/// Cases from which a sweep is validated in parallel.
const PARALLEL_VALIDATION: usize = 256;

// Upper bounds of the physical inputs. Each is orders of magnitude beyond any
// gearbox (the largest marine and mill drives: some 1e5 kg per wheel, 1e7 N m,
// a few metres across); a value beyond one is a unit mistake or a typo, and
// past them the model's arithmetic would leave the range of f64.

/// Largest pinion speed, rpm (`operating.speed_rpm`).
pub const MAX_SPEED_RPM: f64 = 1e6;
/// Largest translating mass of a gear body, kg (`*.mass_kg`, given or derived).
pub const MAX_MASS_KG: f64 = 1e6;
/// Largest polar moment of inertia, kg m^2 (`*.polar_inertia_kg_m2`).
pub const MAX_POLAR_INERTIA_KG_M2: f64 = 1e7;
/// Largest base radius, mm (`*.base_radius_mm`).
pub const MAX_BASE_RADIUS_MM: f64 = 1e4;
/// Largest bearing or mesh stiffness, N/m.
pub const MAX_STIFFNESS_N_PER_M: f64 = 1e15;
/// Largest damping coefficient, N s/m.
pub const MAX_DAMPING_N_S_PER_M: f64 = 1e12;
/// Largest pinion torque magnitude, N m.
pub const MAX_TORQUE_NM: f64 = 1e9;
/// Largest backlash, pitch-error amplitude or mean, um.
pub const MAX_DISPLACEMENT_UM: f64 = 1e5;
/// Largest pitch-error scale.
pub const MAX_PITCH_ERROR_SCALE: f64 = 1e6;
/// Largest pitch-error phase magnitude, deg.
pub const MAX_PHASE_DEG: f64 = 1e6;
/// Largest normal module, mm.
pub const MAX_MODULE_MM: f64 = 1e3;
/// Largest length of the geometric form other than the module, mm (face
/// width, centre distance, bore, web and rim thickness).
pub const MAX_LENGTH_MM: f64 = 1e5;
/// Largest blank density, kg/m^3.
pub const MAX_DENSITY_KG_M3: f64 = 1e5;
/// Largest Young's modulus, GPa.
pub const MAX_YOUNGS_MODULUS_GPA: f64 = 1e4;

/// A config: the TOML table of a file (or text) and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    source_name: String,
    table: Table,
}

/// Output settings of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputSettings {
    /// Output folder, when the config names one.
    pub directory: Option<String>,
    /// Mesh periods of time series written per case (the last ones recorded).
    pub timeseries_mesh_periods: usize,
    /// Highest mesh order of the spectrum written per case.
    pub spectrum_max_order: usize,
}

/// Continuation along one swept parameter (each case starts from the final
/// state of its neighbour).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Continuation {
    /// The swept path continued along.
    pub parameter: String,
    /// Run the sweep upward (`up`), downward (`down`) or both (`up-down`).
    pub direction: String,
}

/// One case of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Position in the sweep (0-based).
    pub index: usize,
    /// Name (`case-003`), used for folders and the summary.
    pub name: String,
    /// The swept values of this case, in sweep order, as written in the config.
    pub values: Vec<(String, String)>,
    /// Resolved parameters.
    pub pair: GearPair,
    /// Solver settings (the step count already chosen when it was `auto`).
    pub solver: SolverSettings,
    /// What the step guard chose or checked, for the record.
    pub step_note: String,
    /// Geometry, ISO 6336-1 stiffness and ISO 1328-1 tolerance, when the
    /// config gives the geometric form.
    pub geometry: Option<GeometryReport>,
    /// Where each model quantity came from (`given` or the derivation).
    pub provenance: Vec<(String, String)>,
}

/// The geometric front of a case: derived geometry and the standards' values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeometryReport {
    /// Involute geometry of the pair (SI).
    pub derived: geometry::DerivedGeometry,
    /// Blank masses `[pinion, gear]`, kg.
    pub blank_mass_kg: [f64; 2],
    /// Blank polar moments of inertia `[pinion, gear]`, kg m^2.
    pub blank_inertia_kg_m2: [f64; 2],
    /// ISO 6336-1 method B stiffness with its intermediates.
    pub iso6336: geometry::MeshStiffness,
    /// Young's modulus factor applied to `c'` (1 for steel, 206 GPa).
    pub material_factor: f64,
    /// Stiffness harmonics from the contact-line closed form, `(a_n/k_m, c_n/k_m)`.
    pub contact_line_harmonics: Vec<(f64, f64)>,
    /// ISO 1328-1:2013 single pitch tolerance used for the pitch error.
    pub pitch_tolerance: Option<PitchTolerance>,
}

/// The ISO 1328-1 single pitch tolerance behind a pitch-error amplitude.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PitchTolerance {
    /// Flank tolerance class.
    pub class: u32,
    /// Whose tolerance: `pinion`, `gear` or `combined` (root sum of squares).
    pub member: String,
    /// `f_pT` of the pinion before and after the standard's rounding, um.
    pub pinion_um: [f64; 2],
    /// `f_pT` of the gear before and after rounding, um.
    pub gear_um: [f64; 2],
    /// The amplitude used (before any sweep scale), um.
    pub amplitude_um: f64,
}

/// A validated study: the cases of the sweep (one case without a sweep).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// File or source name.
    pub source_name: String,
    /// Swept paths, in config order.
    pub sweep_paths: Vec<String>,
    /// Cases, in sweep order (first path varying slowest).
    pub cases: Vec<Case>,
    /// Output settings.
    pub output: OutputSettings,
    /// Continuation, when the config asks for it.
    pub continuation: Option<Continuation>,
}

impl Config {
    /// Reads a config file. Non-UTF-8 bytes are refused with their offset.
    pub fn from_path(path: &std::path::Path) -> Result<Config, ConfigError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ConfigError::Read {
            source_name: name.clone(),
            message: format!("cannot read: {e}"),
        })?;
        let text = String::from_utf8(bytes).map_err(|e| ConfigError::Read {
            source_name: name.clone(),
            message: format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        Config::from_toml_str(&text, &name)
    }

    /// Parses TOML text; `source_name` is used in messages.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Config, ConfigError> {
        let table: Table = text
            .parse()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                source_name: source_name.to_string(),
                message: format!(
                    "invalid TOML: {}",
                    e.to_string().trim_end().replace('\n', " ")
                ),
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
        })
    }

    /// Builds a config from a table (for example one converted from JSON or a Python dict).
    pub fn from_table(table: Table, source_name: &str) -> Config {
        Config {
            source_name: source_name.to_string(),
            table,
        }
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

    /// Sets the value at a dotted path (see [`Config::set_assignment`]).
    pub fn set(&mut self, path: &str, value: &str) -> Result<(), ConfigError> {
        let v = parse_value(value);
        self.set_value(path, v)
    }

    /// Sets a TOML value at a dotted path, creating tables on the way.
    pub fn set_value(&mut self, path: &str, value: Value) -> Result<(), ConfigError> {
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

    /// [`study`](Self::study) validating large sweeps on at most `threads`
    /// threads (all cores when `None`); the result does not depend on it.
    pub fn study_with_threads(&self, threads: Option<usize>) -> Result<Study, ConfigError> {
        let mut base = self.table.clone();
        let sweep = base.remove("sweep");
        let continuation = base.remove("continuation");
        let invalid = |key: &str, value: String, message: String| ConfigError::Invalid {
            source_name: self.source_name.clone(),
            key: key.to_string(),
            value,
            message,
        };
        // The base case validates on its own first, so that its messages are
        // not blamed on a sweep value.
        let raw = deserialize(&base, &self.source_name)?;
        let output = resolve_output(raw.output(), &self.source_name)?;

        let mut axes: Vec<(String, Vec<Value>)> = Vec::new();
        if let Some(sweep) = sweep {
            let Value::Table(t) = sweep else {
                return Err(invalid(
                    "sweep",
                    short(&sweep),
                    "expected a table of PATH = [values]".into(),
                ));
            };
            flatten_sweep(&t, "", &mut axes)
                .map_err(|(k, v, m)| invalid(&format!("sweep.{k}"), v, m))?;
        }
        let mut count: usize = 1;
        for (path, values) in &axes {
            if values.is_empty() {
                return Err(invalid(
                    &format!("sweep.\"{path}\""),
                    "[]".into(),
                    "expected a non-empty list of values".into(),
                ));
            }
            count = count
                .checked_mul(values.len())
                .filter(|&c| c <= MAX_SWEEP_CASES)
                .ok_or_else(|| {
                    invalid(
                        "sweep",
                        format!("{} paths", axes.len()),
                        format!("the sweep expands to more than {MAX_SWEEP_CASES} cases"),
                    )
                })?;
        }
        let continuation = match continuation {
            None => None,
            Some(v) => Some(resolve_continuation(&v, &axes, &self.source_name)?),
        };
        // A fault of the base values is named once, about the file, when the
        // first case that fails has the same fault as the base without its
        // sweep (below). The base is not refused on its own: a swept value
        // can make valid what the base's value would not (a step count too
        // few at the base speed but enough at every swept one).
        let width = format!("{}", count.saturating_sub(1)).len().max(3);
        let make_case = |index: usize| -> Result<Case, ConfigError> {
            let mut table = base.clone();
            let mut values = Vec::with_capacity(axes.len());
            let mut rem = index;
            let mut picks = vec![0usize; axes.len()];
            for (k, (_, vals)) in axes.iter().enumerate().rev() {
                picks[k] = rem % vals.len();
                rem /= vals.len();
            }
            for (k, (path, vals)) in axes.iter().enumerate() {
                let v = vals[picks[k]].clone();
                values.push((path.clone(), value_text(&v)));
                set_path(&mut table, path, v.clone())
                    .map_err(|m| invalid(&format!("sweep.\"{path}\""), value_text(&v), m))?;
            }
            let case_source = if axes.is_empty() {
                self.source_name.clone()
            } else {
                let desc: Vec<String> = values.iter().map(|(p, v)| format!("{p} = {v}")).collect();
                format!(
                    "{} (sweep case {index}: {})",
                    self.source_name,
                    desc.join(", ")
                )
            };
            let case_raw = if axes.is_empty() {
                raw.clone()
            } else {
                deserialize(&table, &case_source)?
            };
            let r = resolve_any(&case_raw, &case_source).map_err(|e| {
                // A fault of the base values is reported as the file's, not
                // as the first sweep case's: the sweep is not what is wrong.
                if axes.is_empty() {
                    return e;
                }
                match resolve_any(&raw, &self.source_name) {
                    Err(base) if same_fault(&base, &e) => base,
                    _ => e,
                }
            })?;
            Ok(Case {
                index,
                name: format!("case-{index:0width$}"),
                values,
                pair: r.pair,
                solver: r.solver,
                step_note: r.step_note,
                geometry: r.geometry,
                provenance: r.provenance,
            })
        };
        // Large sweeps are validated and derived in parallel, a block at a
        // time, on a pool of this call's own (never rayon's global one, which
        // a forked child could not use); the first failing case in sweep
        // order is the one reported, as in a serial pass, and no work is done
        // past its block.
        let mut cases = Vec::with_capacity(count);
        let threads = threads
            .or_else(|| std::thread::available_parallelism().ok().map(Into::into))
            .unwrap_or(1)
            .max(1);
        let pool = if count >= PARALLEL_VALIDATION && threads > 1 {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .ok()
        } else {
            None
        };
        let block = 1024;
        for start in (0..count).step_by(block) {
            let range = start..(start + block).min(count);
            let made: Vec<Result<Case, ConfigError>> = match &pool {
                Some(pool) => pool.install(|| range.into_par_iter().map(make_case).collect()),
                None => range.map(make_case).collect(),
            };
            for case in made {
                cases.push(case?);
            }
        }
        Ok(Study {
            source_name: self.source_name.clone(),
            sweep_paths: axes.into_iter().map(|(p, _)| p).collect(),
            cases,
            output,
            continuation,
        })
    }
}

/// Whether two validation errors are about the same key, value and problem
/// (whatever their source names).
fn same_fault(a: &ConfigError, b: &ConfigError) -> bool {
    match (a, b) {
        (
            ConfigError::Invalid {
                key,
                value,
                message,
                ..
            },
            ConfigError::Invalid {
                key: k,
                value: v,
                message: m,
                ..
            },
        ) => key == k && value == v && message == m,
        _ => false,
    }
}

fn short(v: &Value) -> String {
    let s = value_text(v);
    if s.len() > 60 {
        format!(
            "{}...",
            &s[..s
                .char_indices()
                .take(57)
                .last()
                .map(|(i, c)| i + c.len_utf8())
                .unwrap_or(0)]
        )
    } else {
        s
    }
}

/// A number for a message: as Rust prints it in the usual range, in exponent
/// form beyond it (so that `1e300` is not written out in 301 digits).
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e16).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// A frequency (or a step count) in whole units for a message, in exponent
/// form when it is beyond any sensible value.
fn hz(v: f64) -> String {
    if v.is_finite() && v.abs() < 1e16 {
        format!("{v:.0}")
    } else {
        format!("{v:e}")
    }
}

/// A value as it would be written in TOML.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => format!("{s:?}"),
        // Value's Display writes a lone datetime as serde's private table.
        Value::Datetime(d) => d.to_string(),
        other => other.to_string(),
    }
}

fn parse_value(text: &str) -> Value {
    let doc = format!("v = {text}");
    match doc.parse::<Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(text.to_string())),
        Err(_) => Value::String(text.to_string()),
    }
}

fn set_path(table: &mut Table, path: &str, value: Value) -> Result<(), String> {
    // In [sweep] the rest of the path is one key: `sweep.operating.speed_rpm`
    // sets the list swept over `operating.speed_rpm`.
    if let Some(rest) = path.strip_prefix("sweep.") {
        let sweep = table
            .entry("sweep")
            .or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(sweep) = sweep else {
            return Err("`sweep` is a value, not a table".into());
        };
        remove_nested(sweep, rest);
        sweep.insert(rest.to_string(), value);
        return Ok(());
    }
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err("expected a dotted path such as operating.speed_rpm".into());
    }
    let mut t = table;
    for part in &parts[..parts.len() - 1] {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            _ => return Err(format!("`{part}` is a value, not a table")),
        };
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Removes a nested spelling (`[sweep.operating] speed_rpm = ...`) of a swept path.
fn remove_nested(sweep: &mut Table, path: &str) {
    if let Some((head, tail)) = path.split_once('.') {
        if let Some(Value::Table(inner)) = sweep.get_mut(head) {
            inner.remove(tail);
            remove_nested(inner, tail);
            if inner.is_empty() {
                sweep.remove(head);
            }
        }
    }
}

fn flatten_sweep(
    t: &Table,
    prefix: &str,
    out: &mut Vec<(String, Vec<Value>)>,
) -> Result<(), (String, String, String)> {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Array(a) => {
                if out.iter().any(|(p, _)| p == &path) {
                    return Err((format!("\"{path}\""), String::new(), "swept twice".into()));
                }
                out.push((path, a.clone()))
            }
            Value::Table(inner) => flatten_sweep(inner, &path, out)?,
            other => {
                return Err((
                    format!("\"{path}\""),
                    short(other),
                    "expected a list of values to sweep".into(),
                ))
            }
        }
    }
    Ok(())
}

fn resolve_continuation(
    v: &Value,
    axes: &[(String, Vec<Value>)],
    source: &str,
) -> Result<Continuation, ConfigError> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Raw {
        parameter: String,
        #[serde(default = "up_down")]
        direction: String,
    }
    fn up_down() -> String {
        "up-down".into()
    }
    let mut t = Table::new();
    t.insert("continuation".into(), v.clone());
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Wrap {
        continuation: Raw,
    }
    let w: Wrap = from_table(&t, source)?;
    let raw = w.continuation;
    if !axes.iter().any(|(p, _)| p == &raw.parameter) {
        return Err(ConfigError::Invalid {
            source_name: source.into(),
            key: "continuation.parameter".into(),
            value: format!("{:?}", raw.parameter),
            message: "expected one of the swept paths of [sweep]".into(),
        });
    }
    if !["up", "down", "up-down"].contains(&raw.direction.as_str()) {
        return Err(ConfigError::Invalid {
            source_name: source.into(),
            key: "continuation.direction".into(),
            value: format!("{:?}", raw.direction),
            message: "expected \"up\", \"down\" or \"up-down\"".into(),
        });
    }
    Ok(Continuation {
        parameter: raw.parameter,
        direction: raw.direction,
    })
}

// ---------------------------------------------------------------------------
// Raw structs: the file's shape. Units in key names.

/// Steps per mesh period: a number, or `"auto"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
enum StepsSetting {
    Count(i64),
    Word(String),
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConfig {
    #[serde(default)]
    title: Option<String>,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    geometry: Option<RawGeometry>,
    #[serde(default)]
    material: Option<RawMaterial>,
    pinion: RawBody,
    gear: RawBody,
    bearings: RawBearings,
    mesh: RawMesh,
    operating: RawOperating,
    #[serde(default)]
    pitch_error: RawPitchError,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    output: RawOutput,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    teeth: i64,
    #[serde(default)]
    mass_kg: Option<f64>,
    #[serde(default)]
    polar_inertia_kg_m2: Option<f64>,
    #[serde(default)]
    base_radius_mm: Option<f64>,
    #[serde(default)]
    profile_shift: Option<f64>,
    #[serde(default)]
    addendum_coefficient: Option<f64>,
    #[serde(default)]
    dedendum_coefficient: Option<f64>,
    #[serde(default)]
    bore_diameter_mm: Option<f64>,
    #[serde(default)]
    web_thickness_mm: Option<f64>,
    #[serde(default)]
    rim_thickness_mm: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGeometry {
    normal_module_mm: f64,
    normal_pressure_angle_deg: f64,
    helix_angle_deg: f64,
    #[serde(default)]
    hand: Option<String>,
    face_width_mm: f64,
    #[serde(default)]
    centre_distance_mm: Option<f64>,
    #[serde(default)]
    application_factor: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    density_kg_m3: f64,
    #[serde(default)]
    youngs_modulus_gpa: Option<f64>,
    #[serde(default)]
    poisson_ratio: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBearings {
    #[serde(default)]
    damping_ratio: Option<f64>,
    pinion: RawSupport,
    gear: RawSupport,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSupport {
    transverse_stiffness_n_per_m: f64,
    axial_stiffness_n_per_m: f64,
    #[serde(default)]
    damping_ratio: Option<f64>,
    #[serde(default)]
    transverse_damping_n_s_per_m: Option<f64>,
    #[serde(default)]
    axial_damping_n_s_per_m: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMesh {
    #[serde(default)]
    base_helix_angle_deg: Option<f64>,
    #[serde(default)]
    mean_stiffness_n_per_m: Option<f64>,
    #[serde(default)]
    stiffness_cos_relative: Option<Vec<f64>>,
    #[serde(default)]
    stiffness_sin_relative: Option<Vec<f64>>,
    #[serde(default)]
    transverse_contact_ratio: Option<f64>,
    #[serde(default)]
    overlap_ratio: Option<f64>,
    #[serde(default)]
    stiffness_harmonics: Option<i64>,
    #[serde(default)]
    damping_ratio: Option<f64>,
    #[serde(default)]
    damping_n_s_per_m: Option<f64>,
    backlash_um: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOperating {
    pinion_torque_nm: f64,
    speed_rpm: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPitchError {
    #[serde(default)]
    amplitude_um: Option<f64>,
    #[serde(default)]
    harmonics_um: Option<Vec<f64>>,
    #[serde(default)]
    harmonic_phases_deg: Option<Vec<f64>>,
    #[serde(default)]
    accuracy_class: Option<i64>,
    #[serde(default)]
    tolerance_of: Option<String>,
    #[serde(default)]
    mean_um: f64,
    #[serde(default)]
    phase_deg: f64,
    #[serde(default = "one")]
    scale: f64,
}

fn one() -> f64 {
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
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSolver {
    #[serde(default = "default_steps")]
    steps_per_mesh_period: StepsSetting,
    #[serde(default = "default_transient")]
    transient_mesh_periods: i64,
    #[serde(default = "default_recorded")]
    recorded_mesh_periods: i64,
    #[serde(default = "default_limit")]
    divergence_limit_mm: f64,
}

fn default_steps() -> StepsSetting {
    StepsSetting::Count(256)
}
fn default_transient() -> i64 {
    200
}
fn default_recorded() -> i64 {
    128
}
fn default_limit() -> f64 {
    10.0
}

impl Default for RawSolver {
    fn default() -> Self {
        RawSolver {
            steps_per_mesh_period: default_steps(),
            transient_mesh_periods: default_transient(),
            recorded_mesh_periods: default_recorded(),
            divergence_limit_mm: default_limit(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default)]
    directory: Option<String>,
    #[serde(default)]
    timeseries_mesh_periods: Option<i64>,
    #[serde(default)]
    spectrum_max_order: Option<i64>,
}

// ---------------------------------------------------------------------------
// Stage one: deserialization with the failing key named.

fn from_table<T: for<'de> Deserialize<'de>>(table: &Table, source: &str) -> Result<T, ConfigError> {
    let value = Value::Table(table.clone());
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        // toml appends the table ("in `pinion`") on further lines; the key
        // path says it already.
        let inner = e.into_inner().to_string();
        let inner = inner.lines().next().unwrap_or("").trim().to_string();
        let (key, message) = explain_serde(&path, &inner);
        let value = value_at(table, &key).map(short).unwrap_or_default();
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
enum RawAny {
    Physical(Box<RawConfig>),
    Dimensionless(Box<RawDimensionlessConfig>),
}

impl RawAny {
    fn output(&self) -> &RawOutput {
        match self {
            RawAny::Physical(r) => &r.output,
            RawAny::Dimensionless(r) => &r.output,
        }
    }
}

fn deserialize(table: &Table, source: &str) -> Result<RawAny, ConfigError> {
    if table.contains_key("dimensionless") {
        Ok(RawAny::Dimensionless(Box::new(from_table(table, source)?)))
    } else {
        Ok(RawAny::Physical(Box::new(from_table(table, source)?)))
    }
}

fn resolve_any(raw: &RawAny, source: &str) -> Result<Resolved, ConfigError> {
    match raw {
        RawAny::Physical(r) => resolve(r, source),
        RawAny::Dimensionless(r) => resolve_dimensionless(r, source),
    }
}

/// The dimensionless study form: the parameters of MODEL.md section 4 given
/// directly, torsional coordinate only (rigid supports), spur mesh.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDimensionlessConfig {
    #[serde(default)]
    title: Option<String>,
    #[serde(default)]
    description: Option<String>,
    dimensionless: RawDimensionless,
    #[serde(default)]
    solver: RawSolver,
    #[serde(default)]
    output: RawOutput,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDimensionless {
    omega: f64,
    damping_ratio: f64,
    f_n: f64,
    #[serde(default)]
    stiffness_cos_relative: Option<Vec<f64>>,
    #[serde(default)]
    stiffness_sin_relative: Option<Vec<f64>>,
    #[serde(default)]
    error_amplitudes: Option<Vec<f64>>,
    #[serde(default)]
    error_phases_deg: Option<Vec<f64>>,
    #[serde(default = "one")]
    error_scale: f64,
    #[serde(default = "yes")]
    rigid_supports: bool,
    #[serde(default)]
    divergence_limit: Option<f64>,
}

fn yes() -> bool {
    true
}

/// Resolves the dimensionless form into the equivalent gear pair with unit
/// scales: `b' = 1 m`, `omega_n = 1 rad/s`, `m_e = 1 kg`, so that every
/// displacement in metres is the non-dimensional `delta`, every time in
/// seconds is `tau`, and an acceleration in m/s^2 is `delta''`.
fn resolve_dimensionless(
    raw: &RawDimensionlessConfig,
    source: &str,
) -> Result<Resolved, ConfigError> {
    let _ = (&raw.title, &raw.description);
    let c = Checker { source };
    let d = &raw.dimensionless;
    if !d.rigid_supports {
        return Err(c.err(
            "dimensionless.rigid_supports",
            "false",
            "the dimensionless form models the torsional coordinate alone; give the lumped or geometric form for flexible supports",
        ));
    }
    let omega = c.positive("dimensionless.omega", d.omega)?;
    let omega = c.range("dimensionless.omega", omega, 1e-3, 1e3, "")?;
    let zeta = c.ratio("dimensionless.damping_ratio", d.damping_ratio)?;
    let f_n = c.finite("dimensionless.f_n", d.f_n)?;
    let scale = c.non_negative("dimensionless.error_scale", d.error_scale)?;
    let mesh = RawMesh {
        base_helix_angle_deg: Some(0.0),
        mean_stiffness_n_per_m: Some(1.0),
        stiffness_cos_relative: d.stiffness_cos_relative.clone(),
        stiffness_sin_relative: d.stiffness_sin_relative.clone(),
        transverse_contact_ratio: None,
        overlap_ratio: None,
        stiffness_harmonics: None,
        damping_ratio: None,
        damping_n_s_per_m: Some(2.0 * zeta),
        backlash_um: 2e6,
    };
    let (cos, sin) = resolve_harmonics(&mesh, &c)
        .map_err(|e| rename_key(e, "mesh.", "dimensionless."))?
        .unwrap_or_default();
    let stiffness = MeshStiffness {
        mean: 1.0,
        cos,
        sin,
    };
    if stiffness.lower_bound() <= 0.0 {
        return Err(c.err(
            "dimensionless.stiffness_cos_relative",
            format!(
                "sum of harmonic magnitudes {:.4}",
                1.0 - stiffness.lower_bound()
            ),
            "the stiffness harmonics would make k(t) negative (their magnitudes must sum below 1)",
        ));
    }
    // Static transmission error in units of b'; 1e6 b' is far beyond any study.
    let harmonics = sinusoids(
        &c,
        [
            "dimensionless.error_amplitudes",
            "dimensionless.error_phases_deg",
        ],
        &d.error_amplitudes.clone().unwrap_or_default(),
        d.error_phases_deg.as_deref(),
        (1e6, "b'"),
        scale,
    )?;
    let (first, rest) = match harmonics.split_first() {
        Some((f, r)) => (*f, r.to_vec()),
        None => ((0.0, 0.0), Vec::new()),
    };
    // Supports: a nominal spring and a mass large enough that the modal
    // analysis puts their modes at ~0 Hz; the model keeps them still.
    let support = Support {
        stiffness: 1.0,
        damping: 0.0,
    };
    let body = Body {
        teeth: 1,
        mass: 1e30,
        polar_inertia: 2.0,
        base_radius: 1.0,
        transverse: support,
        axial: support,
    };
    let pair = GearPair {
        pinion: body,
        gear: body,
        base_helix_angle: 0.0,
        mesh_stiffness: stiffness,
        mesh_damping: 2.0 * zeta,
        half_backlash: 1.0,
        pinion_torque: f_n,
        // z_p = 1 and omega_n = 1 rad/s: the mesh frequency Omega = omega.
        pinion_speed_rpm: 60.0 * omega / (2.0 * PI),
        pitch_error: PitchError {
            mean: 0.0,
            amplitude: first.0,
            phase: first.1,
            higher_harmonics: rest,
        },
        rigid_supports: true,
    };
    let (mut solver, step_note) = resolve_solver(&raw.solver, &pair, &c)?;
    let limit = match d.divergence_limit {
        Some(v) => c.range("dimensionless.divergence_limit", v, 1.0, 1e9, "b'")?,
        None => 1e3,
    };
    // In metres of the unit-scaled pair, i.e. in b'.
    solver.divergence_limit_nm = (limit * 1e9).round() as u64;
    let provenance = vec![(
        "model".to_string(),
        "dimensionless form: b' = 1 m, omega_n = 1 rad/s, m_e = 1 kg, rigid supports".to_string(),
    )];
    Ok(Resolved {
        pair,
        solver,
        step_note,
        geometry: None,
        provenance,
    })
}

fn rename_key(e: ConfigError, from: &str, to: &str) -> ConfigError {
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

/// Turns serde's wording into the key it is about and a message for a gear engineer.
fn explain_serde(path: &str, inner: &str) -> (String, String) {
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
fn plain_types(message: &str) -> String {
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
fn value_at<'a>(table: &'a Table, path: &str) -> Option<&'a Value> {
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

// ---------------------------------------------------------------------------
// Stage two: validation and resolution into SI.

struct Checker<'a> {
    source: &'a str,
}

impl Checker<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, message: &str) -> ConfigError {
        ConfigError::Invalid {
            source_name: self.source.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            message: message.to_string(),
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a finite number"))
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if self.finite(key, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a positive value"))
        }
    }

    /// A positive value no larger than `max` (one of the `MAX_*` bounds).
    fn positive_up_to(&self, key: &str, v: f64, max: f64, unit: &str) -> Result<f64, ConfigError> {
        if self.positive(key, v)? <= max {
            Ok(v)
        } else {
            Err(self.err(
                key,
                num(v),
                &format!("expected a positive value up to {max:e} {unit}"),
            ))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a value >= 0"))
        }
    }

    /// A value from 0 to `max` (one of the `MAX_*` bounds).
    fn non_negative_up_to(
        &self,
        key: &str,
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ConfigError> {
        if self.non_negative(key, v)? <= max {
            Ok(v)
        } else {
            Err(self.err(
                key,
                num(v),
                &format!("expected a value from 0 to {max:e} {unit}"),
            ))
        }
    }

    /// A finite value of magnitude up to `max` (one of the `MAX_*` bounds).
    fn within(&self, key: &str, v: f64, max: f64, unit: &str) -> Result<f64, ConfigError> {
        if self.finite(key, v)?.abs() <= max {
            Ok(v)
        } else {
            Err(self.err(
                key,
                num(v),
                &format!("expected a value from -{max:e} to {max:e} {unit}"),
            ))
        }
    }

    fn ratio(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && (0.0..1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a damping ratio in [0, 1)"))
        }
    }

    fn range(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.err(
                key,
                num(v),
                &format!("expected a value from {lo} to {hi} {unit}"),
            ))
        }
    }

    fn count(&self, key: &str, v: i64, lo: i64, hi: i64) -> Result<usize, ConfigError> {
        if (lo..=hi).contains(&v) {
            Ok(v as usize)
        } else {
            Err(self.err(key, v, &format!("expected an integer from {lo} to {hi}")))
        }
    }
}

fn resolve_output(raw: &RawOutput, source: &str) -> Result<OutputSettings, ConfigError> {
    let c = Checker { source };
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
    })
}

struct Resolved {
    pair: GearPair,
    solver: SolverSettings,
    step_note: String,
    geometry: Option<GeometryReport>,
    provenance: Vec<(String, String)>,
}

/// Young's modulus of steel that ISO 6336-1's `c'_th` assumes, GPa.
pub const STEEL_YOUNGS_MODULUS_GPA: f64 = 206.0;

fn resolve_geometry(
    raw: &RawConfig,
    g: &RawGeometry,
    c: &Checker,
) -> Result<GeometryReport, ConfigError> {
    let geo_err = |key: &str, e: geometry::GeometryError| c.err(key, "", &e.to_string());
    let mn = c.positive_up_to(
        "geometry.normal_module_mm",
        g.normal_module_mm,
        MAX_MODULE_MM,
        "mm",
    )? * 1e-3;
    let alpha_n = c.range(
        "geometry.normal_pressure_angle_deg",
        g.normal_pressure_angle_deg,
        0.0,
        45.0,
        "deg",
    )?;
    if alpha_n <= 0.0 {
        return Err(c.err(
            "geometry.normal_pressure_angle_deg",
            alpha_n,
            "expected a positive angle",
        ));
    }
    let beta = c.range(
        "geometry.helix_angle_deg",
        g.helix_angle_deg,
        0.0,
        45.0,
        "deg",
    )?;
    let b = c.positive_up_to(
        "geometry.face_width_mm",
        g.face_width_mm,
        MAX_LENGTH_MM,
        "mm",
    )? * 1e-3;
    let teeth = |name: &str, t: i64| -> Result<u32, ConfigError> {
        Ok(c.count(&format!("{name}.teeth"), t, 5, 100_000)? as u32)
    };
    let coef =
        |key: String, v: Option<f64>, default: f64, lo: f64, hi: f64| -> Result<f64, ConfigError> {
            match v {
                Some(v) => c.range(&key, v, lo, hi, ""),
                None => Ok(default),
            }
        };
    let bodies = [&raw.pinion, &raw.gear];
    let mut pg = PairGeometry::new(
        mn,
        [
            teeth("pinion", raw.pinion.teeth)?,
            teeth("gear", raw.gear.teeth)?,
        ],
        alpha_n.to_radians(),
        beta.to_radians(),
        b,
    );
    for (i, (name, body)) in ["pinion", "gear"].iter().zip(bodies).enumerate() {
        pg.profile_shift[i] = coef(
            format!("{name}.profile_shift"),
            body.profile_shift,
            0.0,
            -2.0,
            3.0,
        )?;
        pg.addendum_coefficient[i] = coef(
            format!("{name}.addendum_coefficient"),
            body.addendum_coefficient,
            1.0,
            0.0,
            3.0,
        )?;
        pg.dedendum_coefficient[i] = coef(
            format!("{name}.dedendum_coefficient"),
            body.dedendum_coefficient,
            1.25,
            0.0,
            3.0,
        )?;
    }
    if let Some(a) = g.centre_distance_mm {
        pg.centre_distance =
            Some(c.positive_up_to("geometry.centre_distance_mm", a, MAX_LENGTH_MM, "mm")? * 1e-3);
    }
    let derived = geometry::derive(&pg).map_err(|e| geo_err("geometry", e))?;
    let material = raw.material.as_ref().ok_or_else(|| {
        c.err(
            "material.density_kg_m3",
            "",
            "missing: the geometric form needs [material] density_kg_m3 for the blank masses",
        )
    })?;
    let density = c.positive_up_to(
        "material.density_kg_m3",
        material.density_kg_m3,
        MAX_DENSITY_KG_M3,
        "kg/m^3",
    )?;
    let youngs = match material.youngs_modulus_gpa {
        Some(e) => c.positive_up_to(
            "material.youngs_modulus_gpa",
            e,
            MAX_YOUNGS_MODULUS_GPA,
            "GPa",
        )?,
        None => STEEL_YOUNGS_MODULUS_GPA,
    };
    if let Some(nu) = material.poisson_ratio {
        c.range("material.poisson_ratio", nu, 0.0, 0.5, "")?;
    }
    let mut mass = [0.0; 2];
    let mut inertia = [0.0; 2];
    let mut web: Option<WebbedBlank> = None;
    for (i, (name, body)) in ["pinion", "gear"].iter().zip(bodies).enumerate() {
        let blank = match body.bore_diameter_mm {
            None => Blank::SolidDisc,
            Some(d) => Blank::DiscWithBore {
                bore_diameter: c.positive_up_to(
                    &format!("{name}.bore_diameter_mm"),
                    d,
                    MAX_LENGTH_MM,
                    "mm",
                )? * 1e-3,
            },
        };
        let (m, j) = geometry::mass_and_inertia(&blank, derived.reference_radii[i], b, density)
            .map_err(|e| geo_err(&format!("{name}.bore_diameter_mm"), e))?;
        mass[i] = m;
        inertia[i] = j;
        match (body.web_thickness_mm, body.rim_thickness_mm) {
            (Some(w), Some(r)) => {
                let w = WebbedBlank {
                    web_thickness: c.positive_up_to(
                        &format!("{name}.web_thickness_mm"),
                        w,
                        MAX_LENGTH_MM,
                        "mm",
                    )? * 1e-3,
                    rim_thickness: c.positive_up_to(
                        &format!("{name}.rim_thickness_mm"),
                        r,
                        MAX_LENGTH_MM,
                        "mm",
                    )? * 1e-3,
                };
                // One C_R for the pair: the thinner web (the more flexible blank) governs.
                if web.is_none_or(|o| w.web_thickness < o.web_thickness) {
                    web = Some(w);
                }
            }
            (None, None) => {}
            _ => {
                return Err(c.err(
                    &format!("{name}.web_thickness_mm"),
                    "",
                    "give both web_thickness_mm and rim_thickness_mm for a webbed blank, or neither for a solid one",
                ))
            }
        }
    }
    let torque = c.within(
        "operating.pinion_torque_nm",
        raw.operating.pinion_torque_nm,
        MAX_TORQUE_NM,
        "N m",
    )?;
    let mut inputs = StiffnessInputs::new(torque);
    if let Some(ka) = g.application_factor {
        inputs.application_factor = c.range("geometry.application_factor", ka, 1.0, 10.0, "")?;
    }
    inputs.web = web;
    let mut iso = geometry::mean_mesh_stiffness(&pg, &inputs)
        .map_err(|e| geo_err("mesh.mean_stiffness_n_per_m (ISO 6336-1)", e))?;
    // ISO 6336-1: c'_th holds for steel on steel; other materials scale c' by E / E_steel.
    let material_factor = youngs / STEEL_YOUNGS_MODULUS_GPA;
    iso.single_stiffness *= material_factor;
    iso.mesh_stiffness *= material_factor;
    iso.mean_mesh_stiffness *= material_factor;
    let n = match raw.mesh.stiffness_harmonics {
        Some(n) => c.count("mesh.stiffness_harmonics", n, 0, 100)?,
        None => 5,
    };
    let harmonics = geometry::contact_line_harmonics(
        derived.transverse_contact_ratio,
        derived.overlap_ratio,
        n,
    )
    .map_err(|e| geo_err("mesh.stiffness_harmonics", e))?;
    let pe = &raw.pitch_error;
    let pitch_tolerance = match pe.accuracy_class {
        None => None,
        Some(class) => {
            let class = c.count("pitch_error.accuracy_class", class, 1, 11)? as u32;
            let member = pe.tolerance_of.clone().unwrap_or_else(|| "pinion".into());
            let tol = |i: usize| -> Result<[f64; 2], ConfigError> {
                let gear = ToleranceGear::of_member(&pg, i).map_err(|e| geo_err("geometry", e))?;
                let t = geometry::single_pitch_tolerance(&gear, class)
                    .map_err(|e| geo_err("pitch_error.accuracy_class (ISO 1328-1:2013)", e))?;
                Ok([t.unrounded * 1e6, t.rounded * 1e6])
            };
            let (p, q) = (tol(0)?, tol(1)?);
            let amplitude_um = match member.as_str() {
                "pinion" => p[1],
                "gear" => q[1],
                // Two independent single pitch deviations along the same line of action.
                "combined" => p[1].hypot(q[1]),
                other => {
                    return Err(c.err(
                        "pitch_error.tolerance_of",
                        format!("{other:?}"),
                        "expected \"pinion\", \"gear\" or \"combined\"",
                    ))
                }
            };
            Some(PitchTolerance {
                class,
                member,
                pinion_um: p,
                gear_um: q,
                amplitude_um,
            })
        }
    };
    Ok(GeometryReport {
        derived,
        blank_mass_kg: mass,
        blank_inertia_kg_m2: inertia,
        iso6336: iso,
        material_factor,
        contact_line_harmonics: harmonics,
        pitch_tolerance,
    })
}

fn resolve(raw: &RawConfig, source: &str) -> Result<Resolved, ConfigError> {
    let _ = (&raw.title, &raw.description);
    let c = Checker { source };
    let front = match &raw.geometry {
        Some(g) => Some(resolve_geometry(raw, g, &c)?),
        None => {
            for (name, b) in [("pinion", &raw.pinion), ("gear", &raw.gear)] {
                let geometric = [
                    ("profile_shift", b.profile_shift.is_some()),
                    ("addendum_coefficient", b.addendum_coefficient.is_some()),
                    ("dedendum_coefficient", b.dedendum_coefficient.is_some()),
                    ("bore_diameter_mm", b.bore_diameter_mm.is_some()),
                    ("web_thickness_mm", b.web_thickness_mm.is_some()),
                    ("rim_thickness_mm", b.rim_thickness_mm.is_some()),
                ];
                if let Some((k, _)) = geometric.iter().find(|(_, given)| *given) {
                    return Err(c.err(
                        &format!("{name}.{k}"),
                        "",
                        "is a geometric key: it needs a [geometry] table",
                    ));
                }
            }
            if raw.material.is_some() {
                return Err(c.err(
                    "material",
                    "",
                    "[material] is used by the geometric form: it needs a [geometry] table",
                ));
            }
            None
        }
    };
    let geo = front.as_ref();
    let mut provenance: Vec<(String, String)> = Vec::new();
    // A quantity given directly wins over the geometric derivation; the
    // provenance records which one was used (and what the other would give).
    let mut pick =
        |key: &str, given: Option<f64>, derived: Option<(f64, &str)>| -> Result<f64, ConfigError> {
            match (given, derived) {
                (Some(v), d) => {
                    let how = match d {
                        Some((dv, _)) => format!("given (the geometric form would give {dv:.7})"),
                        None => "given".to_string(),
                    };
                    provenance.push((key.to_string(), how));
                    Ok(v)
                }
                (None, Some((v, how))) => {
                    provenance.push((key.to_string(), how.to_string()));
                    Ok(v)
                }
                (None, None) => Err(c.err(
                    key,
                    "",
                    "missing key (give it, or use the geometric form with a [geometry] table)",
                )),
            }
        };
    let mut lumped = |name: &str, i: usize, b: &RawBody| -> Result<(f64, f64, f64), ConfigError> {
        let m = pick(
            &format!("{name}.mass_kg"),
            b.mass_kg,
            geo.map(|g| (g.blank_mass_kg[i], "blank geometry and density")),
        )?;
        let j = pick(
            &format!("{name}.polar_inertia_kg_m2"),
            b.polar_inertia_kg_m2,
            geo.map(|g| (g.blank_inertia_kg_m2[i], "blank geometry and density")),
        )?;
        let r = pick(
            &format!("{name}.base_radius_mm"),
            b.base_radius_mm,
            geo.map(|g| (g.derived.base_radii[i] * 1e3, "involute geometry")),
        )?;
        Ok((m, j, r))
    };
    let (mp, jp, rp) = lumped("pinion", 0, &raw.pinion)?;
    let (mg, jg, rg) = lumped("gear", 1, &raw.gear)?;
    let m = &raw.mesh;
    let beta_deg = pick(
        "mesh.base_helix_angle_deg",
        m.base_helix_angle_deg,
        geo.map(|g| (g.derived.base_helix_angle.to_degrees(), "involute geometry")),
    )?;
    let km = pick(
        "mesh.mean_stiffness_n_per_m",
        m.mean_stiffness_n_per_m,
        geo.map(|g| (g.iso6336.mean_mesh_stiffness, "ISO 6336-1 method B")),
    )?;
    let body = |name: &str,
                teeth: i64,
                (mass, polar_inertia, base_radius): (f64, f64, f64),
                s: &RawSupport|
     -> Result<Body, ConfigError> {
        let teeth = c.count(&format!("{name}.teeth"), teeth, 1, 100_000)? as u32;
        let mass = c.positive_up_to(&format!("{name}.mass_kg"), mass, MAX_MASS_KG, "kg")?;
        let polar_inertia = c.positive_up_to(
            &format!("{name}.polar_inertia_kg_m2"),
            polar_inertia,
            MAX_POLAR_INERTIA_KG_M2,
            "kg m^2",
        )?;
        let base_radius = c.positive_up_to(
            &format!("{name}.base_radius_mm"),
            base_radius,
            MAX_BASE_RADIUS_MM,
            "mm",
        )? * 1e-3;
        let key = |k: &str| format!("bearings.{name}.{k}");
        let kt = c.positive_up_to(
            &key("transverse_stiffness_n_per_m"),
            s.transverse_stiffness_n_per_m,
            MAX_STIFFNESS_N_PER_M,
            "N/m",
        )?;
        let ka = c.positive_up_to(
            &key("axial_stiffness_n_per_m"),
            s.axial_stiffness_n_per_m,
            MAX_STIFFNESS_N_PER_M,
            "N/m",
        )?;
        let ratio = match (s.damping_ratio, raw.bearings.damping_ratio) {
            (Some(r), _) => Some(c.ratio(&key("damping_ratio"), r)?),
            (None, Some(r)) => Some(c.ratio("bearings.damping_ratio", r)?),
            (None, None) => None,
        };
        let damping = |dir: &str, given: Option<f64>, k: f64| -> Result<f64, ConfigError> {
            match (given, ratio) {
                (Some(v), _) => c.non_negative_up_to(
                    &key(&format!("{dir}_damping_n_s_per_m")),
                    v,
                    MAX_DAMPING_N_S_PER_M,
                    "N s/m",
                ),
                (None, Some(r)) => Ok(2.0 * r * (k * mass).sqrt()),
                (None, None) => Err(c.err(
                    &key(&format!("{dir}_damping_n_s_per_m")),
                    "",
                    "missing: give the coefficient, or a damping_ratio for the bearings",
                )),
            }
        };
        Ok(Body {
            teeth,
            mass,
            polar_inertia,
            base_radius,
            transverse: Support {
                stiffness: kt,
                damping: damping("transverse", s.transverse_damping_n_s_per_m, kt)?,
            },
            axial: Support {
                stiffness: ka,
                damping: damping("axial", s.axial_damping_n_s_per_m, ka)?,
            },
        })
    };
    let pinion = body(
        "pinion",
        raw.pinion.teeth,
        (mp, jp, rp),
        &raw.bearings.pinion,
    )?;
    let gear = body("gear", raw.gear.teeth, (mg, jg, rg), &raw.bearings.gear)?;
    let mut beta_b = c
        .range("mesh.base_helix_angle_deg", beta_deg, 0.0, 45.0, "deg")?
        .to_radians();
    if let Some(g) = &raw.geometry {
        match g.hand.as_deref() {
            None | Some("right") => {}
            // A left-hand pinion reverses the axial thrust: the axial axis is
            // flipped by a negative base helix angle.
            Some("left") => beta_b = -beta_b,
            Some(other) => {
                return Err(c.err(
                    "geometry.hand",
                    format!("{other:?}"),
                    "expected \"right\" or \"left\" (the pinion's hand)",
                ))
            }
        }
    }
    let km = c.positive_up_to(
        "mesh.mean_stiffness_n_per_m",
        km,
        MAX_STIFFNESS_N_PER_M,
        "N/m",
    )?;
    let (cos, sin) = match (geo, resolve_harmonics(m, &c)?) {
        (_, Some(h)) => {
            provenance.push(("mesh.stiffness_harmonics".into(), "given".into()));
            h
        }
        (Some(g), None) => {
            provenance.push((
                "mesh.stiffness_harmonics".into(),
                "contact-line closed form from the geometry's eps_a, eps_b".into(),
            ));
            g.contact_line_harmonics.iter().copied().unzip()
        }
        (None, None) => (Vec::new(), Vec::new()),
    };
    let mesh_stiffness = MeshStiffness {
        mean: km,
        cos: cos.iter().map(|v| v * km).collect(),
        sin: sin.iter().map(|v| v * km).collect(),
    };
    if mesh_stiffness.lower_bound() <= 0.0 {
        return Err(c.err(
            "mesh.stiffness_cos_relative",
            format!(
                "sum of harmonic magnitudes {:.4}",
                1.0 - mesh_stiffness.lower_bound() / km
            ),
            "the stiffness harmonics would make k(t) negative (their magnitudes must sum below 1)",
        ));
    }
    let half_backlash =
        c.non_negative_up_to("mesh.backlash_um", m.backlash_um, MAX_DISPLACEMENT_UM, "um")?
            * 0.5e-6;
    let pinion_torque = c.within(
        "operating.pinion_torque_nm",
        raw.operating.pinion_torque_nm,
        MAX_TORQUE_NM,
        "N m",
    )?;
    let speed = c.positive_up_to(
        "operating.speed_rpm",
        raw.operating.speed_rpm,
        MAX_SPEED_RPM,
        "rpm",
    )?;
    let pe = &raw.pitch_error;
    let scale = c.non_negative_up_to("pitch_error.scale", pe.scale, MAX_PITCH_ERROR_SCALE, "")?;
    let amplitude_um = match (
        pe.amplitude_um,
        geo.and_then(|g| g.pitch_tolerance.as_ref()),
    ) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                "pitch_error.amplitude_um",
                "",
                "give either pitch_error.amplitude_um or pitch_error.accuracy_class, not both",
            ))
        }
        (Some(a), None) => {
            c.non_negative_up_to("pitch_error.amplitude_um", a, MAX_DISPLACEMENT_UM, "um")?
        }
        (None, Some(t)) => {
            provenance.push((
                "pitch_error.amplitude_um".into(),
                format!("ISO 1328-1:2013 f_pT, class {}, {}", t.class, t.member),
            ));
            t.amplitude_um
        }
        (None, None) => {
            if pe.accuracy_class.is_some() {
                return Err(c.err(
                    "pitch_error.accuracy_class",
                    "",
                    "needs the geometric form (a [geometry] table) to compute f_pT",
                ));
            }
            0.0
        }
    };
    if pe.tolerance_of.is_some() && pe.accuracy_class.is_none() {
        return Err(c.err(
            "pitch_error.tolerance_of",
            "",
            "only applies with pitch_error.accuracy_class",
        ));
    }
    let amplitude = amplitude_um * 1e-6 * scale;
    let pitch_error = PitchError {
        mean: c.within("pitch_error.mean_um", pe.mean_um, MAX_DISPLACEMENT_UM, "um")? * 1e-6,
        amplitude,
        phase: c
            .within("pitch_error.phase_deg", pe.phase_deg, MAX_PHASE_DEG, "deg")?
            .to_radians(),
        higher_harmonics: resolve_error_harmonics(pe, scale, &c)?,
    };
    let mut pair = GearPair {
        pinion,
        gear,
        base_helix_angle: beta_b,
        mesh_stiffness,
        mesh_damping: 0.0,
        half_backlash,
        pinion_torque,
        pinion_speed_rpm: speed,
        pitch_error,
        rigid_supports: false,
    };
    let me = pair.equivalent_mass();
    pair.mesh_damping = match (m.damping_n_s_per_m, m.damping_ratio) {
        (Some(_), Some(_)) => {
            return Err(c.err(
                "mesh.damping_n_s_per_m",
                "",
                "give either mesh.damping_ratio or mesh.damping_n_s_per_m, not both",
            ))
        }
        (Some(v), None) => {
            c.non_negative_up_to("mesh.damping_n_s_per_m", v, MAX_DAMPING_N_S_PER_M, "N s/m")?
        }
        (None, Some(r)) => 2.0 * c.ratio("mesh.damping_ratio", r)? * (km * me).sqrt(),
        (None, None) => {
            return Err(c.err(
                "mesh.damping_ratio",
                "",
                "missing: give mesh.damping_ratio or mesh.damping_n_s_per_m",
            ))
        }
    };
    let (solver, step_note) = resolve_solver(&raw.solver, &pair, &c)?;
    Ok(Resolved {
        pair,
        solver,
        step_note,
        geometry: front,
        provenance,
    })
}

/// Higher mesh harmonics of the error, `(amplitude m, phase rad)` for orders 2, 3, ...
fn resolve_error_harmonics(
    pe: &RawPitchError,
    scale: f64,
    c: &Checker,
) -> Result<Vec<(f64, f64)>, ConfigError> {
    sinusoids(
        c,
        [
            "pitch_error.harmonics_um",
            "pitch_error.harmonic_phases_deg",
        ],
        &pe.harmonics_um.clone().unwrap_or_default(),
        pe.harmonic_phases_deg.as_deref(),
        (MAX_DISPLACEMENT_UM, "um"),
        1e-6 * scale,
    )
}

/// A list of sinusoids from their amplitudes and phases (deg; zero when not
/// given): `(amplitude * to_si, phase rad)`, each value checked under its key.
fn sinusoids(
    c: &Checker,
    [amp_key, phase_key]: [&str; 2],
    amps: &[f64],
    phases: Option<&[f64]>,
    (max_amp, unit): (f64, &str),
    to_si: f64,
) -> Result<Vec<(f64, f64)>, ConfigError> {
    let zeros = vec![0.0; amps.len()];
    let phases = phases.unwrap_or(&zeros);
    if phases.len() != amps.len() {
        return Err(c.err(
            phase_key,
            format!("{} values", phases.len()),
            &format!("expected as many values as {amp_key} ({})", amps.len()),
        ));
    }
    amps.iter()
        .zip(phases)
        .enumerate()
        .map(|(i, (a, p))| {
            let a = c.non_negative_up_to(&format!("{amp_key}[{i}]"), *a, max_amp, unit)?;
            let p = c.within(&format!("{phase_key}[{i}]"), *p, MAX_PHASE_DEG, "deg")?;
            Ok((a * to_si, p.to_radians()))
        })
        .collect()
}

/// Relative stiffness harmonics `(a_n/k_m, c_n/k_m)`.
type Harmonics = (Vec<f64>, Vec<f64>);

fn resolve_harmonics(m: &RawMesh, c: &Checker) -> Result<Option<Harmonics>, ConfigError> {
    let coefficients = m.stiffness_cos_relative.is_some() || m.stiffness_sin_relative.is_some();
    let ratios = m.transverse_contact_ratio.is_some() || m.overlap_ratio.is_some();
    if coefficients && ratios {
        return Err(c.err(
            "mesh.transverse_contact_ratio",
            "",
            "give the stiffness harmonics either as coefficients (stiffness_cos_relative, stiffness_sin_relative) or from contact ratios, not both",
        ));
    }
    if coefficients {
        let cos = m.stiffness_cos_relative.clone().unwrap_or_default();
        let sin = m.stiffness_sin_relative.clone().unwrap_or_default();
        if cos.len() != sin.len() {
            return Err(c.err(
                "mesh.stiffness_sin_relative",
                format!("{} values", sin.len()),
                &format!(
                    "expected as many values as mesh.stiffness_cos_relative ({})",
                    cos.len()
                ),
            ));
        }
        for (i, v) in cos.iter().enumerate() {
            c.finite(&format!("mesh.stiffness_cos_relative[{i}]"), *v)?;
        }
        for (i, v) in sin.iter().enumerate() {
            c.finite(&format!("mesh.stiffness_sin_relative[{i}]"), *v)?;
        }
        return Ok(Some((cos, sin)));
    }
    if ratios {
        let ea = c.range(
            "mesh.transverse_contact_ratio",
            m.transverse_contact_ratio.unwrap_or(f64::NAN),
            1.0,
            10.0,
            "",
        )?;
        let eb = c.range(
            "mesh.overlap_ratio",
            m.overlap_ratio.unwrap_or(f64::NAN),
            0.0,
            20.0,
            "",
        )?;
        let n = c.count(
            "mesh.stiffness_harmonics",
            m.stiffness_harmonics.unwrap_or(5),
            0,
            100,
        )?;
        return Ok(Some(contact_line_coefficients(ea, eb, n)));
    }
    Ok(None)
}

/// Relative stiffness harmonics `(a_n/k_m, c_n/k_m)` of a perfect helical
/// gear from the contact-line closed form of MODEL.md section 5:
/// `l(t)/l_m = 1 + sum 2 sinc(n eps_a) sinc(n eps_b) cos(2 pi n t/T_z - pi n (eps_a + eps_b))`.
pub fn contact_line_coefficients(eps_a: f64, eps_b: f64, harmonics: usize) -> (Vec<f64>, Vec<f64>) {
    let sinc = |u: f64| {
        if u == 0.0 {
            1.0
        } else {
            (PI * u).sin() / (PI * u)
        }
    };
    (1..=harmonics)
        .map(|n| {
            let n = n as f64;
            let mag = 2.0 * sinc(n * eps_a) * sinc(n * eps_b);
            let psi = PI * n * (eps_a + eps_b);
            (mag * psi.cos(), mag * psi.sin())
        })
        .unzip()
}

fn resolve_solver(
    raw: &RawSolver,
    pair: &GearPair,
    c: &Checker,
) -> Result<(SolverSettings, String), ConfigError> {
    let transient = c.count(
        "solver.transient_mesh_periods",
        raw.transient_mesh_periods,
        0,
        10_000_000,
    )?;
    let recorded = c.count(
        "solver.recorded_mesh_periods",
        raw.recorded_mesh_periods,
        1,
        1_000_000,
    )?;
    let limit_mm = c.positive("solver.divergence_limit_mm", raw.divergence_limit_mm)?;
    let limit_mm = c.range("solver.divergence_limit_mm", limit_mm, 1e-6, 1e6, "mm")?;
    // The eigensolver is only asked about a finite, representable problem:
    // the trace of M^-1 K bounds the largest eigenvalue w_max^2 from above.
    let (mass, bearings, g) = modal::matrices(pair);
    let trace: f64 = (0..5)
        .map(|i| {
            (bearings[(i, i)] + g[i] * g[i] * pair.mesh_stiffness.upper_bound()) / mass[(i, i)]
        })
        .sum();
    if !(trace.is_finite() && trace <= 1e200) {
        return Err(c.err(
            "model",
            num(trace),
            "the stiffnesses, masses, inertias and radii give no finite natural frequency (sum of k/m in 1/s^2)",
        ));
    }
    let w_max = modal::highest_angular_frequency(pair);
    let mesh_hz = pair.mesh_frequency_hz();
    let w_hz = hz(w_max / (2.0 * PI));
    // Steps per period of the highest natural frequency for `spp` steps per mesh period.
    let per_natural = |spp: usize| spp as f64 * mesh_hz * 2.0 * PI / w_max;
    let (spp, note) = match &raw.steps_per_mesh_period {
        StepsSetting::Count(n) => {
            let spp = c.count("solver.steps_per_mesh_period", *n, 4, 1 << 20)?;
            let per = per_natural(spp);
            // A NaN frequency is refused too.
            if per.is_nan() || per < MIN_STEPS_PER_NATURAL_PERIOD {
                let need = hz((MIN_STEPS_PER_NATURAL_PERIOD * w_max / (2.0 * PI * mesh_hz)).ceil());
                return Err(c.err(
                    "solver.steps_per_mesh_period",
                    spp,
                    &format!(
                        "too few for RK4 at the highest natural frequency {w_hz} Hz: {per:.2} steps per its period, at least {MIN_STEPS_PER_NATURAL_PERIOD} needed (use {need} or more, or \"auto\")",
                    ),
                ));
            }
            (spp, format!("{spp} steps per mesh period ({per:.1} per period of the highest natural frequency {w_hz} Hz)"))
        }
        StepsSetting::Word(w) if w == "auto" => {
            let mut spp = 32usize;
            while per_natural(spp) < AUTO_STEPS_PER_NATURAL_PERIOD && spp < (1 << 20) {
                spp *= 2;
            }
            let per = per_natural(spp);
            if per.is_nan() || per < MIN_STEPS_PER_NATURAL_PERIOD {
                return Err(c.err(
                    "solver.steps_per_mesh_period",
                    "\"auto\"",
                    &format!(
                        "the highest natural frequency {w_hz} Hz needs more steps than the most allowed: {spp} steps per mesh period give {per:.2} per its period, at least {MIN_STEPS_PER_NATURAL_PERIOD} needed (check the masses and stiffnesses against the speed)",
                    ),
                ));
            }
            (spp, format!("auto: chose {spp} steps per mesh period ({:.1} per period of the highest natural frequency {:.0} Hz, target {AUTO_STEPS_PER_NATURAL_PERIOD})", per_natural(spp), w_max / (2.0 * PI)))
        }
        StepsSetting::Word(w) => {
            return Err(c.err(
                "solver.steps_per_mesh_period",
                format!("{w:?}"),
                "expected a whole number of steps or \"auto\"",
            ))
        }
    };
    if crate::integrate::step_count((transient + recorded) as u64, spp as u64).is_none() {
        return Err(c.err(
            "solver.transient_mesh_periods",
            transient,
            "the total step count overflows",
        ));
    }
    Ok((
        SolverSettings {
            steps_per_mesh_period: spp,
            transient_mesh_periods: transient,
            recorded_mesh_periods: recorded,
            divergence_limit_nm: (limit_mm * 1e6).round() as u64,
        },
        note,
    ))
}
