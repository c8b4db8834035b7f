//! `heligear plot`: the Campbell diagram (of a config file or of a run
//! folder's config) and the waterfall of a pinion speed sweep.
//!
//! BINARY TESTS: every test runs the `heligear` binary. The natural
//! frequencies and the pinion's teeth are read independently from
//! `heligear params --json` (its `modes` and `resolved` blocks); the
//! figures are checked through the SVG manifest (series, crossing marks,
//! colour bar and cells), never through pixels. The sweeps are tiny: three
//! speeds, 20 transient and 16 recorded mesh periods.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SHORT: [&str; 4] = [
    "--set",
    "solver.transient_mesh_periods=20",
    "--set",
    "solver.recorded_mesh_periods=16",
];

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(name)
}

fn heligear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heligear"))
        .args(args)
        .output()
        .expect("running heligear")
}

fn ok(args: &[&str]) -> Output {
    let out = heligear(args);
    assert!(
        out.status.success(),
        "heligear {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Natural frequencies (Hz, lowest first), pinion teeth and base speed
/// (rpm) from `heligear params --json`.
fn params(cfg: &Path) -> (Vec<f64>, f64, f64) {
    let out = ok(&["params", "--json", cfg.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let modes = v["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    let zp = v["resolved"]["pinion"]["teeth"].as_f64().unwrap();
    let speed = v["resolved"]["pinion_speed_rpm"].as_f64().unwrap();
    (modes, zp, speed)
}

/// One element of the manifest: its attributes.
type Attrs = Vec<(String, String)>;

fn get<'a>(a: &'a Attrs, name: &str) -> &'a str {
    a.iter()
        .find(|(k, _)| k == name)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no attribute {name} in {a:?}"))
}

fn num(a: &Attrs, name: &str) -> f64 {
    get(a, name).parse().unwrap()
}

/// The manifest's panels: for each, its elements of each class.
fn manifest(path: &Path) -> Vec<Vec<(String, Attrs)>> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text).unwrap();
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("heligear-panel"))
        .map(|p| {
            p.children()
                .filter(|n| n.is_element())
                .map(|n| {
                    (
                        n.attribute("class").unwrap_or("").to_string(),
                        n.attributes()
                            .map(|a| (a.name().to_string(), a.value().to_string()))
                            .collect(),
                    )
                })
                .collect()
        })
        .collect()
}

fn of_class<'a>(panel: &'a [(String, Attrs)], class: &str) -> Vec<&'a Attrs> {
    panel
        .iter()
        .filter(|(c, _)| c == class)
        .map(|(_, a)| a)
        .collect()
}

/// The crossings `(mode, order, rpm)` inside `lo..=hi` of frequencies `f`
/// and `zp` teeth, orders 1 to 3.
fn expected_crossings(f: &[f64], zp: f64, lo: f64, hi: f64) -> Vec<(usize, u32, f64)> {
    let mut out = Vec::new();
    for (i, &f) in f.iter().enumerate() {
        for k in 1..=3u32 {
            let n = 60.0 * f / (k as f64 * zp);
            if f > 0.0 && n >= lo && n <= hi {
                out.push((i + 1, k, n));
            }
        }
    }
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs()
}

