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

use heligear_core::model::Model;
use heligear_core::params::{GearPair, Support};
use heligear_core::solve::{simulate_batch, simulate_system, BatchCase, InitialState};
use heligear_core::system::{Body, Coupling, CouplingKind, System};
use heligear_core::{simulate, Config, SolverSettings};
use nalgebra::{DMatrix, DVector};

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
    for (name, inertia) in [("motor", jm), ("load", jl)] {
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
            kind: coupling,
        },
        Coupling {
            name: "output".into(),
            bodies: [1, 3],
            kind: CouplingKind::Rigid,
        },
    ];
    s.drive.driving = 2;
    s.drive.braking = 3;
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
