//! The output folder of a run: where it is, what a fresh run may replace,
//! what a resume checks and reads back, and the command that resumes it.

use super::RESULTS_REVISION;
use crate::checksums::{self, RunSums};
use crate::sink::{parquet, Resumed};
use crate::{BadInput, RunArgs};
use anyhow::{anyhow, Result};
use heligear_core::layout::{self, csv, SummarySchema};
use heligear_core::study::outcome::RunKey;
use heligear_core::study::{OutputFormat, Shard};
use heligear_core::system::map::CoordinateMap;
use heligear_core::Study;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The folder of a run: `--resume`'s or `--out`'s, else the config's
/// `output.directory`, else `results/<config name>`; a shard's default is
/// that folder with `-shard-K-of-N` appended.
pub(crate) fn output_dir(args: &RunArgs, study: &Study) -> PathBuf {
    if let Some(r) = &args.resume {
        return r.clone();
    }
    if let Some(o) = &args.out {
        return o.clone();
    }
    let whole = match &study.output.directory {
        Some(d) => PathBuf::from(d),
        None => {
            let stem = args
                .config
                .config
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "heligear".into());
            PathBuf::from("results").join(stem)
        }
    };
    match args.shard {
        Some(shard) => {
            let mut name = whole.clone().into_os_string();
            name.push(format!("-shard-{}-of-{}", shard.index, shard.count));
            PathBuf::from(name)
        }
        None => whole,
    }
}

/// What heligear writes into an output folder, files and folders.
fn own_entries() -> Vec<String> {
    let mut names = Vec::new();
    for stem in [
        layout::SUMMARY,
        layout::ANALYSIS,
        layout::FINAL_STATES,
        checksums::STEM,
    ] {
        names.push(layout::finished_file(stem));
        names.push(layout::partial_file(stem));
    }
    names.extend(
        [
            layout::RUN_JSON,
            layout::CASES_DIR,
            layout::JUMPS_FILE,
            layout::HYSTERESIS_FILE,
            layout::monte_carlo::STATISTICS_FILE,
            layout::monte_carlo::EXCEEDANCE_FILE,
            layout::monte_carlo::SENSITIVITY_FILE,
            layout::PLOTS_DIR,
            "report.md",
            "report.json",
            "estimate.json",
            parquet::SUMMARY_FILE,
        ]
        .map(String::from),
    );
    names.extend(parquet::TABLES.map(parquet::dataset_file));
    names.extend(parquet::partial_files());
    names
}

