//! `heligear report`: the paper's pitch-error study as a report with
//! computed verdicts (a Monte Carlo study as its own report, in
//! [`monte_carlo`]).

mod designer;
mod monte_carlo;

use crate::plot::{self, Figure, Format, Series, Style};
use crate::run;
use crate::{load, BadInput, RunArgs};
use anyhow::{Context, Result};
use heligear_core::analysis;
use heligear_core::analysis::claims::{
    self, Findings, ScalePoint, PAPER_EXPERIMENT_G, PAPER_MODEL_G,
};
use heligear_core::measures::Impact;
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::system::map::CoordinateMap;
use heligear_core::{Case, Simulation, Study, STANDARD_GRAVITY};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;

/// Time histories and spectra kept for the plots.
#[derive(Clone)]
struct Kept {
    label: String,
    time_ms: Vec<f64>,
    acc: Vec<Vec<f64>>,
    order: Vec<f64>,
    spec_g: Vec<Vec<f64>>,
    /// `(z_p, z_g)` with per-tooth errors: the spectra mark the shaft orders.
    shaft_teeth: Option<[usize; 2]>,
}

fn scale_of(case: &Case) -> Option<f64> {
    case.value("pitch_error.scale").and_then(|v| v.number)
}

fn keep(case: &Case, sim: &Simulation, periods: usize, max_order: usize) -> Kept {
    let spp = sim.steps_per_mesh_period;
    let n = sim.time.len();
    let m = (periods * spp).min(n);
    let t0 = sim.time[n - m];
    let spec: Vec<_> = (0..sim.map.channels.len())
        .map(|c| sim.spectrum(c))
        .collect();
    let bins = (max_order * sim.recorded_mesh_periods + 1).min(spec[0].amplitude.len());
    Kept {
        label: format!(
            "pitch-error scale {}",
            scale_of(case).map_or("?".into(), |s| s.to_string())
        ),
        time_ms: sim.time[n - m..].iter().map(|t| (t - t0) * 1e3).collect(),
        acc: sim
            .acceleration
            .iter()
            .map(|a| a[n - m..].to_vec())
            .collect(),
        order: (0..bins)
            .map(|k| k as f64 / sim.recorded_mesh_periods as f64)
            .collect(),
        spec_g: spec
            .iter()
            .map(|s| {
                s.amplitude[..bins]
                    .iter()
                    .map(|v| v / STANDARD_GRAVITY)
                    .collect()
            })
            .collect(),
        shaft_teeth: case.pair.shaft_teeth(),
    }
}

/// A channel's panel title: what it is and the acceleration it records.
fn label(map: &CoordinateMap, c: usize) -> String {
    let c = &map.channels[c];
    format!("{} {}", c.kind, c.symbol)
}

