use heligear_core::{Case, Config};

/// The lumped baseline of docs/model/09-baseline-and-validation.md with overrides applied; the base
/// case (no sweep).
pub fn baseline_case(overrides: &[(&str, &str)]) -> Case {
    let text = include_str!("../../../configs/baseline-lumped.toml");
    let mut config = Config::from_toml_str(text, "baseline-lumped.toml").unwrap();
    let mut table = config.table().clone();
    table.remove("sweep");
    config = Config::from_table(table, "baseline-lumped.toml");
    for (k, v) in overrides {
        config.set(k, v).unwrap();
    }
    let study = config.study().unwrap();
    study.case(0).into_owned()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
}
