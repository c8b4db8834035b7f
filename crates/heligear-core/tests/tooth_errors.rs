//! Per-tooth pitch deviations against independent references: the paper's
//! model with a constant error, a linear frequency-domain solution of the
//! same per-pair model, the direct (untabulated) right-hand side, exact
//! spectral bins, contact loss of one tooth, a transmission-error file equal
//! to the sinusoid, and random gears against the ISO 1328-1 formulas.

use crate::common::{baseline_case, rel};
use heligear_core::excitation::ToothErrors;
use heligear_core::geometry::deviations::{cumulative_range, largest_single};
use heligear_core::integrate::rk4_step;
use heligear_core::measures::ShaftMeasure;
use heligear_core::modal::matrices;
use heligear_core::model::{Model, State};
use heligear_core::solve::BatchCase;
use heligear_core::{simulate, simulate_summary, Config};
use nalgebra::{Complex, SMatrix, SVector};
use std::f64::consts::PI;

/// The baseline's contact ratios (docs/model/09-baseline-and-validation.md).
const EPS_A: &str = "1.585717";
const EPS_B: &str = "1.098462";

/// A list of `z` values `f(k)`, `k = 1..=z`, as TOML.
fn list(z: usize, f: impl Fn(f64) -> f64) -> String {
    let v: Vec<String> = (1..=z).map(|k| format!("{:e}", f(k as f64))).collect();
    format!("[{}]", v.join(", "))
}

/// The lumped baseline with per-tooth inputs and the contact ratios.
fn with_teeth(overrides: &[(&str, &str)]) -> heligear_core::Case {
    let mut all = vec![
        ("mesh.transverse_contact_ratio", EPS_A),
        ("mesh.overlap_ratio", EPS_B),
    ];
    all.extend_from_slice(overrides);
    baseline_case(&all)
}

#[test]
fn equal_deviations_on_every_tooth_are_a_constant_mean_error() {
    // Every pinion tooth 2 um ahead of its place, every gear tooth 0.5 um:
    // each pair's error is -(2 + 0.5) um, the paper's model with e_0 = -2.5
    // um. The shares sum to k(t) to a few ulp, and the stable response
    // carries differences of that order: the records agree to 1e-9 of each
    // channel's RMS (measured: 5.8e-12).
    let cycle = [
        ("solver.transient_mesh_periods", "200"),
        ("solver.recorded_mesh_periods", "200"),
    ];
    let mut teeth = cycle.to_vec();
    let (p, g) = (list(25, |_| 2.0), list(40, |_| 0.5));
    teeth.push(("pitch_error.pinion_cumulative_pitch_um", &p));
    teeth.push(("pitch_error.gear_cumulative_pitch_um", &g));
    let per_pair = with_teeth(&teeth);
    let mut mean = cycle.to_vec();
    mean.push(("pitch_error.mean_um", "-2.5"));
    let paper = baseline_case(&mean);
    assert_eq!(per_pair.pair.excitation.period_mesh_periods(), 200);
    assert_eq!(per_pair.pair.excitation.slots(), 3);
    let a = simulate(&per_pair.pair, &per_pair.solver).unwrap();
    let b = simulate(&paper.pair, &paper.solver).unwrap();
    assert_eq!(a.acceleration[0].len(), b.acceleration[0].len());
    let mut worst: f64 = 0.0;
    assert_eq!(b.acceleration.len(), 5);
    for c in 0..5 {
        let rms = b.amplitudes(c).rms;
        for (x, y) in a.acceleration[c].iter().zip(&b.acceleration[c]) {
            worst = worst.max((x - y).abs() / rms);
        }
    }
    assert!(worst < 1e-9, "largest difference {worst:e} of the RMS");
    // Every pair is in contact all the time, as the paper's mesh is.
    let (ca, cb) = (&a.meshes[0].contact, &b.meshes[0].contact);
    assert_eq!(ca.pair_contact_fractions.len(), 200);
    assert!(ca.pair_contact_fractions.iter().all(|&f| f == 1.0));
    assert_eq!(ca.separation_fraction, cb.separation_fraction);
}

