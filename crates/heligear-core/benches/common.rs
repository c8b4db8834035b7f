//! Studies shared by the benchmarks.

use heligear_core::model::Model;
use heligear_core::{Case, Config};

/// The baseline study (`configs/baseline.toml`, 7 cases) and a 64-case
/// sweep over pitch-error scale and speed (4 x 16) of the same pair.
pub fn studies() -> (Vec<Case>, Vec<Case>) {
    let text = include_str!("../../../configs/baseline.toml");
    let base = Config::from_toml_str(text, "baseline.toml")
        .unwrap()
        .study()
        .unwrap()
        .into_cases();
    let sweep = Config::from_toml_str(&sweep_64(text), "sweep-64.toml")
        .unwrap()
        .study()
        .unwrap()
        .into_cases();
    assert_eq!(sweep.len(), 64);
    (base, sweep)
}

/// The baseline config with a 4 x 16 sweep over pitch-error scale and
/// pinion speed (lanes with different step sizes).
pub fn sweep_64(baseline: &str) -> String {
    let head = &baseline[..baseline.find("[sweep]").unwrap()];
    let speeds: Vec<String> = (0..16).map(|i| (1000 + 100 * i).to_string()).collect();
    format!(
        "{head}[sweep]\n\"pitch_error.scale\" = [1, 3, 5, 7]\n\"operating.speed_rpm\" = [{}]\n",
        speeds.join(", ")
    )
}

/// One model per lane, cycling through `cases`.
pub fn models<const L: usize>(cases: &[Case]) -> [Model; L] {
    std::array::from_fn(|l| Model::of_pair(&cases[l % cases.len()].pair, 256))
}
