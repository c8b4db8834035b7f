//! Criterion benchmarks of the hot paths, one-case and batched:
//! right-hand side, one RK4 step, one baseline case, a 64-case sweep.
//!
//! `cargo bench -p heligear-core --bench kernel` (add `-- --quick` for a
//! short run). Per-step and per-case figures for the README come from the
//! `throughput` bench, which prints medians of repeated runs.

use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use heligear_core::integrate::rk4_grid_step;
use heligear_core::measures::summarize_batch;
use heligear_core::model::{Model, State};
use heligear_core::solve::{lanes, BatchCase, Kernel, LaneState, LANES};
use heligear_core::study::sweep::{for_each_case, for_each_case_summary};
use heligear_core::{simulate, simulate_summary};
use std::time::Duration;

#[path = "common.rs"]
mod common;
use common::{models, studies};

fn bench_rhs_and_step(c: &mut Criterion) {
    let (base, _) = studies();
    let model = Model::of_pair(&base[1].pair, 256);
    let y = State::from_column_slice(&model.static_equilibrium());
    let mut g = c.benchmark_group("rhs");
    g.throughput(Throughput::Elements(1));
    g.bench_function("one-case/Model", |b| {
        b.iter(|| model.derivative_on_grid(black_box(3), black_box(y.as_slice())))
    });
    let m1 = models::<1>(&base[1..]);
    let k1: Kernel<1> = Kernel::new(&m1);
    let y1: LaneState<1> = k1.static_equilibrium(&m1);
    g.bench_function("one-case/kernel", |b| {
        b.iter(|| k1.accelerations(black_box(3), black_box(&y1)))
    });
    let m4 = models::<LANES>(&base);
    let k4: Kernel<4> = Kernel::new(&m4);
    let y4 = k4.static_equilibrium(&m4);
    g.throughput(Throughput::Elements(LANES as u64));
    g.bench_function("batched/kernel", |b| {
        b.iter(|| k4.accelerations(black_box(3), black_box(&y4)))
    });
    g.finish();

    let mut g = c.benchmark_group("rk4-step");
    g.throughput(Throughput::Elements(1));
    let h = model.step();
    g.bench_function("one-case/rk4_grid_step", |b| {
        let mut s = y;
        let mut p = 0;
        b.iter(|| {
            s = rk4_grid_step(&model, 2 * p, h, &s).0;
            p = (p + 1) % 256;
        })
    });
    g.bench_function("one-case/kernel", |b| {
        let mut s = y1;
        let mut p = 0;
        b.iter(|| {
            k1.step(p, &mut s);
            p = (p + 1) % 256;
        })
    });
    g.throughput(Throughput::Elements(LANES as u64));
    g.bench_function("batched/kernel", |b| {
        let mut s = y4;
        let mut p = 0;
        b.iter(|| {
            k4.step(p, &mut s);
            p = (p + 1) % 256;
        })
    });
    g.finish();
}

fn bench_case_and_sweep(c: &mut Criterion) {
    let (base, sweep) = studies();
    let case = &base[1];
    let mut g = c.benchmark_group("baseline-case");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let steps = ((case.solver.transient_mesh_periods + case.solver.recorded_mesh_periods)
        * case.solver.steps_per_mesh_period) as u64;
    g.throughput(Throughput::Elements(steps));
    g.bench_function("one-case/simulate", |b| {
        b.iter(|| simulate(&case.pair, &case.solver).unwrap())
    });
    g.bench_function("one-case/simulate_summary", |b| {
        b.iter(|| simulate_summary(&case.pair, &case.solver).unwrap())
    });
    let width = lanes();
    let batch: Vec<BatchCase> = (0..width)
        .map(|l| &base[l % base.len()])
        .map(|c| BatchCase::new(&c.pair, &c.solver))
        .collect();
    g.throughput(Throughput::Elements(steps * width as u64));
    g.bench_function(BenchmarkId::new("batched/summarize_batch", width), |b| {
        b.iter(|| summarize_batch(&batch).unwrap())
    });
    g.finish();

    let mut g = c.benchmark_group("sweep-64");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .warm_up_time(Duration::from_millis(500));
    g.throughput(Throughput::Elements(64));
    g.bench_function("one-case/1-thread", |b| {
        b.iter(|| {
            sweep
                .iter()
                .map(|c| simulate_summary(&c.pair, &c.solver).unwrap().metrics())
                .collect::<Vec<_>>()
        })
    });
    for threads in [1, 2] {
        g.bench_function(BenchmarkId::new("batched/summary", threads), |b| {
            b.iter(|| {
                for_each_case_summary(&sweep, Some(threads), None, |_, r| drop(black_box(r)))
                    .unwrap()
            })
        });
    }
    g.bench_function(BenchmarkId::new("batched/full", 1), |b| {
        b.iter(|| for_each_case(&sweep, Some(1), None, |_, r| drop(black_box(r))).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench_rhs_and_step, bench_case_and_sweep);
criterion_main!(benches);
