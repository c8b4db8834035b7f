//! The corpus of bad configs in `tests/bad-configs/`: each gives its one-line
//! message naming the file, the key and the value, exits 2 and writes
//! nothing.
#![cfg(unix)]

mod support;

use std::fs;
use support::*;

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
        // A step count the step guard refuses is a run's refusal: `params`
        // shows the parameters with the guard's verdict instead.
        let step_guard =
            expect.contains("too few for RK4") && !expect.contains("more than the most allowed");
        if step_guard {
            let o = run(&strings(&["params", &file]));
            let shown = text(&o.stdout);
            assert_eq!(
                o.status.code(),
                Some(0),
                "params {name}: {}",
                text(&o.stderr)
            );
            assert!(shown.contains("a run refuses this step count: "), "{shown}");
            for e in expected
                .iter()
                .filter(|e| !e.starts_with("solver.") && !e.starts_with("got "))
            {
                assert!(
                    shown.contains(e),
                    "params {name}: expected {e:?} in: {shown}"
                );
            }
        }
        let commands = [
            strings(&["params", &file]),
            strings(&["sweep", &file, "--out", &path_str(&out)]),
        ];
        for args in commands.iter().skip(usize::from(step_guard)) {
            let o = run(args);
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
fn a_value_of_the_wrong_type_is_shown_once() {
    // Once "wrong type: string \"3000rpm\", expected a number, got \"3000rpm\"".
    let o = run(&strings(&[
        "params",
        "configs/baseline.toml",
        "--set",
        "operating.speed_rpm=\"3000rpm\"",
    ]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(
        err.trim_end(),
        "error: configs/baseline.toml: operating.speed_rpm: wrong type: expected a number, got \"3000rpm\""
    );
}

#[test]
fn overrides_paths_and_levels_are_judged_as_bad_input_with_their_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let cases: [(Vec<String>, &str); 5] = [
        // A list that does not close: a TOML error at its position, not a
        // string that runs one case.
        (
            strings(&["sweep", "configs/baseline.toml", "--set", "sweep.pitch_error.scale=[1,2"]),
            "sweep.pitch_error.scale: not a TOML value: invalid array, expected `]` at column 5 of `[1,2`",
        ),
        // --out naming a file: bad input in one line.
        (
            strings(&["simulate", "configs/baseline.toml", "--out", &path_str(&file)]),
            "the output path is a file, not a folder",
        ),
        // Negative and non-numbers reach heligear, which judges them.
        (
            strings(&["estimate", "configs/baseline.toml", "--measured-g", "-1"]),
            "--measured-g: a level is an amplitude in g, at least 0 and finite; got -1",
        ),
        (
            strings(&["estimate", "configs/baseline.toml", "--measured-g", "nan"]),
            "--measured-g: not a number (NaN)",
        ),
        (
            strings(&["estimate", "configs/baseline.toml", "--measured-g", "inf"]),
            "at least 0 and finite; got inf",
        ),
    ];
    for (args, fragment) in cases {
        let o = run(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(fragment), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
}

#[test]
fn an_image_format_given_as_the_data_format_says_where_it_goes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("png");
    let o = run(&strings(&[
        "simulate",
        "configs/baseline.toml",
        "--plot",
        "--format",
        "png",
        "--out",
        &path_str(&out),
    ]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("for PNG figures give --plot-format png"),
        "{err}"
    );
    assert!(!err.contains("--force"), "{err}");
    assert!(!out.exists());
    // Where it goes, it works.
    let o = run(&strings(&[
        "simulate",
        "configs/baseline.toml",
        "--plot-format",
        "png",
        "--out",
        &path_str(&out),
    ]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(out.join("plots").join("spectra.png").is_file());
}

#[test]
fn a_fifo_or_a_device_as_an_input_file_is_refused_at_once() {
    // Each would block (a FIFO nobody writes) or fill the memory
    // (/dev/zero) before the file could be judged.
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let base = fs::read_to_string(root().join("configs/measured-pitch.toml")).unwrap();
    let pitch = tmp.path().join("pitch-from-zero.toml");
    let pinion = base
        .lines()
        .find(|l| l.contains("_file") && l.contains(".csv"))
        .expect("the measured-pitch config names a CSV file");
    let key = pinion.split('=').next().unwrap().trim();
    let gear_file = root().join("configs/measured-pitch-gear.csv");
    fs::write(
        &pitch,
        base.replace(pinion, &format!("{key} = \"/dev/zero\""))
            .replace(
                "\"measured-pitch-gear.csv\"",
                &format!("{:?}", path_str(&gear_file)),
            ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    for (args, words) in [
        (strings(&["params", &path_str(&fifo)]), "not a regular file"),
        (strings(&["params", "/dev/zero"]), "not a regular file"),
        (
            strings(&["params", &path_str(&pitch)]),
            "not a regular file",
        ),
        (
            strings(&[
                "estimate",
                "configs/baseline.toml",
                "--measured-csv",
                "/dev/zero",
                "--out",
                &path_str(&out),
            ]),
            "not a regular file",
        ),
    ] {
        let o = run(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(words), "{args:?}: {err}");
    }
    assert!(!out.exists());
}

#[test]
fn confined_data_files_are_read_only_from_the_configs_folder_and_never_quoted() {
    // Issue 32 D25: a config names a file outside its folder. Local use
    // reads it, and the fault quotes its line; --confine-data-files (a
    // service running configs it did not write) refuses it unread, as it
    // refuses `..` and a link out of the folder, and quotes nothing of a
    // file in the folder either.
    let tmp = tempfile::tempdir().unwrap();
    let secret = tmp.path().join("secret.csv");
    fs::write(&secret, "tooth,deviation_um\n1,hunter2\n").unwrap();
    let folder = tmp.path().join("cfg");
    fs::create_dir(&folder).unwrap();
    fs::write(folder.join("own.csv"), "tooth,deviation_um\n1,swordfish\n").unwrap();
    std::os::unix::fs::symlink(&secret, folder.join("link.csv")).unwrap();
    fs::copy(
        root().join("configs/measured-pitch-gear.csv"),
        folder.join("measured-pitch-gear.csv"),
    )
    .unwrap();
    let base = fs::read_to_string(root().join("configs/measured-pitch.toml")).unwrap();
    let pinion = base
        .lines()
        .find(|l| l.contains("pinion_single_pitch_file"))
        .expect("the measured-pitch config names the pinion's file");
    let config = folder.join("c.toml");
    for name in [path_str(&secret), "../secret.csv".into(), "link.csv".into()] {
        let line = format!("pinion_single_pitch_file = {name:?}");
        fs::write(&config, base.replace(pinion, &line)).unwrap();
        let o = run(&strings(&["params", &path_str(&config)]));
        assert_eq!(o.status.code(), Some(2));
        assert!(text(&o.stderr).contains("hunter2"), "{}", text(&o.stderr));
        let o = run(&strings(&[
            "params",
            &path_str(&config),
            "--confine-data-files",
        ]));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(!err.contains("hunter2"), "{err}");
        assert!(err.contains("confined to the config's folder"), "{err}");
        assert!(err.contains("pinion_single_pitch_file"), "{err}");
    }
    let line = "pinion_single_pitch_file = \"own.csv\"";
    fs::write(&config, base.replace(pinion, line)).unwrap();
    let o = run(&strings(&[
        "params",
        &path_str(&config),
        "--confine-data-files",
    ]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("swordfish"), "{err}");
    assert!(
        err.contains("line 2, column 2: not a finite number"),
        "{err}"
    );
    // The config's own files are read as before.
    let o = run(&strings(&[
        "params",
        "configs/measured-pitch.toml",
        "--confine-data-files",
    ]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}
