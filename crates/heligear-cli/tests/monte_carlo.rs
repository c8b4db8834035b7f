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

/// The baseline pair of `configs/monte-carlo.toml` with its own plan.
fn plan_config(dir: &Path, plan: &str) -> std::path::PathBuf {
    let text = fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/monte-carlo.toml"),
    )
    .unwrap();
    let base = &text[..text.find("[monte_carlo]").unwrap()];
    let path = dir.join("plan.toml");
    fs::write(&path, format!("{base}{plan}")).unwrap();
    path
}

fn table(path: &Path) -> Vec<Vec<String>> {
    fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

fn column(t: &[Vec<String>], name: &str) -> Vec<f64> {
    let j = t[0].iter().position(|c| c == name).unwrap();
    t[1..].iter().map(|r| r[j].parse().unwrap()).collect()
}

#[test]
fn a_metric_linear_in_its_input_has_the_closed_form_statistics() {
    // With constant mesh stiffness (no harmonics) and no separation the
    // pair is linear and time-invariant, forced by the pitch error alone:
    // the mesh-order-1 level is c * scale exactly. With the scale uniform
    // on [0, 2): P(level > 1.5 c) = P(scale > 1.5) = 0.25, the mean is c,
    // the quantiles are 2 p c, and the rank correlation is 1.
    let tmp = tempfile::tempdir().unwrap();
    let config = plan_config(
        tmp.path(),
        "[monte_carlo]\nsamples = 400\nseed = 5\n[monte_carlo.vary]\n\"pitch_error.scale\" = { distribution = \"uniform\", low = 0, high = 2 }\n",
    );
    let config = config.to_str().unwrap();
    let one = tmp.path().join("one");
    let mut args = vec![
        "sweep",
        config,
        "--summary-only",
        "--out",
        one.to_str().unwrap(),
    ];
    args.extend(QUICK);
    args.extend([
        "--set",
        "mesh.stiffness_harmonics=0",
        "--set",
        "monte_carlo.samples=1",
        "--set",
        "monte_carlo.vary.pitch_error.scale={ distribution = \"normal\", mean = 1, std = 0 }",
    ]);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let t = table(&one.join("summary.csv"));
    let c = column(&t, "torsional_mesh1_g")[0] / column(&t, "pitch_error.scale")[0];
    assert!(c > 0.1, "{c}");

    let limit = 1.5 * c;
    let out = tmp.path().join("mc");
    let set_limit = format!("monte_carlo.limits.torsional_mesh1_g={limit}");
    let mut args = vec![
        "sweep",
        config,
        "--summary-only",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(QUICK);
    args.extend(["--set", "mesh.stiffness_harmonics=0", "--set", &set_limit]);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("Monte Carlo: 400 of 400 samples finished"),
        "{stdout}"
    );
    assert!(stdout.contains("    P(torsional_mesh1_g > "), "{stdout}");

    // Every sample on the line, none separated.
    let t = table(&out.join("summary.csv"));
    let (s, y) = (
        column(&t, "pitch_error.scale"),
        column(&t, "torsional_mesh1_g"),
    );
    for (s, y) in s.iter().zip(&y) {
        assert!((y - c * s).abs() <= 1e-9 * c, "{y} vs {}", c * s);
    }
    assert!(column(&t, "separation_fraction").iter().all(|&f| f == 0.0));

    // Exceedance: the share above the limit is the share of scales above
    // 1.5, and the closed form 0.25 lies in Wilson's interval.
    let e = table(&out.join("exceedance.csv"));
    assert_eq!(
        e[0].join(","),
        "metric,limit,samples,exceeding,failed,probability,probability_low,probability_high"
    );
    assert_eq!(e[1][0], "torsional_mesh1_g");
    let above = s.iter().filter(|&&v| v > 1.5).count();
    assert_eq!(
        e[1][2..5],
        ["400".to_string(), above.to_string(), "0".to_string()]
    );
    let p: Vec<f64> = e[1][5..].iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(p[0], above as f64 / 400.0);
    assert!(p[1] < 0.25 && 0.25 < p[2], "{p:?}");

    // Statistics: the mean c (uniform on [0, 2)) inside its interval, the
    // standard deviation 2 c / sqrt(12) within 10 %, the median near c.
    let st = table(&out.join("statistics.csv"));
    let row = st.iter().find(|r| r[0] == "torsional_mesh1_g").unwrap();
    let get = |name: &str| -> f64 {
        let j = st[0].iter().position(|c| c == name).unwrap();
        row[j].parse().unwrap()
    };
    assert!(get("mean_low") < c && c < get("mean_high"), "{row:?}");
    assert!(
        (get("std") / (2.0 * c / 12f64.sqrt()) - 1.0).abs() < 0.1,
        "{row:?}"
    );
    assert!(get("p50_low") < c && c < get("p50_high"), "{row:?}");
    assert!(
        get("p95_low") < 1.9 * c && 1.9 * c < get("p95_high"),
        "{row:?}"
    );

    // Sensitivity: the level is monotonic in the scale.
    let sens = table(&out.join("sensitivity.csv"));
    let rho = sens
        .iter()
        .find(|r| r[0] == "pitch_error.scale" && r[1] == "torsional_mesh1_g")
        .unwrap();
    assert_eq!(rho[3], "1.0");
}

#[test]
fn random_gears_give_each_sample_its_own_pair_of_a_class() {
    let tmp = tempfile::tempdir().unwrap();
    let config = plan_config(
        tmp.path(),
        "[monte_carlo]\nsamples = 6\nseed = 9\nrandom_gears = { class = 6 }\n[monte_carlo.limits]\ntorsional_rms_g = 2.0\n",
    );
    let out = tmp.path().join("gears");
    let mut args = vec![
        "sweep",
        config.to_str().unwrap(),
        "--summary-only",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(QUICK);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let t = table(&out.join("summary.csv"));
    assert_eq!(t[0][2], "pitch_error.random.seed");
    let seeds: std::collections::BTreeSet<&str> = t[1..].iter().map(|r| r[2].as_str()).collect();
    assert_eq!(seeds.len(), 6);
    // Per-tooth deviations: the shaft orders are in the summary, and they
    // differ from gear pair to gear pair.
    let pinion1 = column(&t, "torsional_pinion1_g");
    assert!(pinion1.iter().all(|&v| v > 0.0));
    let distinct: std::collections::BTreeSet<u64> = pinion1.iter().map(|v| v.to_bits()).collect();
    assert_eq!(distinct.len(), 6);
    // A sample's gears are its own: the first three of a 3-sample study.
    let few = tmp.path().join("few");
    let mut args = vec![
        "sweep",
        config.to_str().unwrap(),
        "--summary-only",
        "--out",
        few.to_str().unwrap(),
        "--set",
        "monte_carlo.samples=3",
    ];
    args.extend(QUICK);
    assert!(heligear(&args).status.success());
    assert_eq!(table(&few.join("summary.csv"))[..4], t[..4]);
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["monte_carlo"]["random_gears"]["class"], 6);
    assert_eq!(run["monte_carlo"]["limits"][0][0], "torsional_rms_g");
}

#[test]
fn a_limit_must_name_a_summary_column() {
    let r = heligear(&[
        "params",
        "configs/monte-carlo.toml",
        "--set",
        "monte_carlo.limits.torsional_rms=3",
    ]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.starts_with("error: configs/monte-carlo.toml: monte_carlo.limits.torsional_rms: no summary column is named \"torsional_rms\"; the metrics are pinion_y_rms_g, "),
        "{err}"
    );
}

/// A panel of an SVG's manifest: its title, the (label, value) of each
/// series, and the label of each mark.
type Panel = (String, Vec<(String, String)>, Vec<String>);

/// The panels of an SVG's manifest.
fn manifest(path: &Path) -> Vec<Panel> {
    let text = fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("heligear-panel"))
        .map(|p| {
            let series = p
                .children()
                .filter(|n| n.attribute("class") == Some("heligear-series"))
                .map(|n| {
                    (
                        n.attribute("data-label").unwrap().to_string(),
                        n.attribute("data-value").unwrap_or("").to_string(),
                    )
                })
                .collect();
            let marks = p
                .children()
                .filter(|n| n.attribute("class") == Some("heligear-mark"))
                .map(|n| n.attribute("data-label").unwrap().to_string())
                .collect();
            (
                p.attribute("data-title").unwrap().to_string(),
                series,
                marks,
            )
        })
        .collect()
}

