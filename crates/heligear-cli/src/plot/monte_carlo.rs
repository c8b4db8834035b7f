//! The figures of a Monte Carlo study: a histogram of each chosen metric
//! over the samples, with its mean, 95 % quantile and limit marked, and a
//! tornado chart of the drawn inputs ranked by their rank correlation with
//! the first chosen metric, each bar with its 95 % interval.
//!
//! Both are read from the finished folder: the metric values from
//! `summary.csv`, the marks from `statistics.csv` and `exceedance.csv`,
//! the correlations from `sensitivity.csv`.

use super::*;
use heligear_core::layout::monte_carlo::{EXCEEDANCE_FILE, SENSITIVITY_FILE, STATISTICS_FILE};

/// Bins of a histogram, at least and at most.
const MIN_BINS: usize = 5;
const MAX_BINS: usize = 50;

/// The metric columns the figures show: `--column`'s, else those with a
/// limit followed by the RMS of every channel.
fn chosen_metrics(
    run: &Run,
    options: &PlotOptions,
    limits: &[(String, f64)],
) -> Result<Vec<String>> {
    if let Some(list) = &options.column {
        let cols: Vec<String> = list.split(',').map(|c| c.trim().to_string()).collect();
        for c in &cols {
            if !run.metric_names.contains(c) {
                return Err(BadInput(format!(
                    "--column {c}: not a metric of {} (metrics: {})",
                    run.summary.path.display(),
                    run.metric_names.join(", ")
                ))
                .into());
            }
        }
        return Ok(cols);
    }
    let mut cols: Vec<String> = Vec::new();
    for (m, _) in limits {
        if !cols.contains(m) {
            cols.push(m.clone());
        }
    }
    for c in 0..run.map.channels.len() {
        let name = Measure::Rms.column(&run.map, c);
        if !cols.contains(&name) && run.metric_names.contains(&name) {
            cols.push(name);
        }
    }
    Ok(cols)
}

/// Bin count by the Freedman–Diaconis rule (`2 IQR n^(-1/3)` wide),
/// `sqrt(n)` when the interquartile range is zero, within
/// [`MIN_BINS`]..=[`MAX_BINS`].
pub(super) fn bin_count(sorted: &[f64]) -> usize {
    let n = sorted.len();
    let q = |p: f64| heligear_core::analysis::statistics::quantile(sorted, p);
    let (iqr, range) = (q(0.75) - q(0.25), sorted[n - 1] - sorted[0]);
    let bins = if iqr > 0.0 && range > 0.0 {
        (range / (2.0 * iqr * (n as f64).powf(-1.0 / 3.0))).ceil() as usize
    } else {
        (n as f64).sqrt().ceil() as usize
    };
    bins.clamp(MIN_BINS, MAX_BINS)
}

/// Counts of `values` (finite ones) in `bins` equal bins over their range:
/// `(centres, counts)`.
pub(super) fn histogram(values: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut x: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if x.is_empty() {
        return None;
    }
    x.sort_by(f64::total_cmp);
    let bins = bin_count(&x);
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let width = if hi > lo {
        (hi - lo) / bins as f64
    } else {
        1.0
    };
    let mut counts = vec![0.0; bins];
    for v in &x {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1.0;
    }
    let centres = (0..bins).map(|k| lo + (k as f64 + 0.5) * width).collect();
    Some((centres, counts))
}

