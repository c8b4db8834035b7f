//! `heligear plot DIR`: figures drawn from a run folder.
//!
//! BINARY TESTS: every test here runs the `heligear` binary's `plot`
//! subcommand (`heligear plot DIR [--format svg|png] [--column C]
//! [--parameter P] [--mesh-periods N] [--max-order X]`) on a run folder
//! written by hand in a temporary directory, so that the expected counts can
//! be worked out from the data below. The SVGs are parsed as XML and checked
//! through the manifest that `plot.rs` writes into every figure
//! (`<g class="heligear-panel">` holding `<g class="heligear-series"
//! data-label=".." data-points="N"/>`), plus the legend and axis text; no
//! pixels are compared. One test draws a folder that a dimensionless sweep
//! wrote, to check the words and the panels of that form.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Mesh frequency of the fake cases: the mesh period is 2.5 ms.
const MESH_HZ: f64 = 400.0;
/// Time steps per mesh period in the fake time series.
const STEPS: usize = 64;
/// Mesh periods in the fake time series and spectra (spectral resolution 1/8 order).
const PERIODS: usize = 8;
/// Highest mesh order written to the fake spectra.
const SPECTRUM_ORDERS: usize = 10;
/// Values of the swept `pitch_error.scale`; a sixth case fails.
const SCALES: [&str; 5] = ["0", "0.5", "1", "1.5", "2"];

const CHANNELS: [&str; 5] = ["pinion_y", "gear_y", "pinion_z", "gear_z", "torsional"];

#[derive(Default)]
struct Fake {
    /// Write `cases/*/poincare.csv`.
    poincare: bool,
    /// Continuation: a `branch` column, each scale once `up` and once `down`.
    branches: bool,
    /// Write no case folders (a `--summary-only` sweep).
    summary_only: bool,
    /// Every case failed: no metrics, no case folders.
    all_failed: bool,
}

fn metric_names() -> Vec<String> {
    let mut m = Vec::new();
    for c in CHANNELS {
        for k in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
            m.push(format!("{c}_{k}_g"));
        }
    }
    m.push("separation_fraction".into());
    m.push("backside_fraction".into());
    m.extend(["kv_peak", "kv_rms", "kv_iso6336"].map(String::from));
    for k in ["rms", "pp", "mesh1", "mesh2", "mesh3"] {
        m.push(format!("dte_{k}_um"));
    }
    m.push("static_te_um".into());
    for c in &CHANNELS[..4] {
        for k in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
            m.push(format!("{c}_bearing_{k}_n"));
        }
    }
    m
}

