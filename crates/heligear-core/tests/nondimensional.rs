//! Dimensional against non-dimensional integration of the same case.

use crate::common::{baseline_case, rel};
use heligear_core::integrate::{rk4_grid_step, rk4_step};
use heligear_core::model::{Model, NondimensionalModel, State};
use nalgebra::SVector;

#[test]
fn dimensional_and_nondimensional_integrations_agree() {
    let case = baseline_case(&[("pitch_error.scale", "5")]);
    let pair = &case.pair;
    let spp = 256;
    let model = Model::of_pair(pair, spp);
    let nd = NondimensionalModel::from_pair(pair);
    let b = pair.half_backlash;
    let wn = pair.mesh_natural_frequency();
    let h = model.step();
    let mut y: State = State::from_column_slice(&model.static_equilibrium());
    let e0 = model.excitation_at_phase(0, 0.0).error;
    let mut d = SVector::<f64, 10>::zeros();
    for i in 0..4 {
        d[i] = y[i] / b;
    }
    d[4] = (y[4] - e0) / b;
    // Velocities: zero in the dimensional state, but delta_5 moves with -e.
    d[9] = (y[9] - model.excitation_at_phase(0, 0.0).error_rate) / (b * wn);
    let periods = 40;
    let mut worst: f64 = 0.0;
    for n in 0..periods * spp {
        y = rk4_grid_step(&model, 2 * (n % spp), h, &y).0;
        d = rk4_step(&nd, n as f64 * h * wn, h * wn, &d);
        let t = (n + 1) as f64 * h;
        let e = model.excitation(0, t).error;
        let dim = [y[0], y[1], y[2], y[3], y[4] - e];
        for i in 0..5 {
            worst = worst.max((dim[i] - d[i] * b).abs());
        }
    }
    // delta_5 = (x - e)/b' is shifted by a function of time, so the RK4 stages
    // of the two forms see e at slightly different points (the stage value
    // x + h/2 x' - e(t + h/2) against (x - e) + h/2 (x' - e')): the two are
    // different fourth-order schemes for the same solution and differ by their
    // truncation error, measured at 3e-7 of the 32.5 um error amplitude over
    // 40 periods. 2e-6 bounds it; a wrong sign or factor anywhere in either
    // form shows up at order 1.
    let scale = 5.0 * 6.5e-6;
    assert!(worst / scale < 2e-6, "worst difference {worst:e} m");
    // And the non-dimensional set itself: kappa_0 = 1 by construction, and
    // f_n from its definition with the docs/model/09-baseline-and-validation.md numbers
    // (F_m = 5505.197 N, m_e = 0.6104851 kg, b' = 50 um, omega_n = 2 pi 5535.1 Hz).
    let p = pair.nondimensional();
    assert!(rel(p.kappa_0, 1.0) < 1e-15);
    let wn8 = (7.384006e8f64 / 0.6104851).sqrt();
    assert!(rel(p.f_n, 5505.197 / (0.6104851 * 50e-6 * wn8 * wn8)) < 1e-6);
    assert!(rel(p.omega, 2.0 * std::f64::consts::PI * 625.0 / wn8) < 1e-6);
}

#[test]
fn without_pitch_error_the_two_forms_give_the_same_iterates_to_rounding() {
    // With e(t) = 0 the change of variables is a constant scaling, and RK4
    // commutes with it: the iterates agree to rounding (1e-12 relative over
    // 40 periods, against 1e-16 per operation).
    let case = baseline_case(&[("pitch_error.scale", "0")]);
    let pair = &case.pair;
    let spp = 256;
    let model = Model::of_pair(pair, spp);
    let nd = NondimensionalModel::from_pair(pair);
    let (b, wn, h) = (
        pair.half_backlash,
        pair.mesh_natural_frequency(),
        model.step(),
    );
    let mut y: State = State::from_column_slice(&model.static_equilibrium());
    let mut d = SVector::<f64, 10>::zeros();
    for i in 0..5 {
        d[i] = y[i] / b;
    }
    let mut worst: f64 = 0.0;
    for n in 0..40 * spp {
        y = rk4_grid_step(&model, 2 * (n % spp), h, &y).0;
        d = rk4_step(&nd, n as f64 * h * wn, h * wn, &d);
        for i in 0..5 {
            worst = worst.max((y[i] - d[i] * b).abs() / y[4].abs());
        }
    }
    assert!(worst < 1e-12, "worst relative difference {worst:e}");
}

/// The worst difference, over `periods` mesh periods, between the
/// dimensional integration of `pair` and the non-dimensional one of `nd`,
/// relative to `scale` (m).
fn worst_difference(
    pair: &heligear_core::GearPair,
    nd: &NondimensionalModel,
    periods: usize,
    scale: f64,
) -> f64 {
    let spp = 256;
    let model = Model::of_pair(pair, spp);
    let b = pair.half_backlash;
    let wn = pair.mesh_natural_frequency();
    let h = model.step();
    let mut y: State = State::from_column_slice(&model.static_equilibrium());
    let mut d = nd.from_dimensional(0.0, &y);
    let mut worst: f64 = 0.0;
    for n in 0..periods * spp {
        y = rk4_grid_step(&model, 2 * (n % spp), h, &y).0;
        d = rk4_step(nd, n as f64 * h * wn, h * wn, &d);
        let t = (n + 1) as f64 * h;
        let e = model.excitation(0, t).error;
        let dim = [y[0], y[1], y[2], y[3], y[4] - e];
        for i in 0..5 {
            worst = worst.max((dim[i] - d[i] * b).abs());
        }
    }
    worst / scale
}