/// Writes `plots/histograms` and `plots/tornado` for a Monte Carlo run
/// whose statistics are in the folder; returns the files written.
pub(super) fn monte_carlo_figures(
    run: &Run,
    options: &PlotOptions,
    out: &Path,
    format: Format,
) -> Result<Vec<PathBuf>> {
    let stats_path = run.dir.join(STATISTICS_FILE);
    if !stats_path.is_file() {
        return Ok(Vec::new());
    }
    let stats = Csv::read(&stats_path)?;
    let limits: Vec<(String, f64)> = match run.dir.join(EXCEEDANCE_FILE) {
        p if p.is_file() => {
            let e = Csv::read(&p)?;
            let (m, l) = (e.require("metric")?, e.require("limit")?);
            (0..e.rows.len())
                .map(|r| (e.text(r, m).to_string(), parse_number(e.text(r, l))))
                .collect()
        }
        _ => Vec::new(),
    };
    let metrics = chosen_metrics(run, options, &limits)?;
    let mut panels = Vec::new();
    for name in &metrics {
        let values = run.summary.numbers(name)?;
        let Some((centres, counts)) = histogram(&values) else {
            continue;
        };
        let n: f64 = counts.iter().sum();
        let stat = |col: &str| -> Option<f64> {
            let r = (0..stats.rows.len()).find(|&r| stats.text(r, 0) == name)?;
            Some(parse_number(stats.text(r, stats.index(col)?)))
        };
        let mut marks = Vec::new();
        if let Some(m) = stat("mean") {
            marks.push(Mark {
                x: m,
                label: "mean".into(),
                left: true,
            });
        }
        if let Some(q) = stat("p95") {
            marks.push(Mark {
                x: q,
                label: "95 %".into(),
                left: false,
            });
        }
        for (_, l) in limits.iter().filter(|(m, _)| m == name) {
            marks.push(Mark {
                x: *l,
                label: format!("limit {}", sig(*l, 4)),
                left: false,
            });
        }
        panels.push(Figure {
            title: format!("{name} over {n} samples"),
            x_label: name.clone(),
            y_label: "samples".into(),
            series: vec![Series {
                label: String::new(),
                x: centres,
                y: counts,
                style: Style::Bars,
            }],
            log_y: false,
            marks,
        });
    }
    let mut written = Vec::new();
    if !panels.is_empty() {
        written.push(render_panels(
            "Monte Carlo: the metrics over the samples",
            &panels,
            &out.join("histograms"),
            format,
        )?);
    }
    let sens_path = run.dir.join(SENSITIVITY_FILE);
    if let (Some(metric), true) = (metrics.first(), sens_path.is_file()) {
        let s = Csv::read(&sens_path)?;
        let (i, m) = (s.require("input")?, s.require("metric")?);
        let (rho, lo, hi) = (
            s.require("spearman_rho")?,
            s.require("rho_low")?,
            s.require("rho_high")?,
        );
        let mut bars: Vec<Bar> = (0..s.rows.len())
            .filter(|&r| s.text(r, m) == metric)
            .map(|r| Bar {
                label: s.text(r, i).to_string(),
                value: parse_number(s.text(r, rho)),
                low: parse_number(s.text(r, lo)),
                high: parse_number(s.text(r, hi)),
            })
            .filter(|b| b.value.is_finite())
            .collect();
        bars.sort_by(|a, b| b.value.abs().total_cmp(&a.value.abs()));
        if !bars.is_empty() {
            let path = with_extension(&out.join("tornado"), format);
            let svg = svg_tornado(
                &format!(
                    "Sensitivity of {metric}: Spearman rank correlation with each drawn input"
                ),
                &bars,
            )
            .with_context(|| format!("drawing {}", path.display()))?;
            write_output(&svg, &path, format)?;
            written.push(path);
        }
    }
    Ok(written)
}

/// One bar of a tornado chart: a value in [-1, 1] with its interval.
pub(super) struct Bar {
    pub(super) label: String,
    pub(super) value: f64,
    pub(super) low: f64,
    pub(super) high: f64,
}

