//! The figures of single runs: time histories, spectra, the phase portrait.

use super::*;

/// Time-history panels, spectrum panels and the phase portrait of `cases`.
pub(super) fn case_figures(
    run: &Run,
    cases: &[&CaseRow],
    options: &PlotOptions,
) -> Result<(Vec<Figure>, Vec<Figure>, Figure)> {
    let mut time: Vec<Figure> = Channel::ALL
        .iter()
        .map(|c| Figure {
            title: c.label().to_string(),
            x_label: "time in window, t − t₀ (ms)".into(),
            y_label: "acceleration (m/s²)".into(),
            series: Vec::new(),
            log_y: false,
            marks: Vec::new(),
        })
        .collect();
    let mut spectra: Vec<Figure> = Channel::ALL
        .iter()
        .map(|c| Figure {
            title: c.label().to_string(),
            x_label: "frequency (mesh orders)".into(),
            y_label: "amplitude (g)".into(),
            series: Vec::new(),
            log_y: false,
            marks: Vec::new(),
        })
        .collect();
    let mut phase = Figure {
        title: "Phase portrait of the transmission error".into(),
        x_label: "dynamic transmission error (µm)".into(),
        y_label: "its rate of change (mm/s)".into(),
        series: Vec::new(),
        log_y: false,
        marks: Vec::new(),
    };
    let mut mesh_frequencies = Vec::new();
    let mut teeth = Vec::new();
    for case in cases {
        let label = case.label();
        let spectrum = run.case_table(case, layout::SPECTRUM_FILE)?;
        let f_mesh = run.mesh_frequency_hz(spectrum.as_ref());
        mesh_frequencies.push(f_mesh);

        let ts = run
            .case_table(case, layout::TIMESERIES_FILE)?
            .ok_or_else(|| anyhow!("{}: no time series", case.name))?;
        let t = ts.numbers("time_s")?;
        let t_end = t
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f64::NAN, f64::max);
        if !t_end.is_finite() {
            bail!("{}: column time_s has no finite values", ts.path.display());
        }
        let t_start = match f_mesh {
            Some(f) => t_end - options.mesh_periods as f64 / f,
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
        let x_ms: Vec<f64> = t[first..].iter().map(|v| (v - t0) * 1e3).collect();
        for (fig, c) in time.iter_mut().zip(Channel::ALL) {
            let y = ts.numbers(&format!("{}_m_s2", c.name()))?;
            fig.series.push(Series {
                label: label.clone(),
                x: x_ms.clone(),
                y: y[first..].to_vec(),
                style: Style::Line,
            });
        }

        let te = ts.numbers("transmission_error_m")?;
        let rate = derivative(&t, &te);
        phase.series.push(Series {
            label: label.clone(),
            x: te.iter().map(|v| v * 1e6).collect(),
            y: rate.iter().map(|v| v * 1e3).collect(),
            style: Style::Line,
        });

        if let Some(sp) = &spectrum {
            teeth.push(Run::teeth(sp));
            let order = sp.numbers("mesh_order")?;
            let keep: Vec<usize> = (0..order.len())
                .filter(|&i| order[i] <= options.max_order * (1.0 + 1e-9))
                .collect();
            for (fig, c) in spectra.iter_mut().zip(Channel::ALL) {
                let y = sp.numbers(&format!("{}_g", c.name()))?;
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
            let label = format!("frequency (mesh orders; order 1 = {} Hz)", sig(*f, 4));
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
