//! The metrics of a finished case: the typed numbers of its summary row.
//!
//! [`Metrics`] is what every front reports for a case. Its columns
//! ([`Metrics::columns`]) and values ([`Metrics::values`]) are listed side
//! by side here, in the one order every output format uses, named by the
//! system's map of coordinates: per channel, per mesh, per support. A new
//! metric is one field, one column and one value.
//!
//! The metrics are in the units of the map's [`Form`]: accelerations in g
//! for a physical system, `delta''` itself for the dimensionless form,
//! whose columns are the torsional channel's alone (`delta_pp_rms`, ...;
//! its transverse and axial coordinates are held still).

use super::dynamics::{BearingMetrics, Dynamics};
use super::Amplitudes;
use crate::system::CoordinateMap;
use crate::vocab::Form;
use serde::Serialize;
use std::sync::Arc;

/// The summary measures of one acceleration channel, in g (in the
/// dimensionless form: `delta''`, not divided by g).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChannelMetrics {
    /// RMS of the fluctuating part, g.
    pub rms_g: f64,
    /// `max |a - mean|`, g.
    pub peak_g: f64,
    /// Single-sided spectral amplitude at mesh orders 1, 2, 3, g.
    pub mesh_g: [f64; 3],
    /// With per-tooth errors, the amplitudes at the shaft orders and
    /// sidebands, g, in [`ShaftMeasure::ALL`] order.
    pub shaft_g: Option<[f64; 8]>,
}

/// The metrics of one mesh of a finished case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshMetrics {
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// Dynamic factors and dynamic transmission error.
    pub dynamics: Dynamics,
    /// With per-tooth errors, the smallest share of a tooth pair's time in
    /// the zone of action that it carries load.
    pub min_pair_contact_fraction: Option<f64>,
}

/// The metrics of a finished case, named by its system's map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// The map whose channels, meshes and supports these are.
    #[serde(skip)]
    pub map: Arc<CoordinateMap>,
    /// Per channel of the map.
    pub channels: Vec<ChannelMetrics>,
    /// Per mesh.
    pub meshes: Vec<MeshMetrics>,
    /// Per support of the map: the dynamic bearing forces (none in the
    /// dimensionless form, whose supports are rigid).
    pub bearings: Vec<BearingMetrics>,
}

/// A shaft-order measure of a channel (with per-tooth errors), one column
/// per channel each: the single-sided spectral amplitude at a frequency
/// that repeats once per revolution of the pinion or the gear.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShaftMeasure {
    /// Pinion shaft order 1: the pinion's rotation frequency `f_p = f_m / z_p`.
    Pinion1,
    /// Pinion shaft order 2, `2 f_p`.
    Pinion2,
    /// Gear shaft order 1, `f_g = f_m / z_g`.
    Gear1,
    /// Gear shaft order 2, `2 f_g`.
    Gear2,
    /// Lower sideband of the mesh frequency at one pinion order, `f_m - f_p`.
    Mesh1MinusPinion1,
    /// Upper sideband, `f_m + f_p`.
    Mesh1PlusPinion1,
    /// Lower sideband at one gear order, `f_m - f_g`.
    Mesh1MinusGear1,
    /// Upper sideband, `f_m + f_g`.
    Mesh1PlusGear1,
}

impl ShaftMeasure {
    /// Every shaft measure, in the order of the columns.
    pub const ALL: [ShaftMeasure; 8] = [
        ShaftMeasure::Pinion1,
        ShaftMeasure::Pinion2,
        ShaftMeasure::Gear1,
        ShaftMeasure::Gear2,
        ShaftMeasure::Mesh1MinusPinion1,
        ShaftMeasure::Mesh1PlusPinion1,
        ShaftMeasure::Mesh1MinusGear1,
        ShaftMeasure::Mesh1PlusGear1,
    ];

