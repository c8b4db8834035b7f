//! Whole figures to SVG text (one figure, or stacked panels), the manifest
//! each SVG carries (see the module docs), and SVG to PNG.

use super::*;

pub(super) fn svg_figure(fig: &Figure, colours: Option<&Colours>) -> Result<String> {
    register_font()?;
    let looks = match colours {
        Some(Colours::Palette(looks)) => Some(looks.as_slice()),
        _ => None,
    };
    let mut p = prepare(fig, looks)?;
    let scale = match colours {
        Some(Colours::Scale {
            scale,
            values,
            hollow,
        }) => {
            for (s, (&v, &h)) in p.series.iter_mut().zip(values.iter().zip(hollow)) {
                s.color = scale.colour_of(v);
                s.hollow = h;
            }
            Some(scale)
        }
        _ => None,
    };
    let mut buf = String::new();
    let mut extra = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        if let Some(scale) = scale {
            let (chart_area, bar_area) = root.split_horizontally(WIDTH - COLORBAR_WIDTH);
            draw_axes(&chart_area, &p, 18)?;
            extra = scale.draw(&bar_area)?;
        } else {
            let labels = legend_labels(&p);
            let lw = legend_width(&root, &labels);
            let (chart_area, legend_area) = root.split_horizontally(WIDTH - lw);
            draw_axes(&chart_area, &p, 18)?;
            draw_legend(&legend_area, &labels, 50)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(insert_manifest_with(buf, &fig.title, &[&p], &[extra]))
}

pub(super) fn svg_panels(title: &str, figs: &[Figure]) -> Result<String> {
    register_font()?;
    if figs.is_empty() {
        bail!("\"{title}\" has no panels");
    }
    let prepared = figs
        .iter()
        .map(|f| prepare(f, None))
        .collect::<Result<Vec<_>>>()?;
    let height = PANELS_TITLE_HEIGHT + PANEL_HEIGHT * figs.len() as u32;
    let labels: Vec<_> = prepared.iter().map(legend_labels).collect();
    // Panels that show the same data sets share one legend, in the first panel.
    let shared = labels
        .iter()
        .all(|l| l.iter().map(|x| &x.0).eq(labels[0].iter().map(|x| &x.0)));
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let lw = labels
            .iter()
            .map(|l| legend_width(&root, l))
            .max()
            .unwrap_or(0);
        let (top, body) = root.split_vertically(PANELS_TITLE_HEIGHT);
        top.draw(&Text::new(
            title.to_string(),
            ((WIDTH / 2) as i32, (PANELS_TITLE_HEIGHT / 2) as i32),
            text_style(21).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(draw_err)?;
        let panels = body.split_evenly((figs.len(), 1));
        for (k, (panel, p)) in panels.iter().zip(&prepared).enumerate() {
            let (chart_area, legend_area) = panel.split_horizontally(WIDTH - lw);
            draw_axes(&chart_area, p, 15)?;
            if !shared || k == 0 {
                draw_legend(&legend_area, &labels[k], 36)?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    let refs: Vec<&PreparedFigure> = prepared.iter().collect();
    Ok(insert_manifest(buf, title, &refs))
}

pub(super) fn xml_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            _ => out.push(c),
        }
    }
    out
}

/// Adds `<title>` and the manifest described in the module docs after the
/// opening `<svg>` tag.
pub(super) fn insert_manifest(svg: String, title: &str, panels: &[&PreparedFigure]) -> String {
    insert_manifest_with(svg, title, panels, &[])
}

/// [`insert_manifest`] with more elements in some panels: `extra[k]` goes
/// at the end of panel `k` (the crossings of a Campbell diagram, the
/// colour bar and cells of a waterfall).
pub(super) fn insert_manifest_with(
    svg: String,
    title: &str,
    panels: &[&PreparedFigure],
    extra: &[String],
) -> String {
    let mut m = String::new();
    let _ = write!(m, "\n<title>{}</title>", xml_attr(title));
    for (k, p) in panels.iter().enumerate() {
        let _ = write!(
            m,
            "\n<g class=\"heligear-panel\" data-index=\"{k}\" data-title=\"{}\" data-x-label=\"{}\" data-y-label=\"{}\" data-log-y=\"{}\">",
            xml_attr(&p.fig.title),
            xml_attr(&p.fig.x_label),
            xml_attr(&p.fig.y_label),
            p.fig.log_y
        );
        for s in &p.series {
            let _ = write!(
                m,
                "<g class=\"heligear-series\" data-label=\"{}\" data-points=\"{}\"/>",
                xml_attr(&s.label),
                s.points
            );
        }
        for mark in visible_marks(p) {
            let _ = write!(
                m,
                "<g class=\"heligear-mark\" data-label=\"{}\" data-x=\"{}\"/>",
                xml_attr(&mark.label),
                mark.x
            );
        }
        if let Some(e) = extra.get(k) {
            m.push_str(e);
        }
        m.push_str("</g>");
    }
    after_svg_tag(svg, &m)
}

/// `svg` with `text` inserted right after its opening `<svg ...>` tag
/// (unchanged when it has none).
pub(super) fn after_svg_tag(svg: String, text: &str) -> String {
    match svg
        .find("<svg")
        .and_then(|i| svg[i..].find('>').map(|j| i + j + 1))
    {
        Some(at) => {
            let mut out = String::with_capacity(svg.len() + text.len());
            out.push_str(&svg[..at]);
            out.push_str(text);
            out.push_str(&svg[at..]);
            out
        }
        None => svg,
    }
}

pub(super) fn svg_to_png(svg: &str) -> Result<Vec<u8>> {
    use resvg::{tiny_skia, usvg};
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    let fontdb = FONTS
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_font_data(FONT.to_vec());
            db.set_sans_serif_family(FONT_NAME);
            db.set_serif_family(FONT_NAME);
            db.set_monospace_family(FONT_NAME);
            Arc::new(db)
        })
        .clone();
    let options = usvg::Options {
        font_family: FONT_NAME.to_string(),
        fontdb,
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).context("parsing the SVG")?;
    let size = tree.size();
    let w = (size.width() * PNG_SCALE).ceil() as u32;
    let h = (size.height() * PNG_SCALE).ceil() as u32;
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| anyhow!("cannot allocate a {w}x{h} image"))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().context("encoding the PNG")
}
