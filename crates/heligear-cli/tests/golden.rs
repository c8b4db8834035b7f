//! Golden outputs: every shipped config, run as a user would, must write the
//! same bytes as the outputs committed under `tests/golden/`.
//!
//! The committed files were written by heligear before its modules were
//! reorganised; any change that moves a number, a column or a status text
//! shows here as a failing file. Each config runs twice: with its full
//! solver settings and `--summary-only` (the summary, analysis, jump,
//! hysteresis and final-state files), and with every output on but short
//! records and two swept values (the case files as well), so that the
//! committed tree stays small (about 1 MB).
//!
//! To write the files anew after a change that is meant to move results
//! (and raises `RESULTS_REVISION`): `HELIGEAR_BLESS=1 cargo test -p
//! heligear-cli --test golden`, then read the diff before committing it.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// One golden run: a name (its folder under `tests/golden/`), the
/// arguments after the config, and the exit code it ends with.
struct Golden {
    name: &'static str,
    config: &'static str,
    args: &'static [&'static str],
    code: i32,
}

/// Short records for the runs that write case files.
const SHORT: [&str; 8] = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=8",
    "--set",
    "output.timeseries_mesh_periods=1",
    "--set",
    "output.spectrum_max_order=4",
];

fn runs() -> Vec<Golden> {
    let summary: &'static [&'static str] = &["--summary-only"];
    let mut runs = vec![
        Golden {
            name: "baseline-summary",
            config: "configs/baseline.toml",
            args: summary,
            code: 0,
        },
        Golden {
            name: "baseline-lumped-summary",
            config: "configs/baseline-lumped.toml",
            args: summary,
            code: 0,
        },
        // The same files from one thread: the seven cases in one batch, in
        // the 8-lane kernel on a CPU with AVX-512 (the 4-lane one on two
        // threads above).
        Golden {
            name: "baseline-lumped-summary",
            config: "configs/baseline-lumped.toml",
            args: &["--summary-only", "--jobs", "1"],
            code: 0,
        },
        Golden {
            name: "speed-sweep-summary",
            config: "configs/speed-sweep.toml",
            args: summary,
            code: 0,
        },
        Golden {
            name: "sdof-backlash-summary",
            config: "configs/sdof-backlash.toml",
            args: summary,
            code: 0,
        },
        // A case that stops at once: its status text is part of the file.
        Golden {
            name: "diverged-summary",
            config: "configs/baseline-lumped.toml",
            args: &[
                "--summary-only",
                "--set",
                "solver.divergence_limit_mm=0.01",
                "--set",
                "sweep.pitch_error.scale=[0, 11]",
            ],
            code: 1,
        },
    ];
    let full: [(&'static str, &'static str, &'static str); 4] = [
        (
            "baseline-files",
            "configs/baseline.toml",
            "sweep.pitch_error.scale=[0, 11]",
        ),
        (
            "baseline-lumped-files",
            "configs/baseline-lumped.toml",
            "sweep.pitch_error.scale=[1, 9]",
        ),
        (
            "speed-sweep-files",
            "configs/speed-sweep.toml",
            "sweep.operating.speed_rpm=[1500, 4000]",
        ),
        (
            "sdof-backlash-files",
            "configs/sdof-backlash.toml",
            "sweep.dimensionless.omega=[0.8, 1.2]",
        ),
    ];
    for (name, config, sweep) in full {
        let mut args: Vec<&'static str> = SHORT.to_vec();
        args.push("--set");
        args.push(sweep);
        runs.push(Golden {
            name,
            config,
            args: Box::leak(args.into_boxed_slice()),
            code: 0,
        });
    }
    runs
}

/// Every file of a run folder but `run.json` (it holds the wall time and
/// the version), by path relative to the folder.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
                if rel != "run.json" {
                    out.insert(rel, fs::read(&p).unwrap());
                }
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

#[test]
fn every_config_writes_the_committed_golden_outputs_byte_for_byte() {
    let bless = std::env::var_os("HELIGEAR_BLESS").is_some();
    let golden_root = root().join("tests/golden");
    let tmp = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (k, run) in runs().into_iter().enumerate() {
        let out = tmp.path().join(format!("{k}-{}", run.name));
        let o = Command::new(env!("CARGO_BIN_EXE_heligear"))
            .arg("sweep")
            .arg(run.config)
            .args(run.args)
            .arg("--out")
            .arg(&out)
            .current_dir(root())
            .output()
            .expect("run heligear");
        assert_eq!(
            o.status.code(),
            Some(run.code),
            "{}: {}",
            run.name,
            String::from_utf8_lossy(&o.stderr)
        );
        let got = files(&out);
        let dir = golden_root.join(run.name);
        if bless {
            let _ = fs::remove_dir_all(&dir);
            for (rel, bytes) in &got {
                let p = dir.join(rel);
                fs::create_dir_all(p.parent().unwrap()).unwrap();
                fs::write(p, bytes).unwrap();
            }
            continue;
        }
        let want = files(&dir);
        let names = |m: &BTreeMap<String, Vec<u8>>| m.keys().cloned().collect::<Vec<_>>();
        if names(&got) != names(&want) {
            failures.push(format!(
                "{}: files {:?}, committed {:?}",
                run.name,
                names(&got),
                names(&want)
            ));
            continue;
        }
        for (rel, bytes) in &got {
            if want[rel] != *bytes {
                let (g, w) = (
                    String::from_utf8_lossy(bytes),
                    String::from_utf8_lossy(&want[rel]),
                );
                let line = g
                    .lines()
                    .zip(w.lines())
                    .position(|(a, b)| a != b)
                    .unwrap_or(g.lines().count().min(w.lines().count()));
                failures.push(format!(
                    "{}/{rel}: differs first at line {}:\n  got       {}\n  committed {}",
                    run.name,
                    line + 1,
                    g.lines().nth(line).unwrap_or("<end>"),
                    w.lines().nth(line).unwrap_or("<end>")
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