/// Writes a run folder; returns the case names with a folder.
fn write_run(dir: &Path, fake: &Fake) -> Vec<String> {
    let branches: &[&str] = if fake.branches {
        &["up", "down"]
    } else {
        &[""]
    };
    let mut header = String::from("case,status,");
    if fake.branches {
        header.push_str("branch,");
    }
    header.push_str("pitch_error.scale,");
    header.push_str(&metric_names().join(","));
    let mut summary = header + "\n";
    let mut cases_json = Vec::new();
    let mut with_folders = Vec::new();
    let mut index = 0;
    for branch in branches {
        let scales: Vec<&str> = if *branch == "down" {
            SCALES.iter().rev().copied().collect()
        } else {
            SCALES.to_vec()
        };
        for scale in scales {
            let name = format!("case-{index:03}");
            index += 1;
            let s: f64 = scale.parse().unwrap();
            let _ = write!(summary, "{name},");
            if fake.all_failed {
                summary.push_str("\"integration diverged at step 12, mesh period 0\",");
            } else {
                summary.push_str("ok,");
            }
            if fake.branches {
                let _ = write!(summary, "{branch},");
            }
            let _ = write!(summary, "{scale}");
            // Metric k is (scale + 0.1) * 10^(k/5 - 3) * (1 + k/100): the RMS
            // columns run from 1e-4 g to about 25 g, five decades, so their
            // figure must use a log axis.
            for (k, m) in metric_names().iter().enumerate() {
                if fake.all_failed {
                    summary.push(',');
                } else {
                    let v = (s + 0.1) * 10f64.powi(k as i32 / 5 - 3) * (1.0 + 0.01 * k as f64);
                    let v = if m.ends_with("_fraction") { 0.0 } else { v };
                    let _ = write!(summary, ",{v:e}");
                }
            }
            summary.push('\n');
            cases_json.push(serde_json::json!({
                "name": name,
                "values": [["pitch_error.scale", scale]],
                "step_note": "fixed"
            }));
            if !fake.all_failed && !fake.summary_only {
                write_case(dir, &name, s, fake.poincare, index - 1);
                with_folders.push(name);
            }
        }
    }
    if !fake.all_failed && !fake.branches {
        // A failed case, its message quoted because it has a comma.
        let _ = writeln!(
            summary,
            "case-{index:03},\"integration diverged: step 3, x = NaN\",3{}",
            ",".repeat(metric_names().len())
        );
        cases_json.push(serde_json::json!({"name": format!("case-{index:03}"), "values": [["pitch_error.scale", "3"]]}));
    }
    fs::create_dir_all(dir).unwrap();
    fs::write(dir.join("summary.csv"), summary).unwrap();
    let run = serde_json::json!({
        "heligear_version": "0.1.0",
        "sweep_paths": ["pitch_error.scale"],
        "cases": cases_json,
        "finished": true,
        "parameters": {"derived": {"mesh_frequency_hz": MESH_HZ, "mesh_period_s": 1.0 / MESH_HZ}},
    });
    fs::write(
        dir.join("run.json"),
        serde_json::to_string_pretty(&run).unwrap(),
    )
    .unwrap();
    with_folders
}

fn write_case(dir: &Path, name: &str, scale: f64, poincare: bool, index: usize) {
    let case = dir.join("cases").join(name);
    fs::create_dir_all(&case).unwrap();
    let dt = 1.0 / MESH_HZ / STEPS as f64;
    let mut ts = String::from("time_s,pinion_y_m_s2,gear_y_m_s2,pinion_z_m_s2,gear_z_m_s2,torsional_m_s2,mesh_force_n,mesh_deflection_m,transmission_error_m,pinion_angular_acceleration_rad_s2,gear_angular_acceleration_rad_s2\n");
    // Recorded from t = 0.1 s on, as after a transient.
    for i in 0..STEPS * PERIODS {
        let t = 0.1 + i as f64 * dt;
        let phase = 2.0 * std::f64::consts::PI * MESH_HZ * t;
        let _ = write!(ts, "{t:e}");
        for c in 0..5 {
            let _ = write!(ts, ",{:e}", (1.0 + scale) * (c + 1) as f64 * phase.sin());
        }
        let te = 1e-6 * (1.0 + scale) * phase.cos();
        let _ = writeln!(ts, ",5.5e3,7.7e-6,{te:e},1.0e2,-5.0e1");
    }
    fs::write(case.join("timeseries.csv"), ts).unwrap();
    let mut sp = String::from(
        "frequency_hz,mesh_order,pinion_y_g,gear_y_g,pinion_z_g,gear_z_g,torsional_g\n",
    );
    for k in 0..=SPECTRUM_ORDERS * PERIODS {
        let order = k as f64 / PERIODS as f64;
        let _ = write!(sp, "{:e},{order:e}", order * MESH_HZ);
        for c in 0..5 {
            let a = if k % PERIODS == 0 && k > 0 {
                (1.0 + scale) * (c + 1) as f64 / k as f64
            } else {
                1e-9
            };
            let _ = write!(sp, ",{a:e}");
        }
        sp.push('\n');
    }
    fs::write(case.join("spectrum.csv"), sp).unwrap();
    if poincare {
        // Case 0 is period 1 (one point), case 1 period 2 (two points), the
        // others are chaotic-looking (PERIODS distinct points each).
        let mut p = String::from(
            "mesh_period,y_p_m,y_g_m,z_p_m,z_g_m,x_m,y_p_m_s,y_g_m_s,z_p_m_s,z_g_m_s,x_m_s\n",
        );
        for n in 0..PERIODS {
            let x = match index {
                0 => 7e-6,
                1 => 7e-6 + 1e-6 * (n % 2) as f64,
                _ => 7e-6 + 1e-7 * n as f64 * (1.0 + 0.1 * index as f64),
            };
            let _ = writeln!(p, "{n},0,0,0,0,{x:e},0,0,0,0,{:e}", 1e-3 * n as f64);
        }
        fs::write(case.join("poincare.csv"), p).unwrap();
    }
}