/// A tornado chart: one horizontal bar per input from 0 to its value,
/// strongest at the top, its interval as a whisker, its name at the left;
/// with the manifest of the module docs (one series per bar, its value in
/// `data-value`).
pub(super) fn svg_tornado(title: &str, bars: &[Bar]) -> Result<String> {
    register_font()?;
    let row = 34u32;
    let height = 110 + row * bars.len() as u32;
    let style = text_style(13);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let label_width = bars
            .iter()
            .map(|b| {
                root.estimate_text_size(&b.label, &style)
                    .map_or(120, |s| s.0)
            })
            .max()
            .unwrap_or(120)
            .clamp(80, WIDTH / 2)
            + 20;
        let k = bars.len() as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, text_style(17))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(label_width)
            .build_cartesian_2d(-1f64..1f64, 0f64..k)
            .map_err(draw_err)?;
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(0)
            .x_labels(11)
            .x_label_formatter(&|v| tick_label(*v, 0.2))
            .x_desc("Spearman rank correlation (95 % interval)")
            .label_style(text_style(13))
            .axis_desc_style(text_style(14))
            .draw()
            .map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (0.0, k)],
                BLACK.stroke_width(1),
            )))
            .map_err(draw_err)?;
        for (j, b) in bars.iter().enumerate() {
            // The strongest at the top.
            let y = k - j as f64 - 0.5;
            let color = if b.value >= 0.0 {
                PALETTE[0]
            } else {
                PALETTE[1]
            };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(0.0, y - 0.3), (b.value, y + 0.3)],
                    color.mix(0.7).filled(),
                )))
                .map_err(draw_err)?;
            if b.low.is_finite() && b.high.is_finite() {
                chart
                    .draw_series([
                        PathElement::new(vec![(b.low, y), (b.high, y)], BLACK.stroke_width(1)),
                        PathElement::new(
                            vec![(b.low, y - 0.15), (b.low, y + 0.15)],
                            BLACK.stroke_width(1),
                        ),
                        PathElement::new(
                            vec![(b.high, y - 0.15), (b.high, y + 0.15)],
                            BLACK.stroke_width(1),
                        ),
                    ])
                    .map_err(draw_err)?;
            }
            let (px, py) = chart.backend_coord(&(-1.0, y));
            root.draw(&Text::new(
                b.label.clone(),
                (px - 8, py),
                style.clone().pos(Pos::new(HPos::Right, VPos::Center)),
            ))
            .map_err(draw_err)?;
            let (vx, _) = chart.backend_coord(&(b.value, y));
            // Beyond the bar's end, or inside it near the axis's ends.
            let inside = b.value.abs() > 0.8;
            let (pos, dx) = match (b.value >= 0.0, inside) {
                (true, false) | (false, true) => (HPos::Left, 6),
                (false, false) | (true, true) => (HPos::Right, -6),
            };
            let text = format!("{:+.2}", b.value);
            root.draw(&Text::new(
                text,
                (vx + dx, py - 12),
                text_style(11).pos(Pos::new(pos, VPos::Center)),
            ))
            .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    let mut m = format!(
        "\n<title>{}</title>\n<g class=\"heligear-panel\" data-index=\"0\" data-title=\"{}\" data-x-label=\"Spearman rank correlation\" data-y-label=\"input\" data-log-y=\"false\">",
        xml_attr(title),
        xml_attr(title)
    );
    for b in bars {
        let _ = write!(
            m,
            "<g class=\"heligear-series\" data-label=\"{}\" data-points=\"1\" data-value=\"{}\"/>",
            xml_attr(&b.label),
            b.value
        );
    }
    m.push_str("</g>");
    Ok(after_svg_tag(buf, &m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_histogram_counts_every_finite_value_once() {
        let v: Vec<f64> = (0..1000)
            .map(|i| ((i * 7919) % 1000) as f64 / 10.0)
            .collect();
        let (centres, counts) = histogram(&[v.clone(), vec![f64::NAN]].concat()).unwrap();
        assert_eq!(counts.iter().sum::<f64>(), 1000.0);
        // Uniform on [0, 99.9]: IQR 49.95, width 2 IQR / 10 = 9.99, so 10 bins.
        assert_eq!(centres.len(), 10);
        assert!(counts.iter().all(|&c| c == 100.0), "{counts:?}");
        // A constant gives sqrt(n) bins, clamped, all in one.
        let (c, n) = histogram(&[3.0; 10]).unwrap();
        assert_eq!(c.len(), MIN_BINS);
        assert_eq!(n[0], 10.0);
        assert!(histogram(&[f64::NAN]).is_none());
    }
}
