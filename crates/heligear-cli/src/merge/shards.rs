//! The shard folders given to a merge: read, checked as one whole split of
//! one config, the study rebuilt from them, their tables read back, and
//! their case folders checked and linked.

use super::*;
use crate::checksums::{self, RunSums};
use crate::files::remove_case_folder;
use layout::CASE_FILES;

/// One shard folder given to the merge, with its `run.json`.
pub(super) struct ShardFolder {
    pub(super) dir: PathBuf,
    pub(super) run: Value,
    pub(super) shard: Shard,
    pub(super) hash: String,
}

impl ShardFolder {
    pub(super) fn run_json(&self) -> PathBuf {
        self.dir.join(layout::RUN_JSON)
    }

    pub(super) fn text(&self, key: &str) -> Option<&str> {
        self.run.get(key).and_then(Value::as_str)
    }

    pub(super) fn format(&self) -> &str {
        // Folders written before the format was recorded are CSV folders.
        self.text("format").unwrap_or("csv")
    }

    pub(super) fn summary_only(&self) -> bool {
        self.run
            .get("summary_only")
            .and_then(Value::as_bool)
            .unwrap_or(false)
    }
}

pub(super) fn bad(message: String) -> anyhow::Error {
    BadInput(message).into()
}

/// Reads the `run.json` of shard folder `dir`.
pub(super) fn read_shard(dir: &Path) -> Result<ShardFolder> {
    if !dir.is_dir() {
        return Err(bad(format!(
            "{}: no such folder; give the folders that heligear sweep --shard K/N wrote",
            dir.display()
        )));
    }
    let path = dir.join(layout::RUN_JSON);
    let text = match fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(bad(format!(
                "{}: not a heligear run folder (no run.json); give the folders that heligear sweep --shard K/N wrote",
                dir.display()
            )))
        }
        Err(e) => return Err(anyhow!(e).context(format!("reading {}", path.display()))),
    };
    let run: Value = serde_json::from_str(&text)
        .ok()
        .filter(|v: &Value| v.get("heligear_version").is_some())
        .ok_or_else(|| bad(format!("{}: not a heligear run.json", path.display())))?;
    let shard = match run.get("shard") {
        None | Some(Value::Null) => {
            return Err(bad(format!(
                "{}: shard: none: the folder holds a whole run of its study, not a shard; merge the folders of heligear sweep --shard K/N",
                path.display()
            )))
        }
        Some(v) => v
            .as_str()
            .and_then(|s| Shard::parse(s).ok())
            .ok_or_else(|| bad(format!("{}: shard: expected K/N, got {v}", path.display())))?,
    };
    let hash = run
        .get("config_hash")
        .and_then(Value::as_str)
        .ok_or_else(|| bad(format!("{}: config_hash: missing", path.display())))?
        .to_string();
    Ok(ShardFolder {
        dir: dir.to_path_buf(),
        run,
        shard,
        hash,
    })
}

