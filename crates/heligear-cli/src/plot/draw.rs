//! Drawing a figure with plotters: axes, ticks, legends, marks and series
//! (whole figures, the manifest and PNG are in `svg`).

use super::*;

pub(super) fn register_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("the embedded font {FONT_NAME} could not be loaded")
    }
}

pub(super) fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting backend: {e}")
}

/// A series reduced to what is drawn: finite (and, on a log axis, positive)
/// points in runs that a line may join.
pub(super) struct Prepared {
    pub(super) label: String,
    pub(super) style: Style,
    pub(super) color: RGBColor,
    /// Hollow dots and a thin line: the second of two series that share a colour.
    pub(super) hollow: bool,
    pub(super) runs: Vec<Vec<(f64, f64)>>,
    pub(super) points: usize,
}

/// Colours of the series of a figure (palette indices), when some share one:
/// `(palette index, hollow)` per series.
pub(super) type Looks = [(usize, bool)];

/// How the series of a figure are coloured, when not one palette colour
/// each in order.
pub(super) enum Colours {
    /// A palette index and hollowness per series ([`Looks`]).
    Palette(Vec<(usize, bool)>),
    /// Each series coloured on a scale by a value of its own (`values`),
    /// hollow where `hollow` says; a colour bar replaces the legend.
    Scale {
        scale: ColourScale,
        values: Vec<f64>,
        hollow: Vec<bool>,
    },
}

pub(super) struct PreparedFigure<'a> {
    pub(super) fig: &'a Figure,
    pub(super) series: Vec<Prepared>,
    pub(super) x_range: (f64, f64),
    pub(super) y_range: (f64, f64),
}

pub(super) fn prepare<'a>(fig: &'a Figure, looks: Option<&Looks>) -> Result<PreparedFigure<'a>> {
    if fig.series.is_empty() {
        bail!("figure \"{}\" has no series", fig.title);
    }
    let mut series = Vec::with_capacity(fig.series.len());
    for (i, s) in fig.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            bail!(
                "figure \"{}\": series \"{}\" has {} x values but {} y values",
                fig.title,
                s.label,
                s.x.len(),
                s.y.len()
            );
        }
        let keep = |x: f64, y: f64| x.is_finite() && y.is_finite() && (!fig.log_y || y > 0.0);
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut current = Vec::new();
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if keep(x, y) {
                current.push((x, y));
            } else if !current.is_empty() {
                runs.push(std::mem::take(&mut current));
            }
        }
        if !current.is_empty() {
            runs.push(current);
        }
        let points: usize = runs.iter().map(Vec::len).sum();
        if points == 0 {
            let what = if fig.log_y {
                "finite positive values (the vertical axis is logarithmic)"
            } else {
                "finite values"
            };
            bail!(
                "figure \"{}\": series \"{}\" has no {what} ({} points given)",
                fig.title,
                s.label,
                s.y.len()
            );
        }
        series.push(Prepared {
            label: s.label.clone(),
            style: s.style,
            color: PALETTE[looks.and_then(|l| l.get(i)).map_or(i, |l| l.0) % PALETTE.len()],
            hollow: looks.and_then(|l| l.get(i)).is_some_and(|l| l.1),
            runs,
            points,
        });
    }
    let all = || series.iter().flat_map(|s| s.runs.iter().flatten());
    let (mut x0, mut x1) = min_max(all().map(|p| p.0));
    let (mut y0, mut y1) = min_max(all().map(|p| p.1));
    if fig.log_y {
        y0 = y0.max(y1 / 10f64.powf(LOG_MAX_DECADES));
        let (a, b) = pad_range(y0.log10(), y1.log10(), 0.05);
        y0 = 10f64.powf(a);
        y1 = 10f64.powf(b);
        for s in &mut series {
            for p in s.runs.iter_mut().flatten() {
                p.1 = p.1.max(y0);
            }
        }
    } else {
        let bars = series.iter().any(|s| s.style == Style::Bars);
        if bars && y0 >= 0.0 {
            // Bars stand on zero.
            (y0, y1) = (0.0, pad_range(0.0, y1, 0.05).1);
        } else {
            (y0, y1) = pad_range(y0, y1, 0.05);
        }
    }
    (x0, x1) = pad_range(x0, x1, 0.0);
    if let Some(w) = series
        .iter()
        .filter(|s| s.style == Style::Bars)
        .map(bar_width)
        .reduce(f64::max)
    {
        (x0, x1) = (x0 - w / 2.0, x1 + w / 2.0);
    }
    for s in &mut series {
        if s.style == Style::Line {
            for run in &mut s.runs {
                if run.len() > MAX_LINE_POINTS {
                    *run = thin(run, MAX_LINE_POINTS);
                }
            }
        }
    }
    // Values near the largest double leave an axis no room for its margin
    // and ticks (the tick loop would never end): refused, not drawn.
    for (axis, v) in [("x", x0), ("x", x1), ("y", y0), ("y", y1)] {
        if !(v.is_finite() && v.abs() <= MAX_DRAWN_MAGNITUDE) {
            let largest = series
                .iter()
                .flat_map(|s| s.runs.iter().flatten())
                .map(|p| if axis == "x" { p.0 } else { p.1 })
                .fold(0.0f64, |m, v| m.max(v.abs()));
            return Err(crate::BadInput(format!(
                "figure \"{}\": its {axis} values reach {largest:e}, beyond the {MAX_DRAWN_MAGNITUDE:e} an axis can draw",
                fig.title
            ))
            .into());
        }
    }
    Ok(PreparedFigure {
        fig,
        series,
        x_range: (x0, x1),
        y_range: (y0, y1),
    })
}