/// Checks the Campbell diagram and campbell.csv in `plots` against the
/// modes of `cfg` over `lo..=hi` rpm.
fn check_campbell(plots: &Path, cfg: &Path, lo: f64, hi: f64) {
    let (f, zp, _) = params(cfg);
    let panels = manifest(&plots.join("campbell.svg"));
    assert_eq!(panels.len(), 1);
    let p = &panels[0];
    let labels: Vec<&str> = of_class(p, "heligear-series")
        .iter()
        .map(|a| get(a, "data-label"))
        .collect();
    let modes: Vec<&&str> = labels.iter().filter(|l| l.starts_with("mode ")).collect();
    assert_eq!(modes.len(), f.len(), "one line per mode: {labels:?}");
    for (i, l) in modes.iter().enumerate() {
        assert!(l.starts_with(&format!("mode {}: ", i + 1)), "{l}");
    }
    for k in 1..=3 {
        assert_eq!(
            labels
                .iter()
                .filter(|l| l.starts_with(&format!("order {k}: ")))
                .count(),
            1,
            "order line {k}: {labels:?}"
        );
    }
    assert_eq!(labels.len(), f.len() + 3, "{labels:?}");

    let want = expected_crossings(&f, zp, lo, hi);
    let marks = of_class(p, "heligear-mark");
    assert_eq!(marks.len(), want.len(), "{marks:?}");
    for m in &marks {
        let (mode, order) = (num(m, "data-mode") as usize, num(m, "data-order"));
        let fn_ = f[mode - 1];
        let rpm = 60.0 * fn_ / (order * zp);
        assert!(close(num(m, "data-x"), rpm), "{m:?}: want {rpm} rpm");
        assert!(close(num(m, "data-y"), fn_), "{m:?}: want {fn_} Hz");
        assert!(
            want.iter()
                .any(|w| w.0 == mode && w.1 as f64 == order && close(w.2, rpm)),
            "{m:?}"
        );
    }

    let csv = fs::read_to_string(plots.join("campbell.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("mode,frequency_hz,order,speed_rpm"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), want.len());
    for (r, w) in rows.iter().zip(&want) {
        assert_eq!((r[0] as usize, r[2] as u32), (w.0, w.1));
        assert!(close(r[1], f[w.0 - 1]), "{r:?}");
        assert!(close(r[3], w.2), "{r:?}");
    }
}

#[test]
fn campbell_of_the_speed_sweep_config() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("speed-sweep.toml");
    let out = tmp.path().to_str().unwrap();
    ok(&["plot", cfg.to_str().unwrap(), "--out", out]);
    // The swept speeds: 1000 to 8000 rpm.
    check_campbell(&tmp.path().join("plots"), &cfg, 1000.0, 8000.0);
    assert!(!tmp.path().join("plots/waterfall.svg").exists());

    ok(&[
        "plot",
        cfg.to_str().unwrap(),
        "--out",
        out,
        "--max-rpm",
        "3000",
    ]);
    check_campbell(&tmp.path().join("plots"), &cfg, 1000.0, 3000.0);
}

#[test]
fn campbell_without_a_speed_sweep_spans_twice_the_base_speed() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("baseline-lumped.toml");
    let (_, _, speed) = params(&cfg);
    ok(&[
        "plot",
        cfg.to_str().unwrap(),
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    check_campbell(&tmp.path().join("plots"), &cfg, 0.0, 2.0 * speed);
}

#[test]
fn campbell_of_a_dimensionless_config_is_refused_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("sdof-backlash.toml");
    let out = heligear(&[
        "plot",
        cfg.to_str().unwrap(),
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("sdof-backlash.toml") && err.contains("[dimensionless]"),
        "{err}"
    );
    assert!(!tmp.path().join("plots").exists());
}

#[test]
fn bad_max_rpm_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("speed-sweep.toml");
    let out = heligear(&[
        "plot",
        cfg.to_str().unwrap(),
        "--out",
        tmp.path().to_str().unwrap(),
        "--max-rpm",
        "500",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--max-rpm 500"), "{err}");
}

fn sweep(cfg: &Path, dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "sweep",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(SHORT);
    args.extend(extra);
    ok(&args);
}

#[test]
fn waterfall_and_campbell_of_a_speed_sweep_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("speed-sweep.toml");
    for format in ["csv", "parquet"] {
        let dir = tmp.path().join(format);
        sweep(
            &cfg,
            &dir,
            &[
                "--set",
                "sweep.operating.speed_rpm=[1500, 3000, 4500]",
                "--format",
                format,
            ],
        );
        ok(&["plot", dir.to_str().unwrap()]);
        let plots = dir.join("plots");
        check_campbell(&plots, &cfg, 1500.0, 4500.0);

        // The lumped form: no ISO 6336-1 K_v.
        check_kv(&dir, &plots.join("kv.svg"), false);

        let panels = manifest(&plots.join("waterfall.svg"));
        assert_eq!(panels.len(), 1, "the torsional channel by default");
        let bar = of_class(&panels[0], "heligear-colorbar");
        assert_eq!(bar.len(), 1);
        assert_eq!(get(bar[0], "data-unit"), "dB re 1 g");
        let (lo, hi) = (num(bar[0], "data-min"), num(bar[0], "data-max"));
        assert!(lo < hi && hi - lo <= 80.0 + 1e-9, "{lo} {hi}");
        let cells = of_class(&panels[0], "heligear-cells");
        // Three speeds (the up branch), bins of 1/16 order from 1/16 to 6.
        assert_eq!(num(cells[0], "data-columns"), 3.0);
        assert_eq!(num(cells[0], "data-rows"), 96.0);
        assert_eq!(num(cells[0], "data-count"), 3.0 * 96.0);

        ok(&[
            "plot",
            dir.to_str().unwrap(),
            "--channel",
            "pinion_y,torsional",
            "--max-order",
            "3",
        ]);
        let panels = manifest(&plots.join("waterfall.svg"));
        assert_eq!(panels.len(), 2);
        for p in &panels {
            assert_eq!(of_class(p, "heligear-colorbar").len(), 1);
            assert_eq!(
                num(of_class(p, "heligear-cells")[0], "data-count"),
                3.0 * 48.0
            );
        }
    }
}

/// `kv.svg`: kv_peak and kv_rms of the summary at each of three speeds
/// (of the first branch), and with `iso` (a config with the geometric
/// form) the ISO 6336-1 K_v line beside them.
fn check_kv(dir: &Path, svg: &Path, iso: bool) {
    let panels = manifest(svg);
    assert_eq!(panels.len(), 1);
    let series = of_class(&panels[0], "heligear-series");
    let labels: Vec<&str> = series.iter().map(|s| get(s, "data-label")).collect();
    assert_eq!(labels.len(), 2 + usize::from(iso), "{labels:?}");
    assert!(labels[0].starts_with("kv_peak"), "{labels:?}");
    assert!(labels[1].starts_with("kv_rms"), "{labels:?}");
    if iso {
        assert!(labels[2].starts_with("kv_iso6336"), "{labels:?}");
    }
    for s in &series {
        assert_eq!(num(s, "data-points"), 3.0, "{s:?}");
    }
    // The summary's values are what is drawn: every kv_peak >= kv_rms >= 1
    // up to the rounding of a force that hardly varies, and ISO's K_v > 1.
    let text = fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let v = |n: &str| f[col(n)].parse::<f64>().unwrap();
        assert!(
            v("kv_peak") >= v("kv_rms") && v("kv_rms") >= 1.0 - 1e-9,
            "{line}"
        );
        if iso {
            assert!(v("kv_iso6336") > 1.0, "{line}");
        } else {
            assert_eq!(f[col("kv_iso6336")], "", "{line}");
        }
    }
}

#[test]
fn kv_against_speed_of_a_geometric_speed_sweep_has_the_iso_curve() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    sweep(
        &config("baseline.toml"),
        &dir,
        &[
            "--set",
            "sweep.operating.speed_rpm=[1500, 3000, 4500]",
            "--summary-only",
        ],
    );
    ok(&["plot", dir.to_str().unwrap()]);
    check_kv(&dir, &dir.join("plots/kv.svg"), true);
}

#[test]
fn a_folder_without_a_speed_sweep_has_no_waterfall() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config("baseline-lumped.toml");
    let dir = tmp.path().join("run");
    sweep(&cfg, &dir, &["--set", "sweep.pitch_error.scale=[0, 1]"]);
    let out = ok(&["plot", dir.to_str().unwrap()]);
    let listed = String::from_utf8_lossy(&out.stdout);
    assert!(!listed.contains("waterfall"), "{listed}");
    assert!(!dir.join("plots/waterfall.svg").exists());
    assert!(!dir.join("plots/kv.svg").exists());
    assert!(dir.join("plots/spectra.svg").exists());
    let (_, _, speed) = params(&cfg);
    check_campbell(&dir.join("plots"), &cfg, 0.0, 2.0 * speed);
}
