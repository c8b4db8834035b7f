//! A system that is not the pair, through the kernel: the baseline mesh
//! with its pinion on a torsionally flexible input shaft driven by a motor
//! inertia, and a load inertia rigidly behind the gear.
//!
//! - the kernel's run of the system (the run-time topology, its
//!   coordinates padded to the kernel's capacity) is the one-case force law
//!   of `Model::derivative_on_grid` stepped by RK4;
//! - rigid couplings give the pair with the inertias summed;
//! - a shaft of growing stiffness tends to the rigid coupling, its
//!   difference falling as `1 / k` once the shaft's mode is far above the
//!   mesh harmonics;
//! - the linearised equations (the Jacobian of `Model::derivative`) have
//!   the natural frequencies of `M` and `K` written out by hand here in
//!   the bodies' own coordinates.

use heligear_core::measures::summarize_batch_in;
use heligear_core::modal;
use heligear_core::model::Model;
use heligear_core::params::{GearPair, Support};
use heligear_core::solve::{simulate_batch, simulate_system, BatchCase, InitialState};
use heligear_core::study::sweep::for_each_case_summary;
use heligear_core::system::{Body, Coupling, CouplingKind, System};
use heligear_core::{simulate, Config, SolverSettings};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use std::sync::Mutex;

fn baseline() -> (GearPair, SolverSettings) {
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
    config.set("solver.transient_mesh_periods", "40").unwrap();
    config.set("solver.recorded_mesh_periods", "16").unwrap();
    let study = config.study().unwrap();
    let case = study.case(3);
    (case.pair.clone(), case.solver)
}

/// The pair with a motor of inertia `jm` on an input shaft (`coupling`)
/// before the pinion and a load of inertia `jl` rigidly behind the gear;
/// the motor is driven, the load braked.
fn motor_shaft_load(pair: &GearPair, coupling: CouplingKind, jm: f64, jl: f64) -> System {
    let mut s = System::of_pair(pair);
    // In the order the config gives them (rotors and couplings by name).
    for (name, inertia) in [("load", jl), ("motor", jm)] {
        s.bodies.push(Body {
            name: name.into(),
            symbol: name.into(),
            polar_inertia: inertia,
            blank: None,
        });
    }
    s.couplings = vec![
        Coupling {
            name: "input_shaft".into(),
            bodies: [3, 0],
            kind: coupling,
        },
        Coupling {
            name: "output".into(),
            bodies: [1, 2],
            kind: CouplingKind::Rigid,
        },
    ];
    s.drive.driving = 3;
    s.drive.braking = 2;
    s.check().unwrap();
    s
}

fn shaft(stiffness: f64, damping: f64) -> CouplingKind {
    CouplingKind::Shaft { stiffness, damping }
}

