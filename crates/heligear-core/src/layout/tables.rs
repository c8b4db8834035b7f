//! The per-run tables of a finished simulation as columns: what
//! `timeseries`, `spectrum` and `poincare` hold, whatever the format that
//! writes them (CSV files per run, or one Parquet dataset per table).
//!
//! Each column carries its name (as in the CSV headers: the unit in the
//! name in the physical form, none in the dimensionless one) and its unit
//! as text, for formats that store units as metadata. The columns are the
//! layout's for the record's map of coordinates.

use super::{
    poincare_columns, spectrum_columns, state_columns, timeseries_columns, ColumnSpec, Series,
    SpectrumColumn,
};
use crate::study::OutputSettings;
use crate::{Form, Simulation};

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
    /// The name, as in the CSV header (`time_s`, `torsional_g`, `tau`).
    pub name: String,
    /// The unit: `s`, `m/s^2`, `N`, `m`, `m/s`, `um`, `rad/s^2`, `Hz`, `g`,
    /// `dimensionless`, or `1` for orders and counts
    /// ([`ColumnSpec::unit`]).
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

fn table(columns: Vec<ColumnSpec>, values: Vec<Values>) -> Table {
    debug_assert_eq!(columns.len(), values.len());
    Table {
        columns: columns
            .into_iter()
            .zip(values)
            .map(|(c, values)| Column {
                name: c.name,
                unit: c.unit,
                values,
            })
            .collect(),
    }
}

/// The last `output.timeseries_mesh_periods` recorded mesh periods (the
/// whole record when shorter): the series of [`Series::all`] for the
/// record's map (time, the accelerations, each mesh's force, contact force,
/// deflection and transmission error, each body's angular acceleration,
/// each mesh's dynamic transmission error in um, the support forces, the
/// state; in the dimensionless form `tau`, `delta''`, the forces, `delta`
/// and `delta` less its mean).
pub fn timeseries(sim: &Simulation, output: &OutputSettings) -> Table {
    let map = &*sim.map;
    let form = map.form;
    let n = sim.time.len();
    let keep = (output
        .timeseries_mesh_periods
        .min(sim.recorded_mesh_periods)
        * sim.steps_per_mesh_period)
        .min(n);
    let window = |v: &[f64]| Values::Real(v[v.len() - keep.min(v.len())..].to_vec());
    let range = n - keep.min(n)..n;
    let series = Series::all(map);
    let values = series
        .iter()
        .map(|s| match *s {
            Series::Time => window(&sim.time),
            Series::Acceleration(c) => window(sim.channel(c)),
            Series::MeshForce(m) => window(&sim.meshes[m].force),
            Series::ContactForce(m) => window(&sim.meshes[m].contact_force),
            Series::MeshDeflection(m) => window(&sim.meshes[m].deflection),
            Series::TransmissionError(m) => window(&sim.meshes[m].transmission_error),
            Series::AngularAcceleration(b) => window(&sim.angular_acceleration[b]),
            Series::DynamicTransmissionError(m) => {
                let dte = sim.meshes[m].dynamic_transmission_error(range.clone());
                Values::Real(match form {
                    // In um.
                    Form::Physical => dte.into_iter().map(|x| x * 1e6).collect(),
                    // In b'.
                    Form::Dimensionless => dte,
                })
            }
            Series::BearingForce(i) => Values::Real(sim.bearing_force(i, range.clone())),
            Series::State(i) => window(&sim.state[i]),
        })
        .collect();
    table(timeseries_columns(map), values)
}

