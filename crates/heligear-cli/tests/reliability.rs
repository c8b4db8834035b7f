//! A sweep's output folder under faults: SIGKILL and Ctrl-C midway and then
//! `--resume`, a changed config on resume, a full disk, a read-only folder, a
//! diverging case, the size limits, and the corpus of bad configs in
//! `tests/bad-configs/`.
//!
//! No assertion depends on timing: a sweep is interrupted once its
//! `summary.partial.csv` holds a given number of rows (the sweep is made long
//! enough, one worker, that the remaining cases take far longer than the
//! polling interval), and every comparison is byte for byte against an
//! uninterrupted run.
//!
//! I/O faults exit with code 1, at the start (an unwritable `--out`) as
//! well as midway: they are faults of the machine, not of the input, and the
//! same command works once there is room or permission. Bad input exits 2.
//!
//! The tests that need a filesystem of their own (a read-only or a tiny
//! tmpfs) mount one under a temporary folder; where `mount` is not allowed
//! (not root, no CAP_SYS_ADMIN) they print why and pass without checking.
#![cfg(unix)]

use std::collections::BTreeMap;
use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

fn heligear() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_heligear"));
    c.current_dir(root());
    c
}

fn run(args: &[String]) -> Output {
    heligear().args(args).output().expect("run heligear")
}

fn spawn(args: &[String]) -> Child {
    heligear()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start heligear")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

fn with(mut args: Vec<String>, more: &[&str]) -> Vec<String> {
    args.extend(more.iter().map(|s| s.to_string()));
    args
}

fn path_str(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

/// An I/O fault's report: exit code 1, the path named, no panic.
fn assert_io_fault(o: &Output, fragments: &[&str]) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    for f in fragments {
        assert!(err.contains(f), "expected {f:?} in: {err}");
    }
}

/// A list of `n` pitch-error scales, in TOML.
fn scales(n: usize, step: f64) -> String {
    let v: Vec<String> = (0..n).map(|i| format!("{}", i as f64 * step)).collect();
    format!("sweep.pitch_error.scale=[{}]", v.join(", "))
}

/// The cases of the interrupted sweeps.
const LONG_CASES: usize = 24;

/// A sweep long enough to interrupt midway: 24 cases on one worker, about a
/// million RK4 steps each, integrated four at a time, with small case files.
fn long_sweep() -> Vec<String> {
    strings(&[
        "sweep",
        "configs/baseline-lumped.toml",
        "--set",
        &scales(LONG_CASES, 0.5),
        "--set",
        "solver.transient_mesh_periods=4000",
        "--set",
        "solver.recorded_mesh_periods=32",
        "--set",
        "output.timeseries_mesh_periods=2",
        "--jobs",
        "1",
    ])
}

/// Short cases for the tests of plumbing, not of interruption.
fn quick(extra: &[&str]) -> Vec<String> {
    with(
        strings(&[
            "sweep",
            "configs/baseline-lumped.toml",
            "--set",
            "solver.transient_mesh_periods=20",
            "--set",
            "solver.recorded_mesh_periods=16",
        ]),
        extra,
    )
}

/// A fresh folder under the target directory for an uninterrupted
/// reference run (kept there for inspection, replaced on the next run).
fn reference_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("reliability-{name}"));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(d.parent().unwrap()).unwrap();
    d
}

/// Runs `args --out DIR` uninterrupted into a reference folder.
fn reference_run(name: &str, args: &[String], code: i32) -> PathBuf {
    let dir = reference_dir(name);
    let o = run(&with(args.to_vec(), &["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(code), "{}", text(&o.stderr));
    dir
}

/// The uninterrupted long sweep, run once for all the tests that need it.
fn long_reference() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| reference_run("long", &long_sweep(), 0))
}

/// Rows of a summary file that are whole (ending in a newline), header excluded.
fn whole_rows(file: &Path) -> Vec<String> {
    let Ok(t) = fs::read_to_string(file) else {
        return Vec::new();
    };
    t.split_inclusive('\n')
        .skip(1)
        .filter(|l| l.ends_with('\n'))
        .map(|l| l.to_string())
        .collect()
}

fn run_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
}