fn heligear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heligear"))
        .args(args)
        .output()
        .expect("running heligear")
}

fn plot(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["plot", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    heligear(&args)
}

fn plot_ok(dir: &Path, extra: &[&str]) {
    let out = plot(dir, extra);
    assert!(
        out.status.success(),
        "heligear plot failed ({:?}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

fn plot_files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A parsed figure: per panel, its labels and (series label, points).
struct Svg {
    panels: Vec<Panel>,
    texts: Vec<String>,
}

struct Panel {
    x_label: String,
    y_label: String,
    log_y: bool,
    series: Vec<(String, usize)>,
}

fn read_svg(path: PathBuf) -> Svg {
    let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{}: not valid XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let panels = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("heligear-panel"))
        .map(|p| Panel {
            x_label: p.attribute("data-x-label").unwrap().to_string(),
            y_label: p.attribute("data-y-label").unwrap().to_string(),
            log_y: p.attribute("data-log-y") == Some("true"),
            series: p
                .children()
                .filter(|n| n.attribute("class") == Some("heligear-series"))
                .map(|s| {
                    (
                        s.attribute("data-label").unwrap().to_string(),
                        s.attribute("data-points").unwrap().parse().unwrap(),
                    )
                })
                .collect(),
        })
        .collect();
    let texts = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(|t| t.trim().to_string())
        .collect();
    Svg { panels, texts }
}

#[test]
fn default_plots_of_a_sweep_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    plot_ok(&dir, &[]);
    assert_eq!(
        plot_files(&dir),
        [
            "phase_portrait.svg",
            "spectra.svg",
            "summary_rms.svg",
            "summary_torsional_mesh1_g.svg",
            "time_histories.svg"
        ]
    );
    let plots = dir.join("plots");

    // Five cases have folders: the first and three spread over the rest
    // (indices 0, 1, 3, 4 of 5 by (k*(n-1) + 1)/3), four mesh periods of 64
    // steps each plus the window's first sample: 257 points.
    let want_labels = [
        "pitch_error.scale = 0",
        "pitch_error.scale = 0.5",
        "pitch_error.scale = 1.5",
        "pitch_error.scale = 2",
    ];
    let th = read_svg(plots.join("time_histories.svg"));
    assert_eq!(th.panels.len(), 5);
    for p in &th.panels {
        let labels: Vec<&str> = p.series.iter().map(|s| s.0.as_str()).collect();
        assert_eq!(labels, want_labels);
        assert!(
            p.series.iter().all(|s| s.1 == 4 * STEPS + 1),
            "{:?}",
            p.series
        );
        assert_eq!(p.x_label, "time in window, t − t₀ (ms)");
        assert_eq!(p.y_label, "acceleration (m/s²)");
    }
    for l in want_labels {
        // One shared legend for the five panels.
        assert_eq!(th.texts.iter().filter(|t| *t == l).count(), 1, "{l}");
    }

    // Spectra up to 6 mesh orders at 1/8-order resolution: 49 bins.
    let sp = read_svg(plots.join("spectra.svg"));
    assert_eq!(sp.panels.len(), 5);
    for p in &sp.panels {
        assert_eq!(p.series.len(), 4);
        assert!(p.series.iter().all(|s| s.1 == 6 * PERIODS + 1));
        assert_eq!(p.x_label, "frequency (mesh orders; order 1 = 400 Hz)");
        // Harmonics of order 1 g against a 1e-9 g floor: log axis.
        assert!(p.log_y);
    }

    // The five RMS columns against the scale; the failed row is left out.
    let rms = read_svg(plots.join("summary_rms.svg"));
    assert_eq!(rms.panels.len(), 1);
    let p = &rms.panels[0];
    let labels: Vec<&str> = p.series.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(
        labels,
        [
            "pinion_y_rms_g",
            "gear_y_rms_g",
            "pinion_z_rms_g",
            "gear_z_rms_g",
            "torsional_rms_g"
        ]
    );
    assert!(p.series.iter().all(|s| s.1 == SCALES.len()));
    assert_eq!(p.x_label, "pitch_error.scale");
    assert_eq!(p.y_label, "RMS acceleration (g)");
    assert!(p.log_y, "1e-4 g to 25 g spans five decades");

    let mesh1 = read_svg(plots.join("summary_torsional_mesh1_g.svg"));
    assert_eq!(mesh1.panels[0].series, [("torsional_mesh1_g".into(), 5)]);
    assert!(!mesh1.panels[0].log_y, "0.1 to 2.1 times one value: linear");

    // The phase portrait: the whole time series of each of the four cases.
    let ph = read_svg(plots.join("phase_portrait.svg"));
    assert_eq!(ph.panels[0].series.len(), 4);
    assert!(ph.panels[0].series.iter().all(|s| s.1 == STEPS * PERIODS));
    assert_eq!(ph.panels[0].x_label, "dynamic transmission error (µm)");
}

#[test]
fn poincare_files_add_a_bifurcation_diagram_and_a_section() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(
        &dir,
        &Fake {
            poincare: true,
            ..Fake::default()
        },
    );
    plot_ok(&dir, &[]);
    let files = plot_files(&dir);
    assert!(files.contains(&"bifurcation.svg".to_string()), "{files:?}");
    assert!(
        files.contains(&"poincare_section.svg".to_string()),
        "{files:?}"
    );
    // Distinct values once per mesh period: 1 (period 1) + 2 (period 2) + 8 * 3.
    let b = read_svg(dir.join("plots/bifurcation.svg"));
    assert_eq!(b.panels[0].series, [("x once per mesh period".into(), 27)]);
    assert_eq!(b.panels[0].y_label, "relative mesh displacement x (µm)");
    // The section shows every sample of the four overlaid cases.
    let s = read_svg(dir.join("plots/poincare_section.svg"));
    assert_eq!(s.panels[0].series.len(), 4);
    assert!(s.panels[0].series.iter().all(|s| s.1 == PERIODS));
}

