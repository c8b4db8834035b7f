//! The regime of a steady response: its periodicity (from the Poincaré
//! section, taken once per period of the excitation) and its contact regime
//! (from the shares of time apart and in back-side contact).

use serde::Serialize;

/// Relative tolerance of the period test: Poincaré points that repeat to
/// within this fraction of the largest displacement are the same point.
/// Steady RK4 orbits repeat to ~1e-12; 1e-6 leaves room for a slowly
/// decaying transient without calling a quasi-periodic orbit periodic.
pub const PERIOD_TOLERANCE: f64 = 1e-6;

/// Longest period (in periods of the excitation) the classification looks for.
pub const MAX_PERIOD: usize = 16;

/// Periodicity of a steady response, in periods of the excitation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Periodicity {
    /// Repeats every `n` periods of the excitation (`n = 1`: period-1).
    Period(usize),
    /// No period up to [`MAX_PERIOD`] excitation periods within [`PERIOD_TOLERANCE`]
    /// (quasi-periodic, chaotic, or not settled).
    Aperiodic,
    /// The record holds fewer than [`MIN_POINCARE_POINTS`] periods of the
    /// excitation: too few to tell (with per-tooth errors one period is a
    /// whole hunting-tooth cycle; record three or more to classify).
    Undetermined,
}

/// Fewest Poincaré points the period test needs: period-1 is the first
/// point repeating in the second and the third.
pub const MIN_POINCARE_POINTS: usize = 3;

impl std::fmt::Display for Periodicity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Periodicity::Period(n) => write!(f, "period-{n}"),
            Periodicity::Aperiodic => f.write_str("aperiodic"),
            Periodicity::Undetermined => f.write_str("undetermined"),
        }
    }
}

/// Contact regime over the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Impact {
    /// The teeth stay in drive-side contact.
    NoImpact,
    /// The teeth separate but never touch the back flank.
    SingleSided,
    /// Back-side contact occurs, and so does drive-side contact or a gap.
    DoubleSided,
    /// The back flanks stay in contact over the whole record: no impact,
    /// the load carried on the back side.
    BackSide,
}

impl std::fmt::Display for Impact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Impact::NoImpact => "no impact",
            Impact::SingleSided => "single-sided impact",
            Impact::DoubleSided => "double-sided impact",
            Impact::BackSide => "back-side contact",
        })
    }
}

/// Periodicity from a Poincaré section (the state once per period of the excitation):
/// the smallest `n <= MAX_PERIOD` with `|P_{k+n} - P_k| <= tol * max|P|` over
/// the displacements of every recorded point (the first half of each
/// state: the coordinates, not their velocities).
pub fn classify_period<P: AsRef<[f64]>>(poincare: &[P]) -> Periodicity {
    if poincare.len() < MIN_POINCARE_POINTS {
        return Periodicity::Undetermined;
    }
    let n_q = poincare[0].as_ref().len() / 2;
    let scale = poincare
        .iter()
        .flat_map(|p| p.as_ref()[..n_q].iter())
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    for n in 1..=MAX_PERIOD.min(poincare.len().saturating_sub(1) / 2) {
        let spread = poincare
            .windows(n + 1)
            .flat_map(|w| (0..n_q).map(move |i| (w[n].as_ref()[i] - w[0].as_ref()[i]).abs()))
            .fold(0.0, f64::max);
        if spread <= PERIOD_TOLERANCE * scale {
            return Periodicity::Period(n);
        }
    }
    Periodicity::Aperiodic
}

/// Contact regime from the separation and back-side fractions.
pub fn classify_impact(separation_fraction: f64, backside_fraction: f64) -> Impact {
    if backside_fraction >= 1.0 {
        Impact::BackSide
    } else if backside_fraction > 0.0 {
        Impact::DoubleSided
    } else if separation_fraction > 0.0 {
        Impact::SingleSided
    } else {
        Impact::NoImpact
    }
}

/// The periodicity and contact regime of one record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Regime {
    /// Periodicity from the Poincaré section.
    pub periodicity: Periodicity,
    /// Contact regime from the contact shares.
    pub impact: Impact,
}

impl Regime {
    /// The regime of a record with Poincaré section `poincare` and contact
    /// shares `separation`, `backside`.
    pub fn new<P: AsRef<[f64]>>(poincare: &[P], separation: f64, backside: f64) -> Self {
        Regime {
            periodicity: classify_period(poincare),
            impact: classify_impact(separation, backside),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_two_poincare_points_are_period_two() {
        let p1 = [[1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]; 20];
        assert_eq!(classify_period(&p1), Periodicity::Period(1));
        let p2: Vec<[f64; 10]> = (0..20)
            .map(|k| {
                let mut s = p1[0];
                s[4] += (k % 2) as f64;
                s
            })
            .collect();
        assert_eq!(classify_period(&p2), Periodicity::Period(2));
        let ap: Vec<[f64; 10]> = (0..40)
            .map(|k| {
                let mut s = p1[0];
                s[4] += (k as f64 * 0.7).sin();
                s
            })
            .collect();
        assert_eq!(classify_period(&ap), Periodicity::Aperiodic);
        assert_eq!(classify_period(&p1[..2]), Periodicity::Undetermined);
        assert_eq!(classify_period(&p1[..3]), Periodicity::Period(1));
    }

    #[test]
    fn contact_regimes_follow_the_contact_shares() {
        assert_eq!(classify_impact(0.0, 0.0), Impact::NoImpact);
        assert_eq!(classify_impact(0.2, 0.0), Impact::SingleSided);
        assert_eq!(classify_impact(0.2, 0.1), Impact::DoubleSided);
        // Back flanks in contact throughout: no impact at all.
        assert_eq!(classify_impact(0.0, 1.0), Impact::BackSide);
        assert_eq!(Impact::BackSide.to_string(), "back-side contact");
    }
}
