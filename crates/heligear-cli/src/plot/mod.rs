//! Plots of a run: time histories, spectra, summary curves against the swept
//! parameter, bifurcation diagrams and phase portraits; the waterfall of a
//! pinion speed sweep; the Campbell diagram of a run's config, or of a
//! config file alone ([`plot_config`]).
//!
//! Every figure is drawn once, as SVG, with `plotters`; PNG is that SVG
//! rasterised by `resvg`. Text is measured (for the layout) and rasterised
//! (for PNG) with DejaVu Sans, embedded in the binary from
//! `assets/DejaVuSans.ttf` (Bitstream Vera licence, `assets/DejaVuSans-LICENSE.txt`),
//! so neither format depends on the fonts of the machine: SVG keeps its text
//! as `<text>` elements with `font-family="sans-serif"`.
//!
//! Each SVG also carries a small machine-readable manifest right after its
//! opening tag: one `<g class="heligear-panel">` per panel holding one empty
//! `<g class="heligear-series" data-label=".." data-points="N"/>` per series
//! drawn (N = finite points plotted, before thinning), and one
//! `<g class="heligear-mark" data-label=".." data-x="X"/>` per marked
//! frequency inside the axis (the shaft orders and sidebands of a spectrum
//! with per-tooth errors), so tests and scripts can check what a figure
//! shows without looking at pixels.
//!
//! Some figures add to their panel's manifest:
//!
//! - `campbell.svg`: one series per mode line (`mode N: F Hz, direction`,
//!   lowest first, as [`heligear_core::modal::modes`]), then one per mesh
//!   order line (`order K: f = K × z_p n/60`, K = 1, 2, 3), and one
//!   `<g class="heligear-mark" data-label=".." data-x="RPM" data-y="HZ"
//!   data-mode="N" data-order="K"/>` per crossing inside the speed range
//!   (`RPM = 60 f_N / (K z_p)`, written to full precision, as in
//!   `campbell.csv`: mode, frequency_hz, order, speed_rpm);
//! - `waterfall.svg`: per panel (channel) no series but
//!   `<g class="heligear-colorbar" data-min="DB" data-max="DB" data-unit="dB re 1 g"/>`
//!   (the colour scale's ends) and `<g class="heligear-cells"
//!   data-count="N" data-columns="C" data-rows="R"/>` (the cells drawn:
//!   one column per speed, R the most bins of a column);
//! - `summary_<column>.svg` of a family of more curves than the palette
//!   has colours (a sweep of two parameters, the second a number): the
//!   curves' series as usual and, in place of the legend, the colour bar
//!   of the second parameter,
//!   `<g class="heligear-colorbar" data-min=".." data-max=".." data-unit="path (unit)"/>`;
//! - `kv.svg` (a speed sweep of the physical form): `kv_peak` and `kv_rms`
//!   against pinion speed, one point per speed, with `kv_iso6336` as a
//!   line beside them where the run has it (the geometric form).
//!
//! The spectra of a run with per-tooth errors (a summary with the shaft
//! columns) mark the pinion and gear shaft orders 1 and 2 and the sidebands
//! of the mesh frequency at one shaft order, with the tooth counts read
//! from each spectrum's `pinion_order` and `gear_order` columns.
//!
//! - `figure`: formats, series, figures, rendering to files;
//! - `draw`: axes, ticks, legends, marks and series;
//! - `svg`: whole figures and panels as SVG text, the manifest, PNG;
//! - `run`: a finished run folder read back through the layout;
//! - `quantities`: the words and scales of the figures in the run's form
//!   (a dimensionless run is drawn in `τ`, `δ` and `δ″`, with its one
//!   channel);
//! - `case`, `summary`, `sections`, `monte_carlo`: the families of
//!   figures;
//! - `campbell`: the Campbell diagram and `campbell.csv` (the natural
//!   frequencies do not depend on speed in this model: horizontal lines);
//! - `waterfall`: the order map of a speed sweep;
//! - `colour`: the viridis scale and its colour bar (the waterfall's cells,
//!   a large family of summary curves);
//! - `kv`: the dynamic factor against speed.

