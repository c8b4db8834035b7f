//! Memory stays bounded whatever the case count: a 10,000-case
//! summary-only sweep written as Parquet, measured as the child process's
//! peak resident set (`wait4`).
//!
//! The bound, 200 MB, is the study itself (each case's parameters, its
//! report and its summary row, planned before the first case runs: 114 MB
//! measured for these 10,000 cases in the debug build the tests run, about
//! 11 kB per case) with room for the allocator's slack. No case's record is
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
    assert!(
        peak <= BOUND_BYTES,
        "peak resident set {:.1} MB above the bound of {:.1} MB",
        peak as f64 / 1e6,
        BOUND_BYTES as f64 / 1e6
    );
}
