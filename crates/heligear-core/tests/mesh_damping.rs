//! `mesh.damping_in_separation`: where the viscous mesh damping acts, and
//! the contact force that is zero whenever the teeth are apart.
//!
//! The case separates: the lumped baseline at 7000 rpm with the pitch error
//! scaled by 9 (a third of its record with the teeth apart). Separation is
//! `|delta_n| <= b_n`, as the contact shares count it; the comparisons are
//! exact, since "zero" here is the absence of any force term.

use crate::common::baseline_case;
use heligear_core::params::DampingScope;
use heligear_core::{simulate, Config, Simulation};

fn separating(in_separation: &str) -> (Simulation, f64) {
    let case = baseline_case(&[
        ("operating.speed_rpm", "7000"),
        ("pitch_error.scale", "9"),
        ("mesh.damping_in_separation", in_separation),
        ("solver.transient_mesh_periods", "200"),
        ("solver.recorded_mesh_periods", "32"),
    ]);
    let b = case.pair.half_backlash;
    (simulate(&case.pair, &case.solver).unwrap(), b)
}

/// Samples with the teeth apart, and in contact.
fn split(sim: &Simulation, b: f64) -> (Vec<usize>, Vec<usize>) {
    (0..sim.time.len()).partition(|&i| sim.meshes[0].deflection[i].abs() <= b)
}

#[test]
fn without_damping_in_separation_the_mesh_force_is_exactly_zero_while_apart() {
    let (sim, b) = separating("false");
    let (apart, contact) = split(&sim, b);
    assert!(
        sim.meshes[0].contact.separation_fraction > 0.1 && !contact.is_empty(),
        "the case must separate: {}",
        sim.meshes[0].contact.separation_fraction
    );
    for &i in &apart {
        assert_eq!(sim.meshes[0].force[i], 0.0, "sample {i}");
        assert_eq!(sim.meshes[0].contact_force[i], 0.0, "sample {i}");
    }
    for &i in &contact {
        assert_eq!(
            sim.meshes[0].contact_force[i], sim.meshes[0].force[i],
            "sample {i}"
        );
        assert_ne!(sim.meshes[0].force[i], 0.0, "sample {i}");
    }
}

#[test]
fn with_the_papers_damping_the_mesh_force_pulls_while_apart_and_the_contact_force_does_not() {
    // The paper's model (the default): the damper acts while the teeth are
    // apart, so the mesh force there is c_m delta_n', of either sign. The
    // contact force is zero there all the same.
    let (sim, b) = separating("true");
    let (apart, contact) = split(&sim, b);
    assert!(sim.meshes[0].contact.separation_fraction > 0.1);
    let pulling = apart
        .iter()
        .filter(|&&i| sim.meshes[0].force[i] < 0.0)
        .count();
    assert!(pulling > 0, "no negative mesh force while apart");
    for &i in &apart {
        assert_eq!(sim.meshes[0].contact_force[i], 0.0, "sample {i}");
    }
    for &i in &contact {
        assert_eq!(
            sim.meshes[0].contact_force[i], sim.meshes[0].force[i],
            "sample {i}"
        );
    }
    // The default is the paper's model, and the two differ in their motion.
    let (off, _) = separating("false");
    assert_ne!(off.final_state, sim.final_state);
}

#[test]
fn the_option_is_read_in_every_form_and_defaults_to_the_papers_model() {
    let lumped = baseline_case(&[]);
    assert_eq!(lumped.pair.mesh_damping_scope, DampingScope::Always);
    let off = baseline_case(&[("mesh.damping_in_separation", "false")]);
    assert_eq!(off.pair.mesh_damping_scope, DampingScope::InContact);
    // The contact damping itself is unchanged by the option.
    assert_eq!(off.pair.mesh_damping, lumped.pair.mesh_damping);

    // The geometric form.
    let text = include_str!("../../../configs/baseline.toml");
    let mut config = Config::from_toml_str(text, "baseline.toml").unwrap();
    config.set("mesh.damping_in_separation", "false").unwrap();
    let study = config.study().unwrap();
    assert_eq!(
        study.case(0).pair.mesh_damping_scope,
        DampingScope::InContact
    );

    // The dimensionless form (its own table): the SDOF pair with backlash
    // near its resonance separates, and its mesh force is zero while apart.
    let text = include_str!("../../../configs/sdof-backlash.toml");
    let mut config = Config::from_toml_str(text, "sdof-backlash.toml").unwrap();
    let mut table = config.table().clone();
    table.remove("sweep");
    table.remove("continuation");
    config = Config::from_table(table, "sdof-backlash.toml");
    config.set("dimensionless.omega", "0.9").unwrap();
    config
        .set("dimensionless.damping_in_separation", "false")
        .unwrap();
    let case = config.study().unwrap().case(0).into_owned();
    assert_eq!(case.pair.mesh_damping_scope, DampingScope::InContact);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let (apart, _) = split(&sim, case.pair.half_backlash);
    assert!(!apart.is_empty(), "the SDOF case must separate");
    assert!(apart.iter().all(|&i| sim.meshes[0].force[i] == 0.0));
    // A value that is not a boolean names its key.
    let mut bad = Config::from_toml_str(
        include_str!("../../../configs/baseline-lumped.toml"),
        "baseline-lumped.toml",
    )
    .unwrap();
    bad.set("mesh.damping_in_separation", "\"no\"").unwrap();
    let e = bad.study().unwrap_err().to_string();
    assert!(e.contains("mesh.damping_in_separation"), "{e}");
}