pub(crate) fn prepare_fresh(dir: &Path, force: bool) -> Result<()> {
    // An empty path names the current folder to the OS's writes, but
    // reading it fails as if it were missing: read it as `.`.
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let entries = match fs::read_dir(dir) {
        Ok(e) => e
            .flatten()
            .filter(|e| e.file_name() != super::lock::LOCK_FILE)
            .count(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => {
            return Err(anyhow!(e).context(format!("reading output folder {}", dir.display())))
        }
    };
    if entries == 0 {
        return Ok(());
    }
    if !force {
        return Err(BadInput(format!(
            "{}: the output folder is not empty; pass --force to replace heligear's files in it, --resume to finish an interrupted sweep, or --out to choose another folder",
            dir.display()
        ))
        .into());
    }
    let (own, foreign) = owned_files(dir)?;
    if !foreign.is_empty() {
        let shown: Vec<String> = foreign
            .iter()
            .take(3)
            .map(|p| p.display().to_string())
            .collect();
        let more = match foreign.len() {
            n if n > 3 => format!(" and {} more", n - 3),
            _ => String::new(),
        };
        return Err(BadInput(format!(
            "{}: --force replaces only heligear's own files, and the folder holds files heligear did not write where it writes: {}{more}; move them away, or choose another --out folder",
            dir.display(),
            shown.join(", ")
        ))
        .into());
    }
    for p in &own {
        let removed = if p.is_dir() {
            fs::remove_dir_all(p)
        } else {
            fs::remove_file(p)
        };
        match removed {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(anyhow!(e).context(format!("removing {}", p.display()))),
        }
    }
    // The folders heligear writes into go when nothing else is left in them.
    for sub in [layout::CASES_DIR, layout::PLOTS_DIR] {
        let _ = fs::remove_dir(dir.join(sub));
    }
    Ok(())
}

/// The files and folders of `dir` that heligear wrote, and those it did not
/// write where it would write (in `cases/`, in `plots/`, under its file
/// names). heligear's are: its tables, datasets and `run.json` in a folder
/// whose `run.json` is heligear's; the case folders of the runs that
/// `run.json` names, holding only heligear's case files; and the files of
/// its list (`.heligear-files`: plots, report, estimate).
fn owned_files(dir: &Path) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    let run_json: Option<serde_json::Value> = fs::read_to_string(dir.join(layout::RUN_JSON))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .filter(|v: &serde_json::Value| v.get("heligear_version").is_some());
    let listed: std::collections::BTreeSet<String> =
        crate::files::owned_list(dir).into_iter().collect();
    let (mut own, mut foreign) = (Vec::new(), Vec::new());
    let by_list = ["report.md", "report.json", "estimate.json"];
    for name in own_entries() {
        let p = dir.join(&name);
        if !p.exists() || name == layout::CASES_DIR || name == layout::PLOTS_DIR {
            continue;
        }
        // heligear writes files under these names; a folder under one is
        // not its.
        let a_file = fs::symlink_metadata(&p).is_ok_and(|m| m.is_file());
        let mine = a_file
            && if by_list.contains(&name.as_str()) {
                listed.contains(&name)
            } else {
                run_json.is_some()
            };
        if mine {
            own.push(p);
        } else {
            foreign.push(p);
        }
    }
    if dir.join(crate::files::OWNED_LIST).exists() {
        own.push(dir.join(crate::files::OWNED_LIST));
    }
    // Temporaries of an interrupted write of heligear's, and no other
    // dotted `.tmp` name.
    own.extend(own_temporaries(dir));
    let runs: Vec<String> = run_json
        .as_ref()
        .and_then(|v| v.get("cases"))
        .and_then(|c| c.as_array())
        .map(|cases| {
            cases
                .iter()
                .filter_map(|c| c.get("name").and_then(|n| n.as_str()).map(String::from))
                .collect()
        })
        .unwrap_or_default();
    // A run's folder: its case's name, with a branch suffix for a
    // continuation.
    let (own_cases, foreign_cases) = case_folders(dir, |base| {
        runs.iter().any(|r| {
            base == r
                || base
                    .strip_prefix(r.as_str())
                    .is_some_and(|t| t.starts_with('-'))
        })
    });
    own.extend(own_cases);
    foreign.extend(foreign_cases);
    let plots = fs::read_dir(dir.join(layout::PLOTS_DIR));
    for e in plots.into_iter().flatten().flatten() {
        let rel = format!("{}/{}", layout::PLOTS_DIR, e.file_name().to_string_lossy());
        if listed.contains(&rel) && e.file_type().is_ok_and(|t| t.is_file()) {
            own.push(e.path());
        } else {
            foreign.push(e.path());
        }
    }
    Ok((own, foreign))
}

