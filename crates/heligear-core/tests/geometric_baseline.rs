//! The geometric baseline resolves to the values of docs/model/09-baseline-and-validation.md, and
//! the step-size guard.

use crate::common::rel;
use heligear_core::{Case, CaseReport, Config, ConfigError};

/// The base case of the geometric baseline with overrides, and its report.
fn geometric(overrides: &[(&str, &str)]) -> Result<(Case, CaseReport), ConfigError> {
    let text = include_str!("../../../configs/baseline.toml");
    let mut config = Config::from_toml_str(text, "baseline.toml").unwrap();
    let mut table = config.table().clone();
    table.remove("sweep");
    config = Config::from_table(table, "baseline.toml");
    for (k, v) in overrides {
        config.set(k, v).unwrap();
    }
    let study = config.study()?;
    Ok((study.case(0).into_owned(), study.report(0).into_owned()))
}

#[test]
fn geometric_baseline_gives_every_derived_value_of_model_section_8() {
    let (case, report) = geometric(&[]).unwrap();
    let p = &case.pair;
    let g = report.geometry.as_ref().unwrap();
    // Seven-digit lumped values of docs/model/09-baseline-and-validation.md: the match is to half
    // a unit of the seventh digit (relative 5e-7 or tighter).
    let checks = [
        ("m_p", p.pinion.mass, 1.486807),
        ("m_g", p.gear.mass, 3.806225),
        ("I_p", p.pinion.polar_inertia, 1.120468e-3),
        ("I_g", p.gear.polar_inertia, 7.343100e-3),
        ("r_bp", p.pinion.base_radius * 1e3, 36.32931),
        ("r_bg", p.gear.base_radius * 1e3, 58.12690),
        ("beta_b", p.base_helix_angle.to_degrees(), 14.07610),
        ("m_e", p.equivalent_mass(), 0.6104851),
        ("k_m", p.excitation.mesh_stiffness.mean, 7.384006e8),
        ("eps_a", g.derived.transverse_contact_ratio, 1.585717),
        ("eps_b", g.derived.overlap_ratio, 1.098462),
    ];
    for (name, got, want) in checks {
        assert!(
            (got - want).abs() <= 0.5 * 10f64.powi(want.abs().log10().floor() as i32 - 6),
            "{name}: {got} vs {want}"
        );
    }
    // F_m = T_p / r_bp: the documented 5505.197 N is 200 N m over the rounded
    // 36.32931 mm (5505.1966); with the unrounded radius it is 5505.1963.
    assert!((p.mean_mesh_force() - 5505.197).abs() < 1e-3);
    // Four-digit values of the table.
    assert!((g.derived.transverse_pressure_angle.to_degrees() - 20.647).abs() < 5e-4);
    assert!(
        (g.iso6336.virtual_teeth[0] - 27.51).abs() < 5e-3
            && (g.iso6336.virtual_teeth[1] - 44.01).abs() < 5e-3
    );
    assert!((g.iso6336.theoretical_single_stiffness - 17.02).abs() < 5e-3);
    assert!((g.iso6336.single_stiffness - 12.83).abs() < 5e-3);
    assert!((g.iso6336.mesh_stiffness - 18.46).abs() < 5e-3);
    let t = g.pitch_tolerance.as_ref().unwrap();
    // f_pT of the pinion, class 5, d = 77.65 mm: 6.28 um before rounding, 6.5 after.
    let fpt_unrounded_um = 6.278; // 6.28 to the digits of the baseline table
    assert!((t.pinion_um[0] - fpt_unrounded_um).abs() < 5e-3 && t.pinion_um[1] == 6.5);
    assert_eq!(p.excitation.pitch_error.amplitude, 6.5e-6);
    // Harmonics a_n/k_m, c_n/k_m of section 8 to 1e-8 absolute (the closed
    // form with the unrounded contact ratios).
    let a = [
        -1.866937e-2,
        3.476807e-3,
        -7.052725e-3,
        -4.095926e-3,
        -2.545900e-4,
    ];
    let c = [
        2.858186e-2,
        7.922007e-3,
        -1.174714e-3,
        4.452940e-3,
        -1.003242e-3,
    ];
    for n in 0..5 {
        assert!(
            (p.excitation.mesh_stiffness.cos[n] / p.excitation.mesh_stiffness.mean - a[n]).abs()
                < 1e-8,
            "a_{}",
            n + 1
        );
        assert!(
            (p.excitation.mesh_stiffness.sin[n] / p.excitation.mesh_stiffness.mean - c[n]).abs()
                < 1e-8,
            "c_{}",
            n + 1
        );
    }
    let mags = [0.0341, 0.0087, 0.0071, 0.0061, 0.0010];
    for (m, want) in p
        .excitation
        .mesh_stiffness
        .relative_magnitudes()
        .iter()
        .zip(mags)
    {
        assert!((m - want).abs() < 5e-5, "{m} vs {want}");
    }
    // Damping coefficients of section 8 (N s/m, three decimals).
    assert!((p.mesh_damping - 2972.430).abs() < 5e-4);
    assert!((p.pinion.transverse.damping() - 2986.778).abs() < 5e-4);
    assert!((p.gear.transverse.damping() - 4778.844).abs() < 5e-4);
    assert!((p.pinion.axial.damping() - 2438.694).abs() < 5e-4);
    assert!((p.gear.axial.damping() - 3901.910).abs() < 5e-4);
    assert!(rel(p.mesh_natural_frequency() / std::f64::consts::TAU, 5535.0) < 1e-4);
}

