//! The words every layer shares: the form of a study (the units its
//! outputs are in), and standard gravity. The names of a system's
//! coordinates, channels and supports come from its map of coordinates
//! (`system::CoordinateMap`), which every front
//! (files, plots, reports, Python) reads, so that each is spelt once.

use serde::Serialize;

/// Standard gravity, m/s^2, for amplitudes in g.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The form a study is given in. It decides what the outputs are called,
/// in which units, and which channels they have: every table, plot and
/// binding takes its column names through it (the `layout` module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// SI units: time in s, accelerations in m/s^2 (in g in the summary
    /// and the spectra), every channel of the system.
    #[default]
    Physical,
    /// The dimensionless single-degree-of-freedom form (`[dimensionless]`
    /// configs): the torsional coordinate alone, time `tau = omega_n t`,
    /// displacements in units of the half backlash `b'`, accelerations
    /// `delta'' = d^2 delta / d tau^2`, every column dimensionless.
    Dimensionless,
}

impl Form {
    /// `physical` or `dimensionless`.
    pub fn name(self) -> &'static str {
        match self {
            Form::Physical => "physical",
            Form::Dimensionless => "dimensionless",
        }
    }

    /// What an acceleration is divided by in the summary measures and the
    /// spectra: standard gravity (amplitudes in g), or 1 in the
    /// dimensionless form (`delta''` as it is).
    pub fn acceleration_divisor(self) -> f64 {
        match self {
            Form::Physical => STANDARD_GRAVITY,
            Form::Dimensionless => 1.0,
        }
    }

    /// The unit suffix of the summary's and the spectra's acceleration
    /// columns: `_g`, or none in the dimensionless form.
    pub fn acceleration_suffix(self) -> &'static str {
        match self {
            Form::Physical => "_g",
            Form::Dimensionless => "",
        }
    }

    /// The unit of those columns: `g`, or `dimensionless`.
    pub fn acceleration_unit(self) -> &'static str {
        match self {
            Form::Physical => "g",
            Form::Dimensionless => DIMENSIONLESS,
        }
    }
}

/// The unit of the quantities of the dimensionless form that are scaled by
/// `b'`, `omega_n` and `m_e` (shares, orders and counts are `1` in either
/// form).
pub const DIMENSIONLESS: &str = "dimensionless";

/// A number for a message: six significant digits, in exponent form when
/// it is very large or very small (`1e308` prints as `1.00000e308`, not as
/// 309 digits).
#[derive(Debug, Clone, Copy)]
pub struct Sig(pub f64);

impl std::fmt::Display for Sig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let a = x.abs();
        if !x.is_finite() || a == 0.0 || (1e-4..1e7).contains(&a) {
            // Six significant digits in fixed form.
            let decimals = if a == 0.0 || !x.is_finite() {
                6
            } else {
                (5 - a.log10().floor() as i32).clamp(0, 10) as usize
            };
            write!(f, "{x:.decimals$}")
        } else {
            write!(f, "{x:.5e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Sig;

    #[test]
    fn numbers_in_messages_keep_six_significant_digits() {
        assert_eq!(Sig(1e308).to_string(), "1.00000e308");
        assert_eq!(Sig(0.064).to_string(), "0.0640000");
        assert_eq!(Sig(3.25).to_string(), "3.25000");
        assert_eq!(Sig(123456.7).to_string(), "123457");
        assert_eq!(Sig(-2.5e-9).to_string(), "-2.50000e-9");
        assert_eq!(Sig(0.0).to_string(), "0.000000");
    }
}
