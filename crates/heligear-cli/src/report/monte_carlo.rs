//! `heligear report` on a config with `[monte_carlo]`: the tolerance
//! study as a report. The plan (what is drawn, how), how many samples
//! finished, the statistics of the metrics with their 95 % intervals, the
//! probability of exceeding each limit, the inputs ranked by their rank
//! correlation with the limited metrics, and the histograms and tornado
//! chart of `heligear plot`.

use crate::plot::{self, Format, PlotOptions};
use crate::run;
use crate::RunArgs;
use anyhow::{Context, Result};
use heligear_core::analysis::monte_carlo::{summarize, MonteCarloSummary};
use heligear_core::measures::Measure;
use heligear_core::study::config::monte_carlo::{Distribution, MonteCarlo};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::vocab::Sig;
use heligear_core::{Metrics, Study};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;
use std::process::ExitCode;
use std::sync::Mutex;

/// Runs the study and writes `report.md` and `report.json` into its folder.
pub(super) fn report(args: &RunArgs, study: &Study, format: Format) -> Result<ExitCode> {
    let metrics: Mutex<BTreeMap<RunKey, Metrics>> = Mutex::new(BTreeMap::new());
    let observer = |_: &Study, outcome: &Outcome| {
        if let Ok(m) = &outcome.result {
            metrics
                .lock()
                .unwrap()
                .insert(outcome.key, m.metrics.clone());
        }
    };
    let mut run_args = args.clone();
    run_args.resume = None;
    let (code, dir) = run::run_observed(&run_args, true, Some(&observer))?;
    if code != ExitCode::SUCCESS {
        eprintln!("note: some samples did not finish; the report covers the finished ones");
    }
    let metrics = metrics.into_inner().unwrap();
    let Some(summary) = summarize(study, &metrics) else {
        anyhow::bail!("{}: not a Monte Carlo study", study.source_name);
    };
    let plots = plot::plot_run_dir(&dir, format, &PlotOptions::default())?;
    let plot_names: Vec<String> = plots
        .iter()
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .filter(|n| n.starts_with("histograms") || n.starts_with("tornado"))
        .collect();
    let text = markdown(study, &summary, &plot_names, &dir);
    fs::write(dir.join("report.md"), text)
        .with_context(|| format!("writing {}", dir.join("report.md").display()))?;
    fs::write(
        dir.join("report.json"),
        serde_json::to_string_pretty(&summary)?,
    )
    .context("writing report.json")?;
    crate::files::record_owned(&dir, &[dir.join("report.md"), dir.join("report.json")])?;
    println!("report: {}", dir.join("report.md").display());
    Ok(code)
}

fn sig(v: f64) -> String {
    Sig(v).to_string()
}

/// A config's number as it would be written: `100`, `0.07`.
fn number(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{}", v as i64)
    } else {
        heligear_core::layout::csv::number(v)
    }
}

fn percent(p: f64) -> String {
    format!("{:.2} %", 100.0 * p)
}

fn distribution(d: &Distribution) -> String {
    let n = |v: f64| number(v);
    match *d {
        Distribution::Normal { mean, std } => format!("normal, mean {}, std {}", n(mean), n(std)),
        Distribution::Uniform { low, high } => format!("uniform on [{}, {})", n(low), n(high)),
        Distribution::TruncatedNormal {
            mean,
            std,
            low,
            high,
        } => format!(
            "normal, mean {}, std {}, truncated to [{}, {}]",
            n(mean),
            n(std),
            n(low),
            n(high)
        ),
    }
}

/// The metrics the report dwells on: those with a limit, then each
/// channel's RMS and the torsional mesh-order-1 level.
fn shown_metrics(study: &Study, mc: &MonteCarlo, s: &MonteCarloSummary) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let map = study.map();
    let usual = (0..map.channels.len())
        .map(|c| Measure::Rms.column(&map, c))
        .chain((0..map.meshes.len()).map(|m| Measure::Mesh1.column(&map, map.torsional(m))));
    for name in mc.limits.iter().map(|(n, _)| n.clone()).chain(usual) {
        if !out.contains(&name) && s.statistics.iter().any(|(n, _)| *n == name) {
            out.push(name);
        }
    }
    out
}

