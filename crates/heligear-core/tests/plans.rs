//! Studies that make their cases when asked for: the same cases, reports,
//! fingerprints and results as a study that holds them.

use heligear_core::study::sweep::{run, Finished, RunOptions};
use heligear_core::study::{fingerprint, Outcome, HOLD_CASES};
use heligear_core::{Config, Study};
use std::collections::BTreeMap;
use std::sync::Mutex;

fn config(name: &str) -> Config {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(name);
    Config::from_path(&path).unwrap()
}

/// Everything a study says about its cases, held against unheld.
fn assert_same(held: &Study, unheld: &Study) {
    assert!(held.holds_cases() && !unheld.holds_cases());
    assert_eq!(held.case_count(), unheld.case_count());
    assert_eq!(held.fingerprint(), unheld.fingerprint());
    assert_eq!(held.warnings(), unheld.warnings());
    assert_eq!(held.form(), unheld.form());
    assert_eq!(held.has_shaft_orders(), unheld.has_shaft_orders());
    for i in 0..held.case_count() {
        assert_eq!(held.case(i), unheld.case(i), "case {i}");
        assert_eq!(held.report(i), unheld.report(i), "report {i}");
        assert_eq!(held.case_name(i), unheld.case_name(i));
        assert_eq!(held.case_values(i), unheld.case_values(i));
        assert_eq!(held.shape(i), unheld.shape(i));
        assert_eq!(held.step_note(i), unheld.step_note(i));
        assert_eq!(held.case_fingerprint(i), unheld.case_fingerprint(i));
    }
    assert!(held == unheld);
}

/// The metrics of every run of `study` (cases `cases`), by run.
fn metrics(study: &Study, cases: Option<std::ops::Range<usize>>) -> BTreeMap<String, Vec<u64>> {
    let out = Mutex::new(BTreeMap::new());
    let options = RunOptions {
        threads: Some(2),
        cases,
        ..RunOptions::default()
    };
    run(study, &Finished::new(), &options, |o: Outcome| {
        let m = o.metrics().map(|m| m.values()).unwrap_or_default();
        let m: Vec<u64> = m.iter().map(|v| v.to_bits()).collect();
        out.lock().unwrap().insert(o.key.name_in(study), m);
    })
    .unwrap();
    out.into_inner().unwrap()
}

#[test]
fn an_unheld_study_is_the_held_one_for_every_shipped_config() {
    for name in [
        "baseline.toml",
        "baseline-lumped.toml",
        "measured-pitch.toml",
        "monte-carlo.toml",
        "sdof-backlash.toml",
        "speed-sweep.toml",
    ] {
        let c = config(name);
        assert_same(&c.study().unwrap(), &c.study_unheld(None).unwrap());
    }
}

#[test]
fn the_streamed_fingerprint_is_the_fingerprint_of_the_whole_case_list() {
    // The study's fingerprint is taken a case at a time as validation goes;
    // it is the hash of the JSON of (cases, continuation, output settings).
    for name in ["baseline.toml", "sdof-backlash.toml", "monte-carlo.toml"] {
        let study = config(name).study().unwrap();
        let whole = fingerprint(&(
            &study.clone().into_cases(),
            &study.continuation,
            study.output.timeseries_mesh_periods,
            study.output.spectrum_max_order,
        ));
        assert_eq!(study.fingerprint(), whole, "{name}");
    }
}

#[test]
fn unheld_runs_give_the_held_runs_metrics_to_the_bit() {
    // Cases made a chunk at a time run in other batches; each lane's bits
    // do not depend on its batch.
    let c = config("monte-carlo.toml");
    let (held, unheld) = (c.study().unwrap(), c.study_unheld(Some(2)).unwrap());
    let a = metrics(&held, Some(0..24));
    assert_eq!(a.len(), 24);
    assert_eq!(a, metrics(&unheld, Some(0..24)));
    // A continuation runs its chains from made cases too.
    let c = config("sdof-backlash.toml");
    let (held, unheld) = (c.study().unwrap(), c.study_unheld(Some(2)).unwrap());
    assert_eq!(metrics(&held, None), metrics(&unheld, None));
}

#[test]
fn a_study_of_more_than_the_hold_limit_holds_no_case() {
    let mut c = config("monte-carlo.toml");
    c.set("monte_carlo.samples", &(HOLD_CASES + 1).to_string())
        .unwrap();
    let big = c.study_with_threads(Some(2)).unwrap();
    assert!(!big.holds_cases());
    assert_eq!(big.case_count(), HOLD_CASES + 1);
    // Sample i is the same whatever the sample count.
    let small = config("monte-carlo.toml").study().unwrap();
    assert_eq!(big.case_values(17), small.case_values(17));
    assert_eq!(big.case(17).pair, small.case(17).pair);
    assert_eq!(big.case_name(HOLD_CASES), format!("case-{HOLD_CASES}"));
    // A chunk of it is few enough cases to hold: a worker makes each once.
    let chunk = c.study_of(HOLD_CASES - 7..HOLD_CASES + 1, Some(1)).unwrap();
    assert!(chunk.holds_cases());
    assert_eq!(chunk.case(HOLD_CASES), big.case(HOLD_CASES));
}

#[test]
fn a_study_of_a_range_validates_and_holds_only_that_range() {
    let c = config("monte-carlo.toml");
    let whole = c.study().unwrap();
    let part = c.study_of(40..48, Some(1)).unwrap();
    assert_eq!(part.case_count(), whole.case_count());
    for i in 40..48 {
        assert_eq!(part.case(i), whole.case(i));
    }
    // Cases outside the range are made when asked for, and the
    // fingerprint is the whole study's.
    assert_eq!(part.case(3), whole.case(3));
    assert_eq!(part.shape(150), whole.shape(150));
    assert_eq!(part.fingerprint(), whole.fingerprint());
    assert!(c.study_of(190..201, None).is_err());
    assert!(c.study_of(5..5, None).is_err());
}

#[test]
fn validation_names_the_first_bad_sample_of_an_unheld_study() {
    // Backlash drawn from a normal law goes negative for some samples; the
    // first of them in sample order is the one named, held or not.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/monte-carlo.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("\"mesh.backlash_um\""))
        .unwrap();
    let text = text.replace(
        line,
        "\"mesh.backlash_um\" = { distribution = \"normal\", mean = 20, std = 15 }",
    );
    let c = Config::from_toml_str(&text, "monte-carlo.toml").unwrap();
    let held = c.study().unwrap_err().to_string();
    let unheld = c.study_unheld(Some(2)).unwrap_err().to_string();
    assert_eq!(held, unheld);
    assert!(held.contains("(sample "), "{held}");
}

#[test]
fn validation_stops_on_its_flag_before_its_next_block() {
    // A raised flag stops validation before its first block: nothing is
    // validated and the error says how far it got; a lowered one changes
    // nothing.
    use heligear_core::ConfigError;
    use std::sync::atomic::AtomicBool;
    let mut c = config("monte-carlo.toml");
    c.set("monte_carlo.samples", "5000").unwrap();
    match c.study_until(Some(1), Some(&AtomicBool::new(true))) {
        Err(ConfigError::Interrupted {
            validated, cases, ..
        }) => assert_eq!((validated, cases), (0, 5000)),
        other => panic!(
            "expected Interrupted, got {:?}",
            other.map(|s| s.case_count())
        ),
    }
    let study = c
        .study_until(Some(1), Some(&AtomicBool::new(false)))
        .unwrap();
    assert_eq!(study.fingerprint(), c.study().unwrap().fingerprint());
}