/// Cumulative deviations of a pinion and a gear with a runout and a few
/// tooth-to-tooth terms, um.
fn pinion_deviation(k: f64) -> f64 {
    2.0 * (2.0 * PI * k / 25.0 + 0.3).sin() + 0.6 * (2.0 * PI * 7.0 * k / 25.0).cos()
}
fn gear_deviation(k: f64) -> f64 {
    -1.5 * (2.0 * PI * k / 40.0 - 0.8).sin() + 0.4 * (2.0 * PI * 13.0 * k / 40.0).sin()
}

#[test]
fn linear_shaft_orders_match_the_frequency_domain_solution_of_the_pair_model() {
    // Constant k(t) = k_m and the load high enough that no pair separates:
    // the pair forces add to k_m (delta_n - e_eff cos beta_b) with the
    // effective error e_eff(t) = sum_m share_m(t) e_m, a periodic function
    // over the hunting cycle (each pair's error is constant while it
    // meshes, so the mesh damping sees none of it). The steady response at
    // each harmonic of the cycle is H(w) F(w) of the linear system, with
    // F(w) from the DFT of e_eff on the integrator's half-step grid.
    //
    // Tolerance: each pair's contact line changes slope (at ages eps_b,
    // eps_a and eps_a + eps_b after it enters) inside RK4 steps, where the
    // method drops below fourth order. Measured, as a share of the largest
    // channel of each measure (the torsional one): worst over channels and
    // measures 5.8e-3 at 256 steps per mesh period, 2.9e-3 at 512, 7.8e-4
    // at 1024; the torsional channel alone 2.6e-3, 3.3e-4, 4.9e-5 (third
    // order), whose extrapolated limit meets the frequency-domain solution
    // to 1e-5. The transverse channels at shaft orders are small
    // differences of the mesh force and carry the same absolute error. The
    // test holds 256 steps to 1e-2, 1024 to 1.5e-3, and the error to fall
    // at least fourfold between them.
    let (p, g) = (list(25, pinion_deviation), list(40, gear_deviation));
    let errors = [256usize, 1024].map(|spp| shaft_order_error(spp, &p, &g));
    assert!(errors[0] < 1e-2, "256 steps: {:e}", errors[0]);
    assert!(errors[1] < 1.5e-3, "1024 steps: {:e}", errors[1]);
    assert!(errors[0] > 4.0 * errors[1], "{errors:?}");
}

