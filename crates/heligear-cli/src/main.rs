//! `heligear`: the command line of heligear.
// The doc comments of the argument structs are the --help text a user reads,
// written as plain text (`[sweep]`, `<channel>`), not as rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

mod checksums;
mod dataset;
mod estimate;
mod files;
mod merge;
mod plot;
mod report;
mod run;
mod sink;
mod table;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use heligear_core::measures::Measure;
use heligear_core::study::{OutputFormat, Shard};
use heligear_core::{Config, ConfigError};
use run::ProgressMode;
use std::path::PathBuf;
use std::process::ExitCode;

/// Nonlinear dynamics of a helical gear pair with pitch error.
///
/// A 6-DOF bending-torsion-axial lumped model (transverse, axial and
/// rotational motion of pinion and gear) with time-varying mesh stiffness,
/// mesh damping, backlash and sinusoidal pitch error, integrated with
/// fixed-step RK4. Configs are TOML with the unit in every key name.
#[derive(Parser, Debug)]
#[command(name = "heligear", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one case: the config's values without its [sweep] table.
    Simulate(WriteArgs),
    /// Run every case of the config's [sweep] table in parallel (or one
    /// shard of them, --shard K/N).
    Sweep(SweepArgs),
    /// Show the resolved, derived and non-dimensional parameters and the
    /// natural modes of the config's base case.
    Params(ParamsArgs),
    /// Draw the plots of a finished run folder into OUTDIR/plots.
    Plot(PlotArgs),
    /// Run the paper's pitch-error study and write report.md with plots and
    /// computed verdicts on each of the paper's claims.
    Report(ReportArgs),
    /// Estimate the pitch-error amplitude from a measured vibration level by
    /// inverting the amplitude-error relation over the config's sweep.
    Estimate(EstimateCliArgs),
    /// Combine the folders of `heligear sweep --shard K/N` (every K of 1..N
    /// once, all finished, of one config) into OUT, the run folder of the
    /// whole study.
    Merge(MergeArgs),
}

/// `sweep`: a run with the format of its folder, whole or one shard.
#[derive(Args, Debug, Clone)]
struct SweepArgs {
    #[command(flatten)]
    write: WriteArgs,
    /// Run only the K-th of N deterministic, contiguous slices of the
    /// study's cases (1/N .. N/N, as a job array counts), into its own
    /// folder (default: the usual folder with -shard-K-of-N appended);
    /// `heligear merge` combines the N folders into the whole run.
    #[arg(long, value_name = "K/N", value_parser = shard_arg)]
    shard: Option<Shard>,
}

fn shard_arg(text: &str) -> Result<Shard, String> {
    Shard::parse(text)
}

/// A folder given on the command line: an empty name is refused (it is
/// no folder, and reading it as a new one would write over the current
/// folder's files); `.` is the current folder.
fn folder_arg(text: &str) -> Result<PathBuf, String> {
    if text.trim().is_empty() {
        return Err("an empty folder name; give a folder (\".\" is the current one)".into());
    }
    Ok(PathBuf::from(text))
}

#[derive(Args, Debug, Clone)]
struct MergeArgs {
    /// The folder of the merged run (created; it must be missing or empty,
    /// unless --force).
    #[arg(value_parser = folder_arg)]
    out: PathBuf,
    /// The shard folders, in any order.
    #[arg(required = true, value_name = "DIR", value_parser = folder_arg)]
    dirs: Vec<PathBuf>,
    /// Write into a non-empty OUT, replacing heligear's files there (as
    /// sweep --force does).
    #[arg(long)]
    force: bool,
}

#[derive(Args, Debug, Clone)]
struct PlotArgs {
    /// A folder written by `heligear sweep` or `heligear simulate`, or a
    /// config file (its Campbell diagram alone, into --out/plots).
    #[arg(value_parser = folder_arg)]
    outdir: PathBuf,
    /// Image format.
    #[arg(long, value_enum, default_value = "svg")]
    format: FormatArg,
    /// Summary column to plot against the swept parameter (default: every channel's RMS and the torsional mesh-order-1 amplitude).
    #[arg(long)]
    column: Option<String>,
    /// Swept parameter for the x axis (default: the first swept path).
    #[arg(long)]
    parameter: Option<String>,
    /// Mesh periods shown in the time histories.
    #[arg(long, default_value_t = 4)]
    mesh_periods: usize,
    /// Highest mesh order shown in the spectra.
    #[arg(long, default_value_t = 6.0)]
    max_order: f64,
    /// Channels of the time histories and spectra, comma-separated (pinion_y, gear_y, pinion_z, gear_z, torsional; default: all five; the waterfall's default is torsional).
    #[arg(long)]
    channel: Option<String>,
    /// Upper end of the Campbell diagram's speed range, rpm (default: the highest swept pinion speed, else twice the base speed).
    #[arg(long)]
    max_rpm: Option<f64>,
    /// With a config file: folder whose plots/ gets the Campbell diagram (default: the current folder).
    #[arg(long, default_value = ".", value_parser = folder_arg)]
    out: PathBuf,
    /// With a config file: override a config value, PATH=VALUE (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Read data files (measured deviations, tabulated stiffness or
    /// transmission error) only from inside the config's folder, and quote
    /// none of their content in errors: for a service that runs configs it
    /// did not write.
    #[arg(long)]
    confine_data_files: bool,
}

