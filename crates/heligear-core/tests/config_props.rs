//! Property tests of config validation: whatever a config holds, `study()`
//! returns a study or a one-line message that starts with the config's
//! source name; it never panics (nor hangs: every property runs a bounded
//! number of cases, each in milliseconds).
//!
//! The configs are the repository's own with random mutations: keys set to
//! random values of random TOML types (NaN, infinities, extreme magnitudes,
//! wrong types, lists, tables, datetimes), keys deleted, unknown keys added,
//! and random edits of the TOML text.

use heligear_core::{Config, ConfigError};
use proptest::prelude::*;
use proptest::test_runner::{Config as ProptestConfig, FileFailurePersistence};
use std::path::Path;
use toml::{Table, Value};

const SOURCE: &str = "mutated.toml";

fn configs_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn configs() -> Vec<(String, Table)> {
    let dir = configs_dir();
    let mut out: Vec<(String, Table)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            (p.display().to_string(), text.parse::<Table>().unwrap())
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 3, "the repository's configs");
    out
}

/// Every leaf key of a table, as path segments (a sweep's dotted path is one segment).
fn leaves(t: &Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        match v {
            Value::Table(inner) if !inner.is_empty() => leaves(inner, prefix, out),
            _ => out.push(prefix.clone()),
        }
        prefix.pop();
    }
}

/// Numbers at the edges: zero, signs, the limits of f64, around the bounds
/// of validation, and ordinary ones.
fn edge_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        Just(1e300),
        Just(1e-300),
        Just(1e6),
        Just(1e15),
        Just(1e16),
        Just(-1.0),
        Just(0.5),
        Just(1.0),
        Just(45.0),
        Just(90.0),
        any::<f64>(),
        -1e4f64..1e4,
        (-30i32..30, 1.0f64..10.0).prop_map(|(e, m)| m * 10f64.powi(e)),
    ]
}

fn edge_int() -> impl Strategy<Value = i64> {
    prop_oneof![
        Just(0i64),
        Just(-1),
        Just(1),
        Just(4),
        Just(5),
        Just(i64::MAX),
        Just(i64::MIN),
        Just(1 << 20),
        Just((1 << 20) + 1),
        Just(1_000_000_000),
        any::<i64>(),
        -100i64..200,
    ]
}

fn scalar() -> impl Strategy<Value = Value> {
    prop_oneof![
        4 => edge_float().prop_map(Value::Float),
        3 => edge_int().prop_map(Value::Integer),
        1 => any::<bool>().prop_map(Value::Boolean),
        1 => prop_oneof![
            Just("auto".to_string()),
            Just("left".to_string()),
            Just("right".to_string()),
            Just("gear".to_string()),
            Just("up".to_string()),
            Just("operating.speed_rpm".to_string()),
            Just(String::new()),
            "\\PC{0,12}",
        ]
        .prop_map(Value::String),
        1 => Just(Value::Datetime("1979-05-27T07:32:00Z".parse().unwrap())),
    ]
}

/// A random TOML value of any type, nested at most two deep.
fn value() -> impl Strategy<Value = Value> {
    scalar().prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(Value::Array),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..3)
                .prop_map(|kv| Value::Table(kv.into_iter().collect())),
        ]
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    /// Set the `n`-th leaf (modulo their number) to a value.
    Set(usize, Value),
    /// Delete the `n`-th leaf.
    Delete(usize),
    /// Set a key (known or not) in the `n`-th table.
    Add(usize, String, Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let key = prop_oneof![
        Just("mass_kg".to_string()),
        Just("teeth".to_string()),
        Just("speed_rpm".to_string()),
        Just("steps_per_mesh_period".to_string()),
        Just("pitch_error.scale".to_string()),
        Just("operating.speed_rpm".to_string()),
        Just("accuracy_class".to_string()),
        Just("centre_distance_mm".to_string()),
        Just("bore_diameter_mm".to_string()),
        Just("web_thickness_mm".to_string()),
        "[a-z_]{1,10}",
    ];
    prop_oneof![
        5 => (any::<usize>(), value()).prop_map(|(n, v)| Mutation::Set(n, v)),
        2 => any::<usize>().prop_map(Mutation::Delete),
        2 => (any::<usize>(), key, value()).prop_map(|(n, k, v)| Mutation::Add(n, k, v)),
    ]
}