/// Polls (every millisecond) until `ready`; panics if the sweep ends first.
fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
    loop {
        if ready() {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the sweep ended ({status}) before {what}: it must be made longer");
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// SIGKILLs the sweep once `summary.partial.csv` holds `rows` whole rows (or,
/// for 0, once the folder and its run.json exist).
fn kill_at(args: &[String], dir: &Path, rows: usize) -> usize {
    let mut child = spawn(args);
    let partial = dir.join("summary.partial.csv");
    wait_until(&mut child, &format!("{rows} rows"), || {
        if rows == 0 {
            dir.join("run.json").exists() && partial.exists()
        } else {
            whole_rows(&partial).len() >= rows
        }
    });
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(
        status.signal(),
        Some(9),
        "the sweep was to be killed midway, but it ended: {status}"
    );
    whole_rows(&partial).len()
}

/// Every file under `dir` by relative path, with its bytes.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                let rel = p.strip_prefix(base).unwrap().to_string_lossy().into_owned();
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// What an interrupted folder must look like: not marked finished, no
/// final summary, and every case folder that reads as complete is complete
/// (the same bytes as the uninterrupted run's), as is every finished row.
fn assert_interrupted_folder(dir: &Path, reference: &Path) {
    assert_eq!(run_json(dir)["finished"], false);
    assert!(
        !dir.join("summary.csv").exists(),
        "summary.csv of an unfinished run"
    );
    let reference_rows = whole_rows(&reference.join("summary.csv"));
    for row in whole_rows(&dir.join("summary.partial.csv")) {
        assert!(
            reference_rows.contains(&row),
            "a finished row differs: {row}"
        );
        let case = row.split(',').next().unwrap();
        assert!(
            dir.join("cases").join(case).is_dir(),
            "{case} has a row but no case folder"
        );
    }
    let Ok(entries) = fs::read_dir(dir.join("cases")) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            assert!(name.ends_with(".tmp"), "{name}");
            continue;
        }
        assert_eq!(
            tree(&e.path()),
            tree(&reference.join("cases").join(&name)),
            "case folder {name} reads as complete but is not"
        );
    }
}

/// What a finished folder must hold: the uninterrupted run's files, byte for
/// byte, and nothing temporary.
fn assert_same_as_reference(dir: &Path, reference: &Path) {
    let ours = tree(dir);
    let theirs = tree(reference);
    for name in ["summary.csv", "analysis.csv"] {
        assert!(
            ours.get(name) == theirs.get(name),
            "{name} differs from the uninterrupted run's"
        );
    }
    let files = |t: &BTreeMap<String, Vec<u8>>| -> Vec<String> {
        t.keys().filter(|k| *k != "run.json").cloned().collect()
    };
    assert_eq!(files(&ours), files(&theirs));
    for (k, v) in &ours {
        if k != "run.json" {
            assert!(&theirs[k] == v, "{k} differs from the uninterrupted run's");
        }
    }
    assert_eq!(run_json(dir)["finished"], true);
}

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
    let o = run(&resume(&dir));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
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
    fs::write(dir.join(".run.json.tmp"), "{").unwrap();
    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("2 of 6 cases already finished"));
    assert_same_as_reference(&dir, &reference);
}