#[test]
fn plot_draws_histograms_with_their_marks_and_a_tornado_ranked_by_rho() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mc");
    let mut args = vec![
        "sweep",
        "configs/monte-carlo.toml",
        "--summary-only",
        "--out",
    ];
    let out = dir.to_str().unwrap().to_string();
    args.push(&out);
    args.extend(QUICK);
    args.extend([
        "--set",
        "monte_carlo.samples=60",
        "--set",
        "monte_carlo.limits.torsional_rms_g=1.8",
    ]);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let r = heligear(&["plot", &out]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));

    // Histograms: the metric with a limit first, then the other channels'
    // RMS; each panel a histogram of the 60 samples with mean and 95 %
    // quantile marked, and the limit on its metric.
    let h = manifest(&dir.join("plots/histograms.svg"));
    let titles: Vec<&str> = h.iter().map(|p| p.0.as_str()).collect();
    assert_eq!(
        titles,
        [
            "torsional_rms_g over 60 samples",
            "pinion_y_rms_g over 60 samples",
            "gear_y_rms_g over 60 samples",
            "pinion_z_rms_g over 60 samples",
            "gear_z_rms_g over 60 samples"
        ]
    );
    assert_eq!(h[0].2, ["mean", "95 %", "limit 1.8"]);
    assert_eq!(h[1].2, ["mean", "95 %"]);

    // Tornado: one bar per drawn input, strongest first, with the values of
    // sensitivity.csv.
    let t = manifest(&dir.join("plots/tornado.svg"));
    assert_eq!(t.len(), 1);
    let bars = &t[0].1;
    assert_eq!(bars.len(), 4);
    let rho: Vec<f64> = bars.iter().map(|b| b.1.parse().unwrap()).collect();
    assert!(rho.windows(2).all(|w| w[0].abs() >= w[1].abs()), "{rho:?}");
    let sens = table(&dir.join("sensitivity.csv"));
    for (label, value) in bars {
        let row = sens
            .iter()
            .find(|r| &r[0] == label && r[1] == "torsional_rms_g")
            .unwrap();
        assert_eq!(
            row[3].parse::<f64>().unwrap(),
            value.parse::<f64>().unwrap()
        );
    }
    // The torque, drawn uniformly over +-25 %, drives the level.
    assert_eq!(bars[0].0, "operating.pinion_torque_nm");
}