/// The spectrum's bins from 0 Hz up to mesh order
/// `output.spectrum_max_order` (or Nyquist): frequency, mesh order, the
/// shaft orders of the bin for `teeth = (z_p, z_g)`, each channel's
/// single-sided amplitude in g. In the dimensionless form: the bin's
/// `omega / omega_n` (`2 pi` times its cycles per unit of `tau`), mesh
/// order, and the amplitude of `delta''`.
pub fn spectrum(sim: &Simulation, teeth: [usize; 2], output: &OutputSettings) -> Table {
    let map = &*sim.map;
    let form = map.form;
    let max_order = output.spectrum_max_order;
    let spectra: Vec<_> = (0..map.channels.len())
        .map(|c| sim.spectrum_to_order(c, max_order as f64))
        .collect();
    let bins = (max_order * sim.recorded_mesh_periods + 1).min(spectra[0].amplitude.len());
    let periods = sim.recorded_mesh_periods as f64;
    let g = form.acceleration_divisor();
    let mut amplitudes = spectra
        .iter()
        .map(|s| Values::Real(s.amplitude[..bins].iter().map(|a| a / g).collect()));
    let values = SpectrumColumn::all(map)
        .into_iter()
        .map(|c| match c {
            SpectrumColumn::Frequency => Values::Real(match form {
                Form::Physical => spectra[0].frequency_hz[..bins].to_vec(),
                // omega_n = 1 rad/s: cycles per second are cycles per unit of tau.
                Form::Dimensionless => spectra[0].frequency_hz[..bins]
                    .iter()
                    .map(|f| 2.0 * std::f64::consts::PI * f)
                    .collect(),
            }),
            SpectrumColumn::MeshOrder => {
                Values::Real((0..bins).map(|k| k as f64 / periods).collect())
            }
            // Bin k is mesh order k / N; its shaft orders k z / N are formed
            // from the integer product, so that a whole shaft order is a
            // whole number.
            SpectrumColumn::PinionOrder | SpectrumColumn::GearOrder => {
                let z = teeth[usize::from(c == SpectrumColumn::GearOrder)];
                Values::Real((0..bins).map(|k| (k * z) as f64 / periods).collect())
            }
            SpectrumColumn::Amplitude(_) => amplitudes.next().expect("one per channel"),
        })
        .collect();
    table(spectrum_columns(map), values)
}

/// The Poincaré section: the period index, then the state once per period
/// of the excitation (the entries of [`state_columns`] for the record's
/// map).
pub fn poincare(sim: &Simulation) -> Table {
    let mut values = vec![Values::Index((0..sim.poincare.len() as u64).collect())];
    for (i, _) in state_columns(&sim.map) {
        values.push(Values::Real(sim.poincare.iter().map(|p| p[i]).collect()));
    }
    table(poincare_columns(&sim.map), values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn units(columns: Vec<ColumnSpec>) -> Vec<&'static str> {
        columns.iter().map(|c| c.unit).collect()
    }

    fn pair(form: Form) -> crate::system::CoordinateMap {
        crate::system::CoordinateMap::of_pair(form)
    }

    #[test]
    fn physical_units_follow_the_names() {
        let p = pair(Form::Physical);
        assert_eq!(
            units(timeseries_columns(&p)),
            [
                "s", "m/s^2", "m/s^2", "m/s^2", "m/s^2", "m/s^2", "N", "N", "m", "m", "rad/s^2",
                "rad/s^2", "um", "N", "N", "N", "N", "m", "m", "m", "m", "m", "m/s", "m/s", "m/s",
                "m/s", "m/s"
            ]
        );
        assert_eq!(
            units(spectrum_columns(&p)),
            ["Hz", "1", "1", "1", "g", "g", "g", "g", "g"]
        );
        assert_eq!(
            units(poincare_columns(&p)),
            ["1", "m", "m", "m", "m", "m", "m/s", "m/s", "m/s", "m/s", "m/s"]
        );
    }

    #[test]
    fn the_dimensionless_form_names_its_own_columns_without_units() {
        let d = &pair(Form::Dimensionless);
        let names = |c: Vec<ColumnSpec>| c.into_iter().map(|c| c.name).collect::<Vec<_>>();
        assert_eq!(
            names(timeseries_columns(d)),
            [
                "tau",
                "delta_pp",
                "mesh_force",
                "contact_force",
                "delta",
                "delta_dynamic",
                "x",
                "dx_dtau"
            ]
        );
        assert_eq!(
            names(spectrum_columns(d)),
            ["frequency_ratio", "mesh_order", "delta_pp"]
        );
        assert_eq!(names(poincare_columns(d)), ["mesh_period", "x", "dx_dtau"]);
        assert!(units(timeseries_columns(d))
            .iter()
            .all(|&u| u == "dimensionless"));
        assert_eq!(
            units(spectrum_columns(d)),
            ["dimensionless", "1", "dimensionless"]
        );
    }
}