pub fn report(args: &RunArgs, format: Format) -> Result<ExitCode> {
    let config = load(&args.config.clone())?;
    let study = config.study().map_err(BadInput::from)?;
    if study.monte_carlo.is_some() {
        return monte_carlo::report(args, &study, format);
    }
    if !study.sweep_paths.iter().any(|p| p == "pitch_error.scale") {
        return Err(BadInput(format!(
            "{}: sweep: the report runs the paper's pitch-error study and needs a [sweep] over \"pitch_error.scale\" (for example [0, 1, 3, 5, 7, 9, 11]), or a tolerance study with [monte_carlo]",
            study.source_name
        ))
        .into());
    }
    let points: Mutex<BTreeMap<RunKey, ScalePoint>> = Mutex::new(BTreeMap::new());
    let kept: Mutex<BTreeMap<RunKey, Kept>> = Mutex::new(BTreeMap::new());
    let observer = |study: &Study, outcome: &Outcome| {
        let Some(sim) = outcome.result.as_ref().ok().and_then(|m| m.record.as_ref()) else {
            return;
        };
        let case = &study.case(outcome.key.case);
        let iso = study.iso_dynamic_factor(outcome.key.case);
        points
            .lock()
            .unwrap()
            .insert(outcome.key, ScalePoint::of(case, sim, iso));
        let s = scale_of(case);
        if matches!(s, Some(v) if v == 0.0 || v == 1.0 || v == 11.0) {
            kept.lock()
                .unwrap()
                .insert(outcome.key, keep(case, sim, 4, 6));
        }
    };
    let mut run_args = args.clone();
    run_args.resume = None;
    let (code, dir) = run::run_observed(&run_args, true, Some(&observer))?;
    if code != ExitCode::SUCCESS {
        eprintln!("note: some cases did not finish; the report covers the finished ones");
    }
    let findings = Findings::of(points.into_inner().unwrap().into_values().collect());
    let (pts, claims) = (&findings.points, &findings.claims);
    let kept: Vec<Kept> = kept.into_inner().unwrap().into_values().collect();
    let map = study.map();
    let plots = draw(&dir, &map, pts, &kept, format)?;
    let text = markdown(&study, &map, pts, claims, &plots, &dir);
    fs::write(dir.join("report.md"), text)
        .with_context(|| format!("writing {}", dir.join("report.md").display()))?;
    fs::write(
        dir.join("report.json"),
        serde_json::to_string_pretty(&findings)?,
    )
    .context("writing report.json")?;
    let mut owned: Vec<std::path::PathBuf> = plots.iter().map(|(_, rel)| dir.join(rel)).collect();
    owned.extend([dir.join("report.md"), dir.join("report.json")]);
    crate::files::record_owned(&dir, &owned)?;
    println!("report: {}", dir.join("report.md").display());
    for c in claims {
        println!("  {:<24} {}", c.id, c.verdict);
    }
    Ok(code)
}

/// Decades the positive values of a figure must span for a logarithmic
/// amplitude axis, as `heligear plot` draws its spectra.
const LOG_SPAN_DECADES: f64 = 2.0;

/// Whether a figure's amplitudes go on a logarithmic axis, as in
/// `heligear plot`: no negative values, every series with a positive one,
/// and the positive values spanning more than [`LOG_SPAN_DECADES`].
fn spans_decades(fig: &Figure) -> bool {
    let values = || {
        fig.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| v.is_finite())
    };
    if values().any(|v| v < 0.0)
        || !fig
            .series
            .iter()
            .all(|s| s.y.iter().any(|v| v.is_finite() && *v > 0.0))
    {
        return false;
    }
    let lo = values().filter(|&v| v > 0.0).fold(f64::INFINITY, f64::min);
    let hi = values().fold(0.0, f64::max);
    lo > 0.0 && hi.is_finite() && (hi / lo).log10() > LOG_SPAN_DECADES
}