mod campbell;
mod case;
mod colour;
mod draw;
mod figure;
mod kv;
mod monte_carlo;
mod quantities;
mod run;
mod sections;
mod summary;
mod svg;
#[cfg(test)]
mod tests;
mod waterfall;

use crate::BadInput;
use anyhow::{anyhow, bail, Context, Result};
use heligear_core::layout::{self, SpectrumColumn, SummarySchema};
use heligear_core::measures::{Measure, ShaftMeasure};
use heligear_core::system::map::CoordinateMap;
use heligear_core::Form;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

pub use campbell::plot_config;
use campbell::*;
use case::*;
use colour::*;
use draw::*;
use figure::*;
pub use figure::{render, render_panels, shaft_order_marks, Figure, Format, Mark, Series, Style};
use kv::*;
use monte_carlo::*;
use quantities::*;
use run::*;
use sections::*;
use summary::*;
use svg::*;
use waterfall::*;

/// What `heligear plot` draws from a run folder.
#[derive(Clone, Debug, PartialEq)]
pub struct PlotOptions {
    /// Time-history window: the last this many mesh periods (default 4).
    pub mesh_periods: usize,
    /// Upper limit of the spectra in mesh orders (default 6).
    pub max_order: f64,
    /// Summary column(s) to plot against the swept parameter, comma-separated
    /// (default: the five `*_rms_g` columns, and `torsional_mesh1_g`).
    pub column: Option<String>,
    /// Swept parameter on the horizontal axis (default: the first swept path).
    pub parameter: Option<String>,
    /// Channels of the time histories and spectra, comma-separated names
    /// (default: all the run's form has: five, or the torsional one of the
    /// dimensionless form).
    pub channels: Option<String>,
    /// Upper end of the Campbell diagram's speed range, rpm (default: the
    /// highest swept pinion speed, else twice the base speed).
    pub max_rpm: Option<f64>,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            mesh_periods: 4,
            max_order: 6.0,
            column: None,
            parameter: None,
            channels: None,
            max_rpm: None,
        }
    }
}

