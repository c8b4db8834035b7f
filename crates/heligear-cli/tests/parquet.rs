//! `--format parquet` (or `output.format = "parquet"`): `summary.parquet`
//! and one dataset per per-run table, read back with the parquet crate and
//! compared value for value, bit for bit, with the CSV run of the same
//! sweep; a killed Parquet sweep resumed to the uninterrupted folder: the
//! same tables byte for byte, the same datasets value for value and row
//! group for row group.
#![cfg(unix)]

mod support;

use arrow_array::types::Int32Type;
use arrow_array::{Array, DictionaryArray, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::file::reader::{FileReader, SerializedFileReader};
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::path::Path;
use support::*;

/// A Parquet file: its batches concatenated by column name, its row groups
/// and key-value metadata, and each column's unit.
#[derive(Debug, PartialEq)]
struct Read {
    columns: BTreeMap<String, Column>,
    order: Vec<String>,
    rows: usize,
    row_groups: usize,
    metadata: BTreeMap<String, String>,
    units: BTreeMap<String, String>,
}

#[derive(Debug, Clone, PartialEq)]
enum Column {
    Real(Vec<Option<f64>>),
    Int(Vec<i64>),
    Text(Vec<Option<String>>),
}

fn read(path: &Path) -> Read {
    let file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let schema = builder.schema().clone();
    let batches: Vec<RecordBatch> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let meta = SerializedFileReader::new(File::open(path).unwrap()).unwrap();
    let md = meta.metadata();
    let metadata = md
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default();
    let mut columns = BTreeMap::new();
    let mut units = BTreeMap::new();
    let mut order = Vec::new();
    for (i, f) in schema.fields().iter().enumerate() {
        order.push(f.name().clone());
        if let Some(u) = f.metadata().get("unit") {
            units.insert(f.name().clone(), u.clone());
        }
        let mut col: Option<Column> = None;
        for b in &batches {
            let a = b.column(i);
            let part = if let Some(a) = a.as_any().downcast_ref::<Float64Array>() {
                Column::Real(
                    (0..a.len())
                        .map(|k| a.is_valid(k).then(|| a.value(k)))
                        .collect(),
                )
            } else if let Some(a) = a.as_any().downcast_ref::<Int64Array>() {
                Column::Int(a.values().to_vec())
            } else if let Some(a) = a.as_any().downcast_ref::<StringArray>() {
                Column::Text(
                    (0..a.len())
                        .map(|k| a.is_valid(k).then(|| a.value(k).to_string()))
                        .collect(),
                )
            } else if let Some(d) = a.as_any().downcast_ref::<DictionaryArray<Int32Type>>() {
                let values = d.values().as_any().downcast_ref::<StringArray>().unwrap();
                Column::Text(
                    d.keys()
                        .iter()
                        .map(|k| k.map(|k| values.value(k as usize).to_string()))
                        .collect(),
                )
            } else {
                panic!(
                    "{}: column {} of type {}",
                    path.display(),
                    f.name(),
                    f.data_type()
                );
            };
            col = Some(match (col, part) {
                (None, p) => p,
                (Some(Column::Real(mut x)), Column::Real(y)) => {
                    x.extend(y);
                    Column::Real(x)
                }
                (Some(Column::Int(mut x)), Column::Int(y)) => {
                    x.extend(y);
                    Column::Int(x)
                }
                (Some(Column::Text(mut x)), Column::Text(y)) => {
                    x.extend(y);
                    Column::Text(x)
                }
                _ => unreachable!(),
            });
        }
        columns.insert(f.name().clone(), col.unwrap_or(Column::Real(Vec::new())));
    }
    Read {
        columns,
        order,
        rows: batches.iter().map(RecordBatch::num_rows).sum(),
        row_groups: md.num_row_groups(),
        metadata,
        units,
    }
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    (
        header,
        lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect(),
    )
}

/// The cell of column `c` at row `r` equals the CSV text `t`: numbers to
/// the bit (the CSV holds shortest round-trip digits), empty for null.
fn same(c: &Column, r: usize, t: &str) -> bool {
    match c {
        Column::Real(v) => match v[r] {
            Some(x) => t
                .parse::<f64>()
                .map(|y| y.to_bits() == x.to_bits())
                .unwrap_or(false),
            None => t.is_empty(),
        },
        Column::Int(v) => t.parse::<i64>() == Ok(v[r]),
        Column::Text(v) => v[r].as_deref().unwrap_or("") == t,
    }
}

fn sweep(extra: &[&str]) -> Vec<String> {
    quick(
        &with(
            strings(&[
                "--set",
                "sweep.pitch_error.scale=[0, 1.5, 3]",
                "--set",
                "output.timeseries_mesh_periods=4",
            ]),
            extra,
        )
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>(),
    )
}

#[test]
fn parquet_datasets_hold_the_csv_runs_values_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let (csv, pq) = (tmp.path().join("csv"), tmp.path().join("pq"));
    let o = run(&with(sweep(&[]), &["--out", &path_str(&csv)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // The config key, as the option would.
    let o = run(&with(
        sweep(&["--set", "output.format=\"parquet\""]),
        &["--out", &path_str(&pq)],
    ));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(run_json(&pq)["format"], "parquet");
    assert!(!pq.join("cases").exists());
    for t in ["timeseries", "spectrum", "poincare"] {
        assert!(!pq.join(format!("{t}.parquet.partial")).exists());
    }
    // The tables are the CSV run's.
    for f in ["summary.csv", "analysis.csv", "jumps.csv"] {
        assert_eq!(
            fs::read(csv.join(f)).unwrap(),
            fs::read(pq.join(f)).unwrap(),
            "{f}"
        );
    }
    let hash = run_json(&pq)["config_hash"].as_str().unwrap().to_string();

    // summary.parquet: the summary's columns, the swept scale as a number.
    let s = read(&pq.join("summary.parquet"));
    let (header, rows) = csv_rows(&csv.join("summary.csv"));
    assert_eq!(s.order, header);
    assert_eq!(s.rows, rows.len());
    assert!(matches!(s.columns["pitch_error.scale"], Column::Real(_)));
    assert!(matches!(s.columns["status"], Column::Text(_)));
    for (r, row) in rows.iter().enumerate() {
        for (h, t) in header.iter().zip(row) {
            assert!(same(&s.columns[h], r, t), "summary {h} row {r}: {t}");
        }
    }
    assert_eq!(s.units["torsional_rms_g"], "g");
    assert_eq!(s.units["separation_fraction"], "1");
    assert_eq!(s.metadata["config_hash"], hash);
    assert_eq!(s.metadata["table"], "summary");

    // Each dataset: the case files of every run in run order, one row
    // group per run, bit for bit.
    let cases: Vec<String> = rows.iter().map(|r| r[0].clone()).collect();
    for (table, unit_of) in [
        ("timeseries", [("time_s", "s"), ("torsional_m_s2", "m/s^2")]),
        ("spectrum", [("frequency_hz", "Hz"), ("torsional_g", "g")]),
        ("poincare", [("x_m", "m"), ("x_m_s", "m/s")]),
    ] {
        let d = read(&pq.join(format!("{table}.parquet")));
        assert_eq!(d.row_groups, cases.len(), "{table}");
        assert_eq!(d.metadata["config_hash"], hash);
        assert_eq!(d.metadata["table"], table);
        for (c, u) in unit_of {
            assert_eq!(d.units[c], u, "{table} {c}");
        }
        let Column::Text(case_col) = &d.columns["case"] else {
            panic!("case column");
        };
        let mut at = 0;
        for case in &cases {
            let (h, rows) = csv_rows(&csv.join("cases").join(case).join(format!("{table}.csv")));
            assert_eq!(d.order[1..], h[..], "{table}");
            for row in &rows {
                assert_eq!(case_col[at].as_deref(), Some(case.as_str()));
                for (name, t) in h.iter().zip(row) {
                    assert!(same(&d.columns[name], at, t), "{table} {case} {name}: {t}");
                }
                at += 1;
            }
        }
        assert_eq!(at, d.rows, "{table}: rows beyond the CSV files'");
    }
    // Half the size of the CSV case files, or less (3.3 times less on the
    // full baseline study; these short records compress less).
    fn size(p: &Path) -> u64 {
        fs::read_dir(p)
            .unwrap()
            .flatten()
            .map(|e| {
                if e.path().is_dir() {
                    size(&e.path())
                } else {
                    e.metadata().unwrap().len()
                }
            })
            .sum()
    }
    // `heligear plot` draws the same figures from either folder.
    for dir in [&csv, &pq] {
        let o = run(&strings(&["plot", &path_str(dir)]));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    }
    let (a, b) = (tree(&csv.join("plots")), tree(&pq.join("plots")));
    assert!(a.len() >= 5, "{:?}", a.keys());
    assert_eq!(
        a, b,
        "the plots of the Parquet folder differ from the CSV folder's"
    );
    let datasets: u64 = ["timeseries", "spectrum", "poincare"]
        .iter()
        .map(|t| fs::metadata(pq.join(format!("{t}.parquet"))).unwrap().len())
        .sum();
    let csv_files = size(&csv.join("cases"));
    assert!(
        2 * datasets <= csv_files,
        "{datasets} bytes against {csv_files}"
    );
}

#[test]
fn a_bad_format_is_refused_under_its_key() {
    let o = run(&sweep(&["--set", "output.format=\"xlsx\""]));
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("output.format") && err.contains("xlsx"),
        "{err}"
    );
}

#[test]
fn a_killed_parquet_sweep_resumes_to_the_uninterrupted_run() {
    let args = with(long_sweep(), &["--format", "parquet"]);
    let reference = reference_run("parquet", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("killed");
    let rows = kill_at(&with(args.clone(), &["--out", &path_str(&dir)]), &dir, 3);
    assert!(rows < LONG_CASES);
    // The datasets grow while the run goes on; none is final yet.
    for t in ["timeseries", "spectrum", "poincare"] {
        let partial = dir.join(format!("{t}.parquet.partial"));
        assert!(
            fs::metadata(&partial).unwrap().len() > 4,
            "{}",
            partial.display()
        );
    }
    // A record torn by the kill (here: made so) is cut off, and its run
    // redone if its row said it was finished.
    let partial = dir.join("spectrum.parquet.partial");
    let len = fs::metadata(&partial).unwrap().len();
    let f = fs::OpenOptions::new().write(true).open(&partial).unwrap();
    f.set_len(len - 100).unwrap();
    drop(f);
    // Issue 32 D14: 8 bytes of 0xff in the middle of the first run's part
    // of the time series (the part stays a readable Parquet file with one
    // value wrong): its checksum no longer holds, and the run is redone.
    let partial = dir.join("timeseries.parquet.partial");
    let bytes = fs::read(&partial).unwrap();
    let name_len = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
    let at = 8 + name_len;
    let part_len = u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let middle = at + 8 + part_len / 2;
    {
        use std::io::{Seek, SeekFrom, Write};
        let mut f = fs::OpenOptions::new().write(true).open(&partial).unwrap();
        f.seek(SeekFrom::Start(middle as u64)).unwrap();
        f.write_all(&[0xff; 8]).unwrap();
    }
    assert!(!dir.join("timeseries.parquet").exists());
    // Resuming as CSV is refused and changes nothing.
    let before = tree(&dir);
    let o = run(&with(long_sweep(), &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("--format parquet"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(tree(&dir), before);
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    // The damaged run, and the torn one if its row was written, are redone.
    let kept = err
        .lines()
        .find_map(|l| l.split_once(&format!(" of {LONG_CASES} cases already finished")))
        .and_then(|(before, _)| before.split_whitespace().last()?.parse::<usize>().ok())
        .unwrap_or_else(|| panic!("no count of kept cases in: {err}"));
    assert!(
        kept + 1 == rows || kept + 2 == rows,
        "{rows} rows, {kept} kept: {err}"
    );
    assert!(err.contains("could not be kept"), "{err}");
    assert_same_run(&dir, &reference);
}

/// `dir` holds what the uninterrupted run `reference` holds: every file
/// but run.json and the datasets byte for byte, each dataset value for
/// value with the same row groups, schema and metadata (a dataset's bytes
/// lie where its runs were written, which an interruption changes).
fn assert_same_run(dir: &Path, reference: &Path) {
    let datasets =
        ["summary", "timeseries", "spectrum", "poincare"].map(|t| format!("{t}.parquet"));
    let (ours, theirs) = (tree(dir), tree(reference));
    let names = |t: &BTreeMap<String, Vec<u8>>| -> Vec<String> {
        t.keys().filter(|k| *k != "run.json").cloned().collect()
    };
    assert_eq!(names(&ours), names(&theirs));
    for (k, v) in &ours {
        if k == "run.json" {
            continue;
        }
        if datasets.contains(k) {
            assert!(
                read(&dir.join(k)) == read(&reference.join(k)),
                "{k} differs from the uninterrupted run's"
            );
        } else {
            assert!(&theirs[k] == v, "{k} differs from the uninterrupted run's");
        }
    }
    assert_eq!(run_json(dir)["finished"], true);
}

#[test]
fn report_writes_the_same_report_from_a_parquet_run() {
    let tmp = tempfile::tempdir().unwrap();
    let (csv, pq) = (tmp.path().join("csv"), tmp.path().join("pq"));
    let args = |out: &Path, extra: &[&str]| {
        let mut a = strings(&[
            "report",
            "configs/baseline-lumped.toml",
            "--set",
            "solver.transient_mesh_periods=40",
            "--set",
            "solver.recorded_mesh_periods=16",
            "--set",
            "output.timeseries_mesh_periods=4",
            "--out",
            &path_str(out),
        ]);
        a.extend(strings(extra));
        a
    };
    let o = run(&args(&csv, &[]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(&args(&pq, &["--set", "output.format=\"parquet\""]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(run_json(&pq)["format"], "parquet");
    assert!(pq.join("timeseries.parquet").is_file() && !pq.join("cases").exists());
    // The same points, claims and verdicts, and the same figures.
    assert_eq!(
        fs::read(csv.join("report.json")).unwrap(),
        fs::read(pq.join("report.json")).unwrap()
    );
    assert!(fs::read_to_string(pq.join("report.md"))
        .unwrap()
        .contains("validation table"));
    assert_eq!(tree(&csv.join("plots")), tree(&pq.join("plots")));
}

#[test]
fn a_dimensionless_runs_datasets_have_its_columns_marked_dimensionless() {
    // configs/sdof-backlash.toml: the columns of the CSV run, each with its
    // unit, `dimensionless` for the quantities in the form's scales.
    let tmp = tempfile::tempdir().unwrap();
    let (csv, pq) = (tmp.path().join("csv"), tmp.path().join("pq"));
    let args = strings(&[
        "sweep",
        "configs/sdof-backlash.toml",
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=8",
        "--set",
        "sweep.dimensionless.omega=[0.8, 1.2]",
    ]);
    let o = run(&with(args.clone(), &["--out", &path_str(&csv)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(&with(
        args,
        &["--format", "parquet", "--out", &path_str(&pq)],
    ));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = read(&pq.join("summary.parquet"));
    let (header, _) = csv_rows(&csv.join("summary.csv"));
    assert_eq!(s.order, header);
    for m in ["rms", "peak", "mesh1", "mesh2", "mesh3"] {
        assert_eq!(s.units[&format!("delta_pp_{m}")], "dimensionless");
    }
    assert_eq!(s.units["separation_fraction"], "1");
    assert_eq!(s.units["kv_peak"], "1");
    assert_eq!(s.units["dte_rms"], "dimensionless");
    let case = csv.join("cases").join("case-000-up");
    for (table, units) in [
        (
            "timeseries",
            &[
                ("tau", "dimensionless"),
                ("delta_pp", "dimensionless"),
                ("mesh_force", "dimensionless"),
                ("contact_force", "dimensionless"),
                ("delta", "dimensionless"),
                ("delta_dynamic", "dimensionless"),
                ("x", "dimensionless"),
                ("dx_dtau", "dimensionless"),
            ][..],
        ),
        (
            "spectrum",
            &[
                ("frequency_ratio", "dimensionless"),
                ("mesh_order", "1"),
                ("delta_pp", "dimensionless"),
            ][..],
        ),
        (
            "poincare",
            &[
                ("mesh_period", "1"),
                ("x", "dimensionless"),
                ("dx_dtau", "dimensionless"),
            ][..],
        ),
    ] {
        let d = read(&pq.join(format!("{table}.parquet")));
        let (h, _) = csv_rows(&case.join(format!("{table}.csv")));
        assert_eq!(d.order[1..], h[..], "{table}");
        let names: Vec<&str> = units.iter().map(|u| u.0).collect();
        assert_eq!(h, names, "{table}");
        for (c, u) in units {
            assert_eq!(d.units[*c], *u, "{table} {c}");
        }
    }
}
