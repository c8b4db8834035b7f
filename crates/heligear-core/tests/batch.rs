//! The batched kernel against the one-case path and the textbook RK4:
//! bit for bit, for every batch width, diverging lanes, thread counts, and
//! the summary path against the full record.

// The reference indexes several records with the same step `p`.
#![allow(clippy::needless_range_loop)]

use heligear_core::integrate::rk4_grid_step;
use heligear_core::measures::{
    simulate_summary_from, spectrum, summarize_batch, summarize_batch_in,
};
use heligear_core::model::{Model, State};
use heligear_core::solve::StateNames;
use heligear_core::solve::{
    check_state, plan_batches, simulate_batch, simulate_batch_in, simulate_from, BatchCase,
    IncompatibleBatch, InitialState, MeshRecord, Simulation, SolverSettings, LANES,
};
use heligear_core::study::sweep::{for_each_case, for_each_case_summary};
use heligear_core::{Case, Config, GearPair, SimulationError};
use std::sync::Mutex;

/// The textbook path, as `simulate_from` was written before the batched
/// kernel: `rk4_grid_step` on the pair's `Model`, outputs from
/// `Model::mesh`. Kept here as the reference of the kernel.
fn reference(
    pair: &GearPair,
    solver: &SolverSettings,
    initial: InitialState,
) -> Result<Simulation, SimulationError> {
    let spp = solver.steps_per_mesh_period;
    let model = Model::of_pair(pair, spp);
    let names = StateNames::of(model.map());
    let h = model.step();
    let limit = solver.divergence_limit();
    let mut y = match initial {
        InitialState::StaticEquilibrium => State::from_column_slice(&model.static_equilibrium()),
        InitialState::Given(s) => State::from_column_slice(&s),
    };
    check_state(|i| y[i], &names, 0, h * 0.0, limit)?;
    let mut step: u64 = 0;
    for period in 0..solver.transient_mesh_periods {
        for p in 0..spp {
            y = rk4_grid_step(&model, 2 * p, h, &y).0;
        }
        step += spp as u64;
        check_state(|i| y[i], &names, period + 1, step as f64 * h, limit)?;
    }
    let mut mesh = MeshRecord {
        shaft_teeth: None,
        static_normal_force: pair.static_normal_force(),
        flank_contact_transmission_error: pair.flank_contact_transmission_error(),
        ..MeshRecord::default()
    };
    let mut sim = Simulation {
        map: model.map_arc(),
        mesh_frequency_hz: pair.mesh_frequency_hz(),
        steps_per_mesh_period: spp,
        recorded_mesh_periods: solver.recorded_mesh_periods,
        period_mesh_periods: 1,
        shaft_teeth: None,
        time: Vec::new(),
        acceleration: vec![Vec::new(); 5],
        meshes: Vec::new(),
        angular_acceleration: vec![Vec::new(); 2],
        state: vec![Vec::new(); 10],
        poincare: Vec::new(),
        final_state: Vec::new(),
        supports: heligear_core::solve::SupportLaw::of(&model),
    };
    let error_acc: Vec<f64> = (0..spp)
        .map(|p| model.table(0).error_acceleration(p))
        .collect();
    let b = pair.half_backlash;
    let (mut apart, mut back) = (0usize, 0usize);
    for period in 0..solver.recorded_mesh_periods {
        sim.poincare.push(y.as_slice().to_vec());
        for p in 0..spp {
            let (next, dy) = rk4_grid_step(&model, 2 * p, h, &y);
            let ex = model.table(0).at(2 * p);
            let m = model.mesh(0, &ex, y.as_slice());
            sim.time.push((step + p as u64) as f64 * h);
            for c in 0..4 {
                sim.acceleration[c].push(dy[5 + c]);
            }
            sim.acceleration[4].push(dy[9] - error_acc[p]);
            mesh.force.push(m.force);
            mesh.contact_force.push(m.contact_force);
            mesh.deflection.push(m.deflection);
            mesh.transmission_error.push(y[4] - ex.error);
            for (body, series) in sim.angular_acceleration.iter_mut().enumerate() {
                series.push(model.angular_acceleration(body, |_| m.force, |i| y[i]));
            }
            for (i, s) in sim.state.iter_mut().enumerate() {
                s.push(y[i]);
            }
            if m.deflection.abs() <= b {
                apart += 1;
            } else if m.deflection < -b {
                back += 1;
            }
            y = next;
        }
        step += spp as u64;
        check_state(
            |i| y[i],
            &names,
            solver.transient_mesh_periods + period + 1,
            step as f64 * h,
            limit,
        )?;
    }
    let n = sim.time.len();
    mesh.contact.separation_fraction = apart as f64 / n as f64;
    mesh.contact.backside_fraction = back as f64 / n as f64;
    sim.meshes.push(mesh);
    sim.final_state = y.as_slice().to_vec();
    Ok(sim)
}

