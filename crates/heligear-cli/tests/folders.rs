//! Run folders that cannot be mixed: the folder lock (a second run into a
//! folder in use is refused with the holder's PID; a killed holder leaves
//! no stale lock), and bounded thread requests.
#![cfg(unix)]

mod support;

use std::fs;
use std::path::Path;
use support::*;

#[test]
fn a_second_run_into_a_folder_in_use_is_refused_with_the_holders_pid() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mix");
    let args = with(long_sweep(), &["--out", &path_str(&dir)]);
    let mut a = spawn(&args);
    let partial = dir.join("summary.partial.csv");
    wait_until(&mut a, "the first row", || !whole_rows(&partial).is_empty());
    // B, with --force as the attack did, and a resume: both refused, and
    // A's folder is untouched by them.
    let before = fs::read(dir.join("run.json")).unwrap();
    let d = path_str(&dir);
    for extra in [vec!["--out", &d, "--force"], vec!["--resume", &d]] {
        let o = run(&with(long_sweep(), &extra));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("in use by heligear process")
                && err.contains(&a.id().to_string())
                && err.contains(".heligear.lock"),
            "{err}"
        );
    }
    assert_eq!(fs::read(dir.join("run.json")).unwrap(), before);
    assert!(dir.join(".heligear.lock").exists());
    // A killed holder leaves its lock file, but not its lock.
    a.kill().unwrap();
    a.wait().unwrap();
    assert!(dir.join(".heligear.lock").exists());
    let o = run(&with(long_sweep(), &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // Done, the run removed its lock file.
    assert!(!dir.join(".heligear.lock").exists());
    assert_eq!(run_json(&dir)["finished"], true);
}

#[test]
fn plot_takes_the_folder_lock_too() {
    // A finished folder whose lock another process holds (here the test,
    // through the same OS lock on .heligear.lock): `plot` is refused with
    // the holder's PID and writes nothing; once the lock is let go it plots,
    // and removes the lock file when done.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plotted");
    let o = run(&quick(&["--out", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let lock_path = dir.join(".heligear.lock");
    let mut held = fs::File::create(&lock_path).unwrap();
    held.lock().unwrap();
    std::io::Write::write_all(&mut held, std::process::id().to_string().as_bytes()).unwrap();
    let plot = strings(&["plot", &path_str(&dir)]);
    let o = run(&plot);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "in use by heligear process {}",
            std::process::id()
        )),
        "{err}"
    );
    assert!(!dir.join("plots").exists());
    drop(held);
    let o = run(&plot);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.join("plots").is_dir());
    assert!(!lock_path.exists());
}

#[test]
fn thread_requests_far_beyond_the_cores_are_bounded_with_a_note() {
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    let o = run(&with(quick(&["--out", &path_str(&reference)]), &[]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for jobs in ["18446744073709551615", "1000000", "0"] {
        let dir = tmp.path().join(format!("jobs-{jobs}"));
        let o = run(&quick(&["--jobs", jobs, "--out", &path_str(&dir)]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "--jobs {jobs}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        if jobs == "0" {
            assert!(!err.contains("threads asked for"), "{err}");
        } else {
            assert!(
                err.contains(&format!("{jobs} threads asked for on")),
                "{err}"
            );
        }
        assert_eq!(
            fs::read(dir.join("summary.csv")).unwrap(),
            fs::read(reference.join("summary.csv")).unwrap(),
            "--jobs {jobs}"
        );
        let threads = run_json(&dir)["threads"].as_u64().unwrap() as usize;
        let cores = std::thread::available_parallelism().unwrap().get();
        assert!(threads <= 4 * cores, "--jobs {jobs}: {threads} threads");
    }
}

/// Sends `signal` (a name for the shell's kill builtin) to `pid`.
fn send(signal: &str, pid: u32) {
    assert!(std::process::Command::new("sh")
        .args(["-c", &format!("kill -{signal} {pid}")])
        .status()
        .unwrap()
        .success());
}

#[test]
fn sigterm_and_sighup_stop_a_sweep_as_ctrl_c_does_with_their_exit_codes() {
    let reference = long_reference();
    for (signal, code) in [("TERM", 143), ("HUP", 129)] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(signal);
        let mut child = spawn(&with(long_sweep(), &["--out", &path_str(&dir)]));
        let partial = dir.join("summary.partial.csv");
        wait_until(&mut child, "2 rows", || whole_rows(&partial).len() >= 2);
        send(signal, child.id());
        let out = child.wait_with_output().unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "SIG{signal}: {err}");
        let rows = whole_rows(&partial).len();
        assert!(rows < LONG_CASES, "SIG{signal} did not stop the sweep");
        assert!(
            err.contains(&format!(
                "interrupted by SIG{signal}: {rows} of {LONG_CASES} cases finished"
            )) && err.contains("resume with: "),
            "{err}"
        );
        assert_eq!(run_json(&dir)["finished"], false);
        assert_interrupted_folder(&dir, reference);
        let o = run(&with(long_sweep(), &["--resume", &path_str(&dir)]));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert_same_as_reference(&dir, reference);
    }
}

#[test]
fn a_signal_ignored_at_the_start_stays_ignored_as_under_nohup() {
    // `nohup` starts a run with SIGHUP ignored, and a shell starts its
    // background jobs with SIGINT ignored: the sweep must go on through
    // that signal, and still stop on SIGTERM.
    for ignored in ["HUP", "INT"] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(ignored);
        let mut child = spawn_ignoring(ignored, &with(long_sweep(), &["--out", &path_str(&dir)]));
        let partial = dir.join("summary.partial.csv");
        wait_until(&mut child, "2 rows", || whole_rows(&partial).len() >= 2);
        send(ignored, child.id());
        let after = whole_rows(&partial).len();
        wait_until(&mut child, "a row after the ignored signal", || {
            whole_rows(&partial).len() > after
        });
        send("TERM", child.id());
        let out = child.wait_with_output().unwrap();
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(143), "SIG{ignored} ignored: {err}");
        assert!(err.contains("interrupted by SIGTERM"), "{err}");
        assert!(!err.contains(&format!("SIG{ignored}")), "{err}");
    }
}