fn table_at<'a>(t: &'a mut Table, path: &[String]) -> Option<&'a mut Table> {
    let mut t = t;
    for p in path {
        t = t.get_mut(p)?.as_table_mut()?;
    }
    Some(t)
}

fn apply(base: &Table, mutations: &[Mutation]) -> Table {
    let mut t = base.clone();
    for m in mutations {
        let mut paths = Vec::new();
        leaves(&t, &mut Vec::new(), &mut paths);
        if paths.is_empty() {
            continue;
        }
        match m {
            Mutation::Set(n, v) => {
                let p = &paths[n % paths.len()];
                if let Some(parent) = table_at(&mut t, &p[..p.len() - 1]) {
                    parent.insert(p[p.len() - 1].clone(), v.clone());
                }
            }
            Mutation::Delete(n) => {
                let p = &paths[n % paths.len()];
                if let Some(parent) = table_at(&mut t, &p[..p.len() - 1]) {
                    parent.remove(&p[p.len() - 1]);
                }
            }
            Mutation::Add(n, k, v) => {
                // The tables are the leaves' parents, and the root.
                let p = &paths[n % paths.len()];
                let depth = n % p.len();
                if let Some(parent) = table_at(&mut t, &p[..depth]) {
                    parent.insert(k.clone(), v.clone());
                }
            }
        }
    }
    t
}

/// `study()` of a table: Ok, or a message that names the source.
fn check(config: &Config) -> Result<(), TestCaseError> {
    match config.study() {
        Ok(study) => {
            prop_assert!(study.case_count() > 0);
            for c in study.iter_cases() {
                prop_assert!(c.solver.steps_per_mesh_period >= 4);
                prop_assert!(c.pair.pinion_speed_rpm.is_finite() && c.pair.pinion_speed_rpm > 0.0);
                prop_assert!(c.pair.pinion.mass.is_finite() && c.pair.pinion.mass > 0.0);
                prop_assert!(c.pair.excitation.mesh_stiffness.mean.is_finite());
            }
        }
        Err(e) => check_message(&e, config.source_name())?,
    }
    Ok(())
}

fn check_message(e: &ConfigError, source: &str) -> Result<(), TestCaseError> {
    let msg = e.to_string();
    prop_assert!(msg.starts_with(source), "{msg}");
    prop_assert!(msg.len() > source.len() + 2, "{msg}");
    prop_assert!(!msg.contains('\n'), "one line: {msg}");
    Ok(())
}

