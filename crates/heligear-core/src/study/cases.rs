//! The cases of a study: held, or made again when they are asked for.
//!
//! A study of at most [`HOLD_CASES`] cases holds every case and report it
//! validated. A larger one holds none: validation streams through its cases
//! a block at a time and keeps, per case, only its shape (steps and
//! periods, [`CaseShape`]), its ISO 6336-1 `K_v` and which of the study's
//! distinct step notes it has, 40 bytes a case; every other use makes the case again from the
//! study's plan, which gives the same case every time. The study's
//! fingerprint and distinct warnings are taken in the same pass.

use super::config::plan::Plan;
use super::{Case, CaseReport, Study, SweptValue, Warning};
use crate::system::CoordinateMap;
use crate::vocab::Form;
use std::borrow::Cow;
use std::collections::{BTreeSet, HashMap};
use std::ops::Range;
use std::sync::{Arc, OnceLock};

/// Most cases a study holds once validated; a larger study makes its cases
/// again as they are asked for (about 3.6 kB a case held, so at most about
/// 36 MB).
pub const HOLD_CASES: usize = 10_000;

/// What sizes a case's run and its files: its step grid and record length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaseShape {
    /// RK4 steps per mesh period.
    pub steps_per_mesh_period: usize,
    /// Mesh periods integrated before recording.
    pub transient_mesh_periods: usize,
    /// Mesh periods recorded.
    pub recorded_mesh_periods: usize,
    /// Mesh periods of one period of the excitation (1 without per-tooth
    /// errors; the hunting-tooth cycle with them, held up to `u32::MAX`).
    pub period_mesh_periods: usize,
    /// Terms of the mesh force: the tooth pairs in mesh at once with
    /// per-tooth errors, else 1.
    pub slots: usize,
    /// With per-tooth errors, the tooth counts `(z_p, z_g)` of the first
    /// mesh: the record's folds span a revolution of each gear.
    pub shaft_teeth: Option<[usize; 2]>,
}

/// Bytes a study of more than [`HOLD_CASES`] cases keeps of each case: its
/// packed [`CaseShape`], its `K_v` and the index of its step note.
pub(crate) const KEPT_BYTES_PER_CASE: usize = 7 * 4 + 8 + 4;

impl CaseShape {
    /// The shape of `case`.
    pub fn of(case: &Case) -> CaseShape {
        let problem = case.problem();
        CaseShape {
            steps_per_mesh_period: case.solver.steps_per_mesh_period,
            transient_mesh_periods: case.solver.transient_mesh_periods,
            recorded_mesh_periods: case.solver.recorded_mesh_periods,
            period_mesh_periods: problem.period_mesh_periods().max(1),
            slots: problem.slots(),
            shaft_teeth: problem.shaft_teeth(),
        }
    }

    fn pack(self) -> [u32; 7] {
        let c = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        let [zp, zg] = self.shaft_teeth.unwrap_or([0, 0]);
        [
            c(self.steps_per_mesh_period),
            c(self.transient_mesh_periods),
            c(self.recorded_mesh_periods),
            c(self.period_mesh_periods),
            c(self.slots),
            c(zp),
            c(zg),
        ]
    }

    fn unpack(p: [u32; 7]) -> CaseShape {
        CaseShape {
            steps_per_mesh_period: p[0] as usize,
            transient_mesh_periods: p[1] as usize,
            recorded_mesh_periods: p[2] as usize,
            period_mesh_periods: p[3] as usize,
            slots: p[4] as usize,
            shaft_teeth: (p[5] > 0).then_some([p[5] as usize, p[6] as usize]),
        }
    }
}

/// The cases of a study: its plan, what validation kept of the cases it
/// checked (`known`), and the cases themselves when they are held.
#[derive(Debug, Clone)]
pub(crate) struct Cases {
    plan: Arc<Plan>,
    known: Range<usize>,
    held: Option<(Vec<Case>, Vec<CaseReport>)>,
    shapes: Vec<[u32; 7]>,
    iso_kv: Vec<f64>,
    notes: Vec<String>,
    note_of: Vec<u32>,
    warnings: Vec<Warning>,
    form: Form,
    map: Option<Arc<CoordinateMap>>,
    shaft_teeth: bool,
    fingerprint: OnceLock<String>,
}