/// Whether two paths name the same folder (both existing).
pub(super) fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuses a set of shards that is not one whole split of one config:
/// returns them in shard order.
pub(super) fn check_set(given: Vec<ShardFolder>) -> Result<Vec<ShardFolder>> {
    let first = &given[0];
    for s in &given[1..] {
        if s.hash != first.hash {
            return Err(bad(format!(
                "{}: the shards are of different configs: {} has config hash {} and {} has {}; merge the shards of one config (the same file and --set overrides)",
                s.run_json().display(),
                s.dir.display(),
                s.hash,
                first.dir.display(),
                first.hash
            )));
        }
    }
    let count = first.shard.count;
    for s in &given[1..] {
        if s.shard.count != count {
            return Err(bad(format!(
                "{}: shard: {} is one of {} shards, and {}'s ({}) one of {count}; merge the shards of one split",
                s.run_json().display(),
                s.shard,
                s.shard.count,
                first.dir.display(),
                first.shard
            )));
        }
    }
    let mut by_index: BTreeMap<usize, ShardFolder> = BTreeMap::new();
    for s in given {
        if let Some(other) = by_index.get(&s.shard.index) {
            return Err(bad(format!(
                "shard {} is given twice: {} and {}; give each shard's folder once",
                s.shard,
                other.dir.display(),
                s.dir.display()
            )));
        }
        by_index.insert(s.shard.index, s);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !by_index.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        let given: Vec<String> = by_index
            .values()
            .map(|s| format!("{} in {}", s.shard, s.dir.display()))
            .collect();
        let config = by_index
            .values()
            .next()
            .and_then(|s| s.text("config_source"))
            .unwrap_or("CONFIG");
        let (what, run) = match missing.as_slice() {
            [one] => (
                "shard",
                format!("run it with heligear sweep {config} --shard {one}"),
            ),
            _ => (
                "shards",
                format!("run them with heligear sweep {config} --shard K/{count}"),
            ),
        };
        return Err(bad(format!(
            "missing {what} {} of {count}: a merge needs every shard 1/{count} to {count}/{count} once (given: {}); {run} and the same --set overrides, and give every folder",
            missing.join(", "),
            given.join(", ")
        )));
    }
    let shards: Vec<ShardFolder> = by_index.into_values().collect();
    let first = &shards[0];
    for s in &shards[1..] {
        if s.format() != first.format() {
            return Err(bad(format!(
                "{}: format: {}, and {}'s is {}; the shards of a merge are written in one --format",
                s.run_json().display(),
                s.format(),
                first.dir.display(),
                first.format()
            )));
        }
        if s.summary_only() != first.summary_only() {
            let with = |b: bool| if b { "with" } else { "without" };
            return Err(bad(format!(
                "{}: summary_only: {} was run {} --summary-only and {} {} it; the shards of a merge are run alike",
                s.run_json().display(),
                s.dir.display(),
                with(s.summary_only()),
                first.dir.display(),
                with(first.summary_only())
            )));
        }
    }
    for s in &shards {
        let revision = s
            .run
            .get("results_revision")
            .and_then(Value::as_u64)
            .unwrap_or(0);
        if revision != RESULTS_REVISION {
            return Err(bad(format!(
                "{}: results_revision: {revision}, and this heligear writes {RESULTS_REVISION}: its numbers differ in the last digits; rerun the shard with this heligear (--force)",
                s.run_json().display()
            )));
        }
        let finished = s.run.get("finished").and_then(Value::as_bool) == Some(true);
        let summary = s.dir.join(layout::finished_file(layout::SUMMARY));
        if !finished || !summary.is_file() {
            let number = |key: &str| {
                s.run
                    .get(key)
                    .and_then(Value::as_u64)
                    .map_or("?".to_string(), |n| n.to_string())
            };
            // The recorded command names the folder the shard ran in;
            // shards are often copied off their machines, so the folder
            // given here replaces it (the command ends with --resume DIR).
            let here = folder::shell_word(&s.dir.display().to_string());
            let resume = match s.text("resume_command") {
                Some(c) => match c.rfind(" --resume ") {
                    Some(at) => format!("{} --resume {here}", &c[..at]),
                    None => c.to_string(),
                },
                None => format!("heligear sweep CONFIG --shard {} --resume {here}", s.shard),
            };
            return Err(bad(format!(
                "{}: shard {} is not finished ({} of {} cases; run.json finished: {}); resume it with: {resume}, then merge again",
                s.dir.display(),
                s.shard,
                number("cases_finished"),
                number("cases_total"),
                finished
            )));
        }
    }
    Ok(shards)
}

/// The study of the config stored in `s`'s `run.json` (`config_toml`, the
/// text of its `config`), checked against its hash.
pub(super) fn rebuild(s: &ShardFolder) -> Result<(Config, Study)> {
    let path = s.run_json();
    let source = s.text("config_source").unwrap_or("run.json").to_string();
    // The TOML text gives back every double as it was; the JSON table is
    // read where the text is missing.
    let mut config = match s.text("config_toml") {
        Some(text) => Config::from_toml_str(text, &source).map_err(|e| {
            bad(format!(
                "{}: config_toml: not a config: {e}",
                path.display()
            ))
        })?,
        None => {
            let table: toml::Table = s
                .run
                .get("config")
                .cloned()
                .and_then(|c| serde_json::from_value(c).ok())
                .ok_or_else(|| bad(format!("{}: config: not a config table", path.display())))?;
            Config::from_table(table, &source)
        }
    };
    // Data files are found as the run found them: beside the config file
    // (the absolute folder the shard recorded, else as the source is named).
    match s
        .text("config_dir")
        .map(PathBuf::from)
        .filter(|d| d.is_dir())
    {
        Some(dir) => config = config.with_base_dir(dir),
        None => {
            if let Some(parent) = Path::new(&source).parent() {
                config = config.with_base_dir(parent);
            }
        }
    }
    let study = config.study_with_threads(None).map_err(|e| {
        bad(format!(
            "{}: config: the config stored there does not make a study here: {e}",
            path.display()
        ))
    })?;
    let hash = study_hash(&study);
    if hash != s.hash {
        return Err(bad(format!(
            "{}: config_hash: {}, and the config stored there gives {hash} here; the file was edited, or the data files the config names changed",
            path.display(),
            s.hash
        )));
    }
    if study.continuation.is_some() {
        return Err(bad(format!(
            "{}: continuation: a continuation study is not sharded",
            path.display()
        )));
    }
    Ok((config, study))
}