/// Bit patterns, so that `-0.0 != 0.0` and NaNs compare.
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn assert_same(a: &Simulation, b: &Simulation, what: &str) {
    assert_eq!(bits(&a.time), bits(&b.time), "{what}: time");
    assert_eq!(a.state.len(), 10);
    for i in 0..10 {
        assert_eq!(bits(&a.state[i]), bits(&b.state[i]), "{what}: state {i}");
    }
    assert_eq!(a.acceleration.len(), 5);
    for c in 0..5 {
        assert_eq!(
            bits(&a.acceleration[c]),
            bits(&b.acceleration[c]),
            "{what}: channel {c}"
        );
    }
    let (ma, mb) = (&a.meshes[0], &b.meshes[0]);
    assert_eq!(bits(&ma.force), bits(&mb.force), "{what}: mesh force");
    assert_eq!(
        bits(&ma.contact_force),
        bits(&mb.contact_force),
        "{what}: contact force"
    );
    assert_eq!(
        bits(&ma.deflection),
        bits(&mb.deflection),
        "{what}: deflection"
    );
    assert_eq!(
        bits(&ma.transmission_error),
        bits(&mb.transmission_error),
        "{what}: transmission error"
    );
    for body in 0..2 {
        assert_eq!(
            bits(&a.angular_acceleration[body]),
            bits(&b.angular_acceleration[body]),
            "{what}: body {body}"
        );
    }
    assert_eq!(
        bits(&a.final_state),
        bits(&b.final_state),
        "{what}: final state"
    );
    let pa: Vec<f64> = a.poincare.iter().flatten().copied().collect();
    let pb: Vec<f64> = b.poincare.iter().flatten().copied().collect();
    assert_eq!(bits(&pa), bits(&pb), "{what}: poincare");
    assert_eq!(
        ma.contact.separation_fraction.to_bits(),
        mb.contact.separation_fraction.to_bits(),
        "{what}"
    );
    assert_eq!(
        ma.contact.backside_fraction.to_bits(),
        mb.contact.backside_fraction.to_bits(),
        "{what}"
    );
}

/// Seven lanes that differ in every way a sweep varies them: pitch-error
/// scale (0 to 11, two of them with teeth separating), speed (so the
/// step size), backlash, damping, and one given initial state.
fn lanes() -> (Vec<Case>, Vec<InitialState>) {
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
    config.set("solver.steps_per_mesh_period", "128").unwrap();
    config.set("solver.transient_mesh_periods", "12").unwrap();
    config.set("solver.recorded_mesh_periods", "4").unwrap();
    let mut cases = config.study().unwrap().into_cases();
    cases[2].pair.pinion_speed_rpm = 2300.0;
    cases[3].pair.half_backlash = 0.0;
    cases[4].pair.mesh_damping *= 0.2;
    cases[5].pair.excitation.pitch_error.amplitude *= 8.0;
    cases[6].pair.pinion_torque = 20.0;
    let mut initial = vec![InitialState::StaticEquilibrium; cases.len()];
    let mut given = Model::of_pair(&cases[1].pair, 128).static_equilibrium();
    given[9] = 0.05;
    initial[1] = InitialState::given(&given);
    (cases, initial)
}

#[test]
fn one_case_path_is_bit_identical_to_textbook_rk4() {
    let (cases, initial) = lanes();
    for (c, init) in cases.iter().zip(&initial) {
        let fast = simulate_from(&c.pair, &c.solver, init.clone()).unwrap();
        let slow = reference(&c.pair, &c.solver, init.clone()).unwrap();
        assert_same(&fast, &slow, &c.name);
    }
}

#[test]
fn batched_lanes_are_bit_identical_to_one_case_path() {
    let (cases, initial) = lanes();
    let one: Vec<Simulation> = cases
        .iter()
        .zip(&initial)
        .map(|(c, i)| reference(&c.pair, &c.solver, i.clone()).unwrap())
        .collect();
    // Every kernel width (1, 2, 4 and 8 lanes, in the AVX2 and AVX-512
    // copies where the CPU has them) and the padded chunks (3 in the 4-lane
    // kernel, 5 and 7 in the 8-lane one).
    for width in [1, 2, 3, 4, 5, 7, 8] {
        let batch: Vec<BatchCase> = cases
            .iter()
            .zip(&initial)
            .map(|(c, i)| BatchCase {
                initial: i.clone(),
                ..BatchCase::new(&c.pair, &c.solver)
            })
            .collect();
        let got = simulate_batch_in(&batch, width).unwrap();
        for (k, (g, r)) in got.iter().zip(&one).enumerate() {
            assert_same(g.as_ref().unwrap(), r, &format!("width {width}, lane {k}"));
        }
        let summaries = summarize_batch_in(&batch, width).unwrap();
        for (k, (s, r)) in summaries.iter().zip(&one).enumerate() {
            let s = s.as_ref().unwrap();
            assert_eq!(
                bits(&s.metrics().values()),
                bits(&r.metrics().values()),
                "summary, width {width}, lane {k}"
            );
            assert_eq!(bits(&s.final_state), bits(&r.final_state));
        }
    }
}

