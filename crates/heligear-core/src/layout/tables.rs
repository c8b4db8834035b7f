//! The per-run tables of a finished simulation as columns: what
//! `timeseries`, `spectrum` and `poincare` hold, whatever the format that
//! writes them (CSV files per run, or one Parquet dataset per table).
//!
//! Each column carries its name (the unit in the name, as in the CSV
//! headers) and its unit as text, for formats that store units as metadata.

use super::{poincare_header, spectrum_header, timeseries_header};
use crate::study::OutputSettings;
use crate::{Channel, Simulation, STANDARD_GRAVITY};

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Real numbers.
    Real(Vec<f64>),
    /// A count, such as the period index of a Poincaré section.
    Index(Vec<u64>),
}

impl Values {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Values::Real(v) => v.len(),
            Values::Index(v) => v.len(),
        }
    }

    /// Whether the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One named column with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The name, as in the CSV header (`time_s`, `torsional_g`).
    pub name: String,
    /// The unit: `s`, `m/s^2`, `N`, `m`, `m/s`, `rad/s^2`, `Hz`, `g`, or `1`
    /// for orders and counts.
    pub unit: &'static str,
    /// The values.
    pub values: Values,
}

/// A table of equally long columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The columns, in header order.
    pub columns: Vec<Column>,
}

impl Table {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }
}

/// The unit of a column from the suffix of its name.
pub fn unit_of(name: &str) -> &'static str {
    const SUFFIXES: [(&str, &str); 10] = [
        ("_rad_s2", "rad/s^2"),
        ("_um", "um"),
        ("_m_s2", "m/s^2"),
        ("_m_s", "m/s"),
        ("_hz", "Hz"),
        ("_s", "s"),
        ("_n", "N"),
        ("_m", "m"),
        ("_g", "g"),
        ("_order", "1"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| name.ends_with(s))
        .map_or("1", |(_, u)| u)
}

fn table(header: Vec<String>, values: Vec<Values>) -> Table {
    Table {
        columns: header
            .into_iter()
            .zip(values)
            .map(|(name, values)| Column {
                unit: unit_of(&name),
                name,
                values,
            })
            .collect(),
    }
}

/// The last `output.timeseries_mesh_periods` recorded mesh periods (the
/// whole record when shorter): time, the five accelerations, mesh force,
/// deflection, transmission error, the two angular accelerations.
pub fn timeseries(sim: &Simulation, output: &OutputSettings) -> Table {
    let n = sim.time.len();
    let keep = (output
        .timeseries_mesh_periods
        .min(sim.recorded_mesh_periods)
        * sim.steps_per_mesh_period)
        .min(n);
    let window = |v: &[f64]| Values::Real(v[v.len() - keep.min(v.len())..].to_vec());
    let mut values = vec![window(&sim.time)];
    values.extend(Channel::ALL.iter().map(|&c| window(sim.channel(c))));
    for v in [
        &sim.mesh_force,
        &sim.contact_force,
        &sim.mesh_deflection,
        &sim.transmission_error,
        &sim.pinion_angular_acceleration,
        &sim.gear_angular_acceleration,
    ] {
        values.push(window(v));
    }
    let range = n - keep.min(n)..n;
    values.push(Values::Real(
        sim.dynamic_transmission_error(range.clone())
            .into_iter()
            .map(|x| x * 1e6)
            .collect(),
    ));
    for i in 0..4 {
        values.push(Values::Real(sim.bearing_force(i, range.clone())));
    }
    table(timeseries_header(), values)
}

/// The spectrum's bins from 0 Hz up to mesh order
/// `output.spectrum_max_order` (or Nyquist): frequency, mesh order, the
/// shaft orders of the bin for `teeth = (z_p, z_g)`, the five channels'
/// single-sided amplitudes in g.
pub fn spectrum(sim: &Simulation, teeth: [usize; 2], output: &OutputSettings) -> Table {
    let max_order = output.spectrum_max_order;
    let spectra: Vec<_> = Channel::ALL
        .iter()
        .map(|&c| sim.spectrum_to_order(c, max_order as f64))
        .collect();
    let bins = (max_order * sim.recorded_mesh_periods + 1).min(spectra[0].amplitude.len());
    let periods = sim.recorded_mesh_periods as f64;
    let mut values = vec![
        Values::Real(spectra[0].frequency_hz[..bins].to_vec()),
        Values::Real((0..bins).map(|k| k as f64 / periods).collect()),
    ];
    // Bin k is mesh order k / N; its shaft orders k z / N are formed from
    // the integer product, so that a whole shaft order is a whole number.
    for z in teeth {
        values.push(Values::Real(
            (0..bins).map(|k| (k * z) as f64 / periods).collect(),
        ));
    }
    for s in &spectra {
        values.push(Values::Real(
            s.amplitude[..bins]
                .iter()
                .map(|a| a / STANDARD_GRAVITY)
                .collect(),
        ));
    }
    table(spectrum_header(), values)
}

/// The Poincaré section: the period index, then the state once per period
/// of the excitation.
pub fn poincare(sim: &Simulation) -> Table {
    let mut values = vec![Values::Index((0..sim.poincare.len() as u64).collect())];
    for i in 0..10 {
        values.push(Values::Real(sim.poincare.iter().map(|p| p[i]).collect()));
    }
    table(poincare_header(), values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_follow_the_names() {
        let units: Vec<&str> = timeseries_header().iter().map(|n| unit_of(n)).collect();
        assert_eq!(
            units,
            [
                "s", "m/s^2", "m/s^2", "m/s^2", "m/s^2", "m/s^2", "N", "N", "m", "m", "rad/s^2",
                "rad/s^2", "um", "N", "N", "N", "N"
            ]
        );
        let units: Vec<&str> = spectrum_header().iter().map(|n| unit_of(n)).collect();
        assert_eq!(units, ["Hz", "1", "1", "1", "g", "g", "g", "g", "g"]);
        let units: Vec<&str> = poincare_header().iter().map(|n| unit_of(n)).collect();
        assert_eq!(
            units,
            ["1", "m", "m", "m", "m", "m", "m/s", "m/s", "m/s", "m/s", "m/s"]
        );
    }
}
