//! A batch of cases through the kernel: initial states, transient, record,
//! divergence checks per lane, and the [`Recorder`] that decides what the
//! record keeps.
//!
//! The stepper knows nothing about what is kept: a recorder is handed each
//! recorded step (state, first-stage accelerations, mesh state) and the
//! start of each period of the excitation, and yields one output per lane.
//! [`FullRecorder`](super::record::FullRecorder) keeps every sample
//! ([`Simulation`](super::Simulation)); the summary path's recorder keeps
//! online measures only (in the `measures` layer).

#![allow(clippy::needless_range_loop)]

use super::contact::{Contact, ContactCounts};
use super::kernel::{Kernel, Lane, LaneState};
use super::{check_state, BatchCase, InitialState, SolverSettings};
use crate::error::SimulationError;
use crate::excitation::ExcitationTable;
use crate::model::law::{MeshPoint, MeshStates, Topology};
#[cfg(target_arch = "x86_64")]
use crate::model::wide::{Avx2, Avx512};
use crate::model::wide::{Isa, Portable};
use crate::model::Model;

/// What a run keeps of the record.
pub(crate) trait Recorder<const L: usize, const N: usize>: Sized {
    /// What one lane yields at the end.
    type Output;
    /// Whether [`sample`](Self::sample) reads the state at the step's start.
    const READS_STATE: bool;
    /// A recorder for the lanes' models and solver settings, of which the
    /// first `used` lanes are cases (the others pad the batch and are
    /// dropped). Fails, before anything is integrated, when its memory
    /// cannot be allocated.
    fn new(
        models: &[Model; L],
        solver: &SolverSettings,
        used: usize,
    ) -> Result<Self, SimulationError>;
    /// Called at the start of each recorded period of the excitation.
    fn cycle_start(&mut self, y: &LaneState<L, N>);
    /// One recorded sample: state at step start (zeros unless
    /// `READS_STATE`), first-stage accelerations of every coordinate and
    /// mesh states, each mesh's excitation at the step and its `e''`.
    #[allow(clippy::too_many_arguments)]
    fn sample<T: Topology, const S: usize>(
        &mut self,
        topology: &T,
        models: &[Model; L],
        step: u64,
        y: &LaneState<L, N>,
        acceleration: &[Lane<L>; N],
        meshes: &MeshStates<L, N>,
        points: &[MeshPoint<L, S>],
        error_acceleration: &[Lane<L>],
    );
    /// The result of lane `l`, with its final state and each mesh's
    /// contact shares.
    fn finish(
        &mut self,
        l: usize,
        models: &[Model; L],
        final_state: Vec<f64>,
        contact: Vec<Contact>,
    ) -> Self::Output;
}

/// A recorder for every kernel width and capacity: `At<L, N>` records `L`
/// lanes of `N` coordinates.
pub(crate) trait RecorderFamily {
    /// What one lane yields.
    type Output;
    /// The recorder of `L` lanes of `N` coordinates.
    type At<const L: usize, const N: usize>: Recorder<L, N, Output = Self::Output>;
}

/// The state of lane `l`, `[q, v]` over the first `n` coordinates.
fn lane_state<const L: usize, const N: usize>(y: &LaneState<L, N>, n: usize, l: usize) -> Vec<f64> {
    let q = (0..n).map(|i| y[0][i][l]);
    let v = (0..n).map(|i| y[1][i][l]);
    q.chain(v).collect()
}

/// Runs `cases` (1..=L of them; missing lanes repeat the last case and are
/// dropped) through the kernel of `L` lanes, `S` mesh-force terms, `N`
/// coordinates of topology `T`.
///
/// Wide batches run in a copy of the kernel compiled for the CPU's vector
/// instructions: AVX-512 for eight lanes (8 per instruction), AVX2 for four
/// (4 per instruction instead of SSE2's 2). Rust never contracts `a * b + c`
/// into a fused multiply-add (AVX-512 brings the `fma` feature along, but
/// only `mul_add` would use it), so every copy rounds each lane exactly as
/// the SSE2 and the scalar code do.
pub(crate) fn run_lanes<
    const L: usize,
    const S: usize,
    const N: usize,
    T: Topology + Clone,
    R: Recorder<L, N>,