#[derive(clap::ValueEnum, Debug, Clone, Copy)]
enum FormatArg {
    Svg,
    Png,
}

impl From<FormatArg> for plot::Format {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Svg => plot::Format::Svg,
            FormatArg::Png => plot::Format::Png,
        }
    }
}

/// A run with the format of its folder.
#[derive(Args, Debug, Clone)]
struct WriteArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Format of the tables and per-case data (default: output.format of the
    /// config, else csv). parquet adds summary.parquet and writes the
    /// per-case data as timeseries.parquet, spectrum.parquet and
    /// poincare.parquet, one dataset each with a case column.
    #[arg(long, value_name = "FORMAT", value_parser = data_format)]
    format: Option<DataFormatArg>,
    /// Image format of the --plot figures: svg (the default) or png; implies
    /// --plot.
    #[arg(long, value_enum, value_name = "FORMAT")]
    plot_format: Option<FormatArg>,
}

impl WriteArgs {
    fn run_args(&self) -> RunArgs {
        RunArgs {
            data_format: self.format.map(|f| match f {
                DataFormatArg::Csv => OutputFormat::Csv,
                DataFormatArg::Parquet => OutputFormat::Parquet,
            }),
            plot: self.run.plot || self.plot_format.is_some(),
            ..self.run.clone()
        }
    }

    /// The image format of the --plot figures.
    fn image_format(&self) -> plot::Format {
        self.plot_format.map_or(plot::Format::Svg, Into::into)
    }
}

#[derive(Debug, Clone, Copy)]
enum DataFormatArg {
    Csv,
    Parquet,
}

/// `--format` of sweep and simulate: the data format. An image format
/// there is a figure format given in the wrong place, and the message says
/// where it goes.
fn data_format(text: &str) -> Result<DataFormatArg, String> {
    match text.to_ascii_lowercase().as_str() {
        "csv" => Ok(DataFormatArg::Csv),
        "parquet" => Ok(DataFormatArg::Parquet),
        image @ ("svg" | "png") => Err(format!(
            "{image} is an image format: --format sets the data format (csv or parquet); for {} figures give --plot-format {image}",
            image.to_ascii_uppercase()
        )),
        _ => Err("expected csv or parquet".into()),
    }
}

#[derive(Args, Debug, Clone)]
struct ReportArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Image format of the plots.
    #[arg(long, value_enum, default_value = "svg")]
    format: FormatArg,
}

/// A measure of a channel as a clap value.
#[derive(Debug, Clone, Copy)]
struct MeasureArg(Measure);

impl clap::ValueEnum for MeasureArg {
    fn value_variants<'a>() -> &'a [Self] {
        const ALL: [MeasureArg; 5] = {
            let m = Measure::ALL;
            [
                MeasureArg(m[0]),
                MeasureArg(m[1]),
                MeasureArg(m[2]),
                MeasureArg(m[3]),
                MeasureArg(m[4]),
            ]
        };
        &ALL
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()).help(self.0.description()))
    }
}

#[derive(Args, Debug, Clone)]
struct EstimateCliArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Channel measured: a channel of the study's map (for a pair: pinion_y, gear_y, pinion_z, gear_z, torsional).
    #[arg(long, default_value = "torsional")]
    channel: String,
    /// Amplitude measure.
    #[arg(long, value_enum, default_value = "mesh1")]
    measure: MeasureArg,
    /// The measured level, g.
    #[arg(
        long,
        value_name = "G",
        conflicts_with = "measured_csv",
        allow_negative_numbers = true
    )]
    measured_g: Option<f64>,
    /// A measured acceleration record: CSV with time_s and the channel's column (m/s^2, or g when the name ends in _g).
    #[arg(long, value_name = "FILE")]
    measured_csv: Option<PathBuf>,
    /// Column of --measured-csv (default: <channel>_m_s2, as in timeseries.csv).
    #[arg(long)]
    column: Option<String>,
    /// Worker threads for the calibration sweep.
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// Also write estimate.json into this folder.
    #[arg(long, value_name = "DIR", value_parser = folder_arg)]
    out: Option<PathBuf>,
}

