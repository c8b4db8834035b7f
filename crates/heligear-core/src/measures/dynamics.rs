//! What a gearbox engineer reads first: the dynamic factor from the contact
//! force, the dynamic transmission error, and the dynamic bearing forces.
//!
//! Both paths measure the same response signals through the same online
//! measures (`RecordStats`, folded over one mesh period), one sample at a
//! time: for each mesh its transmission error `x - e` (its mean is the
//! static transmission error under load, its fluctuation the DTE) and its
//! contact force, then the force of each support, `k q + c q'`
//! ([`SupportLaw::force`](crate::solve::SupportLaw::force)). The summary
//! path feeds them as the integration runs; the full path replays its
//! record; so both give the same bits.
//!
//! [`Dynamics`] holds one mesh's metrics in the units of the summary
//! columns: the DTE in um (in `b'` in the dimensionless form), the dynamic
//! factors as ratios; [`BearingMetrics`] one support's, in N. As with the
//! other metrics, a new one is one field, one column and one value, side by
//! side here.

use super::metrics::MetricColumn;
use super::orders::{Bases, RecordPlan};
use super::stats::RecordStats;
use crate::system::CoordinateMap;
use crate::vocab::{Form, DIMENSIONLESS};
use serde::Serialize;

/// The measures of one support's dynamic force, N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BearingMetrics {
    /// RMS of the fluctuating part (about the record mean), N.
    pub rms_n: f64,
    /// `max |F - mean|`, N.
    pub peak_n: f64,
    /// Single-sided spectral amplitude at mesh orders 1, 2, 3, N.
    pub mesh_n: [f64; 3],
}

/// Dynamic factor and dynamic transmission error of one mesh of a case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Dynamics {
    /// `max F_c / F_static`: the largest contact force over the static
    /// normal force `T_p / (r_bp cos(beta_b))`.
    pub kv_peak: f64,
    /// `sqrt(mean(F_c^2)) / F_static`: the RMS of the contact force itself
    /// (not of its fluctuation) over the static normal force, 1 when the
    /// force is static.
    pub kv_rms: f64,
    /// ISO 6336-1 method B `K_v` of the mesh at its speed, `None` (`NaN`
    /// in its column) where it cannot be computed (a config without the
    /// geometric form); set by the study ([`Metrics::with_iso_dynamic_factor`](super::Metrics::with_iso_dynamic_factor)).
    pub kv_iso6336: Option<f64>,
    /// RMS of the dynamic transmission error (the transmission error less
    /// its record mean), um (`b'` in the dimensionless form).
    pub dte_rms: f64,
    /// Peak-to-peak of the transmission error over the record, um.
    pub dte_pp: f64,
    /// Single-sided spectral amplitude of the DTE at mesh orders 1, 2, 3, um.
    pub dte_mesh: [f64; 3],
    /// The static transmission error under load, um: the record mean of
    /// the transmission error `x - e` less its value with the flanks
    /// touching and no load (`b_n / cos(beta_b)`,
    /// [`GearPair::flank_contact_transmission_error`](crate::GearPair::flank_contact_transmission_error)):
    /// the mesh deflection and the supports' give along the line of action.
    pub static_te: f64,
}

/// The columns of the DTE measures, without the form's suffix.
const DTE: [&str; 6] = [
    "dte_rms",
    "dte_pp",
    "dte_mesh1",
    "dte_mesh2",
    "dte_mesh3",
    "static_te",
];

/// The measures of a support's force, without the support and the unit.
const BEARING: [&str; 5] = ["rms", "peak", "mesh1", "mesh2", "mesh3"];

impl Dynamics {
    /// The metrics of mesh `m` in lane `l` of the response measures `stats`
    /// (of [`RecordPlan::mesh_only`]: its transmission error in channel `2
    /// m`, its contact force in `2 m + 1`), with the spectral `amplitudes`
    /// of every lane from [`RecordPlan::amplitudes`], in `form`, for a mesh
    /// whose static normal force is `static_force` and whose transmission
    /// error with the flanks touching unloaded is `contact_te`.
    pub(crate) fn of<const L: usize>(
        form: Form,
        stats: &RecordStats<L>,
        amplitudes: &[Vec<super::Amplitudes>],
        m: usize,
        l: usize,
        static_force: f64,
        contact_te: f64,
    ) -> Self {
        let a = &amplitudes[l];
        let (te, f) = (2 * m, 2 * m + 1);
        // The transmission error in um, or in b'.
        let scale = match form {
            Form::Physical => 1e6,
            Form::Dimensionless => 1.0,
        };
        let (te_min, te_max) = stats.extremes(te, l);
        let force = &a[f];
        // The largest force in the direction of the load (the smallest
        // for a negative torque, which presses the other flanks).
        let (force_min, force_max) = stats.extremes(f, l);
        let largest = if static_force < 0.0 {
            force_min
        } else {
            force_max
        };
        let mean_square = force.rms * force.rms + force.mean * force.mean;
        // No ratio without a static force (an unloaded pair).
        let ratio = |f: f64| {
            if static_force == 0.0 {
                f64::NAN
            } else {
                f / static_force
            }
        };
        Dynamics {
            kv_peak: ratio(largest),
            kv_rms: ratio(mean_square.sqrt()).abs(),
            kv_iso6336: None,
            dte_rms: a[te].rms * scale,
            dte_pp: (te_max - te_min) * scale,
            dte_mesh: a[te].mesh_orders.map(|m| m * scale),
            static_te: (a[te].mean - contact_te) * scale,
        }
    }

