//! Data files a config refers to (measured pitch deviations, a tabulated
//! transmission error or stiffness): found beside the config, read once per
//! study, parsed as numeric CSV tables, every fault named with the file,
//! its line and column, and the config key that points to it.

use super::check::Checker;
use crate::error::ConfigError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Which data files a config may name.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum DataFiles {
    /// Any file the process can read: a relative name is found in the
    /// config's folder, an absolute one where it is. Faults quote the
    /// offending field, to be fixed by the user who wrote the file.
    #[default]
    Anywhere,
    /// Only files inside the config's folder (after following links), for
    /// a worker or a service that runs configs it did not write: an
    /// absolute name, `..` or a link that leads out of the folder is
    /// refused without reading it, a config without a folder names no data
    /// file, and faults name the file, its line and its column but quote
    /// none of its content.
    Confined,
}

/// Where a config's relative file names are found, and the files already
/// read (a sweep resolves every case, and each would read them again).
#[derive(Debug, Default)]
pub(crate) struct Files {
    base: Option<PathBuf>,
    policy: DataFiles,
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
    /// What its faults may quote.
    pub(crate) quote: Quote,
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
            let has = match self.quote {
                Quote::Fields => format!(" (the header has {:?})", self.columns),
                Quote::Nothing => String::new(),
            };
            c.err(
                key,
                format!("{:?}", self.path),
                &format!("{}: no column {name:?}{has}", self.path),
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
    pub(crate) fn new(base: Option<&Path>, policy: DataFiles) -> Self {
        Files {
            base: base.map(Path::to_path_buf),
            policy,
            read: Mutex::default(),
        }
    }

    /// Refuses `path` (the file `name` names) unless it lies inside the
    /// config's folder once links are followed ([`DataFiles::Confined`]).
    fn confine(&self, name: &str, path: &Path) -> Result<(), String> {
        let Some(base) = &self.base else {
            return Err(format!(
                "{name:?}: data files are confined to the config's folder, and this config has none (give it the folder its files are in)"
            ));
        };
        let outside = || {
            format!(
                "{name:?}: data files are confined to the config's folder {}, and this name leads out of it",
                base.display()
            )
        };
        if Path::new(name).is_absolute()
            || Path::new(name)
                .components()
                .any(|c| matches!(c, std::path::Component::ParentDir))
        {
            return Err(outside());
        }
        let folder = base
            .canonicalize()
            .map_err(|e| format!("the config's folder {}: {e}", base.display()))?;
        let file = path
            .canonicalize()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if !file.starts_with(&folder) {
            return Err(outside());
        }
        Ok(())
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
        let confined = self.policy == DataFiles::Confined;
        if confined {
            self.confine(name, &path)
                .map_err(|m| c.err(key, format!("{name:?}"), &m))?;
        }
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
        let quote = if confined {
            Quote::Nothing
        } else {
            Quote::Fields
        };
        let mut table = parse_table_as(&text, &shown, quote)
            .map_err(|m| c.err(key, format!("{name:?}"), &m))?;
        table.quote = quote;
        Ok(table)
    }
}

/// What a fault in a data file quotes of its content.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum Quote {
    /// The offending field and the header's names.
    #[default]
    Fields,
    /// Nothing: the file, the line and the column number alone.
    Nothing,
}

/// Parses the text of a numeric CSV table (see [`Files::table`]).
#[cfg(test)]
pub(crate) fn parse_table(text: &str, path: &str) -> Result<DataTable, String> {
    parse_table_as(text, path, Quote::Fields)
}

/// Parses the text of a numeric CSV table, its faults quoting what `quote`
/// allows.
pub(crate) fn parse_table_as(text: &str, path: &str, quote: Quote) -> Result<DataTable, String> {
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
            .enumerate()
            .map(|(k, (f, col))| {
                f.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| match quote {
                        Quote::Fields => format!(
                            "{path}, line {line}, column {col}: {f:?} is not a finite number"
                        ),
                        Quote::Nothing => {
                            format!("{path}, line {line}, column {}: not a finite number", k + 1)
                        }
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
        quote,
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
