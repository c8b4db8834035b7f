//! ISO 6336-1 method B mean mesh stiffness (docs/model/05-standards.md).
//!
//! ISO 6336-1:2006 clause 9 (tooth stiffness parameters `c'` and `c_gamma`),
//! method B, for steel/steel external gears. The standard works in mm and
//! N/(mm um); this module does too internally and returns `k_m` in N/m.

use super::involute::{derive, PairGeometry};
use super::{in_range, positive, GeometryError};

/// Correction factor `C_M = 0.8` (ISO 6336-1, method B: theoretical to
/// measured stiffness of solid disc gears).
pub const CORRECTION_FACTOR_CM: f64 = 0.8;

/// Web and rim of a webbed (or rim-and-web) gear blank, for the gear blank
/// factor `C_R`. ISO gives `C_R` for the pair as mean values for mating gears
/// of similar construction; give the dimensions of the more flexible member.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WebbedBlank {
    /// Web thickness `b_s`, m.
    pub web_thickness: f64,
    /// Rim thickness `s_R` (tooth root circle to the rim bore), m.
    pub rim_thickness: f64,
}

/// Load and blank inputs of the ISO 6336-1 stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessInputs {
    /// Nominal pinion torque `T_p`, N m (positive).
    pub pinion_torque: f64,
    /// Application factor `K_A` (ISO 6336-1, >= 1), default 1.
    pub application_factor: f64,
    /// `None`: solid disc blanks, `C_R = 1`. `Some`: webbed blank, `C_R` from
    /// [`gear_blank_factor`].
    pub web: Option<WebbedBlank>,
}

impl StiffnessInputs {
    /// Solid blanks and `K_A = 1` for the given pinion torque (N m).
    pub fn new(pinion_torque: f64) -> Self {
        Self {
            pinion_torque,
            application_factor: 1.0,
            web: None,
        }
    }
}

/// ISO 6336-1 method B stiffness with every intermediate.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MeshStiffness {
    /// Virtual tooth counts `z_n = z / (cos^2(beta_b) cos(beta))`, `[pinion, gear]`.
    pub virtual_teeth: [f64; 2],
    /// Minimum flexibility of a tooth pair `q'`, mm um/N.
    pub q_prime: f64,
    /// Theoretical single stiffness `c'_th = 1/q'`, N/(mm um).
    pub theoretical_single_stiffness: f64,
    /// Correction factor `C_M` (0.8).
    pub correction_factor: f64,
    /// Gear blank factor `C_R`.
    pub gear_blank_factor: f64,
    /// Basic rack factor `C_B`.
    pub basic_rack_factor: f64,
    /// Line load `F_t K_A / b`, N/mm, with `F_t = 2 T_p / d_1`.
    pub line_load: f64,
    /// Low line-load factor `(F_t K_A / b / 100)^0.25` below 100 N/mm, else 1.
    pub line_load_factor: f64,
    /// Single stiffness
    /// `c' = c'_th C_M C_R C_B cos(beta) * line_load_factor`, N/(mm um).
    pub single_stiffness: f64,
    /// Mesh stiffness `c_gamma_alpha = c' (0.75 eps_a + 0.25)`, N/(mm um).
    pub mesh_stiffness: f64,
    /// Mean mesh stiffness `k_m = c_gamma_alpha b`, N/m.
    pub mean_mesh_stiffness: f64,
}

/// Gear blank factor `C_R` (ISO 6336-1, method B).
///
/// Solid blanks (`None`): 1. Webbed: `C_R = 1 + ln(b_s/b) / (5 e^(s_R/(5 m_n)))`
/// with the standard's bounds: `b_s/b` below 0.2 is taken as 0.2 and above 1.2
/// as 1.2; `s_R/m_n` below 1 is taken as 1. Lengths in m. Errors for
/// non-positive inputs.
pub fn gear_blank_factor(
    web: Option<&WebbedBlank>,
    face_width: f64,
    normal_module: f64,
) -> Result<f64, GeometryError> {
    let Some(w) = web else { return Ok(1.0) };
    positive("web thickness b_s", w.web_thickness, 1e3, "mm")?;
    positive("rim thickness s_R", w.rim_thickness, 1e3, "mm")?;
    positive("face width b", face_width, 1e3, "mm")?;
    positive("normal module m_n", normal_module, 1e3, "mm")?;
    let bs_b = (w.web_thickness / face_width).clamp(0.2, 1.2);
    let sr_mn = (w.rim_thickness / normal_module).max(1.0);
    Ok(1.0 + bs_b.ln() / (5.0 * (sr_mn / 5.0).exp()))
}

