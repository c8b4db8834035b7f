//! Inputs the model takes but where its results mean little: each is a
//! [`Warning`] that names its key, printed by the fronts and kept in
//! `run.json`, not a refusal (the case is valid, if unusual).

use crate::params::GearPair;
use crate::study::config::check::plain;
use crate::study::config::raw::RawConfig;
use crate::study::Warning;

/// Speed along the line of action beyond which no gear runs, m/s: the
/// fastest turbo gears reach some 150 m/s at the pitch line. Beyond it the
/// model's lumped, rigid-blank mesh (no centrifugal growth, windage or
/// lubricant film) describes no real gearbox.
pub const MAX_PLAUSIBLE_LINE_SPEED_M_S: f64 = 150.0;

/// Helix angles below this, deg, are rare enough that one whose value is a
/// usual helix angle in radians was likely given in radians.
const SMALL_HELIX_DEG: f64 = 1.0;

/// Static mesh deflection below which the load barely holds the teeth
/// together, m: 1 nm, a thousandth of a fine gear's pitch error (the
/// baseline's 200 N m give 7.7 um). Below it the response is the backlash's
/// impacts, and every measure taken relative to the static load (`K_v`, the
/// dynamic factor) grows without bound.
pub const MIN_PLAUSIBLE_STATIC_DEFLECTION_M: f64 = 1e-9;

/// The warnings of one resolved case.
pub(crate) fn warnings(raw: &RawConfig, pair: &GearPair) -> Vec<Warning> {
    let mut out = Vec::new();
    let line_speed = pair.pinion_speed_rpm * std::f64::consts::TAU / 60.0 * pair.pinion.base_radius;
    if line_speed > MAX_PLAUSIBLE_LINE_SPEED_M_S {
        out.push(Warning {
            key: "operating.speed_rpm".into(),
            message: format!(
                "{} rpm moves the teeth along the line of action at {} m/s, beyond the {} m/s of the fastest turbo gears; the model has no centrifugal growth, windage or lubricant film, and its results there describe no real gearbox",
                plain(pair.pinion_speed_rpm),
                plain(line_speed.round()),
                plain(MAX_PLAUSIBLE_LINE_SPEED_M_S)
            ),
        });
    }
    let deflection = pair.pinion_torque
        / (pair.pinion.base_radius * pair.base_helix_angle.cos())
        / pair.excitation.mesh_stiffness.mean;
    if deflection.abs() < MIN_PLAUSIBLE_STATIC_DEFLECTION_M {
        out.push(Warning {
            key: "operating.pinion_torque_nm".into(),
            message: format!(
                "{} N m deflects the mesh statically by {:.3e} m, below 1 nm: the load barely holds the teeth together, the response is the backlash's impacts, and K_v and the other ratios to the static load grow without bound; check the unit (N m)",
                plain(pair.pinion_torque),
                deflection
            ),
        });
    }
    let helix = [
        (
            "geometry.helix_angle_deg",
            raw.geometry.as_ref().map(|g| g.helix_angle_deg),
        ),
        ("mesh.base_helix_angle_deg", raw.mesh.base_helix_angle_deg),
    ];
    for (key, deg) in helix {
        let Some(deg) = deg else { continue };
        let as_radians = deg.to_degrees();
        if deg > 0.0 && deg < SMALL_HELIX_DEG && (5.0..=45.0).contains(&as_radians) {
            out.push(Warning {
                key: key.into(),
                message: format!(
                    "a helix angle of {} deg is almost a spur gear; did you give radians? {} rad is {} deg",
                    plain(deg),
                    plain(deg),
                    plain((as_radians * 100.0).round() / 100.0)
                ),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::study::config::Config;

    fn baseline(sets: &[&str]) -> Result<crate::Study, String> {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/baseline.toml");
        let mut c = Config::from_path(std::path::Path::new(path)).unwrap();
        for s in sets {
            c.set_assignment(s).map_err(|e| e.to_string())?;
        }
        c.set_assignment("sweep.pitch_error.scale=[1]").unwrap();
        c.study_noting_step_guard().map_err(|e| e.to_string())
    }

    #[test]
    fn the_baseline_has_no_warnings() {
        assert!(baseline(&[]).unwrap().warnings().is_empty());
    }

    #[test]
    fn a_speed_no_gear_runs_at_warns_on_its_key() {
        // r_bp = 36.4 mm: 150,000 rpm is 571 m/s along the line of action.
        let s = baseline(&["operating.speed_rpm=150000"]).unwrap();
        let w = s.warnings();
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].key, "operating.speed_rpm");
        assert!(
            w[0].message
                .starts_with("150000 rpm moves the teeth along the line of action at 571 m/s"),
            "{}",
            w[0].message
        );
        // 30,000 rpm (114 m/s) is a turbo gear's speed: no warning.
        assert!(baseline(&["operating.speed_rpm=30000"])
            .unwrap()
            .warnings()
            .is_empty());
    }

    #[test]
    fn a_torque_that_barely_loads_the_mesh_warns_on_its_key() {
        let s = baseline(&["operating.pinion_torque_nm=1e-300"]).unwrap();
        let w = s.warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].key, "operating.pinion_torque_nm");
        assert!(w[0].message.contains("below 1 nm"), "{}", w[0].message);
        // 1 N m (0.04 um) is light, but it loads the mesh: no warning.
        assert!(baseline(&["operating.pinion_torque_nm=1"])
            .unwrap()
            .warnings()
            .is_empty());
    }

    #[test]
    fn a_helix_angle_in_radians_is_named() {
        let s = baseline(&["geometry.helix_angle_deg=0.26"]).unwrap();
        let w = s.warnings();
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].key, "geometry.helix_angle_deg");
        assert!(
            w[0].message
                .contains("did you give radians? 0.26 rad is 14.9 deg"),
            "{}",
            w[0].message
        );
        // A spur pair and a small but deliberate angle are not.
        assert!(baseline(&["geometry.helix_angle_deg=0"])
            .unwrap()
            .warnings()
            .is_empty());
        assert!(baseline(&["geometry.helix_angle_deg=0.05"])
            .unwrap()
            .warnings()
            .is_empty());
    }

    #[test]
    fn lengths_given_in_metres_are_refused_on_their_key() {
        let e = baseline(&["geometry.face_width_mm=0.04"]).unwrap_err();
        assert!(
            e.contains("geometry.face_width_mm: below the smallest face width of a gear that is made (0.5 mm); did you give metres? 0.04 m is 40 mm, got 0.04"),
            "{e}"
        );
        let e = baseline(&["geometry.normal_module_mm=0.003"]).unwrap_err();
        assert!(
            e.contains("geometry.normal_module_mm: below the smallest module")
                && e.contains("0.003 m is 3 mm"),
            "{e}"
        );
        // Too small to be metres either: no such advice.
        let e = baseline(&["geometry.normal_module_mm=0.00001"]).unwrap_err();
        assert!(
            e.contains("geometry.normal_module_mm") && !e.contains("metres"),
            "{e}"
        );
    }
}