>(
    cases: &[BatchCase<'_>],
    topology: &T,
) -> Vec<Result<R::Output, SimulationError>> {
    #[cfg(target_arch = "x86_64")]
    {
        if L >= super::kernel::WIDE_LANES && super::kernel::has_avx512() {
            // SAFETY: the CPU supports AVX-512F, checked just above.
            return unsafe { run_lanes_avx512::<L, S, N, T, R>(cases, topology) };
        }
        if L > 2 && super::kernel::has_avx2() {
            // SAFETY: the CPU supports AVX2, checked just above.
            return unsafe { run_lanes_avx2::<L, S, N, T, R>(cases, topology) };
        }
    }
    run_lanes_impl::<L, S, N, T, R, Portable>(cases, topology)
}

/// [`run_lanes`] in the portable build only (SSE2 on x86-64), whatever the
/// CPU: the same bits, less code generated.
pub(crate) fn run_lanes_portable<
    const L: usize,
    const S: usize,
    const N: usize,
    T: Topology + Clone,
    R: Recorder<L, N>,
>(
    cases: &[BatchCase<'_>],
    topology: &T,
) -> Vec<Result<R::Output, SimulationError>> {
    run_lanes_impl::<L, S, N, T, R, Portable>(cases, topology)
}

#[cfg(target_arch = "x86_64")]
/// # Safety
/// The CPU must support AVX2.
#[target_feature(enable = "avx2")]
unsafe fn run_lanes_avx2<
    const L: usize,
    const S: usize,
    const N: usize,
    T: Topology + Clone,
    R: Recorder<L, N>,
>(
    cases: &[BatchCase<'_>],
    topology: &T,
) -> Vec<Result<R::Output, SimulationError>> {
    run_lanes_impl::<L, S, N, T, R, Avx2>(cases, topology)
}

#[cfg(target_arch = "x86_64")]
/// # Safety
/// The CPU must support AVX-512F.
#[target_feature(enable = "avx512f")]
unsafe fn run_lanes_avx512<
    const L: usize,
    const S: usize,
    const N: usize,
    T: Topology + Clone,
    R: Recorder<L, N>,
>(
    cases: &[BatchCase<'_>],
    topology: &T,
) -> Vec<Result<R::Output, SimulationError>> {
    run_lanes_impl::<L, S, N, T, R, Avx512>(cases, topology)
}

#[inline(always)]
fn run_lanes_impl<
    const L: usize,
    const S: usize,
    const N: usize,
    T: Topology + Clone,
    R: Recorder<L, N>,
    I: Isa,
>(
    cases: &[BatchCase<'_>],
    topology: &T,
) -> Vec<Result<R::Output, SimulationError>> {
    assert!(!cases.is_empty() && cases.len() <= L);
    let solver = *cases[0].solver;
    let spp = solver.steps_per_mesh_period;
    let case = |l: usize| &cases[l.min(cases.len() - 1)];
    // The tables first, fallibly: with per-tooth errors they grow with the
    // hunting-tooth cycle, and a run that cannot hold them fails before
    // any step instead of aborting the process.
    let tables_failed = || {
        let problem = &case(0).problem;
        let cycle = problem.period_mesh_periods();
        let excitation = ExcitationTable::bytes_for(spp, cycle, problem.slots());
        let meshes = topology.meshes().len();
        let bytes = (cases.len() * meshes) as f64 * excitation
            + Kernel::<L, S, N, T>::table_bytes(spp, cycle, meshes);
        (0..cases.len())
            .map(|_| {
                Err(SimulationError::TablesOutOfMemory {
                    what: "excitation tables",
                    bytes,
                })
            })
            .collect()
    };
    let mut built: Vec<Model> = Vec::with_capacity(L);
    for l in 0..L {
        match case(l).problem.try_model(spp) {
            Ok(m) => built.push(m),
            Err(_) => return tables_failed(),
        }
    }
    let models: [Model; L] = match built.try_into() {
        Ok(m) => m,
        Err(_) => unreachable!("L models"),
    };
    let Ok(kernel) = Kernel::<L, S, N, T>::try_with_topology(&models, topology.clone()) else {
        drop(models);
        return tables_failed();
    };
    let n = topology.coordinates();
    let names = super::StateNames::of(models[0].map());
    // The excitation repeats every `cycle` mesh periods: mesh period `m`
    // of the run is mesh period `m % cycle` of the kernel's table.
    let cycle = kernel.period_mesh_periods();
    let h: Lane<L> = std::array::from_fn(|l| models[l].step());
    let limit: Lane<L> = std::array::from_fn(|l| case(l).solver.divergence_limit());
    let mut status: [Option<SimulationError>; L] = std::array::from_fn(|_| None);
    let mut y: LaneState<L, N> = [[[0.0; L]; N]; 2];
    for l in 0..L {
        let s = match &case(l).initial {
            InitialState::StaticEquilibrium => models[l].static_equilibrium(),
            InitialState::Given(s) => s.to_vec(),
        };
        for i in 0..n {
            y[0][i][l] = s[i];
            y[1][i][l] = s[n + i];
        }
    }
    // A lane that fails keeps its error and continues on a harmless zero
    // state (its numbers are dropped), so that the others are unaffected.
    let check = |y: &mut LaneState<L, N>,
                 period: usize,
                 step: u64,
                 status: &mut [Option<SimulationError>; L]| {
        for l in 0..L {
            if status[l].is_none() {
                let entry = |i: usize| if i < n { y[0][i][l] } else { y[1][i - n][l] };
                if let Err(e) = check_state(entry, &names, period, step as f64 * h[l], limit[l]) {
                    status[l] = Some(e);
                    for half in y.iter_mut() {
                        for entry in half.iter_mut() {
                            entry[l] = 0.0;
                        }
                    }
                }
            }
        }
        status.iter().all(Option::is_some)
    };
    let finish_failed = |status: [Option<SimulationError>; L]| {
        status
            .into_iter()
            .take(cases.len())
            .map(|e| Err(e.expect("failed lane")))
            .collect()
    };
    // A stop request ends every lane (one load per mesh period).
    let stop = cases[0].stop;
    let stopped = |period: usize, step: u64| -> Option<Vec<Result<R::Output, SimulationError>>> {
        stop.filter(|s| s.load(std::sync::atomic::Ordering::Relaxed))
            .map(|_| {
                (0..cases.len())
                    .map(|l| {
                        Err(SimulationError::Interrupted {
                            time: step as f64 * h[l],
                            mesh_period: period,
                        })
                    })
                    .collect()
            })
    };
    // The record's memory first: a run that cannot hold it fails before
    // any step, with the bytes it asked for.
    let mut rec = match R::new(&models, &solver, cases.len()) {
        Ok(r) => r,
        Err(e) => return (0..cases.len()).map(|_| Err(e.clone())).collect(),
    };
    // `h * 0.0` as in the one-case path: the start time of the check.
    if check(&mut y, 0, 0, &mut status) {
        return finish_failed(status);
    }
    let mut step: u64 = 0;
    for period in 0..solver.transient_mesh_periods {
        kernel.mesh_period_inline::<I>(period % cycle, &mut y);
        step += spp as u64;
        if check(&mut y, period + 1, step, &mut status) {
            return finish_failed(status);
        }
        if let Some(out) = stopped(period + 1, step) {
            return out;
        }
    }
    let meshes = topology.meshes().len();
    let mut contact: Vec<ContactCounts<L, S>> = (0..meshes)
        .map(|e| ContactCounts::new(kernel.law().half_backlash(e), cycle))
        .collect();
    let mut mesh = MeshStates::default();
    for period in 0..solver.recorded_mesh_periods {
        if period % cycle == 0 {
            rec.cycle_start(&y);
        }
        let n = (solver.transient_mesh_periods + period) % cycle;
        for p in 0..spp {
            // The state at the step's start, for a recorder that reads it
            // (a copy of the batch's state per step otherwise saved).
            let start = if R::READS_STATE {
                y
            } else {
                [[[0.0; L]; N]; 2]
            };
            let acc = kernel.step_with_mesh::<true, I>(p, n, &mut y, &mut mesh);
            let g = kernel.points(2 * p);
            let o = kernel.period_openings(n);
            for (e, c) in contact.iter_mut().enumerate() {
                if S == 1 {
                    c.mesh(&mesh.deflection[e]);
                } else {
                    c.pairs(&g[e], &o[e], &mesh.deflection[e]);
                }
            }
            rec.sample(
                topology,
                &models,
                step + p as u64,
                &start,
                &acc,
                &mesh,
                g,
                kernel.error_accelerations(p),
            );
        }
        if S > 1 {
            for c in &mut contact {
                c.end_period(n);
            }
        }
        step += spp as u64;
        if check(
            &mut y,
            solver.transient_mesh_periods + period + 1,
            step,
            &mut status,
        ) {
            return finish_failed(status);
        }
        if let Some(out) = stopped(solver.transient_mesh_periods + period + 1, step) {
            return out;
        }
    }
    (0..cases.len())
        .map(|l| match status[l].take() {
            Some(e) => Err(e),
            None => Ok(rec.finish(
                l,
                &models,
                lane_state(&y, n, l),
                contact.iter().map(|c| c.finish(l)).collect(),
            )),
        })
        .collect()
}
