//! Checks of single values, each naming its key and the offending value,
//! and the upper bounds of the physical inputs.

use crate::error::ConfigError;
use toml::Value;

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
/// Smallest normal module, mm: the finest instrument and watch gears.
pub const MIN_MODULE_MM: f64 = 0.05;
/// Smallest face width, mm.
pub const MIN_LENGTH_MM: f64 = 0.5;
/// Smallest base radius, mm (a 5-tooth pinion of the smallest module).
pub const MIN_BASE_RADIUS_MM: f64 = 0.1;
/// Largest blank density, kg/m^3.
pub const MAX_DENSITY_KG_M3: f64 = 1e5;
/// Largest Young's modulus, GPa.
pub const MAX_YOUNGS_MODULUS_GPA: f64 = 1e4;

pub(crate) struct Checker<'a> {
    pub(crate) source: &'a str,
}

impl Checker<'_> {
    pub(crate) fn err(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        message: &str,
    ) -> ConfigError {
        ConfigError::Invalid {
            source_name: self.source.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            message: message.to_string(),
        }
    }

    pub(crate) fn finite(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a finite number"))
        }
    }

    pub(crate) fn positive(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if self.finite(key, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a positive value"))
        }
    }

    /// A positive value no larger than `max` (one of the `MAX_*` bounds).
    pub(crate) fn positive_up_to(
        &self,
        key: &str,
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ConfigError> {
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

    /// A length in mm from `min` (the smallest such length of a gear that
    /// is made) up to `max`. Below `min`, where the same number read as
    /// metres is a plausible length, the message asks whether metres were
    /// given.
    pub(crate) fn length_mm(
        &self,
        key: &str,
        v: f64,
        min: f64,
        max: f64,
        what: &str,
    ) -> Result<f64, ConfigError> {
        let v = self.positive_up_to(key, v, max, "mm")?;
        if v >= min {
            return Ok(v);
        }
        let mut message = format!(
            "below the smallest {what} of a gear that is made ({} mm)",
            plain(min)
        );
        if (min..=max).contains(&(v * 1e3)) {
            message.push_str(&format!(
                "; did you give metres? {} m is {} mm",
                plain(v),
                plain(v * 1e3)
            ));
        }
        Err(self.err(key, num(v), &message))
    }

    pub(crate) fn non_negative(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if self.finite(key, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a value >= 0"))
        }
    }

    /// A value from 0 to `max` (one of the `MAX_*` bounds).
    pub(crate) fn non_negative_up_to(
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
    pub(crate) fn within(
        &self,
        key: &str,
        v: f64,
        max: f64,
        unit: &str,
    ) -> Result<f64, ConfigError> {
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

    pub(crate) fn ratio(&self, key: &str, v: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && (0.0..1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(key, num(v), "expected a damping ratio in [0, 1)"))
        }
    }

    pub(crate) fn range(
        &self,
        key: &str,
        v: f64,
        lo: f64,
        hi: f64,
        unit: &str,
    ) -> Result<f64, ConfigError> {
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

    pub(crate) fn count(&self, key: &str, v: i64, lo: i64, hi: i64) -> Result<usize, ConfigError> {
        if (lo..=hi).contains(&v) {
            Ok(v as usize)
        } else {
            Err(self.err(key, v, &format!("expected an integer from {lo} to {hi}")))
        }
    }
}

pub(crate) fn short(v: &Value) -> String {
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
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e16).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}

/// A frequency (or a step count) in whole units for a message, in exponent
/// form when it is beyond any sensible value.
pub(crate) fn hz(v: f64) -> String {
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

/// A number for advice in a message: up to six decimals, without trailing
/// zeros (`0.04`, `40`, `35`), or in exponent form when very small or large.
pub(crate) fn plain(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        return format!("{v:e}");
    }
    let t = format!("{v:.6}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}