/// Refuses to resume a folder that is not a heligear run of this config
/// (and of this shard, or whole as it is resumed).
pub(crate) fn check_resumable(
    dir: &Path,
    hash: &str,
    summary_only: bool,
    format: OutputFormat,
    shard: Option<Shard>,
) -> Result<()> {
    let run_json = dir.join(layout::RUN_JSON);
    let text = fs::read_to_string(&run_json)
        .map_err(|e| BadInput(format!("{}: cannot resume: {e}", run_json.display())))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        BadInput(format!(
            "{}: cannot resume: not a heligear run.json ({e})",
            run_json.display()
        ))
    })?;
    let revision = v
        .get("results_revision")
        .and_then(|r| r.as_u64())
        .unwrap_or(0);
    if revision != RESULTS_REVISION {
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was written by a heligear whose numbers differ in the last digits (results revision {revision}, this one {RESULTS_REVISION}); rerun it without --resume, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    let old = v.get("config_hash").and_then(|h| h.as_str()).unwrap_or("");
    if old != hash {
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was started with a different config (hash {old}, this config {hash}); give the same config and --set overrides, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    let was = v
        .get("summary_only")
        .and_then(|b| b.as_bool())
        .unwrap_or(false);
    if was != summary_only {
        let (then, now) = if was {
            ("with --summary-only", "without it")
        } else {
            ("without --summary-only", "with it")
        };
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was started {then} and is resumed {now}; give the same option, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    // Folders written before the format was recorded are CSV folders.
    let was = v.get("format").and_then(|f| f.as_str()).unwrap_or("csv");
    if was != format.name() {
        return Err(BadInput(format!(
            "{}: cannot resume: the folder was started with --format {was} and is resumed with --format {}; give the same format, or use a new --out folder",
            dir.display(),
            format.name()
        ))
        .into());
    }
    let was = v.get("shard").and_then(|s| s.as_str());
    let now = shard.map(|s| s.to_string());
    if was != now.as_deref() {
        let then = match was {
            Some(s) => format!("holds shard {s} of its study"),
            None => "holds the whole study (no shard)".into(),
        };
        let (resumed, give) = match (&now, was) {
            (Some(s), Some(w)) => (format!("with --shard {s}"), format!("give --shard {w}")),
            (Some(s), None) => (
                format!("with --shard {s}"),
                "resume it without --shard".into(),
            ),
            (None, Some(w)) => ("without --shard".into(), format!("give --shard {w}")),
            (None, None) => unreachable!("equal shards"),
        };
        return Err(BadInput(format!(
            "{}: cannot resume: run.json: shard: the folder {then} and is resumed {resumed}; {give}, or use a new --out folder",
            dir.display()
        ))
        .into());
    }
    Ok(())
}

/// The temporaries an interrupted write of heligear's leaves at the top of
/// `dir`: a file `.NAME.tmp` whose `NAME` is one of heligear's files.
/// Another dotted `.tmp` name, or a folder under such a name, is not
/// heligear's.
fn own_temporaries(dir: &Path) -> Vec<PathBuf> {
    let names: std::collections::BTreeSet<String> = own_entries()
        .into_iter()
        .filter(|n| n != layout::CASES_DIR && n != layout::PLOTS_DIR)
        .chain([crate::files::OWNED_LIST.to_string()])
        .collect();
    let mut found = Vec::new();
    for e in fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let of = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp"));
        let a_file = e.file_type().is_ok_and(|t| t.is_file());
        if of.is_some_and(|n| names.contains(n)) && a_file {
            found.push(e.path());
        }
    }
    found
}

/// The entries of `dir/cases` that are heligear's, and those that are not.
/// heligear's are the folders of runs (`is_run` of the name, or of the name
/// inside a temporary `.NAME.tmp`) that hold only case files; anything
/// else (a file, a folder of another name, a run's folder holding a file of
/// another name) is not, and nothing in it may be removed.
fn case_folders(dir: &Path, is_run: impl Fn(&str) -> bool) -> (Vec<PathBuf>, Vec<PathBuf>) {
    let (mut own, mut foreign) = (Vec::new(), Vec::new());
    let cases = fs::read_dir(dir.join(layout::CASES_DIR));
    for e in cases.into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let base = name
            .strip_prefix('.')
            .and_then(|n| n.strip_suffix(".tmp"))
            .unwrap_or(&name);
        let a_folder = e.file_type().is_ok_and(|t| t.is_dir());
        let only_case_files = a_folder
            && fs::read_dir(e.path()).is_ok_and(|files| {
                files.flatten().all(|f| {
                    f.file_type().is_ok_and(|t| t.is_file())
                        && layout::CASE_FILES.contains(&f.file_name().to_string_lossy().as_ref())
                })
            });
        if is_run(base) && only_case_files {
            own.push(e.path());
        } else {
            foreign.push(e.path());
        }
    }
    (own, foreign)
}

/// Refuses to resume a folder whose `cases/` holds what heligear did not
/// write (a file in a case's folder, a folder of another name), as
/// `--force` refuses it: a resume rewrites the folders of the cases it
/// redoes, and removes its own temporaries.
pub(crate) fn check_case_folders(dir: &Path, study: &Study) -> Result<()> {
    let runs = layout::keys_by_name(study);
    let (_, foreign) = case_folders(dir, |base| runs.contains_key(base));
    if foreign.is_empty() {
        return Ok(());
    }
    let shown: Vec<String> = foreign
        .iter()
        .take(3)
        .map(|p| p.display().to_string())
        .collect();
    let more = match foreign.len() {
        n if n > 3 => format!(" and {} more", n - 3),
        _ => String::new(),
    };
    Err(BadInput(format!(
        "{}: cannot resume: the folder holds files heligear did not write where it writes its cases: {}{more}; move them away, then resume",
        dir.display(),
        shown.join(", ")
    ))
    .into())
}