#[derive(Args, Debug, Clone)]
struct ConfigArgs {
    /// Config file (TOML).
    config: PathBuf,
    /// Override a config value, e.g. --set operating.speed_rpm=3000 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Read data files (measured deviations, tabulated stiffness or
    /// transmission error) only from inside the config's folder, and quote
    /// none of their content in errors: for a service that runs configs it
    /// did not write.
    #[arg(long)]
    confine_data_files: bool,
}

#[derive(Args, Debug, Clone)]
struct RunArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Output folder (default: output.directory of the config, else results/<config name>).
    #[arg(long, value_name = "DIR", value_parser = folder_arg)]
    out: Option<PathBuf>,
    /// Worker threads (default, or 0: one per core; at most 4 per core).
    #[arg(long, short = 'j', value_name = "N")]
    jobs: Option<usize>,
    /// Write summary.csv and run.json only, no per-case time series and spectra.
    #[arg(long)]
    summary_only: bool,
    /// Write into a non-empty output folder, replacing heligear's files there;
    /// also accepts sweeps beyond the size limits.
    #[arg(long)]
    force: bool,
    /// Finish an interrupted sweep in this folder: run only the cases it lacks.
    #[arg(long, value_name = "DIR", conflicts_with = "out", value_parser = folder_arg)]
    resume: Option<PathBuf>,
    /// Draw the plots (SVG, or --plot-format png) into the output folder when the run has finished.
    #[arg(long)]
    plot: bool,
    /// Progress on stderr: a bar on a terminal and plain lines every tenth of
    /// the cases or 10 s in a log (auto), or always one of them, or none.
    #[arg(long, value_enum, value_name = "HOW", default_value = "auto")]
    progress: ProgressMode,
    /// The folder's format when given on the command line (`--format` of
    /// sweep and simulate); else the config's `output.format`.
    #[arg(skip)]
    data_format: Option<OutputFormat>,
    /// The slice of the study's cases to run (`--shard` of sweep).
    #[arg(skip)]
    shard: Option<Shard>,
}

#[derive(Args, Debug, Clone)]
struct ParamsArgs {
    #[command(flatten)]
    config: ConfigArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// An error that is the user's input, not a failure of the run (exit code 2).
#[derive(Debug)]
pub struct BadInput(pub String);

impl std::fmt::Display for BadInput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for BadInput {}

impl From<ConfigError> for BadInput {
    fn from(e: ConfigError) -> Self {
        BadInput(e.to_string())
    }
}

fn load(args: &ConfigArgs) -> Result<Config, BadInput> {
    let mut config = Config::from_path(&args.config)?;
    if args.confine_data_files {
        config = config.with_data_files(heligear_core::study::config::DataFiles::Confined);
    }
    for s in &args.set {
        config.set_assignment(s)?;
    }
    Ok(config)
}

/// A full sweep allocates the records of each case in flight (2.9 MB per
/// baseline case) and frees them once the case files are written. glibc
/// hands such blocks back to the kernel on free, so every case touches
/// fresh pages again, and the page faults cost more than the integration of
/// the record. Keeping freed memory in the heap lets the next case reuse it.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn keep_freed_memory() {
    // SAFETY: mallopt only sets allocator parameters; it is called before
    // any thread starts. A refused value (return 0) leaves the default.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 1 << 30);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn keep_freed_memory() {}

fn main() -> ExitCode {
    keep_freed_memory();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => run_and_plot(&args.run_args(), false, args.image_format()),
        Command::Sweep(args) => run_and_plot(
            &RunArgs {
                shard: args.shard,
                ..args.write.run_args()
            },
            true,
            args.write.image_format(),
        ),
        Command::Params(args) => params(&args),
        Command::Plot(args) => plot_cmd(&args),
        Command::Report(args) => report::report(&args.run, args.format.into()),
        Command::Estimate(args) => estimate_cmd(&args),
        Command::Merge(args) => merge::merge(&args.out, &args.dirs, args.force),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            if let Some(io) = e.downcast_ref::<std::io::Error>() {
                if io.kind() == std::io::ErrorKind::BrokenPipe {
                    return ExitCode::SUCCESS;
                }
            }
            let bad = e.downcast_ref::<BadInput>().is_some();
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(if bad { 2 } else { 1 })
        }
    }
}

