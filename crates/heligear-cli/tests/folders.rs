//! Run folders that cannot be mixed: the folder lock (a second run into a
//! folder in use is refused with the holder's PID; a killed holder leaves
//! no stale lock), and bounded thread requests.
#![cfg(unix)]

mod support;

use std::fs;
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
    for extra in [
        vec!["--out", path_str(&dir).leak() as &str, "--force"],
        vec!["--resume", path_str(&dir).leak() as &str],
    ] {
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