#[test]
fn ctrl_c_stops_after_the_cases_in_flight_exits_130_and_the_printed_command_resumes() {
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
            "interrupted: {rows} of {LONG_CASES} cases finished"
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

#[test]
fn continuation_sweep_resumed_midway_matches_the_uninterrupted_one() {
    // Each run starts from its neighbour's final state: a resumed chain must
    // continue from the state the last finished run ended in.
    let args = strings(&[
        "sweep",
        "configs/speed-sweep.toml",
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=16",
        "--set",
        "sweep.operating.speed_rpm=[1000, 2000, 3000, 4000, 5000]",
        "--summary-only",
    ]);
    let reference = reference_run("continuation", &args, 0);
    for keep in [1, 4, 7] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("c");
        fs::create_dir_all(&dir).unwrap();
        fs::copy(reference.join("run.json"), dir.join("run.json")).unwrap();
        // The first `keep` runs of the chain (up 1000..5000, then down) as a
        // kill leaves them: in run order, which is also key order here.
        for name in ["summary", "analysis", "final_states"] {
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
            "GB of memory",
        ),
        // 2^20 steps per period over 1e6 periods: beyond 1e12 RK4 steps.
        (
            vec![
                "solver.recorded_mesh_periods=1000000",
                "solver.steps_per_mesh_period=1048576",
            ],
            true,
            "RK4 steps (limit 1e12)",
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
        assert!(err.contains("far beyond the usual size"), "{err}");
        assert!(err.contains(fragment), "{err}");
        assert!(err.contains("--force"), "{err}");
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
    assert!(!dir.exists(), "nothing may be written");
}

// ---------------------------------------------------------------------------
// Filesystems of their own.

/// A mount made by a test, unmounted when dropped.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

fn mount(args: &[&str], target: &Path) -> Option<Mount> {
    fs::create_dir_all(target).unwrap();
    let o = Command::new("mount").args(args).arg(target).output();
    match o {
        Ok(o) if o.status.success() => Some(Mount(target.to_path_buf())),
        Ok(o) => {
            eprintln!(
                "skipped: cannot mount {args:?} on {} here: {}",
                target.display(),
                text(&o.stderr).trim()
            );
            None
        }
        Err(e) => {
            eprintln!("skipped: no mount command: {e}");
            None
        }
    }
}

fn remount(target: &Path, options: &str) {
    let o = Command::new("mount")
        .args(["-o", options])
        .arg(target)
        .output()
        .unwrap();
    assert!(o.status.success(), "remount: {}", text(&o.stderr));
}

#[test]
fn an_unwritable_folder_is_a_clear_error_naming_the_path() {
    let tmp = tempfile::tempdir().unwrap();
    let ro = tmp.path().join("ro");
    let Some(_m) = mount(&["-t", "tmpfs", "-o", "ro,size=64k", "tmpfs"], &ro) else {
        return;
    };
    // A new folder in it, and the (empty) mount point itself.
    let out = ro.join("out");
    let o = run(&quick(&["--out", &path_str(&out)]));
    assert_io_fault(
        &o,
        &[
            &format!("creating output folder {}", out.display()),
            "Read-only file system",
        ],
    );
    let o = run(&quick(&["--out", &path_str(&ro)]));
    assert_io_fault(
        &o,
        &[
            &format!("writing {}", ro.join("run.json").display()),
            "Read-only file system",
        ],
    );

    // A finished folder made read-only, then resumed: refused at the first
    // write, nothing changed.
    let dir = tmp.path().join("done");
    let args = quick(&["--summary-only"]);
    let o = run(&with(args.clone(), &["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let before = tree(&dir);
    let frozen = tmp.path().join("frozen");
    let Some(_b) = mount(&["--bind", dir.to_str().unwrap()], &frozen) else {
        return;
    };
    remount(&frozen, "remount,bind,ro");
    let o = run(&with(args, &["--resume", &path_str(&frozen)]));
    assert_io_fault(
        &o,
        &[&frozen.display().to_string(), "Read-only file system"],
    );
    assert!(tree(&dir) == before, "a failed resume changed the folder");
}

#[test]
fn a_full_disk_stops_with_the_path_keeps_the_finished_cases_and_resumes_when_there_is_room() {
    let tmp = tempfile::tempdir().unwrap();

    // 64 kB: not even one case's files fit.
    let tiny = tmp.path().join("tiny");
    let Some(_m) = mount(&["-t", "tmpfs", "-o", "size=64k", "tmpfs"], &tiny) else {
        return;
    };
    let out = tiny.join("out");
    let o = run(&quick(&["--out", &path_str(&out)]));
    assert_io_fault(
        &o,
        &[
            &format!("writing case files in {}", out.join("cases").display()),
            "No space left on device",
            "the sweep stopped after 0 of 7 cases",
            &format!("--resume {}", out.display()),
        ],
    );
    assert_eq!(run_json(&out)["finished"], false);
    assert!(whole_rows(&out.join("summary.partial.csv")).is_empty());
    assert_eq!(fs::read_dir(out.join("cases")).unwrap().count(), 0);

    // 3 MB: a few cases' files fit (about 0.9 MB each), the rest do not.
    let reference = reference_run("disk-cases", &quick(&[]), 0);
    let small = tmp.path().join("small");
    let Some(_m) = mount(&["-t", "tmpfs", "-o", "size=3m", "tmpfs"], &small) else {
        return;
    };
    let out = small.join("out");
    let args = quick(&[]);
    let o = run(&with(args.clone(), &["--out", &path_str(&out)]));
    assert_io_fault(&o, &[&out.display().to_string(), "No space left on device"]);
    let kept = whole_rows(&out.join("summary.partial.csv")).len();
    assert!(kept > 0 && kept < 7, "{kept}");
    assert!(text(&o.stderr).contains(&format!("stopped after {kept} of 7 cases")));
    assert_interrupted_folder(&out, &reference);
    remount(&small, "remount,size=64m");
    let o = run(&with(args, &["--resume", &path_str(&out)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_same_as_reference(&out, &reference);

    // Summary rows on a full disk (400 short cases, summary only): in the
    // middle of the run, and when the final summary.csv is written.
    let args = quick(&["--set", &scales(400, 0.01), "--summary-only"]);
    let reference = reference_run("disk-rows", &args, 0);
    for (size, fragments) in [
        ("256k", vec![".partial.csv", "the sweep stopped after"]),
        (
            "512k",
            vec![
                "summary.csv",
                "all 400 cases ran",
                "could not be marked finished",
            ],
        ),
    ] {
        let fs_dir = tmp.path().join(format!("rows-{size}"));
        let Some(_m) = mount(
            &["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"],
            &fs_dir,
        ) else {
            return;
        };
        let out = fs_dir.join("out");
        let o = run(&with(args.clone(), &["--out", &path_str(&out)]));
        let mut all = fragments.clone();
        all.extend(["No space left on device", "resume with: "]);
        assert_io_fault(&o, &all);
        assert_eq!(run_json(&out)["finished"], false);
        // No row glued to a cut one: every line of the partial files is whole
        // and one of the uninterrupted run's.
        for (name, full) in [("summary", "summary.csv"), ("analysis", "analysis.csv")] {
            let p = out.join(format!("{name}.partial.csv"));
            let f = if p.exists() { p } else { out.join(full) };
            let t = fs::read_to_string(&f).unwrap();
            assert!(
                t.is_empty() || t.ends_with('\n'),
                "{}: a cut row",
                f.display()
            );
            let reference_rows = whole_rows(&reference.join(full));
            for row in whole_rows(&f) {
                assert!(reference_rows.contains(&row), "{}: {row}", f.display());
            }
        }
        remount(&fs_dir, "remount,size=64m");
        let o = run(&with(args.clone(), &["--resume", &path_str(&out)]));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert_same_as_reference(&out, &reference);
    }
}

// ---------------------------------------------------------------------------
// The corpus of bad configs.

#[test]
fn every_bad_config_of_the_corpus_gives_its_one_line_message_exit_2_and_writes_nothing() {
    let corpus = root().join("tests/bad-configs");
    let mut names: Vec<String> = fs::read_dir(&corpus)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem()?.to_str().map(String::from))?
        })
        .collect();
    names.sort();
    assert!(names.len() >= 40, "{} bad configs", names.len());
    for name in &names {
        let expect = fs::read_to_string(corpus.join(format!("{name}.expect")))
            .unwrap_or_else(|e| panic!("{name}.expect: {e}"));
        let expected: Vec<&str> = expect.lines().filter(|l| !l.is_empty()).collect();
        assert!(!expected.is_empty(), "{name}.expect is empty");
        let file = format!("tests/bad-configs/{name}.toml");
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        for args in [
            strings(&["params", &file]),
            strings(&["sweep", &file, "--out", &path_str(&out)]),
        ] {
            let o = run(&args);
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
            assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o.stdout));
            assert!(!err.contains("panicked"), "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{args:?}: one line: {err}");
            assert!(
                err.starts_with(&format!("error: {file}")),
                "{args:?}: the message must start with the file name: {err}"
            );
            for e in &expected {
                assert!(err.contains(e), "{args:?}: expected {e:?} in: {err}");
            }
            assert!(!out.exists(), "{name}: nothing may be written");
        }
    }
    for e in fs::read_dir(&corpus).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("expect") {
            assert!(
                p.with_extension("toml").exists(),
                "{} has no config",
                p.display()
            );
        }
    }
}

#[test]
fn a_config_with_non_utf8_bytes_names_the_offset() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("latin1.toml");
    let mut bytes = fs::read(root().join("configs/baseline-lumped.toml")).unwrap();
    let at = bytes.len() / 2;
    bytes.insert(at, 0xff);
    fs::write(&cfg, bytes).unwrap();
    let o = run(&strings(&["params", &path_str(&cfg)]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {}: not UTF-8 text (invalid byte at offset {at})",
            cfg.display()
        )
    );
}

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
    // folder deleted; case-004: a duplicate appended later with other numbers.
    let field = |row: &str, k: usize, v: &str| {
        let mut f: Vec<&str> = row.trim_end().split(',').collect();
        f[k] = v;
        format!("{}\n", f.join(","))
    };
    rows[0] = field(&rows[0], 5, "GARBAGE");
    rows[1] = field(&rows[1], 5, "-1e999");
    rows[2] = field(&rows[2], 2, "99");
    fs::remove_dir_all(dir.join("cases").join("case-003")).unwrap();
    let duplicate = field(&rows[4], 5, "1e0");
    rows.push(duplicate);
    let mut partial = format!("{header}\n");
    partial.push_str(&rows.concat());
    fs::write(dir.join("summary.partial.csv"), partial).unwrap();
    fs::remove_file(dir.join("summary.csv")).unwrap();
    fs::rename(dir.join("analysis.csv"), dir.join("analysis.partial.csv")).unwrap();
    let mut meta = run_json(&dir);
    meta["finished"] = false.into();
    fs::write(dir.join("run.json"), meta.to_string()).unwrap();

    let o = run(&with(args, &["--resume", &path_str(&dir)]));
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("1 of 6 cases already finished") && err.contains("rows could not be kept"),
        "{err}"
    );
    for k in 0..5 {
        assert!(dir.join("cases").join(format!("case-00{k}")).is_dir());
    }
    assert_same_as_reference(&dir, &reference);
}
