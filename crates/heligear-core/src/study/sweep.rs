//! Running the cases of a study in parallel.
//!
//! [`run`] is what the fronts call: every run of a study (its cases, or the
//! chains of a continuation) on a pool of its own, each finished run handed
//! to a callback as a typed [`Outcome`]. [`for_each_case`] and
//! [`for_each_case_summary`] are the same for a plain list of cases, with
//! the raw simulation or summary of each.

use super::continuation;
use super::outcome::{Outcome, RunKey};
use super::{Case, Study};
use crate::error::SimulationError;
use crate::measures::{summarize_batch, Summary};
use crate::solve::{
    lanes, plan_batches, simulate_batch, BatchCase, IncompatibleBatch, Simulation, LANES,
};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// How a study runs.
#[derive(Debug, Clone, Default)]
pub struct RunOptions<'a> {
    /// Worker threads (rayon's default, one per core, when `None`).
    pub threads: Option<usize>,
    /// When set and it becomes true, runs not yet started are skipped (runs
    /// in flight stop within a mesh period and are not reported).
    pub stop: Option<&'a AtomicBool>,
    /// Keep each run's whole record in its outcome. Without it a run keeps
    /// only its online measures (the summary path: memory independent of
    /// the record's length), with the same metrics to the bit.
    pub keep_records: bool,
    /// Run only the cases of these indices (a [`Shard`](super::Shard)'s
    /// range, or a chunk of a distributed run); every case when `None`.
    /// Each case runs as it does in the whole study. A continuation runs
    /// every chain whole and is not sliced.
    pub cases: Option<std::ops::Range<usize>>,
}

/// Runs already finished (by an interrupted run that is resumed), with the
/// state each ended in (`None` after a failed run), so that a continuation
/// chain goes on from the last of them exactly as it would have.
pub type Finished = BTreeMap<RunKey, Option<Vec<f64>>>;

