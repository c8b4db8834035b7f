//! Tests of the figures and of reading run folders.

use super::*;

fn line(label: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        style: Style::Line,
    }
}

fn figure(series: Vec<Series>) -> Figure {
    Figure {
        title: "Test figure".into(),
        x_label: "time (ms)".into(),
        y_label: "acceleration (m/s²)".into(),
        series,
        log_y: false,
        marks: Vec::new(),
    }
}

fn manifest(svg: &str) -> Vec<(String, usize)> {
    let doc = roxmltree::Document::parse(svg).expect("valid XML");
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("heligear-series"))
        .map(|n| {
            (
                n.attribute("data-label").unwrap().to_string(),
                n.attribute("data-points").unwrap().parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn extension_matches_format() {
    assert_eq!(Format::Svg.extension(), "svg");
    assert_eq!(Format::Png.extension(), "png");
    assert_eq!(
        with_extension(Path::new("a/b.c/time"), Format::Png),
        PathBuf::from("a/b.c/time.png")
    );
}

#[test]
fn svg_lists_every_series_and_skips_non_finite_points() {
    let x: Vec<f64> = (0..10).map(f64::from).collect();
    let mut y = x.clone();
    y[3] = f64::NAN;
    y[7] = f64::INFINITY;
    let fig = figure(vec![
        line("a", x.clone(), y),
        line("b & <c>", x.clone(), x.iter().map(|v| -v).collect()),
    ]);
    let svg = svg_figure(&fig, None).unwrap();
    assert_eq!(
        manifest(&svg),
        vec![("a".to_string(), 8), ("b & <c>".to_string(), 10)]
    );
    // Legend text and axis titles are real text elements.
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect();
    for want in [
        "a",
        "b & <c>",
        "time (ms)",
        "acceleration (m/s²)",
        "Test figure",
    ] {
        assert!(texts.contains(&want), "{want} missing from {texts:?}");
    }
}

#[test]
fn empty_series_is_an_error_naming_it() {
    let fig = figure(vec![line(
        "pinion_y",
        vec![1.0, 2.0],
        vec![f64::NAN, f64::NAN],
    )]);
    let e = svg_figure(&fig, None).unwrap_err().to_string();
    assert!(
        e.contains("pinion_y") && e.contains("no finite values"),
        "{e}"
    );
    let fig = figure(vec![line("short", vec![1.0, 2.0], vec![1.0])]);
    let e = svg_figure(&fig, None).unwrap_err().to_string();
    assert!(
        e.contains("short") && e.contains("2 x values but 1 y values"),
        "{e}"
    );
}

#[test]
fn log_axis_skips_non_positive_values() {
    let mut fig = figure(vec![line(
        "s",
        vec![1.0, 2.0, 3.0, 4.0],
        vec![1e-3, 0.0, -1.0, 10.0],
    )]);
    fig.log_y = true;
    assert_eq!(
        manifest(&svg_figure(&fig, None).unwrap()),
        vec![("s".into(), 2)]
    );
    fig.series[0].y = vec![0.0, -1.0, 0.0, -2.0];
    let e = svg_figure(&fig, None).unwrap_err().to_string();
    assert!(e.contains("positive"), "{e}");
}

#[test]
fn a_single_point_and_a_constant_series_still_draw() {
    let fig = figure(vec![
        Series {
            label: "one".into(),
            x: vec![5.0],
            y: vec![2.0],
            style: Style::Points,
        },
        line("flat", vec![5.0, 5.0], vec![2.0, 2.0]),
    ]);
    assert_eq!(manifest(&svg_figure(&fig, None).unwrap()).len(), 2);
}

#[test]
fn panels_share_a_legend_when_they_show_the_same_cases() {
    let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let figs: Vec<Figure> = (0..5)
        .map(|k| {
            let mut f = figure(vec![
                line("case A", x.clone(), x.iter().map(|v| v.sin()).collect()),
                line("case B", x.clone(), x.iter().map(|v| v.cos()).collect()),
            ]);
            f.title = format!("channel {k}");
            f
        })
        .collect();
    let svg = svg_panels("Five channels", &figs).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let panels = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("heligear-panel"))
        .count();
    assert_eq!(panels, 5);
    assert_eq!(manifest(&svg).len(), 10);
    let legend_a = doc
        .descendants()
        .filter(|n| n.has_tag_name("text") && n.text().map(str::trim) == Some("case A"))
        .count();
    assert_eq!(legend_a, 1, "one shared legend");
}

#[test]
fn png_renders_with_the_embedded_font() {
    let fig = figure(vec![line("a", vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.5])]);
    let png = svg_to_png(&svg_figure(&fig, None).unwrap()).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // IHDR width and height, big-endian, at bytes 16..24.
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert_eq!(
        (w, h),
        (
            (WIDTH as f32 * PNG_SCALE) as u32,
            (HEIGHT as f32 * PNG_SCALE) as u32
        )
    );
}

#[test]
fn thinning_keeps_the_extremes_and_the_ends() {
    // 10_000 samples of a sine with one spike: the spike must survive.
    let mut run: Vec<(f64, f64)> = (0..10_000)
        .map(|i| (i as f64, (i as f64 * 0.01).sin()))
        .collect();
    run[4321].1 = 50.0;
    run[777].1 = -30.0;
    let t = thin(&run, 1000);
    assert!(t.len() <= 1002, "{}", t.len());
    assert_eq!(t.first(), run.first());
    assert_eq!(t.last(), run.last());
    assert!(t.contains(&(4321.0, 50.0)));
    assert!(t.contains(&(777.0, -30.0)));
    assert!(t.windows(2).all(|w| w[0].0 < w[1].0), "order kept");
}

#[test]
fn tick_labels_have_the_decimals_the_spacing_needs() {
    assert_eq!(tick_label(0.25, 0.05), "0.25");
    assert_eq!(tick_label(2.0, 0.5), "2");
    assert_eq!(tick_label(1500.0, 500.0), "1500");
    assert_eq!(tick_label(0.0, 0.1), "0");
    assert_eq!(tick_label(-0.0, 0.1), "0");
    // Zero but for rounding: the tick an axis reaches by adding steps.
    assert_eq!(tick_label(-1.1102230246251565e-16, 0.2), "0");
    assert_eq!(tick_label(-6e-17, 0.5), "0");
    assert_eq!(tick_label(-9e-19, 0.002), "0");
    assert_eq!(tick_label(2e-7, 1e-7), "2e-7");
    assert_eq!(tick_label(2.5e-5, 5e-6), "2.5e-5");
    assert_eq!(log_tick_label(100.0), "100");
    assert_eq!(log_tick_label(1e-4), "1e-4");
    assert_eq!(nice_step(10.0, 5), 2.0);
    assert_eq!(nice_step(0.7, 7), 0.1);
}

#[test]
fn csv_fields_may_be_quoted() {
    assert_eq!(
        split_csv("case-001,\"failed: step 3, \"\"x\"\" diverged\",1.5e0\r"),
        vec!["case-001", "failed: step 3, \"x\" diverged", "1.5e0"]
    );
}

#[test]
fn parameter_labels_carry_the_unit_of_the_key_name() {
    assert_eq!(
        parameter_label("operating.speed_rpm"),
        "operating.speed (rpm)"
    );
    assert_eq!(parameter_label("pitch_error.scale"), "pitch_error.scale");
    assert_eq!(parameter_label("mesh.backlash_um"), "mesh.backlash (µm)");
}

#[test]
fn derivative_of_a_line_is_its_slope() {
    let t = [0.0, 0.5, 1.0, 2.0];
    let y = [1.0, 2.0, 3.0, 5.0];
    assert_eq!(derivative(&t, &y), vec![2.0, 2.0, 2.0, 2.0]);
}

#[test]
fn unit_labels_tell_shaft_orders_and_sidebands_from_mesh_harmonics() {
    let cols = |c: &[&str]| c.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        column_unit_label(
            &CoordinateMap::of_pair(Form::Physical),
            &cols(&["torsional_mesh1_g", "pinion_y_mesh3_g"])
        ),
        "amplitude at the mesh harmonic (g)"
    );
    // `mesh1_minus_pinion1` names mesh1 but is a sideband.
    assert_eq!(
        column_unit_label(
            &CoordinateMap::of_pair(Form::Physical),
            &cols(&[
                "torsional_mesh1_minus_pinion1_g",
                "torsional_mesh1_plus_gear1_g",
                "gear_z_pinion2_g"
            ])
        ),
        "amplitude at the shaft order or sideband (g)"
    );
    assert_eq!(
        column_unit_label(
            &CoordinateMap::of_pair(Form::Physical),
            &cols(&["torsional_mesh1_g", "torsional_gear1_g"])
        ),
        "spectral amplitude (g)"
    );
    assert_eq!(
        column_unit_label(
            &CoordinateMap::of_pair(Form::Physical),
            &cols(&["separation_fraction", "backside_fraction"])
        ),
        "fraction of the recorded time (–)"
    );
    assert!(column_unit_label(
        &CoordinateMap::of_pair(Form::Physical),
        &cols(&["min_pair_contact_fraction"])
    )
    .contains("tooth pair"));
    assert_eq!(
        column_unit_label(
            &CoordinateMap::of_pair(Form::Physical),
            &cols(&["separation_fraction", "min_pair_contact_fraction"])
        ),
        "share (–)"
    );
}

