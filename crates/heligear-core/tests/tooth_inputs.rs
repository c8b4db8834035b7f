//! Per-tooth inputs as a user gives them: closure of single deviations,
//! files beside the config, faults named with their key, file, line and
//! value, and a long hunting-tooth cycle.

use heligear_core::geometry::deviations::cumulative_from_single;
use heligear_core::{simulate_summary, Config, ConfigError};

/// The lumped baseline's text without its sweep, with `extra` appended to
/// `[pitch_error]` and the contact ratios in `[mesh]`.
fn lumped(extra: &str) -> String {
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let text = text.replace(
        "backlash_um = 100                      # total normal backlash 2 b_n",
        "backlash_um = 100\ntransverse_contact_ratio = 1.585717\noverlap_ratio = 1.098462",
    );
    let text = text.replace(
        "scale = 1.0                            # multiplies amplitude_um (swept below)",
        &format!("scale = 1.0\n{extra}"),
    );
    text[..text.find("[sweep]").unwrap()].to_string()
}

fn study(text: &str, dir: Option<&std::path::Path>) -> Result<heligear_core::Study, ConfigError> {
    let mut c = Config::from_toml_str(text, "teeth.toml")?;
    if let Some(d) = dir {
        c = c.with_base_dir(d);
    }
    c.study()
}

fn message(e: ConfigError) -> (String, String, String) {
    match e {
        ConfigError::Invalid {
            key,
            value,
            message,
            ..
        } => (key, value, message),
        other => panic!("not a validation error: {other}"),
    }
}

fn values(z: usize, f: impl Fn(usize) -> f64) -> String {
    let v: Vec<String> = (1..=z).map(|k| format!("{}", f(k))).collect();
    format!("[{}]", v.join(", "))
}

#[test]
fn single_deviations_that_do_not_close_are_closed_and_said_so_or_refused() {
    // 25 single deviations summing to 2.5 um: closing subtracts 0.1 um from
    // each, so the cumulative deviations end on zero.
    let single = values(25, |k| if k == 3 { 2.5 } else { 0.0 });
    let text = lumped(&format!("pinion_single_pitch_um = {single}"));
    let s = study(&text, None).unwrap();
    let t = s.case(0).pair.excitation.tooth_errors.clone().unwrap();
    let closed: Vec<f64> = (1..=25).map(|k| if k == 3 { 2.4 } else { -0.1 }).collect();
    let want = cumulative_from_single(&closed);
    for (got, want) in t.pinion.iter().zip(&want) {
        assert!((got * 1e6 - want).abs() < 1e-12, "{got} {want}");
    }
    assert!(t.pinion[24].abs() < 1e-18);
    let note = &s.report(0).provenance;
    assert!(
        note.iter()
            .any(|(k, how)| k.contains("closure") && how.contains("summed to 2.5 um")),
        "{note:?}"
    );
    // Refused on request, naming the key and the sum.
    let text = lumped(&format!(
        "pinion_single_pitch_um = {single}\nsingle_pitch_closure = \"refuse\""
    ));
    let (key, value, msg) = message(study(&text, None).unwrap_err());
    assert_eq!(key, "pitch_error.pinion_single_pitch_um");
    assert_eq!(value, "sum 2.5 um");
    assert!(msg.contains("sum to zero"), "{msg}");
}

