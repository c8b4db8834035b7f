//! The `heligear` binary end to end: configs, output layout, determinism and
//! bad input.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn heligear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heligear"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run heligear")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn baseline_text() -> String {
    fs::read_to_string(root().join("configs/baseline-lumped.toml")).unwrap()
}

/// Short runs for the tests that check plumbing, not physics.
const QUICK: [&str; 4] = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=16",
];

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn every_config_runs_into_a_folder_with_the_expected_columns_and_rows() {
    let mut n = 0;
    for entry in fs::read_dir(root().join("configs")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        n += 1;
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let o = heligear(&[
            "sweep",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
        let (header, rows) = read_csv(&out.join("summary.csv"));
        assert_eq!(&header[..2], ["case", "status"]);
        let run: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        assert_eq!(run["finished"], true);
        let swept = run["sweep_paths"].as_array().unwrap().len();
        // case, status, (branch,) swept paths, 5 channels x 5 measures, 2
        // fractions, 29 dynamics (3 dynamic factors, 6 of the DTE, 4
        // supports x 5); with per-tooth errors 5 channels x 8 shaft
        // measures and the pairs' contact share. The dimensionless form
        // has one channel, delta'', and 8 dynamics (2 factors, the DTE).
        let dimensionless = fs::read_to_string(&path)
            .unwrap()
            .lines()
            .any(|l| l.trim() == "[dimensionless]");
        let branch = usize::from(!run["continuation"].is_null());
        let shaft = header.last().map(String::as_str) == Some("min_pair_contact_fraction");
        let channels = if dimensionless { 1 } else { 5 };
        assert_eq!(
            header.len(),
            2 + branch
                + swept
                + 5 * channels
                + 2
                + if dimensionless { 8 } else { 29 }
                + if shaft { 41 } else { 0 },
            "{}",
            path.display()
        );
        assert_eq!(
            shaft,
            path.ends_with("measured-pitch.toml"),
            "{}",
            path.display()
        );
        let stems: &[&str] = if dimensionless {
            &["delta_pp"]
        } else {
            &["pinion_y", "gear_y", "pinion_z", "gear_z", "torsional"]
        };
        let unit = if dimensionless { "" } else { "_g" };
        for ch in stems {
            for m in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
                assert!(header.contains(&format!("{ch}_{m}{unit}")));
            }
        }
        let (time, frequency) = if dimensionless {
            ("tau", "frequency_ratio")
        } else {
            ("time_s", "frequency_hz")
        };
        assert_eq!(rows.len() as u64, run["cases_total"].as_u64().unwrap());
        for row in &rows {
            assert_eq!(row.len(), header.len());
            assert_eq!(row[1], "ok", "{}: {row:?}", path.display());
            let case = out.join("cases").join(&row[0]);
            let (ts, ts_rows) = read_csv(&case.join("timeseries.csv"));
            assert_eq!(ts[0], time);
            assert!(!ts_rows.is_empty());
            let (sp, _) = read_csv(&case.join("spectrum.csv"));
            assert_eq!(sp[..2], [frequency, "mesh_order"]);
        }
    }
    assert!(
        n >= 3,
        "expected the baseline, its lumped twin and a speed sweep"
    );
}

#[test]
fn baseline_study_has_seven_ok_rows_in_scale_order() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("b");
    let o = heligear(&[
        "sweep",
        "configs/baseline.toml",
        "--out",
        out.to_str().unwrap(),
        "--summary-only",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(header[2], "pitch_error.scale");
    let scales: Vec<&str> = rows.iter().map(|r| r[2].as_str()).collect();
    assert_eq!(scales, ["0", "1", "3", "5", "7", "9", "11"]);
    assert!(rows.iter().all(|r| r[1] == "ok"));
    assert!(
        !out.join("cases").exists(),
        "--summary-only writes no case files"
    );
}

#[test]
fn summary_is_byte_identical_on_one_two_and_four_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for jobs in ["1", "2", "4"] {
        let out = tmp.path().join(format!("j{jobs}"));
        let mut args = vec![
            "sweep",
            "configs/speed-sweep.toml",
            "--summary-only",
            "--jobs",
            jobs,
            "--out",
        ];
        let o = out.to_str().unwrap().to_string();
        args.push(&o);
        args.extend(QUICK);
        let r = heligear(&args);
        assert!(r.status.success(), "{}", stderr(&r));
        outputs.push(fs::read(out.join("summary.csv")).unwrap());
    }
    assert_eq!(outputs[0], outputs[1]);
    assert_eq!(outputs[0], outputs[2]);
}

#[test]
fn params_shows_the_derived_values_of_model_section_8() {
    let o = heligear(&["params", "configs/baseline.toml", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let d = &v["derived"];
    let close =
        |x: &serde_json::Value, want: f64, tol: f64| (x.as_f64().unwrap() - want).abs() <= tol;
    // docs/model/09-baseline-and-validation.md: m_e 0.6105 kg, omega_n/(2 pi) 5535 Hz, F_m 5505 N,
    // static deflection 7.69 um; natural frequencies about 1614, 1808, 2546,
    // 2785, 7064 Hz (to the digits printed there).
    assert!(close(&d["equivalent_mass_kg"], 0.6104851, 1e-6));
    assert!(close(&d["mesh_natural_frequency_hz"], 5535.0, 0.5));
    assert!(close(&d["mean_mesh_force_n"], 5505.197, 1e-3));
    assert!(close(&d["static_mesh_deflection_um"], 7.69, 0.005));
    let freqs: Vec<f64> = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    for (f, want) in freqs.iter().zip([1614.0, 1808.0, 2546.0, 2785.0, 7064.0]) {
        assert!((f - want).abs() <= 0.5, "{f} vs {want}");
    }
    let table = heligear(&["params", "configs/baseline.toml"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(
        text.contains("5535.1") && text.contains("7064.3") && text.contains("torsional"),
        "{text}"
    );
}

#[test]
fn set_overrides_a_config_value() {
    let o = heligear(&[
        "params",
        "configs/baseline.toml",
        "--json",
        "--set",
        "operating.speed_rpm=3000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["derived"]["mesh_frequency_hz"].as_f64().unwrap(), 1250.0);
}

/// A bad input: the config text, the expected fragments of the message.
struct Bad {
    name: &'static str,
    text: String,
    args: Vec<&'static str>,
    expect: Vec<&'static str>,
}

fn bad_cases() -> Vec<Bad> {
    let base = baseline_text();
    let replace = |from: &str, to: &str| {
        assert!(base.contains(from), "{from}");
        base.replacen(from, to, 1)
    };
    vec![
        Bad {
            name: "unknown key",
            text: replace(
                "mass_kg = 1.4868066675698826",
                "mass_kg = 1.4868066675698826\nmass_lb = 3.2",
            ),
            args: vec![],
            expect: vec!["pinion.mass_lb", "unknown key"],
        },
        Bad {
            name: "wrong type",
            text: replace("speed_rpm = 1500", "speed_rpm = \"fast\""),
            args: vec![],
            expect: vec!["operating.speed_rpm", "wrong type", "fast"],
        },
        Bad {
            name: "missing value",
            text: replace("base_radius_mm = 36.32931283496146", ""),
            args: vec![],
            expect: vec!["pinion.base_radius_mm", "missing key"],
        },
        Bad {
            name: "non-positive mass",
            text: replace("mass_kg = 1.4868066675698826", "mass_kg = -1.5"),
            args: vec![],
            expect: vec!["pinion.mass_kg", "positive", "-1.5"],
        },
        Bad {
            name: "zero stiffness",
            text: replace(
                "mean_stiffness_n_per_m = 738400640.330499",
                "mean_stiffness_n_per_m = 0",
            ),
            args: vec![],
            expect: vec!["mesh.mean_stiffness_n_per_m", "positive", "got 0"],
        },
        Bad {
            name: "damping ratio",
            text: replace("damping_ratio = 0.07", "damping_ratio = -0.2"),
            args: vec![],
            expect: vec!["mesh.damping_ratio", "[0, 1)", "-0.2"],
        },
        Bad {
            name: "damping ratio one",
            text: base.clone(),
            args: vec!["--set", "bearings.damping_ratio=1.0"],
            expect: vec!["bearings.damping_ratio", "[0, 1)", "got 1"],
        },
        Bad {
            name: "steps too few",
            text: replace("steps_per_mesh_period = 256", "steps_per_mesh_period = 16"),
            args: vec![],
            expect: vec![
                "solver.steps_per_mesh_period",
                "too few",
                "7247 Hz",
                "got 16",
            ],
        },
        Bad {
            name: "empty sweep",
            text: replace("[0, 1, 3, 5, 7, 9, 11]", "[]"),
            args: vec![],
            expect: vec!["sweep.\"pitch_error.scale\"", "non-empty"],
        },
        Bad {
            name: "bad sweep value",
            text: replace("[0, 1, 3, 5, 7, 9, 11]", "[0, 1, -3]"),
            args: vec![],
            expect: vec![
                "sweep case 2",
                "pitch_error.scale = -3",
                "pitch_error.scale: expected a value >= 0",
            ],
        },
        Bad {
            name: "bad override",
            text: base.clone(),
            args: vec!["--set", "operating.speed_rpm=0"],
            expect: vec!["operating.speed_rpm", "positive", "got 0"],
        },
        Bad {
            name: "syntax",
            text: replace("[operating]", "[operating"),
            args: vec![],
            expect: vec!["invalid TOML"],
        },
    ]
}

#[test]
fn each_class_of_bad_input_names_file_key_and_value_exits_2_and_writes_nothing() {
    for case in bad_cases() {
        let tmp = tempfile::tempdir().unwrap();
        let cfg = tmp.path().join("bad.toml");
        fs::write(&cfg, &case.text).unwrap();
        let out = tmp.path().join("out");
        // A step count the step guard refuses stops a run; params shows it
        // (bad_input.rs checks how).
        let subs: &[&str] = if case.name == "steps too few" {
            &["sweep"]
        } else {
            &["sweep", "params"]
        };
        for &sub in subs {
            let mut args = vec![sub, cfg.to_str().unwrap()];
            let o = out.to_str().unwrap().to_string();
            if sub == "sweep" {
                args.push("--out");
                args.push(&o);
            }
            args.extend(case.args.iter().copied());
            let r = heligear(&args);
            let msg = stderr(&r);
            assert_eq!(r.status.code(), Some(2), "{} ({sub}): {msg}", case.name);
            assert!(
                msg.contains(cfg.to_str().unwrap()),
                "{}: message does not name the file: {msg}",
                case.name
            );
            for e in &case.expect {
                assert!(msg.contains(e), "{}: expected {e:?} in: {msg}", case.name);
            }
            assert_eq!(
                msg.trim_end().lines().count(),
                1,
                "{}: one line: {msg}",
                case.name
            );
            assert!(!out.exists(), "{}: nothing may be written", case.name);
        }
    }
}

#[test]
fn a_diverging_case_is_reported_and_the_others_complete() {
    // No backlash (linear mesh), no damping and a 90 % stiffness modulation:
    // at 33907 rpm the mesh frequency (14128 Hz) is twice the 7064 Hz
    // torsional mode, the principal parametric resonance, and the response
    // grows without bound until it crosses the 10 mm divergence limit. At
    // 1500 rpm the same system stays bounded.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    let o = out.to_str().unwrap().to_string();
    let args = [
        "sweep",
        "configs/baseline-lumped.toml",
        "--summary-only",
        "--out",
        &o,
        "--set",
        "mesh.backlash_um=0",
        "--set",
        "mesh.damping_ratio=0",
        "--set",
        "bearings.damping_ratio=0",
        "--set",
        "mesh.stiffness_cos_relative=[0.9]",
        "--set",
        "mesh.stiffness_sin_relative=[0.0]",
        "--set",
        "sweep.pitch_error.scale=[1]",
        "--set",
        "sweep.operating.speed_rpm=[1500, 33907]",
    ];
    let r = heligear(&args);
    assert_eq!(r.status.code(), Some(1), "{}", stderr(&r));
    let (_, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][1], "ok");
    let status = &rows[1][1];
    assert!(
        status.contains("diverged")
            && status.contains("beyond the divergence limit")
            && status.contains("t = "),
        "{status}"
    );
    assert!(rows[1][4].is_empty(), "a failed case has no metrics");
}

#[test]
fn an_existing_folder_is_not_overwritten_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let mut args = vec!["simulate", "configs/baseline.toml", "--out"];
    let o = out.to_str().unwrap().to_string();
    args.push(&o);
    args.extend(QUICK);
    let r = heligear(&args);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("not empty") && stderr(&r).contains("--force"));
    let mut forced = args.clone();
    forced.push("--force");
    let r = heligear(&forced);
    assert!(r.status.success(), "{}", stderr(&r));
    assert_eq!(
        fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine",
        "--force replaces only heligear's files"
    );
    let (_, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(rows.len(), 1);
}

#[test]
fn geometric_and_lumped_baselines_give_identical_summaries() {
    let tmp = tempfile::tempdir().unwrap();
    let mut bytes = Vec::new();
    for cfg in ["configs/baseline.toml", "configs/baseline-lumped.toml"] {
        let out = tmp.path().join(cfg.replace('/', "_"));
        let r = heligear(&[
            "sweep",
            cfg,
            "--summary-only",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(r.status.success(), "{}", stderr(&r));
        bytes.push(fs::read_to_string(out.join("summary.csv")).unwrap());
    }
    // Every column but the ISO 6336-1 K_v, which needs the geometric form
    // (the lumped form leaves it empty).
    let (g, l) = (&bytes[0], &bytes[1]);
    let header: Vec<&str> = g.lines().next().unwrap().split(',').collect();
    assert_eq!(l.lines().next(), g.lines().next());
    let iso = header.iter().position(|c| *c == "kv_iso6336").unwrap();
    for (a, b) in g.lines().zip(l.lines()).skip(1) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(',').collect(), b.split(',').collect());
        assert!(a[iso].parse::<f64>().unwrap() > 1.0, "{}", a[iso]);
        assert_eq!(b[iso], "");
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            if k != iso {
                assert_eq!(x, y, "{}", header[k]);
            }
        }
    }
    assert_eq!(g.lines().count(), l.lines().count());
}

#[test]
fn params_table_of_the_geometric_baseline_shows_geometry_standards_and_resonances() {
    let o = heligear(&["params", "configs/baseline.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "1.585717",
        "1.098462",
        "27.51 / 44.01",
        "17.023",
        "12.826",
        "18.460",
        "7.384006e8",
        "6.278 / 6.5",
        "5535.1",
        "1613.7",
        "7064.3",
        "torsional",
        "resonance rpm",
    ] {
        assert!(text.contains(want), "missing {want} in\n{text}");
    }
}

/// Progress lines, as a log file receives them.
fn progress_lines(progress: &str) -> Vec<(usize, usize)> {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut args = vec![
        "sweep",
        "configs/baseline-lumped.toml",
        "--summary-only",
        "--progress",
        progress,
        "--out",
        out.to_str().unwrap(),
        "--set",
        "sweep.pitch_error.scale=[0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19]",
    ];
    args.extend(QUICK);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    stderr(&r)
        .lines()
        .filter_map(|l| l.strip_prefix("progress: "))
        .map(|l| {
            let words: Vec<&str> = l.split(' ').collect();
            assert_eq!((words[1], words[3]), ("of", "cases"), "{l}");
            assert!(l.contains(" left"), "{l}");
            (words[0].parse().unwrap(), words[2].parse().unwrap())
        })
        .collect()
}

#[test]
fn progress_in_a_log_is_a_line_per_tenth_that_counts_up_and_off_is_silent() {
    let lines = progress_lines("log");
    let tenths: Vec<usize> = (1..=10).map(|t| 2 * t).collect();
    assert_eq!(
        lines.iter().map(|l| l.0).collect::<Vec<_>>(),
        tenths,
        "{lines:?}"
    );
    assert!(lines.iter().all(|l| l.1 == 20));
    assert!(progress_lines("off").is_empty());
    // A bar is drawn only on a terminal: into a pipe it draws nothing.
    assert!(progress_lines("bar").is_empty());
}

#[test]
fn inputs_where_the_model_means_little_warn_on_stderr_and_in_run_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut args = vec![
        "simulate",
        "configs/baseline.toml",
        "--summary-only",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "operating.speed_rpm=150000",
        "--set",
        "geometry.helix_angle_deg=0.26",
    ];
    args.extend(QUICK);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", stderr(&r));
    let warnings: Vec<String> = stderr(&r)
        .lines()
        .filter_map(|l| l.strip_prefix("warning: configs/baseline.toml: "))
        .map(String::from)
        .collect();
    assert_eq!(warnings.len(), 2, "{}", stderr(&r));
    assert!(warnings[0].starts_with(
        "operating.speed_rpm: 150000 rpm moves the teeth along the line of action at"
    ));
    assert!(warnings[1].ends_with("did you give radians? 0.26 rad is 14.9 deg"));
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let keys: Vec<&str> = run["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["key"].as_str().unwrap())
        .collect();
    assert_eq!(keys, ["operating.speed_rpm", "geometry.helix_angle_deg"]);
    // The baseline itself warns of nothing.
    let base = dir.path().join("base");
    let mut args = vec![
        "simulate",
        "configs/baseline.toml",
        "--summary-only",
        "--out",
        base.to_str().unwrap(),
    ];
    args.extend(QUICK);
    let r = heligear(&args);
    assert!(!stderr(&r).contains("warning"), "{}", stderr(&r));
}

/// The short records of the header tests, with every table written.
const SHORT_FILES: [&str; 8] = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=8",
    "--set",
    "output.timeseries_mesh_periods=1",
    "--set",
    "output.spectrum_max_order=4",
];

/// Runs `config` with short records and `set` into a fresh folder of `tmp`.
fn short_run(tmp: &Path, config: &str, set: &str) -> PathBuf {
    let out = tmp.join("out");
    let mut args = vec![
        "sweep",
        config,
        "--out",
        out.to_str().unwrap(),
        "--set",
        set,
    ];
    args.extend(SHORT_FILES);
    let o = heligear(&args);
    assert!(o.status.success(), "{config}: {}", stderr(&o));
    out
}

#[test]
fn a_dimensionless_run_names_its_columns_without_units_and_has_its_one_channel() {
    // configs/sdof-backlash.toml: time in tau, displacements in b', the
    // torsional coordinate alone; its summary measures delta'' as it is.
    let tmp = tempfile::tempdir().unwrap();
    let out = short_run(
        tmp.path(),
        "configs/sdof-backlash.toml",
        "sweep.dimensionless.omega=[0.8, 1.2]",
    );
    let (header, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(
        header,
        [
            "case",
            "status",
            "branch",
            "dimensionless.omega",
            "delta_pp_rms",
            "delta_pp_peak",
            "delta_pp_mesh1",
            "delta_pp_mesh2",
            "delta_pp_mesh3",
            "separation_fraction",
            "backside_fraction",
            "kv_peak",
            "kv_rms",
            "dte_rms",
            "dte_pp",
            "dte_mesh1",
            "dte_mesh2",
            "dte_mesh3",
            "static_te"
        ]
    );
    let case = out.join("cases").join(&rows[0][0]);
    let (ts, _) = read_csv(&case.join("timeseries.csv"));
    assert_eq!(
        ts,
        [
            "tau",
            "delta_pp",
            "mesh_force",
            "contact_force",
            "delta",
            "delta_dynamic",
            "x",
            "dx_dtau"
        ]
    );
    let (sp, bins) = read_csv(&case.join("spectrum.csv"));
    assert_eq!(sp, ["frequency_ratio", "mesh_order", "delta_pp"]);
    let (pc, _) = read_csv(&case.join("poincare.csv"));
    assert_eq!(pc, ["mesh_period", "x", "dx_dtau"]);
    let (fs_header, _) = read_csv(&out.join("final_states.csv"));
    assert_eq!(fs_header, ["case", "x", "dx_dtau"]);
    // No transverse or axial channel, no SI unit in any name.
    for name in header.iter().chain(&ts).chain(&sp).chain(&pc) {
        assert!(
            !["pinion_", "gear_"].iter().any(|p| name.starts_with(p)),
            "{name}"
        );
        assert!(
            !["_g", "_s", "_m", "_n", "_hz", "_um", "_s2"]
                .iter()
                .any(|u| name.ends_with(u)),
            "{name}"
        );
    }
    // The spectrum's delta'' at mesh order 1 is the summary's delta_pp_mesh1
    // (not divided by g), and its frequency is omega times the mesh order.
    let omega: f64 = rows[0][3].parse().unwrap();
    let one = bins.iter().find(|b| b[1] == "1.0").unwrap();
    let summary_mesh1: f64 = rows[0][6].parse().unwrap();
    let spectrum_mesh1: f64 = one[2].parse().unwrap();
    assert!(
        (spectrum_mesh1 - summary_mesh1).abs() <= 1e-9 * summary_mesh1,
        "{spectrum_mesh1} against {summary_mesh1}"
    );
    let ratio: f64 = one[0].parse().unwrap();
    assert!((ratio - omega).abs() <= 1e-12, "{ratio} against {omega}");
}

#[test]
fn the_physical_forms_columns_are_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let out = short_run(
        tmp.path(),
        "configs/speed-sweep.toml",
        "sweep.operating.speed_rpm=[1500, 4000]",
    );
    let channels = ["pinion_y", "gear_y", "pinion_z", "gear_z", "torsional"];
    let mut summary = ["case", "status", "branch", "operating.speed_rpm"]
        .map(String::from)
        .to_vec();
    for c in channels {
        for m in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
            summary.push(format!("{c}_{m}_g"));
        }
    }
    summary.extend(["separation_fraction", "backside_fraction"].map(String::from));
    summary.extend(["kv_peak", "kv_rms", "kv_iso6336"].map(String::from));
    for m in ["rms", "pp", "mesh1", "mesh2", "mesh3"] {
        summary.push(format!("dte_{m}_um"));
    }
    summary.push("static_te_um".into());
    for c in &channels[..4] {
        for m in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
            summary.push(format!("{c}_bearing_{m}_n"));
        }
    }
    let (header, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(header, summary);
    let case = out.join("cases").join(&rows[0][0]);
    let (ts, _) = read_csv(&case.join("timeseries.csv"));
    assert_eq!(
        ts,
        [
            "time_s",
            "pinion_y_m_s2",
            "gear_y_m_s2",
            "pinion_z_m_s2",
            "gear_z_m_s2",
            "torsional_m_s2",
            "mesh_force_n",
            "contact_force_n",
            "mesh_deflection_m",
            "transmission_error_m",
            "pinion_angular_acceleration_rad_s2",
            "gear_angular_acceleration_rad_s2",
            "dynamic_transmission_error_um",
            "pinion_y_bearing_force_n",
            "gear_y_bearing_force_n",
            "pinion_z_bearing_force_n",
            "gear_z_bearing_force_n",
            "y_p_m",
            "y_g_m",
            "z_p_m",
            "z_g_m",
            "x_m",
            "y_p_m_s",
            "y_g_m_s",
            "z_p_m_s",
            "z_g_m_s",
            "x_m_s"
        ]
    );
    let (sp, _) = read_csv(&case.join("spectrum.csv"));
    assert_eq!(
        sp,
        [
            "frequency_hz",
            "mesh_order",
            "pinion_order",
            "gear_order",
            "pinion_y_g",
            "gear_y_g",
            "pinion_z_g",
            "gear_z_g",
            "torsional_g"
        ]
    );
    let state = [
        "y_p_m", "y_g_m", "z_p_m", "z_g_m", "x_m", "y_p_m_s", "y_g_m_s", "z_p_m_s", "z_g_m_s",
        "x_m_s",
    ];
    let (pc, _) = read_csv(&case.join("poincare.csv"));
    assert_eq!(pc[0], "mesh_period");
    assert_eq!(pc[1..], state);
    let (fs_header, _) = read_csv(&out.join("final_states.csv"));
    assert_eq!(fs_header[0], "case");
    assert_eq!(fs_header[1..], state);
}
