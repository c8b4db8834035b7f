//! What the fault tests share: running the binary, the sweeps they
//! interrupt, and comparing folders with an uninterrupted run's.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The binary, started from the repository's root.
pub fn heligear() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_heligear"));
    c.current_dir(root());
    c
}

/// Resets SIGINT, SIGTERM and SIGHUP to their defaults in `c`'s child,
/// whatever the test runner was started with: a runner under `nohup`, or a
/// background job of a script, passes them on ignored, and heligear keeps
/// an ignored signal ignored. (The child is then forked, not spawned, and
/// its peak resident set counts the runner's pages: not for the memory
/// tests.)
pub fn default_signals(c: &mut Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: signal(2) is async-signal-safe, as pre_exec requires.
    unsafe {
        c.pre_exec(|| {
            for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
                libc::signal(s, libc::SIG_DFL);
            }
            Ok(())
        });
    }
}

/// The binary with `args`, started through `sh` with `signal` (a name for
/// the shell's `trap`, such as `HUP`) ignored, as `nohup` starts it.
pub fn spawn_ignoring(signal: &str, args: &[String]) -> Child {
    let mut c = Command::new("sh");
    c.current_dir(root())
        .arg("-c")
        .arg(format!("trap '' {signal}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_heligear"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    default_signals(&mut c);
    c.spawn().expect("start heligear through sh")
}

pub fn run(args: &[String]) -> Output {
    heligear().args(args).output().expect("run heligear")
}

/// The binary with `args` in the background, its signals at their
/// defaults ([`default_signals`]), for the tests that interrupt it.
pub fn spawn(args: &[String]) -> Child {
    let mut c = heligear();
    default_signals(&mut c);
    c.args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start heligear")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

pub fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

pub fn with(mut args: Vec<String>, more: &[&str]) -> Vec<String> {
    args.extend(more.iter().map(|s| s.to_string()));
    args
}

pub fn path_str(p: &Path) -> String {
    p.to_str().unwrap().to_string()
}

/// An I/O fault's report: exit code 1, the path named, no panic.
pub fn assert_io_fault(o: &Output, fragments: &[&str]) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.starts_with("error: "), "{err}");
    for f in fragments {
        assert!(err.contains(f), "expected {f:?} in: {err}");
    }
}

/// A list of `n` pitch-error scales, in TOML.
pub fn scales(n: usize, step: f64) -> String {
    let v: Vec<String> = (0..n).map(|i| format!("{}", i as f64 * step)).collect();
    format!("sweep.pitch_error.scale=[{}]", v.join(", "))
}

/// The cases of the interrupted sweeps.
pub const LONG_CASES: usize = 24;

/// A sweep long enough to interrupt midway: 24 cases on one worker, about a
/// million RK4 steps each, integrated four at a time, with small case files.
pub fn long_sweep() -> Vec<String> {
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
pub fn quick(extra: &[&str]) -> Vec<String> {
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
pub fn reference_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("reliability-{name}"));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(d.parent().unwrap()).unwrap();
    d
}

/// Runs `args --out DIR` uninterrupted into a reference folder.
pub fn reference_run(name: &str, args: &[String], code: i32) -> PathBuf {
    let dir = reference_dir(name);
    let o = run(&with(args.to_vec(), &["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(code), "{}", text(&o.stderr));
    dir
}

/// The uninterrupted long sweep, run once for all the tests that need it.
pub fn long_reference() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| reference_run("long", &long_sweep(), 0))
}

/// Rows of a summary file that are whole (ending in a newline), header excluded.
pub fn whole_rows(file: &Path) -> Vec<String> {
    let Ok(t) = fs::read_to_string(file) else {
        return Vec::new();
    };
    t.split_inclusive('\n')
        .skip(1)
        .filter(|l| l.ends_with('\n'))
        .map(|l| l.to_string())
        .collect()
}

/// Marks a finished folder's run.json unfinished, as an interruption
/// leaves it.
pub fn mark_unfinished(dir: &Path) {
    let mut meta = run_json(dir);
    meta["finished"] = false.into();
    fs::write(dir.join("run.json"), meta.to_string()).unwrap();
}

pub fn run_json(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
}

/// Polls (every millisecond) until `ready`; panics if the sweep ends first.
pub fn wait_until(child: &mut Child, what: &str, ready: impl Fn() -> bool) {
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
pub fn kill_at(args: &[String], dir: &Path, rows: usize) -> usize {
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
pub fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        let Ok(entries) = fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if e.file_name() == ".heligear.lock" {
                // The folder lock: held (and removed) by each run.
                continue;
            }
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
pub fn assert_interrupted_folder(dir: &Path, reference: &Path) {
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
pub fn assert_same_as_reference(dir: &Path, reference: &Path) {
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

/// A mount made by a test, unmounted when dropped.
pub struct Mount(pub PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.0).status();
    }
}

pub fn mount(args: &[&str], target: &Path) -> Option<Mount> {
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

pub fn remount(target: &Path, options: &str) {
    let o = Command::new("mount")
        .args(["-o", options])
        .arg(target)
        .output()
        .unwrap();
    assert!(o.status.success(), "remount: {}", text(&o.stderr));
}