/// Largest difference of two series relative to the largest magnitude of
/// the second.
fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn the_kernel_runs_a_system_as_its_force_law_stepped_by_rk4() {
    let (pair, mut solver) = baseline();
    solver.transient_mesh_periods = 3;
    solver.recorded_mesh_periods = 2;
    let system = motor_shaft_load(&pair, shaft(5.0e4, 2.0), 2.0e-3, 1.0e-2);
    let sim = simulate_system(&system, &solver, InitialState::StaticEquilibrium).unwrap();
    let map = system.map();
    let n = map.len();
    assert_eq!(n, 6);
    assert_eq!(sim.map.len(), n);
    assert_eq!(sim.final_state.len(), 2 * n);
    // The same law, one case, on the same grid, by RK4 written out.
    let model = Model::new(&system, solver.steps_per_mesh_period);
    let h = model.step();
    let mut y = model.static_equilibrium();
    let steps = solver.steps_per_mesh_period * (3 + 2);
    for p in 0..steps {
        let j = 2 * p;
        let add = |y: &[f64], k: &[f64], f: f64| -> Vec<f64> {
            y.iter().zip(k).map(|(a, b)| a + b * f).collect()
        };
        let k1 = model.derivative_on_grid(j, &y);
        let k2 = model.derivative_on_grid(j + 1, &add(&y, &k1, 0.5 * h));
        let k3 = model.derivative_on_grid(j + 1, &add(&y, &k2, 0.5 * h));
        let k4 = model.derivative_on_grid(j + 2, &add(&y, &k3, h));
        y = (0..2 * n)
            .map(|i| y[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0))
            .collect();
    }
    let names = map.state_names();
    for ((a, b), name) in sim.final_state.iter().zip(&y).zip(&names) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1e-300),
            "{name}: kernel {a:e}, law by hand {b:e}"
        );
    }
    // A batch of the system (lanes of different motor inertias) gives each
    // lane the one-case run's bits.
    let systems: Vec<System> = [2.0e-3, 3.0e-3, 4.0e-3]
        .iter()
        .map(|&jm| motor_shaft_load(&pair, shaft(5.0e4, 2.0), jm, 1.0e-2))
        .collect();
    let lanes: Vec<BatchCase> = systems
        .iter()
        .map(|s| BatchCase::of_system(s, &solver))
        .collect();
    let batch = simulate_batch(&lanes).unwrap();
    let one = batch[0].as_ref().unwrap();
    assert_eq!(one.final_state, sim.final_state);
    assert_eq!(one.acceleration, sim.acceleration);
    for (s, b) in systems.iter().zip(&batch).skip(1) {
        let alone = simulate_system(s, &solver, InitialState::StaticEquilibrium).unwrap();
        assert_eq!(b.as_ref().unwrap().final_state, alone.final_state);
    }
}

#[test]
fn rigid_couplings_give_the_pair_with_the_inertias_summed() {
    let (pair, solver) = baseline();
    let (jm, jl) = (2.0e-3, 1.0e-2);
    let system = motor_shaft_load(&pair, CouplingKind::Rigid, jm, jl);
    let sim = simulate_system(&system, &solver, InitialState::StaticEquilibrium).unwrap();
    let mut summed = pair.clone();
    summed.pinion.polar_inertia += jm;
    summed.gear.polar_inertia += jl;
    let reference = simulate(&summed, &solver).unwrap();
    assert_eq!(sim.acceleration.len(), reference.acceleration.len());
    // Rounding only: the inertias are summed in another order and the
    // equivalent mass reduced from R J^-1 R^T.
    for (c, (a, b)) in sim
        .acceleration
        .iter()
        .zip(&reference.acceleration)
        .enumerate()
    {
        let d = relative(a, b);
        assert!(d <= 1e-9, "channel {c}: {d:e}");
    }
    let d = relative(
        &sim.meshes[0].transmission_error,
        &reference.meshes[0].transmission_error,
    );
    assert!(d <= 1e-12, "transmission error: {d:e}");
}

#[test]
fn a_stiffening_shaft_tends_to_the_rigid_coupling_as_one_over_its_stiffness() {
    let (pair, solver) = baseline();
    let (jm, jl) = (2.0e-3, 1.0e-2);
    let rigid = simulate_system(
        &motor_shaft_load(&pair, CouplingKind::Rigid, jm, jl),
        &solver,
        InitialState::StaticEquilibrium,
    )
    .unwrap();
    let reference = &rigid.meshes[0].transmission_error;
    // Shaft modes from about 4 to 42 times the mesh frequency (625 Hz):
    // above the excitation, inside RK4's stability at 256 steps per period
    // (omega h = 1.04 for the stiffest).
    let errors: Vec<f64> = [2.0e5, 2.0e6, 2.0e7]
        .iter()
        .map(|&k| {
            let s = motor_shaft_load(&pair, shaft(k, 0.0), jm, jl);
            let sim = simulate_system(&s, &solver, InitialState::StaticEquilibrium).unwrap();
            let dte = &sim.meshes[0].transmission_error;
            relative(dte, reference)
        })
        .collect();
    // Measured: 1.5e-2, 5.9e-4, 5.9e-5 of the rigid coupling's largest
    // transmission error. The first decade falls faster than 1 / k (the
    // softest shaft's mode, about 4 times the mesh frequency, is near the
    // mesh harmonics); the last is first order.
    assert!(errors[0] < 0.05, "{errors:?}");
    assert!(errors[0] / errors[1] > 10.0, "{errors:?}");
    let last = errors[1] / errors[2];
    assert!((8.0..=12.5).contains(&last), "{errors:?}: {last}");
    assert!(errors[2] < 1e-4, "{errors:?}");
}

