//! The waterfall (order map) of a pinion speed sweep: the spectral
//! amplitude of a channel over pinion speed (columns) and mesh order (rows)
//! as a colour map in dB re 1 g, one panel per channel, each with its
//! colour bar.
//!
//! Drawn only for a run that sweeps `operating.speed_rpm` and has case
//! files. Each speed is one column: the first case at that speed in the
//! summary's order (the first branch of a continuation, the first value of
//! any other swept parameter). The rows are the spectrum's bins above
//! order 0 up to `--max-order`. The colour scale spans [`DB_SPAN`] dB
//! below the panel's largest amplitude; smaller amplitudes take the
//! colour of its floor.

use super::campbell::SPEED_PATH;
use super::*;

/// Decibels the colour scale spans below the largest amplitude.
pub(super) const DB_SPAN: f64 = 80.0;
/// Height of a waterfall panel, px.
const WATERFALL_PANEL_HEIGHT: u32 = 420;
/// The unit of the colour scale.
pub(super) const DB_UNIT: &str = "dB re 1 g";

/// One column: a speed and its spectrum's bins (mesh order, amplitude per
/// channel drawn).
struct Column {
    speed: f64,
    orders: Vec<f64>,
    amplitudes: Vec<Vec<f64>>,
}

/// The waterfall of `run`, one panel per channel of `--channel` (the
/// torsional one without it), as SVG; `None` when the run does not sweep
/// the pinion speed or has no spectra.
pub(super) fn waterfall_svg(run: &Run, options: &PlotOptions) -> Result<Option<String>> {
    if run.form != Form::Physical || !run.sweep_paths.iter().any(|p| p == SPEED_PATH) {
        return Ok(None);
    }
    let channels = match &options.channels {
        Some(list) => chosen_channels(Some(list), &run.map)?,
        None => (0..run.map.meshes.len())
            .map(|m| run.map.torsional(m))
            .collect(),
    };
    let map = &*run.map;
    let mut columns: Vec<Column> = Vec::new();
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
        if columns.iter().any(|c| c.speed == speed)
            || !run.has_case_table(case, layout::SPECTRUM_FILE)
        {
            continue;
        }
        let Some(sp) = run.case_table(case, layout::SPECTRUM_FILE)? else {
            continue;
        };
        let order = sp.numbers(&SpectrumColumn::MeshOrder.name(map))?;
        let keep: Vec<usize> = (0..order.len())
            .filter(|&i| order[i] > 0.0 && order[i] <= options.max_order * (1.0 + 1e-9))
            .collect();
        if keep.is_empty() {
            continue;
        }
        let mut amplitudes = Vec::new();
        for &c in &channels {
            let y = sp.numbers(&SpectrumColumn::Amplitude(c).name(map))?;
            amplitudes.push(keep.iter().map(|&i| y[i]).collect());
        }
        columns.push(Column {
            speed,
            orders: keep.iter().map(|&i| order[i]).collect(),
            amplitudes,
        });
    }
    if columns.is_empty() {
        return Ok(None);
    }
    columns.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    // Column edges halfway between neighbouring speeds.
    let n = columns.len();
    let speeds: Vec<f64> = columns.iter().map(|c| c.speed).collect();
    let mut edges = Vec::with_capacity(n + 1);
    if n == 1 {
        let half = if speeds[0] != 0.0 {
            0.05 * speeds[0].abs()
        } else {
            1.0
        };
        edges.extend([speeds[0] - half, speeds[0] + half]);
    } else {
        edges.push(speeds[0] - (speeds[1] - speeds[0]) / 2.0);
        for w in speeds.windows(2) {
            edges.push((w[0] + w[1]) / 2.0);
        }
        edges.push(speeds[n - 1] + (speeds[n - 1] - speeds[n - 2]) / 2.0);
    }
    // Row edges halfway between neighbouring bins, per column.
    let row_edges = |orders: &[f64]| -> Vec<f64> {
        let m = orders.len();
        let step = if m > 1 {
            orders[1] - orders[0]
        } else {
            orders[0]
        };
        let mut e = Vec::with_capacity(m + 1);
        e.push(orders[0] - step / 2.0);
        for w in orders.windows(2) {
            e.push((w[0] + w[1]) / 2.0);
        }
        e.push(
            orders[m - 1]
                + if m > 1 {
                    (orders[m - 1] - orders[m - 2]) / 2.0
                } else {
                    step / 2.0
                },
        );
        e
    };
    let rows: Vec<Vec<f64>> = columns.iter().map(|c| row_edges(&c.orders)).collect();
    let y0 = rows
        .iter()
        .map(|r| r[0])
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    let y1 = rows
        .iter()
        .map(|r| r[r.len() - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let (x0, x1) = (edges[0], edges[n]);
    let max_rows = columns.iter().map(|c| c.orders.len()).max().unwrap_or(0);
    let cells: usize = columns.iter().map(|c| c.orders.len()).sum();

    register_font()?;
    let words = run.quantities();
    let title =
        format!("Waterfall: spectral amplitude over pinion speed and mesh order ({DB_UNIT})");
    let figs: Vec<Figure> = channels
        .iter()
        .map(|&c| Figure {
            title: words.channel_title(&run.map, c),
            x_label: "pinion speed (rpm)".into(),
            y_label: "mesh order".into(),
            series: Vec::new(),
            log_y: false,
            marks: Vec::new(),
        })
        .collect();
    let prepared: Vec<PreparedFigure> = figs
        .iter()
        .map(|fig| PreparedFigure {
            fig,
            series: Vec::new(),
            x_range: (x0, x1),
            y_range: (y0, y1),
        })
        .collect();
    let height = PANELS_TITLE_HEIGHT + WATERFALL_PANEL_HEIGHT * channels.len() as u32;
    let mut extras = Vec::new();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let (top, body) = root.split_vertically(PANELS_TITLE_HEIGHT);
        top.draw(&Text::new(
            title.clone(),
            ((WIDTH / 2) as i32, (PANELS_TITLE_HEIGHT / 2) as i32),
            text_style(19).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(draw_err)?;
        let panels = body.split_evenly((channels.len(), 1));
        for (k, (panel, p)) in panels.iter().zip(&prepared).enumerate() {
            let db: Vec<Vec<f64>> = columns
                .iter()
                .map(|c| {
                    c.amplitudes[k]
                        .iter()
                        .map(|&a| {
                            if a > 0.0 && a.is_finite() {
                                20.0 * a.log10()
                            } else {
                                f64::NEG_INFINITY
                            }
                        })
                        .collect()
                })
                .collect();
            let top_db = db
                .iter()
                .flatten()
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::NEG_INFINITY, f64::max);
            let low_db = db
                .iter()
                .flatten()
                .copied()
                .filter(|v| v.is_finite())
                .fold(f64::INFINITY, f64::min);
            let (lo, hi) = if top_db.is_finite() {
                let lo = low_db.max(top_db - DB_SPAN);
                if hi_above(lo, top_db) {
                    (lo, top_db)
                } else {
                    (top_db - 1.0, top_db)
                }
            } else {
                (-DB_SPAN, 0.0)
            };
            let (chart_area, bar_area) = panel.split_horizontally(WIDTH - COLORBAR_WIDTH);
            let mut chart = chart_frame(&chart_area)
                .caption(&p.fig.title, text_style(15))
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(draw_err)?;
            configure_mesh(
                &mut chart,
                p,
                nice_step(x1 - x0, 8),
                Some(nice_step(y1 - y0, 6)),
            )?;
            // Each cell reaches two pixels into its right and upper
            // neighbours, which are drawn over it: no seams between cells.
            let (px, py) = chart.plotting_area().get_pixel_range();
            let dx = 2.0 * (x1 - x0) / (px.end - px.start).max(1) as f64;
            let dy = 2.0 * (y1 - y0) / (py.end - py.start).max(1) as f64;
            for j in 0..columns.len() {
                let r = &rows[j];
                let right = (edges[j + 1] + dx).min(x1);
                chart
                    .draw_series(db[j].iter().enumerate().map(|(i, &v)| {
                        let c = colour((v - lo) / (hi - lo));
                        let top = (r[i + 1] + dy).min(y1);
                        Rectangle::new([(edges[j], r[i]), (right, top)], c.filled())
                    }))
                    .map_err(draw_err)?;
            }
            let bar = ColourScale {
                label: DB_UNIT.to_string(),
                lo,
                hi,
            };
            let bar = bar.draw(&bar_area)?;
            extras.push(format!(
                "{bar}<g class=\"heligear-cells\" data-count=\"{cells}\" data-columns=\"{n}\" data-rows=\"{max_rows}\"/>"
            ));
        }
        root.present().map_err(draw_err)?;
    }
    let refs: Vec<&PreparedFigure> = prepared.iter().collect();
    Ok(Some(insert_manifest_with(buf, &title, &refs, &extras)))
}

fn hi_above(lo: f64, hi: f64) -> bool {
    hi - lo > 1e-9 * hi.abs().max(1.0)
}
