//! The metrics of a finished case: the typed numbers of its summary row.
//!
//! [`Metrics`] is what every front reports for a case. Its columns
//! ([`Metrics::columns`]) and values ([`Metrics::values`]) are listed side
//! by side here, in the one order every output format uses; a new metric is
//! one field, one column and one value.
//!
//! The metrics are in the units of their [`Form`]: accelerations in g for a
//! physical pair, `delta''` itself for the dimensionless form, whose columns
//! are the torsional channel's alone (`delta_pp_rms`, ...; its transverse
//! and axial coordinates are held still).

use super::dynamics::Dynamics;
use super::Amplitudes;
use crate::vocab::{Channel, Form};
use serde::Serialize;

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

/// The metrics of a finished case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// The form whose units and columns these are.
    pub form: Form,
    /// Per channel, in [`Channel::ALL`] order (in the dimensionless form
    /// the transverse and axial ones are zero and have no columns).
    pub channels: [ChannelMetrics; 5],
    /// Share of recorded samples with the teeth apart (`|delta_n| <= b_n`).
    pub separation_fraction: f64,
    /// Share of recorded samples in back-side contact (`delta_n < -b_n`).
    pub backside_fraction: f64,
    /// Dynamic factors, dynamic transmission error and bearing forces.
    pub dynamics: Dynamics,
    /// With per-tooth errors, the smallest share of a tooth pair's time in
    /// the zone of action that it carries load.
    pub min_pair_contact_fraction: Option<f64>,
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

    /// The summary column of this measure of `channel`: `torsional_pinion1_g`.
    pub fn column(self, channel: Channel) -> String {
        self.column_in(Form::Physical, channel)
    }

    /// The summary column of this measure of `channel` in `form`:
    /// `torsional_pinion1_g`, or `delta_pp_pinion1` in the dimensionless form.
    pub fn column_in(self, form: Form, channel: Channel) -> String {
        format!(
            "{}_{}{}",
            form.channel_stem(channel),
            self.name(),
            form.acceleration_suffix()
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

    /// The summary column of this measure of `channel`: `torsional_mesh1_g`.
    pub fn column(self, channel: Channel) -> String {
        self.column_in(Form::Physical, channel)
    }

    /// The summary column of this measure of `channel` in `form`:
    /// `torsional_mesh1_g`, or `delta_pp_mesh1` in the dimensionless form.
    pub fn column_in(self, form: Form, channel: Channel) -> String {
        format!(
            "{}_{}{}",
            form.channel_stem(channel),
            self.name(),
            form.acceleration_suffix()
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

/// Metric columns of `form` without the shaft block: five per channel,
/// the two contact shares and the [`Dynamics`] columns.
fn base_columns(form: Form) -> usize {
    5 * form.channels().len() + 2 + Dynamics::count(form)
}

/// Metric columns of `form` with it: eight more per channel and the pair
/// contact share.
fn shaft_columns(form: Form) -> usize {
    base_columns(form) + 8 * form.channels().len() + 1
}

impl Metrics {
    /// Metrics in `form` from the amplitudes of the five channels (m/s^2),
    /// the contact shares (the pair shares with per-tooth errors) and the
    /// response metrics.
    pub fn new(
        form: Form,
        amplitudes: &[Amplitudes; 5],
        separation_fraction: f64,
        backside_fraction: f64,
        dynamics: Dynamics,
        min_pair_contact_fraction: Option<f64>,
    ) -> Self {
        let g = form.acceleration_divisor();
        Metrics {
            form,
            channels: amplitudes.map(|a| ChannelMetrics {
                rms_g: a.rms / g,
                peak_g: a.peak / g,
                mesh_g: a.mesh_orders.map(|m| m / g),
                shaft_g: a.shaft_orders.map(|s| s.map(|m| m / g)),
            }),
            separation_fraction,
            backside_fraction,
            dynamics,
            min_pair_contact_fraction,
        }
    }

    /// These metrics with the ISO 6336-1 method B `K_v` of their case
    /// (`None` where it cannot be computed).
    pub fn with_iso_dynamic_factor(mut self, kv: Option<f64>) -> Self {
        self.dynamics.kv_iso6336 = kv;
        self
    }

    /// Whether these metrics hold the shaft block (per-tooth errors).
    pub fn has_shaft_orders(&self) -> bool {
        self.min_pair_contact_fraction.is_some()
    }

    /// The measures of one channel.
    pub fn channel(&self, channel: Channel) -> &ChannelMetrics {
        &self.channels[channel.index()]
    }

    /// The columns, in order: for each channel `C`: `C_rms_g, C_peak_g,
    /// C_mesh1_g, C_mesh2_g, C_mesh3_g`; then `separation_fraction,
    /// backside_fraction`; then the [`Dynamics`] columns (`kv_peak`, ...,
    /// `gear_z_bearing_mesh3_n`).
    pub fn columns() -> Vec<MetricColumn> {
        Self::columns_for(false)
    }

    /// [`columns`](Self::columns), followed with `shaft` (per-tooth errors)
    /// by the shaft block: for each channel `C` the eight
    /// [`ShaftMeasure`] columns `C_pinion1_g` .. `C_mesh1_plus_gear1_g`,
    /// then `min_pair_contact_fraction`.
    pub fn columns_for(shaft: bool) -> Vec<MetricColumn> {
        Self::columns_in(Form::Physical, shaft)
    }

    /// The columns of `form`: [`columns_for`](Self::columns_for) for the
    /// physical form; for the dimensionless one the same measures of its
    /// one channel, `delta''`, without the division by g: `delta_pp_rms,
    /// delta_pp_peak, delta_pp_mesh1, delta_pp_mesh2, delta_pp_mesh3,
    /// separation_fraction, backside_fraction`, and its [`Dynamics`]
    /// columns (`kv_peak, kv_rms, dte_rms, ...`).
    pub fn columns_in(form: Form, shaft: bool) -> Vec<MetricColumn> {
        Self::columns_of(form, shaft).to_vec()
    }

    /// [`columns_in`](Self::columns_in), made once per form and shaft block
    /// and kept: looking a column up by name does not format every name again.
    fn columns_of(form: Form, shaft: bool) -> &'static [MetricColumn] {
        static TABLES: [std::sync::OnceLock<Vec<MetricColumn>>; 4] =
            [const { std::sync::OnceLock::new() }; 4];
        let form_index = match form {
            Form::Physical => 0,
            Form::Dimensionless => 1,
        };
        let k = 2 * form_index + usize::from(shaft);
        TABLES[k].get_or_init(|| Self::make_columns(form, shaft))
    }

    fn make_columns(form: Form, shaft: bool) -> Vec<MetricColumn> {
        let mut out = Vec::with_capacity(shaft_columns(form));
        let unit = form.acceleration_unit();
        for &c in form.channels() {
            for m in Measure::ALL {
                out.push(MetricColumn {
                    name: m.column_in(form, c),
                    unit,
                });
            }
        }
        for name in ["separation_fraction", "backside_fraction"] {
            out.push(MetricColumn {
                name: name.into(),
                unit: "1",
            });
        }
        out.extend(Dynamics::columns_in(form));
        if shaft {
            for &c in form.channels() {
                for m in ShaftMeasure::ALL {
                    out.push(MetricColumn {
                        name: m.column_in(form, c),
                        unit,
                    });
                }
            }
            out.push(MetricColumn {
                name: "min_pair_contact_fraction".into(),
                unit: "1",
            });
        }
        out
    }

    /// The column names of [`columns`](Self::columns).
    pub fn names() -> Vec<String> {
        Self::names_for(false)
    }

    /// The column names of [`columns_for`](Self::columns_for).
    pub fn names_for(shaft: bool) -> Vec<String> {
        Self::names_in(Form::Physical, shaft)
    }

    /// The column names of [`columns_in`](Self::columns_in).
    pub fn names_in(form: Form, shaft: bool) -> Vec<String> {
        Self::columns_in(form, shaft)
            .into_iter()
            .map(|c| c.name)
            .collect()
    }

    /// The values, in the order of [`columns_in`](Self::columns_in) for
    /// these metrics' form (with the shaft block when they have it).
    pub fn values(&self) -> Vec<f64> {
        let channels = || self.form.channels().iter().map(|&c| self.channel(c));
        let mut v = Vec::with_capacity(shaft_columns(self.form));
        for c in channels() {
            v.extend(Measure::ALL.map(|m| c.value(m)));
        }
        v.push(self.separation_fraction);
        v.push(self.backside_fraction);
        self.dynamics.push_values(self.form, &mut v);
        if let Some(pairs) = self.min_pair_contact_fraction {
            for c in channels() {
                v.extend(ShaftMeasure::ALL.map(|m| c.shaft_value(m)));
            }
            v.push(pairs);
        }
        v
    }

    /// Metrics from values in the order of [`columns_for`](Self::columns_for),
    /// with or without the shaft block, for reading a summary back; `None`
    /// unless there is one value per column of either.
    pub fn from_values(v: &[f64]) -> Option<Metrics> {
        Self::from_values_in(Form::Physical, v)
    }

    /// Metrics of `form` from values in the order of
    /// [`columns_in`](Self::columns_in), with or without the shaft block;
    /// `None` unless there is one value per column of either. The channels
    /// the form does not have read back as zeros.
    pub fn from_values_in(form: Form, v: &[f64]) -> Option<Metrics> {
        let (base, all) = (base_columns(form), shaft_columns(form));
        if v.len() != base && v.len() != all {
            return None;
        }
        let shaft = v.len() == all;
        let zero = ChannelMetrics {
            rms_g: 0.0,
            peak_g: 0.0,
            mesh_g: [0.0; 3],
            shaft_g: shaft.then_some([0.0; 8]),
        };
        let mut channels = [zero; 5];
        for (k, c) in form.channels().iter().enumerate() {
            let m = &v[5 * k..5 * k + 5];
            channels[c.index()] = ChannelMetrics {
                rms_g: m[0],
                peak_g: m[1],
                mesh_g: [m[2], m[3], m[4]],
                shaft_g: shaft.then(|| std::array::from_fn(|j| v[base + 8 * k + j])),
            };
        }
        let shares = 5 * form.channels().len();
        Some(Metrics {
            form,
            channels,
            separation_fraction: v[shares],
            backside_fraction: v[shares + 1],
            dynamics: Dynamics::from_values(form, &v[shares + 2..base]),
            min_pair_contact_fraction: shaft.then(|| v[all - 1]),
        })
    }

    /// Whether a column may hold no value (`NaN`, an empty CSV field):
    /// the dynamic factors ([`Dynamics::may_be_absent`]).
    pub fn may_be_absent(column: &str) -> bool {
        Dynamics::may_be_absent(column)
    }

    /// The value of a column (of these metrics' form) by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        let k = Self::columns_of(self.form, self.has_shaft_orders())
            .iter()
            .position(|c| c.name == name)?;
        Some(self.values()[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_read_back_into_the_same_metrics() {
        let n = 27 + Dynamics::count(Form::Physical);
        assert_eq!(n, 56);
        let v: Vec<f64> = (0..n as u32).map(f64::from).collect();
        let m = Metrics::from_values(&v).unwrap();
        assert_eq!(m.values(), v);
        assert_eq!(Metrics::columns().len(), n);
        assert_eq!(m.get("kv_peak"), Some(27.0));
        assert_eq!(m.get("gear_z_bearing_mesh3_n"), Some(55.0));
        assert_eq!(m.get("torsional_mesh1_g"), Some(22.0));
        assert_eq!(m.channel(Channel::GearY).peak_g, 6.0);
        assert!(Metrics::from_values(&[0.0; 26]).is_none());
    }

    #[test]
    fn the_dimensionless_form_has_the_torsional_columns_alone_not_divided_by_g() {
        let d = Form::Dimensionless;
        assert_eq!(
            Metrics::names_in(d, false),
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
        assert!(Metrics::columns_in(d, false)[..5]
            .iter()
            .all(|c| c.unit == "dimensionless"));
        assert_eq!(Metrics::columns_in(d, true).len(), 15 + 8 + 1);
        // delta'' as it is: an RMS of 2 is 2, not 2 / 9.80665.
        let a = |rms: f64| Amplitudes {
            mean: 0.0,
            rms,
            peak: 2.0 * rms,
            mesh_orders: [rms, 0.5 * rms, 0.25 * rms],
            shaft_orders: None,
        };
        let amplitudes = [a(0.0), a(0.0), a(0.0), a(0.0), a(2.0)];
        let m = Metrics::new(d, &amplitudes, 0.25, 0.0, Dynamics::zero(), None);
        assert_eq!(m.values()[..7], [2.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.0]);
        assert_eq!(m.values().len(), 15);
        assert_eq!(m.get("delta_pp_rms"), Some(2.0));
        assert_eq!(m.get("torsional_rms_g"), None);
        assert_eq!(Metrics::from_values_in(d, &m.values()), Some(m));
        assert!(Metrics::from_values_in(d, &[0.0; 56]).is_none());
        let physical = Metrics::new(
            Form::Physical,
            &amplitudes,
            0.25,
            0.0,
            Dynamics::zero(),
            None,
        );
        assert_eq!(physical.get("torsional_rms_g"), Some(2.0 / 9.80665));
        assert_eq!(physical.values().len(), 56);
    }

    #[test]
    fn shaft_block_reads_back_and_names_its_columns() {
        let n = Metrics::columns_for(true).len();
        let base = Metrics::columns().len();
        assert_eq!(n, base + 41);
        let v: Vec<f64> = (0..n).map(|k| k as f64).collect();
        let m = Metrics::from_values(&v).unwrap();
        assert!(m.has_shaft_orders());
        assert_eq!(m.values(), v);
        let base = base as f64;
        assert_eq!(m.get("gear_y_pinion1_g"), Some(base + 8.0));
        assert_eq!(m.get("min_pair_contact_fraction"), Some(n as f64 - 1.0));
        assert_eq!(
            m.channel(Channel::Torsional)
                .shaft_value(ShaftMeasure::Mesh1PlusGear1),
            base + 4.0 * 8.0 + 7.0
        );
    }
}
