//! `heligear estimate`: the inverse estimate of the pitch-error scale (and
//! the ISO 1328-1 class it fits) from a measured vibration level, given as
//! a number or as an acceleration record with its mesh tone checked.

use crate::files::durable_write;
use crate::{load, BadInput, RunArgs};
use anyhow::{Context, Result};
use heligear_core::analysis;
use heligear_core::analysis::calibration::{calibrate, CalibrationError, ClassFit};
use heligear_core::measures::Measure;
use heligear_core::vocab::Sig;
use heligear_core::STANDARD_GRAVITY;
use std::fs;
use std::path::Path;
use std::process::ExitCode;

/// Arguments of `heligear estimate`.
pub struct EstimateArgs<'a> {
    pub run: &'a RunArgs,
    /// The channel measured, by its name in the study's map.
    pub channel: &'a str,
    pub measure: Measure,
    pub measured_g: Option<f64>,
    pub measured_csv: Option<&'a Path>,
    pub column: Option<&'a str>,
}

pub fn estimate(a: &EstimateArgs) -> Result<ExitCode> {
    let config = load(&a.run.config)?;
    let study = config.study().map_err(BadInput::from)?;
    if !study
        .sweep_paths
        .iter()
        .any(|p| p == "pitch_error.scale" || p == "pitch_error.amplitude_um")
    {
        return Err(BadInput(format!(
            "{}: sweep: the estimate fits the amplitude-error relation over a [sweep] of \"pitch_error.scale\" or \"pitch_error.amplitude_um\"",
            study.source_name
        ))
        .into());
    }
    let map = study.map();
    let channel = map.channel(a.channel).ok_or_else(|| {
        BadInput(format!(
            "--channel {}: not a channel of {} (it has {})",
            a.channel,
            study.source_name,
            map.channels
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    })?;
    let base = &study.case(0);
    let measured = match (a.measured_g, a.measured_csv) {
        (Some(g), None) if g.is_nan() => {
            return Err(BadInput(
                "--measured-g: not a number (NaN); give the measured level in g".into(),
            )
            .into())
        }
        (Some(g), None) if !(0.0..f64::INFINITY).contains(&g) => {
            return Err(BadInput(format!(
                "--measured-g: a level is an amplitude in g, at least 0 and finite; got {}",
                heligear_core::vocab::Sig(g)
            ))
            .into())
        }
        (Some(g), None) => g,
        (None, Some(path)) => measured_from_csv(
            path,
            a.column
                .unwrap_or(&format!("{}_m_s2", map.channels[channel].name)),
            base.pair.mesh_frequency_hz(),
            base.pair.pinion_speed_rpm,
            a.measure,
        )?,
        _ => {
            return Err(
                BadInput("give exactly one of --measured-g and --measured-csv".into()).into(),
            )
        }
    };
    let cal = calibrate(&study, channel, a.measure, measured, a.run.jobs, None).map_err(
        |e| -> anyhow::Error {
            match e {
                CalibrationError::Failed(_) | CalibrationError::Threads(_) => e.into(),
                e => BadInput(e.to_string()).into(),
            }
        },
    )?;
    let est = &cal.estimate;
    println!(
        "measured {} {}: {} g",
        a.channel,
        a.measure.name(),
        Sig(measured)
    );
    println!(
        "estimated pitch-error amplitude e_r: {:.3} um +- {:.3} um (1 sigma)",
        est.amplitude_um, est.uncertainty_um
    );
    println!(
        "  linear fit: {:.3} um (slope {:.6} g/um, residual {:.2e} g over {} points)",
        est.linear_fit_amplitude_um,
        est.slope_per_um,
        est.residual,
        est.points.len()
    );
    match &cal.iso_1328 {
        Some(ClassFit { class: Some(c), member }) => println!("  ISO 1328-1:2013 single pitch tolerance: within class {c} ({member} member), the finest class whose f_pT admits it"),
        Some(ClassFit { class: None, .. }) => println!("  ISO 1328-1:2013: beyond class 11"),
        None => {}
    }
    let json = serde_json::to_value(&cal)?;
    if let Some(dir) = &a.run.out {
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        durable_write(
            &dir.join("estimate.json"),
            serde_json::to_string_pretty(&json)?.as_bytes(),
        )?;
        crate::files::record_owned(dir, &[dir.join("estimate.json")])?;
    }
    Ok(ExitCode::SUCCESS)
}

/// How far the record's mesh tone may lie from the config's mesh
/// frequency: 1 %, or the record's own resolution when that is coarser.
const MESH_TONE_TOLERANCE: f64 = 0.01;

fn measured_from_csv(
    path: &Path,
    column: &str,
    mesh_hz: f64,
    speed_rpm: f64,
    measure: Measure,
) -> Result<f64> {
    // A regular file within the data cap only: a FIFO would block, and
    // /dev/zero would fill the memory.
    let bytes = heligear_core::input::read_capped(path, heligear_core::input::MAX_DATA_FILE_BYTES)
        .map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| BadInput(format!("{}: cannot read: {e}", path.display())))?;
    let mut lines = heligear_core::input::strip_bom(&text).lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let ti = header
        .iter()
        .position(|h| *h == "time_s")
        .ok_or_else(|| BadInput(format!("{}: no time_s column", path.display())))?;
    let ci = header.iter().position(|h| *h == column).ok_or_else(|| {
        BadInput(format!(
            "{}: no column {column} (columns: {})",
            path.display(),
            header.join(", ")
        ))
    })?;
    let (mut t, mut a) = (Vec::new(), Vec::new());
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let parse = |i: usize| f.get(i).and_then(|v| v.trim().parse::<f64>().ok());
        match (parse(ti), parse(ci)) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
                t.push(x);
                a.push(y);
            }
            _ => {
                return Err(BadInput(format!(
                    "{}: line {}: expected numbers in time_s and {column}",
                    path.display(),
                    n + 2
                ))
                .into())
            }
        }
    }
    check_mesh_tone(path, &t, &a, mesh_hz, speed_rpm)?;
    let g = if column.ends_with("_g") {
        1.0
    } else {
        1.0 / STANDARD_GRAVITY
    };
    match measure {
        Measure::Mesh1 => analysis::amplitude_at(&t, &a, mesh_hz)
            .map(|v| v * g)
            .ok_or_else(|| {
                BadInput(format!(
                    "{}: the record is shorter than one mesh period or not uniformly sampled",
                    path.display()
                ))
                .into()
            }),
        Measure::Rms => {
            let m = a.iter().sum::<f64>() / a.len().max(1) as f64;
            Ok((a.iter().map(|v| (v - m).powi(2)).sum::<f64>() / a.len().max(1) as f64).sqrt() * g)
        }
        other => Err(BadInput(format!(
            "--measure {}: from a CSV only mesh1 and rms are computed",
            other.name()
        ))
        .into()),
    }
}

