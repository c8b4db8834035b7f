//! The figures of single runs: time histories, spectra, the phase portrait.

use super::*;

/// Time-history panels and spectrum panels (one per channel of the run's
/// form) and the phase portrait of `cases`.
pub(super) fn case_figures(
    run: &Run,
    cases: &[&CaseRow],
    options: &PlotOptions,
) -> Result<(Vec<Figure>, Vec<Figure>, Figure)> {
    let form = run.form;
    let words = run.quantities();
    let map = &*run.map;
    let channels: Vec<usize> = (0..map.channels.len()).collect();
    let panels = |y_label: &str| -> Vec<Figure> {
        channels
            .iter()
            .map(|&c| Figure {
                title: words.channel_title(map, c),
                x_label: String::new(),
                y_label: y_label.into(),
                series: Vec::new(),
                log_y: false,
                marks: Vec::new(),
            })
            .collect()
    };
    let time_axis = words.time_window();
    let mut time = panels(words.acceleration());
    for fig in &mut time {
        fig.x_label = time_axis.label.into();
    }
    let mut spectra = panels(words.amplitude());
    for fig in &mut spectra {
        fig.x_label = "frequency (mesh orders)".into();
    }
    let (te_axis, rate_axis) = (words.transmission_error(), words.transmission_error_rate());
    let mut phase = Figure {
        title: words.phase_title().into(),
        x_label: te_axis.label.into(),
        y_label: rate_axis.label.into(),
        series: Vec::new(),
        log_y: false,
        marks: Vec::new(),
    };
    let time_column = layout::Series::Time.name(map);
    let mut mesh_frequencies = Vec::new();
    let mut teeth = Vec::new();
    for case in cases {
        let label = case.label();
        let spectrum = run.case_table(case, layout::SPECTRUM_FILE)?;
        let f_mesh = run.mesh_frequency(spectrum.as_ref());
        mesh_frequencies.push(f_mesh);

        let ts = run
            .case_table(case, layout::TIMESERIES_FILE)?
            .ok_or_else(|| anyhow!("{}: no time series", case.name))?;
        let t = ts.numbers(&time_column)?;
        let t_end = t
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max);
        if !t_end.is_finite() {
            bail!(
                "{}: column {time_column} has no finite values",
                ts.path.display()
            );
        }
        let t_start = match f_mesh {
            Some(f) => t_end - options.mesh_periods as f64 / words.cycles_per_time_unit(f),
            None => f64::NEG_INFINITY,
        };
        let first = t
            .iter()
            .position(|&v| v >= t_start - 1e-12 * t_end.abs())
            .unwrap_or(0);
        let t0 = t[first..]
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::INFINITY, f64::min);
        let x: Vec<f64> = t[first..]
            .iter()
            .map(|v| (v - t0) * time_axis.factor)
            .collect();
        for (fig, &c) in time.iter_mut().zip(&channels) {
            let y = ts.numbers(&layout::Series::Acceleration(c).name(map))?;
            fig.series.push(Series {
                label: label.clone(),
                x: x.clone(),
                y: y[first..].to_vec(),
                style: Style::Line,
            });
        }

        // The dynamic transmission error as timeseries.csv writes it (the
        // transmission error less its record mean, in um or in b'); a
        // folder written before that column gives the transmission error
        // less its mean over the written window, in the same unit.
        let dte = layout::Series::DynamicTransmissionError(0).name(map);
        let te = if ts.index(&dte).is_some() {
            ts.numbers(&dte)?
        } else {
            let te = ts.numbers(&layout::Series::TransmissionError(0).name(map))?;
            let finite: Vec<f64> = te.iter().copied().filter(|v| v.is_finite()).collect();
            let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
            let unit = if form == Form::Physical { 1e6 } else { 1.0 };
            te.iter().map(|v| (v - mean) * unit).collect()
        };
        let rate = derivative(&t, &te);
        phase.series.push(Series {
            label: label.clone(),
            x: te.iter().map(|v| v * te_axis.factor).collect(),
            y: rate.iter().map(|v| v * rate_axis.factor).collect(),
            style: Style::Line,
        });

        if let Some(sp) = &spectrum {
            teeth.push(run.teeth(sp));
            let order = sp.numbers(&SpectrumColumn::MeshOrder.name(map))?;
            let keep: Vec<usize> = (0..order.len())
                .filter(|&i| order[i] <= options.max_order * (1.0 + 1e-9))
                .collect();
            for (fig, &c) in spectra.iter_mut().zip(&channels) {
                let y = sp.numbers(&SpectrumColumn::Amplitude(c).name(map))?;
                fig.series.push(Series {
                    label: label.clone(),
                    x: keep.iter().map(|&i| order[i]).collect(),
                    y: keep.iter().map(|&i| y[i]).collect(),
                    style: Style::Stems,
                });
            }
        }
    }
    if spectra[0].series.is_empty() {
        bail!(
            "{}: no spectrum.csv in the case folders",
            run.dir.join("cases").display()
        );
    }
    if let Some(Some(f)) = mesh_frequencies.first() {
        if mesh_frequencies
            .iter()
            .all(|g| g.is_some_and(|g| (g - f).abs() <= 1e-9 * f))
        {
            let label = words.mesh_order_axis(*f);
            for fig in &mut spectra {
                fig.x_label = label.clone();
            }
        }
    }
    // With per-tooth errors, the shaft orders and sidebands, when every
    // case drawn has the same tooth counts.
    if run.shaft_orders {
        if let Some(Some([zp, zg])) = teeth.first().copied() {
            if teeth.iter().all(|t| *t == Some([zp, zg])) {
                let marks = shaft_order_marks(zp, zg);
                for fig in &mut spectra {
                    fig.marks = marks.clone();
                }
            }
        }
    }
    for fig in &mut spectra {
        fig.log_y = spans_decades(fig, LOG_SPAN_DECADES);
    }
    Ok((time, spectra, phase))
}

/// A number with `digits` significant digits, without trailing zeros.
pub(super) fn sig(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (digits as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Central differences (one-sided at the ends) of `y` against `t`.
pub(super) fn derivative(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len().min(y.len());
    (0..n)
        .map(|i| {
            let a = i.saturating_sub(1);
            let b = (i + 1).min(n - 1);
            if a == b {
                f64::NAN
            } else {
                (y[b] - y[a]) / (t[b] - t[a])
            }
        })
        .collect()
}
