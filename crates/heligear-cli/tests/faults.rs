//! Faults of the machine: an unwritable output folder and a full disk. I/O
//! faults exit with code 1, at the start (an unwritable `--out`) as well as
//! midway: they are faults of the machine, not of the input, and the same
//! command works once there is room or permission.
//!
//! The tests need a filesystem of their own (a read-only or a tiny tmpfs)
//! and mount one under a temporary folder; where `mount` is not allowed (not
//! root, no CAP_SYS_ADMIN) they print why and pass without checking.
#![cfg(unix)]

mod support;

use std::fs;
use support::*;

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
            // The first write: the folder lock.
            &format!("locking {}", ro.join(".heligear.lock").display()),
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
            "768k",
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
