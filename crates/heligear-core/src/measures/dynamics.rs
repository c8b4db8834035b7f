//! What a gearbox engineer reads first: the dynamic factor from the contact
//! force, the dynamic transmission error, and the dynamic bearing forces.
//!
//! Both paths measure the same six response signals through the same online
//! measures (`RecordStats`, folded over one mesh period), one sample at a
//! time: the transmission error `x - e` (its mean is the static
//! transmission error under load, its fluctuation the DTE), the contact
//! force, and the force of each of the four supports, `k q + c q'`
//! ([`SupportLaw::force`](crate::solve::SupportLaw::force)). The summary
//! path feeds them as the integration runs; the full path replays its
//! record; so both give the same bits.
//!
//! [`Dynamics`] holds the metrics in the units of the summary columns: the
//! DTE in um (in `b'` in the dimensionless form), forces in N, the dynamic
//! factors as ratios. As with the other metrics, a new one is one field,
//! one column and one value, side by side here.

use super::metrics::MetricColumn;
use super::orders::{Bases, RecordPlan};
use super::stats::RecordStats;
use crate::vocab::{Channel, Form, DIMENSIONLESS};
use serde::Serialize;

/// The response signals measured, in order: transmission error, contact
/// force, the four support forces (pinion y, gear y, pinion z, gear z).
pub(crate) const RESPONSES: usize = 6;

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

/// Dynamic factor, dynamic transmission error and bearing forces of a case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Dynamics {
    /// `max F_c / F_static`: the largest contact force over the static
    /// normal force `T_p / (r_bp cos(beta_b))`.
    pub kv_peak: f64,
    /// `sqrt(mean(F_c^2)) / F_static`: the RMS of the contact force itself
    /// (not of its fluctuation) over the static normal force, 1 when the
    /// force is static.
    pub kv_rms: f64,
    /// ISO 6336-1 method B `K_v` of the pair at its speed, `None` (`NaN`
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
    /// The four supports, pinion y, gear y, pinion z, gear z (zero in the
    /// dimensionless form, whose supports are rigid and have no columns).
    pub bearings: [BearingMetrics; 4],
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
    /// All zero and no ISO factor: the channels a form does not have.
    pub(crate) fn zero() -> Self {
        let b = BearingMetrics {
            rms_n: 0.0,
            peak_n: 0.0,
            mesh_n: [0.0; 3],
        };
        Dynamics {
            kv_peak: 0.0,
            kv_rms: 0.0,
            kv_iso6336: None,
            dte_rms: 0.0,
            dte_pp: 0.0,
            dte_mesh: [0.0; 3],
            static_te: 0.0,
            bearings: [b; 4],
        }
    }

    /// The metrics of lane `l` of the response measures `stats` (of
    /// [`RecordPlan::mesh_only`]), with the spectral `amplitudes` of every
    /// lane from [`RecordPlan::amplitudes`], in `form`, for a pair whose
    /// static normal force is `static_force` and whose transmission error
    /// with the flanks touching unloaded is `contact_te`.
    pub(crate) fn of<const L: usize>(
        form: Form,
        stats: &RecordStats<RESPONSES, L>,
        amplitudes: &[[super::Amplitudes; RESPONSES]],
        l: usize,
        static_force: f64,
        contact_te: f64,
    ) -> Self {
        let a = &amplitudes[l];
        // The transmission error in um, or in b'.
        let scale = match form {
            Form::Physical => 1e6,
            Form::Dimensionless => 1.0,
        };
        let (te_min, te_max) = stats.extremes(0, l);
        let force = &a[1];
        // The largest force in the direction of the load (the smallest
        // for a negative torque, which presses the other flanks).
        let (force_min, force_max) = stats.extremes(1, l);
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
            dte_rms: a[0].rms * scale,
            dte_pp: (te_max - te_min) * scale,
            dte_mesh: a[0].mesh_orders.map(|m| m * scale),
            static_te: (a[0].mean - contact_te) * scale,
            bearings: std::array::from_fn(|i| BearingMetrics {
                rms_n: a[2 + i].rms,
                peak_n: a[2 + i].peak,
                mesh_n: a[2 + i].mesh_orders,
            }),
        }
    }

    /// The columns of `form`: `kv_peak, kv_rms, kv_iso6336, dte_rms_um,
    /// dte_pp_um, dte_mesh1_um .. dte_mesh3_um, static_te_um`, then per
    /// support `S` (`pinion_y`, `gear_y`, `pinion_z`, `gear_z`)
    /// `S_bearing_rms_n, S_bearing_peak_n, S_bearing_mesh1_n ..
    /// S_bearing_mesh3_n`. The dimensionless form has `kv_peak, kv_rms` and
    /// the DTE columns without the `_um` (in `b'`): no ISO factor (no
    /// geometry) and no support forces (rigid supports).
    pub fn columns_in(form: Form) -> Vec<MetricColumn> {
        let col = |name: String, unit: &'static str| MetricColumn { name, unit };
        let mut out = vec![col("kv_peak".into(), "1"), col("kv_rms".into(), "1")];
        match form {
            Form::Physical => {
                out.push(col("kv_iso6336".into(), "1"));
                out.extend(DTE.map(|n| col(format!("{n}_um"), "um")));
                for c in &Channel::ALL[..4] {
                    for m in BEARING {
                        out.push(col(format!("{}_bearing_{m}_n", c.name()), "N"));
                    }
                }
            }
            Form::Dimensionless => out.extend(DTE.map(|n| col(n.into(), DIMENSIONLESS))),
        }
        out
    }

    /// Whether a column may hold no value (`NaN`): `kv_iso6336` without
    /// the geometric form, and `kv_peak`, `kv_rms` of an unloaded pair
    /// (no static force to divide by).
    pub fn may_be_absent(column: &str) -> bool {
        matches!(column, "kv_peak" | "kv_rms" | "kv_iso6336")
    }

    /// Columns of `form` ([`columns_in`](Self::columns_in)).
    pub(crate) fn count(form: Form) -> usize {
        match form {
            Form::Physical => 3 + DTE.len() + 4 * BEARING.len(),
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
        if form == Form::Physical {
            for b in &self.bearings {
                v.extend([b.rms_n, b.peak_n]);
                v.extend(b.mesh_n);
            }
        }
    }

    /// The metrics from the values of `form`'s columns (exactly
    /// [`count`](Self::count) of them).
    pub(crate) fn from_values(form: Form, v: &[f64]) -> Self {
        debug_assert_eq!(v.len(), Self::count(form));
        let mut d = Dynamics::zero();
        let mut it = v.iter().copied();
        let mut next = || it.next().unwrap_or(f64::NAN);
        d.kv_peak = next();
        d.kv_rms = next();
        if form == Form::Physical {
            d.kv_iso6336 = Some(next()).filter(|k| !k.is_nan());
        }
        d.dte_rms = next();
        d.dte_pp = next();
        d.dte_mesh = [next(), next(), next()];
        d.static_te = next();
        if form == Form::Physical {
            for b in &mut d.bearings {
                *b = BearingMetrics {
                    rms_n: next(),
                    peak_n: next(),
                    mesh_n: [next(), next(), next()],
                };
            }
        }
        d
    }
}

