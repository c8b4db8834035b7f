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

/// Whether `column` is the summary column of measure `m` of a channel of
/// `form` (the layout's names: `torsional_rms_g`, `delta_pp_rms`).
fn is_measure(map: &CoordinateMap, column: &str, m: Measure) -> bool {
    (0..map.channels.len()).any(|c| m.column(map, c) == column)
}

/// Whether `column` is a shaft-order or sideband column of `form`.
fn is_shaft_measure(map: &CoordinateMap, column: &str) -> bool {
    ShaftMeasure::ALL
        .iter()
        .any(|&m| (0..map.channels.len()).any(|c| m.column(map, c) == column))
}

/// The vertical axis label of summary columns of a run in `form`: their
/// common measure, read from the column names of the layout
/// (`<channel>_<measure>_g`, `delta_pp_<measure>`).
pub(super) fn column_unit_label(map: &CoordinateMap, columns: &[String]) -> String {
    let words = Quantities::of(map.form);
    let all = |f: &dyn Fn(&str) -> bool| columns.iter().all(|c| f(c));
    let mesh = |c: &str| {
        [Measure::Mesh1, Measure::Mesh2, Measure::Mesh3]
            .into_iter()
            .any(|m| is_measure(map, c, m))
    };
    // The shaft block (per-tooth errors): shaft orders and the sidebands of
    // the mesh frequency, which also name `mesh1` but are not harmonics.
    let shaft = |c: &str| is_shaft_measure(map, c);
    let measured = if all(&|c| is_measure(map, c, Measure::Rms)) {
        Some(Measured::Rms)
    } else if all(&|c| is_measure(map, c, Measure::Peak)) {
        Some(Measured::Peak)
    } else if all(&mesh) {
        Some(Measured::Mesh)
    } else if all(&shaft) {
        Some(Measured::Shaft)
    } else if all(&|c| mesh(c) || shaft(c)) {
        Some(Measured::Spectral)
    } else if all(&|c| shaft(c) || Measure::ALL.iter().any(|&m| is_measure(map, c, m))) {
        Some(Measured::Any)
    } else {
        None
    };
    if let Some(m) = measured {
        words.measure(m).into()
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

/// The summary figures: `(file stem, figure, colours)`. The curves of one
/// column share a colour; the second and later curves of a column (the down
/// branch, say) are drawn thin with hollow dots. A family of more curves
/// than the palette has colours is drawn one figure per column, each curve
/// coloured by its value of the second swept parameter, with a colour bar.
pub(super) fn summary_figures(
    run: &Run,
    param: &str,
    options: &PlotOptions,
) -> Result<Vec<(String, Figure, Colours)>> {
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
                    return Err(BadInput(format!(
                        "--column {c}: no such metric column in {} (columns: {})",
                        run.summary.path.display(),
                        run.metric_names.join(", ")
                    ))
                    .into());
                }
            }
            vec![cols]
        }
        None => {
            // Every channel's RMS, and the torsional mesh-order-1 amplitude.
            let map = &*run.map;
            let rms: Vec<String> = (0..map.channels.len())
                .map(|c| Measure::Rms.column(map, c))
                .filter(|c| run.summary.index(c).is_some())
                .collect();
            let mesh1 = Measure::Mesh1.column(map, map.torsional(0));
            let mut g = Vec::new();
            if !rms.is_empty() {
                g.push(rms);
            }
            if run.summary.index(&mesh1).is_some() {
                g.push(vec![mesh1.clone()]);
            }
            if g.is_empty() {
                bail!(
                    "{}: none of the usual metric columns ({}, {mesh1})",
                    run.summary.path.display(),
                    Measure::Rms.column(map, map.torsional(0))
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
    let first_branch = run.cases.first().and_then(|c| c.branch.clone());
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
    // The second swept parameter, when it alone (with the branch) tells the
    // curves apart and every value of it is a number: a family of more
    // curves than the palette has colours is coloured by it on a scale.
    let second = match others[..] {
        [i] if run
            .cases
            .iter()
            .all(|c| parse_number(&c.values[i].1).is_finite()) =>
        {
            Some(i)
        }
        _ => None,
    };
    // A curve's value of the second parameter, and whether it is a later
    // branch (drawn hollow).
    let curve_look = |key: &str| -> (f64, bool) {
        let c = &run.cases[curves[key][0]];
        let value = second.map_or(f64::NAN, |i| parse_number(&c.values[i].1));
        (value, c.branch.is_some() && c.branch != first_branch)
    };
    // A family of curves too large for the colours of a figure of several
    // columns, which one column can colour (by the palette or on the
    // scale): a figure per column.
    let one_each = order.len() > 6 && (order.len() <= PALETTE.len() || second.is_some());
    let groups: Vec<Vec<String>> = if one_each {
        groups
            .into_iter()
            .flat_map(|g| g.into_iter().map(|c| vec![c]))
            .collect()
    } else {
        groups
    };
    // Several channels' RMS: one figure of the RMS accelerations.
    let all_rms = |cols: &[String]| {
        cols.len() > 1 && cols.iter().all(|c| is_measure(&run.map, c, Measure::Rms))
    };
    let mut figs = Vec::new();
    for cols in groups {
        // A family of curves, one per value of the other swept parameters,
        // as long as each can have a colour of its own and the legend
        // names it: up to the palette's ten for one column, six for several
        // (each column a colour, its curves filled and hollow). A larger
        // family of one column is coloured by the second parameter, with a
        // colour bar, when that is a number. Beyond that, points of one
        // colour per column.
        let palette = order.len() <= if cols.len() == 1 { PALETTE.len() } else { 6 };
        let scaled = !palette && cols.len() == 1 && second.is_some();
        let split = palette || scaled;
        let mut series = Vec::new();
        let mut looks = Vec::new();
        let mut values = Vec::new();
        let mut hollow = Vec::new();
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
                // A one-column figure names its column in the title: its
                // curves are named by what tells them apart alone.
                let label = if key.is_empty() {
                    col.clone()
                } else if cols.len() == 1 {
                    key.clone()
                } else {
                    format!("{col}, {key}")
                };
                looks.push(if cols.len() == 1 {
                    (series.len(), false)
                } else {
                    (ci, !first)
                });
                if scaled {
                    let (v, h) = curve_look(&key);
                    values.push(v);
                    hollow.push(h);
                }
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
        let colours = match second
            .filter(|_| scaled)
            .and_then(|i| ColourScale::spanning(parameter_label(&run.sweep_paths[i]), &values))
        {
            Some(scale) => Colours::Scale {
                scale,
                values,
                hollow,
            },
            None => Colours::Palette(looks),
        };
        let mut fig = Figure {
            title: if cols.len() == 1 {
                format!("{} against {param}", cols[0])
            } else if all_rms(&cols) {
                format!("{} against {param}", run.quantities().rms_title())
            } else {
                format!("{} against {param}", cols.join(", "))
            },
            x_label: x_label.clone(),
            y_label: column_unit_label(&run.map, &cols),
            series,
            log_y: false,
            marks: Vec::new(),
        };
        fig.log_y = spans_decades(&fig, LOG_SPAN_DECADES);
        let stem = if cols.len() == 1 {
            format!("summary_{}", cols[0])
        } else if all_rms(&cols) {
            "summary_rms".to_string()
        } else {
            format!("summary_{}", cols.join("+"))
        };
        figs.push((stem, fig, colours));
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
