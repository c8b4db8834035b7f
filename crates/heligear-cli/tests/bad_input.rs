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