    /// The columns of a mesh whose columns start with `prefix`, in `form`:
    /// `kv_peak, kv_rms, kv_iso6336, dte_rms_um, dte_pp_um, dte_mesh1_um ..
    /// dte_mesh3_um, static_te_um`. The dimensionless form has `kv_peak,
    /// kv_rms` and the DTE columns without the `_um` (in `b'`): no ISO
    /// factor (no geometry).
    pub fn columns_in(form: Form, prefix: &str) -> Vec<MetricColumn> {
        let col = |name: String, unit: &'static str| MetricColumn { name, unit };
        let mut out = vec![
            col(format!("{prefix}kv_peak"), "1"),
            col(format!("{prefix}kv_rms"), "1"),
        ];
        match form {
            Form::Physical => {
                out.push(col(format!("{prefix}kv_iso6336"), "1"));
                out.extend(DTE.map(|n| col(format!("{prefix}{n}_um"), "um")));
            }
            Form::Dimensionless => {
                out.extend(DTE.map(|n| col(format!("{prefix}{n}"), DIMENSIONLESS)))
            }
        }
        out
    }

    /// Whether a column may hold no value (`NaN`): `kv_iso6336` without
    /// the geometric form, and `kv_peak`, `kv_rms` of an unloaded pair
    /// (no static force to divide by), of any mesh.
    pub fn may_be_absent(column: &str) -> bool {
        ["kv_peak", "kv_rms", "kv_iso6336"].iter().any(|k| {
            column
                .strip_suffix(k)
                .is_some_and(|p| p.is_empty() || p.ends_with('_'))
        })
    }

    /// Columns of one mesh in `form`.
    pub(crate) fn count(form: Form) -> usize {
        match form {
            Form::Physical => 3 + DTE.len(),
            Form::Dimensionless => 2 + DTE.len(),
        }
    }

    /// The values of `form`'s columns, appended to `v`.
    pub(crate) fn push_values(&self, form: Form, v: &mut Vec<f64>) {
        v.extend([self.kv_peak, self.kv_rms]);
        if form == Form::Physical {
            v.push(self.kv_iso6336.unwrap_or(f64::NAN));
        }
        v.extend([self.dte_rms, self.dte_pp]);
        v.extend(self.dte_mesh);
        v.push(self.static_te);
    }

    /// The metrics from the values of `form`'s columns (exactly
    /// [`count`](Self::count) of them).
    pub(crate) fn from_values(form: Form, v: &[f64]) -> Self {
        debug_assert_eq!(v.len(), Self::count(form));
        let mut it = v.iter().copied();
        let mut next = || it.next().unwrap_or(f64::NAN);
        let kv_peak = next();
        let kv_rms = next();
        let kv_iso6336 = if form == Form::Physical {
            Some(next()).filter(|k| !k.is_nan())
        } else {
            None
        };
        Dynamics {
            kv_peak,
            kv_rms,
            kv_iso6336,
            dte_rms: next(),
            dte_pp: next(),
            dte_mesh: [next(), next(), next()],
            static_te: next(),
        }
    }
}

impl BearingMetrics {
    /// Support `i`'s metrics in lane `l` of the response measures of
    /// `meshes` meshes (its force in channel `2 meshes + i`).
    pub(crate) fn of(
        amplitudes: &[Vec<super::Amplitudes>],
        meshes: usize,
        i: usize,
        l: usize,
    ) -> Self {
        let a = &amplitudes[l][2 * meshes + i];
        BearingMetrics {
            rms_n: a.rms,
            peak_n: a.peak,
            mesh_n: a.mesh_orders,
        }
    }