/// The largest magnitude an axis draws: far beyond any physical result, and
/// far enough below `f64::MAX` for the axis's margin and ticks.
const MAX_DRAWN_MAGNITUDE: f64 = 1e300;

/// The width of a bar series' bars: the closest spacing of its abscissae
/// (1 for a single bar).
pub(super) fn bar_width(s: &Prepared) -> f64 {
    let mut x: Vec<f64> = s.runs.iter().flatten().map(|p| p.0).collect();
    x.sort_by(f64::total_cmp);
    x.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .reduce(f64::min)
        .unwrap_or(1.0)
}

pub(super) fn min_max(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}

/// Widens `[lo, hi]` by `frac` of its width on both sides, and gives a
/// degenerate range (one value) a width so that the axis can be drawn.
pub(super) fn pad_range(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let width = hi - lo;
    if width > 0.0 && width.is_finite() {
        let pad = width * frac;
        (lo - pad, hi + pad)
    } else {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
        (lo - half, hi + half)
    }
}

/// Keeps the first and last point and, in each of `max_points / 2` buckets of
/// consecutive points, the lowest and highest in their original order: peaks
/// survive, which is what an acceleration trace is read for.
pub(super) fn thin(run: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let buckets = (max_points / 2).max(1);
    let size = run.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max_points + 2);
    for chunk in run.chunks(size) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    if out.first() != run.first() {
        out.insert(0, run[0]);
    }
    if out.last() != run.last() {
        out.push(run[run.len() - 1]);
    }
    out
}

/// Tick labels with as many decimals as the tick spacing needs. A tick
/// that is zero but for rounding (`-1e-16` on an axis from -1 in steps of
/// 0.2) is `0`.
pub(super) fn tick_label(v: f64, step: f64) -> String {
    let noise = step.is_finite() && v.abs() <= step.abs() * 1e-9;
    if v == 0.0 || !v.is_finite() || noise {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let digits = ((a.log10().floor() - step.abs().log10().floor()).max(0.0) as usize).min(4);
        let s = format!("{v:.digits$e}");
        return s;
    }
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        3
    };
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

pub(super) fn log_tick_label(v: f64) -> String {
    if (1e-2..1e4).contains(&v.abs()) {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        let s = format!("{v:.1e}");
        s.replace(".0e", "e")
    }
}

pub(super) fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size as f64).into_font()).color(&BLACK)
}

pub(super) type LegendEntry = (String, Style, RGBColor, bool);