fn params(args: &ParamsArgs) -> Result<ExitCode> {
    let mut config = load(&args.config)?;
    // The whole config validates, sweep included, before the base case is
    // shown; a step count the step guard refuses is reported, not refused.
    config.study_noting_step_guard().map_err(BadInput::from)?;
    config = config.single_case();
    // The base case is what params shows (a Monte Carlo study's nominal
    // values, nothing drawn), so its values must validate on their own (as
    // heligear.params does in Python).
    let study = config.study_noting_step_guard().map_err(BadInput::from)?;
    for w in study.warnings() {
        eprintln!("warning: {}: {w}", study.source_name);
    }
    let report = heligear_core::study::report::parameter_report(&study.case(0), &study.report(0));
    let mut out = std::io::stdout().lock();
    use std::io::Write;
    if args.json {
        let text = serde_json::to_string_pretty(&report).context("serializing the parameters")?;
        writeln!(out, "{text}")?;
    } else {
        write!(
            out,
            "{}",
            table::params_table(&report, config.source_name())
        )?;
    }
    Ok(ExitCode::SUCCESS)
}

fn run_and_plot(args: &RunArgs, sweep: bool, images: plot::Format) -> Result<ExitCode> {
    let (code, dir) = run::run_observed(args, sweep, None)?;
    let summary = dir.join(heligear_core::layout::finished_file(
        heligear_core::layout::SUMMARY,
    ));
    // A shard of more shards than cases holds none: nothing to draw.
    let no_rows = args.shard.is_some()
        && std::fs::read_to_string(&summary).is_ok_and(|t| t.lines().count() <= 1);
    if args.plot && no_rows {
        println!("no plots: the shard holds no cases");
    } else if args.plot && summary.exists() {
        let files = plot::plot_run_dir(&dir, images, &plot::PlotOptions::default())?;
        println!("{} plots in {}", files.len(), dir.join("plots").display());
    }
    Ok(code)
}

fn plot_cmd(args: &PlotArgs) -> Result<ExitCode> {
    if args.outdir.is_file() {
        let mut config = Config::from_path(&args.outdir).map_err(BadInput::from)?;
        for s in &args.set {
            config.set_assignment(s).map_err(BadInput::from)?;
        }
        if let Some(m) = args.max_rpm.filter(|m| !(m.is_finite() && *m > 0.0)) {
            return Err(BadInput(format!(
                "--max-rpm: expected a positive speed in rpm, got {m}"
            ))
            .into());
        }
        let files = plot::plot_config(&config, &args.out, args.format.into(), args.max_rpm)?;
        for f in &files {
            println!("{}", f.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    if !args.set.is_empty() {
        return Err(BadInput(format!(
            "--set: {}: a run folder is plotted as it was run; --set applies to a config file",
            args.outdir.display()
        ))
        .into());
    }
    if !args.outdir.join("summary.csv").exists() {
        return Err(BadInput(format!(
            "{}: not a finished heligear run folder (no summary.csv); run heligear sweep first, or --resume an interrupted one",
            args.outdir.display()
        ))
        .into());
    }
    // Plots go into the folder (and its list of heligear's files): not while
    // another run, report or plot writes it.
    let _lock = run::lock::FolderLock::take(&args.outdir)?;
    let options = plot::PlotOptions {
        mesh_periods: args.mesh_periods,
        max_order: args.max_order,
        column: args.column.clone(),
        parameter: args.parameter.clone(),
        channels: args.channel.clone(),
        max_rpm: args.max_rpm,
    };
    // A garbled file of the folder is bad input (exit 2); a failure to read
    // or write one is the machine's (exit 1).
    let files = plot::plot_run_dir(&args.outdir, args.format.into(), &options).map_err(|e| {
        if e.chain()
            .any(|c| c.downcast_ref::<std::io::Error>().is_some())
            || e.downcast_ref::<BadInput>().is_some()
        {
            e
        } else {
            let text: Vec<String> = e.chain().map(ToString::to_string).collect();
            BadInput(text.join(": ")).into()
        }
    })?;
    for f in &files {
        println!("{}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn estimate_cmd(args: &EstimateCliArgs) -> Result<ExitCode> {
    let run = RunArgs {
        config: args.config.clone(),
        out: args.out.clone(),
        jobs: args.jobs,
        summary_only: true,
        force: false,
        resume: None,
        plot: false,
        progress: ProgressMode::Auto,
        data_format: None,
        shard: None,
    };
    estimate::estimate(&estimate::EstimateArgs {
        run: &run,
        channel: &args.channel,
        measure: args.measure.0,
        measured_g: args.measured_g,
        measured_csv: args.measured_csv.as_deref(),
        column: args.column.as_deref(),
    })
}