fn draw(
    dir: &Path,
    map: &CoordinateMap,
    pts: &[ScalePoint],
    kept: &[Kept],
    format: Format,
) -> Result<Vec<(String, String)>> {
    let pdir = dir.join("plots");
    fs::create_dir_all(&pdir).with_context(|| format!("creating {}", pdir.display()))?;
    let mut out = Vec::new();
    let rel = |p: &Path| p.strip_prefix(dir).unwrap_or(p).display().to_string();
    let two: Vec<&Kept> = kept
        .iter()
        .filter(|k| k.label.ends_with(" 0") || k.label.ends_with(" 1"))
        .collect();
    if !two.is_empty() {
        let figs: Vec<Figure> = (0..map.channels.len())
            .map(|c| Figure {
                title: label(map, c),
                x_label: "time (ms), last 4 mesh periods".into(),
                y_label: "acceleration (m/s^2)".into(),
                series: two
                    .iter()
                    .map(|k| Series {
                        label: k.label.clone(),
                        x: k.time_ms.clone(),
                        y: k.acc[c].clone(),
                        style: Style::Line,
                    })
                    .collect(),
                log_y: false,
                marks: Vec::new(),
            })
            .collect();
        let p = plot::render_panels(
            "Time histories with and without pitch error",
            &figs,
            &pdir.join("time_histories"),
            format,
        )?;
        out.push(("Time histories of the five channels, perfect gears (scale 0) and the nominal pitch error (scale 1)".into(), rel(&p)));
        // With per-tooth errors, the shaft orders and their sidebands.
        let marks = match two[0].shaft_teeth {
            Some([zp, zg]) if two.iter().all(|k| k.shaft_teeth == Some([zp, zg])) => {
                plot::shaft_order_marks(zp, zg)
            }
            _ => Vec::new(),
        };
        let figs: Vec<Figure> = (0..map.channels.len())
            .map(|c| Figure {
                title: label(map, c),
                x_label: "mesh order (multiple of the mesh frequency)".into(),
                y_label: "amplitude (g)".into(),
                series: two
                    .iter()
                    .map(|k| Series {
                        label: k.label.clone(),
                        x: k.order.clone(),
                        y: k.spec_g[c].clone(),
                        style: Style::Stems,
                    })
                    .collect(),
                log_y: false,
                marks: marks.clone(),
            })
            .map(|mut fig| {
                fig.log_y = spans_decades(&fig);
                fig
            })
            .collect();
        let p = plot::render_panels(
            "Spectra with and without pitch error",
            &figs,
            &pdir.join("spectra"),
            format,
        )?;
        out.push((
            "Single-sided amplitude spectra up to mesh order 6, scale 0 and scale 1 (logarithmic amplitude axis where the lines span more than two decades)".into(),
            rel(&p),
        ));
    }
    let x: Vec<f64> = pts.iter().map(|p| p.scale).collect();
    let fig = |title: &str, rms: bool| Figure {
        title: title.into(),
        x_label: "pitch-error scale (multiple of e_r)".into(),
        y_label: if rms {
            "RMS acceleration (g)".into()
        } else {
            "mesh-order-1 amplitude (g)".into()
        },
        series: (0..map.channels.len())
            .map(|c| Series {
                label: map.channels[c].name.clone(),
                x: x.clone(),
                y: pts
                    .iter()
                    .map(|p| if rms { p.rms_g[c] } else { p.mesh1_g[c] })
                    .collect(),
                style: Style::LinePoints,
            })
            .collect(),
        log_y: true,
        marks: Vec::new(),
    };
    let p = plot::render(
        &fig("RMS acceleration against pitch-error scale", true),
        &pdir.join("rms_vs_scale"),
        format,
    )?;
    out.push((
        "RMS acceleration of every channel against the pitch-error scale".into(),
        rel(&p),
    ));
    let p = plot::render(
        &fig("Mesh-order-1 amplitude against pitch-error scale", false),
        &pdir.join("mesh1_vs_scale"),
        format,
    )?;
    out.push((
        "Amplitude at the mesh frequency against the pitch-error scale".into(),
        rel(&p),
    ));
    Ok(out)
}