/// `-M^-1 K` of the linearised system by central differences of the
/// model's right-hand side at time `t` about its static equilibrium.
fn linearised(model: &Model, t: f64) -> DMatrix<f64> {
    let y0 = model.static_equilibrium();
    let n = y0.len() / 2;
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let d = 1e-9 * y0[j].abs().max(1e-9);
        let mut up = y0.clone();
        up[j] += d;
        let mut down = y0.clone();
        down[j] -= d;
        let (fu, fd) = (model.derivative(t, &up), model.derivative(t, &down));
        for i in 0..n {
            a[(i, j)] = (fu[n + i] - fd[n + i]) / (2.0 * d);
        }
    }
    a
}

/// The natural frequencies, Hz, of the example system written out by hand
/// in the bodies' own coordinates `[y_p, y_g, z_p, z_g, theta_m, theta_p,
/// theta_g + load]`, with mesh stiffness `km`: the rigid turn first (zero).
fn by_hand(pair: &GearPair, jm: f64, jl: f64, ks: f64, km: f64) -> Vec<f64> {
    let (p, g) = (&pair.pinion, &pair.gear);
    let (cb, sb) = (pair.base_helix_angle.cos(), pair.base_helix_angle.sin());
    let m = DVector::from_vec(vec![
        p.mass,
        g.mass,
        p.mass,
        g.mass,
        jm,
        p.polar_inertia,
        g.polar_inertia + jl,
    ]);
    // delta_n = (r_p th_p - r_g th_g - y_p + y_g) cos b + (z_p - z_g) sin b.
    let v = DVector::from_vec(vec![
        -cb,
        cb,
        sb,
        -sb,
        0.0,
        p.base_radius * cb,
        -g.base_radius * cb,
    ]);
    let mut k = &v * v.transpose() * km;
    for (i, s) in [p.transverse, g.transverse, p.axial, g.axial]
        .iter()
        .enumerate()
    {
        k[(i, i)] += s.stiffness();
    }
    // The shaft's twist theta_m - theta_p.
    k[(4, 4)] += ks;
    k[(5, 5)] += ks;
    k[(4, 5)] -= ks;
    k[(5, 4)] -= ks;
    let scale = DMatrix::from_diagonal(&m.map(|x| 1.0 / x.sqrt()));
    let symmetric = &scale * k * &scale;
    let mut hand: Vec<f64> = symmetric
        .symmetric_eigenvalues()
        .iter()
        .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    hand.sort_by(f64::total_cmp);
    hand
}

#[test]
fn its_natural_frequencies_are_those_of_m_and_k_written_out_by_hand() {
    let (mut pair, solver) = baseline();
    pair.mesh_damping = 0.0;
    let (jm, jl, ks) = (2.0e-3, 1.0e-2, 5.0e4);
    let mut system = motor_shaft_load(&pair, shaft(ks, 0.0), jm, jl);
    for m in &mut system.mounts {
        if let Support::Spring { damping, .. } = &mut m.support {
            *damping = 0.0;
        }
    }
    let model = Model::new(&system, solver.steps_per_mesh_period);
    // At t = 0, the instant of the static equilibrium, the teeth are in
    // contact (later the pitch error opens the backlash for a while).
    let t = 0.0;
    let km = model.excitation(0, t).stiffness;
    let a = linearised(&model, t);
    let mut ours: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| (-l.re).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    ours.sort_by(f64::total_cmp);
    // By hand, in the bodies' own coordinates
    // [y_p, y_g, z_p, z_g, theta_m, theta_p, theta_g + load].
    let hand = by_hand(&pair, jm, jl, ks, km);
    // The hand-written system keeps the rigid turn of the train (zero),
    // which the reduced coordinates remove exactly.
    assert!(hand[0] < 1e-6 * hand[6], "{hand:?}");
    let hand = &hand[1..];
    assert_eq!(ours.len(), hand.len());
    for (a, b) in ours.iter().zip(hand) {
        // The force law is affine in the state while the teeth touch, so
        // the differences are exact but for rounding.
        assert!((a - b).abs() <= 1e-6 * b, "{ours:?} against {hand:?}");
    }
}

