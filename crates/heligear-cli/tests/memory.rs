//! Memory stays bounded whatever the case count: a 10,000-case
//! summary-only sweep written as Parquet, measured as the child process's
//! peak resident set (`wait4`). The memory estimate in `run.json`, which the
//! run is checked against before it starts, is within 10 % of the measured
//! peak for short and long records, batches on one and two threads, a
//! continuation, the 10,000-case sweep and a full-output Parquet sweep
//! (whose datasets' footers are formed at the end).
//!
//! The bound, 200 MB, is the study itself (each case's parameters, its
//! report and its summary row, planned before the first case runs: 130 MB
//! measured for these 10,000 cases in the debug build the tests run, about
//! 12 kB per case) with room for the allocator's slack. No case's record is
//! kept, so it does not depend on the number of steps, and the cases here
//! integrate one mesh period.
#![cfg(all(target_os = "linux", target_env = "gnu"))]

mod support;

use std::process::Stdio;
use support::*;

const BOUND_BYTES: i64 = 200 << 20;

/// Runs heligear with `args`, its stderr into `log`; its exit code, peak
/// resident set in bytes and stderr.
// The child is reaped by wait4, which std's Child does not know of.
#[allow(clippy::zombie_processes)]
fn peak_memory(args: &[String], log: &std::path::Path) -> (i32, i64, String) {
    let child = heligear()
        .args(args)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).unwrap())
        .spawn()
        .expect("start heligear");
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: a zeroed rusage is a valid value for wait4 to fill in.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: waits for our own child, with valid pointers to locals.
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
    let err = std::fs::read_to_string(log).unwrap_or_default();
    let code = if libc::WIFEXITED(status) {
        libc::WEXITSTATUS(status)
    } else {
        -1
    };
    // ru_maxrss is in kilobytes on Linux.
    (code, usage.ru_maxrss * 1024, err)
}

#[test]
fn a_10000_case_summary_only_parquet_sweep_stays_within_its_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("big");
    let scales: Vec<String> = (0..100).map(|i| format!("{}", i as f64 * 0.1)).collect();
    let speeds: Vec<String> = (0..100).map(|i| format!("{}", 1000 + 10 * i)).collect();
    let args = strings(&[
        "sweep",
        "configs/baseline.toml",
        "--format",
        "parquet",
        "--summary-only",
        "--set",
        &format!("sweep.pitch_error.scale=[{}]", scales.join(",")),
        "--set",
        &format!("sweep.operating.speed_rpm=[{}]", speeds.join(",")),
        "--set",
        "solver.transient_mesh_periods=0",
        "--set",
        "solver.recorded_mesh_periods=1",
        "--out",
        &path_str(&out),
    ]);
    let (code, peak, err) = peak_memory(&args, &tmp.path().join("stderr.txt"));
    assert_eq!(code, 0, "{err}");
    let rows = std::fs::read_to_string(out.join("summary.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 10_001);
    assert!(out.join("summary.parquet").is_file());
    eprintln!("peak resident set: {:.1} MB", peak as f64 / 1e6);
    assert_estimate_within_10_percent(&out, "10,000 summary-only cases");
    assert!(
        peak <= BOUND_BYTES,
        "peak resident set {:.1} MB above the bound of {:.1} MB",
        peak as f64 / 1e6,
        BOUND_BYTES as f64 / 1e6
    );
}

#[test]
fn the_footers_of_a_full_output_parquet_sweep_are_in_the_estimate() {
    // 3000 short runs with their case files as Parquet: the datasets'
    // footers, formed once every run is in, hold about 26 kB a run (28
    // `timeseries` column chunks), more than the run itself holds here.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("footers");
    let scales: Vec<String> = (0..3000).map(|i| format!("{}", i as f64 * 0.001)).collect();
    let args = strings(&[
        "sweep",
        "configs/baseline.toml",
        "--format",
        "parquet",
        "--set",
        &format!("sweep.pitch_error.scale=[{}]", scales.join(",")),
        "--set",
        "solver.transient_mesh_periods=4",
        "--set",
        "solver.recorded_mesh_periods=16",
        "--set",
        "output.timeseries_mesh_periods=4",
        "--out",
        &path_str(&out),
    ]);
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(out.join("timeseries.parquet").is_file());
    assert_estimate_within_10_percent(&out, "3000 full-output runs as Parquet");
}

#[test]
fn a_sweep_of_more_cases_than_a_study_holds_is_estimated_and_bounded() {
    // 10,100 cases: more than HOLD_CASES, so the study makes each case when
    // it runs it and keeps 28 bytes of it besides its summary row (103 MB
    // measured in the test build, against 135 MB for 10,000 held cases).
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("unheld");
    let scales: Vec<String> = (0..101).map(|i| format!("{}", i as f64 * 0.1)).collect();
    let speeds: Vec<String> = (0..100).map(|i| format!("{}", 1000 + 10 * i)).collect();
    let args = strings(&[
        "sweep",
        "configs/baseline.toml",
        "--format",
        "parquet",
        "--summary-only",
        "--set",
        &format!("sweep.pitch_error.scale=[{}]", scales.join(",")),
        "--set",
        &format!("sweep.operating.speed_rpm=[{}]", speeds.join(",")),
        "--set",
        "solver.transient_mesh_periods=0",
        "--set",
        "solver.recorded_mesh_periods=1",
        "--out",
        &path_str(&out),
    ]);
    let (code, peak, err) = peak_memory(&args, &tmp.path().join("stderr.txt"));
    assert_eq!(code, 0, "{err}");
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 10_101);
    assert!(summary
        .lines()
        .last()
        .unwrap()
        .starts_with("case-10099,ok,"));
    assert_estimate_within_10_percent(&out, "10,100 unheld summary-only cases");
    assert!(
        peak <= BOUND_BYTES,
        "peak resident set {:.1} MB",
        peak as f64 / 1e6
    );
}