#[test]
fn left_hand_pinion_mirrors_the_axial_motion_and_keeps_every_amplitude() {
    // Symmetry: reversing the hand reverses the axial thrust; z changes sign,
    // every amplitude measure is the same to rounding.
    use heligear_core::simulate;
    let (right, _) = geometric(&[("solver.transient_mesh_periods", "40")]).unwrap();
    let (left, _) = geometric(&[
        ("solver.transient_mesh_periods", "40"),
        ("geometry.hand", "\"left\""),
    ])
    .unwrap();
    let (a, b) = (
        simulate(&right.pair, &right.solver).unwrap(),
        simulate(&left.pair, &left.solver).unwrap(),
    );
    assert_eq!(a.map.channels.len(), 5);
    for ch in 0..a.map.channels.len() {
        let (x, y) = (a.amplitudes(ch), b.amplitudes(ch));
        assert!(rel(x.rms, y.rms) < 1e-12, "{}", a.map.channels[ch].name);
    }
    let pinion_z = a.map.channel("pinion_z").unwrap();
    let torsional = a.map.torsional(0);
    for i in 0..a.time.len() {
        assert_eq!(a.channel(pinion_z)[i], -b.channel(pinion_z)[i]);
        assert_eq!(a.channel(torsional)[i], b.channel(torsional)[i]);
    }
}

#[test]
fn geometric_keys_need_the_geometric_form_and_amplitude_sources_are_exclusive() {
    let err = geometric(&[("pitch_error.amplitude_um", "6.5")])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("pitch_error.amplitude_um") && err.contains("not both"),
        "{err}"
    );
    let err = geometric(&[("pitch_error.tolerance_of", "\"both\"")])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("pitch_error.tolerance_of") && err.contains("\"both\""),
        "{err}"
    );
    // An explicit lumped value wins and says so.
    let (case, report) = geometric(&[("pinion.mass_kg", "2.0")]).unwrap();
    assert_eq!(case.pair.pinion.mass, 2.0);
    let (_, how) = report
        .provenance
        .iter()
        .find(|(k, _)| k == "pinion.mass_kg")
        .unwrap();
    assert!(how.contains("given") && how.contains("1.4868067"), "{how}");
    // Class 6 on the pinion: f_pT = 6.278 sqrt(2) = 8.879 um, rounded to 9.0 (5..10 um: nearest 0.5).
    let (case, _) = geometric(&[("pitch_error.accuracy_class", "6")]).unwrap();
    assert!(rel(case.pair.excitation.pitch_error.amplitude, 9.0e-6) < 1e-12);
    // ISO 1328-1 scope: face width above 1200 mm is refused, not extrapolated.
    let err = geometric(&[("geometry.face_width_mm", "1300")])
        .unwrap_err()
        .to_string();
    assert!(err.contains("1328") || err.contains("face width"), "{err}");
    // Cannot mesh: 10 mm face width with a 40-tooth gear and tip shortened is fine,
    // but a module-sized tip removed (addendum 0.3) leaves eps_a below 1.
    let err = geometric(&[
        ("pinion.addendum_coefficient", "0.3"),
        ("gear.addendum_coefficient", "0.3"),
    ])
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("contact ratio") && err.contains("below 1"),
        "{err}"
    );
}

#[test]
fn step_guard_refuses_too_few_steps_and_auto_raises_them() {
    // At 300 rpm the mesh frequency is 125 Hz; the highest natural frequency
    // (with the stiffness at its upper bound) is 7247 Hz: 256 steps per mesh
    // period give 256 * 125 / 7247 = 4.4 steps per its period, below 8.
    let err = geometric(&[("operating.speed_rpm", "300")])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("solver.steps_per_mesh_period")
            && err.contains("too few")
            && err.contains("got 256"),
        "{err}"
    );
    let (case, report) = geometric(&[
        ("operating.speed_rpm", "300"),
        ("solver.steps_per_mesh_period", "\"auto\""),
    ])
    .unwrap();
    // The smallest power of two with at least 16 steps per highest period: 1024 (17.7).
    assert_eq!(case.solver.steps_per_mesh_period, 1024);
    assert!(
        report.step_note.contains("auto: chose 1024"),
        "{}",
        report.step_note
    );
}