fn markdown(
    study: &heligear_core::Study,
    map: &CoordinateMap,
    pts: &[ScalePoint],
    claims: &[claims::Claim],
    plots: &[(String, String)],
    dir: &Path,
) -> String {
    let mut s = String::new();
    let names: Vec<&str> = map.channels.iter().map(|c| c.name.as_str()).collect();
    let channels = names.len();
    let torsional = map.torsional(0);
    let base = &study.case(0);
    let _ = writeln!(
        s,
        "# heligear report: pitch error and the vibration of a helical gear pair\n"
    );
    let _ = writeln!(
        s,
        "Config `{}`, heligear {}. Every number and verdict below is computed from this run; rerun with `heligear report {}`.\n",
        study.source_name,
        heligear_core::VERSION,
        study.source_name
    );
    let p = &base.pair;
    let _ = writeln!(s, "## The pair\n");
    let _ = writeln!(s, "| quantity | value |\n|---|---|");
    let _ = writeln!(
        s,
        "| teeth pinion / gear | {} / {} |",
        p.pinion.teeth, p.gear.teeth
    );
    let _ = writeln!(
        s,
        "| base helix angle | {:.4} deg |",
        p.base_helix_angle.to_degrees()
    );
    let _ = writeln!(
        s,
        "| mean mesh stiffness k_m | {:.4e} N/m |",
        p.excitation.mesh_stiffness.mean
    );
    let _ = writeln!(
        s,
        "| pinion torque, speed | {} N m, {} rpm (mesh {:.1} Hz) |",
        p.pinion_torque,
        p.pinion_speed_rpm,
        p.mesh_frequency_hz()
    );
    let _ = writeln!(s, "| half backlash b_n | {:.1} um |", p.half_backlash * 1e6);
    let e1 = pts
        .iter()
        .find(|q| q.scale == 1.0)
        .map_or(f64::NAN, |q| q.amplitude_um);
    let _ = writeln!(s, "| pitch-error amplitude e_r (scale 1) | {e1:.3} um |");
    let modes = heligear_core::modal::modes(p);
    let _ = writeln!(
        s,
        "| natural frequencies | {} Hz |",
        modes
            .iter()
            .map(|m| format!("{:.0} ({})", m.frequency_hz, m.dominant))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(s, "| RK4 | {} |\n", study.report(0).step_note);

    let _ = writeln!(s, "## The paper's validation table beside heligear\n");
    let _ = writeln!(s, "The paper does not say which amplitude measure its table holds, nor the gear data behind it; heligear gives the RMS and the amplitude at the mesh frequency at scale 1, and each over the paper's model value. The verdicts below judge the ranking of the channels (`validation_ranking`) and their levels (`validation_level`) apart.\n");
    let _ = writeln!(s, "| channel | paper experiment (g) | paper model (g) | heligear RMS (g) | heligear mesh-order-1 (g) | heligear RMS / paper model | heligear mesh-order-1 / paper model |\n|---|---|---|---|---|---|---|");
    let nominal = pts.iter().find(|q| q.scale == 1.0);
    if let Some(q) = nominal {
        // The paper's channels are the pair's, in the order of its tables.
        for (k, name) in claims::pair_channels().iter().enumerate() {
            let Some(c) = map.channel(name) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.0} | {:.1} |",
                name,
                PAPER_EXPERIMENT_G[k],
                PAPER_MODEL_G[k],
                q.rms_g[c],
                q.mesh1_g[c],
                q.rms_g[c] / PAPER_MODEL_G[k],
                q.mesh1_g[c] / PAPER_MODEL_G[k]
            );
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "**What the channels are.** The torsional channel is the relative acceleration along the line of action: the pinion's base circle against the gear's, the second derivative of the dynamic transmission error `(x - e)''`. It is not the acceleration of any material point, and not what an accelerometer on the housing reads. The transverse and axial channels are absolute accelerations of the gear bodies. heligear models no housing; what excites a housing is the dynamic bearing forces. {}\n",
        bearing_forces_note(dir, map)
    );

    let _ = writeln!(s, "## The paper's claims and the verdicts of this run\n");
    let _ = writeln!(s, "| claim | id | verdict | evidence |\n|---|---|---|---|");
    for c in claims {
        let _ = writeln!(
            s,
            "| {} | `{}` | **{}** | {} |",
            c.claim,
            c.id,
            c.verdict,
            c.evidence.replace('|', "/")
        );
    }
    let _ = writeln!(s);
    let reasons = disagreement_reasons(p, pts, claims, nominal);
    if !reasons.is_empty() {
        let _ = writeln!(s, "### Where heligear disagrees with the paper\n");
        let _ = writeln!(s, "The verdict table gives each verdict with its numbers. Below, for the claims that do not hold in full, the likely reasons: hypotheses, which this run does not test.\n");
        for r in reasons {
            let _ = writeln!(s, "- {r}");
        }
        let _ = writeln!(s);
    }

    let _ = writeln!(
        s,
        "## Torsional amplitude between successive error scales\n"
    );
    let _ = writeln!(
        s,
        "A step is a jump when it departs from the local trend (median slope of up to two neighbouring steps) by more than {} times the trend's step and by more than {:.0} % of the mean level.\n",
        analysis::JUMP_FACTOR,
        100.0 * analysis::JUMP_MIN_RELATIVE
    );
    let errored: Vec<ScalePoint> = pts.iter().filter(|p| p.scale >= 1.0).cloned().collect();
    let _ = writeln!(s, "| step | mesh-order-1 from -> to (g) | increment (g) | trend (g) | jump | RMS increment (g) | jump (RMS) |\n|---|---|---|---|---|---|---|");
    let (a, b) = (
        claims::torsional_steps(&errored, false),
        claims::torsional_steps(&errored, true),
    );
    for (x, y) in a.iter().zip(&b) {
        let _ = writeln!(
            s,
            "| {} -> {} | {:.4} -> {:.4} | {:+.4} | {:+.4} | {} | {:+.4} | {} |",
            x.x[0],
            x.x[1],
            x.y[0],
            x.y[1],
            x.increment,
            x.expected,
            if x.jump { "**yes**" } else { "no" },
            y.increment,
            if y.jump { "**yes**" } else { "no" }
        );
    }
    let _ = writeln!(s);

    let _ = writeln!(s, "## Every case\n");
    let _ = write!(s, "| scale | e_r (um) |");
    for n in &names {
        let _ = write!(s, " {n} RMS (g) |");
    }
    let _ = writeln!(s, " torsional mesh-1 (g) | periodicity | contact |");
    let _ = writeln!(s, "|{}", "---|".repeat(channels + 5));
    for q in pts {
        let _ = write!(s, "| {} | {:.3} |", q.scale, q.amplitude_um);
        for c in 0..channels {
            let _ = write!(s, " {:.4} |", q.rms_g[c]);
        }
        let _ = writeln!(
            s,
            " {:.4} | {} | {} |",
            q.mesh1_g[torsional], q.periodicity, q.impact
        );
    }
    let _ = writeln!(s);
    s.push_str(&designer::section(map, pts));

    let _ = writeln!(s, "## Plots\n");
    for (caption, path) in plots {
        let _ = writeln!(s, "### {caption}\n\n![{caption}]({path})\n");
    }
    let _ = writeln!(s, "## Files\n\n`summary.csv`, `analysis.csv`, `run.json` and `cases/` in `{}`; this report's numbers in `report.json`.", dir.display());
    s
}