#[test]
fn report_on_a_monte_carlo_config_reports_the_tolerance_study() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("report");
    let out = dir.to_str().unwrap().to_string();
    let mut args = vec![
        "report",
        "configs/monte-carlo.toml",
        "--summary-only",
        "--out",
        &out,
    ];
    args.extend(QUICK);
    args.extend([
        "--set",
        "monte_carlo.samples=40",
        "--set",
        "monte_carlo.limits.torsional_rms_g=1.8",
    ]);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let md = fs::read_to_string(dir.join("report.md")).unwrap();
    for part in [
        "# heligear report: Monte Carlo tolerance study",
        "40 samples, seed 2026.",
        "| `mesh.backlash_um` | normal, mean 100, std 15, truncated to [60, 140] |",
        "40 of 40 samples finished; 0 failed",
        "| `torsional_rms_g` > 1.8 |",
        "### `torsional_rms_g`",
        "| 1 | `operating.pinion_torque_nm` |",
        "![The metrics over the samples](plots/histograms.svg)",
        "![Inputs ranked by their rank correlation](plots/tornado.svg)",
    ] {
        assert!(md.contains(part), "{part}\n{md}");
    }
    // report.json holds the numbers of the tables, exceedance.csv's among them.
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let e = &json["exceedances"][0];
    let row = &table(&dir.join("exceedance.csv"))[1];
    assert_eq!(e["metric"], "torsional_rms_g");
    assert_eq!(e["exceeding"].to_string(), row[3]);
    assert_eq!(
        e["probability"]["value"].as_f64().unwrap(),
        row[5].parse::<f64>().unwrap()
    );
    assert!(dir.join("plots/tornado.svg").is_file());
}

#[test]
fn params_of_a_monte_carlo_study_shows_its_nominal_pair() {
    // The base case is the config's own values, nothing drawn: the same
    // report as the config without [monte_carlo].
    let tmp = tempfile::tempdir().unwrap();
    let nominal = plan_config(tmp.path(), "");
    let a = heligear(&["params", "configs/monte-carlo.toml", "--json"]);
    let b = heligear(&["params", nominal.to_str().unwrap(), "--json"]);
    assert!(a.status.success() && b.status.success());
    let parse = |o: &Output| -> serde_json::Value {
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v.as_object_mut().unwrap().remove("config_source");
        v
    };
    assert_eq!(parse(&a), parse(&b));
    // Sample 0 draws its own backlash; the nominal one is 100 um (2 b_n).
    let half: f64 = parse(&a)["resolved"]["half_backlash"]
        .as_f64()
        .unwrap_or_else(|| panic!("{}", String::from_utf8_lossy(&a.stdout)));
    assert!((half - 50e-6).abs() < 1e-12, "{half}");
}

#[test]
fn simulate_runs_the_nominal_case_alone() {
    // `simulate` is one case, the config without its plans: a Monte Carlo
    // config's nominal values, nothing drawn.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("one");
    let mut args = vec![
        "simulate",
        "configs/monte-carlo.toml",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(QUICK);
    let r = heligear(&args);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let summary = fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 2, "{summary}");
    let cases: Vec<_> = fs::read_dir(out.join("cases")).unwrap().collect();
    assert_eq!(cases.len(), 1);
}