/// Removes what an interrupted run of `study` left under temporary names:
/// heligear's own files `.NAME.tmp` at the top, and the temporary folders
/// `cases/.RUN.tmp` of its runs that hold only case files. Any other
/// dotted `.tmp` name is the user's and stays.
pub(crate) fn remove_temporaries(dir: &Path, study: &Study) {
    for p in own_temporaries(dir) {
        let _ = fs::remove_file(&p);
    }
    let runs = layout::keys_by_name(study);
    let (own, _) = case_folders(dir, |base| runs.contains_key(base));
    for p in own {
        let temporary = p
            .file_name()
            .is_some_and(|n| crate::files::is_tmp_name(&n.to_string_lossy()));
        if temporary {
            let _ = fs::remove_dir_all(&p);
        }
    }
}

/// The command that resumes this run, as the user would type it.
pub(crate) fn resume_command(args: &RunArgs, sweep: bool, dir: &Path) -> String {
    let mut words = vec![
        "heligear".to_string(),
        if sweep { "sweep" } else { "simulate" }.to_string(),
        shell_word(&args.config.config.display().to_string()),
    ];
    for s in &args.config.set {
        words.push("--set".into());
        words.push(shell_word(s));
    }
    if args.config.confine_data_files {
        words.push("--confine-data-files".into());
    }
    if args.summary_only {
        words.push("--summary-only".into());
    }
    if let Some(f) = args.data_format {
        words.push("--format".into());
        words.push(f.name().into());
    }
    if let Some(shard) = args.shard {
        words.push("--shard".into());
        words.push(shard.to_string());
    }
    words.push("--resume".into());
    words.push(shell_word(&dir.display().to_string()));
    words.join(" ")
}

/// `s` as one word of a POSIX shell command (quoted unless plain).
pub(crate) fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// What an interrupted folder holds, read back and checked: the rows of
/// each table that a resume keeps, and how many it could not keep.
pub(crate) struct ReadBack {
    pub(crate) resumed: Resumed,
    /// Runs with a row in some table that were not kept (a row cut,
    /// tampered with, contradicting its run, of other parameters,
    /// duplicated, or missing its case files): they are redone.
    pub(crate) redone: usize,
    /// Lines that name no run of this study (cut before the name, or of
    /// another sweep): ignored.
    pub(crate) stray: usize,
}

