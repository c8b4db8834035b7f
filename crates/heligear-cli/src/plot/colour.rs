//! The continuous colour scale (viridis) and its colour bar, shared by the
//! waterfall's cells and by a family of more curves than the palette has
//! colours (each curve coloured by its value of the second parameter).

use super::*;

/// Width of a colour bar's area, px.
pub(super) const COLORBAR_WIDTH: u32 = 120;

/// Viridis, sampled at nine evenly spaced stops.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t` in 0..=1 (clamped) on [`VIRIDIS`].
pub(super) fn colour(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A colour scale from `lo` (the darkest colour) to `hi` (the lightest),
/// labelled with its quantity and unit.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ColourScale {
    pub(super) label: String,
    pub(super) lo: f64,
    pub(super) hi: f64,
}

impl ColourScale {
    /// The scale spanning `values` (the finite ones); `None` without two
    /// distinct finite values.
    pub(super) fn spanning(label: String, values: &[f64]) -> Option<ColourScale> {
        let (lo, hi) = min_max(values.iter().copied().filter(|v| v.is_finite()));
        (lo < hi).then_some(ColourScale { label, lo, hi })
    }

    /// The colour of `v` on this scale.
    pub(super) fn colour_of(&self, v: f64) -> RGBColor {
        colour((v - self.lo) / (self.hi - self.lo))
    }

    /// Draws the bar into `area` (about [`COLORBAR_WIDTH`] wide, the height
    /// of the chart beside it) and returns its manifest element,
    /// `<g class="heligear-colorbar" data-min=".." data-max=".." data-unit=".."/>`.
    pub(super) fn draw(&self, area: &DrawingArea<SVGBackend, Shift>) -> Result<String> {
        let (lo, hi) = (self.lo, self.hi);
        let mut bar = ChartBuilder::on(area)
            .margin_top(30)
            .margin_bottom(52)
            .margin_right(6)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(draw_err)?;
        let step = nice_step(hi - lo, 6);
        let fmt = move |v: &f64| tick_label(*v, step);
        bar.configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .x_labels(0)
            .y_labels(7)
            .y_label_formatter(&fmt)
            .y_desc(self.label.as_str())
            .label_style(text_style(11))
            .axis_desc_style(text_style(12))
            .axis_style(RGBColor(60, 60, 60))
            .draw()
            .map_err(draw_err)?;
        const STEPS: usize = 64;
        // Each step reaches two pixels into the next, which is drawn over
        // it: no seams.
        let dy = {
            let (_, py) = bar.plotting_area().get_pixel_range();
            2.0 * (hi - lo) / (py.end - py.start).max(1) as f64
        };
        bar.draw_series((0..STEPS).map(|i| {
            let a = lo + (hi - lo) * i as f64 / STEPS as f64;
            let b = (lo + (hi - lo) * (i + 1) as f64 / STEPS as f64 + dy).min(hi);
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colour((i as f64 + 0.5) / STEPS as f64).filled(),
            )
        }))
        .map_err(draw_err)?;
        Ok(format!(
            "<g class=\"heligear-colorbar\" data-min=\"{lo}\" data-max=\"{hi}\" data-unit=\"{}\"/>",
            xml_attr(&self.label)
        ))
    }
}
