use super::*;

/// A pair of the baseline's size (the baseline config is read by the
/// integration tests; this layer does not read configs).
fn baseline() -> GearPair {
    let mut pair = GearPair::nominal();
    let spring = |stiffness: f64| Support::Spring {
        stiffness,
        damping: 50.0,
    };
    for (body, teeth, mass, inertia, radius) in [
        (&mut pair.pinion, 25, 0.96, 1.9e-4, 0.0282),
        (&mut pair.gear, 42, 2.73, 1.56e-3, 0.0474),
    ] {
        body.teeth = teeth;
        body.mass = mass;
        body.polar_inertia = inertia;
        body.base_radius = radius;
        body.transverse = spring(6.0e8);
        body.axial = spring(4.0e8);
    }
    pair.base_helix_angle = 0.2443;
    pair.excitation.mesh_stiffness.mean = 3.2e8;
    pair.pinion_torque = 120.0;
    pair.pinion_speed_rpm = 3000.0;
    pair
}

/// The baseline pair with a motor on a shaft before the pinion and a load
/// rigidly behind the gear.
fn motor_shaft_load(pair: &GearPair, shaft: f64, motor: f64, load: f64) -> System {
    let mut s = System::of_pair(pair);
    for (name, inertia) in [("motor", motor), ("load", load)] {
        s.bodies.push(Body {
            name: name.into(),
            symbol: name.into(),
            polar_inertia: inertia,
            blank: None,
        });
    }
    s.couplings = vec![
        Coupling {
            name: "input".into(),
            bodies: [2, 0],
            kind: CouplingKind::Shaft {
                stiffness: shaft,
                damping: 1.0,
            },
        },
        Coupling {
            name: "output".into(),
            bodies: [1, 3],
            kind: CouplingKind::Rigid,
        },
    ];
    s.drive.driving = 2;
    s.drive.braking = 3;
    s
}

#[test]
fn the_pairs_map_names_the_state_and_channels_as_the_pair_does() {
    let pair = baseline();
    let map = System::of_pair(&pair).map();
    assert_eq!(
        map.state_names(),
        ["y_p", "y_g", "z_p", "z_g", "x", "y_p'", "y_g'", "z_p'", "z_g'", "x'"]
    );
    let channels: Vec<&str> = map.channels.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        channels,
        ["pinion_y", "gear_y", "pinion_z", "gear_z", "torsional"]
    );
    let labels: Vec<&str> = map.channels.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "pinion transverse (y)",
            "gear transverse (y)",
            "pinion axial (z)",
            "gear axial (z)",
            "torsional, along the line of action"
        ]
    );
    let symbols: Vec<&str> = map.channels.iter().map(|c| c.symbol.as_str()).collect();
    assert_eq!(symbols, ["y_p''", "y_g''", "z_p''", "z_g''", "(x - e)''"]);
    assert_eq!(map.channels[4].kind, "torsional");
    assert_eq!(map.channels[0].kind, "pinion transverse");
    let supports: Vec<&str> = map.supports.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(supports, ["pinion_y", "gear_y", "pinion_z", "gear_z"]);
    let columns: Vec<String> = map.state_columns().into_iter().map(|c| c.1).collect();
    assert_eq!(
        columns,
        [
            "y_p_m", "y_g_m", "z_p_m", "z_g_m", "x_m", "y_p_m_s", "y_g_m_s", "z_p_m_s", "z_g_m_s",
            "x_m_s"
        ]
    );
    assert_eq!(map.meshes[0].prefix, "");
    // A pair's map depends on its form alone.
    assert_eq!(map, CoordinateMap::of_pair(crate::vocab::Form::Physical));
}

#[test]
fn the_pairs_reduction_is_its_equivalent_mass_and_static_force_to_the_bit() {
    let pair = baseline();
    let system = System::of_pair(&pair);
    system.check().unwrap();
    let r = Reduction::of(&system).unwrap();
    assert_eq!(r.len(), 1);
    assert_eq!(r.mass, vec![pair.equivalent_mass()]);
    assert_eq!(r.inverse_mass, vec![1.0 / pair.equivalent_mass()]);
    assert_eq!(r.load, vec![pair.mean_mesh_force()]);
    assert_eq!(
        system.static_torques(),
        vec![pair.pinion_torque, -pair.gear_torque()]
    );
    assert_eq!(system.mesh_frequency(0), pair.mesh_frequency());
    assert_eq!(system.mesh_frequency_hz(0), pair.mesh_frequency_hz());
    assert_eq!(system.speeds_rpm()[0], pair.pinion_speed_rpm);
}

#[test]
fn a_motor_on_a_shaft_and_a_load_behind_the_gear_reduce_to_two_coordinates() {
    let pair = baseline();
    let (k, jm, jl) = (2.0e4, 0.01, 0.05);
    let system = motor_shaft_load(&pair, k, jm, jl);
    system.check().unwrap();
    let r = Reduction::of(&system).unwrap();
    // Nodes: pinion, gear + load, motor.
    assert_eq!(r.node_of, vec![0, 1, 2, 1]);
    assert_eq!(r.inertia[1], pair.gear.polar_inertia + jl);
    // A = R J^-1 R^T by hand, rows x = r_p th_p - r_g th_g, phi = th_m - th_p.
    let (rp, rg) = (pair.pinion.base_radius, pair.gear.base_radius);
    let (jp, jg) = (pair.pinion.polar_inertia, pair.gear.polar_inertia + jl);
    let a = [
        [rp * rp / jp + rg * rg / jg, -rp / jp],
        [-rp / jp, 1.0 / jm + 1.0 / jp],
    ];
    for (i, row) in a.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let got = r.inverse_mass[i * 2 + j];
            assert!((got - v).abs() <= 1e-12 * v.abs(), "{i}{j}: {got} {v}");
        }
    }
    // The shaft carries the motor torque, the mesh its static force.
    assert_eq!(r.load, vec![pair.pinion_torque / rp, pair.pinion_torque]);
    let t = system.static_torques();
    assert_eq!(t[2], pair.pinion_torque);
    assert_eq!(t[3], -(pair.pinion_torque * rg / rp));
    let map = system.map();
    let names: Vec<&str> = map.coordinates.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["y_p", "y_g", "z_p", "z_g", "x", "phi_input"]);
    assert_eq!(map.state_columns()[5].1, "phi_input_rad");
    assert_eq!(map.state_columns()[11].1, "phi_input_rad_s");
    assert_eq!(map.channels.len(), 5);
}

#[test]
fn a_body_that_turns_with_nothing_and_a_loop_are_refused() {
    let pair = baseline();
    let mut s = motor_shaft_load(&pair, 1e4, 0.01, 0.05);
    s.couplings.remove(0);
    let e = s.check().unwrap_err().0;
    assert!(
        e.contains("pinion, gear, load turn apart from the driving body motor"),
        "{e}"
    );
    let mut s = motor_shaft_load(&pair, 1e4, 0.01, 0.05);
    s.couplings.push(Coupling {
        name: "again".into(),
        bodies: [2, 1],
        kind: CouplingKind::Shaft {
            stiffness: 1.0,
            damping: 0.0,
        },
    });
    let e = s.check().unwrap_err().0;
    assert!(e.contains("loop"), "{e}");
    let mut s = System::of_pair(&pair);
    s.mounts.pop();
    let e = s.check().unwrap_err().0;
    assert!(e.contains("0 axial supports"), "{e}");
}
