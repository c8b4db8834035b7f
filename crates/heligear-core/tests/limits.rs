//! Symmetry and limit cases.

use crate::common::baseline_case;
use heligear_core::model::backlash;
use heligear_core::solve::{simulate_batch, BatchCase};
use heligear_core::{simulate, SimulationError};

#[test]
fn zero_helix_angle_gives_exactly_zero_axial_channels() {
    // beta_b = 0: F_z = F_n sin(0) = 0 exactly, so z_p, z_g never move.
    let case = baseline_case(&[
        ("mesh.base_helix_angle_deg", "0"),
        ("pitch_error.scale", "5"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let axial = ["pinion_z", "gear_z"].map(|name| sim.map.channel(name).unwrap());
    for ch in axial {
        assert!(
            sim.channel(ch).iter().all(|&a| a == 0.0),
            "{} not zero",
            sim.map.channels[ch].name
        );
    }
    assert!(sim.amplitudes(sim.map.torsional(0)).rms > 0.0);
}

#[test]
fn unloaded_perfect_gears_stay_at_rest() {
    // No torque, no pitch error: the teeth touch at delta_n = b_n with zero
    // force, so no stiffness variation can move them. Every channel is zero.
    // (A config refuses a torque of zero; the model itself takes it.)
    let mut case = baseline_case(&[("pitch_error.scale", "0")]);
    case.pair.pinion_torque = 0.0;
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.map.channels.len(), 5);
    for ch in 0..sim.map.channels.len() {
        assert!(
            sim.channel(ch).iter().all(|&a| a == 0.0),
            "{}",
            sim.map.channels[ch].name
        );
    }
}

#[test]
fn contact_loss_fractions_match_the_recorded_mesh_deflection() {
    // Light load and a large pitch error: the teeth separate and strike the
    // back flank. The fractions are recounted here from the recorded
    // deflection with the dead zone of docs/model/02-equations.md.
    let case = baseline_case(&[
        ("operating.pinion_torque_nm", "5"),
        ("pitch_error.scale", "11"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let b = case.pair.half_backlash;
    let mesh = &sim.meshes[0];
    let n = mesh.deflection.len() as f64;
    let apart = mesh
        .deflection
        .iter()
        .filter(|d| backlash(**d, b) == 0.0)
        .count() as f64
        / n;
    let back = mesh
        .deflection
        .iter()
        .filter(|d| backlash(**d, b) < 0.0)
        .count() as f64
        / n;
    assert!(
        mesh.contact.separation_fraction > 0.01,
        "separation {}",
        mesh.contact.separation_fraction
    );
    assert!(
        mesh.contact.backside_fraction > 0.0,
        "backside {}",
        mesh.contact.backside_fraction
    );
    assert_eq!(mesh.contact.separation_fraction, apart);
    assert_eq!(mesh.contact.backside_fraction, back);
    // With the teeth apart only damping acts: |F_n| there is below the
    // elastic force of a deflection of b_n, and in contact the elastic part
    // has the sign of the contact side.
    let km = case.pair.excitation.mesh_stiffness.mean;
    for (d, f) in mesh.deflection.iter().zip(&mesh.force) {
        if d.abs() <= b {
            assert!(f.abs() < km * b, "force {f} with teeth apart");
        }
    }
}

#[test]
fn full_load_baseline_never_separates() {
    // Static deflection 7.7 um against a pitch error of 6.5 um: contact holds.
    let case = baseline_case(&[]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.meshes[0].contact.separation_fraction, 0.0);
    assert_eq!(sim.meshes[0].contact.backside_fraction, 0.0);
}

#[test]
fn a_record_beyond_memory_is_an_error_before_any_step_not_an_abort() {
    // 2^40 recorded mesh periods of 256 steps: 2^48 samples
    // of record (2.7e16 bytes). The allocation is fallible: the run fails at once with the
    // bytes it asked for, alone and in a batch, and no step is integrated
    // (the transient of 10^9 mesh periods would take hours).
    let case = baseline_case(&[]);
    let (pair, mut solver) = (case.pair, case.solver);
    solver.transient_mesh_periods = 1_000_000_000;
    solver.recorded_mesh_periods = 1 << 40;
    match simulate(&pair, &solver) {
        Err(SimulationError::OutOfMemory { samples, bytes }) => {
            assert_eq!(samples, 256 << 40);
            // 22 series of doubles a sample (12 and the state), and a
            // Poincaré state a period.
            let want = 176.0 * 2f64.powi(48) + 80.0 * 2f64.powi(40);
            assert!((bytes / want - 1.0).abs() < 1e-12, "{bytes}");
        }
        other => panic!("expected OutOfMemory, got {:?}", other.map(|_| ())),
    }
    let cases = [
        BatchCase::new(&pair, &solver),
        BatchCase::new(&pair, &solver),
    ];
    let out = simulate_batch(&cases).unwrap();
    assert_eq!(out.len(), 2);
    assert!(out
        .iter()
        .all(|r| matches!(r, Err(SimulationError::OutOfMemory { .. }))));
    // The message says what to do.
    let text = simulate(&pair, &solver).unwrap_err().to_string();
    assert!(
        text.contains("could not be allocated") && text.contains("--summary-only"),
        "{text}"
    );
}