    /// `pinion1`, `pinion2`, `gear1`, `gear2`, `mesh1_minus_pinion1`,
    /// `mesh1_plus_pinion1`, `mesh1_minus_gear1`, `mesh1_plus_gear1`.
    pub fn name(self) -> &'static str {
        match self {
            ShaftMeasure::Pinion1 => "pinion1",
            ShaftMeasure::Pinion2 => "pinion2",
            ShaftMeasure::Gear1 => "gear1",
            ShaftMeasure::Gear2 => "gear2",
            ShaftMeasure::Mesh1MinusPinion1 => "mesh1_minus_pinion1",
            ShaftMeasure::Mesh1PlusPinion1 => "mesh1_plus_pinion1",
            ShaftMeasure::Mesh1MinusGear1 => "mesh1_minus_gear1",
            ShaftMeasure::Mesh1PlusGear1 => "mesh1_plus_gear1",
        }
    }

    /// The frequency of the measure in mesh orders, for tooth counts
    /// `z_p`, `z_g`.
    pub fn mesh_order(self, zp: usize, zg: usize) -> f64 {
        let (p, g) = (1.0 / zp as f64, 1.0 / zg as f64);
        match self {
            ShaftMeasure::Pinion1 => p,
            ShaftMeasure::Pinion2 => 2.0 * p,
            ShaftMeasure::Gear1 => g,
            ShaftMeasure::Gear2 => 2.0 * g,
            ShaftMeasure::Mesh1MinusPinion1 => 1.0 - p,
            ShaftMeasure::Mesh1PlusPinion1 => 1.0 + p,
            ShaftMeasure::Mesh1MinusGear1 => 1.0 - g,
            ShaftMeasure::Mesh1PlusGear1 => 1.0 + g,
        }
    }

    /// The summary column of this measure of channel `c` of `map`:
    /// `torsional_pinion1_g`, or `delta_pp_pinion1` in the dimensionless
    /// form.
    pub fn column(self, map: &CoordinateMap, c: usize) -> String {
        format!(
            "{}_{}{}",
            map.channels[c].stem,
            self.name(),
            map.form.acceleration_suffix()
        )
    }
}

/// One metric column: its name and unit.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct MetricColumn {
    /// Column name, e.g. `torsional_rms_g`, `delta_pp_rms`.
    pub name: String,
    /// Unit: `g` (`dimensionless` in the dimensionless form), or `1` for a
    /// share.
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

    /// The summary column of this measure of channel `c` of `map`:
    /// `torsional_mesh1_g`, or `delta_pp_mesh1` in the dimensionless form.
    pub fn column(self, map: &CoordinateMap, c: usize) -> String {
        format!(
            "{}_{}{}",
            map.channels[c].stem,
            self.name(),
            map.form.acceleration_suffix()
        )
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

    /// The value of a shaft measure, g (`NaN` without per-tooth errors).
    pub fn shaft_value(&self, m: ShaftMeasure) -> f64 {
        let i = ShaftMeasure::ALL.iter().position(|&x| x == m).unwrap_or(0);
        self.shaft_g.map_or(f64::NAN, |s| s[i])
    }
}

/// The separation and back-side shares of a mesh whose columns start with
/// `prefix`.
fn share_columns(prefix: &str) -> [MetricColumn; 2] {
    ["separation_fraction", "backside_fraction"].map(|n| MetricColumn {
        name: format!("{prefix}{n}"),
        unit: "1",
    })
}

impl Metrics {
    /// Metrics of `map` from the amplitudes of its channels (m/s^2), each
    /// mesh's metrics and each support's.
    pub fn new(
        map: Arc<CoordinateMap>,
        amplitudes: &[Amplitudes],
        meshes: Vec<MeshMetrics>,
        bearings: Vec<BearingMetrics>,
    ) -> Self {
        let g = map.form.acceleration_divisor();
        Metrics {
            channels: amplitudes
                .iter()
                .map(|a| ChannelMetrics {
                    rms_g: a.rms / g,
                    peak_g: a.peak / g,
                    mesh_g: a.mesh_orders.map(|m| m / g),
                    shaft_g: a.shaft_orders.map(|s| s.map(|m| m / g)),
                })
                .collect(),
            map,
            meshes,
            bearings,
        }
    }

    /// The form of the metrics' units.
    pub fn form(&self) -> Form {
        self.map.form
    }

    /// These metrics with the ISO 6336-1 method B `K_v` of their case's
    /// first mesh (`None` where it cannot be computed).
    pub fn with_iso_dynamic_factor(mut self, kv: Option<f64>) -> Self {
        self.meshes[0].dynamics.kv_iso6336 = kv;
        self
    }

    /// Whether these metrics hold the shaft block (per-tooth errors).
    pub fn has_shaft_orders(&self) -> bool {
        self.meshes
            .first()
            .is_some_and(|m| m.min_pair_contact_fraction.is_some())
    }

    /// The measures of channel `c` of the map.
    pub fn channel(&self, c: usize) -> &ChannelMetrics {
        &self.channels[c]
    }

    /// The measures of the channel named `name`.
    pub fn channel_named(&self, name: &str) -> Option<&ChannelMetrics> {
        self.map.channel(name).map(|c| &self.channels[c])
    }