/// Runs every run of `study` not in `finished`, calling `done` from the
/// worker as each finishes.
///
/// A plain sweep is integrated [`lanes`]`()` compatible cases at a time in the
/// batched kernel (each lane bit-identical to the case run alone); `done`
/// is called for the cases of a batch in case order when the batch
/// finishes. A continuation runs its chains in parallel, each in order on
/// one thread. Results do not depend on the thread count.
pub fn run<F>(
    study: &Study,
    finished: &Finished,
    options: &RunOptions<'_>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(Outcome) + Sync,
{
    // Every outcome carries the ISO 6336-1 K_v of its case beside the
    // dynamic factors it measured.
    let done = |o: Outcome| {
        let kv = study.iso_dynamic_factor(o.key.case);
        done(o.with_iso_dynamic_factor(kv))
    };
    if study.continuation.is_some() {
        return continuation::run_chains(study, finished, options, done);
    }
    let key = |case: usize| RunKey { branch: None, case };
    let todo: Vec<usize> = options
        .cases
        .clone()
        .unwrap_or(0..study.case_count())
        .filter(|&i| !finished.contains_key(&key(i)))
        .collect();
    let pool = crate::pool::build(options.threads, todo.len())?;
    // A study that holds its cases runs them as one list; one that does not
    // makes them a chunk at a time, in parallel, and runs each chunk before
    // making the next (the batches differ, each lane's bits do not).
    let chunk = if study.holds_cases() {
        todo.len().max(1)
    } else {
        MADE_CHUNK
    };
    let stopped = || options.stop.is_some_and(|s| s.load(Ordering::SeqCst));
    for part in todo.chunks(chunk) {
        if stopped() {
            break;
        }
        let made: Vec<std::borrow::Cow<'_, Case>> =
            pool.install(|| part.par_iter().map(|&i| study.case(i)).collect());
        let cases: Vec<&Case> = made.iter().map(|c| c.as_ref()).collect();
        if options.keep_records {
            run_batches_in(&pool, &cases, options.stop, simulate_batch, |c, r| {
                done(Outcome::of_simulation(key(c.index), r, true))
            });
        } else {
            run_batches_in(&pool, &cases, options.stop, summarize_batch, |c, r| {
                done(Outcome::of_summary(key(c.index), r))
            });
        }
    }
    Ok(())
}

/// Cases made at a time by a study that does not hold them: 512 batches of
/// 8 lanes, enough to keep every thread busy to the chunk's end.
const MADE_CHUNK: usize = 4096;

/// Runs every case on a pool of `threads` threads (rayon's default when
/// `None`), calling `done` from the worker as each case finishes. Each case
/// runs on one thread from start to end, so its result does not depend on
/// the thread count.
///
/// Cases that share the step grid and record are integrated
/// [`lanes`]`()` at a time in the batched kernel, whose lanes are
/// bit-identical to [`simulate`](crate::solve::simulate); `done` is called
/// for the cases of a batch in case order when the batch finishes.
///
/// When `stop` is given and becomes true, cases not yet started are skipped,
/// and cases in flight stop within a mesh period and are not reported.
pub fn for_each_case<F>(
    cases: &[Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(&Case, Result<Simulation, SimulationError>) + Sync,
{
    let cases: Vec<&Case> = cases.iter().collect();
    run_batches(&cases, threads, stop, simulate_batch, done)
}

/// [`for_each_case`] keeping only the [`Summary`] of each case: memory per
/// case in flight is one period of the folded record per channel and the
/// Poincaré section, whatever the number of steps, and nothing is kept once
/// `done` returns. The metrics of each summary equal those of the full
/// simulation bit for bit.
pub fn for_each_case_summary<F>(
    cases: &[Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(&Case, Result<Summary, SimulationError>) + Sync,
{
    let cases: Vec<&Case> = cases.iter().collect();
    run_batches(&cases, threads, stop, summarize_batch, done)
}

/// The lanes of a sweep's batches: the CPU's widest kernel ([`lanes`]), or
/// the 4-lane one when the wide batches would be too few to keep every
/// thread busy (7 cases on 2 threads run as 4 + 3 in parallel rather than 7
/// in one 8-lane batch on one thread). Every width gives the same bits.
pub(crate) fn batch_width(cases: usize, threads: usize) -> usize {
    let wide = lanes();
    if wide > LANES && cases.div_ceil(wide) < threads {
        LANES
    } else {
        wide
    }
}

fn run_batches<T, B, F>(
    cases: &[&Case],
    threads: Option<usize>,
    stop: Option<&AtomicBool>,
    run: B,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    T: Send,
    B: Fn(&[BatchCase<'_>]) -> Result<Vec<Result<T, SimulationError>>, IncompatibleBatch> + Sync,
    F: Fn(&Case, Result<T, SimulationError>) + Sync,
{
    let pool = crate::pool::build(threads, cases.len())?;
    run_batches_in(&pool, cases, stop, run, done);
    Ok(())
}

/// [`run_batches`] on `pool`.
fn run_batches_in<T, B, F>(
    pool: &rayon::ThreadPool,
    cases: &[&Case],
    stop: Option<&AtomicBool>,
    run: B,
    done: F,
) where
    T: Send,
    B: Fn(&[BatchCase<'_>]) -> Result<Vec<Result<T, SimulationError>>, IncompatibleBatch> + Sync,
    F: Fn(&Case, Result<T, SimulationError>) + Sync,
{
    let batch_cases: Vec<BatchCase<'_>> = cases
        .iter()
        .map(|c| BatchCase::of(c.problem(), &c.solver).with_stop(stop))
        .collect();
    let batches = plan_batches(
        &batch_cases,
        batch_width(cases.len(), pool.current_num_threads()),
    );
    pool.install(|| {
        batches.par_iter().with_max_len(1).for_each(|batch| {
            if stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                return;
            }
            let chunk: Vec<BatchCase<'_>> = batch.iter().map(|&i| batch_cases[i].clone()).collect();
            let results = run(&chunk).expect("batches are planned from compatible cases");
            for (&i, result) in batch.iter().zip(results) {
                // A case stopped midway has no result: it is not finished.
                if !matches!(result, Err(SimulationError::Interrupted { .. })) {
                    done(cases[i], result);
                }
            }
        })
    });
}