/// The online measures of the response signals, their plan and bases: what
/// the summary recorder keeps and the full path replays through.
pub(crate) struct ResponseStats<const L: usize> {
    pub(crate) stats: RecordStats<RESPONSES, L>,
    plan: RecordPlan,
}

impl<const L: usize> ResponseStats<L> {
    /// Empty measures of a record of `plan` (folded over one mesh period
    /// whatever the excitation's period: only mesh orders are measured).
    pub(crate) fn new(plan: &RecordPlan) -> Self {
        let plan = plan.mesh_only();
        ResponseStats {
            stats: plan.stats(),
            plan,
        }
    }

    /// Adds one sample of every signal and lane.
    #[inline(always)]
    pub(crate) fn push(&mut self, v: &[[f64; L]; RESPONSES]) {
        self.stats.push(v);
    }

    /// The metrics of every lane, each with its static normal force and
    /// its transmission error with the flanks touching unloaded.
    pub(crate) fn dynamics(
        &self,
        form: &[Form; L],
        static_force: &[f64; L],
        contact_te: &[f64; L],
    ) -> [Dynamics; L] {
        let bases: Option<Bases> = self.plan.bases(self.stats.len());
        let amplitudes = self.plan.amplitudes(&self.stats, bases.as_ref());
        std::array::from_fn(|l| {
            Dynamics::of(
                form[l],
                &self.stats,
                &amplitudes,
                l,
                static_force[l],
                contact_te[l],
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_values_read_back_in_both_forms() {
        for form in [Form::Physical, Form::Dimensionless] {
            let n = Dynamics::count(form);
            assert_eq!(Dynamics::columns_in(form).len(), n);
            let v: Vec<f64> = (0..n).map(|k| k as f64 + 0.5).collect();
            let d = Dynamics::from_values(form, &v);
            let mut back = Vec::new();
            d.push_values(form, &mut back);
            assert_eq!(back, v);
        }
        let names: Vec<String> = Dynamics::columns_in(Form::Physical)
            .into_iter()
            .map(|c| c.name)
            .collect();
        assert_eq!(
            names[..4],
            ["kv_peak", "kv_rms", "kv_iso6336", "dte_rms_um"]
        );
        assert_eq!(names[8], "static_te_um");
        assert_eq!(names[9], "pinion_y_bearing_rms_n");
        assert_eq!(names.last().unwrap(), "gear_z_bearing_mesh3_n");
    }
}
