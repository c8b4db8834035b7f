//! The words every layer shares: the form of a study, the acceleration
//! channels, the entries of the state, their names and units, and standard
//! gravity.
//!
//! Every front (files, plots, reports, Python) takes its names from here, so
//! that a channel or a state entry is spelt once.

use serde::Serialize;

/// Standard gravity, m/s^2, for amplitudes in g.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The five acceleration channels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Pinion transverse acceleration `y_p''`.
    PinionY,
    /// Gear transverse acceleration `y_g''`.
    GearY,
    /// Pinion axial acceleration `z_p''`.
    PinionZ,
    /// Gear axial acceleration `z_g''`.
    GearZ,
    /// Dynamic transmission-error acceleration `(x - e)''` along the line of action.
    Torsional,
}

impl Channel {
    /// All channels, in output order.
    pub const ALL: [Channel; 5] = [
        Channel::PinionY,
        Channel::GearY,
        Channel::PinionZ,
        Channel::GearZ,
        Channel::Torsional,
    ];

    /// Column name: `pinion_y`, `gear_y`, `pinion_z`, `gear_z`, `torsional`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::PinionY => "pinion_y",
            Channel::GearY => "gear_y",
            Channel::PinionZ => "pinion_z",
            Channel::GearZ => "gear_z",
            Channel::Torsional => "torsional",
        }
    }

    /// What the channel measures, for figure titles and reports.
    pub fn label(self) -> &'static str {
        match self {
            Channel::PinionY => "pinion transverse (y)",
            Channel::GearY => "gear transverse (y)",
            Channel::PinionZ => "pinion axial (z)",
            Channel::GearZ => "gear axial (z)",
            Channel::Torsional => "torsional, along the line of action",
        }
    }

    /// The body and direction (or the torsional coordinate) the channel
    /// belongs to: `pinion transverse`, ..., `torsional`.
    pub fn kind(self) -> &'static str {
        match self {
            Channel::PinionY => "pinion transverse",
            Channel::GearY => "gear transverse",
            Channel::PinionZ => "pinion axial",
            Channel::GearZ => "gear axial",
            Channel::Torsional => "torsional",
        }
    }

    /// The acceleration the channel records: `y_p''`, ..., `(x - e)''`.
    pub fn symbol(self) -> &'static str {
        match self {
            Channel::PinionY => "y_p''",
            Channel::GearY => "y_g''",
            Channel::PinionZ => "z_p''",
            Channel::GearZ => "z_g''",
            Channel::Torsional => "(x - e)''",
        }
    }

    /// Parses a column name.
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// Position in [`Channel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Channel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The form a study is given in. It decides what the outputs are called,
/// in which units, and which channels they have: every table, plot and
/// binding takes its column names through it (the `layout` module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// A gear pair in SI units: five channels, time in s, accelerations in
    /// m/s^2 (in g in the summary and the spectra).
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

    /// The channels the form has, in output order: all five, or the
    /// torsional one alone.
    pub fn channels(self) -> &'static [Channel] {
        match self {
            Form::Physical => &Channel::ALL,
            Form::Dimensionless => &[Channel::Torsional],
        }
    }

    /// The stem of a channel's columns: the channel's name (`torsional`),
    /// or `delta_pp` (`delta''`) for the torsional channel of the
    /// dimensionless form.
    pub fn channel_stem(self, channel: Channel) -> &'static str {
        match (self, channel) {
            (Form::Dimensionless, Channel::Torsional) => "delta_pp",
            _ => channel.name(),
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

/// Index of `x = r_bp theta_p - r_bg theta_g` in the state.
pub const X: usize = 4;

/// The five coordinates of the model, in state order.
pub const COORDINATES: [&str; 5] = ["y_p", "y_g", "z_p", "z_g", "x"];

/// Names of the state entries `[y_p, y_g, z_p, z_g, x, and their
/// velocities]`, for messages.
pub const STATE_NAMES: [&str; 10] = [
    "y_p", "y_g", "z_p", "z_g", "x", "y_p'", "y_g'", "z_p'", "z_g'", "x'",
];

/// The state entries as file columns, with their units (m, m/s).
pub const STATE_COLUMNS: [&str; 10] = [
    "y_p_m", "y_g_m", "z_p_m", "z_g_m", "x_m", "y_p_m_s", "y_g_m_s", "z_p_m_s", "z_g_m_s", "x_m_s",
];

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
