//! Nonlinear analysis, the report's computed verdicts and the inverse
//! estimate, end to end through the `heligear` binary.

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

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn verdicts(dir: &Path) -> serde_json::Map<String, serde_json::Value> {
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    v["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| (c["id"].as_str().unwrap().to_string(), c["verdict"].clone()))
        .collect()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn report_verdicts_are_computed_from_the_run() {
    // The same study twice: with the pitch error, and with a zero error at
    // every scale. The verdicts on the error's effect must change.
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let quick = [
        "--set",
        "solver.transient_mesh_periods=60",
        "--summary-only",
    ];
    let mut args = vec![
        "report",
        "configs/baseline-lumped.toml",
        "--out",
        a.to_str().unwrap(),
    ];
    args.extend(quick);
    ok(&heligear(&args));
    let mut args = vec![
        "report",
        "configs/baseline-lumped.toml",
        "--out",
        b.to_str().unwrap(),
        "--set",
        "pitch_error.amplitude_um=0",
    ];
    args.extend(quick);
    ok(&heligear(&args));
    let (va, vb) = (verdicts(&a), verdicts(&b));
    assert_eq!(va["monotonic_mesh1"], "holds");
    assert_eq!(
        vb["monotonic_mesh1"], "does_not_hold",
        "no error: the amplitude cannot rise with the scale"
    );
    assert_eq!(vb["error_raises_all"], "does_not_hold");
    assert_ne!(va["inverse_estimate"], vb["inverse_estimate"]);
    // The validation table is judged twice: the channel order and the levels.
    assert!(!va.contains_key("validation_hierarchy"));
    for id in ["validation_ranking", "validation_level"] {
        for v in [&va, &vb] {
            assert!(
                ["holds", "holds_with_condition", "does_not_hold"]
                    .contains(&v[id].as_str().unwrap_or("")),
                "{id}: {:?}",
                v.get(id)
            );
        }
    }
    let text = fs::read_to_string(a.join("report.md")).unwrap();
    for want in [
        "validation table",
        "0.0640",
        "`validation_ranking`",
        "`validation_level`",
        "not what an accelerometer on the housing reads",
        "dynamic bearing forces",
        // --summary-only: no time series, and the report says so.
        "This run kept no time series",
        "Where heligear disagrees",
        "hypotheses",
        "between successive error scales",
        "plots/rms_vs_scale.svg",
    ] {
        assert!(text.contains(want), "report.md lacks {want}");
    }
    // The disagreements section gives reasons, not the verdict table again.
    let section = &text[text.find("### Where heligear disagrees").unwrap()..];
    let section = &section[..section.find("\n## ").unwrap()];
    assert!(!section.contains("does not hold:"), "{section}");
    // The plots the report embeds exist and are SVG.
    let svg = fs::read_to_string(a.join("plots/rms_vs_scale.svg")).unwrap();
    assert!(svg.starts_with("<svg") || svg.contains("<svg"));
}

/// The claim `id` of a report folder's report.json.
fn claim(dir: &Path, id: &str) -> serde_json::Value {
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    v["claims"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
        .clone()
}

#[test]
fn baseline_report_judges_ranking_and_level_apart_and_draws_log_spectra() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("r");
    ok(&heligear(&[
        "report",
        "configs/baseline.toml",
        "--out",
        dir.to_str().unwrap(),
    ]));
    // Torsional first, the others in another order.
    let ranking = claim(&dir, "validation_ranking");
    assert_eq!(ranking["verdict"], "holds_with_condition", "{ranking}");
    // heligear's levels are 3.8 to 173 times the paper's: no match.
    let level = claim(&dir, "validation_level");
    assert_eq!(level["verdict"], "does_not_hold", "{level}");
    let evidence = level["evidence"].as_str().unwrap();
    for want in [
        "Ratios from 3.8 to 173",
        "RMS 11 to 173",
        "mesh-order-1 3.8 to 30",
        "torsional 27 / 30",
        "within a factor of 2",
    ] {
        assert!(evidence.contains(want), "{want}: {evidence}");
    }
    let text = fs::read_to_string(dir.join("report.md")).unwrap();
    for want in [
        "| `validation_ranking` | **holds with a condition** |",
        "| `validation_level` | **does not hold** |",
        "`cases/<case>/timeseries.csv`: columns `pinion_y_bearing_force_n`, `gear_y_bearing_force_n`, `pinion_z_bearing_force_n`, `gear_z_bearing_force_n`",
        "order 3 (1875 Hz)",
        "0.041 um",
    ] {
        assert!(text.contains(want), "report.md lacks {want}");
    }
    // The dynamic factor, DTE and bearing forces of every scale, in
    // report.md and report.json, are the summary's.
    for want in [
        "## Dynamic factor, transmission error and bearing forces",
        "| scale | K_v peak | K_v RMS | ISO 6336-1 K_v |",
        "Dynamic bearing forces of each support at scale 1:",
    ] {
        assert!(text.contains(want), "report.md lacks {want}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let points = json["points"].as_array().unwrap();
    let summary = fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(points.len(), rows.len());
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    // serde_json's default float parsing is not correctly rounded (it may
    // be one unit in the last place off): equal to 2 ulp.
    let same = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
    for p in points {
        let scale = p["scale"].as_f64().unwrap();
        let point = &p["dynamics"];
        let row = rows
            .iter()
            .find(|r| r[col("pitch_error.scale")].parse::<f64>().unwrap() == scale)
            .unwrap();
        let value = |name: &str| row[col(name)].parse::<f64>().unwrap();
        for key in [
            "kv_peak",
            "kv_rms",
            "kv_iso6336",
            "dte_rms_um",
            "dte_pp_um",
            "dte_mesh1_um",
            "static_te_um",
        ] {
            let v = point[key].as_f64().unwrap();
            assert!(
                same(v, value(key)),
                "{key} at {scale}: {v} vs {}",
                value(key)
            );
        }
        for (i, support) in ["pinion_y", "gear_y", "pinion_z", "gear_z"]
            .iter()
            .enumerate()
        {
            for (key, measure) in [
                ("bearing_rms_n", "rms"),
                ("bearing_peak_n", "peak"),
                ("bearing_mesh1_n", "mesh1"),
            ] {
                let v = point[key][i].as_f64().unwrap();
                let want = value(&format!("{support}_bearing_{measure}_n"));
                assert!(same(v, want), "{support} {key} at {scale}: {v} vs {want}");
            }
        }
        // The dynamic factor of a loaded pair is at least one, and the
        // static TE under load is the deflection alone (no 50 um of
        // backlash): tens of um for this pair.
        assert!(value("kv_peak") >= 1.0 && value("kv_peak") < 2.0);
        let te = value("static_te_um");
        assert!(te > 5.0 && te < 45.0, "static TE {te} um");
    }
    // The case files hold the bearing forces the report points to.
    let header = fs::read_to_string(dir.join("cases/case-001/timeseries.csv")).unwrap();
    assert!(header
        .lines()
        .next()
        .unwrap()
        .contains("pinion_y_bearing_force_n"));
    // The spectra with and without error on a log amplitude axis, as
    // `heligear plot` draws them: every panel, both cases.
    let svg = fs::read_to_string(dir.join("plots/spectra.svg")).unwrap();
    assert_eq!(svg.matches("class=\"heligear-panel\"").count(), 5);
    assert_eq!(svg.matches("data-log-y=\"true\"").count(), 5, "{svg:.2000}");
    assert_eq!(svg.matches("data-label=\"pitch-error scale 0\"").count(), 5);
    assert_eq!(svg.matches("data-label=\"pitch-error scale 1\"").count(), 5);
    // The time histories stay on linear axes (they change sign).
    let svg = fs::read_to_string(dir.join("plots/time_histories.svg")).unwrap();
    assert!(!svg.contains("data-log-y=\"true\""));
}

#[test]
fn softening_backlash_resonance_shows_hysteresis_and_a_linear_case_none() {
    // The single-degree-of-freedom backlash oscillator of configs/sdof-backlash.toml:
    // f_n = 0.1 against a forcing omega^2 * 0.1 loses contact near resonance,
    // and the up and down branches differ (both jump, at different omega).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("h");
    ok(&heligear(&[
        "sweep",
        "configs/sdof-backlash.toml",
        "--summary-only",
        "--out",
        out.to_str().unwrap(),
    ]));
    let bands = csv(&out.join("hysteresis.csv"));
    assert!(!bands.is_empty(), "expected hysteresis bands");
    // The main band lies on the softened (left) side of omega = 1.
    let lo: f64 = bands[0][3].parse().unwrap();
    assert!(lo < 1.0, "{bands:?}");
    let jumps = csv(&out.join("jumps.csv"));
    assert!(
        jumps.iter().any(|j| j[1] == "up") && jumps.iter().any(|j| j[1] == "down"),
        "{jumps:?}"
    );
    // A heavy mean load keeps the teeth in contact: linear, one branch.
    let lin = tmp.path().join("l");
    ok(&heligear(&[
        "sweep",
        "configs/sdof-backlash.toml",
        "--summary-only",
        "--out",
        lin.to_str().unwrap(),
        "--set",
        "dimensionless.f_n=2.0",
    ]));
    assert!(csv(&lin.join("hysteresis.csv")).is_empty());
    assert!(csv(&lin.join("analysis.csv"))
        .iter()
        .all(|r| r[2] == "no impact"));
}

#[test]
fn periodicity_is_classified_from_the_poincare_section() {
    // Linear forced response: period-1. Parametric resonance (mesh frequency
    // twice the natural frequency, 50 % stiffness modulation, 4 % damping):
    // the response repeats every two mesh periods.
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, sets: &[&str]| {
        let out = tmp.path().join(name);
        let mut args = vec![
            "simulate",
            "configs/sdof-backlash.toml",
            "--summary-only",
            "--out",
            out.to_str().unwrap(),
        ];
        for s in sets {
            args.push("--set");
            args.push(s);
        }
        ok(&heligear(&args));
        csv(&out.join("analysis.csv")).remove(0)
    };
    let one = run("p1", &["dimensionless.f_n=2.0", "dimensionless.omega=0.8"]);
    assert_eq!(one[1], "period-1");
    assert_eq!(one[2], "no impact");
    let two = run(
        "p2",
        &[
            "dimensionless.omega=2.0",
            "dimensionless.stiffness_cos_relative=[0.5]",
            "dimensionless.damping_ratio=0.04",
            "dimensionless.error_amplitudes=[0.0]",
            "solver.transient_mesh_periods=2000",
        ],
    );
    assert_eq!(two[1], "period-2");
    assert_eq!(two[2], "single-sided impact");
}

#[test]
fn estimate_recovers_a_known_pitch_error_from_a_simulated_measurement() {
    // "Measure" the baseline at 4 x e_r = 26 um (a scale not in the sweep),
    // then invert the sweep's relation from the measured time series.
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m");
    ok(&heligear(&[
        "simulate",
        "configs/baseline.toml",
        "--out",
        m.to_str().unwrap(),
        "--set",
        "pitch_error.scale=4",
    ]));
    let ts = m.join("cases/case-000/timeseries.csv");
    let o = heligear(&[
        "estimate",
        "configs/baseline.toml",
        "--measured-csv",
        ts.to_str().unwrap(),
        "--out",
        tmp.path().join("e").to_str().unwrap(),
    ]);
    ok(&o);
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(tmp.path().join("e/estimate.json")).unwrap())
            .unwrap();
    let est = v["estimate"]["amplitude_um"].as_f64().unwrap();
    // The baseline's mesh frequency: 25 pinion teeth at 1500 rpm, 625 Hz,
    // found in 16 mesh periods (a resolution of 39 Hz) within 0.01 Hz.
    assert_mesh_tone_near_625(&text(&o.stdout));
    // The same record with its time axis stretched by 2 (time in other
    // units) is refused, not inverted to a wrong error.
    let csv = fs::read_to_string(&ts).unwrap();
    let mut lines = csv.lines();
    let mut stretched = format!("{}\n", lines.next().unwrap());
    for l in lines {
        let (t, rest) = l.split_once(',').unwrap();
        stretched.push_str(&format!("{:?},{rest}\n", 2.0 * t.parse::<f64>().unwrap()));
    }
    let bad = tmp.path().join("stretched.csv");
    fs::write(&bad, stretched).unwrap();
    let r = heligear(&[
        "estimate",
        "configs/baseline.toml",
        "--measured-csv",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr).contains("stretched by 2"),
        "{}",
        text(&r.stderr)
    );
    // A record taken at 1650 rpm against the config's 1500: refused with
    // the speed the record says.
    let m2 = tmp.path().join("m2");
    ok(&heligear(&[
        "simulate",
        "configs/baseline.toml",
        "--out",
        m2.to_str().unwrap(),
        "--set",
        "pitch_error.scale=4",
        "--set",
        "operating.speed_rpm=1650",
        "--set",
        "output.timeseries_mesh_periods=128",
    ]));
    let ts2 = m2.join("cases/case-000/timeseries.csv");
    let r = heligear(&[
        "estimate",
        "configs/baseline.toml",
        "--measured-csv",
        ts2.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2), "{}", text(&r.stderr));
    let err = text(&r.stderr);
    assert!(
        err.contains("taken near 1649.") || err.contains("taken near 1650."),
        "{err}"
    );
    // The torsional mesh-order-1 amplitude is linear in the error to 1 %
    // between scales 3 and 5 (increments 1.079 and 1.086 g per 2 x e_r):
    // interpolation recovers 26 um to better than 1 %.
    assert!((est - 26.0).abs() < 0.26, "estimated {est} um");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("ISO 1328-1:2013") && text.contains("class"),
        "{text}"
    );
    // Outside the swept range (0.29 to 5.6 g): refused with the advice
    // that can help, the numbers with their unit and six digits.
    let o = heligear(&["estimate", "configs/baseline.toml", "--measured-g", "40"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        err.contains("is above the swept range 0.293298 to 5.61752 g")
            && err.contains("larger scales"),
        "{err}"
    );
    // Below the response with no error, no sweep can help; and a huge
    // level prints in exponent form, not as 309 digits.
    let o = heligear(&["estimate", "configs/baseline.toml", "--measured-g", "0.01"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        err.contains("even with no pitch error") && !err.contains("extend the sweep"),
        "{err}"
    );
    let o = heligear(&["estimate", "configs/baseline.toml", "--measured-g", "1e308"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(err.contains("= 1.00000e308 g") && err.len() < 400, "{err}");
    // Across scales 0 and 1 the relation falls: a level there is refused as not monotonic.
    let o = heligear(&["estimate", "configs/baseline.toml", "--measured-g", "0.35"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not monotonic"));
}

#[test]
fn estimate_reads_a_long_finely_sampled_record() {
    // 30 s at 10 kHz, 300,000 rows, with the baseline's mesh tone (625 Hz)
    // and its second order: the tone is found (one FFT). The grid of a
    // direct DFT had 384,000 frequencies in the band and refused such a
    // record as "too short".
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("long.csv");
    let mut csv = String::from("time_s,a_g\n");
    for k in 0..300_000 {
        let t = k as f64 * 1e-4;
        let w = std::f64::consts::TAU * 625.0 * t;
        csv.push_str(&format!(
            "{t:?},{:?}\n",
            0.02 * w.sin() + 0.005 * (2.0 * w).cos()
        ));
    }
    fs::write(&path, csv).unwrap();
    let o = heligear(&[
        "estimate",
        "configs/baseline.toml",
        "--measured-csv",
        path.to_str().unwrap(),
        "--column",
        "a_g",
    ]);
    assert_mesh_tone_near_625(&format!("{}\n{}", text(&o.stdout), text(&o.stderr)));
    assert!(
        !text(&o.stderr).contains("too short"),
        "{}",
        text(&o.stderr)
    );
}

/// `out` says "record: mesh tone at F Hz" with F within 0.01 Hz of 625.
fn assert_mesh_tone_near_625(out: &str) {
    let f: f64 = out
        .split("record: mesh tone at ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no mesh tone in:\n{out}"));
    assert!((f - 625.0).abs() < 0.01, "{f} Hz\n{out}");
}