#[test]
fn summary_metrics_are_bit_identical_to_full_metrics() {
    let (cases, initial) = lanes();
    let batch: Vec<BatchCase> = cases
        .iter()
        .zip(&initial)
        .map(|(c, i)| BatchCase {
            initial: i.clone(),
            ..BatchCase::new(&c.pair, &c.solver)
        })
        .collect();
    let summaries = summarize_batch(&batch).unwrap();
    for ((c, init), s) in cases.iter().zip(&initial).zip(&summaries) {
        let full = reference(&c.pair, &c.solver, init.clone()).unwrap();
        let s = s.as_ref().unwrap();
        assert_eq!(
            bits(&s.metrics().values()),
            bits(&full.metrics().values()),
            "{}",
            c.name
        );
        let one = simulate_summary_from(&c.pair, &c.solver, init.clone()).unwrap();
        assert_eq!(&one, s, "{}", c.name);
        assert_eq!(bits(&one.final_state), bits(&full.final_state));
        let all = full.all_amplitudes();
        for (k, &z) in all.iter().enumerate() {
            let (x, y) = (s.amplitudes(k), full.amplitudes(k));
            for (a, b) in [(x, y), (y, z)] {
                assert_eq!(a.mean.to_bits(), b.mean.to_bits());
                assert_eq!(a.rms.to_bits(), b.rms.to_bits());
                assert_eq!(a.peak.to_bits(), b.peak.to_bits());
                assert_eq!(bits(&a.mesh_orders), bits(&b.mesh_orders));
            }
        }
    }
    // The lanes really differ: the separating and back-side cases.
    assert!(summaries
        .iter()
        .any(|s| s.as_ref().unwrap().contact[0].separation_fraction > 0.0));
}

#[test]
fn a_diverging_lane_fails_alone_with_the_one_case_error() {
    let (mut cases, _) = lanes();
    // Negative mesh damping: the mesh mode grows until the 10 mm guard.
    cases[2].pair.mesh_damping = -2.0e4;
    cases[3].solver.divergence_limit_nm = 1;
    let batch: Vec<BatchCase> = cases[..LANES]
        .iter()
        .map(|c| BatchCase::new(&c.pair, &c.solver))
        .collect();
    let got = simulate_batch(&batch).unwrap();
    // The 8-lane kernel too (its four last lanes repeat the fourth case).
    for (g, w) in got.iter().zip(simulate_batch_in(&batch, 8).unwrap()) {
        match (g, w) {
            (Ok(g), Ok(w)) => assert_same(g, &w, "8 lanes"),
            (Err(g), Err(w)) => assert_eq!(g, &w),
            _ => panic!("the 8-lane kernel disagrees on a failure"),
        }
    }
    for (c, g) in cases[..LANES].iter().zip(&got) {
        let r = reference(&c.pair, &c.solver, InitialState::StaticEquilibrium);
        match (g, &r) {
            (Ok(g), Ok(r)) => assert_same(g, r, &c.name),
            (Err(g), Err(r)) => assert_eq!(g, r, "{}", c.name),
            _ => panic!(
                "{}: batch {:?} vs one-case {:?}",
                c.name,
                g.is_ok(),
                r.is_ok()
            ),
        }
    }
    assert!(got[2].is_err() && got[3].is_err() && got[0].is_ok() && got[1].is_ok());
}

