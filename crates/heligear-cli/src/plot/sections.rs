//! Bifurcation diagrams and Poincaré sections of a sweep.

use super::*;

/// The name of the state column of entry `index` in the run's form.
fn state_column(run: &Run, index: usize) -> Result<String> {
    layout::state_columns(&run.map)
        .into_iter()
        .find(|(i, _)| *i == index)
        .map(|(_, c)| c.name)
        .ok_or_else(|| anyhow!("the {} form has no state entry {index}", run.form.name()))
}

/// The state once per mesh period against the swept parameter, if the case
/// folders have `poincare.csv`.
pub(super) fn bifurcation_figure(run: &Run, param: &str) -> Result<Option<Figure>> {
    let (x, x_label) = parameter_values(run, param);
    let drawn = run.quantities().state_displacement();
    let column = state_column(run, run.map.meshes[0].coordinate)?;
    let mut by_branch: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut any = false;
    for c in run.cases.iter().filter(|c| c.ok) {
        if !x[c.row].is_finite() {
            continue;
        }
        let Some(csv) = run.case_table(c, layout::POINCARE_FILE)? else {
            continue;
        };
        any = true;
        let mut y: Vec<f64> = csv
            .numbers(&column)?
            .into_iter()
            .filter(|v| v.is_finite())
            .map(|v| v * drawn.factor)
            .collect();
        // A periodic response repeats the same few values: draw each once.
        let (lo, hi) = min_max(y.iter().copied());
        let q = ((hi - lo) / 2000.0).max(hi.abs().max(lo.abs()) * 1e-9);
        y.sort_by(f64::total_cmp);
        y.dedup_by(|a, b| (*a - *b).abs() <= q);
        let name = c.branch.clone().unwrap_or_default();
        let slot = match by_branch.iter().position(|b| b.0 == name) {
            Some(i) => i,
            None => {
                by_branch.push((name, Vec::new(), Vec::new()));
                by_branch.len() - 1
            }
        };
        by_branch[slot].1.extend(vec![x[c.row]; y.len()]);
        by_branch[slot].2.extend(y);
    }
    if !any {
        return Ok(None);
    }
    let series = by_branch
        .into_iter()
        .map(|(name, x, y)| Series {
            label: if name.is_empty() {
                "x once per mesh period".into()
            } else {
                format!("{name} branch")
            },
            x,
            y,
            style: Style::Points,
        })
        .collect();
    Ok(Some(Figure {
        title: format!(
            "Bifurcation diagram: mesh displacement once per mesh period against {param}"
        ),
        x_label,
        y_label: drawn.label.into(),
        series,
        log_y: false,
        marks: Vec::new(),
    }))
}

/// Poincaré section (x against x' once per mesh period) of the overlaid cases
/// that have `poincare.csv`.
pub(super) fn poincare_section_figure(run: &Run, cases: &[&CaseRow]) -> Result<Option<Figure>> {
    let words = run.quantities();
    let (x_drawn, v_drawn) = (words.state_displacement(), words.state_velocity());
    let x_column = state_column(run, run.map.meshes[0].coordinate)?;
    let v_column = state_column(run, run.map.meshes[0].coordinate + run.map.len())?;
    let mut series = Vec::new();
    for c in cases {
        let Some(csv) = run.case_table(c, layout::POINCARE_FILE)? else {
            continue;
        };
        series.push(Series {
            label: c.label(),
            x: csv
                .numbers(&x_column)?
                .iter()
                .map(|v| v * x_drawn.factor)
                .collect(),
            y: csv
                .numbers(&v_column)?
                .iter()
                .map(|v| v * v_drawn.factor)
                .collect(),
            style: Style::Points,
        });
    }
    if series.is_empty() {
        return Ok(None);
    }
    Ok(Some(Figure {
        title: "Poincaré section: state once per mesh period".into(),
        x_label: x_drawn.label.into(),
        y_label: v_drawn.label.into(),
        series,
        log_y: false,
        marks: Vec::new(),
    }))
}
