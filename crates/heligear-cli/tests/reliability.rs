//! A sweep's output folder under faults: SIGKILL and Ctrl-C midway and then
//! `--resume`, a changed config on resume, tampered rows, a diverging case,
//! and the size limits. The faults of the machine (a full disk, a read-only
//! folder) are in `faults.rs`, the corpus of bad configs in `bad_input.rs`.
//!
//! No assertion depends on timing: a sweep is interrupted once its
//! `summary.partial.csv` holds a given number of rows (the sweep is made long
//! enough, one worker, that the remaining cases take far longer than the
//! polling interval), and every comparison is byte for byte against an
//! uninterrupted run.
#![cfg(unix)]

mod support;

use std::fs;
use std::path::Path;
use std::process::Command;
use support::*;

#[test]
fn sigkill_at_any_point_then_resume_gives_the_uninterrupted_folder_byte_for_byte() {
    let reference = long_reference();
    let resume = |dir: &Path| with(long_sweep(), &["--resume", &path_str(dir)]);

    // Killed before any case finished (the folder and run.json exist).
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("early");
    let args = with(long_sweep(), &["--out", &path_str(&dir)]);
    let rows = kill_at(&args, &dir, 0);
    eprintln!("killed with {rows} rows written");
    assert_interrupted_folder(&dir, reference);
    let o = run(&resume(&dir));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_same_as_reference(&dir, reference);

    // Killed after the first row, then the resumed run killed midway, then
    // resumed to the end.
    let dir = tmp.path().join("twice");
    let args = with(long_sweep(), &["--out", &path_str(&dir)]);
    let first = kill_at(&args, &dir, 1);
    assert!(first < LONG_CASES);
    assert_interrupted_folder(&dir, reference);
    let second = kill_at(&resume(&dir), &dir, LONG_CASES / 2 + 2);
    assert!(
        second >= first && second < LONG_CASES,
        "{first} then {second}"
    );
    assert_interrupted_folder(&dir, reference);
    // The killed runs left their lock file, not their lock: the resume
    // takes it, and removes the file when done.
    assert!(dir.join(".heligear.lock").exists());
    let o = run(&resume(&dir));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!dir.join(".heligear.lock").exists());
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!("{second} of {LONG_CASES} cases already finished")),
        "{err}"
    );
    assert_same_as_reference(&dir, reference);
}

