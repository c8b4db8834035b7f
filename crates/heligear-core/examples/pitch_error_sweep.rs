//! Embedding heligear-core: the paper's pitch-error study on the baseline
//! pair, run from Rust without the CLI.
//!
//! `cargo run -p heligear-core --example pitch_error_sweep`

use heligear_core::study::report::parameter_report;
use heligear_core::study::sweep::{run, RunOptions};
use heligear_core::Config;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/baseline.toml");
    let config = Config::from_path(&path)?;
    let study = config.study()?;
    let params = parameter_report(&study.case(0), &study.report(0));
    println!(
        "mesh {:.1} Hz, k_m {:.4e} N/m, highest mode {:.0} Hz",
        params.derived.mesh_frequency_hz,
        params.resolved.excitation.mesh_stiffness.mean,
        params.modes.last().map_or(0.0, |m| m.frequency_hz)
    );
    // Every case in parallel, batched; each finished case arrives as a
    // typed outcome (its metrics in g, or why it failed).
    let rows = Mutex::new(BTreeMap::new());
    run(
        &study,
        &Default::default(),
        &RunOptions::default(),
        |outcome| {
            let scale = study.case(outcome.key.case).values[0].label().to_string();
            let line = match outcome.metrics() {
                Some(m) => {
                    let t = m.channel(m.map.torsional(0));
                    format!("{scale:>8} {:>12.4} {:>14.4}", t.rms_g, t.mesh_g[0])
                }
                None => format!("{scale:>8} {}", outcome.status().text()),
            };
            rows.lock().unwrap().insert(outcome.key, line);
        },
    )?;
    let rows = rows.into_inner().unwrap();
    println!("{:>8} {:>12} {:>14}", "scale", "torsional", "torsional");
    println!("{:>8} {:>12} {:>14}", "", "RMS g", "mesh-1 g");
    for line in rows.values() {
        println!("{line}");
    }
    Ok(())
}
