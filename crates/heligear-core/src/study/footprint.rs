//! The memory a study needs while it runs, estimated before it runs.
//!
//! What a run holds, per worker thread and per run in flight:
//!
//! - the process itself, its tables and thread stacks: [`BASE_BYTES`];
//! - the plan: each case's parameters, report and summary row,
//!   [`PLAN_BYTES_PER_CASE`];
//! - a run that keeps its record: [`Simulation::record_bytes`], 176 bytes a
//!   sample (its buffers are reserved exactly);
//! - a thread that analyses records: the real FFT of a whole record, its
//!   input, output and scratch buffers and plan, kept for the next record
//!   of that length: [`TRANSFORM_BYTES_PER_SAMPLE`];
//! - the case files being written: the time-series window, as copied
//!   columns and as text, [`TIMESERIES_BYTES_PER_VALUE`] a value;
//! - a run on the summary path: one mesh period of the folded record per
//!   channel and response signal (with per-tooth errors, the channels
//!   folded over a pinion and a gear revolution), and the Poincaré section;
//! - every run: its excitation on the RK4 grid, with per-tooth errors the
//!   pair errors of each mesh period of the hunting-tooth cycle
//!   ([`ExcitationTable::bytes_for`](crate::excitation::ExcitationTable::bytes_for));
//! - every batch: the kernel's copy of its lanes' excitations
//!   ([`table_bytes`](crate::solve::kernel::table_bytes)) and, on the
//!   summary path, the bases of the spectral measures over those folds.
//!
//! A plain sweep runs batches of [`lanes`](crate::solve::lanes) cases per
//! thread, so up to `threads * lanes` records are alive at once; a
//! continuation runs one run per chain and thread. Measured against the
//! peak resident memory of the CLI (`crates/heligear-cli/tests/memory.rs`),
//! the estimate is within 10 % for full records from 128 to 40,000 mesh
//! periods, for 16-case batches on 1 and 2 threads, for a continuation
//! sweep and for a 10,000-case summary-only sweep.

use super::Study;
use crate::solve::Simulation;

/// The process, its tables and thread stacks, before any record (10.8 to
/// 11.2 MB measured for one summary-path case of the baseline, up to 12 MB
/// with the first thread pool).
pub const BASE_BYTES: f64 = 11e6;

/// Bytes of the plan per case: its resolved parameters, its report and its
/// summary row (130 MB measured for a 10,000-case summary-only sweep with
/// the 29 columns of the dynamic factors, DTE and bearing forces, less the
/// base; 106 to 114 MB before them).
pub const PLAN_BYTES_PER_CASE: f64 = 11.9e3;

/// The part of [`PLAN_BYTES_PER_CASE`] that a study holding its cases
/// spends on each case's parameters and report (362 MB measured for
/// 100,000 cases planned by `heligear params`); a study of more than
/// [`HOLD_CASES`](super::HOLD_CASES) cases keeps
/// 40 bytes of each instead (its shape, `K_v` and step note).
pub const HELD_CASE_BYTES: f64 = 3.6e3;

/// Bytes per recorded sample of a thread's spectrum transform: realfft's
/// input (8), its complex output (8), the inner complex FFT's scratch and
/// twiddles, and the amplitudes formed: 51 to 61 measured on the baseline
/// for records of 3000 to 40,000 mesh periods (a prime count included),
/// the peak less the record's bytes a sample (88 then: the contact force
/// was added later).
pub const TRANSFORM_BYTES_PER_SAMPLE: f64 = 54.0;

/// Bytes per value of the time-series window a run writes (its columns
/// copied out of the record and as text): 23.4 to 23.5 measured on the
/// baseline for windows of 16 to 64 of its 128 mesh periods, from the
/// peaks' growth with the window.
pub const TIMESERIES_BYTES_PER_VALUE: f64 = 23.5;

/// Bytes per recorded sample of a run's five whole spectra, when they are
/// kept with the record: per channel `N/2 + 1` frequencies and amplitudes.
pub const SPECTRA_BYTES_PER_SAMPLE: f64 = 5.0 * 2.0 * 8.0 / 2.0;

/// What a run keeps of each record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keep {
    /// Only the online measures (the summary path).
    Summary,
    /// Each record until it is written (the CLI with case files).
    UntilWritten,
    /// Every record to the end, with its five whole spectra (Python's
    /// `simulate`, and `sweep` with `keep_results=True`).
    All,
}

impl Study {
    /// Bytes of the plan and the summary rows of every case.
    pub fn plan_bytes(&self) -> f64 {
        let per_case = if self.holds_cases() {
            PLAN_BYTES_PER_CASE
        } else {
            PLAN_BYTES_PER_CASE - HELD_CASE_BYTES + super::cases::KEPT_BYTES_PER_CASE as f64
        };
        self.case_count() as f64 * per_case
    }
}

/// The memory a study needs at its peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Bytes at the peak.
    pub bytes: f64,
    /// Runs whose records are alive together at the peak.
    pub in_flight: usize,
    /// Runs of the cases estimated (a continuation's runs of every branch).
    pub runs: usize,
    /// Worker threads.
    pub threads: usize,
}

impl Study {
    /// The memory this study needs at its peak on `threads` workers (one
    /// per core for `None`), keeping records as `keep` says.
    pub fn memory_estimate(&self, threads: Option<usize>, keep: Keep) -> MemoryEstimate {
        self.memory_estimate_of(0..self.case_count(), threads, keep)
    }