    /// The columns of `map`, in order: for each channel `C`: `C_rms_g,
    /// C_peak_g, C_mesh1_g, C_mesh2_g, C_mesh3_g`; then for each mesh its
    /// `separation_fraction, backside_fraction`; then for each mesh its
    /// [`Dynamics`] columns (`kv_peak`, ..., `static_te_um`); then for each
    /// support its bearing columns (`pinion_y_bearing_rms_n`, ...); and with
    /// `shaft` (per-tooth errors) the shaft block: for each channel `C` the
    /// eight [`ShaftMeasure`] columns `C_pinion1_g` .. `C_mesh1_plus_gear1_g`,
    /// then each mesh's `min_pair_contact_fraction`. A mesh's columns carry
    /// its prefix ([`MeshInfo::prefix`](crate::system::MeshInfo::prefix)):
    /// none for a system's only mesh.
    pub fn columns(map: &CoordinateMap, shaft: bool) -> Vec<MetricColumn> {
        Self::columns_of(map, shaft).to_vec()
    }

    /// [`columns`](Self::columns), made once per map and shaft block and
    /// kept: looking a column up by name does not format every name again.
    fn columns_of(map: &CoordinateMap, shaft: bool) -> Arc<Vec<MetricColumn>> {
        type Tables = Vec<(CoordinateMap, bool, Arc<Vec<MetricColumn>>)>;
        static TABLES: std::sync::Mutex<Tables> = std::sync::Mutex::new(Vec::new());
        let mut tables = TABLES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, _, t)) = tables.iter().find(|(m, s, _)| *s == shaft && m == map) {
            return t.clone();
        }
        let t = Arc::new(Self::make_columns(map, shaft));
        tables.push((map.clone(), shaft, t.clone()));
        t
    }

    fn make_columns(map: &CoordinateMap, shaft: bool) -> Vec<MetricColumn> {
        let mut out = Vec::new();
        let unit = map.form.acceleration_unit();
        for c in 0..map.channels.len() {
            for m in Measure::ALL {
                out.push(MetricColumn {
                    name: m.column(map, c),
                    unit,
                });
            }
        }
        for mesh in &map.meshes {
            out.extend(share_columns(&mesh.prefix));
        }
        for mesh in &map.meshes {
            out.extend(Dynamics::columns_in(map.form, &mesh.prefix));
        }
        out.extend(BearingMetrics::columns(map));
        if shaft {
            for c in 0..map.channels.len() {
                for m in ShaftMeasure::ALL {
                    out.push(MetricColumn {
                        name: m.column(map, c),
                        unit,
                    });
                }
            }
            for mesh in &map.meshes {
                out.push(MetricColumn {
                    name: format!("{}min_pair_contact_fraction", mesh.prefix),
                    unit: "1",
                });
            }
        }
        out
    }

    /// The column names of [`columns`](Self::columns).
    pub fn names(map: &CoordinateMap, shaft: bool) -> Vec<String> {
        Self::columns_of(map, shaft)
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// The values, in the order of [`columns`](Self::columns) for these
    /// metrics' map (with the shaft block when they have it).
    pub fn values(&self) -> Vec<f64> {
        let mut v = Vec::new();
        for c in &self.channels {
            v.extend(Measure::ALL.map(|m| c.value(m)));
        }
        for m in &self.meshes {
            v.push(m.separation_fraction);
            v.push(m.backside_fraction);
        }
        for m in &self.meshes {
            m.dynamics.push_values(self.map.form, &mut v);
        }
        for b in &self.bearings {
            b.push_values(&mut v);
        }
        if self.has_shaft_orders() {
            for c in &self.channels {
                v.extend(ShaftMeasure::ALL.map(|m| c.shaft_value(m)));
            }
            for m in &self.meshes {
                v.push(m.min_pair_contact_fraction.unwrap_or(f64::NAN));
            }
        }
        v
    }

    /// Metrics of `map` from values in the order of
    /// [`columns`](Self::columns), with or without the shaft block, for
    /// reading a summary back; `None` unless there is one value per column
    /// of either.
    pub fn from_values(map: Arc<CoordinateMap>, v: &[f64]) -> Option<Metrics> {
        let (channels, meshes, supports) =
            (map.channels.len(), map.meshes.len(), map.supports.len());
        let base = 5 * channels
            + meshes * (2 + Dynamics::count(map.form))
            + supports * BearingMetrics::COUNT;
        let all = base + 8 * channels + meshes;
        if v.len() != base && v.len() != all {
            return None;
        }
        let shaft = v.len() == all;
        let channel_metrics = (0..channels)
            .map(|k| {
                let m = &v[5 * k..5 * k + 5];
                ChannelMetrics {
                    rms_g: m[0],
                    peak_g: m[1],
                    mesh_g: [m[2], m[3], m[4]],
                    shaft_g: shaft.then(|| std::array::from_fn(|j| v[base + 8 * k + j])),
                }
            })
            .collect();
        let shares = 5 * channels;
        let dynamics = shares + 2 * meshes;
        let d = Dynamics::count(map.form);
        let mesh_metrics = (0..meshes)
            .map(|m| MeshMetrics {
                separation_fraction: v[shares + 2 * m],
                backside_fraction: v[shares + 2 * m + 1],
                dynamics: Dynamics::from_values(
                    map.form,
                    &v[dynamics + d * m..dynamics + d * (m + 1)],
                ),
                min_pair_contact_fraction: shaft.then(|| v[base + 8 * channels + m]),
            })
            .collect();
        let bearings_at = dynamics + d * meshes;
        let bearings = (0..supports)
            .map(|s| {
                let at = bearings_at + BearingMetrics::COUNT * s;
                BearingMetrics::from_values(&v[at..at + BearingMetrics::COUNT])
            })
            .collect();
        Some(Metrics {
            map,
            channels: channel_metrics,
            meshes: mesh_metrics,
            bearings,
        })
    }

    /// Whether a column may hold no value (`NaN`, an empty CSV field):
    /// the dynamic factors ([`Dynamics::may_be_absent`]).
    pub fn may_be_absent(column: &str) -> bool {
        Dynamics::may_be_absent(column)
    }

    /// The value of a column (of these metrics' map) by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = Self::columns_of(&self.map, self.has_shaft_orders())
            .iter()
            .position(|c| c.name == name)?;
        Some(self.values()[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(form: Form) -> Arc<CoordinateMap> {
        Arc::new(CoordinateMap::of_pair(form))
    }

    #[test]
    fn values_read_back_into_the_same_metrics() {
        let map = pair(Form::Physical);
        let n = Metrics::columns(&map, false).len();
        assert_eq!(n, 56);
        let v: Vec<f64> = (0..n as u32).map(f64::from).collect();
        let m = Metrics::from_values(map.clone(), &v).unwrap();
        assert_eq!(m.values(), v);
        assert_eq!(m.get("kv_peak"), Some(27.0));
        assert_eq!(m.get("gear_z_bearing_mesh3_n"), Some(55.0));
        assert_eq!(m.get("torsional_mesh1_g"), Some(22.0));
        assert_eq!(m.channel_named("gear_y").unwrap().peak_g, 6.0);
        assert!(Metrics::from_values(map, &[0.0; 26]).is_none());
    }

    #[test]
    fn the_dimensionless_form_has_the_torsional_columns_alone_not_divided_by_g() {
        let d = pair(Form::Dimensionless);
        assert_eq!(
            Metrics::names(&d, false),
            [
                "delta_pp_rms",
                "delta_pp_peak",
                "delta_pp_mesh1",
                "delta_pp_mesh2",
                "delta_pp_mesh3",
                "separation_fraction",
                "backside_fraction",
                "kv_peak",
                "kv_rms",
                "dte_rms",
                "dte_pp",
                "dte_mesh1",
                "dte_mesh2",
                "dte_mesh3",
                "static_te"
            ]
        );
        assert!(Metrics::columns(&d, false)[..5]
            .iter()
            .all(|c| c.unit == "dimensionless"));
        assert_eq!(Metrics::columns(&d, true).len(), 15 + 8 + 1);
        // delta'' as it is: an RMS of 2 is 2, not 2 / 9.80665.
        let a = Amplitudes {
            mean: 0.0,
            rms: 2.0,
            peak: 4.0,
            mesh_orders: [2.0, 1.0, 0.5],
            shaft_orders: None,
        };
        let mesh = MeshMetrics {
            separation_fraction: 0.25,
            backside_fraction: 0.0,
            dynamics: Dynamics::from_values(Form::Dimensionless, &[0.0; 8]),
            min_pair_contact_fraction: None,
        };
        let m = Metrics::new(d.clone(), &[a], vec![mesh], Vec::new());
        assert_eq!(m.values()[..7], [2.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.0]);
        assert_eq!(m.values().len(), 15);
        assert_eq!(m.get("delta_pp_rms"), Some(2.0));
        assert_eq!(m.get("torsional_rms_g"), None);
        assert_eq!(Metrics::from_values(d, &m.values()), Some(m));
    }

    #[test]
    fn shaft_block_reads_back_and_names_its_columns() {
        let map = pair(Form::Physical);
        let n = Metrics::columns(&map, true).len();
        let base = Metrics::columns(&map, false).len();
        assert_eq!(n, base + 41);
        let v: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let m = Metrics::from_values(map, &v).unwrap();
        assert!(m.has_shaft_orders());
        assert_eq!(m.values(), v);
        let base = base as f64;
        assert_eq!(m.get("gear_y_pinion1_g"), Some(base + 8.0));
        assert_eq!(m.get("min_pair_contact_fraction"), Some(n as f64 - 1.0));
        assert_eq!(
            m.channel_named("torsional")
                .unwrap()
                .shaft_value(ShaftMeasure::Mesh1PlusGear1),
            base + 4.0 * 8.0 + 7.0
        );
    }
}