/// The whole rows of `file` (a shard's finished table of `header`), by run:
/// exactly one for each run of `range`.
pub(super) fn read_rows(
    file: &Path,
    header: &[String],
    keys: &BTreeMap<String, RunKey>,
    study: &Study,
    shard: Shard,
    range: &Range<usize>,
) -> Result<BTreeMap<RunKey, String>> {
    let bytes = fs::read(file).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            bad(format!(
                "{}: missing: the shard folder is incomplete; rerun shard {shard} with --force",
                file.display()
            ))
        } else {
            anyhow!(e).context(format!("reading {}", file.display()))
        }
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let mut lines = text.split_inclusive('\n');
    if lines.next() != Some(csv::header_line(header).as_str()) {
        return Err(bad(format!(
            "{}: its columns are not the ones the config gives",
            file.display()
        )));
    }
    let mut rows = BTreeMap::new();
    for line in lines {
        let name = csv::split(line.trim_end_matches('\n')).swap_remove(0);
        let key = *keys.get(&name).ok_or_else(|| {
            bad(format!(
                "{}: case: {name}: no case of this config",
                file.display()
            ))
        })?;
        if !line.ends_with('\n') {
            return Err(bad(format!(
                "{}: case {name}: the row is cut off (no newline)",
                file.display()
            )));
        }
        if !range.contains(&key.case) {
            return Err(bad(format!(
                "{}: case {name}: not a case of shard {shard} (its cases are indices {} to {} of {})",
                file.display(),
                range.start,
                range.end.saturating_sub(1),
                study.case_count()
            )));
        }
        if rows.insert(key, line.to_string()).is_some() {
            return Err(bad(format!("{}: case {name}: two rows", file.display())));
        }
    }
    if let Some(k) = RunKey::all(study)
        .into_iter()
        .find(|k| range.contains(&k.case) && !rows.contains_key(k))
    {
        return Err(bad(format!(
            "{}: no row for case {} of shard {shard}; the shard folder is incomplete: rerun it with --force",
            file.display(),
            k.name_in(study)
        )));
    }
    Ok(rows)
}

