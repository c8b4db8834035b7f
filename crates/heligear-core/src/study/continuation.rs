//! Continuation sweeps: along one swept parameter each case starts from the
//! final state of its neighbour, upward, downward or up then down, so that
//! coexisting responses (jumps, hysteresis) show. Independent chains (other
//! swept values) run in parallel; each chain runs in order on one thread.

use super::outcome::{Branch, Outcome, RunKey};
use super::sweep::{Finished, RunOptions};
use super::Study;
use crate::measures::{simulate_summary_from, summarize_batch_in};
use crate::solve::{simulate_batch_in, simulate_from, BatchCase, InitialState};
use rayon::prelude::*;
use std::sync::atomic::Ordering;

/// The chains of a continuation study, each in run order; `None` when the
/// study has no `[continuation]`.
pub fn chains(study: &Study) -> Option<Vec<Vec<RunKey>>> {
    let cont = study.continuation.as_ref()?;
    let k = study
        .sweep_paths
        .iter()
        .position(|p| p == &cont.parameter)?;
    // Each chain's cases (by the other swept values), with the value of
    // the parameter in each.
    type Chain = Vec<(usize, f64)>;
    let mut groups: Vec<(Vec<String>, Chain)> = Vec::new();
    for case in 0..study.case_count() {
        let values = study.case_values(case);
        let others: Vec<String> = values
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, v)| v.text.clone())
            .collect();
        let x = values[k].label().parse::<f64>().unwrap_or(f64::NAN);
        match groups.iter_mut().find(|(o, _)| *o == others) {
            Some((_, g)) => g.push((case, x)),
            None => groups.push((others, vec![(case, x)])),
        }
    }
    let key = |&(case, _): &(usize, f64), branch: Branch| RunKey {
        branch: Some(branch),
        case,
    };
    Some(
        groups
            .into_iter()
            .map(|(_, mut g)| {
                g.sort_by(|a, b| a.1.total_cmp(&b.1));
                let mut chain = Vec::new();
                if cont.direction.goes_up() {
                    chain.extend(g.iter().map(|c| key(c, Branch::Up)));
                }
                if cont.direction.goes_down() {
                    chain.extend(g.iter().rev().map(|c| key(c, Branch::Down)));
                }
                chain
            })
            .collect(),
    )
}

/// Whether `state` can be the final state of a finished run of case
/// `case` of `study`: as long as its state, finite, and every displacement
/// within the case's divergence limit (a run beyond it fails instead, and
/// keeps no state). A state read back that is not is not kept: the run is
/// redone rather than start the next run of its chain from it.
pub fn admissible_final_state(study: &Study, case: usize, state: &[f64]) -> bool {
    let map = study.map();
    let names = crate::solve::StateNames::of(&map);
    let limit = study.case(case).solver.divergence_limit();
    state.len() == names.names.len()
        && crate::solve::check_state(|i| state[i], &names, 0, 0.0, limit).is_ok()
}

/// The runs of `candidates` (finished runs read back by a resume) that a
/// resume can skip: the finished prefix of each chain (a chain runs in
/// order, so an interruption leaves one), each with the state its successor
/// starts from. A run after the first missing one of its chain runs again.
pub fn finished_prefixes(study: &Study, candidates: &Finished) -> Finished {
    let mut out = Finished::new();
    for chain in chains(study).unwrap_or_default() {
        for key in chain {
            let Some(state) = candidates.get(&key) else {
                break;
            };
            out.insert(key, state.clone());
        }
    }
    out
}

/// Runs the chains of a continuation study on a pool of
/// `options.threads` threads, calling `done` as each run finishes. A run
/// starts from its predecessor's final state; the first of a chain, and any
/// run after a failed one, from static equilibrium. Runs in `finished` are
/// not run again: the chain goes on from the state they ended in.
///
/// Without `keep_records` each run takes the summary path, whose metrics
/// and final state are those of the full simulation to the bit.
pub fn run_chains<F>(
    study: &Study,
    finished: &Finished,
    options: &RunOptions<'_>,
    done: F,
) -> Result<(), rayon::ThreadPoolBuildError>
where
    F: Fn(Outcome) + Sync,
{
    let chains = chains(study).unwrap_or_default();
    crate::pool::build(options.threads, chains.len())?.install(|| {
        chains.par_iter().with_max_len(1).for_each(|chain| {
            let mut previous: Option<Vec<f64>> = None;
            for &key in chain {
                if options.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                    return;
                }
                if let Some(state) = finished.get(&key) {
                    previous.clone_from(state);
                    continue;
                }
                let case = study.case(key.case);
                let start = previous
                    .as_deref()
                    .map_or(InitialState::StaticEquilibrium, InitialState::given);
                let outcome = match &case.system {
                    None if options.keep_records => Outcome::of_simulation(
                        key,
                        simulate_from(&case.pair, &case.solver, start),
                        true,
                    ),
                    None => Outcome::of_summary(
                        key,
                        simulate_summary_from(&case.pair, &case.solver, start),
                    ),
                    // A system runs as a batch of one from the same start.
                    Some(system) => {
                        let one = [BatchCase {
                            initial: start,
                            ..BatchCase::of_system(system, &case.solver)
                        }];
                        if options.keep_records {
                            Outcome::of_simulation(key, first(simulate_batch_in(&one, 1)), true)
                        } else {
                            Outcome::of_summary(key, first(summarize_batch_in(&one, 1)))
                        }
                    }
                };
                previous = outcome.final_state().map(<[f64]>::to_vec);
                done(outcome);
            }
        })
    });
    Ok(())
}

/// The one result of a batch of one case.
fn first<T>(
    batch: Result<Vec<Result<T, crate::SimulationError>>, crate::solve::IncompatibleBatch>,
) -> Result<T, crate::SimulationError> {
    batch
        .expect("one case is compatible with itself")
        .pop()
        .expect("one case gives one result")
}
