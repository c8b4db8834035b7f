//! `heligear sweep --shard K/N` and `heligear merge OUT DIR...`: the shards
//! of a sweep, of a Monte Carlo study and of a Parquet run merge into the
//! folder the unsharded run writes (its tables and case files byte for
//! byte, its datasets value for value); a shard resumes as a shard; and the
//! merges that cannot be right are refused, naming what is wrong.
#![cfg(unix)]

mod support;

use arrow_array::types::Int32Type;
use arrow_array::{Array, DictionaryArray, Float64Array, Int64Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;
use support::*;

/// The baseline pair's 7-case sweep, short cases on one thread.
fn sweep_args(extra: &[&str]) -> Vec<String> {
    with(quick(&["--jobs", "1"]), extra)
}

/// A 5-sample Monte Carlo study, short cases on one thread.
fn monte_carlo_args(extra: &[&str]) -> Vec<String> {
    with(
        strings(&[
            "sweep",
            "configs/monte-carlo.toml",
            "--set",
            "monte_carlo.samples=5",
            "--set",
            "solver.transient_mesh_periods=20",
            "--set",
            "solver.recorded_mesh_periods=16",
            "--jobs",
            "1",
        ]),
        extra,
    )
}

fn ok(o: &Output) {
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// A refusal: exit 2, one `error:` line naming every fragment, no panic.
fn refused(o: &Output, fragments: &[&str]) -> String {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    for f in fragments {
        assert!(err.contains(f), "expected {f:?} in: {err}");
    }
    err
}

/// The unsharded run of `args` into `base/whole` and its shards `K/N` into
/// `base/sK`.
struct Set {
    base: PathBuf,
    whole: PathBuf,
    shards: Vec<PathBuf>,
}

fn run_set(name: &str, args: &[String], n: usize) -> Set {
    let base = reference_dir(&format!("shard-{name}"));
    let whole = base.join("whole");
    ok(&run(&with(args.to_vec(), &["--out", &path_str(&whole)])));
    let shards = (1..=n)
        .map(|k| {
            let dir = base.join(format!("s{k}"));
            let shard = format!("{k}/{n}");
            ok(&run(&with(
                args.to_vec(),
                &["--shard", &shard, "--out", &path_str(&dir)],
            )));
            dir
        })
        .collect();
    Set {
        base,
        whole,
        shards,
    }
}

/// The CSV sweep in three shards, run once for the tests that read it.
fn csv_set() -> &'static Set {
    static SET: OnceLock<Set> = OnceLock::new();
    SET.get_or_init(|| run_set("csv", &sweep_args(&[]), 3))
}

fn merge(out: &Path, dirs: &[&Path]) -> Output {
    let mut args = vec!["merge".to_string(), path_str(out)];
    args.extend(dirs.iter().map(|d| path_str(d)));
    run(&args)
}

fn shard_refs(set: &Set) -> Vec<&Path> {
    set.shards.iter().map(PathBuf::as_path).collect()
}

/// Every file of `dir` but run.json (which records times and the shards).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut t = tree(dir);
    t.remove("run.json");
    t
}

/// The merged folder is the unsharded one: every file but run.json byte for
/// byte, and a run.json of the whole study, finished, with no shard.
fn assert_merged(out: &Path, whole: &Path) {
    let (ours, theirs) = (files(out), files(whole));
    assert_eq!(
        ours.keys().collect::<Vec<_>>(),
        theirs.keys().collect::<Vec<_>>(),
        "the merged folder holds other files"
    );
    for (name, bytes) in &theirs {
        assert!(
            ours[name] == *bytes,
            "{name} differs from the unsharded run's"
        );
    }
    let (m, w) = (run_json(out), run_json(whole));
    assert_eq!(m["finished"], true);
    assert!(m.get("shard").is_none(), "{}", m["shard"]);
    for key in [
        "config_hash",
        "config",
        "cases_total",
        "cases_finished",
        "cases",
        "format",
        "summary_only",
        "sweep_paths",
        "monte_carlo",
        "parameters",
    ] {
        assert_eq!(m[key], w[key], "run.json {key}");
    }
    // The merged run took the time its shards took.
    let shards = m["merged_from"].as_array().unwrap();
    let sum: f64 = shards
        .iter()
        .map(|s| s["wall_time_s"].as_f64().unwrap())
        .sum();
    assert!((m["wall_time_s"].as_f64().unwrap() - sum).abs() <= 1e-9 * sum.max(1.0));
}

