//! The Campbell diagram: the natural frequencies of the linearised model
//! ([`modal::modes`]) against pinion speed, with the mesh-order lines
//! `f = k z_p n / 60` and the resonance speeds `n = 60 f_n / (k z_p)` where
//! an order line meets a natural frequency.
//!
//! The linearised model has the mean mesh stiffness, which depends neither
//! on speed nor on load, so its natural frequencies are horizontal lines.
//! The speed range is the swept pinion speeds (`operating.speed_rpm`) of
//! the config, else 0 to twice its base speed; `--max-rpm` sets its upper
//! end. The modes are those of the base case (the config without its
//! sweep, continuation and Monte Carlo tables).

use super::*;
use heligear_core::modal::{self, Mode};
use heligear_core::Config;

/// The swept path of the pinion speed.
pub(super) const SPEED_PATH: &str = "operating.speed_rpm";
/// The mesh orders drawn.
pub(super) const ORDERS: [u32; 3] = [1, 2, 3];

/// Where a mesh-order line meets a natural frequency.
pub(super) struct Crossing {
    /// 1-based, lowest first.
    pub(super) mode: usize,
    pub(super) frequency_hz: f64,
    pub(super) order: u32,
    pub(super) speed_rpm: f64,
}

/// What the diagram shows.
pub(super) struct Campbell {
    pub(super) modes: Vec<Mode>,
    pub(super) teeth: u32,
    /// Pinion speeds, rpm.
    pub(super) range: (f64, f64),
    pub(super) crossings: Vec<Crossing>,
}

impl Campbell {
    /// The diagram of `config`: its base case's modes over its speed range
    /// (`max_rpm` sets the upper end). `Ok(None)` for a dimensionless
    /// config when `refuse_dimensionless` is false.
    pub(super) fn of(
        config: &Config,
        max_rpm: Option<f64>,
        refuse_dimensionless: bool,
    ) -> Result<Option<Campbell>> {
        let name = config.source_name().to_string();
        let study = config
            .study_noting_step_guard()
            .map_err(|e| BadInput(e.to_string()))?;
        if study.form() == Form::Dimensionless {
            if refuse_dimensionless {
                return Err(BadInput(format!(
                    "{name}: [dimensionless]: the Campbell diagram is drawn in rpm and Hz, and a dimensionless config has no pinion speed nor teeth (its one natural frequency is Ω/ω_n = 1, where the response of its run folder's summary curves peaks)"
                ))
                .into());
            }
            return Ok(None);
        }
        let speeds: Vec<f64> = (0..study.case_count())
            .filter_map(|i| {
                study
                    .case_values(i)
                    .iter()
                    .find(|v| v.path == SPEED_PATH)
                    .and_then(|v| v.number)
            })
            .filter(|v| v.is_finite())
            .collect();
        let mut table = config.table().clone();
        for key in ["sweep", "continuation", "monte_carlo"] {
            table.remove(key);
        }
        let base = config
            .with_table(table)
            .study_noting_step_guard()
            .map_err(|e| BadInput(e.to_string()))?;
        let pair = &base.case(0).pair;
        let (lo, hi) = if speeds.is_empty() {
            (0.0, 2.0 * pair.pinion_speed_rpm)
        } else {
            min_max(speeds.iter().copied())
        };
        let hi = match max_rpm {
            Some(m) if !(m.is_finite() && m > lo) => {
                return Err(BadInput(format!(
                    "--max-rpm {m}: expected a speed above the lowest of the range, {lo} rpm"
                ))
                .into())
            }
            Some(m) => m,
            None => hi,
        };
        if !(hi > lo && hi.is_finite()) {
            return Err(BadInput(format!(
                "{name}: operating.speed_rpm: the speed range {lo} to {hi} rpm is empty; give --max-rpm"
            ))
            .into());
        }
        let modes = modal::modes(pair);
        let teeth = pair.pinion.teeth;
        let mut crossings = Vec::new();
        for (i, m) in modes.iter().enumerate() {
            for k in ORDERS {
                let f = m.frequency_hz;
                let speed = 60.0 * f / (k as f64 * teeth as f64);
                if f > 0.0 && speed >= lo && speed <= hi {
                    crossings.push(Crossing {
                        mode: i + 1,
                        frequency_hz: f,
                        order: k,
                        speed_rpm: speed,
                    });
                }
            }
        }
        Ok(Some(Campbell {
            modes,
            teeth,
            range: (lo, hi),
            crossings,
        }))
    }

    /// The label of mode `i` (0-based): number, frequency and the
    /// direction with most of its kinetic energy.
    fn mode_label(&self, i: usize) -> String {
        let m = &self.modes[i];
        format!(
            "mode {}: {} Hz, {}",
            i + 1,
            sig(m.frequency_hz, 4),
            m.dominant
        )
    }

    fn order_label(&self, k: u32) -> String {
        format!("order {k}: f = {k} × {} n/60", self.teeth)
    }

    /// `campbell.csv`: mode, frequency_hz, order, speed_rpm, one row per
    /// crossing inside the range.
    pub(super) fn csv(&self) -> String {
        let mut s = String::from("mode,frequency_hz,order,speed_rpm\n");
        for c in &self.crossings {
            let _ = writeln!(
                s,
                "{},{},{},{}",
                c.mode, c.frequency_hz, c.order, c.speed_rpm
            );
        }
        s
    }