#[test]
fn planning_50000_samples_stays_within_48_mb() {
    // Validation streams through the samples a block at a time: the plan
    // of 50,000 samples peaks at the process's own 11 MB, one block and
    // 28 bytes a sample (16 MB measured for 100,000 in a release build),
    // where holding every case took 3.6 kB a sample (180 MB here).
    let tmp = tempfile::tempdir().unwrap();
    let args = strings(&[
        "params",
        "configs/monte-carlo.toml",
        "--set",
        "monte_carlo.samples=50000",
    ]);
    let (code, peak, err) = peak_memory(&args, &tmp.path().join("stderr.txt"));
    assert_eq!(code, 0, "{err}");
    eprintln!("planning 50,000 samples: peak {:.1} MB", peak as f64 / 1e6);
    assert!(
        peak <= 48 << 20,
        "planning 50,000 samples peaked at {:.1} MB, above 48 MB",
        peak as f64 / 1e6
    );
}

/// The run's estimate of its peak memory against its measured peak, both
/// in its run.json. The peak is the process's own high-water mark
/// (`VmHWM`): `wait4`'s `ru_maxrss` would count the test process, from
/// which the child was spawned, for the small runs.
fn assert_estimate_within_10_percent(out: &std::path::Path, what: &str) {
    let meta = run_json(out);
    let estimate = meta["memory"]["estimated_peak_bytes"].as_f64().unwrap();
    let peak = meta["memory"]["measured_peak_bytes"].as_f64().unwrap();
    let ratio = estimate / peak;
    eprintln!(
        "{what}: estimated {:.1} MB, measured {:.1} MB, ratio {ratio:.3}",
        estimate / 1e6,
        peak / 1e6
    );
    assert!(
        (0.9..=1.1).contains(&ratio),
        "{what}: estimated {:.1} MB against a measured peak of {:.1} MB",
        estimate / 1e6,
        peak / 1e6
    );
}

#[test]
fn the_memory_estimate_is_within_10_percent_of_the_measured_peak() {
    // Full records (case files on): one short and one long record (128 and
    // 8000 mesh periods of 256 steps: 15 MB and 290 MB), 16 cases in
    // batches on one and on two threads (up to 16 records alive at once),
    // and a continuation along speed with `auto` steps (a record length per
    // speed, one run at a time).
    let tmp = tempfile::tempdir().unwrap();
    let sweep16 = "sweep.pitch_error.scale=[0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15]";
    let runs: [(&str, Vec<&str>); 5] = [
        (
            "128 mesh periods",
            vec!["simulate", "configs/baseline.toml"],
        ),
        (
            "8000 mesh periods",
            vec![
                "simulate",
                "configs/baseline.toml",
                "--set",
                "solver.recorded_mesh_periods=8000",
            ],
        ),
        (
            "16 cases on 1 thread",
            vec![
                "sweep",
                "configs/baseline.toml",
                "--set",
                sweep16,
                "--set",
                "solver.recorded_mesh_periods=1000",
                "--jobs",
                "1",
            ],
        ),
        (
            "16 cases on 2 threads",
            vec![
                "sweep",
                "configs/baseline.toml",
                "--set",
                sweep16,
                "--set",
                "solver.recorded_mesh_periods=1000",
                "--jobs",
                "2",
            ],
        ),
        (
            "continuation along speed",
            vec![
                "sweep",
                "configs/speed-sweep.toml",
                "--set",
                "solver.recorded_mesh_periods=1000",
            ],
        ),
    ];
    for (k, (what, args)) in runs.iter().enumerate() {
        let out = tmp.path().join(format!("run-{k}"));
        let mut args = strings(args);
        args.extend(strings(&["--out", &path_str(&out)]));
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{what}: {}", text(&o.stderr));
        assert_estimate_within_10_percent(&out, what);
    }
}