#[test]
fn deviation_files_are_read_beside_the_config_and_their_faults_named() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, rows: &str| {
        std::fs::write(dir.path().join(name), format!("tooth,deviation_um\n{rows}")).unwrap()
    };
    let rows = |z: usize| {
        (1..=z)
            .map(|k| format!("{k},{:.1}\n", 0.1 * k as f64))
            .collect::<String>()
    };
    write("p.csv", &rows(25));
    let text = lumped("pinion_cumulative_pitch_file = \"p.csv\"");
    let s = study(&text, Some(dir.path())).unwrap();
    let t = s.case(0).pair.excitation.tooth_errors.clone().unwrap();
    assert!((t.pinion[9] - 1.0e-6).abs() < 1e-18 && t.gear.iter().all(|&v| v == 0.0));
    let report = s.report(0);
    let (_, how) = report
        .provenance
        .iter()
        .find(|(k, _)| k == "pitch_error.pinion_cumulative_pitch_file")
        .unwrap();
    assert!(how.contains("25 rows") && how.contains("FNV-1a"), "{how}");
    // Rows in any order are placed by their tooth number.
    let mut reversed: Vec<String> = rows(25).lines().map(String::from).collect();
    reversed.reverse();
    write("p.csv", &(reversed.join("\n") + "\n"));
    let u = study(&text, Some(dir.path())).unwrap();
    assert_eq!(
        u.case(0)
            .pair
            .excitation
            .tooth_errors
            .as_ref()
            .unwrap()
            .pinion,
        t.pinion
    );

    let fault = |rows: &str| -> String {
        write("p.csv", rows);
        let (key, value, msg) = message(study(&text, Some(dir.path())).unwrap_err());
        assert_eq!(key, "pitch_error.pinion_cumulative_pitch_file");
        assert_eq!(value, "\"p.csv\"");
        assert!(msg.contains("p.csv"), "{msg}");
        msg
    };
    assert!(
        fault(&rows(24)).contains("24 rows where the pinion has 25 teeth (tooth 25 is missing)")
    );
    assert!(fault(&(rows(25) + "3,0.5\n")).contains("line 27: tooth 3 appears twice"));
    assert!(fault(&rows(25).replace("7,0.7", "7,abc"))
        .contains("line 8, column deviation_um: \"abc\" is not a finite number"));
    assert!(fault(&rows(25).replace("7,0.7", "26,0.7"))
        .contains("tooth 26 is not a tooth of the pinion (1 to 25)"));
    std::fs::remove_file(dir.path().join("p.csv")).unwrap();
    let (_, _, msg) = message(study(&text, Some(dir.path())).unwrap_err());
    assert!(msg.contains("cannot read"), "{msg}");
}

#[test]
fn per_tooth_inputs_are_checked_under_their_keys() {
    let err = |extra: &str| message(study(&lumped(extra), None).unwrap_err());
    let (key, value, msg) = err(&format!("gear_single_pitch_um = {}", values(39, |_| 0.0)));
    assert_eq!(
        (key.as_str(), value.as_str()),
        ("pitch_error.gear_single_pitch_um", "39 values")
    );
    assert!(msg.contains("the gear has 40 teeth"), "{msg}");
    let (key, _, msg) = err(&format!(
        "pinion_single_pitch_um = {0}\npinion_cumulative_pitch_um = {0}",
        values(25, |_| 0.0)
    ));
    assert_eq!(key, "pitch_error.pinion_cumulative_pitch_um");
    assert!(msg.contains("not both"), "{msg}");
    let (key, _, msg) = err("random = { class = 6, seed = 1 }");
    assert_eq!(key, "pitch_error.random");
    assert!(msg.contains("geometric form"), "{msg}");
    // The lumped form without contact ratios cannot share the mesh.
    let text = lumped(&format!("pinion_single_pitch_um = {}", values(25, |_| 0.0))).replace(
        "transverse_contact_ratio = 1.585717\noverlap_ratio = 1.098462",
        "",
    );
    let (key, _, msg) = message(study(&text, None).unwrap_err());
    assert_eq!(key, "mesh.transverse_contact_ratio");
    assert!(msg.contains("contact lines"), "{msg}");
}

#[test]
fn a_long_hunting_cycle_runs_with_its_memory_reported() {
    // 37/89 teeth have no common factor: the cycle is 37 * 89 = 3293 mesh
    // periods. The record of 1 period is rounded up to one whole cycle and
    // the transient of 10 to another.
    let text = lumped(&format!(
        "pinion_cumulative_pitch_um = {}\ngear_cumulative_pitch_um = {}",
        values(37, |k| 2.0 * (k as f64 * 0.9).sin()),
        values(89, |k| (k as f64 * 0.4).cos())
    ))
    .replace("teeth = 25 ", "teeth = 37 ")
    .replace("teeth = 40\n", "teeth = 89\n")
    .replace(
        "transient_mesh_periods = 200",
        "transient_mesh_periods = 10",
    )
    .replace("recorded_mesh_periods = 128", "recorded_mesh_periods = 1");
    let s = study(&text, None).unwrap();
    let case = &s.case(0);
    assert_eq!(case.pair.excitation.period_mesh_periods(), 3293);
    assert_eq!(case.solver.transient_mesh_periods, 3293);
    assert_eq!(case.solver.recorded_mesh_periods, 3293);
    let note = &s.report(0).step_note;
    assert!(
        note.contains("transient 10 -> 3293 and record 1 -> 3293")
            && note.contains("excitation table"),
        "{note}"
    );
    let summary = simulate_summary(&case.pair, &case.solver).unwrap();
    assert_eq!(summary.contact[0].pair_contact_fractions.len(), 3293);
    assert_eq!(summary.poincare.len(), 1);
    assert_eq!(summary.regime().periodicity.to_string(), "undetermined");
    let m = summary.metrics();
    assert!(m
        .channels
        .iter()
        .all(|c| c.rms_g.is_finite() && c.shaft_g.is_some()));
}