#[test]
fn an_interrupt_during_one_long_case_stops_it_instead_of_waiting_for_it() {
    // One case of 40 million RK4 steps: the signal comes once it has
    // started, and the run must end interrupted with the case not
    // finished. Before the kernel read the stop request, the case ran to
    // its end and the run exited 0 with its results.
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("long");
    let mut child = spawn(&strings(&[
        "simulate",
        "configs/baseline-lumped.toml",
        "--set",
        "solver.transient_mesh_periods=160000",
        "--set",
        "solver.recorded_mesh_periods=16",
        "--summary-only",
        "--out",
        &path_str(&dir),
    ]));
    wait_until(&mut child, "the case started", || {
        dir.join("summary.partial.csv").exists()
    });
    send("INT", child.id());
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted by SIGINT: 0 of 1 cases finished"),
        "{err}"
    );
    assert!(whole_rows(&dir.join("summary.partial.csv")).is_empty());
    assert_eq!(run_json(&dir)["finished"], false);
}

#[test]
fn force_replaces_only_heligears_files_and_refuses_beside_a_users() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let args = quick(&["--out", &path_str(&dir)]);
    let o = run(&with(args.clone(), &["--plot"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.join("plots").is_dir());
    // heligear's own files, plots included, are replaced.
    let o = run(&with(args.clone(), &["--force", "--plot"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let before = tree(&dir);
    // A user's files where heligear writes: refused, nothing removed.
    for (path, what) in [
        ("cases/mine/measurement.csv", "measured"),
        ("plots/my_hand_drawn.svg", "<svg/>"),
        ("report.md", "# my notes"),
    ] {
        let p = dir.join(path);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(&p, what).unwrap();
        let o = run(&with(args.clone(), &["--force"]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{path}: {err}");
        // A foreign folder in cases/ is named as a whole.
        let named = path.strip_suffix("/measurement.csv").unwrap_or(path);
        assert!(
            err.contains("files heligear did not write") && err.contains(named),
            "{path}: {err}"
        );
        assert_eq!(fs::read_to_string(&p).unwrap(), what);
        fs::remove_file(&p).unwrap();
        if path.starts_with("cases/mine") {
            fs::remove_dir(p.parent().unwrap()).unwrap();
        }
        assert_eq!(tree(&dir), before, "{path}");
    }
    // A user's file beside heligear's, in no place heligear writes, stays.
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    let o = run(&with(args, &["--force"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    // The plots of the earlier run went with it.
    assert!(!dir.join("plots").exists());
}

/// The continuation of configs/speed-sweep.toml on one thread, summary
/// only, with records long enough that the bisection of its steep steps
/// (some 50 cases after the sweep) lasts seconds.
fn refined_sweep() -> Vec<String> {
    strings(&[
        "sweep",
        "configs/speed-sweep.toml",
        "--summary-only",
        "-j",
        "1",
        "--set",
        "solver.transient_mesh_periods=3000",
        "--set",
        "solver.recorded_mesh_periods=16",
    ])
}

fn refined_sweep_into(dir: &Path) -> Vec<String> {
    with(refined_sweep(), &["--out", &path_str(dir)])
}

#[test]
fn an_interrupt_during_the_bisection_leaves_the_run_unfinished_and_resumable() {
    use std::io::BufRead;
    let tmp = tempfile::tempdir().unwrap();
    let reference = tmp.path().join("reference");
    let o = run(&refined_sweep_into(&reference));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("steep steps bisected"),
        "{}",
        text(&o.stdout)
    );

    let dir = tmp.path().join("interrupted");
    let mut command = heligear();
    default_signals(&mut command);
    let mut child = command
        .args(refined_sweep_into(&dir))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // "results in" is printed once every case has finished, just before
    // the steep steps are bisected.
    let mut lines = std::io::BufReader::new(child.stdout.take().unwrap()).lines();
    let mut seen = String::new();
    for line in lines.by_ref() {
        let line = line.unwrap();
        seen.push_str(&line);
        seen.push('\n');
        if line.contains("results in") {
            break;
        }
    }
    assert!(seen.contains("results in"), "{seen}");
    send("INT", child.id());
    let rest: Vec<String> = lines.map(|l| l.unwrap()).collect();
    let out = child.wait_with_output().unwrap();
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{seen}{rest:?}\n{err}");
    assert!(
        err.contains("interrupted by SIGINT while the steep steps were bisected")
            && err.contains("resume with: "),
        "{err}"
    );
    assert_eq!(run_json(&dir)["finished"], false);
    assert!(!dir.join("jumps.csv").exists());
    assert!(!dir.join("hysteresis.csv").exists());

    let o = run(&with(refined_sweep(), &["--resume", &path_str(&dir)]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(run_json(&dir)["finished"], true);
    for f in ["summary.csv", "jumps.csv", "hysteresis.csv"] {
        assert_eq!(
            fs::read(dir.join(f)).unwrap(),
            fs::read(reference.join(f)).unwrap(),
            "{f}"
        );
    }
}