/// Basic rack factor `C_B = [1 + 0.5 (1.2 - h_fP/m_n)] [1 - 0.02 (20 deg - alpha_n)]`
/// (ISO 6336-1, method B), `alpha_n` in rad (converted to degrees inside),
/// `h_fP/m_n` the basic rack dedendum coefficient.
pub fn basic_rack_factor(dedendum_coefficient: f64, normal_pressure_angle: f64) -> f64 {
    (1.0 + 0.5 * (1.2 - dedendum_coefficient))
        * (1.0 - 0.02 * (20.0 - normal_pressure_angle.to_degrees()))
}

/// ISO 6336-1 method B mean mesh stiffness of the pair (docs/model/05-standards.md).
///
/// `q' = 0.04723 + 0.15551/z_n1 + 0.25791/z_n2 - 0.00635 x_1 - 0.11654 x_1/z_n1
/// - 0.00193 x_2 - 0.24188 x_2/z_n2 + 0.00529 x_1^2 + 0.00182 x_2^2` (mm um/N).
/// When the two members have different `h_fP/m_n`, `C_B` is the mean of the
/// two members' factors (as ISO 6336-1:2019 does); equal racks give the documented
/// single `C_B`.
///
/// Checks (errors), beyond those of [`derive()`]:
/// * `x_1`, `x_2` and `x_1 + x_2` in [-0.5, 2.0], the range ISO states for the
///   `q'` formula;
/// * `beta <= 30 deg` and, for spur gears, `eps_a >= 1.2`: the range ISO states
///   for `c_gamma_alpha = c' (0.75 eps_a + 0.25)`;
/// * `T_p > 0`, `K_A >= 1` (ISO's application factors start at 1).
///
/// Not modelled: materials other than steel (ISO scales by `E/E_steel`).
pub fn mean_mesh_stiffness(
    pair: &PairGeometry,
    inputs: &StiffnessInputs,
) -> Result<MeshStiffness, GeometryError> {
    let g = derive(pair)?;
    positive("pinion torque T_p", inputs.pinion_torque, 1.0, "N m")?;
    in_range(
        "application factor K_A",
        inputs.application_factor,
        "",
        1.0,
        false,
        f64::INFINITY,
        true,
        "[1, inf)",
    )?;
    let x = pair.profile_shift;
    in_range(
        "pinion profile shift x_1 (ISO 6336-1 q' range)",
        x[0],
        "",
        -0.5,
        false,
        2.0,
        false,
        "[-0.5, 2.0]",
    )?;
    in_range(
        "gear profile shift x_2 (ISO 6336-1 q' range)",
        x[1],
        "",
        -0.5,
        false,
        2.0,
        false,
        "[-0.5, 2.0]",
    )?;
    in_range(
        "sum of profile shifts x_1 + x_2 (ISO 6336-1 q' range)",
        x[0] + x[1],
        "",
        -0.5,
        false,
        2.0,
        false,
        "[-0.5, 2.0]",
    )?;
    let beta = pair.helix_angle;
    in_range(
        "helix angle beta (ISO 6336-1 c_gamma_alpha range)",
        beta.to_degrees(),
        "deg",
        0.0,
        false,
        30.0,
        false,
        "[0, 30]",
    )?;
    let eps_a = g.transverse_contact_ratio;
    if beta == 0.0 {
        in_range(
            "spur transverse contact ratio eps_a (ISO 6336-1 c_gamma_alpha range)",
            eps_a,
            "",
            1.2,
            false,
            f64::INFINITY,
            true,
            "[1.2, inf)",
        )?;
    }

    // Virtual (normal-section) tooth counts.
    let cb2 = g.base_helix_angle.cos().powi(2);
    let zn = pair.teeth.map(|z| f64::from(z) / (cb2 * beta.cos()));
    let q = 0.04723 + 0.15551 / zn[0] + 0.25791 / zn[1]
        - 0.00635 * x[0]
        - 0.11654 * x[0] / zn[0]
        - 0.00193 * x[1]
        - 0.24188 * x[1] / zn[1]
        + 0.00529 * x[0] * x[0]
        + 0.00182 * x[1] * x[1];
    let c_th = 1.0 / q;
    let c_r = gear_blank_factor(inputs.web.as_ref(), pair.face_width, pair.normal_module)?;
    let an = pair.normal_pressure_angle;
    let c_b = 0.5
        * (basic_rack_factor(pair.dedendum_coefficient[0], an)
            + basic_rack_factor(pair.dedendum_coefficient[1], an));

    // Line load F_t K_A / b in N/mm, F_t = 2 T_p / d_1 at the reference circle.
    let d1 = 2.0 * g.reference_radii[0];
    let f_t = 2.0 * inputs.pinion_torque / d1;
    let line_load = f_t * inputs.application_factor / (pair.face_width * 1e3);
    let line_load_factor = if line_load < 100.0 {
        (line_load / 100.0).powf(0.25)
    } else {
        1.0
    };
    let c_prime = c_th * CORRECTION_FACTOR_CM * c_r * c_b * beta.cos() * line_load_factor;
    let c_gamma_alpha = c_prime * (0.75 * eps_a + 0.25);
    // N/(mm um) * b (mm) = N/um = 1e6 N/m.
    let k_m = c_gamma_alpha * pair.face_width * 1e3 * 1e6;
    Ok(MeshStiffness {
        virtual_teeth: zn,
        q_prime: q,
        theoretical_single_stiffness: c_th,
        correction_factor: CORRECTION_FACTOR_CM,
        gear_blank_factor: c_r,
        basic_rack_factor: c_b,
        line_load,
        line_load_factor,
        single_stiffness: c_prime,
        mesh_stiffness: c_gamma_alpha,
        mean_mesh_stiffness: k_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const DEG: f64 = PI / 180.0;

    fn baseline() -> PairGeometry {
        PairGeometry::new(3e-3, [25, 40], 20.0 * DEG, 15.0 * DEG, 40e-3)
    }

    fn close(got: f64, want: f64, tol: f64) {
        assert!((got - want).abs() <= tol, "got {got}, want {want} +- {tol}");
    }

    #[test]
    fn baseline_matches_model_section_8() {
        let s = mean_mesh_stiffness(&baseline(), &StiffnessInputs::new(200.0)).unwrap();
        // The baseline table (docs, chapter 9): z_n 27.51, 44.01 (2 decimals, +-5e-3).
        close(s.virtual_teeth[0], 27.51, 5e-3);
        close(s.virtual_teeth[1], 44.01, 5e-3);
        // c'_th 17.02, c' 12.83, c_gamma_alpha 18.46 N/(mm um) (+-5e-3).
        close(s.theoretical_single_stiffness, 17.02, 5e-3);
        close(s.single_stiffness, 12.83, 5e-3);
        close(s.mesh_stiffness, 18.46, 5e-3);
        // k_m 7.384e8 N/m; lumped 7.384006e8 (7 digits, +-50 N/m).
        close(s.mean_mesh_stiffness, 7.384e8, 5e4);
        close(s.mean_mesh_stiffness, 7.384006e8, 50.0);
        // Hand: C_B = [1 + 0.5 (1.2 - 1.25)] * 1 = 0.975; C_R = 1 (solid).
        close(s.basic_rack_factor, 0.975, 1e-15);
        assert_eq!(s.gear_blank_factor, 1.0);
        // Hand: F_t = 2*200/0.0776457 = 5151.60 N, /40 mm = 128.790 N/mm > 100:
        // no low-load reduction.
        close(s.line_load, 128.790, 5e-4);
        assert_eq!(s.line_load_factor, 1.0);
        close(s.q_prime * s.theoretical_single_stiffness, 1.0, 1e-15);
    }

    #[test]
    fn low_line_load_reduces_stiffness() {
        // T_p = 50 N m: line load 32.198 N/mm (a quarter of 128.790), factor
        // (0.32198)^0.25 = 0.75328 by hand; k_m scales by the same factor.
        let full = mean_mesh_stiffness(&baseline(), &StiffnessInputs::new(200.0)).unwrap();
        let low = mean_mesh_stiffness(&baseline(), &StiffnessInputs::new(50.0)).unwrap();
        close(low.line_load_factor, 0.75328, 1e-5);
        close(
            low.mean_mesh_stiffness / full.mean_mesh_stiffness,
            low.line_load_factor,
            1e-12,
        );
        // K_A = 4 restores 128.790 N/mm and the full stiffness.
        let mut ka = StiffnessInputs::new(50.0);
        ka.application_factor = 4.0;
        let s = mean_mesh_stiffness(&baseline(), &ka).unwrap();
        close(s.mean_mesh_stiffness, full.mean_mesh_stiffness, 1e-6);
    }

    #[test]
    fn blank_and_rack_factors() {
        // Hand: b_s/b = 0.5, s_R/m_n = 2.5: 1 + ln 0.5/(5 e^0.5) = 1 - 0.693147/8.243606
        // = 0.915917.
        let w = WebbedBlank {
            web_thickness: 20e-3,
            rim_thickness: 7.5e-3,
        };
        close(
            gear_blank_factor(Some(&w), 40e-3, 3e-3).unwrap(),
            0.915917,
            1e-6,
        );
        // Bounds: b_s/b = 0.1 -> 0.2 and s_R/m_n = 0.5 -> 1:
        // 1 + ln 0.2/(5 e^0.2) = 1 - 1.609438/6.107014 = 0.736461.
        let thin = WebbedBlank {
            web_thickness: 4e-3,
            rim_thickness: 1.5e-3,
        };
        close(
            gear_blank_factor(Some(&thin), 40e-3, 3e-3).unwrap(),
            0.736461,
            1e-6,
        );
        // b_s/b = 2 -> 1.2, s_R/m_n = 1: 1 + ln 1.2/(5 e^0.2) = 1.029854.
        let thick = WebbedBlank {
            web_thickness: 80e-3,
            rim_thickness: 3e-3,
        };
        close(
            gear_blank_factor(Some(&thick), 40e-3, 3e-3).unwrap(),
            1.029854,
            1e-6,
        );
        assert_eq!(gear_blank_factor(None, 40e-3, 3e-3).unwrap(), 1.0);
        // C_B at h_fP = 1.2 m_n, 20 deg is 1; at 1.4 m_n, 25 deg:
        // [1 - 0.1] [1 + 0.1] = 0.99.
        close(basic_rack_factor(1.2, 20.0 * DEG), 1.0, 1e-15);
        close(basic_rack_factor(1.4, 25.0 * DEG), 0.99, 1e-14);
        // Webbed baseline scales k_m by C_R exactly.
        let solid = mean_mesh_stiffness(&baseline(), &StiffnessInputs::new(200.0)).unwrap();
        let mut inp = StiffnessInputs::new(200.0);
        inp.web = Some(w);
        let webbed = mean_mesh_stiffness(&baseline(), &inp).unwrap();
        close(
            webbed.mean_mesh_stiffness / solid.mean_mesh_stiffness,
            0.915916,
            1e-6,
        );
    }

    #[test]
    fn rejects_outside_validity() {
        let mut p = baseline();
        p.profile_shift = [0.6, -0.6];
        let msg = mean_mesh_stiffness(&p, &StiffnessInputs::new(200.0))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("gear profile shift x_2 (ISO 6336-1 q' range) = -0.6"),
            "{msg}"
        );
        assert!(msg.contains("[-0.5, 2.0] (off by 0.1)"), "{msg}");
        let mut p = baseline();
        p.helix_angle = 35.0 * DEG;
        let msg = mean_mesh_stiffness(&p, &StiffnessInputs::new(200.0))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("[0, 30] deg"), "{msg}");
        let msg = mean_mesh_stiffness(&baseline(), &StiffnessInputs::new(0.0))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("pinion torque T_p = 0 N m"), "{msg}");
        let mut ka = StiffnessInputs::new(200.0);
        ka.application_factor = 0.9;
        assert!(mean_mesh_stiffness(&baseline(), &ka).is_err());
        // Spur 25/40 with stub teeth h_a* = 0.65: eps_a = 1.14 by hand.
        let mut spur = PairGeometry::new(3e-3, [25, 40], 20.0 * DEG, 0.0, 40e-3);
        spur.addendum_coefficient = [0.65, 0.65];
        let eps = derive(&spur).unwrap().transverse_contact_ratio;
        assert!(eps < 1.2 && eps > 1.0, "{eps}");
        let msg = mean_mesh_stiffness(&spur, &StiffnessInputs::new(200.0))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("spur transverse contact ratio eps_a"), "{msg}");
    }
}
