//! Involute helical gear pair geometry.
//!
//! Relations are those of ISO 21771:2007 (cylindrical involute gears and gear
//! pairs, concepts and geometry) and of any gearing text (e.g. Maitra,
//! *Handbook of Gear Design*, ch. 1; Niemann/Winter, *Maschinenelemente II*).
//! Subscript 1 is the pinion, 2 the gear; arrays are `[pinion, gear]`.

use std::f64::consts::{FRAC_PI_2, PI};

use super::{in_range, positive, GeometryError, MEMBER};

/// Smallest tooth count accepted by [`derive()`].
pub const MIN_TEETH: u32 = 5;

/// Inputs of an external helical gear pair.
#[derive(Debug, Clone, PartialEq)]
pub struct PairGeometry {
    /// Normal module `m_n`, m.
    pub normal_module: f64,
    /// Tooth counts `[z_1, z_2]` (pinion, gear).
    pub teeth: [u32; 2],
    /// Normal pressure angle `alpha_n`, rad, in (0, 45 deg).
    pub normal_pressure_angle: f64,
    /// Reference helix angle `beta`, rad, magnitude in [0, 45 deg] (the hand
    /// is handled elsewhere).
    pub helix_angle: f64,
    /// Face width `b`, m (common width of the mesh).
    pub face_width: f64,
    /// Profile shift coefficients `[x_1, x_2]` (dimensionless, in units of `m_n`).
    pub profile_shift: [f64; 2],
    /// Addendum coefficients `h_a*` (addendum / `m_n`), usually 1.0.
    pub addendum_coefficient: [f64; 2],
    /// Dedendum coefficients `h_f*` (dedendum / `m_n`; the basic rack's
    /// `h_fP / m_n`), usually 1.25.
    pub dedendum_coefficient: [f64; 2],
    /// Working centre distance `a`, m. `None`: the reference centre distance
    /// `m_n (z_1 + z_2) / (2 cos beta)` when `x_1 + x_2 = 0`, otherwise the
    /// zero-backlash working centre distance that follows from the profile
    /// shifts (see [`derive()`]).
    pub centre_distance: Option<f64>,
}

impl PairGeometry {
    /// A pair without profile shift, with `h_a* = 1.0`, `h_f* = 1.25` and the
    /// standard centre distance. Lengths in m, angles in rad.
    pub fn new(
        normal_module: f64,
        teeth: [u32; 2],
        normal_pressure_angle: f64,
        helix_angle: f64,
        face_width: f64,
    ) -> Self {
        Self {
            normal_module,
            teeth,
            normal_pressure_angle,
            helix_angle,
            face_width,
            profile_shift: [0.0; 2],
            addendum_coefficient: [1.0; 2],
            dedendum_coefficient: [1.25; 2],
            centre_distance: None,
        }
    }
}

/// Quantities derived from a [`PairGeometry`]. Lengths in m, angles in rad.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DerivedGeometry {
    /// Transverse module `m_t = m_n / cos(beta)`, m.
    pub transverse_module: f64,
    /// Transverse pressure angle `alpha_t = atan(tan(alpha_n) / cos(beta))`, rad.
    pub transverse_pressure_angle: f64,
    /// Working transverse pressure angle `alpha_wt`, rad.
    pub working_transverse_pressure_angle: f64,
    /// Base helix angle `beta_b = atan(tan(beta) cos(alpha_t))`, rad.
    pub base_helix_angle: f64,
    /// Reference centre distance `a_ref = r_1 + r_2`, m.
    pub reference_centre_distance: f64,
    /// Working centre distance `a`, m (given, or derived as documented in [`derive()`]).
    pub centre_distance: f64,
    /// Reference radii `r = m_n z / (2 cos beta)`, m.
    pub reference_radii: [f64; 2],
    /// Base radii `r_b = r cos(alpha_t)`, m.
    pub base_radii: [f64; 2],
    /// Working pitch radii `r_w = r_b / cos(alpha_wt)`, m.
    pub working_pitch_radii: [f64; 2],
    /// Tip radii `r_a = r + m_n (h_a* + x)`, m (no tip shortening).
    pub tip_radii: [f64; 2],
    /// Root radii `r_f = r - m_n (h_f* - x)`, m.
    pub root_radii: [f64; 2],
    /// Transverse tooth thickness on the tip circle `s_at`, m.
    pub tip_tooth_thickness: [f64; 2],
    /// Transverse base pitch `p_bt = pi m_n cos(alpha_t) / cos(beta)`, m.
    pub transverse_base_pitch: f64,
    /// Length of the path of contact
    /// `g_a = sqrt(r_a1^2 - r_b1^2) + sqrt(r_a2^2 - r_b2^2) - a sin(alpha_wt)`, m.
    pub length_of_path_of_contact: f64,
    /// Transverse contact ratio `eps_a = g_a / p_bt`.
    pub transverse_contact_ratio: f64,
    /// Overlap ratio `eps_b = b sin(beta) / (pi m_n)`.
    pub overlap_ratio: f64,
    /// Total contact ratio `eps_g = eps_a + eps_b`.
    pub total_contact_ratio: f64,
}