/// [`Cases`] as validation fills them in, in case order.
pub(crate) struct CasesBuilder {
    cases: Cases,
    note_ids: HashMap<String, u32>,
    seen: BTreeSet<Warning>,
    hash: Option<Fnv>,
    tail: Vec<u8>,
}

impl CasesBuilder {
    /// Cases `known` of `plan`, held when `hold`; the study's fingerprint
    /// is taken along when `known` is every case, ending with `tail` (the
    /// JSON array of the other fingerprinted settings).
    pub(crate) fn new(plan: Arc<Plan>, known: Range<usize>, hold: bool, tail: Vec<u8>) -> Self {
        let all = known == (0..plan.count());
        let n = known.len();
        CasesBuilder {
            cases: Cases {
                plan,
                held: hold.then(|| (Vec::with_capacity(n), Vec::with_capacity(n))),
                known,
                shapes: Vec::with_capacity(n),
                iso_kv: Vec::with_capacity(n),
                notes: Vec::new(),
                note_of: Vec::with_capacity(n),
                warnings: Vec::new(),
                form: Form::Physical,
                map: None,
                shaft_teeth: false,
                fingerprint: OnceLock::new(),
            },
            note_ids: HashMap::new(),
            seen: BTreeSet::new(),
            hash: all.then(|| {
                let mut h = Fnv::new();
                h.write(b"[[");
                h
            }),
            tail,
        }
    }

    /// The map and per-tooth schema of the first case, which every case
    /// shares.
    pub(crate) fn first(&self) -> Option<(Arc<CoordinateMap>, bool)> {
        let map = self.cases.map.clone()?;
        Some((map, self.cases.shaft_teeth))
    }

    /// Takes the next case in order.
    pub(crate) fn push(&mut self, case: Case, report: CaseReport) {
        let c = &mut self.cases;
        if c.shapes.is_empty() {
            c.form = case.pair.form();
            c.map = Some(case.map().shared());
            c.shaft_teeth = case.pair.shaft_teeth().is_some();
        }
        if let Some(h) = &mut self.hash {
            if !c.shapes.is_empty() {
                h.write(b",");
            }
            let _ = serde_json::to_writer(&mut *h, &case);
        }
        c.shapes.push(CaseShape::of(&case).pack());
        c.iso_kv.push(iso_kv(&case, &report).unwrap_or(f64::NAN));
        let id = match self.note_ids.get(&report.step_note) {
            Some(&id) => id,
            None => {
                let id = c.notes.len() as u32;
                c.notes.push(report.step_note.clone());
                self.note_ids.insert(report.step_note.clone(), id);
                id
            }
        };
        c.note_of.push(id);
        for w in &report.warnings {
            if self.seen.insert(w.clone()) {
                c.warnings.push(w.clone());
            }
        }
        if let Some((cases, reports)) = &mut c.held {
            cases.push(case);
            reports.push(report);
        }
    }

    /// The cases, with the fingerprint when every case was taken.
    pub(crate) fn finish(self) -> Cases {
        if let Some(mut h) = self.hash {
            h.write(b"],");
            h.write(self.tail.get(1..).unwrap_or_default());
            let _ = self.cases.fingerprint.set(h.finish());
        }
        self.cases
    }
}

impl Cases {
    fn held(&self, i: usize) -> Option<(&Case, &CaseReport)> {
        let (cases, reports) = self.held.as_ref()?;
        let k = i.checked_sub(self.known.start)?;
        Some((cases.get(k)?, reports.get(k)?))
    }

    fn known(&self, i: usize) -> Option<usize> {
        i.checked_sub(self.known.start)
            .filter(|_| self.known.contains(&i))
    }

    fn make(&self, i: usize) -> (Case, CaseReport) {
        self.plan
            .make(i)
            .unwrap_or_else(|e| panic!("case {i} of the study was not validated: {e}"))
    }
}