pub(super) fn legend_labels(p: &PreparedFigure) -> Vec<LegendEntry> {
    p.series
        .iter()
        .filter(|s| !s.label.is_empty())
        .map(|s| (s.label.clone(), s.style, s.color, s.hollow))
        .collect()
}

pub(super) const LEGEND_MAX_WIDTH: u32 = 300;
pub(super) const LEGEND_SWATCH: i32 = 26;
pub(super) const LEGEND_ROW: i32 = 20;

pub(super) fn legend_width(area: &DrawingArea<SVGBackend, Shift>, labels: &[LegendEntry]) -> u32 {
    if labels.is_empty() {
        return 0;
    }
    let style = text_style(13);
    let widest = labels
        .iter()
        .map(|(l, ..)| {
            area.estimate_text_size(l, &style)
                .map(|s| s.0)
                .unwrap_or(200)
        })
        .max()
        .unwrap_or(0);
    (widest + LEGEND_SWATCH as u32 + 30).min(LEGEND_MAX_WIDTH)
}

pub(super) fn draw_legend(
    area: &DrawingArea<SVGBackend, Shift>,
    labels: &[LegendEntry],
    top: i32,
) -> Result<()> {
    let style = text_style(13).pos(Pos::new(HPos::Left, VPos::Center));
    let (w, _) = area.dim_in_pixel();
    let max_text = w as i32 - LEGEND_SWATCH - 24;
    for (k, (label, series_style, color, hollow)) in labels.iter().enumerate() {
        let y = top + k as i32 * LEGEND_ROW;
        let x = 10;
        let mid = x + (LEGEND_SWATCH - 4) / 2;
        match series_style {
            Style::Line | Style::LinePoints => {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + LEGEND_SWATCH - 4, y)],
                    color.stroke_width(if *hollow { 1 } else { 2 }),
                ))
                .map_err(draw_err)?;
            }
            Style::Stems => {
                area.draw(&PathElement::new(
                    vec![(mid, y + 7), (mid, y - 4)],
                    color.stroke_width(2),
                ))
                .map_err(draw_err)?;
            }
            Style::Bars => {
                area.draw(&Rectangle::new(
                    [(mid - 6, y - 6), (mid + 6, y + 6)],
                    color.mix(0.55).filled(),
                ))
                .map_err(draw_err)?;
            }
            Style::Points => {}
        }
        if !matches!(series_style, Style::Line | Style::Bars) {
            let dot = if *hollow {
                color.stroke_width(1)
            } else {
                color.filled()
            };
            let cy = if *series_style == Style::Stems {
                y - 4
            } else {
                y
            };
            area.draw(&Circle::new((mid, cy), 3, dot))
                .map_err(draw_err)?;
        }
        let text = fit_text(area, label, &style, max_text);
        area.draw(&Text::new(text, (x + LEGEND_SWATCH + 2, y), style.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Shortens a label with an ellipsis until it fits `max` pixels.
pub(super) fn fit_text(
    area: &DrawingArea<SVGBackend, Shift>,
    text: &str,
    style: &TextStyle,
    max: i32,
) -> String {
    let fits = |t: &str| {
        area.estimate_text_size(t, style)
            .map(|s| s.0 as i32 <= max)
            .unwrap_or(true)
    };
    if fits(text) {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while chars.len() > 1 {
        chars.pop();
        let t: String = chars.iter().collect::<String>() + "…";
        if fits(&t) {
            return t;
        }
    }
    text.to_string()
}

/// Draws one figure's axes and series into `area` (legend handled by the caller).
/// The frame of every chart with numeric axes: its margins and the room
/// of the tick labels (a caption is added by the caller).
pub(super) fn chart_frame<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
) -> ChartBuilder<'a, 'b, SVGBackend<'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(6)
        .margin_left(10)
        .margin_right(14)
        .x_label_area_size(48)
        .y_label_area_size(84);
    builder
}

pub(super) fn draw_axes(
    area: &DrawingArea<SVGBackend, Shift>,
    p: &PreparedFigure,
    title_size: u32,
) -> Result<()> {
    let (x0, x1) = p.x_range;
    let (y0, y1) = p.y_range;
    let mut builder = chart_frame(area);
    if !p.fig.title.is_empty() {
        builder.caption(&p.fig.title, text_style(title_size));
    }
    let x_step = nice_step(x1 - x0, 8);
    if p.fig.log_y {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(draw_err)?;
        configure_mesh(&mut chart, p, x_step, None)?;
        draw_mark_lines(&mut chart, p)?;
        draw_series(&mut chart, p)?;
        draw_mark_labels(&mut chart, area, p)?;
    } else {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err)?;
        let y_step = nice_step(y1 - y0, 6);
        configure_mesh(&mut chart, p, x_step, Some(y_step))?;
        draw_mark_lines(&mut chart, p)?;
        draw_series(&mut chart, p)?;
        draw_mark_labels(&mut chart, area, p)?;
    }
    Ok(())
}

