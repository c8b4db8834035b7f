//! The dynamic factor against pinion speed: `kv_peak` and `kv_rms` of the
//! summary (the largest and the RMS contact force over the static normal
//! force) with ISO 6336-1 method B `K_v` beside them where the run has it
//! (a config with the geometric form).
//!
//! Drawn only for a run that sweeps `operating.speed_rpm` in the physical
//! form. Each speed is one point: the first case at that speed in the
//! summary's order (the first branch of a continuation, the first value of
//! any other swept parameter), as the waterfall takes it.

use super::campbell::SPEED_PATH;
use super::*;

/// The `kv.svg` figure of `run`; `None` when the run does not sweep the
/// pinion speed or has no dynamic factor columns.
pub(super) fn kv_figure(run: &Run) -> Result<Option<Figure>> {
    if run.form != Form::Physical
        || !run.sweep_paths.iter().any(|p| p == SPEED_PATH)
        || !["kv_peak", "kv_rms"]
            .iter()
            .all(|c| run.metric_names.iter().any(|m| m == c))
    {
        return Ok(None);
    }
    let peak = run.summary.numbers("kv_peak")?;
    let rms = run.summary.numbers("kv_rms")?;
    let iso = run.summary.numbers("kv_iso6336")?;
    // (speed, peak, rms, iso) per speed, first case first.
    let mut points: Vec<[f64; 4]> = Vec::new();
    for case in run.cases.iter().filter(|c| c.ok) {
        let Some(speed) = case
            .values
            .iter()
            .find(|(p, _)| p == SPEED_PATH)
            .map(|(_, v)| parse_number(v))
            .filter(|v| v.is_finite())
        else {
            continue;
        };
        if points.iter().any(|p| p[0] == speed) {
            continue;
        }
        let r = case.row;
        points.push([speed, peak[r], rms[r], iso[r]]);
    }
    if points.is_empty() {
        return Ok(None);
    }
    points.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let x: Vec<f64> = points.iter().map(|p| p[0]).collect();
    let column = |k: usize| points.iter().map(|p| p[k]).collect::<Vec<f64>>();
    let mut series = vec![
        Series {
            label: "kv_peak: largest contact force / static normal force".into(),
            x: x.clone(),
            y: column(1),
            style: Style::LinePoints,
        },
        Series {
            label: "kv_rms: RMS contact force / static normal force".into(),
            x: x.clone(),
            y: column(2),
            style: Style::LinePoints,
        },
    ];
    let iso = column(3);
    if iso.iter().any(|v| v.is_finite()) {
        series.push(Series {
            label: "kv_iso6336: ISO 6336-1 method B".into(),
            x,
            y: iso,
            style: Style::Line,
        });
    }
    Ok(Some(Figure {
        title: "Dynamic factor K_v against pinion speed".into(),
        x_label: "pinion speed (rpm)".into(),
        y_label: "K_v (1)".into(),
        series,
        log_y: false,
        marks: Vec::new(),
    }))
}