/// The involute function `inv(alpha) = tan(alpha) - alpha` (alpha in rad).
pub fn involute(alpha: f64) -> f64 {
    alpha.tan() - alpha
}

/// Inverse of [`involute`] on `[0, pi/2)`: the angle (rad) whose involute is `inv`.
///
/// Newton's method on `f(alpha) = tan(alpha) - alpha - inv`. `f` is increasing
/// and convex on `(0, pi/2)` (`f' = tan^2`, `f'' = 2 tan sec^2 > 0`), so Newton
/// started anywhere right of the root decreases monotonically and converges
/// quadratically. The start `min((3 inv)^(1/3), atan(inv + pi/2))` is right of
/// the root because `inv(alpha) > alpha^3/3` and `tan(alpha) = inv + alpha <
/// inv + pi/2`. Iteration stops when a step changes alpha by less than
/// `1e-15` rad (relative), or after 60 steps (never reached in practice: from
/// this start, 3 to 8 steps reach machine precision over 0..85 deg).
///
/// Errors for a negative or non-finite `inv`.
pub fn inverse_involute(inv: f64) -> Result<f64, GeometryError> {
    if !(inv.is_finite() && inv >= 0.0) {
        return Err(GeometryError::OutOfRange {
            quantity: "involute function value inv(alpha)",
            value: inv,
            unit: "",
            allowed: "[0, inf)",
            excess: if inv.is_nan() { f64::NAN } else { -inv },
        });
    }
    if inv == 0.0 {
        return Ok(0.0);
    }
    let mut alpha = (3.0 * inv).cbrt().min((inv + FRAC_PI_2).atan());
    for _ in 0..60 {
        let t = alpha.tan();
        let step = (t - alpha - inv) / (t * t);
        alpha -= step;
        if step.abs() <= 1e-15 * alpha.abs() {
            break;
        }
    }
    Ok(alpha)
}