    /// The columns of the supports of `map`: per support `S` (`pinion_y`,
    /// ...) `S_bearing_rms_n, S_bearing_peak_n, S_bearing_mesh1_n ..
    /// S_bearing_mesh3_n`.
    pub fn columns(map: &CoordinateMap) -> Vec<MetricColumn> {
        let mut out = Vec::new();
        for s in &map.supports {
            for m in BEARING {
                out.push(MetricColumn {
                    name: format!("{}_bearing_{m}_n", s.name),
                    unit: "N",
                });
            }
        }
        out
    }

    /// The values of the columns, appended to `v`.
    pub(crate) fn push_values(&self, v: &mut Vec<f64>) {
        v.extend([self.rms_n, self.peak_n]);
        v.extend(self.mesh_n);
    }

    /// The metrics from their five values.
    pub(crate) fn from_values(v: &[f64]) -> Self {
        BearingMetrics {
            rms_n: v[0],
            peak_n: v[1],
            mesh_n: [v[2], v[3], v[4]],
        }
    }

    /// Columns per support.
    pub(crate) const COUNT: usize = BEARING.len();
}

/// The online measures of the response signals, their plan and bases: what
/// the summary recorder keeps and the full path replays through. The
/// signals are each mesh's transmission error and contact force, then
/// each support's force.
pub(crate) struct ResponseStats<const L: usize> {
    pub(crate) stats: RecordStats<L>,
    plan: RecordPlan,
    meshes: usize,
}

impl<const L: usize> ResponseStats<L> {
    /// Empty measures of a record of `plan` of `meshes` meshes and
    /// `supports` supports (folded over one mesh period whatever the
    /// excitation's period: only mesh orders are measured).
    pub(crate) fn new(plan: &RecordPlan, meshes: usize, supports: usize) -> Self {
        let plan = plan.mesh_only();
        ResponseStats {
            stats: plan.stats(2 * meshes + supports),
            plan,
            meshes,
        }
    }

    /// Adds one sample of every signal and lane.
    #[inline(always)]
    pub(crate) fn push(&mut self, v: &[[f64; L]]) {
        self.stats.push(v);
    }

    /// The metrics of every mesh and support of lane `l`, each mesh with
    /// its static normal force and its transmission error with the flanks
    /// touching unloaded (`meshes[m] = (static force, contact te)`), and
    /// the amplitudes of every lane (computed once, [`amplitudes`](Self::amplitudes)).
    pub(crate) fn metrics(
        &self,
        amplitudes: &[Vec<super::Amplitudes>],
        form: Form,
        l: usize,
        meshes: &[(f64, f64)],
    ) -> (Vec<Dynamics>, Vec<BearingMetrics>) {
        let dynamics = meshes
            .iter()
            .enumerate()
            .map(|(m, &(force, te))| Dynamics::of(form, &self.stats, amplitudes, m, l, force, te))
            .collect();
        let supports = self.stats.channels() - 2 * self.meshes;
        let bearings = (0..supports)
            .map(|i| BearingMetrics::of(amplitudes, self.meshes, i, l))
            .collect();
        (dynamics, bearings)
    }

    /// The amplitudes of every lane and signal.
    pub(crate) fn amplitudes(&self) -> Vec<Vec<super::Amplitudes>> {
        let bases: Option<Bases> = self.plan.bases(self.stats.len());
        self.plan.amplitudes(&self.stats, bases.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_values_read_back_in_both_forms() {
        for form in [Form::Physical, Form::Dimensionless] {
            let n = Dynamics::count(form);
            assert_eq!(Dynamics::columns_in(form, "").len(), n);
            let v: Vec<f64> = (0..n).map(|k| k as f64 + 0.5).collect();
            let d = Dynamics::from_values(form, &v);
            let mut back = Vec::new();
            d.push_values(form, &mut back);
            assert_eq!(back, v);
        }
        let names: Vec<String> = Dynamics::columns_in(Form::Physical, "")
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(
            names[..4],
            ["kv_peak", "kv_rms", "kv_iso6336", "dte_rms_um"]
        );
        assert_eq!(names[8], "static_te_um");
        let bearings = BearingMetrics::columns(&CoordinateMap::of_pair(Form::Physical));
        assert_eq!(bearings[0].name, "pinion_y_bearing_rms_n");
        assert_eq!(bearings.last().unwrap().name, "gear_z_bearing_mesh3_n");
        assert!(Dynamics::may_be_absent("stage1_kv_iso6336"));
        assert!(Dynamics::may_be_absent("kv_peak"));
        assert!(!Dynamics::may_be_absent("dte_rms_um"));
    }
}