impl Study {
    /// Number of cases.
    pub fn case_count(&self) -> usize {
        self.cases.plan.count()
    }

    /// Case `index`, borrowed when the study holds it and made again from
    /// the plan when it does not (the same case either way).
    ///
    /// # Panics
    ///
    /// When `index` is past the last case, or it names a case that was not
    /// validated (a study [of a range](crate::study::config::Config::study_of)
    /// validates only that range) and fails validation.
    pub fn case(&self, index: usize) -> Cow<'_, Case> {
        assert!(index < self.case_count(), "no case {index} in the study");
        match self.cases.held(index) {
            Some((c, _)) => Cow::Borrowed(c),
            None => Cow::Owned(self.cases.make(index).0),
        }
    }

    /// The validation report of case `index` (as [`case`](Self::case)).
    pub fn report(&self, index: usize) -> Cow<'_, CaseReport> {
        assert!(index < self.case_count(), "no case {index} in the study");
        match self.cases.held(index) {
            Some((_, r)) => Cow::Borrowed(r),
            None => Cow::Owned(self.cases.make(index).1),
        }
    }

    /// The cases of `range` in order, each as [`case`](Self::case) gives it.
    pub fn cases_in(&self, range: Range<usize>) -> impl Iterator<Item = Cow<'_, Case>> + '_ {
        range.map(move |i| self.case(i))
    }

    /// Every case in order, each as [`case`](Self::case) gives it.
    pub fn iter_cases(&self) -> impl Iterator<Item = Cow<'_, Case>> + '_ {
        self.cases_in(0..self.case_count())
    }

    /// Every case, owned (moved out when the study holds them).
    pub fn into_cases(self) -> Vec<Case> {
        match self.cases.held {
            Some((cases, _)) if self.cases.known == (0..self.cases.plan.count()) => cases,
            _ => (0..self.cases.plan.count())
                .map(|i| self.cases.make(i).0)
                .collect(),
        }
    }

    /// The name of case `index` (`case-003`), without making it.
    pub fn case_name(&self, index: usize) -> String {
        match self.cases.held(index) {
            Some((c, _)) => c.name.clone(),
            None => self.cases.plan.name(index),
        }
    }

    /// The swept (or drawn) values of case `index`, without making it.
    pub fn case_values(&self, index: usize) -> Cow<'_, [SweptValue]> {
        match self.cases.held(index) {
            Some((c, _)) => Cow::Borrowed(&c.values),
            None => Cow::Owned(self.cases.plan.values(index)),
        }
    }

    /// The shape of case `index` (its steps and record), without making it
    /// when validation checked it.
    pub fn shape(&self, index: usize) -> CaseShape {
        match self.cases.known(index) {
            Some(k) => CaseShape::unpack(self.cases.shapes[k]),
            None => CaseShape::of(&self.case(index)),
        }
    }

    /// The ISO 6336-1 method B `K_v` of case `index` at its speed
    /// ([`iso_dynamic_factor`](super::report::iso_dynamic_factor)); `None`
    /// for a case whose config cannot give it (no geometric form).
    pub fn iso_dynamic_factor(&self, index: usize) -> Option<f64> {
        match self.cases.known(index) {
            Some(k) => Some(self.cases.iso_kv[k]).filter(|v| !v.is_nan()),
            None => iso_kv(&self.case(index), &self.report(index)),
        }
    }

    /// [`iso_dynamic_factor`](Self::iso_dynamic_factor) of every case, in
    /// case order.
    pub fn iso_dynamic_factors(&self) -> Vec<Option<f64>> {
        (0..self.case_count())
            .map(|i| self.iso_dynamic_factor(i))
            .collect()
    }

    /// The step note of case `index` (what the step guard chose or found).
    pub fn step_note(&self, index: usize) -> Cow<'_, str> {
        match self.cases.known(index) {
            Some(k) => Cow::Borrowed(&self.cases.notes[self.cases.note_of[k] as usize]),
            None => Cow::Owned(self.report(index).step_note.clone()),
        }
    }

    /// Whether the study holds its cases (at most [`HOLD_CASES`] of them),
    /// rather than making each again when it is asked for.
    pub fn holds_cases(&self) -> bool {
        self.cases.held.is_some()
    }

    /// The distinct warnings of the study's cases, in order (a warning
    /// that several cases share is listed once).
    pub fn warnings(&self) -> Vec<&Warning> {
        self.cases.warnings.iter().collect()
    }

    /// The form of the study's outputs ([`GearPair::form`](crate::params::GearPair::form)):
    /// one for every case, since a config gives one form and its sweeps
    /// stay in it.
    pub fn form(&self) -> Form {
        self.cases.form
    }

    /// The map of the study's coordinates, one for every case (a config
    /// gives one system, whose sweeps change its numbers, not its
    /// elements): the names and sizes of every output.
    pub fn map(&self) -> Arc<CoordinateMap> {
        self.cases.map.clone().unwrap_or_else(|| {
            let pair = crate::params::GearPair::nominal();
            crate::system::System::of_pair(&pair).map().shared()
        })
    }

    /// Whether the cases have per-tooth pitch deviations (every case or
    /// none), and so the shaft-order columns.
    pub fn has_shaft_orders(&self) -> bool {
        self.cases.shaft_teeth
    }

    /// The fingerprint of the whole study (`run.json`'s `config_hash`): its
    /// cases, the continuation and the output settings that shape the case
    /// files (not the folder name, title or format). Taken while the study
    /// is validated; a study of a range takes it, once, when asked.
    pub fn fingerprint(&self) -> String {
        self.cases
            .fingerprint
            .get_or_init(|| {
                let mut h = Fnv::new();
                h.write(b"[[");
                for i in 0..self.case_count() {
                    if i > 0 {
                        h.write(b",");
                    }
                    match self.cases.plan.make(i) {
                        Ok((c, _)) => {
                            let _ = serde_json::to_writer(&mut h, &c);
                        }
                        Err(e) => h.write(e.to_string().as_bytes()),
                    }
                }
                h.write(b"],");
                h.write(self.fingerprint_tail().get(1..).unwrap_or_default());
                h.finish()
            })
            .clone()
    }

    /// The JSON array of the settings the fingerprints take beside the
    /// cases: the continuation and the output settings that shape the case
    /// files.
    pub(crate) fn fingerprint_tail(&self) -> Vec<u8> {
        tail(
            &self.continuation,
            self.output.timeseries_mesh_periods,
            self.output.spectrum_max_order,
        )
    }
}