#[test]
fn the_nondimensional_form_carries_the_higher_error_harmonics() {
    // The baseline at scale 5 with a phase and two higher mesh harmonics of
    // the error (8 and 4 um at orders 2 and 3). The non-dimensional model is
    // the same force law in scaled units, so both forms integrate the same
    // solution and differ by the truncation error of the shift by e(t), as
    // in the test above (2e-6 of the error's size). Left without its
    // harmonics the non-dimensional model is off by order 1 of them.
    let mut case = baseline_case(&[("pitch_error.scale", "5")]);
    let e = &mut case.pair.excitation.pitch_error;
    e.phase = 0.4;
    e.higher_harmonics = vec![(8e-6, 0.3), (4e-6, -1.0)];
    let scale = 5.0 * 6.5e-6 + 8e-6 + 4e-6;
    let nd = NondimensionalModel::from_pair(&case.pair);
    let worst = worst_difference(&case.pair, &nd, 40, scale);
    assert!(worst < 2e-6, "worst difference {worst:e} of the error");
    let mut without = case.pair.clone();
    without.excitation.pitch_error.higher_harmonics.clear();
    let missing = worst_difference(
        &case.pair,
        &NondimensionalModel::from_pair(&without),
        40,
        scale,
    );
    assert!(missing > 1e-2, "without the harmonics: {missing:e}");
}

#[test]
fn rigid_supports_hold_in_both_forms() {
    // With every support rigid only the torsional coordinate moves, in the
    // dimensional and the non-dimensional form alike (exact zeros), and the
    // two agree as before.
    use heligear_core::params::Support;
    let mut case = baseline_case(&[("pitch_error.scale", "5")]);
    for body in [&mut case.pair.pinion, &mut case.pair.gear] {
        body.transverse = Support::Rigid;
        body.axial = Support::Rigid;
    }
    let nd = NondimensionalModel::from_pair(&case.pair);
    let worst = worst_difference(&case.pair, &nd, 20, 5.0 * 6.5e-6);
    assert!(worst < 2e-6, "worst difference {worst:e}");
    let sim = heligear_core::simulate(&case.pair, &case.solver).unwrap();
    for name in ["pinion_y", "gear_y", "pinion_z", "gear_z"] {
        let ch = sim.map.channel(name).unwrap();
        assert!(sim.channel(ch).iter().all(|&a| a == 0.0), "{name}");
    }
    assert!(sim.final_state[..4].iter().all(|&q| q == 0.0));
    // The linearised model keeps one mode, the mesh's own: the normal
    // stiffness k_m acts on x through cos(beta_b), so omega^2 = k_m
    // cos^2(beta_b) / m_e.
    let modes = heligear_core::modal::modes(&case.pair);
    assert_eq!(modes.len(), 1);
    let f = case.pair.base_helix_angle.cos() * case.pair.mesh_natural_frequency()
        / (2.0 * std::f64::consts::PI);
    assert!(rel(modes[0].frequency_hz, f) < 1e-12);
}

#[test]
fn the_dimensionless_study_form_is_the_physical_model_in_unit_scales() {
    // configs/sdof-backlash.toml at omega = 0.9, with three error harmonics:
    // its resolved pair has unit scales (b' = 1, omega_n = 1, m_e = 1). The
    // same pair in physical units (b' = 50 um, omega_n = 2 pi 5535 rad/s,
    // m_e = 0.61 kg), integrated with the same steps per mesh period, gives
    // the same iterates scaled: accelerations by b' omega_n^2, to rounding
    // (1e-9 relative over 116 periods against 1e-16 per operation).
    let text = include_str!("../../../configs/sdof-backlash.toml");
    let mut config = heligear_core::Config::from_toml_str(text, "sdof-backlash.toml").unwrap();
    let mut table = config.table().clone();
    table.remove("sweep");
    table.remove("continuation");
    config = heligear_core::Config::from_table(table, "sdof-backlash.toml");
    for (k, v) in [
        ("dimensionless.omega", "0.9"),
        ("dimensionless.error_amplitudes", "[0.1, 0.04, 0.02]"),
        ("dimensionless.error_phases_deg", "[0, 30, -60]"),
        ("solver.transient_mesh_periods", "100"),
        ("solver.recorded_mesh_periods", "16"),
    ] {
        config.set(k, v).unwrap();
    }
    let case = config.study().unwrap().case(0).into_owned();
    let (b, wn, me) = (50e-6, 2.0 * std::f64::consts::PI * 5535.0, 0.6104851);
    let physical = case.pair.scaled(1.0 / b, wn, 1.0 / me);
    assert!(rel(physical.half_backlash, b) < 1e-15);
    assert!(rel(physical.mesh_natural_frequency(), wn) < 1e-12);
    let mut solver = case.solver;
    solver.divergence_limit_nm = 10_000_000;
    let unit = heligear_core::simulate(&case.pair, &case.solver).unwrap();
    let phys = heligear_core::simulate(&physical, &solver).unwrap();
    let (u, p) = (
        unit.channel(unit.map.torsional(0)),
        phys.channel(phys.map.torsional(0)),
    );
    let peak = u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = u
        .iter()
        .zip(p)
        .map(|(u, p)| (u * b * wn * wn - p).abs())
        .fold(0.0f64, f64::max);
    assert!(worst < 1e-9 * peak * b * wn * wn, "worst {worst:e}");
    assert!(
        unit.meshes[0].contact.separation_fraction > 0.0,
        "the case exercises the backlash"
    );
    assert_eq!(
        unit.meshes[0].contact.separation_fraction,
        phys.meshes[0].contact.separation_fraction
    );
}