/// Derive the pair geometry and check that the pair can run.
///
/// Working transverse pressure angle (ISO 21771, 5.x):
/// * given `a`: `cos(alpha_wt) = a_ref cos(alpha_t) / a`;
/// * `a = None`, `x_1 + x_2 = 0`: `a = a_ref`, `alpha_wt = alpha_t`;
/// * `a = None`, `x_1 + x_2 != 0`: zero-backlash meshing,
///   `inv(alpha_wt) = inv(alpha_t) + 2 tan(alpha_n) (x_1 + x_2) / (z_1 + z_2)`,
///   `a = a_ref cos(alpha_t) / cos(alpha_wt)`.
///
/// A given centre distance is not checked against the profile shifts: any
/// difference from the zero-backlash value is backlash (or, if smaller, a
/// jammed mesh), which other parts of heligear model.
///
/// Tip radii are `r + m_n (h_a* + x)` whatever the centre distance: no tip
/// shortening is applied (for shifted pairs the tip clearance is then smaller
/// than `(h_f* - h_a*) m_n`; give shortened tips through `addendum_coefficient`).
///
/// Checks, in this order (each an error):
/// 1. `m_n > 0`, `b > 0`, `z >= 5` (each member), `alpha_n` in (0, 45 deg),
///    `beta` in [0, 45 deg], `h_a* > 0`, `h_f* > 0`, `x` finite, `a > 0`;
/// 2. `a > r_b1 + r_b2` (otherwise no `alpha_wt`), root radii positive;
/// 3. undercut: `z >= z_min = 2 (h_a* - x) cos(beta) / sin^2(alpha_t)`, the
///    limit for generation by the basic rack in the transverse section (the
///    rack's involute-generating height is taken as `h_a* m_n`, as in the
///    textbook limit `z_min = 2 / sin^2(alpha)` = 17.1 for 20 deg spur gears);
/// 4. tip thickness `s_at = d_a (s_t / d + inv(alpha_t) - inv(alpha_at)) > 0`,
///    `s_t = m_t (pi/2 + 2 x tan(alpha_n))`, `cos(alpha_at) = r_b / r_a`
///    (ISO 21771);
/// 5. no tip interference: `sqrt(r_a^2 - r_b^2) <= a sin(alpha_wt)` for each
///    member (its contact path ends at or before the mating base tangent point);
/// 6. `eps_a >= 1`.
pub fn derive(pair: &PairGeometry) -> Result<DerivedGeometry, GeometryError> {
    let deg = 180.0 / PI;
    let mn = pair.normal_module;
    positive("normal module m_n", mn, 1e3, "mm")?;
    positive("face width b", pair.face_width, 1e3, "mm")?;
    for (i, &z) in pair.teeth.iter().enumerate() {
        if z < MIN_TEETH {
            return Err(GeometryError::TooFewTeeth {
                member: MEMBER[i],
                teeth: z,
                minimum: MIN_TEETH,
            });
        }
    }
    in_range(
        "normal pressure angle alpha_n",
        pair.normal_pressure_angle * deg,
        "deg",
        0.0,
        true,
        45.0,
        true,
        "(0, 45)",
    )?;
    in_range(
        "helix angle beta",
        pair.helix_angle * deg,
        "deg",
        0.0,
        false,
        45.0,
        false,
        "[0, 45]",
    )?;
    for i in 0..2 {
        positive(
            "addendum coefficient h_a*",
            pair.addendum_coefficient[i],
            1.0,
            "",
        )?;
        positive(
            "dedendum coefficient h_f*",
            pair.dedendum_coefficient[i],
            1.0,
            "",
        )?;
        if !pair.profile_shift[i].is_finite() {
            return Err(GeometryError::OutOfRange {
                quantity: "profile shift coefficient x",
                value: pair.profile_shift[i],
                unit: "",
                allowed: "(-inf, inf)",
                excess: f64::NAN,
            });
        }
    }
    if let Some(a) = pair.centre_distance {
        positive("centre distance a", a, 1e3, "mm")?;
    }

    let an = pair.normal_pressure_angle;
    let beta = pair.helix_angle;
    let z = pair.teeth.map(f64::from);
    let x = pair.profile_shift;
    let ha = pair.addendum_coefficient;
    let hf = pair.dedendum_coefficient;

    // ISO 21771: transverse quantities of a helical gear.
    let mt = mn / beta.cos();
    let at = (an.tan() / beta.cos()).atan();
    let beta_b = (beta.tan() * at.cos()).atan();
    let r = [mt * z[0] / 2.0, mt * z[1] / 2.0];
    let rb = [r[0] * at.cos(), r[1] * at.cos()];
    let a_ref = r[0] + r[1];

    // Working pressure angle and centre distance (ISO 21771).
    let x_sum = x[0] + x[1];
    let (a, awt) = match pair.centre_distance {
        Some(a) => {
            if a <= rb[0] + rb[1] {
                return Err(GeometryError::CentreDistanceTooSmall {
                    centre_distance_mm: a * 1e3,
                    base_radii_sum_mm: (rb[0] + rb[1]) * 1e3,
                });
            }
            (a, (a_ref * at.cos() / a).acos())
        }
        None if x_sum == 0.0 => (a_ref, at),
        None => {
            let inv_wt = involute(at) + 2.0 * an.tan() * x_sum / (z[0] + z[1]);
            let awt = inverse_involute(inv_wt)?;
            (a_ref * at.cos() / awt.cos(), awt)
        }
    };

    let ra = [r[0] + mn * (ha[0] + x[0]), r[1] + mn * (ha[1] + x[1])];
    let rf = [r[0] - mn * (hf[0] - x[0]), r[1] - mn * (hf[1] - x[1])];
    for (i, &rfi) in rf.iter().enumerate() {
        positive(
            if i == 0 {
                "pinion root radius r_f"
            } else {
                "gear root radius r_f"
            },
            rfi,
            1e3,
            "mm",
        )?;
    }

    // Undercut limit for generation by the basic rack, transverse section:
    // (h_a* - x) m_n <= r sin^2(alpha_t)  <=>  z >= 2 (h_a* - x) cos(beta) / sin^2(alpha_t).
    for i in 0..2 {
        let z_min = 2.0 * (ha[i] - x[i]) * beta.cos() / at.sin().powi(2);
        if z[i] < z_min {
            return Err(GeometryError::Undercut {
                member: MEMBER[i],
                teeth: pair.teeth[i],
                minimum_teeth: z_min,
            });
        }
    }

    // Transverse tooth thickness on the tip circle (ISO 21771).
    let mut s_at = [0.0; 2];
    for i in 0..2 {
        let s_t_over_d = (FRAC_PI_2 + 2.0 * x[i] * an.tan()) / z[i];
        let a_at = (rb[i] / ra[i]).acos();
        s_at[i] = 2.0 * ra[i] * (s_t_over_d + involute(at) - involute(a_at));
        if s_at[i] <= 0.0 {
            return Err(GeometryError::PointedTooth {
                member: MEMBER[i],
                tip_thickness_mm: s_at[i] * 1e3,
            });
        }
    }

    // Path of contact: from each tip circle to the member's own base tangent
    // point; the tangent points are a sin(alpha_wt) apart.
    let reach = [
        (ra[0] * ra[0] - rb[0] * rb[0]).sqrt(),
        (ra[1] * ra[1] - rb[1] * rb[1]).sqrt(),
    ];
    let t1t2 = a * awt.sin();
    for i in 0..2 {
        if reach[i] > t1t2 {
            return Err(GeometryError::TipInterference {
                member: MEMBER[i],
                tip_reach_mm: reach[i] * 1e3,
                limit_mm: t1t2 * 1e3,
            });
        }
    }

    let p_bt = PI * mn * at.cos() / beta.cos();
    let g_a = reach[0] + reach[1] - t1t2;
    let eps_a = g_a / p_bt;
    let eps_b = pair.face_width * beta.sin() / (PI * mn);
    if eps_a.is_nan() || eps_a < 1.0 {
        return Err(GeometryError::ContactRatioBelowOne { eps_a });
    }

    Ok(DerivedGeometry {
        transverse_module: mt,
        transverse_pressure_angle: at,
        working_transverse_pressure_angle: awt,
        base_helix_angle: beta_b,
        reference_centre_distance: a_ref,
        centre_distance: a,
        reference_radii: r,
        base_radii: rb,
        working_pitch_radii: [rb[0] / awt.cos(), rb[1] / awt.cos()],
        tip_radii: ra,
        root_radii: rf,
        tip_tooth_thickness: s_at,
        transverse_base_pitch: p_bt,
        length_of_path_of_contact: g_a,
        transverse_contact_ratio: eps_a,
        overlap_ratio: eps_b,
        total_contact_ratio: eps_a + eps_b,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEG: f64 = PI / 180.0;

    /// The baseline pair (docs/model/09-baseline-and-validation.md).
    fn baseline() -> PairGeometry {
        PairGeometry::new(3e-3, [25, 40], 20.0 * DEG, 15.0 * DEG, 40e-3)
    }

    fn close(got: f64, want: f64, tol: f64) {
        assert!((got - want).abs() <= tol, "got {got}, want {want} +- {tol}");
    }

    #[test]
    fn baseline_matches_model_section_8() {
        let g = derive(&baseline()).unwrap();
        // The baseline table (docs, chapter 9): 20.647 deg, 14.076 deg (3 decimals, so +-5e-4 deg).
        close(g.transverse_pressure_angle / DEG, 20.647, 5e-4);
        close(g.base_helix_angle / DEG, 14.076, 5e-4);
        // The baseline table (docs, chapter 9) lumped values, 7 digits: 14.07610 deg.
        close(g.base_helix_angle / DEG, 14.07610, 5e-6);
        // Base radii: table 36.329 / 58.127 mm; lumped 36.32931 / 58.12690 mm.
        close(g.base_radii[0] * 1e3, 36.329, 5e-4);
        close(g.base_radii[1] * 1e3, 58.127, 5e-4);
        close(g.base_radii[0] * 1e3, 36.32931, 5e-6);
        close(g.base_radii[1] * 1e3, 58.12690, 5e-6);
        // Contact ratios: table 1.5857 / 1.0985, lumped 1.585717 / 1.098462.
        close(g.transverse_contact_ratio, 1.5857, 5e-5);
        close(g.overlap_ratio, 1.0985, 5e-5);
        close(g.transverse_contact_ratio, 1.585717, 5e-7);
        close(g.overlap_ratio, 1.098462, 5e-7);
        close(
            g.total_contact_ratio,
            g.transverse_contact_ratio + g.overlap_ratio,
            1e-15,
        );
        // Standard centre distance m_n (z1+z2)/(2 cos 15 deg) = 3*65/(2*0.9659258)
        // = 100.9394 mm by hand; working angle equals transverse angle.
        close(g.centre_distance * 1e3, 100.9394, 1e-4);
        close(
            g.working_transverse_pressure_angle,
            g.transverse_pressure_angle,
            1e-15,
        );
        // Pinion reference diameter 77.65 mm (docs, chapter 9, ISO 1328 row).
        close(2.0 * g.reference_radii[0] * 1e3, 77.65, 5e-3);
        // Tip/root radii by hand: r_a = r + 3 mm, r_f = r - 3.75 mm.
        close(g.tip_radii[0] - g.reference_radii[0], 3e-3, 1e-15);
        close(g.reference_radii[1] - g.root_radii[1], 3.75e-3, 1e-15);
        // Path of contact = eps_a * p_bt by definition.
        close(
            g.length_of_path_of_contact,
            g.transverse_contact_ratio * g.transverse_base_pitch,
            1e-15,
        );
    }

    #[test]
    fn involute_and_inverse() {
        // Involute table (e.g. Maitra, Handbook of Gear Design, table of inv):
        // inv 20 deg = 0.014904, inv 25 deg = 0.029975 (6 decimals).
        close(involute(20.0 * DEG), 0.014904, 5e-7);
        close(involute(25.0 * DEG), 0.029975, 5e-7);
        // Round trip to machine precision from 0.01 to 85 deg.
        for k in 1..=850 {
            let alpha = f64::from(k) * 0.1 * DEG;
            let back = inverse_involute(involute(alpha)).unwrap();
            close(back, alpha, 1e-13);
        }
        assert_eq!(inverse_involute(0.0).unwrap(), 0.0);
        assert!(inverse_involute(-1e-3).is_err());
        assert!(inverse_involute(f64::NAN).is_err());
    }

    #[test]
    fn spur_contact_ratio_textbook() {
        // Shigley's Mechanical Engineering Design (Budynas & Nisbett), Example
        // 13-1 uses a 16T pinion and 40T gear, P = 2 teeth/in (m = 12.7 mm),
        // 20 deg full depth. Its 16T pinion is below the 17.1-tooth rack
        // undercut limit, which `derive` rejects, so it is checked as such:
        let shigley = PairGeometry::new(12.7e-3, [16, 40], 20.0 * DEG, 0.0, 50e-3);
        assert!(matches!(
            derive(&shigley),
            Err(GeometryError::Undercut { teeth: 16, .. })
        ));
        // Same data with a 20T pinion; independent hand calculation (inches):
        // r_1 = 5, r_2 = 10, C = 15, r_b = 4.69846, 9.39693; r_a = 5.5, 10.5;
        // sqrt(5.5^2 - 4.69846^2) = 2.85910, sqrt(10.5^2 - 9.39693^2) = 4.68485,
        // C sin 20 = 5.13030  =>  path 2.41365 in, p_b = (pi/2) cos 20 = 1.47607 in,
        // m_c = 1.63518 (hand arithmetic to 6 digits, hence +-2e-5).
        let pair = PairGeometry::new(12.7e-3, [20, 40], 20.0 * DEG, 0.0, 50e-3);
        let g = derive(&pair).unwrap();
        close(g.length_of_path_of_contact / 25.4e-3, 2.41365, 2e-5);
        close(g.transverse_contact_ratio, 1.63518, 2e-5);
        assert_eq!(g.overlap_ratio, 0.0);
    }

    #[test]
    fn shifted_pair_with_given_centre_distance() {
        // Spur, m = 2 mm, z = 20/30, x = +0.3/+0.2, a = 51 mm (a_ref = 50 mm).
        // Hand: cos(alpha_w) = 50 cos 20 / 51 = 46.98463/51 = 0.921267
        // => alpha_w = 22.8879 deg (acos by hand/calculator, +-1e-4 deg).
        let mut pair = PairGeometry::new(2e-3, [20, 30], 20.0 * DEG, 0.0, 20e-3);
        pair.profile_shift = [0.3, 0.2];
        pair.centre_distance = Some(51e-3);
        let g = derive(&pair).unwrap();
        close(g.working_transverse_pressure_angle / DEG, 22.8879, 1e-4);
        close(g.centre_distance, 51e-3, 1e-15);
    }

    #[test]
    fn shifted_pair_zero_backlash_centre_distance() {
        // Same pair, centre distance from the involute function. Hand:
        // inv(alpha_w) = inv 20 + 2 tan 20 (0.5)/50 = 0.0149044 + 0.0072794
        // = 0.0221838. Involute tables: inv 22.7 deg = 0.0221193,
        // inv 22.8 deg = 0.0224262; linear interpolation 22.7 + 0.1*645/3069
        // = 22.7210 deg (interpolation error about 1e-4 deg, hence +-2e-4).
        // a = 50 cos 20 / cos(22.7210 deg) = 46.98463/0.922395 = 50.9376 mm.
        let mut pair = PairGeometry::new(2e-3, [20, 30], 20.0 * DEG, 0.0, 20e-3);
        pair.profile_shift = [0.3, 0.2];
        let g = derive(&pair).unwrap();
        close(g.working_transverse_pressure_angle / DEG, 22.7210, 2e-4);
        close(g.centre_distance * 1e3, 50.9376, 5e-4);
        // Feeding that centre distance back gives the same angle (cos relation).
        pair.centre_distance = Some(g.centre_distance);
        let h = derive(&pair).unwrap();
        close(
            h.working_transverse_pressure_angle,
            g.working_transverse_pressure_angle,
            1e-12,
        );
    }

    #[test]
    fn rejects_contact_ratio_below_one() {
        // Stub teeth h_a* = 0.5 halve the path of contact: eps_a ~ 0.8.
        let mut pair = baseline();
        pair.addendum_coefficient = [0.5, 0.5];
        let err = derive(&pair).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, GeometryError::ContactRatioBelowOne { eps_a } if eps_a < 1.0));
        assert!(msg.contains("transverse contact ratio eps_a = 0."), "{msg}");
        assert!(msg.contains("is below 1 (short by 0."), "{msg}");
        assert!(msg.contains("cannot mesh continuously"), "{msg}");
    }

    #[test]
    fn rejects_pointed_tooth() {
        // Spur z = 10, x = +1.0: hand, r = 5m, r_b = 4.69846m, r_a = 7m,
        // alpha_a = acos(0.671209) = 47.840 deg, inv = 0.269420;
        // s_a/d_a = (pi/2 + 2 tan 20)/10 + 0.014904 - 0.269420 = -0.024642 < 0.
        let mut pair = PairGeometry::new(2e-3, [10, 40], 20.0 * DEG, 0.0, 20e-3);
        pair.profile_shift = [1.0, -1.0];
        let err = derive(&pair).unwrap_err();
        let msg = err.to_string();
        assert!(
            matches!(err, GeometryError::PointedTooth { member: "pinion", tip_thickness_mm } if tip_thickness_mm < 0.0),
            "{msg}"
        );
        // -0.024642 * d_a (28 mm) = -0.6900 mm.
        assert!(
            msg.contains("pinion transverse tip tooth thickness s_at = -0.690"),
            "{msg}"
        );
        assert!(msg.contains("pointed"), "{msg}");
    }

    #[test]
    fn rejects_undercut() {
        // Spur 20 deg, x = 0: z_min = 2/sin^2 20 = 17.097 (textbook value 17).
        let pair = PairGeometry::new(2e-3, [12, 40], 20.0 * DEG, 0.0, 20e-3);
        let err = derive(&pair).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("pinion is undercut: z = 12"), "{msg}");
        assert!(
            msg.contains("z_min = 2 (h_a* - x) cos(beta) / sin^2(alpha_t) = 17.097"),
            "{msg}"
        );
        assert!(msg.contains("short by 5.097 teeth"), "{msg}");
        // z = 18 passes the limit.
        let ok = PairGeometry::new(2e-3, [18, 40], 20.0 * DEG, 0.0, 20e-3);
        assert!(derive(&ok).is_ok());
    }

    #[test]
    fn rejects_tip_interference() {
        // Spur 18/200, gear with long addendum h_a* = 1.4. Hand: r_b1 = 16.914 mm
        // (m = 2), a sin 20 = 218*0.34202 = 74.560 mm, r_a2 = 202.8, r_b2 = 187.939,
        // sqrt(r_a2^2 - r_b2^2) = 76.203 mm > 74.560 mm: interference by 1.643 mm.
        let mut pair = PairGeometry::new(2e-3, [18, 200], 20.0 * DEG, 0.0, 20e-3);
        pair.addendum_coefficient = [1.0, 1.4];
        let err = derive(&pair).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("gear tip interferes"), "{msg}");
        assert!(msg.contains("= 76.203"), "{msg}");
        assert!(msg.contains("a sin(alpha_wt) = 74.56"), "{msg}");
        assert!(msg.contains("by 1.64"), "{msg}");
    }

    #[test]
    fn rejects_bad_inputs_naming_them() {
        let mut p = baseline();
        p.normal_module = 0.0;
        assert!(derive(&p)
            .unwrap_err()
            .to_string()
            .contains("normal module m_n = 0 mm"));
        let mut p = baseline();
        p.face_width = -1e-3;
        assert!(derive(&p)
            .unwrap_err()
            .to_string()
            .contains("face width b = -1 mm"));
        let mut p = baseline();
        p.teeth = [25, 4];
        let msg = derive(&p).unwrap_err().to_string();
        assert!(
            msg.contains("gear tooth count z = 4 is below the minimum of 5 (short by 1)"),
            "{msg}"
        );
        let mut p = baseline();
        p.normal_pressure_angle = 45.0 * DEG;
        let msg = derive(&p).unwrap_err().to_string();
        assert!(msg.contains("normal pressure angle alpha_n"), "{msg}");
        assert!(msg.contains("(0, 45)"), "{msg}");
        let mut p = baseline();
        p.helix_angle = 46.0 * DEG;
        let msg = derive(&p).unwrap_err().to_string();
        assert!(msg.contains("helix angle beta = 46"), "{msg}");
        assert!(msg.contains("[0, 45] deg (off by 1"), "{msg}");
        // 45 deg helix is inside [0, 45].
        let mut p = baseline();
        p.helix_angle = 45.0 * DEG;
        assert!(derive(&p).is_ok());
        let mut p = baseline();
        p.centre_distance = Some(90e-3);
        let msg = derive(&p).unwrap_err().to_string();
        assert!(msg.contains("centre distance a = 90.0000 mm"), "{msg}");
    }
}