#[test]
fn up_and_down_branches_are_separate_curves() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(
        &dir,
        &Fake {
            branches: true,
            poincare: true,
            ..Fake::default()
        },
    );
    plot_ok(&dir, &["--column", "torsional_rms_g"]);
    let files = plot_files(&dir);
    assert!(files.contains(&"summary_torsional_rms_g.svg".to_string()));
    assert!(!files.contains(&"summary_rms.svg".to_string()));
    let f = read_svg(dir.join("plots/summary_torsional_rms_g.svg"));
    assert_eq!(f.panels[0].series, [("up".into(), 5), ("down".into(), 5)]);
    let b = read_svg(dir.join("plots/bifurcation.svg"));
    let labels: Vec<&str> = b.panels[0].series.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(labels, ["up branch", "down branch"]);
}

#[test]
fn window_and_order_limits_follow_the_options() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    plot_ok(&dir, &["--mesh-periods", "2", "--max-order", "2"]);
    let th = read_svg(dir.join("plots/time_histories.svg"));
    assert!(th.panels[0].series.iter().all(|s| s.1 == 2 * STEPS + 1));
    let sp = read_svg(dir.join("plots/spectra.svg"));
    assert!(sp.panels[0].series.iter().all(|s| s.1 == 2 * PERIODS + 1));
    // More periods than recorded: the whole file.
    plot_ok(&dir, &["--mesh-periods", "100"]);
    let th = read_svg(dir.join("plots/time_histories.svg"));
    assert!(th.panels[0].series.iter().all(|s| s.1 == STEPS * PERIODS));
}

#[test]
fn png_output_is_png() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    plot_ok(&dir, &["--format", "png"]);
    let files = plot_files(&dir);
    assert_eq!(files.len(), 5, "{files:?}");
    for f in files {
        assert!(f.ends_with(".png"), "{f}");
        let bytes = fs::read(dir.join("plots").join(&f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
    }
}

#[test]
fn summary_only_folder_gets_summary_plots_only() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(
        &dir,
        &Fake {
            summary_only: true,
            ..Fake::default()
        },
    );
    plot_ok(&dir, &[]);
    assert_eq!(
        plot_files(&dir),
        ["summary_rms.svg", "summary_torsional_mesh1_g.svg"]
    );
}