#[test]
fn the_shards_of_a_sweep_merge_into_the_unsharded_run() {
    let set = csv_set();
    // Each shard holds its slice of the cases under their own names, and
    // the whole study's config hash.
    let hash = run_json(&set.whole)["config_hash"].clone();
    let slices = [
        &["case-000", "case-001"][..],
        &["case-002", "case-003"],
        &["case-004", "case-005", "case-006"],
    ];
    for (k, (dir, names)) in set.shards.iter().zip(slices).enumerate() {
        let meta = run_json(dir);
        assert_eq!(meta["shard"], format!("{}/3", k + 1));
        assert_eq!(meta["config_hash"], hash);
        assert_eq!(meta["cases_total"], names.len());
        assert_eq!(meta["finished"], true);
        let rows: Vec<String> = whole_rows(&dir.join("summary.csv"))
            .iter()
            .map(|r| r.split(',').next().unwrap().to_string())
            .collect();
        assert_eq!(rows, names.to_vec());
        let listed: Vec<&str> = meta["cases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["name"].as_str().unwrap())
            .collect();
        assert_eq!(listed, names.to_vec());
        for n in names {
            assert!(dir.join("cases").join(n).join("timeseries.csv").is_file());
        }
        // The jumps lie along the whole sweep: the merge finds them.
        assert!(!dir.join("jumps.csv").exists());
    }
    // Given in any order.
    let out = set.base.join("merged");
    let mut dirs = shard_refs(set);
    dirs.reverse();
    let o = merge(&out, &dirs);
    ok(&o);
    assert!(text(&o.stdout).contains("merged 3 shards (7 cases)"));
    assert_merged(&out, &set.whole);
    assert!(out.join("jumps.csv").is_file());
    // The shards keep their files.
    for dir in &set.shards {
        assert_eq!(run_json(dir)["finished"], true);
        assert!(dir.join("summary.csv").is_file());
    }
    // The merged folder plots as the unsharded one does (a copy of it:
    // the other tests read the unsharded folder meanwhile).
    let plotted = set.base.join("whole-plotted");
    copy_dir(&set.whole, &plotted);
    for dir in [&out, &plotted] {
        ok(&run(&strings(&["plot", &path_str(dir)])));
    }
    let plots = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d.join("plots"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(plots(&out), plots(&plotted));
    assert!(!plots(&out).is_empty());
}

#[test]
fn the_shards_of_a_monte_carlo_study_merge_into_the_unsharded_run() {
    for (name, extra) in [("mc", &[][..]), ("mc-summary", &["--summary-only"][..])] {
        let set = run_set(name, &monte_carlo_args(extra), 3);
        let out = set.base.join("merged");
        ok(&merge(&out, &shard_refs(&set)));
        assert_merged(&out, &set.whole);
    }
}

/// A Parquet file's values by column, with its row-group count.
fn parquet_values(path: &Path) -> (BTreeMap<String, Vec<String>>, usize) {
    let file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let row_groups = builder.metadata().num_row_groups();
    let schema = builder.schema().clone();
    let batches: Vec<RecordBatch> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let mut columns = BTreeMap::new();
    for (i, f) in schema.fields().iter().enumerate() {
        let mut values = Vec::new();
        for b in &batches {
            let a = b.column(i);
            if let Some(a) = a.as_any().downcast_ref::<Float64Array>() {
                // Bit for bit, nulls apart.
                values.extend(
                    (0..a.len())
                        .map(|k| format!("{:?}", a.is_valid(k).then(|| a.value(k).to_bits()))),
                );
            } else if let Some(a) = a.as_any().downcast_ref::<Int64Array>() {
                values.extend(a.values().iter().map(|v| v.to_string()));
            } else if let Some(a) = a.as_any().downcast_ref::<StringArray>() {
                values.extend(
                    (0..a.len()).map(|k| format!("{:?}", a.is_valid(k).then(|| a.value(k)))),
                );
            } else if let Some(d) = a.as_any().downcast_ref::<DictionaryArray<Int32Type>>() {
                let names = d.values().as_any().downcast_ref::<StringArray>().unwrap();
                values.extend(
                    d.keys()
                        .iter()
                        .map(|k| names.value(k.unwrap() as usize).to_string()),
                );
            } else {
                panic!(
                    "{}: column {} of type {}",
                    path.display(),
                    f.name(),
                    f.data_type()
                );
            }
        }
        columns.insert(f.name().clone(), values);
    }
    (columns, row_groups)
}

#[test]
fn the_shards_of_a_parquet_run_merge_into_the_unsharded_run() {
    let set = run_set("parquet", &sweep_args(&["--format", "parquet"]), 3);
    let out = set.base.join("merged");
    ok(&merge(&out, &shard_refs(&set)));
    for name in ["summary.csv", "analysis.csv", "jumps.csv"] {
        assert!(
            fs::read(out.join(name)).unwrap() == fs::read(set.whole.join(name)).unwrap(),
            "{name} differs"
        );
    }
    for file in [
        "summary.parquet",
        "timeseries.parquet",
        "spectrum.parquet",
        "poincare.parquet",
    ] {
        let (ours, theirs) = (
            parquet_values(&out.join(file)),
            parquet_values(&set.whole.join(file)),
        );
        assert!(!theirs.0.is_empty());
        assert!(ours == theirs, "{file}: values or row groups differ");
    }
    assert!(!out.join("cases").exists());
    assert_eq!(run_json(&out)["format"], "parquet");
    ok(&run(&strings(&["plot", &path_str(&out)])));

    // Issue 32 D14: 8 bytes of 0xff written into the middle of a shard's
    // part (a double's bytes: the file stays a readable Parquet file, with
    // one value wrong) are refused by its checksum, naming the dataset.
    let damaged = set.base.join("s2-damaged");
    copy_dir(&set.shards[1], &damaged);
    let dataset = damaged.join("timeseries.parquet");
    let len = fs::metadata(&dataset).unwrap().len();
    {
        use std::io::{Seek, SeekFrom, Write};
        let mut f = fs::OpenOptions::new().write(true).open(&dataset).unwrap();
        f.seek(SeekFrom::Start(len / 3)).unwrap();
        f.write_all(&[0xff; 8]).unwrap();
    }
    let again = set.base.join("merged-damaged");
    refused(
        &merge(&again, &[&set.shards[0], &damaged, &set.shards[2]]),
        &[&path_str(&dataset), "CRC-32", "shard 2/3"],
    );
    assert!(!again.exists());
}

/// A copy of folder `from` at `to`.
fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.path().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn an_unfinished_shard_is_refused_and_merges_once_resumed_as_that_shard() {
    let set = csv_set();
    let base = reference_dir("shard-unfinished");
    let s2 = base.join("s2");
    ok(&run(&sweep_args(&[
        "--shard",
        "2/3",
        "--out",
        &path_str(&s2),
    ])));
    // As an interruption leaves it: case-002 finished, case-003 not.
    mark_unfinished(&s2);
    let summary = fs::read_to_string(s2.join("summary.csv")).unwrap();
    let kept: String = summary.split_inclusive('\n').take(2).collect();
    fs::write(s2.join("summary.partial.csv"), kept).unwrap();
    fs::remove_file(s2.join("summary.csv")).unwrap();
    let out = base.join("merged");
    let dirs = [set.shards[0].as_path(), &s2, &set.shards[2]];
    let err = refused(
        &merge(&out, &dirs),
        &[
            &path_str(&s2),
            "shard 2/3 is not finished",
            "--shard 2/3 --resume",
        ],
    );
    assert!(!out.join("run.json").exists(), "{err}");
    // Copied elsewhere (off the machine it ran on), the hint resumes the
    // copy, not the folder its run.json recorded.
    let copied = base.join("s2-copied");
    copy_dir(&s2, &copied);
    let err = refused(
        &merge(&out, &[set.shards[0].as_path(), &copied, &set.shards[2]]),
        &["shard 2/3 is not finished"],
    );
    assert!(
        err.contains(&format!("--resume {}, then merge again", path_str(&copied))),
        "{err}"
    );

    // Resumed as another shard, or whole: refused, naming the folder's.
    let resume = |extra: &[&str]| run(&with(sweep_args(extra), &["--resume", &path_str(&s2)]));
    refused(
        &resume(&["--shard", "1/3"]),
        &[
            &path_str(&s2),
            "holds shard 2/3",
            "--shard 1/3",
            "give --shard 2/3",
        ],
    );
    refused(
        &resume(&[]),
        &[&path_str(&s2), "holds shard 2/3", "without --shard"],
    );
    // The command the merge printed resumes it.
    let command = run_json(&s2)["resume_command"]
        .as_str()
        .unwrap()
        .to_string();
    let words: Vec<String> = command.split(' ').skip(1).map(String::from).collect();
    let o = run(&with(words, &["--jobs", "1"]));
    ok(&o);
    assert!(
        text(&o.stderr).contains("1 of 2 cases already finished"),
        "{}",
        text(&o.stderr)
    );
    let o = merge(&out, &dirs);
    ok(&o);
    assert_merged(&out, &set.whole);
}

#[test]
fn merges_of_missing_duplicate_or_foreign_shards_are_refused() {
    let set = csv_set();
    let base = reference_dir("shard-refused");
    let [s1, s2, s3] = [&set.shards[0], &set.shards[1], &set.shards[2]].map(PathBuf::as_path);
    let out = base.join("merged");

    refused(&merge(&out, &[s1, s3]), &["missing shard 2/3 of 3"]);
    refused(&merge(&out, &[s3]), &["missing shards 1/3, 2/3 of 3"]);

    let again = base.join("s2-again");
    copy_dir(s2, &again);
    refused(
        &merge(&out, &[s1, s2, &again, s3]),
        &["shard 2/3 is given twice", &path_str(s2), &path_str(&again)],
    );

    // Shard 3/3 of another speed: another config.
    let other = base.join("s3-other");
    ok(&run(&sweep_args(&[
        "--set",
        "operating.speed_rpm=1600",
        "--shard",
        "3/3",
        "--out",
        &path_str(&other),
    ])));
    let (ours, theirs) = (
        run_json(s1)["config_hash"].as_str().unwrap().to_string(),
        run_json(&other)["config_hash"]
            .as_str()
            .unwrap()
            .to_string(),
    );
    assert_ne!(ours, theirs);
    refused(
        &merge(&out, &[s1, s2, &other]),
        &[
            "different configs",
            &path_str(s1),
            &path_str(&other),
            &ours,
            &theirs,
        ],
    );

    // Shards of another split, and a whole run, are not this split's.
    let of_two = base.join("s2-of-2");
    ok(&run(&sweep_args(&[
        "--shard",
        "2/2",
        "--out",
        &path_str(&of_two),
    ])));
    refused(
        &merge(&out, &[s1, s2, &of_two]),
        &[&path_str(&of_two), "2/2 is one of 2 shards", "one of 3"],
    );
    refused(
        &merge(&out, &[s1, s2, s3, &set.whole]),
        &[&path_str(&set.whole), "shard: none", "not a shard"],
    );

    // A shard whose case files are not all there: refused, naming the
    // file, before OUT is made.
    let broken = base.join("s2-broken");
    copy_dir(s2, &broken);
    let lost = broken.join("cases/case-003/spectrum.csv");
    fs::remove_file(&lost).unwrap();
    refused(
        &merge(&out, &[s1, &broken, s3]),
        &[&path_str(&lost), "missing", "shard 2/3"],
    );
    assert!(!out.exists());
    // A case file cut short (its last 100 bytes, mid-number): refused as
    // --resume refuses it, not hard-linked into OUT torn.
    let torn = base.join("s2-torn");
    copy_dir(s2, &torn);
    let cut = torn.join("cases/case-003/timeseries.csv");
    let len = fs::metadata(&cut).unwrap().len();
    fs::OpenOptions::new()
        .write(true)
        .open(&cut)
        .unwrap()
        .set_len(len - 100)
        .unwrap();
    refused(
        &merge(&out, &[s1, &torn, s3]),
        &[&path_str(&torn.join("cases/case-003")), "cut", "shard 2/3"],
    );
    assert!(!out.exists());

    // Issue 32 D14: edits that leave every row and file well-formed are
    // refused by the shard's checksums: a finished row holding another
    // number, a time series cut at a line boundary, a number of a time
    // series changed.
    let edited = base.join("s2-row");
    copy_dir(s2, &edited);
    let summary = edited.join("summary.csv");
    let t = fs::read_to_string(&summary).unwrap();
    let mut lines: Vec<String> = t.split_inclusive('\n').map(str::to_string).collect();
    let mut fields: Vec<String> = lines[1].trim_end().split(',').map(str::to_string).collect();
    let k = (0..fields.len())
        .rev()
        .find(|&k| fields[k].parse::<f64>().is_ok_and(f64::is_finite))
        .unwrap();
    fields[k] = format!("{:e}", fields[k].parse::<f64>().unwrap() * 1.5 + 1.0);
    lines[1] = format!("{}\n", fields.join(","));
    fs::write(&summary, lines.concat()).unwrap();
    refused(
        &merge(&out, &[s1, &edited, s3]),
        &[&path_str(&summary), "CRC-32", "shard 2/3"],
    );
    let lines_cut = base.join("s2-lines");
    copy_dir(s2, &lines_cut);
    let series = lines_cut.join("cases/case-003/timeseries.csv");
    let t = fs::read_to_string(&series).unwrap();
    let rows: Vec<&str> = t.split_inclusive('\n').collect();
    fs::write(&series, rows[..rows.len() / 2].concat()).unwrap();
    refused(
        &merge(&out, &[s1, &lines_cut, s3]),
        &[&path_str(&series), "CRC-32", "shard 2/3"],
    );
    let number = base.join("s2-number");
    copy_dir(s2, &number);
    let series = number.join("cases/case-003/timeseries.csv");
    let t = fs::read_to_string(&series).unwrap();
    let mut rows: Vec<String> = t.split_inclusive('\n').map(str::to_string).collect();
    let mut fields: Vec<String> = rows[5].trim_end().split(',').map(str::to_string).collect();
    fields[1] = format!("{}", fields[1].parse::<f64>().unwrap() * 2.0 + 1e-9);
    rows[5] = format!("{}\n", fields.join(","));
    fs::write(&series, rows.concat()).unwrap();
    refused(
        &merge(&out, &[s1, &number, s3]),
        &[&path_str(&series), "CRC-32", "shard 2/3"],
    );
    assert!(!out.exists());

    // OUT must be new or empty (or --force), and not a shard's folder.
    refused(&merge(s1, &[s1, s2, s3]), &["OUT is the shard folder"]);
    fs::create_dir_all(&out).unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    refused(
        &merge(&out, &[s1, s2, s3]),
        &[&path_str(&out), "not empty", "--force"],
    );
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    // Nothing of the refused merges was written.
    assert_eq!(fs::read_dir(&out).unwrap().count(), 1);
}

#[test]
fn a_merge_with_force_replaces_an_earlier_merge() {
    let set = csv_set();
    let base = reference_dir("shard-force");
    let out = base.join("merged");
    ok(&merge(&out, &shard_refs(set)));
    // An interrupted merge leaves run.json unfinished; --force redoes it.
    mark_unfinished(&out);
    refused(&merge(&out, &shard_refs(set)), &["not empty"]);
    let mut args = vec!["merge".to_string(), "--force".to_string(), path_str(&out)];
    args.extend(set.shards.iter().map(|d| path_str(d)));
    ok(&run(&args));
    assert_merged(&out, &set.whole);
}

#[test]
fn a_bad_shard_or_a_continuation_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    for bad in ["0/3", "4/3", "2", "1/0"] {
        let o = run(&sweep_args(&["--shard", bad, "--out", &path_str(&out)]));
        refused(&o, &["--shard", bad]);
    }
    let o = run(&strings(&[
        "sweep",
        "configs/speed-sweep.toml",
        "--shard",
        "1/2",
        "--out",
        &path_str(&out),
    ]));
    refused(
        &o,
        &[
            "configs/speed-sweep.toml",
            "continuation",
            "--shard 1/2",
            "without --shard",
        ],
    );
    assert!(!out.exists());
    // simulate runs one case: it has no --shard.
    let o = run(&strings(&[
        "simulate",
        "configs/baseline-lumped.toml",
        "--shard",
        "1/2",
    ]));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn a_shard_defaults_to_its_own_folder_beside_the_run_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("study");
    let directory = format!("output.directory=\"{}\"", path_str(&whole));
    let o = run(&sweep_args(&[
        "--summary-only",
        "--set",
        &directory,
        "--shard",
        "2/3",
    ]));
    ok(&o);
    let dir = tmp.path().join("study-shard-2-of-3");
    assert_eq!(run_json(&dir)["shard"], "2/3");
    assert!(!whole.exists());
    assert!(
        text(&o.stdout).contains("heligear merge"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn more_shards_than_cases_leave_empty_shards_that_merge_too() {
    let args = sweep_args(&[
        "--format",
        "parquet",
        "--set",
        "sweep.pitch_error.scale=[0, 1, 2]",
    ]);
    let set = run_set("empty", &args, 5);
    // Shards 1/5 and 3/5 hold no case: a header, no rows, empty datasets.
    for k in [0, 2] {
        assert_eq!(run_json(&set.shards[k])["cases_total"], 0);
        assert!(whole_rows(&set.shards[k].join("summary.csv")).is_empty());
    }
    let out = set.base.join("merged");
    ok(&merge(&out, &shard_refs(&set)));
    for file in ["summary.csv", "analysis.csv", "jumps.csv"] {
        assert!(
            fs::read(out.join(file)).unwrap() == fs::read(set.whole.join(file)).unwrap(),
            "{file} differs"
        );
    }
    for file in [
        "summary.parquet",
        "timeseries.parquet",
        "spectrum.parquet",
        "poincare.parquet",
    ] {
        assert!(
            parquet_values(&out.join(file)) == parquet_values(&set.whole.join(file)),
            "{file}: values or row groups differ"
        );
    }
}