/// Reads the tables of an interrupted run of `study` back.
///
/// A row is kept only when it parses to what its status allows, names a
/// run of this study, agrees with that run (its branch and swept values),
/// appears once, hashes with the run's other rows and case data to the
/// run's line of `checksums` (see [`crate::checksums`]), and, when the run
/// writes case files, its case folder is complete. A run is kept when all its tables keep a row for it and the
/// rows agree on whether it failed; a continuation keeps only the finished
/// prefix of each chain.
pub(crate) fn read_back(
    dir: &Path,
    study: &Study,
    case_files: bool,
    format: OutputFormat,
) -> Result<ReadBack> {
    let schema = SummarySchema::of(study);
    let keys = layout::keys_by_name(study);
    let mut stray = 0;
    let mut take = |stem: &str, header: &[String]| -> Result<TableRows> {
        let table = read_table(dir, stem, header, &keys)?;
        stray += table.stray;
        Ok(table)
    };
    // A whole summary row is the mark of a finished run: the runs it names
    // and that are not kept are the ones redone.
    let TableRows {
        rows: summary_lines,
        seen,
        ..
    } = take(layout::SUMMARY, &schema.header())?;
    let analysis_header: Vec<String> = layout::ANALYSIS_HEADER.map(String::from).to_vec();
    let analysis_lines = take(layout::ANALYSIS, &analysis_header)?.rows;
    let continuation = study.continuation.is_some();
    let state_lines = if continuation {
        take(
            layout::FINAL_STATES,
            &layout::final_states_header(&schema.map),
        )?
        .rows
    } else {
        BTreeMap::new()
    };
    let sum_lines = take(
        checksums::STEM,
        checksums::HEADER.map(String::from).as_ref(),
    )?
    .rows;
    let packed = match (case_files, format) {
        (true, OutputFormat::Parquet) => Some(parquet::PackedRuns::scan(dir)?),
        _ => None,
    };
    let mut resumed = Resumed::default();
    for (key, line) in &summary_lines {
        let values = study.case_values(key.case);
        let Ok(r) = csv::parse_summary_line(&schema, line) else {
            continue;
        };
        let agrees = r.branch == key.branch
            && r.values
                .iter()
                .map(String::as_str)
                .eq(values.iter().map(|v| v.label()));
        // The run's checksums, and its rows and files as they were written:
        // a row edited, or a file cut or edited, is not kept.
        let Some(sums) = sum_lines
            .get(key)
            .and_then(|l| RunSums::parse(l))
            .filter(|(name, _)| *name == r.name)
            .map(|(_, sums)| sums)
        else {
            continue;
        };
        let state_line = if continuation {
            state_lines.get(key).map(String::as_str)
        } else {
            None
        };
        let rows = analysis_lines
            .get(key)
            .is_some_and(|a| sums.rows_agree(line, a, state_line))
            && (!continuation || state_line.is_some());
        let files = if !case_files || !r.is_ok() {
            Some(None)
        } else {
            let found = match format {
                OutputFormat::Csv => {
                    let folder = dir.join(layout::CASES_DIR).join(&r.name);
                    let whole = case_folder_complete(
                        &folder,
                        &schema.map,
                        study.output.timeseries_mesh_periods > 0,
                    );
                    whole.then(|| case_file_sums(&folder)).flatten()
                }
                OutputFormat::Parquet => packed.as_ref().and_then(|p| p.sums(&r.name)),
            };
            found.filter(|f| sums.files == Some(*f)).map(Some)
        };
        if let (true, true, Some(files)) = (agrees, rows, files) {
            if let Some(f) = files {
                resumed.files.insert(*key, f);
            }
            resumed.summary.insert(*key, r);
        }
    }
    // A row of another case's parameters (a folder whose run.json was
    // edited to pass for this config's) is dropped, and its run redone.
    for (key, line) in &analysis_lines {
        match csv::parse_analysis_line(line) {
            Ok(a) if a.params_hash == study.case_fingerprint(key.case) => {
                resumed.analysis.insert(*key, a.record);
            }
            _ => continue,
        }
    }
    // A state no finished run can end in (beyond its divergence limit, or
    // not finite) is not kept, and its run is redone.
    for (key, line) in &state_lines {
        if let Ok((_, s)) = csv::parse_final_state_line(&schema.map, line) {
            let admissible = s.as_deref().is_none_or(|s| {
                heligear_core::study::continuation::admissible_final_state(study, key.case, s)
            });
            if admissible {
                resumed.states.insert(*key, s);
            }
        }
    }
    // A run is finished when every table has its row and they agree.
    let consistent = |key: &RunKey, ok: bool| {
        resumed.analysis.get(key).is_some_and(|a| a.is_some() == ok)
            && (!continuation || resumed.states.get(key).is_some_and(|s| s.is_some() == ok))
    };
    let whole: Vec<RunKey> = resumed
        .summary
        .iter()
        .filter(|(k, r)| consistent(k, r.is_ok()))
        .map(|(k, _)| *k)
        .collect();
    let mut keep: std::collections::BTreeSet<RunKey> = whole.into_iter().collect();
    if continuation {
        let candidates = keep
            .iter()
            .map(|k| (*k, resumed.states.get(k).cloned().flatten()))
            .collect();
        keep = heligear_core::study::continuation::finished_prefixes(study, &candidates)
            .into_keys()
            .collect();
    }
    let redone = seen.iter().filter(|k| !keep.contains(k)).count();
    resumed.summary.retain(|k, _| keep.contains(k));
    resumed.analysis.retain(|k, _| keep.contains(k));
    resumed.states.retain(|k, _| keep.contains(k));
    Ok(ReadBack {
        resumed,
        redone,
        stray,
    })
}

