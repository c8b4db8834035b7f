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
    let m = models::<L>(cases);
    let k = Kernel::<L, 1>::new(&m);
    let periods = 400;
    let mut y: LaneState<L> = k.static_equilibrium(&m);
    let t = Instant::now();
    for _ in 0..periods {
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
    // `profile-batch` / `profile-one`: one run only, for `valgrind --tool=callgrind`.
    if let Some(mode) = std::env::args().find(|a| a.starts_with("profile")) {
        let batch: Vec<BatchCase> = (0..lanes())
            .map(|l| &base[l % base.len()])
            .map(|c| BatchCase::new(&c.pair, &c.solver))
            .collect();
        match mode.as_str() {
            "profile-batch" => drop(black_box(summarize_batch_in(&batch, lanes()).unwrap())),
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