#[test]
fn the_modal_analysis_of_a_system_gives_the_pair_s_modes_and_the_hand_written_ones() {
    let (pair, _) = baseline();
    let km = pair.excitation.mesh_stiffness.mean;
    // Two eigensolvers of well-conditioned symmetric problems (the
    // frequencies span less than two decades) agree to rounding; 1e-9 is
    // far above it and far below any modelling difference.
    let close = |a: &[f64], b: &[f64]| {
        assert_eq!(a.len(), b.len(), "{a:?} against {b:?}");
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-9 * y, "{a:?} against {b:?}");
        }
    };
    let pair_modes: Vec<f64> = modal::modes(&pair).iter().map(|m| m.frequency_hz).collect();
    let hz = |w: Vec<f64>| w.into_iter().map(|w| w / (2.0 * PI)).collect::<Vec<_>>();
    close(
        &hz(modal::system_angular_frequencies(
            &System::of_pair(&pair),
            |_| km,
        )),
        &pair_modes,
    );
    let (jm, jl, ks) = (2.0e-3, 1.0e-2, 5.0e4);
    let system = motor_shaft_load(&pair, shaft(ks, 3.0), jm, jl);
    let hand = by_hand(&pair, jm, jl, ks, km);
    close(
        &hz(modal::system_angular_frequencies(&system, |_| km)),
        &hand[1..],
    );
    // The step guard's frequency: the stiffest mesh over a period.
    let top = pair.excitation.mesh_stiffness.upper_bound();
    let w = modal::system_highest_angular_frequency(&system) / (2.0 * PI);
    close(&[w], &[*by_hand(&pair, jm, jl, ks, top).last().unwrap()]);
}

/// The shipped assembly, without its sweep when `swept` is false.
fn shipped(swept: bool) -> Config {
    let text = include_str!("../../../configs/motor-shaft-load.toml");
    let text = if swept {
        text
    } else {
        text.split("[sweep]").next().unwrap()
    };
    Config::from_toml_str(text, "motor-shaft-load.toml").unwrap()
}