fn iso_kv(case: &Case, report: &CaseReport) -> Option<f64> {
    super::report::iso_dynamic_factor(case, report)
        .ok()
        .map(|k| k.factor.k_v)
}

/// The JSON array `[continuation, timeseries periods, spectrum orders]`.
pub(crate) fn tail(
    continuation: &Option<super::Continuation>,
    timeseries_mesh_periods: usize,
    spectrum_max_order: usize,
) -> Vec<u8> {
    serde_json::to_vec(&(continuation, timeseries_mesh_periods, spectrum_max_order))
        .unwrap_or_default()
}

impl PartialEq for Study {
    fn eq(&self, other: &Study) -> bool {
        self.source_name == other.source_name
            && self.sweep_paths == other.sweep_paths
            && self.output == other.output
            && self.continuation == other.continuation
            && self.monte_carlo == other.monte_carlo
            && self.case_count() == other.case_count()
            && (0..self.case_count())
                .all(|i| self.case(i) == other.case(i) && self.report(i) == other.report(i))
    }
}

/// FNV-1a, 64 bit, written to as JSON is serialised into it.
pub(crate) struct Fnv(u64);

impl Fnv {
    pub(crate) fn new() -> Fnv {
        Fnv(0xcbf29ce484222325)
    }

    fn write(&mut self, buf: &[u8]) {
        for b in buf {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x100000001b3);
        }
    }

    /// The hash as 16 hex digits.
    pub(crate) fn finish(&self) -> String {
        format!("{:016x}", self.0)
    }
}

impl std::io::Write for Fnv {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        Fnv::write(self, buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