/// The summary and analysis rows of every shard, read back and checked as
/// a resume checks the rows it keeps: each row must hash to its run's line
/// of the shard's `checksums.csv`, whose case-data checksums come back in
/// [`Resumed::files`] (checked against the files by [`check_case_folder`]
/// and [`super::parts::locate_parts`]).
pub(super) fn read_tables(shards: &[ShardFolder], study: &Study) -> Result<Resumed> {
    let schema = SummarySchema::of(study);
    let keys = layout::keys_by_name(study);
    let analysis_header: Vec<String> = layout::ANALYSIS_HEADER.map(String::from).to_vec();
    let sums_header: Vec<String> = checksums::HEADER.map(String::from).to_vec();
    let mut resumed = Resumed::default();
    for s in shards {
        let range = s.shard.range(study.case_count());
        let total = s.run.get("cases_total").and_then(Value::as_u64);
        if total != Some(range.len() as u64) {
            return Err(bad(format!(
                "{}: cases_total: {}, and shard {} of this config's {} cases holds {}",
                s.run_json().display(),
                total.map_or("missing".to_string(), |t| t.to_string()),
                s.shard,
                study.case_count(),
                range.len()
            )));
        }
        let sums_file = s.dir.join(layout::finished_file(checksums::STEM));
        let mut sums = BTreeMap::new();
        for (key, line) in read_rows(&sums_file, &sums_header, &keys, study, s.shard, &range)? {
            let name = key.name_in(study);
            match RunSums::parse(&line) {
                Some((n, run)) if n == name => sums.insert(key, run),
                _ => {
                    return Err(bad(format!(
                        "{}: case {name}: not a line of checksums as heligear writes them; rerun shard {} with --force",
                        sums_file.display(),
                        s.shard
                    )))
                }
            };
        }
        let edited = |file: &Path, key: &RunKey| {
            bad(format!(
                "{}: case {}: the row is not the one the shard wrote (its CRC-32 is not the one {} holds); rerun shard {} with --force",
                file.display(),
                key.name_in(study),
                sums_file.display(),
                s.shard
            ))
        };
        let file = s.dir.join(layout::finished_file(layout::SUMMARY));
        let summary_rows = read_rows(&file, &schema.header(), &keys, study, s.shard, &range)?;
        for (key, line) in &summary_rows {
            if checksums::crc(line.as_bytes()) != sums[key].summary {
                return Err(edited(&file, key));
            }
        }
        for (key, line) in summary_rows {
            let case = &study.case(key.case);
            let r = csv::parse_summary_line(&schema, &line)
                .map_err(|e| bad(format!("{}: case {}: {e}", file.display(), case.name)))?;
            let agrees = r
                .values
                .iter()
                .map(String::as_str)
                .eq(case.values.iter().map(|v| v.label()));
            if !agrees {
                return Err(bad(format!(
                    "{}: case {}: its swept values ({}) are not the config's ({})",
                    file.display(),
                    case.name,
                    r.values.join(", "),
                    case.values
                        .iter()
                        .map(|v| v.label())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            resumed.summary.insert(key, r);
        }
        let file = s.dir.join(layout::finished_file(layout::ANALYSIS));
        for (key, line) in read_rows(&file, &analysis_header, &keys, study, s.shard, &range)? {
            if checksums::crc(line.as_bytes()) != sums[&key].analysis {
                return Err(edited(&file, &key));
            }
            let case = &study.case(key.case);
            let a = csv::parse_analysis_line(&line)
                .map_err(|e| bad(format!("{}: case {}: {e}", file.display(), case.name)))?;
            let expected = study.case_fingerprint(key.case);
            if a.params_hash != expected {
                return Err(bad(format!(
                    "{}: case {}: params_hash: {}, not the parameters of this config's case ({expected})",
                    file.display(),
                    case.name,
                    a.params_hash
                )));
            }
            if a.record.is_some() != resumed.summary[&key].is_ok() {
                return Err(bad(format!(
                    "{}: case {}: the row and summary.csv's disagree on whether the case failed",
                    file.display(),
                    case.name
                )));
            }
            resumed.analysis.insert(key, a.record);
        }
        for (key, run) in sums {
            if let Some(files) = run.files {
                resumed.files.insert(key, files);
            }
        }
    }
    Ok(resumed)
}

/// Refuses a shard's case folder `dir` (of a finished case of `study`)
/// that lacks a file, or whose files are not whole as `--resume` checks
/// them: the header of the study's form first and a newline last (a file
/// cut by hand or torn ends mid-line), and each file's CRC-32 the one of
/// `sums` (the run's checksums: a file cut at a line boundary or with a
/// number changed).
pub(super) fn check_case_folder(
    dir: &Path,
    shard: Shard,
    study: &Study,
    sums: Option<[u32; 3]>,
) -> Result<()> {
    for f in CASE_FILES {
        if !dir.join(f).is_file() {
            return Err(bad(format!(
                "{}: missing: the shard's case files are incomplete; rerun shard {shard} with --force",
                dir.join(f).display()
            )));
        }
    }
    let map = study.map();
    if !folder::case_folder_complete(dir, &map, study.output.timeseries_mesh_periods > 0) {
        return Err(bad(format!(
            "{}: a case file is cut or does not start with its header (not as heligear wrote it); rerun shard {shard} with --force",
            dir.display()
        )));
    }
    let found = folder::case_file_sums(dir);
    for (i, f) in CASE_FILES.iter().enumerate() {
        let (is, was) = (found.map(|s| s[i]), sums.map(|s| s[i]));
        if is.is_none() || is != was {
            return Err(bad(format!(
                "{}: not the file the shard wrote (its CRC-32 is not the one checksums.csv holds); rerun shard {shard} with --force",
                dir.join(f).display()
            )));
        }
    }
    Ok(())
}

/// Makes `to` (a case folder of OUT) hold the files of `from` (a shard's):
/// hard links where the file system allows, else copies; written under a
/// temporary name and renamed when whole.
pub(super) fn link_case(from: &Path, to: &Path) -> Result<()> {
    let tmp = tmp_name(to);
    let result = (|| -> std::io::Result<()> {
        remove_case_folder(&tmp)?;
        fs::create_dir(&tmp)?;
        for f in CASE_FILES {
            let (a, b) = (from.join(f), tmp.join(f));
            if fs::hard_link(&a, &b).is_err() {
                fs::copy(&a, &b)?;
            }
        }
        fs::rename(&tmp, to)
    })();
    if let Err(e) = result {
        let _ = remove_case_folder(&tmp);
        return Err(anyhow!(e).context(format!(
            "writing {} from {}",
            to.display(),
            from.display()
        )));
    }
    Ok(())
}