#[test]
fn sweep_results_do_not_depend_on_thread_count() {
    let (cases, _) = lanes();
    let run = |threads| {
        let out = Mutex::new(vec![Vec::new(); cases.len()]);
        for_each_case_summary(&cases, Some(threads), None, |c, r| {
            out.lock().unwrap()[c.index] = bits(&r.unwrap().metrics().values());
        })
        .unwrap();
        out.into_inner().unwrap()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    let full = Mutex::new(vec![Vec::new(); cases.len()]);
    for_each_case(&cases, Some(2), None, |c, r| {
        full.lock().unwrap()[c.index] = bits(&r.unwrap().metrics().values());
    })
    .unwrap();
    assert_eq!(one, full.into_inner().unwrap());
}

#[test]
fn folded_mesh_orders_agree_with_the_fft_to_rounding() {
    // The documented bound of `MeshOrderBasis`: the fold adds `recorded`
    // terms and the DFT `spp`, rustfft's error grows as log2(n); the
    // difference stays below (recorded + spp + log2 n) eps mean|a|.
    let (cases, _) = lanes();
    for c in &cases {
        let sim = simulate_from(&c.pair, &c.solver, InitialState::StaticEquilibrium).unwrap();
        let (spp, rec) = (sim.steps_per_mesh_period, sim.recorded_mesh_periods);
        let n = spp * rec;
        for ch in 0..sim.map.channels.len() {
            let a = sim.channel(ch);
            let fft = spectrum::amplitude_spectrum(a);
            let mean_abs = a.iter().map(|v| v.abs()).sum::<f64>() / n as f64;
            let bound = (rec + spp + n.ilog2() as usize) as f64 * f64::EPSILON * mean_abs;
            let got = sim.amplitudes(ch).mesh_orders;
            for k in 1..=3 {
                let want = fft[k * rec];
                assert!(
                    (got[k - 1] - want).abs() <= bound,
                    "{} channel {ch} order {k}: {} vs {want}",
                    c.name,
                    got[k - 1]
                );
            }
        }
    }
}

#[test]
fn batches_group_compatible_cases_in_case_order() {
    let a = SolverSettings::default();
    let b = SolverSettings {
        recorded_mesh_periods: 64,
        ..a
    };
    let c = SolverSettings {
        divergence_limit_nm: 5,
        ..a
    };
    let pair = lanes().0[0].pair.clone();
    let solvers = [&a, &b, &a, &c, &b, &a, &a, &a];
    let cases: Vec<BatchCase> = solvers.iter().map(|s| BatchCase::new(&pair, s)).collect();
    assert_eq!(
        plan_batches(&cases, 4),
        vec![vec![0, 2, 3, 5], vec![1, 4], vec![6, 7]]
    );
    let mixed = [cases[0].clone(), cases[1].clone()];
    assert_eq!(
        simulate_batch(&mixed).unwrap_err(),
        IncompatibleBatch { case: 1 }
    );
}

#[test]
fn a_stop_request_ends_every_lane_of_a_batch_as_interrupted() {
    let (cases, _) = lanes();
    let stop = std::sync::atomic::AtomicBool::new(true);
    let batch: Vec<BatchCase> = cases
        .iter()
        .map(|c| BatchCase::new(&c.pair, &c.solver).with_stop(Some(&stop)))
        .collect();
    for results in [
        summarize_batch(&batch)
            .unwrap()
            .into_iter()
            .map(|r| r.map(|_| ()))
            .collect::<Vec<_>>(),
        simulate_batch(&batch)
            .unwrap()
            .into_iter()
            .map(|r| r.map(|_| ()))
            .collect(),
    ] {
        assert_eq!(results.len(), cases.len());
        for r in results {
            // Checked after the first mesh period.
            assert!(
                matches!(r, Err(SimulationError::Interrupted { mesh_period: 1, .. })),
                "{r:?}"
            );
        }
    }
    // Not set: the batch runs to its end.
    let go = std::sync::atomic::AtomicBool::new(false);
    let batch: Vec<BatchCase> = cases
        .iter()
        .map(|c| BatchCase::new(&c.pair, &c.solver).with_stop(Some(&go)))
        .collect();
    assert!(summarize_batch(&batch).unwrap().iter().all(Result::is_ok));
}

#[test]
fn a_case_fingerprint_names_its_physics_not_its_place_in_the_sweep() {
    // The same scale at two places of a sweep has one fingerprint; another
    // scale, another torque or another step count has another. The study's
    // fingerprint is not any case's.
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
    config.set("sweep.pitch_error.scale", "[1, 3, 1]").unwrap();
    let study = config.study().unwrap();
    let f: Vec<String> = (0..3).map(|k| study.case_fingerprint(k)).collect();
    assert_eq!(f[0], f[2]);
    assert_ne!(f[0], f[1]);
    assert!(f.iter().all(|h| h.len() == 16));
    assert!(!f.contains(&study.fingerprint()));
    for (path, value) in [
        ("operating.pinion_torque_nm", "150"),
        ("solver.steps_per_mesh_period", "384"),
        ("output.timeseries_mesh_periods", "2"),
    ] {
        let mut other = config.clone();
        other.set(path, value).unwrap();
        let other = other.study().unwrap();
        assert_ne!(other.case_fingerprint(0), f[0], "{path}");
        assert_ne!(other.fingerprint(), study.fingerprint(), "{path}");
    }
    // The title changes neither.
    let mut titled = config.clone();
    titled.set("title", "\"another title\"").unwrap();
    let titled = titled.study().unwrap();
    assert_eq!(titled.case_fingerprint(0), f[0]);
    assert_eq!(titled.fingerprint(), study.fingerprint());
}