fn markdown(study: &Study, s: &MonteCarloSummary, plots: &[String], dir: &Path) -> String {
    let mut t = String::new();
    let Some(mc) = &study.monte_carlo else {
        return t;
    };
    let _ = writeln!(t, "# heligear report: Monte Carlo tolerance study\n");
    let _ = writeln!(
        t,
        "Config `{}`, heligear {}. Every number below is computed from this run; rerun with `heligear report {}`.\n",
        study.source_name,
        heligear_core::VERSION,
        study.source_name
    );

    let _ = writeln!(t, "## The plan\n");
    let _ = writeln!(
        t,
        "{} samples, seed {}. Sample `i` is drawn from its own random stream, so it is the same whatever the sample count, the thread count or the machine. Every other input is the config's.\n",
        mc.samples, mc.seed
    );
    let _ = writeln!(t, "| input | drawn from |\n|---|---|");
    for (path, d) in &mc.vary {
        let _ = writeln!(t, "| `{path}` | {} |", distribution(d));
    }
    if let Some(g) = &mc.random_gears {
        let _ = writeln!(
            t,
            "| per-tooth pitch deviations (`pitch_error.random`) | a random {} of ISO 1328-1:2013 class {} per sample |",
            match g.members.as_str() {
                "both" => "pinion and gear",
                "pinion" => "pinion",
                _ => "gear",
            },
            g.class
        );
    }
    let _ = writeln!(t);

    let _ = writeln!(t, "## Samples\n");
    let _ = writeln!(
        t,
        "{} of {} samples finished; {} failed (a failed sample diverged: its row in `summary.csv` says where and when). The statistics below count the finished samples; a failed sample would count as exceeding any vibration limit, so the upper end of an exceedance probability with the failed ones counted is given beside it.\n",
        s.finished, s.samples, s.failed
    );

    let shown = shown_metrics(study, mc, s);
    let _ = writeln!(t, "## Statistics\n");
    let _ = writeln!(
        t,
        "Mean with its 95 % interval (normal approximation, `1.96 s / sqrt(n)`); quantiles with their distribution-free 95 % intervals (order statistics). Every metric is in `statistics.csv`.\n"
    );
    let _ = writeln!(
        t,
        "| metric | mean (95 % CI) | std | 5 % | median | 95 % (95 % CI) | 99 % |\n|---|---|---|---|---|---|---|"
    );
    for name in &shown {
        let Some((_, m)) = s.statistics.iter().find(|(n, _)| n == name) else {
            continue;
        };
        let q = |p: f64| m.quantiles.iter().find(|(x, _)| *x == p).map(|(_, e)| *e);
        let (Some(q05), Some(q50), Some(q95), Some(q99)) = (q(0.05), q(0.5), q(0.95), q(0.99))
        else {
            continue;
        };
        let _ = writeln!(
            t,
            "| `{name}` | {} ({} .. {}) | {} | {} | {} | {} ({} .. {}) | {} |",
            sig(m.mean.value),
            sig(m.mean.low),
            sig(m.mean.high),
            sig(m.std),
            sig(q05.value),
            sig(q50.value),
            sig(q95.value),
            sig(q95.low),
            sig(q95.high),
            sig(q99.value)
        );
    }
    let _ = writeln!(t);

    let _ = writeln!(t, "## Exceedance of the limits\n");
    if s.exceedances.is_empty() {
        let _ = writeln!(
            t,
            "The plan sets no limits. Give them as `monte_carlo.limits = {{ torsional_rms_g = 3.0 }}` (summary columns) to have the share of gearboxes above each estimated.\n"
        );
    } else {
        let _ = writeln!(
            t,
            "The share of samples above each limit, with Wilson's 95 % score interval (right near 0 and 1, where the normal approximation is not).\n"
        );
        let _ = writeln!(
            t,
            "| limit | exceeding | probability | 95 % CI | with the failed samples counted as exceeding |\n|---|---|---|---|---|"
        );
        for e in &s.exceedances {
            let with_failed =
                heligear_core::analysis::statistics::wilson(e.exceeding + s.failed, e.n + s.failed);
            let _ = writeln!(
                t,
                "| `{}` > {} | {} of {} | {} | {} .. {} | {} |",
                e.metric,
                number(e.limit),
                e.exceeding,
                e.n,
                percent(e.probability.value),
                percent(e.probability.low),
                percent(e.probability.high),
                percent(with_failed.value)
            );
        }
        let _ = writeln!(t);
        for e in &s.exceedances {
            let _ = writeln!(
                t,
                "- With 95 % confidence, between {} and {} of gearboxes built to this plan have `{}` above {}.",
                percent(e.probability.low),
                percent(e.probability.high),
                e.metric,
                number(e.limit)
            );
        }
        let _ = writeln!(t);
    }

    let _ = writeln!(t, "## Which inputs matter\n");
    let _ = writeln!(
        t,
        "Spearman's rank correlation of each drawn input with the metric (any monotonic dependence, not only a linear one), with its 95 % interval (Fisher's z, standard error `sqrt(1.06 / (n - 3))`). An input whose interval holds 0 has no dependence this sample count can tell. Every pair is in `sensitivity.csv`.\n"
    );
    let focus: Vec<&String> = if s.exceedances.is_empty() {
        shown.iter().take(1).collect()
    } else {
        let mut v: Vec<&String> = s.exceedances.iter().map(|e| &e.metric).collect();
        v.dedup();
        v
    };
    for metric in focus {
        let _ = writeln!(t, "### `{metric}`\n");
        let _ = writeln!(
            t,
            "| rank | input | rho | 95 % CI | distinct from 0 |\n|---|---|---|---|---|"
        );
        for (k, r) in s.tornado(metric).iter().enumerate() {
            let tells = if r.rho.low > 0.0 || r.rho.high < 0.0 {
                "yes"
            } else if r.rho.value.is_nan() {
                "constant"
            } else {
                "no"
            };
            let _ = writeln!(
                t,
                "| {} | `{}` | {:+.3} | {:+.3} .. {:+.3} | {tells} |",
                k + 1,
                r.input,
                r.rho.value,
                r.rho.low,
                r.rho.high
            );
        }
        let _ = writeln!(t);
    }

    if !plots.is_empty() {
        let _ = writeln!(t, "## Plots\n");
        for p in plots {
            let caption = if p.starts_with("tornado") {
                "Inputs ranked by their rank correlation"
            } else {
                "The metrics over the samples"
            };
            let _ = writeln!(t, "### {caption}\n\n![{caption}](plots/{p})\n");
        }
    }
    let _ = writeln!(
        t,
        "## Files\n\n`summary.csv` (one row per sample, its drawn inputs in the input columns), `statistics.csv`, `sensitivity.csv`{}, `analysis.csv` and `run.json` in `{}`; this report's numbers in `report.json`.",
        if s.exceedances.is_empty() { "" } else { ", `exceedance.csv`" },
        dir.display()
    );
    t
}