/// Grey of the marks' lines and labels.
const MARK_COLOR: RGBColor = RGBColor(110, 110, 110);
/// Rows of mark labels at the top of the axes, at most.
const MARK_ROWS: usize = 4;
/// Height of a row of mark labels, px.
const MARK_ROW: i32 = 13;

/// The marks of a figure that fall inside its horizontal range.
pub(super) fn visible_marks<'a>(p: &'a PreparedFigure) -> impl Iterator<Item = &'a Mark> + 'a {
    let (x0, x1) = p.x_range;
    p.fig
        .marks
        .iter()
        .filter(move |m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
}

/// The marks' thin vertical lines, under the series.
pub(super) fn draw_mark_lines<Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, Y>>,
    p: &PreparedFigure,
) -> Result<()>
where
    Y: Ranged<ValueType = f64>,
{
    let (y0, y1) = p.y_range;
    chart
        .draw_series(
            visible_marks(p)
                .map(|m| PathElement::new(vec![(m.x, y0), (m.x, y1)], MARK_COLOR.stroke_width(1))),
        )
        .map_err(draw_err)?;
    Ok(())
}

/// The marks' labels at the top of the axes, over the series: each beside
/// its line on its side (the other side where it would leave the axes),
/// in the first of
/// [`MARK_ROWS`] rows where it clears the labels already placed, so that
/// marks a few pixels apart (a shaft order and its double, the sidebands
/// of the mesh frequency) stay readable.
pub(super) fn draw_mark_labels<Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, Y>>,
    area: &DrawingArea<SVGBackend, Shift>,
    p: &PreparedFigure,
) -> Result<()>
where
    Y: Ranged<ValueType = f64>,
{
    let y1 = p.y_range.1;
    let mut marks: Vec<&Mark> = visible_marks(p).collect();
    if marks.is_empty() {
        return Ok(());
    }
    marks.sort_by(|a, b| a.x.total_cmp(&b.x));
    let (left, right) = {
        let r = chart.plotting_area().get_pixel_range().0;
        (r.start, r.end)
    };
    let style = text_style(11).color(&MARK_COLOR);
    let mut row_end = [i32::MIN; MARK_ROWS];
    for m in marks {
        let (px, _) = chart.backend_coord(&(m.x, y1));
        let w = area
            .estimate_text_size(&m.label, &style)
            .map_or(40, |s| s.0 as i32);
        let left_of_line = if m.left {
            px - 3 - w >= left
        } else {
            px + 3 + w > right
        };
        let start = if left_of_line { px - 3 - w } else { px + 3 };
        let row = (0..MARK_ROWS)
            .find(|&r| start > row_end[r] + 3)
            .unwrap_or_else(|| (0..MARK_ROWS).min_by_key(|&r| row_end[r]).unwrap_or(0));
        row_end[row] = start + w;
        let pos = if left_of_line {
            Pos::new(HPos::Right, VPos::Top)
        } else {
            Pos::new(HPos::Left, VPos::Top)
        };
        let dx = if left_of_line { -3 } else { 3 };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((m.x, y1))
                    + Text::new(
                        m.label.clone(),
                        (dx, 2 + row as i32 * MARK_ROW),
                        style.clone().pos(pos),
                    ),
            ))
            .map_err(draw_err)?;
    }
    Ok(())
}