/// Refuses a record whose mesh tone is not at the config's mesh frequency.
/// The strongest tone between 0.3 and 3.5 times it must be mesh order 1, 2
/// or 3 within [`MESH_TONE_TOLERANCE`] (or the record's resolution); for
/// order 2 or 3, order 1 must be there too (a tenth of it or more). A time
/// axis in other units, or a record at another speed, puts it elsewhere.
/// Prints the tone and the speed it means.
fn check_mesh_tone(path: &Path, t: &[f64], a: &[f64], mesh_hz: f64, speed_rpm: f64) -> Result<()> {
    let n = t.len();
    let span = if n > 1 {
        (t[n - 1] - t[0]) * n as f64 / (n - 1) as f64
    } else {
        0.0
    };
    let too_short = || -> anyhow::Error {
        BadInput(format!(
            "{}: the record ({} samples over {} s) is too short, or too coarsely sampled, to find its mesh tone near {} Hz: it needs 16 samples or more, at a sample rate above {} Hz (0.6 times the mesh frequency)",
            path.display(),
            n,
            Sig(span),
            Sig(mesh_hz),
            Sig(0.6 * mesh_hz)
        ))
        .into()
    };
    let (tone, peak) =
        analysis::strongest_tone(t, a, 0.3 * mesh_hz, 3.5 * mesh_hz).ok_or_else(too_short)?;
    let tolerance = MESH_TONE_TOLERANCE.max(1.0 / (span * mesh_hz));
    let ratio = tone / mesh_hz;
    let order = ratio.round();
    let near = (1.0..=3.0).contains(&order) && (ratio / order - 1.0).abs() <= tolerance;
    let first = if near && order > 1.0 {
        analysis::strongest_tone(
            t,
            a,
            mesh_hz * (1.0 - tolerance),
            mesh_hz * (1.0 + tolerance),
        )
        .filter(|(_, amp)| *amp >= 0.1 * peak)
    } else if near {
        Some((tone, peak))
    } else {
        None
    };
    // A stretched time axis (or a record at half the speed) puts mesh
    // order 1 at half the mesh frequency, with order 2 where order 1
    // belongs: a tone there of 0.3 times order 1's or more gives it away.
    let half = first.and_then(|(_, a1)| {
        analysis::strongest_tone(
            t,
            a,
            0.5 * mesh_hz * (1.0 - tolerance),
            0.5 * mesh_hz * (1.0 + tolerance),
        )
        .filter(|(_, ah)| *ah >= 0.3 * a1)
    });
    if let (Some((fh, ah)), Some((_, a1))) = (half, first) {
        return Err(BadInput(format!(
            "{}: the record has a tone at {} Hz, half the config's mesh frequency {} Hz, {} times as strong as the one at the mesh frequency: its time axis looks stretched by 2 (time_s in other units?), or the record was taken near {} rpm",
            path.display(),
            Sig(fh),
            Sig(mesh_hz),
            Sig(ah / a1),
            Sig(0.5 * speed_rpm)
        ))
        .into());
    }
    let Some((f1, _)) = first else {
        return Err(BadInput(format!(
            "{}: the record's strongest tone is at {} Hz, {} times the config's mesh frequency {} Hz at {} rpm, not mesh order 1, 2 or 3 (tolerance {:.1} %): if it is the mesh tone, the record was taken near {} rpm; set operating.speed_rpm to the speed of the measurement, or check that time_s is in seconds",
            path.display(),
            Sig(tone),
            Sig(ratio),
            Sig(mesh_hz),
            Sig(speed_rpm),
            100.0 * tolerance,
            Sig(speed_rpm * ratio)
        ))
        .into());
    };
    println!(
        "record: mesh tone at {} Hz ({:+.2} % from {} Hz), a speed of {} rpm",
        Sig(f1),
        100.0 * (f1 / mesh_hz - 1.0),
        Sig(mesh_hz),
        Sig(speed_rpm * f1 / mesh_hz)
    );
    Ok(())
}