    /// The diagram as SVG with its manifest: one series per mode line, then
    /// one per order line, and one `heligear-mark` per crossing.
    pub(super) fn svg(&self) -> Result<String> {
        register_font()?;
        let (x0, x1) = self.range;
        let f_max = self
            .modes
            .iter()
            .map(|m| m.frequency_hz)
            .fold(0.0, f64::max);
        let zp = self.teeth as f64;
        let k_max = *ORDERS.last().unwrap_or(&1) as f64;
        let y1 = if f_max > 0.0 { 1.15 * f_max } else { 1.0 }.max(1.05 * k_max * zp * x0 / 60.0);
        let mut series = Vec::new();
        for (i, m) in self.modes.iter().enumerate() {
            series.push(Series {
                label: self.mode_label(i),
                x: vec![x0, x1],
                y: vec![m.frequency_hz; 2],
                style: Style::Line,
            });
        }
        for k in ORDERS {
            let slope = k as f64 * zp / 60.0;
            let end = x1.min(y1 / slope);
            series.push(Series {
                label: self.order_label(k),
                x: vec![x0, end],
                y: vec![slope * x0, slope * end],
                style: Style::Line,
            });
        }
        let fig = Figure {
            title: format!(
                "Campbell diagram: natural frequencies and mesh orders 1 to {} (z_p = {})",
                ORDERS.len(),
                self.teeth
            ),
            x_label: "pinion speed (rpm)".into(),
            y_label: "frequency (Hz)".into(),
            series,
            log_y: false,
            marks: Vec::new(),
        };
        let looks: Vec<(usize, bool)> = (0..self.modes.len())
            .map(|i| (i % 6, false))
            .chain((0..ORDERS.len()).map(|k| (6 + k, true)))
            .collect();
        let mut p = prepare(&fig, Some(&looks))?;
        p.x_range = (x0, x1);
        p.y_range = (0.0, y1);
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
            root.fill(&WHITE).map_err(draw_err)?;
            let labels = legend_labels(&p);
            let lw = legend_width(&root, &labels);
            let (chart_area, legend_area) = root.split_horizontally(WIDTH - lw);
            let mut chart = chart_frame(&chart_area)
                .caption(&fig.title, text_style(18))
                .build_cartesian_2d(x0..x1, 0.0..y1)
                .map_err(draw_err)?;
            configure_mesh(
                &mut chart,
                &p,
                nice_step(x1 - x0, 8),
                Some(nice_step(y1, 6)),
            )?;
            draw_series(&mut chart, &p)?;
            let style = text_style(10).pos(Pos::new(HPos::Left, VPos::Bottom));
            chart
                .draw_series(self.crossings.iter().map(|c| {
                    EmptyElement::at((c.speed_rpm, c.frequency_hz))
                        + Circle::new((0, 0), 4, BLACK.filled())
                        + Text::new(
                            format!("{} rpm", sig(c.speed_rpm, 4)),
                            (4, -3),
                            style.clone(),
                        )
                }))
                .map_err(draw_err)?;
            draw_legend(&legend_area, &labels, 50)?;
            root.present().map_err(draw_err)?;
        }
        let mut marks = String::new();
        for c in &self.crossings {
            let _ = write!(
                marks,
                "<g class=\"heligear-mark\" data-label=\"{}\" data-x=\"{}\" data-y=\"{}\" data-mode=\"{}\" data-order=\"{}\"/>",
                xml_attr(&format!(
                    "mode {} × order {}: {} rpm",
                    c.mode,
                    c.order,
                    sig(c.speed_rpm, 4)
                )),
                c.speed_rpm,
                c.frequency_hz,
                c.mode,
                c.order
            );
        }
        Ok(insert_manifest_with(buf, &fig.title, &[&p], &[marks]))
    }

    /// Writes `campbell.svg` (or `.png`) and `campbell.csv` into `plots`;
    /// returns the files written.
    pub(super) fn write(&self, plots: &Path, format: Format) -> Result<Vec<PathBuf>> {
        let figure = with_extension(&plots.join("campbell"), format);
        let svg = self
            .svg()
            .with_context(|| format!("drawing {}", figure.display()))?;
        write_output(&svg, &figure, format)?;
        let csv = plots.join("campbell.csv");
        fs::write(&csv, self.csv()).with_context(|| format!("writing {}", csv.display()))?;
        Ok(vec![figure, csv])
    }
}

/// `heligear plot CONFIG`: the Campbell diagram of a config into
/// `out/plots/` (`campbell.svg` or `.png`, and `campbell.csv`); returns the
/// files written. A dimensionless config is refused.
pub fn plot_config(
    config: &Config,
    out: &Path,
    format: Format,
    max_rpm: Option<f64>,
) -> Result<Vec<PathBuf>> {
    let campbell = Campbell::of(config, max_rpm, true)?
        .ok_or_else(|| anyhow!("{}: no Campbell diagram", config.source_name()))?;
    let plots = out.join("plots");
    fs::create_dir_all(&plots).with_context(|| format!("creating {}", plots.display()))?;
    campbell.write(&plots, format)
}