/// The channels named in `--channel` (comma-separated), every channel of
/// the run's map without it; a channel the map does not have is bad input.
fn chosen_channels(list: Option<&str>, map: &CoordinateMap) -> Result<Vec<usize>> {
    let all = || (0..map.channels.len()).collect::<Vec<_>>();
    let Some(list) = list else {
        return Ok(all());
    };
    let names = |m: &CoordinateMap| {
        m.channels
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut out = Vec::new();
    for name in list.split(',').map(str::trim) {
        let Some(c) = map.channel(name) else {
            // A channel of the physical form's map that this form drops.
            let physical = CoordinateMap::of_pair(Form::Physical);
            if map.form != Form::Physical && physical.channel(name).is_some() {
                return Err(BadInput(format!(
                    "--channel {name}: the {} form has no such channel (it has {})",
                    map.form.name(),
                    names(map)
                ))
                .into());
            }
            return Err(BadInput(format!(
                "--channel {name}: not a channel (expected one or more of {}, comma-separated)",
                names(map)
            ))
            .into());
        };
        if !out.contains(&c) {
            out.push(c);
        }
    }
    Ok(out)
}

/// Everything `heligear plot OUTDIR` draws from a finished run folder; returns the files written (into OUTDIR/plots/).
pub fn plot_run_dir(dir: &Path, format: Format, options: &PlotOptions) -> Result<Vec<PathBuf>> {
    if options.mesh_periods == 0 {
        return Err(BadInput("--mesh-periods: expected at least 1, got 0".into()).into());
    }
    if let Some(m) = options.max_rpm.filter(|m| !(m.is_finite() && *m > 0.0)) {
        return Err(BadInput(format!(
            "--max-rpm: expected a positive speed in rpm, got {m}"
        ))
        .into());
    }
    if options.max_order <= 0.0 || !options.max_order.is_finite() {
        return Err(BadInput(format!(
            "--max-order: expected a positive number of mesh orders, got {}",
            options.max_order
        ))
        .into());
    }
    let run = Run::load(dir)?;
    let channels = chosen_channels(options.channels.as_deref(), &run.map)?;
    let words = run.quantities();
    let out = dir.join("plots");
    fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut written = Vec::new();

    let cases = run.overlaid_cases();
    if !cases.is_empty() {
        let (time, spectra, phase) = case_figures(&run, &cases, options)?;
        let keep = |figs: Vec<Figure>| -> Vec<Figure> {
            figs.into_iter()
                .zip(0..run.map.channels.len())
                .filter(|(_, c)| channels.contains(c))
                .map(|(f, _)| f)
                .collect()
        };
        let (time, spectra) = (keep(time), keep(spectra));
        written.push(render_panels(
            &format!(
                "{}, last {} mesh periods",
                words.channels_heading(),
                options.mesh_periods
            ),
            &time,
            &out.join("time_histories"),
            format,
        )?);
        written.push(render_panels(
            &format!(
                "{} spectra up to mesh order {}",
                words.channels_heading(),
                sig(options.max_order, 4)
            ),
            &spectra,
            &out.join("spectra"),
            format,
        )?);
        written.push(render(&phase, &out.join("phase_portrait"), format)?);
    }

    let parameter = match &options.parameter {
        Some(p) if run.sweep_paths.contains(p) => Some(p.clone()),
        Some(p) => {
            return Err(BadInput(format!(
                "--parameter {p}: not a swept parameter of {} (swept: {})",
                run.summary.path.display(),
                if run.sweep_paths.is_empty() {
                    "none".to_string()
                } else {
                    run.sweep_paths.join(", ")
                }
            ))
            .into())
        }
        None => run.sweep_paths.first().cloned(),
    };
    if let Some(param) = &parameter {
        for (name, fig, colours) in summary_figures(&run, param, options)? {
            written.push(render_with(&fig, Some(&colours), &out.join(name), format)?);
        }
        if let Some(fig) = bifurcation_figure(&run, param)? {
            written.push(render(&fig, &out.join("bifurcation"), format)?);
        }
    } else if options.column.is_some() {
        return Err(BadInput(format!(
            "--column: {} has no swept parameter to plot a summary column against",
            run.summary.path.display()
        ))
        .into());
    }
    if run.monte_carlo {
        written.extend(monte_carlo_figures(&run, options, &out, format)?);
    }
    if let Some(fig) = poincare_section_figure(&run, &cases)? {
        written.push(render(&fig, &out.join("poincare_section"), format)?);
    }
    if written.is_empty() {
        return Err(BadInput(format!(
            "{}: nothing to plot: no case files (was the sweep run with --summary-only?) and no swept parameter",
            dir.display()
        ))
        .into());
    }
    if let Some(fig) = kv_figure(&run)? {
        written.push(render(&fig, &out.join("kv"), format)?);
    }
    if let Some(svg) = waterfall_svg(&run, options)? {
        let path = with_extension(&out.join("waterfall"), format);
        write_output(&svg, &path, format)?;
        written.push(path);
    }
    // The Campbell diagram of the run's config; a folder whose config does
    // not rebuild here (its data files moved, say) is drawn without it.
    let campbell = run.config().and_then(|c| match c {
        Some(config) => Campbell::of(&config, options.max_rpm, false),
        None => Ok(None),
    });
    match campbell {
        Ok(Some(c)) => written.extend(c.write(&out, format)?),
        Ok(None) => {}
        Err(e) if options.max_rpm.is_none() => {
            eprintln!("warning: {}: no Campbell diagram: {e:#}", dir.display())
        }
        Err(e) => return Err(e),
    }
    crate::files::record_owned(dir, &written)?;
    Ok(written)
}