#[test]
fn the_shipped_assembly_is_the_system_written_in_code_and_its_study_runs_it() {
    let mut config = shipped(true);
    config.set("solver.transient_mesh_periods", "40").unwrap();
    config.set("solver.recorded_mesh_periods", "16").unwrap();
    let study = config.study().unwrap();
    let stiffness = [1.0e4, 3.0e4, 1.0e5, 3.0e5, 1.0e6, 1.0e7];
    let cases = study.into_cases();
    assert_eq!(cases.len(), stiffness.len());
    let (jm, jl) = (2.0e-3, 1.0e-2);
    let built: Vec<System> = cases
        .iter()
        .zip(stiffness)
        .map(|(case, k)| {
            let jp = case.pair.pinion.polar_inertia;
            let c = 2.0 * 0.02 * (k * jm * jp / (jm + jp)).sqrt();
            motor_shaft_load(&case.pair, shaft(k, c), jm, jl)
        })
        .collect();
    for (case, system) in cases.iter().zip(&built) {
        assert_eq!(case.system.as_ref(), Some(system), "{}", case.name);
    }
    let map = built[0].map();
    let names: Vec<&str> = map.coordinates.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["y_p", "y_g", "z_p", "z_g", "x", "phi_input_shaft"]);
    // The study runs each case as its system, to the bit.
    let got = Mutex::new(Vec::new());
    for_each_case_summary(&cases, Some(2), None, |case, s| {
        got.lock().unwrap().push((case.index, s.unwrap()));
    })
    .unwrap();
    let mut got = got.into_inner().unwrap();
    got.sort_by_key(|(i, _)| *i);
    for ((i, summary), system) in got.iter().zip(&built) {
        let alone = summarize_batch_in(&[BatchCase::of_system(system, &cases[*i].solver)], 1)
            .unwrap()
            .pop()
            .unwrap()
            .unwrap();
        assert_eq!(*summary, alone, "case {i}");
    }
    // The same pair tables without rotors and couplings are the pair alone.
    let pair_only = Config::from_toml_str(
        include_str!("../../../configs/baseline.toml"),
        "baseline.toml",
    )
    .unwrap();
    assert!(pair_only.study().unwrap().case(0).system.is_none());
}

#[test]
fn the_step_guard_reads_the_system_s_highest_natural_frequency() {
    let mut config = shipped(false);
    // A stiff shaft on a light motor: a mode near 500 kHz, which 256 steps
    // per 625 Hz mesh period (160 000 steps a second) cannot follow, though
    // the pair alone can.
    config
        .set(
            "couplings.input_shaft.torsional_stiffness_nm_per_rad",
            "1e9",
        )
        .unwrap();
    config
        .set("rotors.motor.polar_inertia_kg_m2", "1e-4")
        .unwrap();
    let e = config.study().unwrap_err();
    assert_eq!(e.key(), Some("solver.steps_per_mesh_period"), "{e}");
    assert!(e.to_string().contains("highest natural frequency"), "{e}");
    config
        .set("solver.steps_per_mesh_period", "\"auto\"")
        .unwrap();
    config.set("solver.transient_mesh_periods", "1").unwrap();
    config.set("solver.recorded_mesh_periods", "1").unwrap();
    let study = config.study().unwrap();
    let case = study.case(0);
    let w = modal::system_highest_angular_frequency(case.system.as_ref().unwrap());
    let per_period = |spp: usize| spp as f64 * 625.0 * 2.0 * PI / w;
    let spp = case.solver.steps_per_mesh_period;
    assert!(
        per_period(spp) >= 16.0 && per_period(spp / 2) < 16.0,
        "{spp}"
    );
    assert!(w / (2.0 * PI) > 4e5, "{w}");
}

#[test]
fn faults_of_an_assembly_name_their_key_and_value() {
    for (key, value, error_key, words) in [
        (
            "couplings.input_shaft.between",
            "[\"motor\", \"pinon\"]",
            "couplings.input_shaft.between",
            "no body of that name; the bodies are pinion, gear, load, motor",
        ),
        (
            "couplings.output.torsional_stiffness_nm_per_rad",
            "1e5",
            "couplings.output.torsional_stiffness_nm_per_rad",
            "a rigid coupling has no stiffness",
        ),
        (
            "couplings.input_shaft.kind",
            "\"flexible\"",
            "couplings.input_shaft.kind",
            "expected \"shaft\"",
        ),
        (
            "couplings.input_shaft.torsional_damping_nm_s_per_rad",
            "1.0",
            "couplings.input_shaft.torsional_damping_nm_s_per_rad",
            "not both",
        ),
        (
            "operating.braking",
            "\"brake\"",
            "operating.braking",
            "no body of that name",
        ),
        (
            "rotors.motor.polar_inertia_kg_m2",
            "-1",
            "rotors.motor.polar_inertia_kg_m2",
            "positive",
        ),
        (
            "rotors.spare.polar_inertia_kg_m2",
            "1.0",
            "couplings",
            "these elements make no system",
        ),
        (
            "rotors.Motor2.polar_inertia_kg_m2",
            "1.0",
            "rotors.Motor2",
            "lower-case letters",
        ),
    ] {
        let mut config = shipped(false);
        config.set(key, value).unwrap();
        let e = config.study().unwrap_err();
        assert_eq!(e.key(), Some(error_key), "{key} = {value}: {e}");
        let text = e.to_string();
        assert!(
            text.starts_with("motor-shaft-load.toml") && text.contains(words),
            "{key} = {value}: {text}"
        );
    }
    // Driving the gear (and braking the motor) makes a system, but not
    // one the pinion's torque and speed describe.
    let mut config = shipped(false);
    config.set("operating.driving", "\"gear\"").unwrap();
    config.set("operating.braking", "\"motor\"").unwrap();
    let e = config.study().unwrap_err();
    assert_eq!(e.key(), Some("operating.driving"), "{e}");
    assert!(e.to_string().contains("must turn with the pinion"), "{e}");
    // A misspelt key is refused where it is set.
    let mut config = shipped(false);
    let e = config
        .set("rotors.motor.inertia_kg_m2", "1.0")
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown key"), "{e}");
}

