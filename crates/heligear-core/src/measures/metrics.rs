//! The metrics of a finished case: the typed numbers of its summary row.
//!
//! [`Metrics`] is what every front reports for a case. Its columns
//! ([`Metrics::columns`]) and values ([`Metrics::values`]) are listed side
//! by side here, in the one order every output format uses; a new metric is
//! one field, one column and one value.

use super::Amplitudes;
use crate::vocab::{Channel, STANDARD_GRAVITY};
use serde::Serialize;

/// The summary measures of one acceleration channel, in g.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelMetrics {
    /// RMS of the fluctuating part, g.
    pub rms_g: f64,
    /// `max |a - mean|`, g.
    pub peak_g: f64,
    /// Single-sided spectral amplitude at mesh orders 1, 2, 3, g.
    pub mesh_g: [f64; 3],
}

/// The metrics of a finished case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Per channel, in [`Channel::ALL`] order.
    pub channels: [ChannelMetrics; 5],
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
}

/// One metric column: its name and unit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MetricColumn {
    /// Column name, e.g. `torsional_rms_g`.
    pub name: String,
    /// Unit: `g`, or `1` for a share.
    pub unit: &'static str,
}

/// A measure of a channel, one column per channel each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// RMS of the fluctuating part.
    Rms,
    /// `max |a - mean|`.
    Peak,
    /// Spectral amplitude at mesh order 1.
    Mesh1,
    /// Spectral amplitude at mesh order 2.
    Mesh2,
    /// Spectral amplitude at mesh order 3.
    Mesh3,
}

impl Measure {
    /// Every measure, in the order of the columns.
    pub const ALL: [Measure; 5] = [
        Measure::Rms,
        Measure::Peak,
        Measure::Mesh1,
        Measure::Mesh2,
        Measure::Mesh3,
    ];

    /// `rms`, `peak`, `mesh1`, `mesh2`, `mesh3`.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Rms => "rms",
            Measure::Peak => "peak",
            Measure::Mesh1 => "mesh1",
            Measure::Mesh2 => "mesh2",
            Measure::Mesh3 => "mesh3",
        }
    }

    /// What the measure is, for help texts.
    pub fn description(self) -> &'static str {
        match self {
            Measure::Rms => "RMS of the fluctuating part",
            Measure::Peak => "largest deviation from the mean",
            Measure::Mesh1 => "amplitude at the mesh frequency",
            Measure::Mesh2 => "amplitude at twice the mesh frequency",
            Measure::Mesh3 => "amplitude at three times the mesh frequency",
        }
    }

    /// The summary column of this measure of `channel`: `torsional_mesh1_g`.
    pub fn column(self, channel: Channel) -> String {
        format!("{}_{}_g", channel.name(), self.name())
    }
}

impl ChannelMetrics {
    /// The value of a measure, g.
    pub fn value(&self, m: Measure) -> f64 {
        match m {
            Measure::Rms => self.rms_g,
            Measure::Peak => self.peak_g,
            Measure::Mesh1 => self.mesh_g[0],
            Measure::Mesh2 => self.mesh_g[1],
            Measure::Mesh3 => self.mesh_g[2],
        }
    }
}

impl Metrics {
    /// Metrics from the amplitudes of the five channels (m/s^2) and the
    /// contact shares.
    pub fn new(
        amplitudes: &[Amplitudes; 5],
        separation_fraction: f64,
        backside_fraction: f64,
    ) -> Self {
        Metrics {
            channels: amplitudes.map(|a| ChannelMetrics {
                rms_g: a.rms / STANDARD_GRAVITY,
                peak_g: a.peak / STANDARD_GRAVITY,
                mesh_g: a.mesh_orders.map(|m| m / STANDARD_GRAVITY),
            }),
            separation_fraction,
            backside_fraction,
        }
    }

    /// The measures of one channel.
    pub fn channel(&self, channel: Channel) -> &ChannelMetrics {
        &self.channels[channel.index()]
    }

    /// The columns, in order: for each channel `C`: `C_rms_g, C_peak_g,
    /// C_mesh1_g, C_mesh2_g, C_mesh3_g`; then `separation_fraction,
    /// backside_fraction`.
    pub fn columns() -> Vec<MetricColumn> {
        let mut out = Vec::with_capacity(27);
        for c in Channel::ALL {
            for m in Measure::ALL {
                out.push(MetricColumn {
                    name: m.column(c),
                    unit: "g",
                });
            }
        }
        for name in ["separation_fraction", "backside_fraction"] {
            out.push(MetricColumn {
                name: name.into(),
                unit: "1",
            });
        }
        out
    }

    /// The column names of [`columns`](Self::columns).
    pub fn names() -> Vec<String> {
        Self::columns().into_iter().map(|c| c.name).collect()
    }

    /// The values, in the order of [`columns`](Self::columns).
    pub fn values(&self) -> Vec<f64> {
        let mut v = Vec::with_capacity(27);
        for c in &self.channels {
            v.extend(Measure::ALL.map(|m| c.value(m)));
        }
        v.push(self.separation_fraction);
        v.push(self.backside_fraction);
        v
    }

    /// Metrics from values in the order of [`columns`](Self::columns), for
    /// reading a summary back; `None` unless there is one value per column.
    pub fn from_values(v: &[f64]) -> Option<Metrics> {
        if v.len() != 27 {
            return None;
        }
        Some(Metrics {
            channels: std::array::from_fn(|c| {
                let m = &v[5 * c..5 * c + 5];
                ChannelMetrics {
                    rms_g: m[0],
                    peak_g: m[1],
                    mesh_g: [m[2], m[3], m[4]],
                }
            }),
            separation_fraction: v[25],
            backside_fraction: v[26],
        })
    }

    /// The value of a column by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = Self::columns().iter().position(|c| c.name == name)?;
        Some(self.values()[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_read_back_into_the_same_metrics() {
        let m = Metrics::from_values(&(0..27).map(f64::from).collect::<Vec<_>>()).unwrap();
        assert_eq!(m.values(), (0..27).map(f64::from).collect::<Vec<_>>());
        assert_eq!(Metrics::columns().len(), 27);
        assert_eq!(m.get("torsional_mesh1_g"), Some(22.0));
        assert_eq!(m.channel(Channel::GearY).peak_g, 6.0);
        assert!(Metrics::from_values(&[0.0; 26]).is_none());
    }
}