#[test]
fn a_row_cut_by_a_kill_is_redone_on_resume() {
    let args = quick(&["--set", &scales(6, 1.0), "--summary-only"]);
    let reference = reference_run("cut-row", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cut");
    fs::create_dir_all(&dir).unwrap();
    fs::copy(reference.join("run.json"), dir.join("run.json")).unwrap();
    // What a kill can leave: some whole rows, the next one cut mid-number,
    // and a temporary file; the analysis rows of the same cases, one more.
    let summary = fs::read_to_string(reference.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.split_inclusive('\n').collect();
    let cut = &lines[3][..lines[3].len() / 2];
    fs::write(
        dir.join("summary.partial.csv"),
        format!("{}{}{}{cut}", lines[0], lines[2], lines[1]),
    )
    .unwrap();
    let analysis = fs::read_to_string(reference.join("analysis.csv")).unwrap();
    let a: Vec<&str> = analysis.split_inclusive('\n').collect();
    fs::write(
        dir.join("analysis.partial.csv"),
        format!("{}{}{}{}", a[0], a[1], a[2], a[3]),
    )
    .unwrap();
    // The checksums of the runs whose rows were written; the line of the
    // cut run was not.
    let sums = fs::read_to_string(reference.join("checksums.csv")).unwrap();
    let c: Vec<&str> = sums.split_inclusive('\n').collect();
    fs::write(
        dir.join("checksums.partial.csv"),
        format!("{}{}{}", c[0], c[2], c[1]),
    )
    .unwrap();
    fs::write(dir.join(".run.json.tmp"), "{").unwrap();
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("2 of 6 cases already finished"));
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn ctrl_c_stops_the_sweep_exits_130_and_the_printed_command_resumes() {
    let reference = long_reference();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("int");
    let args = with(long_sweep(), &["--out", &path_str(&dir)]);
    let mut child = spawn(&args);
    let partial = dir.join("summary.partial.csv");
    wait_until(&mut child, "4 rows", || whole_rows(&partial).len() >= 4);
    let pid = child.id().to_string();
    // The shell's kill builtin: no procps needed.
    assert!(Command::new("sh")
        .args(["-c", &format!("kill -INT {pid}")])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let rows = whole_rows(&partial).len();
    assert!(rows < LONG_CASES, "Ctrl-C did not stop the sweep: {err}");
    assert!(
        err.contains(&format!(
            "interrupted by SIGINT: {rows} of {LONG_CASES} cases finished"
        )),
        "{err}"
    );
    let run = run_json(&dir);
    assert_eq!(run["finished"], false);
    assert_eq!(run["cases_finished"], rows);
    assert_interrupted_folder(&dir, reference);

    // The message gives the whole command, overrides included.
    let command = err
        .lines()
        .find_map(|l| l.split_once("resume with: ").map(|x| x.1.to_string()))
        .unwrap_or_else(|| panic!("no resume command in: {err}"));
    assert!(command.starts_with("heligear sweep configs/baseline-lumped.toml --set "));
    assert!(command.ends_with(&format!("--resume {}", dir.display())));
    let command = command.replacen("heligear", env!("CARGO_BIN_EXE_heligear"), 1);
    let o = Command::new("sh")
        .args(["-c", &command])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{command}: {}", text(&o.stderr));
    assert_same_as_reference(&dir, reference);
}

#[test]
fn resume_with_a_changed_config_or_output_mode_is_refused_and_touches_nothing() {
    let args = quick(&["--set", &scales(3, 1.0), "--summary-only"]);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // Interrupted-looking: the partial files back, the final ones gone.
    for name in ["summary", "analysis"] {
        fs::rename(
            dir.join(format!("{name}.csv")),
            dir.join(format!("{name}.partial.csv")),
        )
        .unwrap();
    }
    let before = tree(&dir);
    let changed = [
        with(args.clone(), &["--set", "operating.speed_rpm=1501"]),
        with(args.clone(), &["--set", "output.spectrum_max_order=10"]),
        with(args.clone(), &["--set", "sweep.pitch_error.scale=[0, 1]"]),
    ];
    for a in &changed {
        let o = run(&with(a.clone(), &["--resume", &path_str(&dir)]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("{}: cannot resume", dir.display())),
            "{err}"
        );
        assert!(err.contains("different config"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(tree(&dir) == before, "a refused resume changed the folder");
    }
    let without = args
        .iter()
        .filter(|a| *a != "--summary-only")
        .cloned()
        .collect::<Vec<_>>();
    let o = run(&with(without, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("started with --summary-only"), "{err}");
    assert!(tree(&dir) == before, "a refused resume changed the folder");
    // A folder from a heligear whose numbers differ (an older run.json
    // without the revision) is not mixed with this one's rows.
    let run_json = dir.join("run.json");
    let original = fs::read_to_string(&run_json).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&original).unwrap();
    v.as_object_mut().unwrap().remove("results_revision");
    fs::write(&run_json, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let before = tree(&dir);
    let o = run(&with(args.clone(), &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("results revision 0, this one"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(tree(&dir) == before, "a refused resume changed the folder");
    fs::write(&run_json, original).unwrap();

    // Not a run folder at all.
    let empty = tmp.path().join("empty");
    fs::create_dir(&empty).unwrap();
    let o = run(&with(args.clone(), &["--resume", &path_str(&empty)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!(
        "{}: cannot resume",
        empty.join("run.json").display()
    )));

    // The same config resumes.
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.join("summary.csv").exists());
}

/// A continuation of configs/speed-sweep.toml along 5 speeds, short runs,
/// summary only: 10 runs (up and down).
fn short_continuation() -> Vec<String> {
    strings(&[
        "sweep",
        "configs/speed-sweep.toml",
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=16",
        "--set",
        "sweep.operating.speed_rpm=[1000, 2000, 3000, 4000, 5000]",
        "--summary-only",
    ])
}

#[test]
fn continuation_sweep_resumed_midway_matches_the_uninterrupted_one() {
    // Each run starts from its neighbour's final state: a resumed chain must
    // continue from the state the last finished run ended in.
    let args = short_continuation();
    let reference = reference_run("continuation", &args, 0);
    for keep in [1, 4, 7] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("c");
        fs::create_dir_all(&dir).unwrap();
        fs::copy(reference.join("run.json"), dir.join("run.json")).unwrap();
        // The first `keep` runs of the chain (up 1000..5000, then down) as a
        // kill leaves them: in run order, which is also key order here.
        for name in ["summary", "analysis", "final_states", "checksums"] {
            let t = fs::read_to_string(reference.join(format!("{name}.csv"))).unwrap();
            let lines: Vec<&str> = t.split_inclusive('\n').collect();
            let n = keep.min(lines.len() - 1);
            fs::write(
                dir.join(format!("{name}.partial.csv")),
                lines[..=n].concat(),
            )
            .unwrap();
        }
        let o = run(&with(args.clone(), &["--resume", &path_str(&dir)]));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert_same_as_reference(&dir, &reference);
    }
}

#[test]
fn a_continuation_state_beyond_the_divergence_limit_is_not_resumed_from() {
    // The last finished run's final state edited to 0.5 m (50 times the
    // 10 mm divergence limit, which no finished run can end beyond): that
    // run is redone instead of starting the next run of the chain from it.
    let args = short_continuation();
    let reference = reference_run("continuation-tampered", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("c");
    fs::create_dir_all(&dir).unwrap();
    fs::copy(reference.join("run.json"), dir.join("run.json")).unwrap();
    let keep = 4;
    let mut edited = String::new();
    for name in ["summary", "analysis", "final_states", "checksums"] {
        let t = fs::read_to_string(reference.join(format!("{name}.csv"))).unwrap();
        let mut lines: Vec<String> = t.split_inclusive('\n').map(str::to_string).collect();
        lines.truncate(keep + 1);
        if name == "final_states" {
            // Column 1 is the first coordinate, a displacement in metres.
            let mut fields: Vec<String> = lines[keep].split(',').map(str::to_string).collect();
            fields[1] = "0.5".to_string();
            lines[keep] = fields.join(",");
            edited = lines[keep].clone();
        }
        if name == "checksums" {
            // The edit made with its checksum: only the range check can
            // refuse the state.
            let mut fields: Vec<String> = lines[keep].split(',').map(str::to_string).collect();
            fields[3] = format!("{:08x}", crc32fast::hash(edited.as_bytes()));
            lines[keep] = fields.join(",");
        }
        fs::write(dir.join(format!("{name}.partial.csv")), lines.concat()).unwrap();
    }
    let o = run(&with(args.clone(), &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains(&format!("{} of 10 cases already finished", keep - 1))
            && err.contains("1 finished case could not be kept"),
        "{err}"
    );
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn a_dimensionless_folder_resumed_midway_matches_the_uninterrupted_one() {
    // configs/sdof-backlash.toml writes its own columns: the summary of its
    // one channel (read back through the schema its header names), final
    // states of its one coordinate (the others held at zero), its case
    // files' headers. A folder cut after `keep` runs of the up branch
    // keeps them and finishes as the uninterrupted one, byte for byte.
    let args = strings(&[
        "sweep",
        "configs/sdof-backlash.toml",
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=8",
        "--set",
        "output.timeseries_mesh_periods=1",
        "--set",
        "sweep.dimensionless.omega=[0.7, 0.8, 0.9, 1.0]",
    ]);
    let reference = reference_run("dimensionless", &args, 0);
    fn copy_tree(from: &Path, to: &Path) {
        fs::create_dir_all(to).unwrap();
        for e in fs::read_dir(from).unwrap().flatten() {
            let target = to.join(e.file_name());
            if e.path().is_dir() {
                copy_tree(&e.path(), &target);
            } else {
                fs::copy(e.path(), target).unwrap();
            }
        }
    }
    for keep in [1, 3, 4] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("d");
        copy_tree(&reference, &dir);
        for name in ["summary", "analysis", "final_states"] {
            let finished = dir.join(format!("{name}.csv"));
            let t = fs::read_to_string(&finished).unwrap();
            let lines: Vec<&str> = t.split_inclusive('\n').collect();
            fs::write(
                dir.join(format!("{name}.partial.csv")),
                lines[..=keep].concat(),
            )
            .unwrap();
            fs::remove_file(finished).unwrap();
        }
        mark_unfinished(&dir);
        let o = run(&with(args.clone(), &["--resume", &path_str(&dir)]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{err}");
        assert!(
            err.contains(&format!("{keep} of 8 cases already finished"))
                && !err.contains("could not be kept"),
            "{err}"
        );
        assert_same_as_reference(&dir, &reference);
    }
}

#[test]
fn a_diverging_case_is_recorded_with_when_it_diverged_and_the_sweep_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    // 1e5 times the class-5 error is 0.65 m: beyond the 10 mm divergence limit.
    let o = run(&quick(&[
        "--set",
        "sweep.pitch_error.scale=[1, 100000, 3]",
        "--out",
        &path_str(&dir),
    ]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let rows = whole_rows(&dir.join("summary.csv"));
    assert_eq!(rows.len(), 3);
    assert!(rows[0].starts_with("case-000,ok,"));
    assert!(rows[2].starts_with("case-002,ok,"));
    let status = rows[1].split(',').nth(1).unwrap();
    assert!(status.starts_with("diverged: "), "{status}");
    assert!(status.contains("beyond the divergence limit"), "{status}");
    // The time it diverged, within the run (36 mesh periods of 1.6 ms).
    let t: f64 = status
        .split("at t = ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no time in {status}"));
    assert!(t > 0.0 && t <= 36.0 * 1.6e-3, "{t}");
    assert!(text(&o.stdout).contains("diverged: "));
    assert_eq!(run_json(&dir)["finished"], true);
    assert!(dir.join("cases/case-000/timeseries.csv").exists());
    assert!(dir.join("cases/case-002/timeseries.csv").exists());
    assert!(!dir.join("cases/case-001").exists());
}

#[test]
fn a_non_empty_folder_is_not_overwritten_without_force() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("o");
    fs::create_dir_all(&dir).unwrap();
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    let args = quick(&["--summary-only", "--out", &path_str(&dir)]);
    let o = run(&args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!(
        "{}: the output folder is not empty",
        dir.display()
    )));
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    let o = run(&with(args, &["--force"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    assert!(dir.join("summary.csv").exists());
}

#[test]
fn a_study_far_beyond_reason_asks_for_force_with_the_estimate_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("big");
    for (set, summary_only, fragment) in [
        // 7 x 1e6 recorded periods x 256 steps, full records: hundreds of GB
        // in memory (a summary-only run keeps no samples, so the memory check
        // is for the full path).
        (
            vec!["solver.recorded_mesh_periods=1000000"],
            false,
            "GB of memory at its peak (7 runs in flight",
        ),
        // 2^20 steps per period over 1e6 periods: beyond 1e12 RK4 steps.
        (
            vec![
                "solver.recorded_mesh_periods=1000000",
                "solver.steps_per_mesh_period=1048576",
            ],
            true,
            "far beyond the usual size: 7 cases, 7.34e12 RK4 steps (limit 1e12)",
        ),
    ] {
        let mut args = strings(&["sweep", "configs/baseline-lumped.toml"]);
        if summary_only {
            args.push("--summary-only".into());
        }
        for s in set {
            args.extend(strings(&["--set", s]));
        }
        let o = run(&with(args, &["--out", &path_str(&dir)]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(fragment), "{err}");
        assert!(err.contains("--force"), "{err}");
        // The advice fits: --summary-only is not advised where it is given.
        assert_eq!(err.contains("--summary-only"), !summary_only, "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!dir.exists(), "nothing may be written");
    }
    // `report` keeps the full records even with --summary-only (its plots
    // need them), so the memory check applies to it.
    let o = run(&strings(&[
        "report",
        "configs/baseline-lumped.toml",
        "--summary-only",
        "--set",
        "solver.recorded_mesh_periods=1000000",
        "--out",
        &path_str(&dir),
    ]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("GB of memory"), "{err}");
    assert!(!err.contains("--summary-only"), "{err}");
    assert!(err.contains("run fewer cases"), "{err}");
    assert!(!dir.exists(), "nothing may be written");
}

// ---------------------------------------------------------------------------
// Filesystems of their own.
#[test]
fn resume_redoes_rows_that_are_tampered_with_contradict_their_case_or_lack_their_files() {
    // A finished 6-case sweep, turned back into an interrupted one (its
    // summary and analysis as partial files, run.json unfinished), with five
    // kinds of damage to the rows. Each damaged case is redone; the folder
    // ends as the uninterrupted run's, byte for byte.
    let args = quick(&["--set", &scales(6, 2.0)]);
    let reference = reference_run("tamper-reference", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tampered");
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut rows: Vec<String> = whole_rows(&dir.join("summary.csv"));
    let header = fs::read_to_string(dir.join("summary.csv"))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    // case-000: a metric replaced by text; case-001: a metric beyond f64;
    // case-002: a swept value that contradicts the case; case-003: its case
    // folder deleted; case-004: a duplicate appended later with other
    // numbers; case-005: its time series cut in the middle of a line.
    let field = |row: &str, k: usize, v: &str| {
        let mut f: Vec<&str> = row.trim_end().split(',').collect();
        f[k] = v;
        format!("{}\n", f.join(","))
    };
    rows[0] = field(&rows[0], 5, "GARBAGE");
    rows[1] = field(&rows[1], 5, "-1e999");
    rows[2] = field(&rows[2], 2, "99");
    fs::remove_dir_all(dir.join("cases").join("case-003")).unwrap();
    let series = dir.join("cases").join("case-005").join("timeseries.csv");
    let whole = fs::read(&series).unwrap();
    fs::write(&series, &whole[..whole.len() / 2 + 7]).unwrap();
    let duplicate = field(&rows[4], 5, "1e0");
    rows.push(duplicate);
    let mut partial = format!("{header}\n");
    partial.push_str(&rows.concat());
    fs::write(dir.join("summary.partial.csv"), partial).unwrap();
    fs::remove_file(dir.join("summary.csv")).unwrap();
    fs::rename(dir.join("analysis.csv"), dir.join("analysis.partial.csv")).unwrap();
    mark_unfinished(&dir);

    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("0 of 6 cases already finished")
            && err.contains("6 finished cases could not be kept"),
        "{err}"
    );
    for k in 0..6 {
        assert!(dir.join("cases").join(format!("case-00{k}")).is_dir());
    }
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn a_pasted_config_hash_does_not_let_another_config_finish_the_folder() {
    // A 6-case sweep at the baseline torque, interrupted after 3 cases. The
    // user resumes it at another torque and pastes that config's hash into
    // run.json to get past the check. Each row carries the fingerprint of
    // its own case's parameters, so the 3 rows of the other torque are
    // redone: the folder ends as an uninterrupted run at the new torque.
    let base = quick(&["--set", &scales(6, 2.0)]);
    let other = with(base.clone(), &["--set", "operating.pinion_torque_nm=150"]);
    let reference = reference_run("pasted-hash-reference", &other, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("pasted");
    let o = run(&with(base, &["--out", &path_str(&dir)]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    for stem in ["summary", "analysis"] {
        let text = fs::read_to_string(dir.join(format!("{stem}.csv"))).unwrap();
        let kept: String = text.split_inclusive('\n').take(4).collect();
        fs::write(dir.join(format!("{stem}.partial.csv")), kept).unwrap();
        fs::remove_file(dir.join(format!("{stem}.csv"))).unwrap();
    }
    for k in 3..6 {
        fs::remove_dir_all(dir.join("cases").join(format!("case-00{k}"))).unwrap();
    }
    mark_unfinished(&dir);
    // Without the paste, the resume is refused.
    let o = run(&with(other.clone(), &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("different config"));
    let mut meta = run_json(&dir);
    meta["config_hash"] = run_json(&reference)["config_hash"].clone();
    fs::write(dir.join("run.json"), meta.to_string()).unwrap();

    let o = run(&with(other, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("0 of 6 cases already finished")
            && err.contains("3 finished cases could not be kept"),
        "{err}"
    );
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn partial_tables_with_crlf_line_ends_resume_as_heligears_own() {
    // An interrupted folder whose partial tables an editor saved with CRLF
    // line ends: their rows are kept, not refused as other columns.
    let args = quick(&["--set", &scales(4, 2.0)]);
    let reference = reference_run("crlf-reference", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("crlf");
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    for stem in ["summary", "analysis"] {
        let text = fs::read_to_string(dir.join(format!("{stem}.csv"))).unwrap();
        // The last row is dropped: one case is left to run.
        let mut lines: Vec<&str> = text.lines().collect();
        lines.pop();
        let crlf: String = lines.iter().map(|l| format!("{l}\r\n")).collect();
        fs::write(dir.join(format!("{stem}.partial.csv")), crlf).unwrap();
        fs::remove_file(dir.join(format!("{stem}.csv"))).unwrap();
    }
    mark_unfinished(&dir);
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("3 of 4 cases already finished"), "{err}");
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn a_run_without_time_series_resumes_and_plots_as_it_wrote_them() {
    // output.timeseries_mesh_periods = 0 writes each time series as its
    // header alone: resume and plot take that file as heligear wrote it.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let args = quick(&["--set", "output.timeseries_mesh_periods=0"]);
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let ts = fs::read_to_string(dir.join("cases/case-000/timeseries.csv")).unwrap();
    assert_eq!(ts.lines().count(), 1, "{ts}");
    mark_unfinished(&dir);
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("cases already finished"))
        .unwrap_or_else(|| panic!("no count of finished cases in: {err}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let of = words.iter().position(|w| *w == "of").unwrap();
    assert_eq!(words[of - 1], words[of + 1], "every case kept: {err}");
    assert!(!err.contains("could not be kept"), "{err}");
    let o = run(&strings(&["plot", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

#[test]
fn resume_redoes_runs_whose_numbers_or_case_files_were_edited() {
    // Issue 32 D14: edits that keep every row and file well-formed. A
    // finished 4-case sweep turned back into an interrupted one, with
    // case-000's summary row holding another (valid) number, case-001's
    // time series cut at a line boundary, and one number of case-002's time
    // series changed. Each of the three is redone (its row and files no
    // longer hash to its checksums); case-003 is kept.
    let args = quick(&["--set", &scales(4, 2.0)]);
    let reference = reference_run("edited-reference", &args, 0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("edited");
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert!(o.status.success(), "{}", text(&o.stderr));
    for stem in ["summary", "analysis", "checksums"] {
        fs::rename(
            dir.join(format!("{stem}.csv")),
            dir.join(format!("{stem}.partial.csv")),
        )
        .unwrap();
    }
    mark_unfinished(&dir);
    let summary = dir.join("summary.partial.csv");
    let text_of = |p: &Path| fs::read_to_string(p).unwrap();
    let mut lines: Vec<String> = text_of(&summary)
        .split_inclusive('\n')
        .map(str::to_string)
        .collect();
    let mut fields: Vec<String> = lines[1].trim_end().split(',').map(str::to_string).collect();
    let metric = (0..fields.len())
        .rev()
        .find(|&k| fields[k].parse::<f64>().is_ok_and(f64::is_finite))
        .unwrap();
    let value: f64 = fields[metric].parse().unwrap();
    fields[metric] = format!("{:e}", value * 1.5 + 1.0);
    lines[1] = format!("{}\n", fields.join(","));
    fs::write(&summary, lines.concat()).unwrap();
    let series = |case: &str| dir.join("cases").join(case).join("timeseries.csv");
    let t = text_of(&series("case-001"));
    let rows: Vec<&str> = t.split_inclusive('\n').collect();
    fs::write(series("case-001"), rows[..rows.len() / 2].concat()).unwrap();
    let t = text_of(&series("case-002"));
    let mut rows: Vec<String> = t.split_inclusive('\n').map(str::to_string).collect();
    let mut fields: Vec<String> = rows[5].trim_end().split(',').map(str::to_string).collect();
    let v: f64 = fields[1].parse().unwrap();
    fields[1] = format!("{}", v * 2.0 + 1e-9);
    rows[5] = format!("{}\n", fields.join(","));
    fs::write(series("case-002"), rows.concat()).unwrap();

    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("1 of 4 cases already finished")
            && err.contains("3 finished cases could not be kept"),
        "{err}"
    );
    assert_same_as_reference(&dir, &reference);
}
