//! A user's files in and beside a run folder are never removed or
//! overwritten: an empty output path is not a new folder, `--force` and
//! `--resume` remove only the temporaries heligear itself writes, and a
//! resume refuses a case folder that holds a file heligear did not write,
//! as `--force` does.
#![cfg(unix)]

mod support;

use std::fs;
use std::path::Path;
use support::*;

/// A user's three files under heligear's names, in `dir`.
fn users_files(dir: &Path) {
    fs::create_dir_all(dir.join("cases/case-000")).unwrap();
    fs::write(dir.join("summary.csv"), "my summary\n").unwrap();
    fs::write(dir.join("run.json"), "{\"mine\": true}\n").unwrap();
    fs::write(dir.join("cases/case-000/timeseries.csv"), "my series\n").unwrap();
}

#[test]
fn an_empty_output_directory_is_refused_and_the_users_files_stay() {
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path();
    users_files(work);
    let before = tree(work);
    let config = path_str(&root().join("configs/baseline-lumped.toml"));
    let base = strings(&[
        "sweep",
        &config,
        "--set",
        "solver.transient_mesh_periods=20",
        "--set",
        "solver.recorded_mesh_periods=16",
    ]);
    let cases = [
        (
            with(base.clone(), &["--set", "output.directory=\"\""]),
            "output.directory",
        ),
        (with(base.clone(), &["--out", ""]), "--out"),
        (with(base.clone(), &["--resume", ""]), "--resume"),
    ];
    for (args, key) in cases {
        let o = heligear().current_dir(work).args(&args).output().unwrap();
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains(key) && err.contains("empty"), "{key}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(tree(work), before, "{key}: the folder changed");
    }
    // `output.directory = "."` is the folder itself, which is not empty.
    let args = with(base, &["--set", "output.directory=\".\""]);
    let o = heligear().current_dir(work).args(&args).output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("the output folder is not empty"), "{err}");
    assert_eq!(tree(work), before);
}

#[test]
fn force_removes_only_the_temporaries_heligear_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let args = quick(&["--out", &path_str(&dir)]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // The user's: a note, a folder and a file under dotted .tmp names.
    fs::write(dir.join("notes.txt"), "mine").unwrap();
    fs::create_dir_all(dir.join(".backup.tmp")).unwrap();
    fs::write(dir.join(".backup.tmp/summary.csv"), "my backup").unwrap();
    fs::write(dir.join(".draft.tmp"), "my draft").unwrap();
    // heligear's: what an interrupted write of its own leaves.
    fs::write(dir.join(".summary.csv.tmp"), "case,sta").unwrap();
    fs::create_dir_all(dir.join("cases/.case-001.tmp")).unwrap();
    fs::write(dir.join("cases/.case-001.tmp/timeseries.csv"), "time_s,").unwrap();
    let o = run(&with(args, &["--force"]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(fs::read_to_string(dir.join("notes.txt")).unwrap(), "mine");
    assert_eq!(
        fs::read_to_string(dir.join(".backup.tmp/summary.csv")).unwrap(),
        "my backup"
    );
    assert_eq!(
        fs::read_to_string(dir.join(".draft.tmp")).unwrap(),
        "my draft"
    );
    assert!(!dir.join(".summary.csv.tmp").exists());
    assert!(!dir.join("cases/.case-001.tmp").exists());
    assert!(dir.join("summary.csv").is_file());
}

/// A finished quick sweep of 4 cases turned into an interrupted one whose
/// case-002 and case-003 are to be redone.
fn interrupted(dir: &Path) -> Vec<String> {
    let args = quick(&["--set", &scales(4, 1.0), "--out", &path_str(dir)]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for stem in ["summary", "analysis"] {
        let text = fs::read_to_string(dir.join(format!("{stem}.csv"))).unwrap();
        let kept: Vec<&str> = text.split_inclusive('\n').take(3).collect();
        fs::write(dir.join(format!("{stem}.partial.csv")), kept.concat()).unwrap();
        fs::remove_file(dir.join(format!("{stem}.csv"))).unwrap();
    }
    fs::remove_dir_all(dir.join("cases/case-003")).unwrap();
    mark_unfinished(dir);
    quick(&["--set", &scales(4, 1.0), "--resume", &path_str(dir)])
}

#[test]
fn resume_removes_only_the_temporaries_heligear_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let resume = interrupted(&dir);
    fs::create_dir_all(dir.join(".mydata.tmp")).unwrap();
    fs::write(dir.join(".mydata.tmp/data.csv"), "my data").unwrap();
    fs::write(dir.join(".draft.tmp"), "my draft").unwrap();
    fs::write(dir.join(".analysis.partial.csv.tmp"), "case,").unwrap();
    fs::create_dir_all(dir.join("cases/.case-003.tmp")).unwrap();
    fs::write(dir.join("cases/.case-003.tmp/spectrum.csv"), "freq").unwrap();
    let o = run(&resume);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("2 of 4 cases already finished"), "{err}");
    assert_eq!(
        fs::read_to_string(dir.join(".mydata.tmp/data.csv")).unwrap(),
        "my data"
    );
    assert_eq!(
        fs::read_to_string(dir.join(".draft.tmp")).unwrap(),
        "my draft"
    );
    assert!(!dir.join(".analysis.partial.csv.tmp").exists());
    assert!(!dir.join("cases/.case-003.tmp").exists());
    assert!(dir.join("cases/case-003/timeseries.csv").is_file());
}

#[test]
fn resume_refuses_a_case_folder_holding_a_users_file_and_changes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    // In the folder of a case to be redone, of a finished case, and in a
    // folder under a dotted .tmp name in cases/.
    for (k, place) in ["case-003", "case-001", ".keep.tmp"].iter().enumerate() {
        let dir = tmp.path().join(format!("run-{k}"));
        let resume = interrupted(&dir);
        let note = dir.join("cases").join(place).join("notes.txt");
        fs::create_dir_all(note.parent().unwrap()).unwrap();
        fs::write(&note, "mine").unwrap();
        let before = tree(&dir);
        let o = run(&resume);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{place}: {err}");
        assert!(
            err.contains("files heligear did not write") && err.contains(place),
            "{place}: {err}"
        );
        assert_eq!(fs::read_to_string(&note).unwrap(), "mine");
        assert_eq!(tree(&dir), before, "{place}: the folder changed");
        // Moved away, the resume goes on.
        fs::remove_file(&note).unwrap();
        if place.starts_with('.') || *place == "case-003" {
            fs::remove_dir(note.parent().unwrap()).unwrap();
        }
        let o = run(&resume);
        assert_eq!(o.status.code(), Some(0), "{place}: {}", text(&o.stderr));
    }
}