#[test]
fn the_memory_limit_is_what_the_process_can_get() {
    // Under an address-space limit of about 1 GB (`ulimit -v`), a record of
    // 40,000 mesh periods (1.4 GB at its peak) is refused before it starts,
    // naming the limit, where the fixed 16 GB limit once let it abort in
    // its allocation; a 128-period run still goes through under it.
    let tmp = tempfile::tempdir().unwrap();
    let limited = |set: &str, out: &str| {
        let o = under_address_limit(&format!(
            "simulate configs/baseline.toml --set {set} --out '{}'",
            tmp.path().join(out).display()
        ));
        (o.status.code(), text(&o.stderr))
    };
    let (code, err) = limited("solver.recorded_mesh_periods=40000", "big");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("GB of memory at its peak")
            && err.contains("address-space limit (ulimit -v)")
            && err.contains("--summary-only"),
        "{err}"
    );
    assert!(!tmp.path().join("big").exists(), "nothing may be written");
    let (code, err) = limited("solver.recorded_mesh_periods=128", "small");
    assert_eq!(code, Some(0), "{err}");
}

/// baseline.toml as a pair of `zp`/`zg` teeth of module 1 mm with the
/// random per-tooth deviations of an ISO 1328-1 class 6 gear, whose
/// hunting-tooth cycle is `lcm(zp, zg)` mesh periods.
fn per_tooth(zp: usize, zg: usize, steps: usize) -> Vec<String> {
    strings(&[
        "configs/baseline.toml",
        "--set",
        "geometry.normal_module_mm=1",
        "--set",
        &format!("pinion.teeth={zp}"),
        "--set",
        &format!("gear.teeth={zg}"),
        "--set",
        "pitch_error.random={ class = 6, seed = 1 }",
        "--set",
        "solver.transient_mesh_periods=0",
        "--set",
        &format!("solver.steps_per_mesh_period={steps}"),
    ])
}

#[test]
fn the_memory_estimate_counts_the_tables_of_a_long_hunting_tooth_cycle() {
    // 331/337 teeth: a cycle of 111,547 mesh periods, over which each lane's
    // excitation and the kernel hold the tooth pairs' errors, and the record
    // is folded over a pinion and a gear revolution (331 and 337 mesh
    // periods of 256 steps per channel). The estimate once counted one mesh
    // period of folds and no tables: 11 MB against some 60 MB.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("one");
    let mut args = strings(&["simulate"]);
    args.extend(per_tooth(331, 337, 256));
    args.extend(strings(&["--summary-only", "--out", &path_str(&out)]));
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_estimate_within_10_percent(&out, "331/337 teeth, one case, summary only");
}

#[test]
fn a_cycle_too_long_for_the_memory_is_refused_and_with_force_fails_its_case() {
    // 997/991 teeth (ISO 1328-1 goes to 1000) at 8192 steps per mesh
    // period: a cycle of 988,027 mesh periods, and folds over 997 and 991
    // mesh periods whose tables need some 2.4 GB. Under an address-space
    // limit of about 1 GB the run is refused before it starts, and with
    // --force the case fails with the bytes its tables needed, instead of
    // aborting the process.
    let tmp = tempfile::tempdir().unwrap();
    let limited = |force: bool, out: &str| {
        let args: Vec<String> = per_tooth(997, 991, 8192)
            .iter()
            .map(|a| format!("'{a}'"))
            .collect();
        let o = under_address_limit(&format!(
            "simulate {} --summary-only {} --out '{}'",
            args.join(" "),
            if force { "--force" } else { "" },
            tmp.path().join(out).display()
        ));
        // The failed case's status is in the table on stdout.
        (o.status.code(), text(&o.stderr) + &text(&o.stdout))
    };
    let (code, err) = limited(false, "refused");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("GB of memory at its peak") && err.contains("address-space limit (ulimit -v)"),
        "{err}"
    );
    assert!(
        !tmp.path().join("refused").exists(),
        "nothing may be written"
    );
    let (code, err) = limited(true, "forced");
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("need about")
            && err.contains("could not be allocated")
            && err.contains("hunting-tooth cycle"),
        "{err}"
    );
}

/// heligear with `args` (shell words) under an address-space limit of
/// about 1 GB (`ulimit -v 1000000`).
fn under_address_limit(args: &str) -> std::process::Output {
    let bin = env!("CARGO_BIN_EXE_heligear");
    std::process::Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v 1000000 && exec '{bin}' {args}"))
        .current_dir(root())
        .output()
        .unwrap()
}