fn proptest_config() -> ProptestConfig {
    ProptestConfig {
        cases: 256,
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn mutated_configs_validate_or_name_the_source(
        which in any::<usize>(),
        mutations in prop::collection::vec(mutation(), 1..6),
    ) {
        let bases = configs();
        let (_, base) = &bases[which % bases.len()];
        let table = apply(base, &mutations);
        check(&Config::from_table(table, SOURCE).with_base_dir(configs_dir()))?;
    }

    #[test]
    fn random_edits_of_the_toml_text_parse_and_validate_or_name_the_source(
        which in any::<usize>(),
        edits in prop::collection::vec((any::<usize>(), 0usize..8, "\\PC{0,6}"), 1..4),
    ) {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
            .collect();
        names.sort();
        let mut text = std::fs::read_to_string(&names[which % names.len()]).unwrap();
        for (at, cut, insert) in &edits {
            let mut at = at % (text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let mut end = (at + cut).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            text.replace_range(at..end, insert);
        }
        match Config::from_toml_str(&text, SOURCE) {
            Ok(config) => check(&config)?,
            Err(e) => check_message(&e, SOURCE)?,
        }
    }

    #[test]
    fn overrides_apply_or_name_the_source(
        path in prop_oneof![
            Just("operating.speed_rpm".to_string()),
            Just("sweep.operating.speed_rpm".to_string()),
            Just("sweep.pitch_error.scale".to_string()),
            Just("pinion".to_string()),
            Just("sweep".to_string()),
            Just("a..b".to_string()),
            "[a-z_.]{0,20}",
        ],
        value in "\\PC{0,16}",
    ) {
        let bases = configs();
        let mut config = Config::from_table(bases[0].1.clone(), SOURCE).with_base_dir(configs_dir());
        match config.set_assignment(&format!("{path}={value}")) {
            Ok(()) => check(&config)?,
            Err(e) => check_message(&e, SOURCE)?,
        }
    }
}

#[test]
fn the_repository_configs_validate() {
    for (name, table) in configs() {
        let study = Config::from_table(table, &name)
            .with_base_dir(configs_dir())
            .study();
        assert!(study.is_ok(), "{name}: {:?}", study.err());
    }
}

fn lumped() -> Config {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baseline-lumped.toml");
    let text = std::fs::read_to_string(path).unwrap();
    Config::from_toml_str(&text, "lumped.toml").unwrap()
}

#[test]
fn a_base_fault_is_named_about_the_file_not_about_a_sweep_case() {
    let mut c = lumped();
    c.set("pinion.mass_kg", "-1").unwrap();
    let e = c.study().unwrap_err().to_string();
    assert_eq!(
        e,
        "lumped.toml: pinion.mass_kg: expected a positive value, got -1"
    );
    // A swept value at fault is named with its case.
    let mut c = lumped();
    c.set("sweep.pitch_error.scale", "[1, -3]").unwrap();
    let e = c.study().unwrap_err().to_string();
    assert!(
        e.starts_with("lumped.toml (sweep case 1: pitch_error.scale = -3): pitch_error.scale:"),
        "{e}"
    );
}

#[test]
fn a_base_value_that_every_sweep_case_overrides_does_not_refuse_the_config() {
    // 256 steps per mesh period are too few at 100 rpm (the mesh period is
    // long against the highest natural period) but enough at 1500 and 3000.
    let mut c = lumped();
    c.set("operating.speed_rpm", "100").unwrap();
    c.set("sweep.operating.speed_rpm", "[1500, 3000]").unwrap();
    let study = c.study().unwrap();
    assert_eq!(study.case_count(), 14);
}

#[test]
fn absurd_magnitudes_are_refused_with_their_bound() {
    for (key, value, fragment) in [
        ("pinion.mass_kg", "1e300", "up to 1e6 kg, got 1e300"),
        ("operating.speed_rpm", "1e12", "up to 1e6 rpm"),
        (
            "mesh.mean_stiffness_n_per_m",
            "1e16",
            "up to 1e15 N/m, got 1e16",
        ),
        (
            "bearings.gear.axial_stiffness_n_per_m",
            "1e20",
            "up to 1e15 N/m",
        ),
        (
            "operating.pinion_torque_nm",
            "1e10",
            "expected a positive value up to 1e9 N m",
        ),
        (
            "operating.pinion_torque_nm",
            "-200",
            "expected a positive value, got -200",
        ),
        ("mesh.backlash_um", "1e6", "from 0 to 1e5 um"),
        (
            "pitch_error.amplitude_um",
            "1e300",
            "from 0 to 1e5 um, got 1e300",
        ),
        ("pinion.mass_kg", "1e-300", "no finite natural frequency"),
    ] {
        let mut c = lumped();
        c.set(key, value).unwrap();
        let e = c.study().unwrap_err().to_string();
        assert!(e.contains(fragment), "{key} = {value}: {e}");
        assert!(e.starts_with("lumped.toml: "), "{e}");
    }
}