    /// [`memory_estimate`](Self::memory_estimate) of a run of the cases of
    /// `cases` alone (a shard's), the plan of every case held as the study
    /// holds it. A continuation runs whole.
    pub fn memory_estimate_of(
        &self,
        cases: std::ops::Range<usize>,
        threads: Option<usize>,
        keep: Keep,
    ) -> MemoryEstimate {
        let cases = match &self.continuation {
            Some(_) => 0..self.case_count(),
            None => cases.start.min(self.case_count())..cases.end.min(self.case_count()),
        };
        let runs = super::outcome::RunKey::all(self)
            .iter()
            .filter(|k| cases.contains(&k.case))
            .count();
        let work = match &self.continuation {
            Some(_) => super::continuation::chains(self).map_or(0, |c| c.len()),
            None => cases.len(),
        };
        let threads = crate::pool::thread_count(threads).min(work.max(1));
        let lanes = if self.continuation.is_some() {
            1
        } else {
            crate::solve::lanes()
        };
        // The kernel of a batch of this many runs has lanes for them (1,
        // else 4, else the wide kernel's: `solve::run_pairs_chunk`).
        let per_batch = if self.continuation.is_some() {
            1
        } else {
            runs.min(super::sweep::batch_width(work, threads))
        };
        let kernel_lanes = match per_batch {
            0 | 1 => 1,
            2..=4 => crate::solve::kernel::LANES,
            _ => crate::solve::kernel::WIDE_LANES,
        };
        let in_flight = match keep {
            Keep::All => runs,
            _ => runs.min(threads * lanes),
        };
        let map = self.map();
        let channels = map.channels.len();
        let responses = 2 * map.meshes.len() + map.supports.len();
        let mut record = 0.0f64;
        // A batch's tables: the kernel's copy of the lanes' excitations and
        // the bases of the record's spectral measures.
        let mut batch = 0.0f64;
        let mut samples = 0.0f64;
        // The longest time-series window a case writes, in samples.
        let mut window = 0.0f64;
        for i in cases {
            let s = self.shape(i);
            let cycle = s.period_mesh_periods;
            let spp = s.steps_per_mesh_period;
            let plan = crate::measures::orders::RecordPlan {
                spp,
                recorded: s.recorded_mesh_periods,
                period: cycle,
                teeth: s.shaft_teeth,
            };
            // Each lane's excitation on the grid: with per-tooth errors its
            // pair errors over the hunting-tooth cycle.
            let excitation = map.meshes.len() as f64
                * crate::excitation::ExcitationTable::bytes_for(spp, cycle, s.slots);
            // The kernel's terms: the pair's tooth pairs (up to
            // MAX_SLOTS), a system's MAX_SLOTS with per-tooth errors.
            let terms = match s.slots {
                1 => 1,
                n if map.len() == crate::model::law::PAIR_COORDINATES => {
                    n.min(crate::solve::MAX_SLOTS)
                }
                _ => crate::solve::MAX_SLOTS,
            };
            let kernel = crate::solve::kernel::table_bytes(
                kernel_lanes,
                terms,
                spp,
                cycle,
                map.meshes.len(),
            );
            let bytes = excitation
                + match keep {
                    Keep::Summary => {
                        // The folds of the channels (over a pinion and a
                        // gear revolution with per-tooth errors, else one
                        // mesh period), of the response signals
                        // (measures::dynamics) over one mesh period, and
                        // six more periods.
                        plan.fold_bytes(channels)
                            + (spp * (responses + 6) * 8) as f64
                            + (s.recorded_mesh_periods / cycle * map.state_len() * 8) as f64
                    }
                    Keep::UntilWritten => {
                        Simulation::record_bytes_for(&map, spp, s.recorded_mesh_periods, cycle)
                    }
                    Keep::All => {
                        Simulation::record_bytes_for(&map, spp, s.recorded_mesh_periods, cycle)
                            + (spp * s.recorded_mesh_periods) as f64 * SPECTRA_BYTES_PER_SAMPLE
                    }
                };
            let bases = match keep {
                Keep::Summary => plan.bases_bytes(),
                _ => 0.0,
            };
            record = record.max(bytes);
            batch = batch.max(kernel + bases);
            samples = samples.max((s.steps_per_mesh_period * s.recorded_mesh_periods) as f64);
            window = window.max(
                (self
                    .output
                    .timeseries_mesh_periods
                    .min(s.recorded_mesh_periods)
                    * s.steps_per_mesh_period) as f64,
            );
        }
        let transform = match keep {
            Keep::Summary => 0.0,
            _ => threads.min(in_flight) as f64 * samples * TRANSFORM_BYTES_PER_SAMPLE,
        };
        // The time series of the case being written.
        let written = match keep {
            Keep::UntilWritten => {
                // Every series of the record and those formed from them
                // (each mesh's DTE, each support's force): the physical
                // form's columns, more than the dimensionless form's.
                let columns =
                    (Simulation::series(&map) + map.meshes.len() + map.supports.len()) as f64;
                window * columns * TIMESERIES_BYTES_PER_VALUE
            }
            _ => 0.0,
        };
        // Batches alive at once (their tables live while they run): one per
        // thread, fewer when the runs do not fill them.
        let batches = runs.div_ceil(per_batch.max(1)).min(threads);
        MemoryEstimate {
            bytes: BASE_BYTES
                + self.plan_bytes()
                + in_flight as f64 * record
                + batches as f64 * batch
                + transform
                + written,
            in_flight,
            runs,
            threads,
        }
    }
}