/// The largest difference of the shaft-order amplitudes of a run at `spp`
/// steps per mesh period from the frequency-domain solution, as a share
/// of the largest channel of each measure (measures whose solution is
/// zero are held to 1e-9 of the largest amplitude of all).
fn shaft_order_error(spp: usize, p: &str, g: &str) -> f64 {
    let steps = spp.to_string();
    let case = with_teeth(&[
        ("mesh.stiffness_cos_relative", "[]"),
        ("mesh.stiffness_sin_relative", "[]"),
        ("pitch_error.amplitude_um", "0"),
        ("pitch_error.pinion_cumulative_pitch_um", p),
        ("pitch_error.gear_cumulative_pitch_um", g),
        ("solver.steps_per_mesh_period", &steps),
        ("solver.transient_mesh_periods", "400"),
        ("solver.recorded_mesh_periods", "200"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.meshes[0].contact.separation_fraction, 0.0);
    assert!(sim.meshes[0]
        .contact
        .pair_contact_fractions
        .iter()
        .all(|&f| f == 1.0));
    let pair = &case.pair;
    let teeth = pair.excitation.tooth_errors.as_ref().unwrap();
    let cycle = 200usize;
    let n = 2 * spp * cycle;
    let e_eff: Vec<f64> = (0..n)
        .map(|j| {
            let (shares, errors) = teeth.pairs_at(j as f64 / (2 * spp) as f64);
            shares.iter().zip(&errors).map(|(s, e)| s * e).sum()
        })
        .collect();
    // DFT of e_eff at bin b (b periods per hunting cycle), single-sided.
    let dft = |b: usize| -> Complex<f64> {
        let mut z = Complex::new(0.0, 0.0);
        for (j, e) in e_eff.iter().enumerate() {
            let a = 2.0 * PI * ((b * j) % n) as f64 / n as f64;
            z += Complex::new(a.cos(), -a.sin()) * *e;
        }
        z * (2.0 / n as f64)
    };
    let (m, kb, gv) = matrices(pair);
    let cb = SMatrix::<f64, 5, 5>::from_diagonal(&SVector::<f64, 5>::from([
        pair.pinion.transverse.damping(),
        pair.gear.transverse.damping(),
        pair.pinion.axial.damping(),
        pair.gear.axial.damping(),
        0.0,
    ]));
    let gg = gv * gv.transpose();
    let km = pair.excitation.mesh_stiffness.mean;
    let k = kb + gg * km;
    let c = cb + gg * pair.mesh_damping;
    let cosb = pair.base_helix_angle.cos();
    let wm = pair.mesh_frequency();
    let amplitudes = sim.all_amplitudes();
    assert_eq!(amplitudes.len(), 5);
    // Expected amplitudes [measure][channel].
    let expected: Vec<[f64; 5]> = ShaftMeasure::ALL
        .iter()
        .map(|measure| {
            let order = measure.mesh_order(25, 40);
            let w = wm * order;
            let e = dft((order * cycle as f64).round() as usize);
            let dyn_k = (k - m * (w * w)).map(|v| Complex::new(v, 0.0))
                + c.map(|v| Complex::new(0.0, w * v));
            let q = dyn_k.lu().solve(&gv.map(|v| e * (v * cosb * km))).unwrap();
            std::array::from_fn(|r| q[r].norm() * w * w)
        })
        .collect();
    let overall = expected.iter().flatten().copied().fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (i, want) in expected.iter().enumerate() {
        let scale = want.iter().copied().fold(0.0, f64::max);
        for (ch, a) in amplitudes.iter().enumerate() {
            let got = a.shaft_orders.unwrap()[i];
            let w = want[ch];
            if scale < 1e-9 * overall {
                assert!(
                    got < 1e-9 * overall,
                    "{} {}: {got:e}",
                    sim.map.channels[ch].name,
                    ShaftMeasure::ALL[i].name()
                );
            } else {
                worst = worst.max((got - w).abs() / scale);
            }
        }
    }
    worst
}

#[test]
fn the_tabulated_pairs_are_the_pairs_at_each_instant() {
    // The kernel reads each pair's share and opening from tables indexed by
    // mesh period and grid point; the direct right-hand side computes them
    // from the time. Three mesh periods of RK4 with each agree to rounding
    // (1e-12 of the state's scale; measured 8e-14), across the hand-over of
    // a pair from one slot to the next at every period's end and the wrap
    // of the hunting cycle.
    let (p, g) = (list(25, pinion_deviation), list(40, gear_deviation));
    let case = with_teeth(&[
        ("pitch_error.pinion_cumulative_pitch_um", &p),
        ("pitch_error.gear_cumulative_pitch_um", &g),
        ("solver.transient_mesh_periods", "0"),
        ("solver.recorded_mesh_periods", "200"),
    ]);
    let model = Model::of_pair(&case.pair, 256);
    let h = model.step();
    // Start at mesh period 197, near the end of the cycle, to cross its wrap.
    let start = 197usize;
    let mut direct = State::from_column_slice(&model.static_equilibrium());
    let mut grid = direct;
    for s in 0..3 * 256 {
        let step = start * 256 + s;
        direct = rk4_step(&model, step as f64 * h, h, &direct);
        grid =
            heligear_core::integrate::rk4_grid_step(&model, 2 * (step % (256 * 200)), h, &grid).0;
    }
    let scale = |y: &State, r: std::ops::Range<usize>| r.map(|i| y[i].abs()).fold(0.0, f64::max);
    for i in 0..10 {
        let r = if i < 5 { 0..5 } else { 5..10 };
        let d = (direct[i] - grid[i]).abs() / scale(&direct, r);
        assert!(
            d < 1e-12,
            "entry {i}: {} against {} ({d:e})",
            direct[i],
            grid[i]
        );
    }
}

#[test]
fn per_pair_batches_of_every_width_give_the_same_bits() {
    let (p, g) = (list(25, pinion_deviation), list(40, gear_deviation));
    let scales = ["0.5", "1", "2", "3", "4"];
    let cases: Vec<_> = scales
        .iter()
        .map(|s| {
            with_teeth(&[
                ("pitch_error.pinion_cumulative_pitch_um", &p),
                ("pitch_error.gear_cumulative_pitch_um", &g),
                ("pitch_error.scale", s),
                ("solver.transient_mesh_periods", "0"),
                ("solver.recorded_mesh_periods", "200"),
            ])
        })
        .collect();
    let batch: Vec<BatchCase> = cases
        .iter()
        .map(|c| BatchCase::new(&c.pair, &c.solver))
        .collect();
    let one: Vec<_> = cases
        .iter()
        .map(|c| simulate_summary(&c.pair, &c.solver).unwrap())
        .collect();
    for width in [1, 2, 4, 8] {
        let got = heligear_core::measures::summarize_batch_in(&batch, width).unwrap();
        for (g, o) in got.iter().zip(&one) {
            let g = g.as_ref().unwrap();
            assert_eq!(bits(&g.final_state), bits(&o.final_state));
            assert_eq!(
                bits(&g.metrics().values()),
                bits(&o.metrics().values()),
                "width {width}"
            );
            assert_eq!(
                g.contact[0].pair_contact_fractions,
                o.contact[0].pair_contact_fractions
            );
        }
    }
    // The summary path measures what the full record measures.
    let full = simulate(&cases[2].pair, &cases[2].solver).unwrap();
    assert_eq!(
        bits(&full.metrics().values()),
        bits(&one[2].metrics().values())
    );
}

#[test]
fn a_pure_shaft_order_lands_on_one_bin_of_a_whole_hunting_cycle() {
    // A pure once-per-revolution runout of the pinion (gear perfect), with
    // constant k(t): the response repeats every hunting cycle (200 mesh
    // periods for 25/40), so over whole cycles every line is on a bin of
    // the cycle's harmonics and the bins between are empty to rounding
    // (1e-9 of the line; measured 1.5e-12).
    let p = list(25, |k| 3.0 * (2.0 * PI * k / 25.0).sin());
    let case = with_teeth(&[
        ("mesh.stiffness_cos_relative", "[]"),
        ("mesh.stiffness_sin_relative", "[]"),
        ("pitch_error.amplitude_um", "0"),
        ("pitch_error.pinion_cumulative_pitch_um", &p),
        ("solver.transient_mesh_periods", "400"),
        ("solver.recorded_mesh_periods", "400"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    let torsional = sim.map.torsional(0);
    let spec = sim.spectrum_to_order(torsional, 2.0);
    // Bin of pinion order 1: 1/25 mesh order at 400 recorded periods.
    let bin = 400 / 25;
    let line = spec.amplitude[bin];
    let a = sim.amplitudes(torsional).shaft_orders.unwrap();
    assert!(rel(line, a[0]) < 1e-9, "{line:e} against {:e}", a[0]);
    // Bins off the cycle's harmonics (odd bins: 2 records of the cycle).
    let leak = spec
        .amplitude
        .iter()
        .enumerate()
        .filter(|(k, _)| k % 2 == 1)
        .map(|(_, v)| *v)
        .fold(0.0, f64::max);
    assert!(
        leak < 1e-9 * line,
        "leakage {leak:e} against the line {line:e}"
    );
    // The neighbours of the line are off-harmonic bins too.
    assert!(spec.amplitude[bin - 1] < 1e-9 * line && spec.amplitude[bin + 1] < 1e-9 * line);
    // Below the mesh frequency the runout excites only pinion orders (one
    // per revolution of the pinion): no gear shaft order.
    assert!(a[2] < 1e-9 * a[0] && a[3] < 1e-9 * a[0], "{a:?}");
    // It is the largest line below mesh order 1/2.
    let below: f64 = spec.amplitude[1..200].iter().copied().fold(0.0, f64::max);
    assert_eq!(below, line);
}

#[test]
fn a_tooth_far_behind_its_place_loses_contact_while_its_neighbours_carry_the_load() {
    // Pinion tooth 5 stands 30 um behind its place (a negative deviation
    // opens its pairs); the static deflection is 7.7 um, so each pair with
    // that tooth separates while the pairs before and after it carry the
    // load: the mesh as a whole never separates.
    let p = list(25, |k| if k == 5.0 { -30.0 } else { 0.0 });
    let case = with_teeth(&[
        ("pitch_error.amplitude_um", "0"),
        ("pitch_error.pinion_cumulative_pitch_um", &p),
        ("solver.transient_mesh_periods", "200"),
        ("solver.recorded_mesh_periods", "200"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.meshes[0].contact.separation_fraction, 0.0);
    let f = &sim.meshes[0].contact.pair_contact_fractions;
    assert_eq!(f.len(), 200);
    for (k, &share) in f.iter().enumerate() {
        // Pair k meshes pinion tooth k mod 25 (0-based): tooth 5 is index 4.
        if k % 25 == 4 {
            assert!(
                share < 0.2,
                "pair {k} with the low tooth: in contact {share}"
            );
        } else {
            assert_eq!(share, 1.0, "pair {k}");
        }
    }
    assert!(sim.metrics().meshes[0].min_pair_contact_fraction.unwrap() < 0.2);
    // The opposite sign closes the pair: it carries more, and stays in contact.
    let p = list(25, |k| if k == 5.0 { 30.0 } else { 0.0 });
    let case = with_teeth(&[
        ("pitch_error.amplitude_um", "0"),
        ("pitch_error.pinion_cumulative_pitch_um", &p),
        ("solver.transient_mesh_periods", "200"),
        ("solver.recorded_mesh_periods", "200"),
    ]);
    let sim = simulate(&case.pair, &case.solver).unwrap();
    assert_eq!(sim.meshes[0].contact.pair_contact_fractions[4], 1.0);
}

/// The lumped baseline's config text without its pitch-error sinusoid and
/// sweep, with `extra` TOML appended to `[mesh]`.
fn lumped_without_sinusoid(mesh_extra: &str) -> String {
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let text = text.replace(
        "amplitude_um = 6.5                     # e_r",
        "# amplitude from the file",
    );
    let text = text.replace(
        "backlash_um = 100                      # total normal backlash 2 b_n",
        &format!("backlash_um = 100\n{mesh_extra}"),
    );
    text[..text.find("[sweep]").unwrap()].to_string()
}

#[test]
fn a_transmission_error_file_equal_to_the_sinusoid_gives_the_sinusoids_results() {
    // The paper's e(t) = 6.5 um sin(Omega t), tabulated at 48 points of the
    // mesh cycle. Unloaded, the file is the error: its Fourier fit is the
    // sinusoid to 1e-15. Loaded, the file is the quasi-static response
    // e(t) + F_m / (k(t) cos^2 beta_b): taking the elastic part out again
    // leaves the harmonics of 1/k(t) beyond the fit's 20 (|a_n| / k_m <
    // 0.034 here, so they fall below 1e-25 of the mean) and the rounding of
    // the resampling. Every summary number agrees to 1e-9 (measured: 1.4e-12
    // unloaded, 1.6e-12 loaded).
    let dir = tempfile::tempdir().unwrap();
    let paper = baseline_case(&[]);
    let pair = &paper.pair;
    let cosb = pair.base_helix_angle.cos();
    let fm = pair.mean_mesh_force();
    let k = &pair.excitation.mesh_stiffness;
    for (kind, tol) in [("unloaded", 1e-9), ("loaded", 1e-9)] {
        let mut csv = String::from("cycle_fraction,transmission_error_um\n");
        for i in 0..48 {
            let x = i as f64 / 48.0;
            let mut te = 6.5 * (2.0 * PI * x).sin();
            if kind == "loaded" {
                te += fm / (k.at_phase(2.0 * PI * x) * cosb * cosb) * 1e6;
            }
            csv.push_str(&format!("{x:e},{te:e}\n"));
        }
        std::fs::write(dir.path().join("te.csv"), csv).unwrap();
        let text = lumped_without_sinusoid(&format!(
            "transmission_error_file = \"te.csv\"\ntransmission_error_kind = \"{kind}\""
        ));
        let study = Config::from_toml_str(&text, "te.toml")
            .unwrap()
            .with_base_dir(dir.path())
            .study()
            .unwrap();
        let case = &study.case(0);
        let e = &case.pair.excitation.pitch_error;
        assert!((e.amplitude - 6.5e-6).abs() < tol * 6.5e-6, "{kind}: {e:?}");
        let a = simulate(&case.pair, &case.solver).unwrap().metrics();
        let b = simulate(&paper.pair, &paper.solver).unwrap().metrics();
        for (x, y) in a.values().iter().zip(b.values()) {
            // The metrics without a value (no ISO K_v without the
            // geometric form, no dynamic factor of an unloaded pair).
            if x.is_nan() && y.is_nan() {
                continue;
            }
            assert!(
                (x - y).abs() <= tol * y.abs().max(1e-6),
                "{kind}: {x:e} against {y:e}"
            );
        }
    }
}

#[test]
fn random_gears_meet_their_class_and_the_seed_fixes_the_gear() {
    // The geometric baseline (m_n 3 mm, beta 15 deg, 25/40 teeth): d_p =
    // 25 * 3 / cos 15 = 77.646 mm, d_g = 124.233 mm. ISO 1328-1:2013 class 6:
    // f_pT = (0.001 d + 0.4 m_n + 5) sqrt 2, F_pT = (0.002 d + 0.55 sqrt d +
    // 0.7 m_n + 12) sqrt 2, rounded to 0.5 um below 10 um and to 1 um above.
    let iso = |d: f64| {
        let f = (0.001 * d + 0.4 * 3.0 + 5.0) * 2f64.sqrt();
        let cap = (0.002 * d + 0.55 * d.sqrt() + 0.7 * 3.0 + 12.0) * 2f64.sqrt();
        let round = |v: f64| {
            if v > 10.0 {
                v.round()
            } else {
                (v * 2.0).round() / 2.0
            }
        };
        (round(f), round(cap))
    };
    let d = [
        25.0 * 3.0 / 15f64.to_radians().cos(),
        40.0 * 3.0 / 15f64.to_radians().cos(),
    ];
    let draw = |seed: u32, members: &str| -> ToothErrors {
        let text = include_str!("../../../configs/baseline.toml");
        let mut config = Config::from_toml_str(text, "baseline.toml").unwrap();
        let mut t = config.table().clone();
        t.remove("sweep");
        config = config.with_table(t);
        let mut random = toml::Table::new();
        random.insert("class".into(), toml::Value::Integer(6));
        random.insert("seed".into(), toml::Value::Integer(seed.into()));
        random.insert("members".into(), toml::Value::String(members.into()));
        config
            .set_value("pitch_error.random", toml::Value::Table(random))
            .unwrap();
        let study = config.study().unwrap();
        study.case(0).pair.excitation.tooth_errors.clone().unwrap()
    };
    for seed in 0..40 {
        let t = draw(seed, "both");
        for (dev, d) in [(&t.pinion, d[0]), (&t.gear, d[1])] {
            let (f, cap) = iso(d);
            let um: Vec<f64> = dev.iter().map(|v| v * 1e6).collect();
            assert!(
                largest_single(&um) <= f,
                "seed {seed}: f_p {} > {f}",
                largest_single(&um)
            );
            assert!(
                cumulative_range(&um) <= cap,
                "seed {seed}: F_p {} > {cap}",
                cumulative_range(&um)
            );
            // A gear of the class uses a good part of its tolerances.
            assert!(
                cumulative_range(&um) > 0.2 * cap,
                "seed {seed}: F_p {}",
                cumulative_range(&um)
            );
        }
        assert_eq!(t, draw(seed, "both"), "seed {seed} repeats");
    }
    // The same draw on every machine: these digits come from ChaCha8 and
    // libm, not from the platform.
    let t = draw(7, "pinion");
    assert!(t.gear.iter().all(|&v| v == 0.0));
    let first: Vec<String> = t.pinion[..3].iter().map(|v| format!("{:.6e}", v)).collect();
    assert_eq!(first, PINNED_SEED_7, "drawn {:?}", &t.pinion[..3]);
    assert_ne!(draw(8, "pinion").pinion, t.pinion);
}

/// The first three cumulative deviations (m) of the pinion drawn with seed 7,
/// class 6, on the geometric baseline.
const PINNED_SEED_7: [&str; 3] = ["3.018685e-6", "1.806221e-6", "4.040598e-6"];

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}