pub(super) fn configure_mesh<Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, Y>>,
    p: &PreparedFigure,
    x_step: f64,
    y_step: Option<f64>,
) -> Result<()>
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let x_fmt = move |v: &f64| tick_label(*v, x_step);
    let y_fmt = move |v: &f64| match y_step {
        Some(step) => tick_label(*v, step),
        None => log_tick_label(*v),
    };
    chart
        .configure_mesh()
        .x_desc(p.fig.x_label.as_str())
        .y_desc(p.fig.y_label.as_str())
        .x_labels(9)
        .y_labels(7)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(text_style(12))
        .axis_desc_style(text_style(14))
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .max_light_lines(4)
        .axis_style(RGBColor(60, 60, 60))
        .draw()
        .map_err(draw_err)
}

pub(super) fn draw_series<Y>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, Cartesian2d<RangedCoordf64, Y>>,
    p: &PreparedFigure,
) -> Result<()>
where
    Y: Ranged<ValueType = f64>,
{
    let (y0, y1) = p.y_range;
    let stem_base = if !p.fig.log_y && y0 < 0.0 && y1 > 0.0 {
        0.0
    } else {
        y0
    };
    // A stem shorter than this is not worth a dot (a spectrum's noise floor).
    let visible = |y: f64| {
        if p.fig.log_y {
            y > y0 * 3.0
        } else {
            (y - stem_base).abs() > 0.01 * (y1 - y0)
        }
    };
    for s in &p.series {
        let color = s.color;
        let width = if s.hollow { 1 } else { 2 };
        match s.style {
            Style::Line | Style::LinePoints => {
                for run in &s.runs {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            run.clone(),
                            color.stroke_width(if s.style == Style::Line { width } else { 1 }),
                        )))
                        .map_err(draw_err)?;
                }
            }
            Style::Stems => {
                chart
                    .draw_series(
                        s.runs
                            .iter()
                            .flatten()
                            .filter(|p| visible(p.1))
                            .map(|&(x, y)| {
                                PathElement::new(
                                    vec![(x, stem_base), (x, y)],
                                    color.stroke_width(width),
                                )
                            }),
                    )
                    .map_err(draw_err)?;
            }
            Style::Bars => {
                let half = bar_width(s) / 2.0;
                let base = if !p.fig.log_y && y0 <= 0.0 && y1 >= 0.0 {
                    0.0
                } else {
                    y0
                };
                let bars = || s.runs.iter().flatten();
                chart
                    .draw_series(bars().map(|&(x, y)| {
                        Rectangle::new([(x - half, base), (x + half, y)], color.mix(0.55).filled())
                    }))
                    .map_err(draw_err)?;
                chart
                    .draw_series(bars().map(|&(x, y)| {
                        Rectangle::new([(x - half, base), (x + half, y)], color.stroke_width(1))
                    }))
                    .map_err(draw_err)?;
            }
            Style::Points => {}
        }
        if !matches!(s.style, Style::Line | Style::Bars) {
            let radius: u32 = match s.points {
                _ if s.style == Style::Stems => 3,
                0..=300 => 3,
                301..=3000 => 2,
                _ => 1,
            };
            let dot = if s.hollow {
                color.stroke_width(1)
            } else {
                color.filled()
            };
            chart
                .draw_series(
                    s.runs
                        .iter()
                        .flatten()
                        .filter(|p| s.style != Style::Stems || visible(p.1))
                        .map(|&(x, y)| Circle::new((x, y), radius, dot)),
                )
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// A round tick spacing (1, 2 or 5 times a power of ten) giving about `n` ticks.
pub(super) fn nice_step(width: f64, n: usize) -> f64 {
    if width <= 0.0 || !width.is_finite() {
        return 1.0;
    }
    let raw = width / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let f = if r < 1.5 {
        1.0
    } else if r < 3.5 {
        2.0
    } else if r < 7.5 {
        5.0
    } else {
        10.0
    };
    f * mag
}
