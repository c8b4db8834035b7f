//! Data files a config refers to (measured pitch deviations, a tabulated
//! transmission error or stiffness): found beside the config, read once per
//! study, parsed as numeric CSV tables, every fault named with the file,
//! its line and column, and the config key that points to it.

use super::check::Checker;
use crate::error::ConfigError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Where a config's relative file names are found, and the files already
/// read (a sweep resolves every case, and each would read them again).
#[derive(Debug, Default)]
pub(crate) struct Files {
    base: Option<PathBuf>,
    read: Mutex<HashMap<PathBuf, Result<std::sync::Arc<str>, String>>>,
}

/// A numeric CSV table: its header and rows, with the line of each row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DataTable {
    /// The file as messages name it.
    pub(crate) path: String,
    pub(crate) columns: Vec<String>,
    pub(crate) rows: Vec<(usize, Vec<f64>)>,
    /// FNV-1a 64-bit hash of the bytes, for the provenance.
    pub(crate) hash: u64,
}

impl DataTable {
    /// The values of column `name`, or an error naming the columns found.
    pub(crate) fn column(
        &self,
        name: &str,
        key: &str,
        c: &Checker,
    ) -> Result<Vec<f64>, ConfigError> {
        let k = self.columns.iter().position(|h| h == name).ok_or_else(|| {
            c.err(
                key,
                format!("{:?}", self.path),
                &format!(
                    "{}: no column {name:?} (the header has {:?})",
                    self.path, self.columns
                ),
            )
        })?;
        Ok(self.rows.iter().map(|(_, r)| r[k]).collect())
    }

    /// Which of `names` the header has first.
    pub(crate) fn first_of<'a>(&self, names: &[&'a str]) -> Option<&'a str> {
        names
            .iter()
            .copied()
            .find(|n| self.columns.iter().any(|h| h == n))
    }

    /// What the provenance says about the file.
    pub(crate) fn describe(&self) -> String {
        format!(
            "file {} ({} rows, FNV-1a {:016x})",
            self.path,
            self.rows.len(),
            self.hash
        )
    }
}

impl Files {
    /// Files relative to `base` (the config's folder; the working folder
    /// when `None`).
    pub(crate) fn new(base: Option<&Path>) -> Self {
        Files {
            base: base.map(Path::to_path_buf),
            read: Mutex::default(),
        }
    }

    fn path_of(&self, name: &str) -> PathBuf {
        let p = Path::new(name);
        match &self.base {
            Some(b) if p.is_relative() => b.join(p),
            _ => p.to_path_buf(),
        }
    }

    /// Reads the CSV file `name` given under config key `key`: a header of
    /// column names, then rows of finite numbers; blank lines and lines
    /// starting with `#` are skipped.
    pub(crate) fn table(
        &self,
        key: &str,
        name: &str,
        c: &Checker,
    ) -> Result<DataTable, ConfigError> {
        let path = self.path_of(name);
        let shown = path.display().to_string();
        let text = {
            let mut read = self.read.lock().unwrap_or_else(|e| e.into_inner());
            read.entry(path.clone())
                .or_insert_with(|| {
                    match crate::input::read_capped(&path, crate::input::MAX_DATA_FILE_BYTES) {
                        Err(e) => Err(format!("{shown}: {e}")),
                        Ok(bytes) => String::from_utf8(bytes).map(Into::into).map_err(|e| {
                            format!(
                                "{shown} is not UTF-8 text (invalid byte at offset {})",
                                e.utf8_error().valid_up_to()
                            )
                        }),
                    }
                })
                .clone()
        }
        .map_err(|m| c.err(key, format!("{name:?}"), &m))?;
        parse_table(&text, &shown).map_err(|m| c.err(key, format!("{name:?}"), &m))
    }
}

/// Parses the text of a numeric CSV table (see [`Files::table`]).
pub(crate) fn parse_table(text: &str, path: &str) -> Result<DataTable, String> {
    // A byte-order mark (spreadsheets' "CSV UTF-8") is no part of the
    // first column's name, nor of a first comment line.
    let mut lines = crate::input::strip_bom(text)
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (_, header) = lines
        .next()
        .ok_or_else(|| format!("{path}: no header line (expected column names)"))?;
    let columns: Vec<String> = header.split(',').map(|h| h.trim().to_string()).collect();
    let mut rows = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            return Err(format!(
                "{path}, line {line}: {} fields where the header has {}",
                fields.len(),
                columns.len()
            ));
        }
        let row = fields
            .iter()
            .zip(&columns)
            .map(|(f, col)| {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!("{path}, line {line}, column {col}: {f:?} is not a finite number")
                    })
            })
            .collect::<Result<Vec<f64>, String>>()?;
        rows.push((line, row));
    }
    if rows.is_empty() {
        return Err(format!("{path}: no rows after the header"));
    }
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    Ok(DataTable {
        path: path.to_string(),
        columns,
        rows,
        hash,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_parse_and_faults_name_the_line_and_column() {
        let t = parse_table(
            "# measured\ntooth, deviation_um\n1, 0.5\n\n2,-1.5\n",
            "p.csv",
        )
        .unwrap();
        assert_eq!(t.columns, ["tooth", "deviation_um"]);
        assert_eq!(t.rows, vec![(3, vec![1.0, 0.5]), (5, vec![2.0, -1.5])]);
        let e = parse_table("tooth,deviation_um\n1,x\n", "p.csv").unwrap_err();
        assert_eq!(
            e,
            "p.csv, line 2, column deviation_um: \"x\" is not a finite number"
        );
        let e = parse_table("tooth,deviation_um\n1\n", "p.csv").unwrap_err();
        assert!(e.contains("line 2: 1 fields where the header has 2"), "{e}");
        assert!(parse_table("tooth\n", "p.csv")
            .unwrap_err()
            .contains("no rows"));
        assert!(parse_table("tooth\n1\nnan\n", "p.csv").is_err());
        // A byte-order mark before the header, or before a comment.
        for text in [
            "\u{feff}tooth,x\n1,2\n",
            "\u{feff}# measured\ntooth,x\n1,2\n",
        ] {
            let t = parse_table(text, "p.csv").unwrap();
            assert_eq!(t.columns, ["tooth", "x"], "{text:?}");
        }
    }
}
