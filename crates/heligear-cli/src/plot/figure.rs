//! The figure model: formats, series, figures, and rendering them to files.

use super::*;

/// DejaVu Sans 2.37, unmodified.
pub(super) static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
pub(super) const FONT_NAME: &str = "DejaVu Sans";
pub(super) const FAMILY: &str = "sans-serif";

/// PNG pixels per SVG pixel: 1.5 keeps 1 px lines crisp when pasted into a report.
pub(super) const PNG_SCALE: f32 = 1.5;
/// Line series longer than this are thinned (min/max per bucket) to keep files small.
pub(super) const MAX_LINE_POINTS: usize = 4000;
/// Decades the positive values must span before a default figure uses a log axis.
pub(super) const LOG_SPAN_DECADES: f64 = 2.0;
/// A log axis shows at most this many decades below its largest value; smaller
/// positive values sit on the floor (numerical noise in a spectrum, say).
pub(super) const LOG_MAX_DECADES: f64 = 6.0;
/// Cases drawn on the same axes in time histories, spectra and phase portraits.
pub(super) const MAX_OVERLAID_CASES: usize = 4;

pub(super) const WIDTH: u32 = 1000;
pub(super) const HEIGHT: u32 = 600;
pub(super) const PANEL_HEIGHT: u32 = 300;
pub(super) const PANELS_TITLE_HEIGHT: u32 = 44;

/// Colour-blind-friendly (Okabe–Ito) first, then a few distinct extras.
pub(super) const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(127, 127, 127),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Output format of a figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics, text as `<text>` elements.
    Svg,
    /// Raster image rendered from the SVG with the embedded font.
    Png,
}

impl Format {
    /// File extension without the dot: `svg` or `png`.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Straight segments between consecutive finite points.
    Line,
    /// A dot per point.
    Points,
    /// Both.
    LinePoints,
    /// A vertical line from the bottom of the axis (or from zero, on a
    /// linear axis that contains it) to each point, with a dot on the
    /// visible ones: the usual picture of a line spectrum.
    Stems,
    /// A filled bar from zero (or the bottom of the axis) to each point,
    /// as wide as the closest spacing of the abscissae: a histogram's bins.
    Bars,
}

/// One labelled data set of a figure.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text; an empty label leaves the series out of the legend.
    pub label: String,
    /// Abscissae, same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates; non-finite points are skipped (a line breaks there).
    pub y: Vec<f64>,
    /// How the series is drawn.
    pub style: Style,
}

/// One set of axes.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title above the axes.
    pub title: String,
    /// Horizontal axis: quantity and unit, e.g. `time (ms)`.
    pub x_label: String,
    /// Vertical axis: quantity and unit.
    pub y_label: String,
    /// Data sets, drawn in order with the palette's colours.
    pub series: Vec<Series>,
    /// Logarithmic vertical axis; non-positive values are skipped then.
    pub log_y: bool,
    /// Frequencies marked with a thin vertical line and a short label (the
    /// shaft orders and sidebands of a spectrum); usually none.
    pub marks: Vec<Mark>,
}

/// A marked abscissa: a thin vertical line across the axes with a short
/// label at its top (drawn only where it falls inside the axis).
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// Where, in the units of the horizontal axis.
    pub x: f64,
    /// Short label, e.g. `f_p` or `f_m+f_g`.
    pub label: String,
    /// The label goes left of the line (a lower sideband), else right of it.
    pub left: bool,
}

/// The marks of a spectrum in mesh orders for a pair with per-tooth errors
/// and `z_p`, `z_g` teeth: the pinion and gear shaft orders 1 and 2
/// (`f_p`, `2f_p`, `f_g`, `2f_g`) and the sidebands of the mesh frequency at
/// one shaft order (`f_m-f_p`, `f_m+f_p`, `f_m-f_g`, `f_m+f_g`), in
/// [`ShaftMeasure::ALL`] order (the shaft columns of the summary).
pub fn shaft_order_marks(zp: usize, zg: usize) -> Vec<Mark> {
    ShaftMeasure::ALL
        .iter()
        .map(|&m| Mark {
            x: m.mesh_order(zp, zg),
            left: matches!(
                m,
                ShaftMeasure::Mesh1MinusPinion1 | ShaftMeasure::Mesh1MinusGear1
            ),
            label: match m {
                ShaftMeasure::Pinion1 => "f_p",
                ShaftMeasure::Pinion2 => "2f_p",
                ShaftMeasure::Gear1 => "f_g",
                ShaftMeasure::Gear2 => "2f_g",
                ShaftMeasure::Mesh1MinusPinion1 => "f_m-f_p",
                ShaftMeasure::Mesh1PlusPinion1 => "f_m+f_p",
                ShaftMeasure::Mesh1MinusGear1 => "f_m-f_g",
                ShaftMeasure::Mesh1PlusGear1 => "f_m+f_g",
            }
            .to_string(),
        })
        .collect()
}

/// One figure to a file (extension added from format). Returns the path written.
pub fn render(fig: &Figure, path_without_ext: &Path, format: Format) -> Result<PathBuf> {
    render_with(fig, None, path_without_ext, format)
}

/// [`render`] with the series coloured as `colours` says.
pub(super) fn render_with(
    fig: &Figure,
    colours: Option<&Colours>,
    path_without_ext: &Path,
    format: Format,
) -> Result<PathBuf> {
    let path = with_extension(path_without_ext, format);
    let svg = svg_figure(fig, colours).with_context(|| format!("drawing {}", path.display()))?;
    write_output(&svg, &path, format)?;
    Ok(path)
}

/// Several figures stacked as panels in one file (e.g. the five acceleration channels).
pub fn render_panels(
    title: &str,
    figs: &[Figure],
    path_without_ext: &Path,
    format: Format,
) -> Result<PathBuf> {
    let path = with_extension(path_without_ext, format);
    let svg = svg_panels(title, figs).with_context(|| format!("drawing {}", path.display()))?;
    write_output(&svg, &path, format)?;
    Ok(path)
}

pub(super) fn with_extension(path_without_ext: &Path, format: Format) -> PathBuf {
    let mut s = path_without_ext.as_os_str().to_owned();
    s.push(".");
    s.push(format.extension());
    PathBuf::from(s)
}

pub(super) fn write_output(svg: &str, path: &Path, format: Format) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).with_context(|| format!("creating {}", parent.display()))?;
    }
    let bytes = match format {
        Format::Svg => svg.as_bytes().to_vec(),
        Format::Png => svg_to_png(svg).with_context(|| format!("rendering {}", path.display()))?,
    };
    fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}
