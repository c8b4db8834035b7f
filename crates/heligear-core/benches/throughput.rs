//! Throughput figures for `bench/README.md`: medians of repeated runs,
//! printed as a table (ns per RK4 step, cases per second).
//!
//! `cargo bench -p heligear-core --bench throughput` (optional argument:
//! repetitions, default 7).

#[path = "common.rs"]
mod common;

use common::{models, studies};
use heligear_core::layout::{csv, SummaryRecord, SummarySchema};
use heligear_core::measures::summarize_batch_in;
use heligear_core::solve::{instruction_set, lanes, BatchCase, Kernel, LaneState};
use heligear_core::study::outcome::Outcome;
use heligear_core::study::sweep::{for_each_case, for_each_case_summary, run, RunOptions};
use heligear_core::{simulate, simulate_summary, Case};
use std::hint::black_box;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Median wall time of `f` over `reps` runs, s (the minimum goes to stderr,
/// as the figure of a quiet machine).
fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .collect();
    let min = t.iter().copied().fold(f64::INFINITY, f64::min);
    let med = median(t);
    eprintln!("  (min/median {:.3})", min / med);
    med
}

/// The cases of `configs/measured-pitch.toml` at pitch-error scales 0.5
/// to 2 (per-tooth errors, 8 cases).
/// A config of the repository's `configs/`, with `assignments` applied and
/// its sweep replaced by 8 pitch-error scales.
fn eight_scales(file: &str, assignments: &[&str]) -> Vec<Case> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(file);
    let mut config = heligear_core::Config::from_path(&path).unwrap();
    for a in assignments {
        config.set_assignment(a).unwrap();
    }
    let scales = [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25].map(toml::Value::Float);
    let mut sweep = toml::Table::new();
    sweep.insert(
        "pitch_error.scale".into(),
        toml::Value::Array(scales.to_vec()),
    );
    config
        .set_value("sweep", toml::Value::Table(sweep))
        .unwrap();
    config.study().unwrap().into_cases()
}

/// `configs/measured-pitch.toml` at 8 scales of its measured deviations.
fn measured_pitch() -> Vec<Case> {
    eight_scales("measured-pitch.toml", &[])
}

/// The baseline pair with 37/89 teeth (a hunting-tooth cycle of 3,293 mesh
/// periods), 8 cases of the pitch-error scale, transient and record one
/// cycle each; with `per_tooth` random gears of class 5 on both members.
fn long_cycle(per_tooth: bool) -> Vec<Case> {
    let mut assignments = vec![
        "pinion.teeth=37",
        "gear.teeth=89",
        "solver.transient_mesh_periods=3293",
        "solver.recorded_mesh_periods=3293",
    ];
    if per_tooth {
        assignments.push("pitch_error.random={class = 5, seed = 1, members = \"both\"}");
    }
    eight_scales("baseline.toml", &assignments)
}

fn steps(case: &Case) -> f64 {
    let s = &case.solver;
    ((s.transient_mesh_periods + s.recorded_mesh_periods) * s.steps_per_mesh_period) as f64
}

fn kernel_ns<const L: usize>(cases: &[Case], reps: usize) -> f64 {
    let m = models::<L>(cases);
    let k = Kernel::<L, 1>::new(&m);
    let periods = 400;
    let t = time(reps, || {
        let mut y: LaneState<L> = k.static_equilibrium(&m);
        for _ in 0..periods {
            k.period(&mut y);
        }
        black_box(y);
    });
    t * 1e9 / (periods * 256 * L) as f64
}

/// One timed run of the kernel alone, ns per step per case.
fn kernel_once<const L: usize>(cases: &[Case]) -> f64 {
    kernel_terms_once::<L, 1>(cases)
}

/// [`kernel_once`] for a kernel of `S` mesh-force terms (the tooth pairs
/// of per-tooth errors), over at least 400 mesh periods of whole cycles.
fn kernel_terms_once<const L: usize, const S: usize>(cases: &[Case]) -> f64 {
    let m = models::<L>(cases);
    let k = Kernel::<L, S>::new(&m);
    let cycles = 400usize.div_ceil(k.period_mesh_periods());
    let periods = cycles * k.period_mesh_periods();
    let mut y: LaneState<L> = k.static_equilibrium(&m);
    let t = Instant::now();
    for _ in 0..cycles {
        k.period(&mut y);
    }
    black_box(y);
    t.elapsed().as_secs_f64() * 1e9 / (periods * 256 * L) as f64
}