/// Relative distance from a natural frequency within which a mesh order
/// counts as near-resonant in the report's reasons.
const NEAR_RESONANCE: f64 = 0.05;

/// Where the run's dynamic bearing forces are, in words for the report.
fn bearing_forces_note(dir: &Path, map: &CoordinateMap) -> String {
    use heligear_core::layout::{bearing_force_column, CASES_DIR, TIMESERIES_FILE};
    let names: Vec<String> = (0..map.supports.len())
        .map(|i| bearing_force_column(map, i))
        .collect();
    let columns = names
        .iter()
        .map(|c| format!("`{c}`"))
        .collect::<Vec<_>>()
        .join(", ");
    let has_columns = |header: &str| {
        names
            .iter()
            .all(|c| header.split(',').any(|h| h.trim() == *c))
    };
    let in_cases = fs::read_dir(dir.join(CASES_DIR))
        .ok()
        .is_some_and(|entries| {
            entries.flatten().any(|e| {
                fs::read_to_string(e.path().join(TIMESERIES_FILE))
                    .ok()
                    .is_some_and(|t| has_columns(t.lines().next().unwrap_or("")))
            })
        });
    if in_cases {
        format!("This run writes them, in N, in each case's `{CASES_DIR}/<case>/{TIMESERIES_FILE}`: columns {columns}.")
    } else if dir.join("timeseries.parquet").exists() {
        format!(
            "This run writes them, in N, in the `timeseries.parquet` dataset: columns {columns}."
        )
    } else {
        format!("This run kept no time series; a run that does writes them, in N, as the columns {columns} of each case's `{TIMESERIES_FILE}`.")
    }
}

