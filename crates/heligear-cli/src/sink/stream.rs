//! An append-only CSV table streamed while a run goes on
//! (`NAME.partial.csv`, one flushed row per finished run) and rewritten in
//! run order when the run finishes (`NAME.csv`).

use crate::files::{atomic_write, durable_write};
use anyhow::{anyhow, Context, Result};
use heligear_core::layout::{self, csv};
use heligear_core::study::outcome::RunKey;
use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The open partial file, the length of its whole rows, and whether a write
/// has failed (after which nothing more is appended: a row glued to a cut
/// one would read as a finished run).
struct Appender {
    file: File,
    len: u64,
    failed: bool,
}

pub(super) struct Stream {
    partial: PathBuf,
    finished: PathBuf,
    header: String,
    file: Mutex<Appender>,
    rows: Mutex<BTreeMap<RunKey, String>>,
}

impl Stream {
    /// Starts `STEM.partial.csv` afresh with `rows` (those kept from an
    /// interrupted run, or none): written to a temporary name and renamed,
    /// so that appends start after whole rows.
    pub(super) fn open<S: AsRef<str>>(
        dir: &Path,
        stem: &str,
        header: &[S],
        rows: BTreeMap<RunKey, String>,
    ) -> Result<Stream> {
        let partial = dir.join(layout::partial_file(stem));
        let finished = dir.join(layout::finished_file(stem));
        let header = csv::header_line(header);
        let mut text = header.clone();
        for r in rows.values() {
            text.push_str(r);
        }
        atomic_write(&partial, text.as_bytes())?;
        let file = OpenOptions::new()
            .append(true)
            .open(&partial)
            .with_context(|| format!("opening {}", partial.display()))?;
        Ok(Stream {
            partial,
            finished,
            header,
            file: Mutex::new(Appender {
                file,
                len: text.len() as u64,
                failed: false,
            }),
            rows: Mutex::new(rows),
        })
    }

    /// Appends one row (with its newline) and flushes it.
    pub(super) fn push(&self, key: RunKey, row: String) -> Result<()> {
        let mut a = self.file.lock().unwrap_or_else(|p| p.into_inner());
        if a.failed {
            return Err(anyhow!(
                "{}: an earlier write failed; nothing more is appended",
                self.partial.display()
            ));
        }
        if let Err(e) = a
            .file
            .write_all(row.as_bytes())
            .and_then(|_| a.file.flush())
        {
            a.failed = true;
            // Cut off any part of the row that made it (a full disk accepts a
            // prefix); a resume skips a cut row anyway.
            let len = a.len;
            let _ = a.file.set_len(len);
            return Err(anyhow!(e).context(format!("writing {}", self.partial.display())));
        }
        a.len += row.len() as u64;
        drop(a);
        self.rows
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key, row);
        Ok(())
    }

    /// Rows so far.
    pub(super) fn len(&self) -> usize {
        self.rows.lock().unwrap_or_else(|p| p.into_inner()).len()
    }

    /// Writes `STEM.csv` with every row in run order (flushed to the disk)
    /// and removes the partial file.
    pub(super) fn finish(&self) -> Result<()> {
        let rows = self.rows.lock().unwrap_or_else(|p| p.into_inner());
        let mut text = String::with_capacity(rows.len() * 600);
        text.push_str(&self.header);
        for row in rows.values() {
            text.push_str(row);
        }
        durable_write(&self.finished, text.as_bytes())?;
        let _ = fs::remove_file(&self.partial);
        Ok(())
    }
}