#[test]
fn shaft_order_marks_sit_at_the_shaft_orders_and_sidebands() {
    let marks = shaft_order_marks(25, 40);
    let got: Vec<(&str, f64, bool)> = marks
        .iter()
        .map(|m| (m.label.as_str(), m.x, m.left))
        .collect();
    assert_eq!(
        got,
        [
            ("f_p", 0.04, false),
            ("2f_p", 0.08, false),
            ("f_g", 0.025, false),
            ("2f_g", 0.05, false),
            ("f_m-f_p", 0.96, true),
            ("f_m+f_p", 1.04, false),
            ("f_m-f_g", 0.975, true),
            ("f_m+f_g", 1.025, false),
        ]
    );
    // Drawn with their labels and listed in the manifest; marks outside the
    // axis are neither.
    let mut fig = figure(vec![Series {
        label: "spectrum".into(),
        x: vec![0.0, 0.5, 1.0, 1.5],
        y: vec![1.0, 2.0, 3.0, 4.0],
        style: Style::Stems,
    }]);
    fig.marks = marks;
    fig.marks.push(Mark {
        x: 7.0,
        label: "outside".into(),
        left: false,
    });
    let svg = svg_figure(&fig, None).unwrap();
    let doc = roxmltree::Document::parse(&svg).expect("valid XML");
    let listed: Vec<&str> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("heligear-mark"))
        .filter_map(|n| n.attribute("data-label"))
        .collect();
    assert_eq!(listed.len(), 8, "{listed:?}");
    assert!(!listed.contains(&"outside"));
    let texts: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .filter_map(|n| n.text())
        .map(str::trim)
        .collect();
    for l in ["f_p", "2f_g", "f_m-f_p", "f_m+f_g"] {
        assert!(texts.contains(&l), "{l} not in {texts:?}");
    }
    assert!(!texts.contains(&"outside"));
    // No marks: no mark elements at all.
    let plain = svg_figure(
        &figure(vec![line("a", vec![0.0, 1.0], vec![1.0, 2.0])]),
        None,
    )
    .unwrap();
    assert!(!plain.contains("heligear-mark"));
}