#[test]
fn the_model_of_any_system_is_an_integrate_system_of_its_state_length() {
    use heligear_core::integrate::{rk4_grid_step, GridSystem};
    use nalgebra::SVector;
    let (pair, solver) = baseline();
    let system = motor_shaft_load(&pair, shaft(5.0e4, 3.0), 2.0e-3, 1.0e-2);
    let model = Model::new(&system, solver.steps_per_mesh_period);
    assert_eq!(model.map().state_len(), 12);
    let mut y = SVector::<f64, 12>::from_column_slice(&model.static_equilibrium());
    let mut by_hand = y.as_slice().to_vec();
    let h = model.step();
    for n in 0..64 {
        y = rk4_grid_step(&model, 2 * n, h, &y).0;
        let j = 2 * n;
        let k1 = model.derivative_on_grid(j, &by_hand);
        let at = |k: &[f64], f: f64| -> Vec<f64> {
            by_hand.iter().zip(k).map(|(y, k)| y + f * k).collect()
        };
        let k2 = model.derivative_on_grid(j + 1, &at(&k1, 0.5 * h));
        let k3 = model.derivative_on_grid(j + 1, &at(&k2, 0.5 * h));
        let k4 = model.derivative_on_grid(j + 2, &at(&k3, h));
        for i in 0..12 {
            by_hand[i] += (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (h / 6.0);
        }
    }
    // The same arithmetic in the same order: the same bits.
    assert_eq!(y.as_slice(), by_hand.as_slice());
    let wrong = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        GridSystem::<10>::derivative_on_grid(&model, 0, &SVector::<f64, 10>::zeros())
    }));
    assert!(
        wrong.is_err(),
        "a 10-entry state of a 12-entry system is refused"
    );
}

#[test]
fn the_pair_topology_is_the_pair_systems_map() {
    // The pair's kernel is compiled for PairTopology (its sizes are
    // constants); they must be those of the pair's system, read from its map.
    use heligear_core::model::law::{
        Assembled, PairTopology, Topology, PAIR_COORDINATES, PAIR_STATE, PAIR_TRANSLATIONS,
    };
    let (pair, _) = baseline();
    let system = System::of_pair(&pair);
    let map = system.map();
    assert_eq!(map.len(), PAIR_COORDINATES);
    assert_eq!(map.translations, PAIR_TRANSLATIONS);
    assert_eq!(map.state_names().len(), PAIR_STATE);
    let assembled = Assembled::of(&system);
    assert_eq!(assembled.coordinates(), PairTopology.coordinates());
    assert_eq!(assembled.translations(), PairTopology.translations());
    assert_eq!(assembled.meshes(), PairTopology.meshes());
    assert_eq!(assembled.shafts(), PairTopology.shafts());
}
