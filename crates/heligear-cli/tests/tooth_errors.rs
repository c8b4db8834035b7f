//! `configs/measured-pitch.toml` end to end: per-tooth pitch deviations from
//! CSV files beside the config, the hunting-tooth cycle in `params` and
//! `run.json`, the shaft-order columns of the summary against the bins of
//! `spectrum.csv`, and the marks of the spectra plot.
//!
//! The summary's shaft columns are computed on the summary path by folding
//! the record over one pinion and one gear revolution (no FFT); the
//! spectrum file comes from the FFT of the kept record. The two paths share
//! only the record, so their agreement checks both.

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

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

const CHANNELS: [&str; 5] = ["pinion_y", "gear_y", "pinion_z", "gear_z", "torsional"];

/// The eight shaft measures with their mesh orders for 25/40 teeth.
const SHAFT: [(&str, f64); 8] = [
    ("pinion1", 1.0 / 25.0),
    ("pinion2", 2.0 / 25.0),
    ("gear1", 1.0 / 40.0),
    ("gear2", 2.0 / 40.0),
    ("mesh1_minus_pinion1", 1.0 - 1.0 / 25.0),
    ("mesh1_plus_pinion1", 1.0 + 1.0 / 25.0),
    ("mesh1_minus_gear1", 1.0 - 1.0 / 40.0),
    ("mesh1_plus_gear1", 1.0 + 1.0 / 40.0),
];

#[test]
fn params_report_the_hunting_cycle_the_files_and_the_rounding() {
    let args = [
        "params",
        "configs/measured-pitch.toml",
        "--set",
        "solver.recorded_mesh_periods=150",
    ];
    let text = ok(&heligear(&args));
    assert!(text.contains("Per-tooth pitch deviations"), "{text}");
    assert!(
        text.contains("200 mesh periods (8 pinion, 5 gear revolutions)"),
        "{text}"
    );
    assert!(text.contains("measured-pitch-pinion.csv (25 rows, FNV-1a"));
    assert!(text.contains("measured-pitch-gear.csv (40 rows, FNV-1a"));
    // The gear's report values sum to -0.1 um and are closed.
    assert!(
        text.contains("summed to -0.1 um; their mean -0.0025 um was subtracted"),
        "{text}"
    );
    // 150 recorded periods are rounded up to one whole cycle.
    assert!(text.contains("record 150 -> 200 mesh periods"), "{text}");

    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v: serde_json::Value = serde_json::from_str(&ok(&heligear(&json_args))).unwrap();
    let t = &v["cases"][0]["tooth_errors"];
    let t = if t.is_null() { &v["tooth_errors"] } else { t };
    assert_eq!(t["cycle_mesh_periods"], 200, "{v:#}");
    assert_eq!(t["cycle_revolutions"], serde_json::json!([8, 5]));
    assert_eq!(t["tooth_pairs_per_stage"], 3);
    assert_eq!(t["pinion"]["teeth"], 25);
    assert_eq!(t["gear"]["teeth"], 40);
    // The deviation set's documented ranges (docs/model/10-tooth-errors.md).
    let near = |x: &serde_json::Value, want: f64| (x.as_f64().unwrap() - want).abs() < 0.05;
    assert!(near(&t["pinion"]["largest_single_um"], 5.8), "{t:#}");
    assert!(near(&t["pinion"]["cumulative_range_um"], 13.3), "{t:#}");
    assert!(near(&t["gear"]["largest_single_um"], 3.7), "{t:#}");
    assert!(near(&t["gear"]["cumulative_range_um"], 15.1), "{t:#}");
}

#[test]
fn shaft_columns_equal_the_spectrum_bins_and_the_plot_marks_them() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    // One cycle of transient and one recorded: shaft orders on exact bins.
    ok(&heligear(&[
        "sweep",
        "configs/measured-pitch.toml",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "solver.recorded_mesh_periods=200",
        "--set",
        "output.timeseries_mesh_periods=8",
    ]));
    let run: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(
        run["parameters"]["tooth_errors"]["cycle_mesh_periods"], 200,
        "run.json names the cycle"
    );
    assert!(run["parameters"]["provenance"]
        .to_string()
        .contains("measured-pitch-gear.csv (40 rows"));

    let (header, rows) = read_csv(&out.join("summary.csv"));
    assert_eq!(rows.len(), 1);
    let col = |name: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("{name} not in {header:?}"));
        rows[0][i].parse().unwrap()
    };
    let fraction = col("min_pair_contact_fraction");
    assert!(
        (0.0..=1.0).contains(&fraction),
        "min_pair_contact_fraction {fraction}"
    );

    let case = &rows[0][0];
    let (sh, sp) = read_csv(&out.join("cases").join(case).join("spectrum.csv"));
    assert_eq!(
        sh[..4],
        ["frequency_hz", "mesh_order", "pinion_order", "gear_order"]
    );
    // 20 mesh orders at 1/200 of an order, and the zero bin.
    assert_eq!(sp.len(), 20 * 200 + 1);
    let num = |r: &[String], name: &str| -> f64 {
        r[sh.iter().position(|h| h == name).unwrap()]
            .parse()
            .unwrap()
    };
    // Whole shaft orders are written as whole numbers.
    assert_eq!(sp[8][2], "1.0", "pinion order 1 at bin 8 of 200");
    assert_eq!(sp[5][3], "1.0", "gear order 1 at bin 5 of 200");
    let mut largest = 0.0f64;
    let mut worst = 0.0f64;
    for ch in CHANNELS {
        for (m, order) in SHAFT {
            let k = (order * 200.0).round() as usize;
            assert!((num(&sp[k], "mesh_order") - order).abs() < 1e-12);
            let fft = num(&sp[k], &format!("{ch}_g"));
            let fold = col(&format!("{ch}_{m}_g"));
            largest = largest.max(fft.abs());
            worst = worst.max((fft - fold).abs());
        }
    }
    // Both are the same DFT bin of the same record in double precision;
    // 1e-9 of the largest line allows for the different summation orders.
    assert!(largest > 0.0);
    assert!(
        worst <= 1e-9 * largest,
        "fold against FFT: {worst:e} of {largest:e}"
    );
    // The measured gear's lines stand out of the spectrum: the gear shaft
    // order (its cumulative range, 15.1 um, is the larger) above the
    // median of the torsional spectrum below mesh order 1.
    let mut low: Vec<f64> = sp[1..200].iter().map(|r| num(r, "torsional_g")).collect();
    low.sort_by(f64::total_cmp);
    assert!(col("torsional_gear1_g") > 10.0 * low[low.len() / 2]);

    // The spectra plot marks the shaft orders and sidebands inside its axis.
    ok(&heligear(&["plot", out.to_str().unwrap()]));
    let svg = fs::read_to_string(out.join("plots/spectra.svg")).unwrap();
    for label in [
        "f_p", "2f_p", "f_g", "2f_g", "f_m-f_p", "f_m+f_p", "f_m-f_g", "f_m+f_g",
    ] {
        assert!(
            svg.contains(&format!("class=\"heligear-mark\" data-label=\"{label}\"")),
            "{label} not marked"
        );
    }
}
