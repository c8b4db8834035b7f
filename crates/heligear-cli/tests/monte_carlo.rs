//! `[monte_carlo]` through the binary: the samples are the cases, each the
//! same whatever the sample count and the thread count.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn heligear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heligear"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."))
        .output()
        .expect("run heligear")
}

const QUICK: [&str; 4] = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=16",
];

fn summary(dir: &Path, extra: &[&str]) -> String {
    let out = dir.to_str().unwrap();
    let mut args = vec![
        "sweep",
        "configs/monte-carlo.toml",
        "--summary-only",
        "--out",
        out,
    ];
    args.extend(QUICK);
    args.extend(extra);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    fs::read_to_string(dir.join("summary.csv")).unwrap()
}

#[test]
fn samples_are_cases_whatever_the_count_and_the_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let one = summary(
        &tmp.path().join("one"),
        &["-j", "1", "--set", "monte_carlo.samples=40"],
    );
    let two = summary(
        &tmp.path().join("two"),
        &["-j", "2", "--set", "monte_carlo.samples=40"],
    );
    assert_eq!(one, two);
    let few = summary(&tmp.path().join("few"), &["--set", "monte_carlo.samples=5"]);
    let lines: Vec<&str> = one.lines().collect();
    assert_eq!(few.lines().collect::<Vec<_>>(), lines[..6]);
    assert!(lines[0].starts_with(
        "case,status,mesh.backlash_um,mesh.damping_ratio,operating.pinion_torque_nm,pitch_error.scale,"
    ));
    assert_eq!(lines.len(), 41);
    // Drawn values within their bounds, and all different.
    let mut seen = std::collections::BTreeSet::new();
    for row in &lines[1..] {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[1], "ok");
        let backlash: f64 = f[2].parse().unwrap();
        let torque: f64 = f[4].parse().unwrap();
        assert!((60.0..=140.0).contains(&backlash) && (150.0..250.0).contains(&torque));
        assert!(seen.insert(f[2].to_string()));
    }
    // No jumps along samples, and run.json keeps the plan.
    assert!(!tmp.path().join("one/jumps.csv").exists());
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(tmp.path().join("one/run.json")).unwrap())
            .unwrap();
    assert_eq!(run["monte_carlo"]["samples"], 40);
    assert_eq!(
        run["monte_carlo"]["vary"][0][1]["distribution"],
        "truncated_normal"
    );
}

#[test]
fn bad_plans_are_refused_naming_the_key() {
    for (set, expected) in [
        (
            "sweep.operating.speed_rpm=[1000, 2000]",
            "monte_carlo: a Monte Carlo study draws its cases; give it without [sweep]",
        ),
        (
            "monte_carlo.vary.\"mesh.backlash_mm\"={ distribution = \"normal\", mean = 1, std = 1 }",
            "monte_carlo.vary.\"mesh.backlash_mm\": unknown key (expected",
        ),
        (
            "monte_carlo.vary.\"output.directory\"={ distribution = \"normal\", mean = 1, std = 1 }",
            "monte_carlo.vary.\"output.directory\": the output settings apply to the whole run",
        ),
    ] {
        let r = heligear(&["params", "configs/monte-carlo.toml", "--set", set]);
        assert_eq!(r.status.code(), Some(2), "{set}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.starts_with(&format!("error: configs/monte-carlo.toml: {expected}")),
            "{err}"
        );
    }
}