fn main() {
    let reps: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(7);
    let (base, sweep) = studies();
    let case = &base[1];
    // `summary-csv CONFIG`: the summary rows of a config's sweep (batched,
    // summary-only), to compare with `heligear sweep --summary-only`.
    if let Some(i) = std::env::args().position(|a| a == "summary-csv") {
        let path = std::env::args().nth(i + 1).expect("summary-csv CONFIG");
        let study = heligear_core::Config::from_path(std::path::Path::new(&path))
            .unwrap()
            .study()
            .unwrap();
        let schema = SummarySchema::of(&study);
        let rows = std::sync::Mutex::new(std::collections::BTreeMap::new());
        run(
            &study,
            &Default::default(),
            &RunOptions::default(),
            |o: Outcome| {
                let line = csv::summary_line(&schema, &SummaryRecord::of(&study, &o));
                rows.lock().unwrap().insert(o.key, line);
            },
        )
        .unwrap();
        print!("{}", csv::header_line(&schema.header()));
        print!(
            "{}",
            rows.into_inner().unwrap().into_values().collect::<String>()
        );
        return;
    }
    // `kernels`: the kernel alone at each width, alternating, fastest of
    // repeated runs (the figure of a quiet machine).
    if std::env::args().any(|a| a == "kernels") {
        let mut best = [f64::INFINITY; 5];
        for _ in 0..reps {
            let t = [
                kernel_once::<1>(&base[1..]),
                kernel_once::<2>(&base),
                kernel_once::<4>(&base),
                kernel_once::<8>(&base),
                kernel_once::<16>(&base),
            ];
            for (b, t) in best.iter_mut().zip(t) {
                *b = b.min(t);
            }
        }
        for (l, b) in [1, 2, 4, 8, 16].iter().zip(best) {
            println!("| kernel only, {l} lanes, fastest of {reps} | {b:.2} ns/step/case |");
        }
        return;
    }
    // `pairs`: per-tooth errors (configs/measured-pitch.toml: three tooth
    // pairs per stage over the 200-period hunting cycle) beside the
    // paper's sinusoid (the baseline), alternating, fastest of repeated
    // runs: the kernel alone and whole cases on the summary path.
    if std::env::args().any(|a| a == "pairs") {
        let teeth = measured_pitch();
        let sine: Vec<BatchCase> = (0..8)
            .map(|l| &base[l % base.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        let pairs: Vec<BatchCase> = (0..8)
            .map(|l| &teeth[l % teeth.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        fn batch(cases: &[Case]) -> Vec<BatchCase<'_>> {
            cases
                .iter()
                .take(8)
                .map(|c| BatchCase::new(&c.pair, &c.solver))
                .collect()
        }
        let (long_sine_cases, long_pairs_cases) = (long_cycle(false), long_cycle(true));
        let (long_sine, long_pairs) = (batch(&long_sine_cases), batch(&long_pairs_cases));
        let nl = steps(&long_sine_cases[0]);
        let mut best = [f64::INFINITY; 12];
        let once = |f: &dyn Fn()| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        };
        let (ns, np) = (steps(&base[1]), steps(&teeth[0]));
        let wide = lanes();
        for _ in 0..reps {
            let t = [
                kernel_once::<1>(&base[1..]),
                kernel_terms_once::<1, 3>(&teeth),
                match wide {
                    8 => kernel_once::<8>(&base),
                    _ => kernel_once::<4>(&base),
                },
                match wide {
                    8 => kernel_terms_once::<8, 3>(&teeth),
                    _ => kernel_terms_once::<4, 3>(&teeth),
                },
                once(&|| drop(black_box(simulate_summary(&base[1].pair, &base[1].solver)))) * 1e9
                    / ns,
                once(&|| {
                    drop(black_box(simulate_summary(
                        &teeth[0].pair,
                        &teeth[0].solver,
                    )))
                }) * 1e9
                    / np,
                once(&|| drop(black_box(summarize_batch_in(&sine, wide)))) * 1e9 / (8.0 * ns),
                once(&|| drop(black_box(summarize_batch_in(&pairs, wide)))) * 1e9 / (8.0 * np),
                once(&|| drop(black_box(simulate(&base[1].pair, &base[1].solver)))) * 1e9 / ns,
                once(&|| drop(black_box(simulate(&teeth[0].pair, &teeth[0].solver)))) * 1e9 / np,
                once(&|| drop(black_box(summarize_batch_in(&long_sine, wide)))) * 1e9 / (8.0 * nl),
                once(&|| drop(black_box(summarize_batch_in(&long_pairs, wide)))) * 1e9 / (8.0 * nl),
            ];
            for (b, t) in best.iter_mut().zip(t) {
                *b = b.min(t);
            }
        }
        println!("per-tooth errors (3 pairs) beside the sinusoid, ns per step per case, fastest of {reps}, kernel on {}", instruction_set());
        println!("| measure | sinusoid | per-tooth | ratio |");
        println!("|---|---|---|---|");
        let rows = [
            "kernel only, one case".to_string(),
            format!("kernel only, {wide} lanes"),
            "summary path, one case".to_string(),
            format!("summary path, 8 cases in {wide} lanes"),
            "full record, one case".to_string(),
            format!("summary path, 8 cases in {wide} lanes, 37/89 teeth"),
        ];
        for (k, what) in rows.iter().enumerate() {
            let (a, b) = (best[2 * k], best[2 * k + 1]);
            println!("| {what} | {a:.2} | {b:.2} | {:.2} |", b / a);
        }
        return;
    }
    // `summaries`: whole baseline cases on the summary path, one case and 8
    // in the 4- and 8-lane kernels, alternating, fastest of repeated runs.
    if std::env::args().any(|a| a == "summaries") {
        let eight: Vec<BatchCase> = (0..8)
            .map(|l| &base[l % base.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        let mut best = [f64::INFINITY; 3];
        for _ in 0..reps {
            let once = |f: &dyn Fn()| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            };
            let t = [
                once(&|| drop(black_box(simulate_summary(&case.pair, &case.solver)))),
                once(&|| drop(black_box(summarize_batch_in(&eight, 4)))) / 8.0,
                once(&|| drop(black_box(summarize_batch_in(&eight, 8)))) / 8.0,
            ];
            for (b, t) in best.iter_mut().zip(t) {
                *b = b.min(t);
            }
        }
        let n = steps(case);
        for (what, b) in ["one case", "8 cases, 4 lanes", "8 cases, 8 lanes"]
            .iter()
            .zip(best)
        {
            println!(
                "| summary path, {what}, fastest of {reps} | {:.2} ns/step/case |",
                b * 1e9 / n
            );
        }
        return;
    }
    // `profile-batch` / `profile-one` (and `profile-pairs-batch` /
    // `profile-pairs-one`, per-tooth errors): one run only, for
    // `valgrind --tool=callgrind`.
    if let Some(mode) = std::env::args().find(|a| a.starts_with("profile")) {
        let batch: Vec<BatchCase> = (0..lanes())
            .map(|l| &base[l % base.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        let teeth = measured_pitch();
        let pairs: Vec<BatchCase> = (0..lanes())
            .map(|l| &teeth[l % teeth.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        match mode.as_str() {
            "profile-batch" => drop(black_box(summarize_batch_in(&batch, lanes()).unwrap())),
            "profile-pairs-batch" => drop(black_box(summarize_batch_in(&pairs, lanes()).unwrap())),
            "profile-pairs-one" => drop(black_box(
                simulate_summary(&teeth[0].pair, &teeth[0].solver).unwrap(),
            )),
            _ => drop(black_box(
                simulate_summary(&case.pair, &case.solver).unwrap(),
            )),
        }
        return;
    }
    let n = steps(case);
    println!(
        "heligear throughput, median of {reps} runs; kernel on {} ({} lanes per batch)",
        instruction_set(),
        lanes()
    );
    println!("| measure | value |");
    println!("|---|---|");
    println!(
        "| kernel only, 1 lane | {:.1} ns/step |",
        kernel_ns::<1>(&base[1..], reps)
    );
    println!(
        "| kernel only, 2 lanes | {:.1} ns/step/case |",
        kernel_ns::<2>(&base, reps)
    );
    println!(
        "| kernel only, 4 lanes | {:.1} ns/step/case |",
        kernel_ns::<4>(&base, reps)
    );
    println!(
        "| kernel only, 8 lanes | {:.1} ns/step/case |",
        kernel_ns::<8>(&base, reps)
    );
    println!(
        "| kernel only, 16 lanes | {:.1} ns/step/case |",
        kernel_ns::<16>(&base, reps)
    );
    let t = time(reps, || {
        black_box(simulate_summary(&case.pair, &case.solver).unwrap());
    });
    println!(
        "| one baseline case, simulate_summary | {:.1} ns/step ({:.2} ms) |",
        t * 1e9 / n,
        t * 1e3
    );
    let t = time(reps, || {
        drop(black_box(simulate(&case.pair, &case.solver).unwrap()))
    });
    println!(
        "| one baseline case, simulate (full record) | {:.1} ns/step ({:.2} ms) |",
        t * 1e9 / n,
        t * 1e3
    );
    // Eight baseline cases (the seven scales and the first again), in the
    // 4-lane and the 8-lane kernel.
    let eight: Vec<BatchCase> = (0..8)
        .map(|l| &base[l % base.len()])
        .map(|c| BatchCase::new(&c.pair, &c.solver))
        .collect();
    for width in [4, 8] {
        let t = time(reps, || {
            drop(black_box(summarize_batch_in(&eight, width).unwrap()))
        });
        println!(
            "| 8 baseline cases, summarize_batch, {width} lanes | {:.1} ns/step/case |",
            t * 1e9 / (n * 8.0)
        );
    }
    let total: f64 = sweep.iter().map(steps).sum();
    let t = time(reps.min(5), || {
        for c in &sweep {
            black_box(simulate_summary(&c.pair, &c.solver).unwrap());
        }
    });
    println!(
        "| 64-case sweep, one-case path, 1 thread | {:.1} ns/step/case, {:.1} cases/s |",
        t * 1e9 / total,
        64.0 / t
    );
    // 1 and 2 threads alternate, so that a change in the machine's load
    // touches both; the ratio is the median of the pairs' ratios.
    let run = |threads: usize| {
        let t = Instant::now();
        for_each_case_summary(&sweep, Some(threads), None, |_, r| drop(black_box(r))).unwrap();
        t.elapsed().as_secs_f64()
    };
    run(2);
    let pairs: Vec<(f64, f64)> = (0..(2 * reps).max(9)).map(|_| (run(1), run(2))).collect();
    let ratio = median(pairs.iter().map(|(a, b)| a / b).collect());
    let fastest = |f: fn(&(f64, f64)) -> f64| pairs.iter().map(f).fold(f64::INFINITY, f64::min);
    let best_ratio = fastest(|p| p.0) / fastest(|p| p.1);
    for (threads, t) in [
        (1, median(pairs.iter().map(|p| p.0).collect())),
        (2, median(pairs.iter().map(|p| p.1).collect())),
    ] {
        println!(
            "| 64-case sweep, batched summary, {threads} thread(s) | {:.1} ns/step/case/core, {:.1} cases/s |",
            t * 1e9 * threads as f64 / total,
            64.0 / t
        );
    }
    println!(
        "| 2-thread / 1-thread cases per second (median of {} alternating pairs) | {ratio:.2} (fastest runs: {best_ratio:.2}) |",
        pairs.len()
    );
    let t = time(reps.min(5), || {
        for_each_case(&sweep, Some(1), None, |_, r| drop(black_box(r))).unwrap()
    });
    println!(
        "| 64-case sweep, batched full record, 1 thread | {:.1} ns/step/case |",
        t * 1e9 / total
    );
}
