//! Summary columns against a swept parameter.

use super::*;

/// Whether the finite positive values of a figure span more than `decades`
/// (and it has no negative values, which a log axis would hide).
pub(super) fn spans_decades(fig: &Figure, decades: f64) -> bool {
    let values = || {
        fig.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| v.is_finite())
    };
    if values().any(|v| v < 0.0) {
        return false;
    }
    let (lo, hi) = min_max(values().filter(|&v| v > 0.0));
    lo > 0.0 && hi.is_finite() && (hi / lo).log10() > decades
}

/// Human axis label of a swept path: its unit suffix, when known, in brackets.
pub(super) fn parameter_label(path: &str) -> String {
    const UNITS: [(&str, &str); 14] = [
        ("_n_per_um", "N/µm"),
        ("_n_per_m", "N/m"),
        ("_rpm", "rpm"),
        ("_mm", "mm"),
        ("_um", "µm"),
        ("_hz", "Hz"),
        ("_nm", "N·m"),
        ("_deg", "°"),
        ("_kg", "kg"),
        ("_kg_m2", "kg·m²"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("_pa", "Pa"),
    ];
    for (suffix, unit) in UNITS {
        if let Some(stem) = path.strip_suffix(suffix) {
            return format!("{stem} ({unit})");
        }
    }
    path.to_string()
}

/// The vertical axis label of summary columns: their common measure, read
/// from the column names of the layout (`<channel>_<measure>_g`).
pub(super) fn column_unit_label(columns: &[String]) -> String {
    let measure_of = |c: &str, measures: &[&str]| {
        measures.iter().any(|m| {
            Channel::ALL
                .iter()
                .any(|ch| c == format!("{}_{m}_g", ch.name()))
        })
    };
    let mesh = |c: &str| measure_of(c, &["mesh1", "mesh2", "mesh3"]);
    // The shaft block (per-tooth errors): shaft orders and the sidebands of
    // the mesh frequency, which also name `mesh1` but are not harmonics.
    let shaft_names = ShaftMeasure::ALL.map(|m| m.name());
    let shaft = |c: &str| measure_of(c, &shaft_names);
    if columns.iter().all(|c| c.ends_with("_rms_g")) {
        "RMS acceleration (g)".into()
    } else if columns.iter().all(|c| c.ends_with("_peak_g")) {
        "peak acceleration (g)".into()
    } else if columns.iter().all(|c| mesh(c)) {
        "amplitude at the mesh harmonic (g)".into()
    } else if columns.iter().all(|c| shaft(c)) {
        "amplitude at the shaft order or sideband (g)".into()
    } else if columns.iter().all(|c| mesh(c) || shaft(c)) {
        "spectral amplitude (g)".into()
    } else if columns.iter().all(|c| c.ends_with("_g")) {
        "acceleration (g)".into()
    } else if columns.iter().all(|c| c == "min_pair_contact_fraction") {
        "least share of a tooth pair's time in its zone carrying load (–)".into()
    } else if columns
        .iter()
        .all(|c| c.ends_with("_fraction") && c != "min_pair_contact_fraction")
    {
        "fraction of the recorded time (–)".into()
    } else if columns.iter().all(|c| c.ends_with("_fraction")) {
        "share (–)".into()
    } else {
        "value".into()
    }
}

/// The summary figures: `(file stem, figure, looks)`. The curves of one
/// column share a colour; the second and later curves of a column (the down
/// branch, say) are drawn thin with hollow dots.
#[allow(clippy::type_complexity)]
pub(super) fn summary_figures(
    run: &Run,
    param: &str,
    options: &PlotOptions,
) -> Result<Vec<(String, Figure, Vec<(usize, bool)>)>> {
    let groups: Vec<Vec<String>> = match &options.column {
        Some(spec) => {
            let cols: Vec<String> = spec
                .split(',')
                .map(|c| c.trim().to_string())
                .filter(|c| !c.is_empty())
                .collect();
            if cols.is_empty() {
                return Err(BadInput("--column: no column name given".into()).into());
            }
            for c in &cols {
                if run.summary.index(c).is_none()
                    || run.sweep_paths.contains(c)
                    || c == "case"
                    || c == "status"
                    || c == "branch"
                {
                    let metrics: Vec<&str> = run
                        .summary
                        .header
                        .iter()
                        .filter(|h| h.ends_with("_g") || h.ends_with("_fraction"))
                        .map(String::as_str)
                        .collect();
                    return Err(BadInput(format!(
                        "--column {c}: no such metric column in {} (columns: {})",
                        run.summary.path.display(),
                        metrics.join(", ")
                    ))
                    .into());
                }
            }
            vec![cols]
        }
        None => {
            let rms: Vec<String> = Channel::ALL
                .iter()
                .map(|c| Measure::Rms.column(*c))
                .filter(|c| run.summary.index(c).is_some())
                .collect();
            let mut g = Vec::new();
            if !rms.is_empty() {
                g.push(rms);
            }
            if run.summary.index("torsional_mesh1_g").is_some() {
                g.push(vec!["torsional_mesh1_g".to_string()]);
            }
            if g.is_empty() {
                bail!(
                    "{}: none of the usual metric columns (*_rms_g, torsional_mesh1_g)",
                    run.summary.path.display()
                );
            }
            g
        }
    };
    let (x, x_label) = parameter_values(run, param);
    // Cases that differ in another swept parameter or branch are separate curves.
    let others: Vec<usize> = run
        .sweep_paths
        .iter()
        .enumerate()
        .filter(|(_, p)| p.as_str() != param)
        .map(|(i, _)| i)
        .collect();
    let mut curves: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for c in &run.cases {
        let mut key: Vec<String> = others
            .iter()
            .map(|&i| format!("{} = {}", c.values[i].0, c.values[i].1))
            .collect();
        if let Some(b) = &c.branch {
            key.push(b.clone());
        }
        let key = key.join(", ");
        if !curves.contains_key(&key) {
            order.push(key.clone());
        }
        curves.entry(key).or_default().push(c.row);
    }
    // Too many curves to tell apart: points of one colour per column instead.
    let split = order.len() <= 6;
    let mut figs = Vec::new();
    for cols in groups {
        let mut series = Vec::new();
        let mut looks = Vec::new();
        for (ci, col) in cols.iter().enumerate() {
            let y = run.summary.numbers(col)?;
            if !y.iter().any(|v| v.is_finite()) {
                let ok = run.cases.iter().filter(|c| c.ok).count();
                bail!(
                    "{}: column {col} has no finite values ({} rows, {ok} ok)",
                    run.summary.path.display(),
                    y.len()
                );
            }
            let keys: Vec<(String, Vec<usize>)> = if split {
                order
                    .iter()
                    .map(|k| (k.clone(), curves[k].clone()))
                    .collect()
            } else {
                vec![(String::new(), (0..y.len()).collect())]
            };
            let mut first = true;
            for (key, rows) in keys {
                let mut pts: Vec<(f64, f64)> = rows
                    .iter()
                    .map(|&r| (x[r], y[r]))
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let label = if key.is_empty() {
                    col.clone()
                } else {
                    format!("{col}, {key}")
                };
                looks.push(if cols.len() == 1 {
                    (series.len(), false)
                } else {
                    (ci, !first)
                });
                first = false;
                series.push(Series {
                    label,
                    x: pts.iter().map(|p| p.0).collect(),
                    y: pts.iter().map(|p| p.1).collect(),
                    style: if split {
                        Style::LinePoints
                    } else {
                        Style::Points
                    },
                });
            }
        }
        let mut fig = Figure {
            title: if cols.len() == 1 {
                format!("{} against {param}", cols[0])
            } else if cols.iter().all(|c| c.ends_with("_rms_g")) {
                format!("RMS accelerations against {param}")
            } else {
                format!("{} against {param}", cols.join(", "))
            },
            x_label: x_label.clone(),
            y_label: column_unit_label(&cols),
            series,
            log_y: false,
            marks: Vec::new(),
        };
        fig.log_y = spans_decades(&fig, LOG_SPAN_DECADES);
        let stem = if cols.len() == 1 {
            format!("summary_{}", cols[0])
        } else if cols.iter().all(|c| c.ends_with("_rms_g")) {
            "summary_rms".to_string()
        } else {
            format!("summary_{}", cols.join("+"))
        };
        figs.push((stem, fig, looks));
    }
    Ok(figs)
}

/// The swept parameter of every summary row as a number, and the axis label;
/// a parameter with text values is plotted against the case index.
pub(super) fn parameter_values(run: &Run, param: &str) -> (Vec<f64>, String) {
    let i = run.sweep_paths.iter().position(|p| p == param);
    let values: Vec<f64> = run
        .cases
        .iter()
        .map(|c| i.map_or(f64::NAN, |i| parse_number(&c.values[i].1)))
        .collect();
    let numeric = run
        .cases
        .iter()
        .zip(&values)
        .all(|(c, v)| v.is_finite() || i.is_none_or(|i| c.values[i].1.trim().is_empty()));
    if numeric {
        (values, parameter_label(param))
    } else {
        (
            (0..run.cases.len()).map(|k| k as f64).collect(),
            format!("case index (values of {param} are not numbers)"),
        )
    }
}