/// The likely reasons for the claims that do not hold in full, each
/// computed from the run's pair and points where it can be, and phrased as
/// a hypothesis.
fn disagreement_reasons(
    pair: &heligear_core::GearPair,
    pts: &[ScalePoint],
    claims: &[claims::Claim],
    nominal: Option<&ScalePoint>,
) -> Vec<String> {
    let short = |id: &str| {
        claims
            .iter()
            .any(|c| c.id == id && c.verdict != claims::Verdict::Holds)
    };
    let ids = |list: &[&str]| {
        list.iter()
            .filter(|id| short(id))
            .map(|id| format!("`{id}`"))
            .collect::<Vec<_>>()
    };
    let mut out = Vec::new();
    let f_mesh = pair.mesh_frequency_hz();
    let near: Vec<String> = heligear_core::modal::modes(pair)
        .iter()
        .flat_map(|m| {
            (1..=6).filter_map(move |k| {
                let f = k as f64 * f_mesh;
                ((f / m.frequency_hz - 1.0).abs() <= NEAR_RESONANCE).then(|| {
                    format!(
                        "order {k} ({f:.0} Hz) {:+.1} % from the {} mode at {:.0} Hz",
                        100.0 * (f / m.frequency_hz - 1.0),
                        m.dominant,
                        m.frequency_hz
                    )
                })
            })
        })
        .collect();
    let bears = ids(&[
        "periodic",
        "torsional_dominant",
        "equal_increments_rms",
        "validation_level",
    ]);
    if !near.is_empty() && !bears.is_empty() {
        out.push(format!(
            "**Near-resonant mesh orders** ({}). Mesh orders within {:.0} % of a natural frequency: {}. Their lines come from the stiffness variation, not from the error, so they may outweigh mesh order 1 at small errors, share the response among the channels, and add to the order-1 line in quadrature in the RMS.",
            bears.join(", "),
            100.0 * NEAR_RESONANCE,
            near.join("; ")
        ));
    }
    let bears = ids(&["error_raises_all"]);
    if !bears.is_empty() {
        out.push(format!(
            "**The error's share in the axial direction** ({}). The pitch error acts along the line of action; the mesh force reaches the axial coordinates by `sin(beta_b)` and the transverse ones by `cos(beta_b)`, a ratio of `tan(beta_b)` = {:.3} here, which would favour a transverse rise over an axial one unless an axial mode or support does the opposite.",
            bears.join(", "),
            pair.base_helix_angle.tan()
        ));
    }
    let bears = ids(&["first_step_jump_mesh1", "first_step_jump_rms"]);
    if !bears.is_empty() && pts.iter().all(|q| q.impact == Impact::NoImpact) {
        out.push(format!(
            "**No contact loss** ({}). No case loses tooth contact, so the model stays linear time-periodic and the error's response adds to the perfect pair's: a jump would need the nonlinearity to act, at a lighter load or a larger error.",
            bears.join(", ")
        ));
    }
    let bears = ids(&["validation_level"]);
    if let (false, Some(q)) = (bears.is_empty(), nominal) {
        let to_um =
            |g: f64| g * STANDARD_GRAVITY / (2.0 * std::f64::consts::PI * f_mesh).powi(2) * 1e6;
        out.push(format!(
            "**Different pairs** ({}). The paper states no gear data, speed, load, backlash, damping or error amplitude behind its table, nor its amplitude measure: this config's pair is not the paper's. At the mesh frequency ({f_mesh:.1} Hz) the paper's torsional {:.4} g would be a dynamic transmission error of {:.3} um, against {:.3} um of heligear at scale 1 ({:.4} g) with a pitch error of {:.3} um. If the paper's experiment read accelerometers on a housing, its values also hold a transfer path heligear does not model.",
            bears.join(", "),
            PAPER_MODEL_G[4],
            to_um(PAPER_MODEL_G[4]),
            to_um(q.mesh1_g[4]),
            q.mesh1_g[4],
            q.amplitude_um
        ));
    }
    out
}