#[test]
fn channel_option_keeps_the_named_panels_in_channel_order() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    plot_ok(&dir, &["--channel", "torsional,gear_y"]);
    for file in ["time_histories.svg", "spectra.svg"] {
        let svg = read_svg(dir.join("plots").join(file));
        assert_eq!(svg.panels.len(), 2, "{file}");
        let titles: Vec<&String> = svg
            .texts
            .iter()
            .filter(|t| *t == "gear transverse (y)" || *t == "torsional, along the line of action")
            .collect();
        assert_eq!(
            titles,
            ["gear transverse (y)", "torsional, along the line of action"],
            "{file}"
        );
        assert!(!svg.texts.iter().any(|t| t == "pinion transverse (y)"));
    }
    let out = plot(&dir, &["--channel", "torsional,pinion_x"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--channel pinion_x") && err.contains("gear_z"),
        "{err}"
    );
}

#[test]
fn unknown_column_or_parameter_is_bad_input_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    let out = plot(&dir, &["--column", "torsional_rms"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("torsional_rms") && err.contains("summary.csv"),
        "{err}"
    );
    let out = plot(&dir, &["--parameter", "operating.speed_rpm"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("operating.speed_rpm") && err.contains("pitch_error.scale"),
        "{err}"
    );
    let out = plot(&tmp.path().join("nowhere"), &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nowhere"));
}

#[test]
fn a_column_without_values_is_an_error_naming_file_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(
        &dir,
        &Fake {
            all_failed: true,
            ..Fake::default()
        },
    );
    let out = plot(&dir, &[]);
    // Bad input, not a failure of the machine.
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("summary.csv")
            && err.contains("pinion_y_rms_g")
            && err.contains("no finite values"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn garbled_files_of_a_folder_are_bad_input_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    fs::write(dir.join("run.json"), "{garbage").unwrap();
    let out = plot(&dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run.json: not valid JSON"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn a_summary_of_an_older_heligear_is_refused_naming_the_columns_it_lacks() {
    // A folder written before the dynamics columns: its summary ends in
    // backside_fraction.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    write_run(&dir, &Fake::default());
    let text = fs::read_to_string(dir.join("summary.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let cut = header.iter().position(|h| *h == "kv_peak").unwrap();
    let old: String = text
        .lines()
        .map(|l| {
            // The failed row's quoted message has a comma: cut by field count
            // from the end.
            let fields: Vec<&str> = l.split(',').collect();
            let keep = fields.len() - (header.len() - cut);
            fields[..keep].join(",") + "\n"
        })
        .collect();
    fs::write(dir.join("summary.csv"), old).unwrap();
    let out = plot(&dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    let lacks = header.len() - cut;
    assert!(
        err.contains(&format!(
            "summary.csv: written by an older heligear: it lacks {lacks} of this heligear's metric columns (kv_peak, kv_rms, kv_iso6336, dte_rms_um,"
        )),
        "{err}"
    );
    assert!(
        err.contains("gear_z_bearing_mesh3_n); run the sweep again"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
}

/// The words of a figure: its text elements and its panels' axis labels.
fn words(svg: &Svg) -> Vec<String> {
    let mut w = svg.texts.clone();
    for p in &svg.panels {
        w.push(p.x_label.clone());
        w.push(p.y_label.clone());
    }
    w
}

#[test]
fn a_dimensionless_run_is_drawn_in_tau_and_delta_with_its_one_channel() {
    // configs/sdof-backlash.toml has the torsional coordinate alone, time
    // in tau = omega_n t and displacements in b': one panel per figure of
    // the channels, no SI unit anywhere, no tick of rounding noise.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sdof");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/sdof-backlash.toml");
    let out = heligear(&[
        "sweep",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=8",
        "--set",
        "sweep.dimensionless.omega=[0.6, 0.8, 1.0, 1.2]",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    plot_ok(&dir, &[]);
    assert_eq!(
        plot_files(&dir),
        [
            "bifurcation.svg",
            "phase_portrait.svg",
            "poincare_section.svg",
            "spectra.svg",
            "summary_delta_pp_mesh1.svg",
            "summary_delta_pp_rms.svg",
            "time_histories.svg"
        ]
    );
    let plots = dir.join("plots");
    let th = read_svg(plots.join("time_histories.svg"));
    assert_eq!(th.panels.len(), 1, "the torsional channel alone");
    assert_eq!(th.panels[0].x_label, "time in window, τ − τ₀ (τ = ω_n t)");
    assert_eq!(th.panels[0].y_label, "δ″ = d²δ/dτ²");
    assert_eq!(th.panels[0].series.len(), 4);
    let sp = read_svg(plots.join("spectra.svg"));
    assert_eq!(sp.panels.len(), 1);
    assert_eq!(sp.panels[0].y_label, "amplitude of δ″");
    assert_eq!(sp.panels[0].x_label, "frequency (mesh orders)");
    let ph = read_svg(plots.join("phase_portrait.svg"));
    assert_eq!(ph.panels[0].x_label, "dynamic δ: δ less its mean");
    assert_eq!(ph.panels[0].y_label, "its rate dδ/dτ");
    let rms = read_svg(plots.join("summary_delta_pp_rms.svg"));
    let labels: Vec<&str> = rms.panels[0].series.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(labels, ["up", "down"]);
    assert_eq!(rms.panels[0].y_label, "RMS of δ″");
    let bif = read_svg(plots.join("bifurcation.svg"));
    assert_eq!(bif.panels[0].y_label, "relative displacement x/b′ = δ + ē");
    for file in plot_files(&dir) {
        let svg = read_svg(plots.join(&file));
        for w in words(&svg) {
            assert!(!w.contains("m/s"), "{file}: {w}");
            for unit in ["ms", "µm", "Hz", "g", "N"] {
                assert!(
                    !w.split(|c: char| !c.is_alphanumeric()).any(|t| t == unit),
                    "{file}: {w}"
                );
            }
            if let Ok(v) = w.parse::<f64>() {
                assert!(v == 0.0 || v.abs() >= 1e-12, "{file}: a tick of noise, {w}");
            }
        }
    }
    // A channel the form does not have is bad input.
    let out = plot(&dir, &["--channel", "pinion_y"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the dimensionless form has no such channel"),
        "{err}"
    );
}

/// A summary-only sweep of the baseline into `dir` over error scales 0, 1
/// and 3 and the pinion speeds `speeds` (rpm), short (20 + 16 mesh periods).
fn scale_and_speed_sweep(dir: &Path, speeds: &[String]) {
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baseline.toml");
    let out = heligear(&[
        "sweep",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--summary-only",
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=16",
        "--set",
        "sweep.pitch_error.scale=[0, 1, 3]",
        "--set",
        &format!("sweep.operating.speed_rpm=[{}]", speeds.join(", ")),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_two_parameter_sweep_is_a_family_of_curves_one_colour_each_named_in_the_legend() {
    // 3 error scales x 8 speeds: against the scale, one curve per speed
    // (8: more than the six a figure of several columns separates, within
    // the ten colours of a one-column figure).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let speeds: Vec<String> = (0..8).map(|k| (1000 + 200 * k).to_string()).collect();
    scale_and_speed_sweep(&dir, &speeds);
    plot_ok(&dir, &["--parameter", "pitch_error.scale"]);
    let mesh1 = read_svg(dir.join("plots/summary_torsional_mesh1_g.svg"));
    let series = &mesh1.panels[0].series;
    assert_eq!(series.len(), 8, "{series:?}");
    for (k, (label, points)) in series.iter().enumerate() {
        let rpm = 1000 + 200 * k;
        assert_eq!(label, &format!("operating.speed_rpm = {rpm}"));
        assert_eq!(*points, 3);
    }
    // Five RMS columns of eight curves each would be 40 legend entries:
    // a figure per column instead, each a family named in its legend.
    assert!(!dir.join("plots/summary_rms.svg").exists());
    for channel in CHANNELS {
        let rms = read_svg(dir.join(format!("plots/summary_{channel}_rms_g.svg")));
        assert_eq!(rms.panels[0].series.len(), 8, "{channel}");
        assert!(rms.texts.iter().any(|t| t == "operating.speed_rpm = 2400"));
    }
}

#[test]
fn a_family_of_more_curves_than_colours_is_coloured_by_the_second_parameter_with_a_colour_bar() {
    // 3 error scales x 12 speeds, against the scale: twelve curves, more
    // than the palette's ten.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let speeds: Vec<String> = (0..12).map(|k| (1000 + 200 * k).to_string()).collect();
    scale_and_speed_sweep(&dir, &speeds);
    plot_ok(&dir, &["--parameter", "pitch_error.scale"]);
    assert!(!dir.join("plots/summary_rms.svg").exists());
    for column in ["torsional_mesh1_g", "torsional_rms_g", "pinion_y_rms_g"] {
        let path = dir.join(format!("plots/summary_{column}.svg"));
        let svg = read_svg(path.clone());
        let series = &svg.panels[0].series;
        assert_eq!(series.len(), 12, "{column}: {series:?}");
        for (k, (label, points)) in series.iter().enumerate() {
            assert_eq!(label, &format!("operating.speed_rpm = {}", speeds[k]));
            assert_eq!(*points, 3);
        }
        // No legend: the colour bar names the second parameter and spans
        // its values.
        assert!(
            !svg.texts
                .iter()
                .any(|t| t.starts_with("operating.speed_rpm =")),
            "{column}: a legend"
        );
        assert!(svg.texts.iter().any(|t| t == "operating.speed (rpm)"));
        let text = fs::read_to_string(&path).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap();
        let bar = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("heligear-colorbar"))
            .unwrap_or_else(|| panic!("{column}: no colour bar"));
        assert_eq!(bar.attribute("data-min"), Some("1000"));
        assert_eq!(bar.attribute("data-max"), Some("3200"));
        assert_eq!(bar.attribute("data-unit"), Some("operating.speed (rpm)"));
        // Each curve a colour of its own, from the darkest end of the
        // scale (the lowest speed) to the lightest.
        let strokes: std::collections::BTreeSet<String> = doc
            .descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .filter_map(|n| n.attribute("stroke"))
            .map(|c| c.to_ascii_uppercase())
            .collect();
        for end in ["#440154", "#FDE725"] {
            assert!(strokes.contains(end), "{column}: no {end} in {strokes:?}");
        }
        assert!(strokes.len() >= 12, "{column}: {strokes:?}");
    }
    // Against the speed the family is three curves, named in the legend.
    plot_ok(&dir, &["--parameter", "operating.speed_rpm"]);
    let rms = read_svg(dir.join("plots/summary_rms.svg"));
    assert_eq!(rms.panels[0].series.len(), 15);
}

#[test]
fn a_value_near_the_largest_double_is_refused_not_looped_over() {
    // 1e308 and 1.7e308 once kept the axis's tick loop running for ever.
    for huge in ["1e308", "1.7e308"] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        write_run(
            &dir,
            &Fake {
                summary_only: true,
                ..Fake::default()
            },
        );
        let path = dir.join("summary.csv");
        let text = fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let header: Vec<&str> = lines[0].split(',').collect();
        let k = header.iter().position(|h| *h == "torsional_rms_g").unwrap();
        let mut row: Vec<String> = lines[3].split(',').map(String::from).collect();
        row[k] = huge.into();
        lines[3] = row.join(",");
        fs::write(&path, lines.join("\n") + "\n").unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_heligear"))
            .args(["plot", dir.to_str().unwrap()])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let start = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if start.elapsed() > std::time::Duration::from_secs(120) {
                child.kill().unwrap();
                panic!("heligear plot of a summary value of {huge} did not end");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        let mut err = String::new();
        std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
        assert_eq!(status.code(), Some(2), "{huge}: {err}");
        assert!(
            err.contains("beyond the 1e300 an axis can draw"),
            "{huge}: {err}"
        );
    }
}
