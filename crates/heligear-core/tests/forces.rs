//! The support (bearing) forces and the dynamic transmission error derived
//! from a record.
//!
//! A support's force `k q + c q'` is read from the record as `F_i - m q''`
//! (the body's equation). At the start of each recorded period the state is
//! in the Poincaré section, so there the force can be formed from `q` and
//! `q'` directly: the two agree to rounding, 1e-9 of the mesh force (the
//! subtraction `F_i - m q''` cancels digits in proportion to how small the
//! support force is against the mesh force; the bound leaves a factor of
//! about 1e6 over double rounding).

use crate::common::baseline_case;
use heligear_core::params::Support;
use heligear_core::{simulate, Config};

#[test]
fn bearing_forces_from_the_record_equal_k_q_plus_c_q_dot_of_the_state() {
    let case = baseline_case(&[
        ("pitch_error.scale", "3"),
        ("solver.transient_mesh_periods", "100"),
        ("solver.recorded_mesh_periods", "16"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let supports = case.pair.supports();
    let spp = sim.steps_per_mesh_period;
    let n = sim.time.len();
    let mesh = &sim.meshes[0];
    let scale = mesh.force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
    let mut checked = 0;
    for i in 0..4 {
        let forces = sim.bearing_force(i, 0..n);
        for (k, state) in sim.poincare.iter().enumerate() {
            let direct = supports[i].stiffness() * state[i] + supports[i].damping() * state[5 + i];
            let from_record = forces[k * spp];
            assert!(
                (direct - from_record).abs() <= 1e-9 * scale,
                "support {i}, period {k}: {direct} against {from_record}"
            );
            checked += 1;
        }
        // Over a periodic steady state the bodies do not accelerate on
        // average: the mean support force is the mean mesh force's component.
        let mean = forces.iter().sum::<f64>() / n as f64;
        let component = [
            case.pair.base_helix_angle.cos(),
            -case.pair.base_helix_angle.cos(),
            -case.pair.base_helix_angle.sin(),
            case.pair.base_helix_angle.sin(),
        ][i] * mesh.force.iter().sum::<f64>()
            / n as f64;
        assert!(
            (mean - component).abs() <= 1e-3 * scale,
            "support {i}: mean {mean} against {component}"
        );
    }
    assert_eq!(checked, 4 * 16);
    // The dynamic transmission error has zero mean and adds back to the
    // transmission error.
    let dte = mesh.dynamic_transmission_error(0..n);
    let mean_te = mesh.transmission_error.iter().sum::<f64>() / n as f64;
    assert!(dte.iter().sum::<f64>().abs() / (n as f64) < 1e-12 * mean_te.abs());
    for k in [0, n / 3, n - 1] {
        assert!(
            (dte[k] + mean_te - mesh.transmission_error[k]).abs() <= 1e-15 * mean_te.abs() * 4.0
        );
    }
}

#[test]
fn a_rigid_support_carries_the_mesh_force_component() {
    // Rigid supports: each carries its component of the mesh force exactly
    // (`+-cos(beta_b)` transverse, `-+sin(beta_b)` axial, no inertia term).
    let mut case = baseline_case(&[
        ("solver.transient_mesh_periods", "20"),
        ("solver.recorded_mesh_periods", "4"),
    ]);
    for body in [&mut case.pair.pinion, &mut case.pair.gear] {
        body.transverse = Support::Rigid;
        body.axial = Support::Rigid;
    }
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let n = sim.time.len();
    let (cos, sin) = (
        case.pair.base_helix_angle.cos(),
        case.pair.base_helix_angle.sin(),
    );
    let force = &sim.meshes[0].force;
    for (i, share) in [cos, -cos, -sin, sin].into_iter().enumerate() {
        let expected: Vec<f64> = force.iter().map(|f| f * share).collect();
        let got = sim.bearing_force(i, 0..n);
        for (g, e) in got.iter().zip(&expected) {
            assert!((g - e).abs() <= 1e-15 * e.abs(), "support {i}: {g} {e}");
        }
    }
    // The dimensionless form is the torsional coordinate alone: its
    // supports are rigid, and its map has no support forces to give.
    let text = include_str!("../../../configs/sdof-backlash.toml");
    let config = Config::from_toml_str(text, "sdof-backlash.toml").unwrap();
    let mut table = config.table().clone();
    table.remove("sweep");
    table.remove("continuation");
    let case = Config::from_table(table, "sdof-backlash.toml")
        .study()
        .unwrap()
        .into_cases()
        .remove(0);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert!(sim.map.supports.is_empty() && sim.supports.is_empty());
}