/// Whether a case folder holds its three files, each whole: its header
/// line (of the study's form) first and a newline last (a file cut or
/// emptied by hand is not; a folder is renamed into place only once all
/// three are written). `timeseries_rows` is false when the study writes
/// no time series (`output.timeseries_mesh_periods = 0`): its file is then
/// the header alone, as heligear writes it.
pub(crate) fn case_folder_complete(dir: &Path, map: &CoordinateMap, timeseries_rows: bool) -> bool {
    [
        (
            layout::TIMESERIES_FILE,
            layout::timeseries_header(map),
            timeseries_rows,
        ),
        (layout::SPECTRUM_FILE, layout::spectrum_header(map), true),
        (layout::POINCARE_FILE, layout::poincare_header(map), true),
    ]
    .iter()
    .all(|(f, header, rows)| whole_table_file(&dir.join(f), &csv::header_line(header), *rows))
}

/// The CRC-32 of each of a case folder's files, in
/// [`layout::CASE_FILES`] order; `None` when one cannot be read.
pub(crate) fn case_file_sums(dir: &Path) -> Option<[u32; 3]> {
    let mut sums = [0; 3];
    for (f, sum) in layout::CASE_FILES.iter().zip(&mut sums) {
        *sum = checksums::crc_of_file(&dir.join(f)).ok()?;
    }
    Some(sums)
}

/// Whether `path` starts with `header` (with its newline) and ends with a
/// newline after at least one row (or, without `rows`, is the header
/// alone), read from its two ends only.
fn whole_table_file(path: &Path, header: &str, rows: bool) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let Ok(mut f) = fs::File::open(path) else {
        return false;
    };
    let mut head = vec![0u8; header.len()];
    let mut last = [0u8; 1];
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    if !rows {
        return len == header.len() as u64
            && f.read_exact(&mut head).is_ok()
            && head == header.as_bytes();
    }
    len > header.len() as u64
        && f.read_exact(&mut head).is_ok()
        && head == header.as_bytes()
        && f.seek(SeekFrom::End(-1)).is_ok()
        && f.read_exact(&mut last).is_ok()
        && last[0] == b'\n'
}

/// What a table of an interrupted run holds.
#[derive(Default)]
struct TableRows {
    /// The whole lines, by run.
    rows: BTreeMap<RunKey, String>,
    /// Every run a whole line names (kept or not).
    seen: std::collections::BTreeSet<RunKey>,
    /// Lines naming no run of this study.
    stray: usize,
}

/// The whole lines of `STEM.partial.csv` (or `STEM.csv` of a finished run)
/// by run. A line cut by an interruption (no newline) or naming a run twice
/// is left out, and its run is redone; a line naming no run of this study
/// is counted as stray.
fn read_table(
    dir: &Path,
    stem: &str,
    header: &[String],
    keys: &BTreeMap<String, RunKey>,
) -> Result<TableRows> {
    let mut rows = BTreeMap::new();
    let mut source = dir.join(layout::partial_file(stem));
    if !source.exists() {
        source = dir.join(layout::finished_file(stem));
    }
    let text = match fs::read(&source) {
        // Line ends made CRLF by an editor read as heligear's own.
        Ok(bytes) => String::from_utf8_lossy(&bytes).replace("\r\n", "\n"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(TableRows::default()),
        Err(e) => {
            return Err(anyhow!(e).context(format!("cannot resume: reading {}", source.display())))
        }
    };
    let header_line = csv::header_line(header);
    let mut lines = text.split_inclusive('\n');
    match lines.next() {
        Some(first) if first == header_line => {}
        // A header cut by the interruption: no row was written after it.
        Some(first) if !first.ends_with('\n') && header_line.starts_with(first) => {
            return Ok(TableRows::default())
        }
        None => return Ok(TableRows::default()),
        Some(_) => {
            return Err(BadInput(format!(
                "{}: cannot resume: its columns are not the ones this config gives; use a new --out folder",
                source.display()
            ))
            .into())
        }
    }
    let mut count: BTreeMap<RunKey, usize> = BTreeMap::new();
    let mut stray = 0;
    for line in lines {
        let name = csv::split(line.trim_end_matches('\n')).swap_remove(0);
        match keys.get(&name) {
            Some(&k) if line.ends_with('\n') => {
                *count.entry(k).or_default() += 1;
                rows.insert(k, line.to_string());
            }
            // The line being written when the run stopped.
            Some(_) => {}
            None => stray += 1,
        }
    }
    // A run named twice: neither row is trusted.
    for (k, n) in &count {
        if *n > 1 {
            rows.remove(k);
        }
    }
    Ok(TableRows {
        rows,
        seen: count.into_keys().collect(),
        stray,
    })
}
