//! Writing files whole: through a temporary name and a rename, so that a
//! file holds either its old or its new content, never a part, whatever
//! happens to the process.

use anyhow::{anyhow, Result};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` through a temporary file and a rename. Not
/// flushed to the disk (see [`durable_write`]): a killed process loses
/// nothing the kernel has accepted.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    write_via_temporary(path, bytes, false)
}

/// [`atomic_write`] with the content flushed to the disk (fsync) before the
/// rename makes it visible: for the finished summary files and run.json, so
/// that after a crash of the machine a visible file is a complete one. Each
/// flush costs about 0.3 ms on the project's machines.
pub fn durable_write(path: &Path, bytes: &[u8]) -> Result<()> {
    write_via_temporary(path, bytes, true)
}

fn write_via_temporary(path: &Path, bytes: &[u8], durable: bool) -> Result<()> {
    let tmp = tmp_name(path);
    let result = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.sync_all()?;
        }
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(anyhow!(e).context(format!("writing {}", path.display())));
    }
    Ok(())
}

/// The temporary name of a file or folder being written: `.NAME.tmp`.
pub fn tmp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp"))
}

/// Whether a file name is a temporary one of [`tmp_name`].
pub fn is_tmp_name(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(".tmp")
}

/// Removes a run's case folder (or its temporary) at `dir`, when it holds
/// only heligear's case files; a missing folder is nothing to do. A folder
/// that holds anything else is not heligear's to remove: it is left whole,
/// and the error says so.
pub fn remove_case_folder(dir: &Path) -> std::io::Result<()> {
    let entries = match fs::read_dir(dir) {
        Ok(e) => e.collect::<std::io::Result<Vec<_>>>()?,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let foreign = entries.iter().find(|e| {
        !e.file_type().is_ok_and(|t| t.is_file())
            || !heligear_core::layout::CASE_FILES
                .contains(&e.file_name().to_string_lossy().as_ref())
    });
    if let Some(f) = foreign {
        return Err(std::io::Error::other(format!(
            "{} holds {}, which heligear did not write; move it away",
            dir.display(),
            f.file_name().to_string_lossy()
        )));
    }
    for e in &entries {
        fs::remove_file(e.path())?;
    }
    fs::remove_dir(dir)
}

/// The list of files heligear wrote into a run folder whose names alone do
/// not say so (plots, the report, the estimate), one relative path a line.
pub const OWNED_LIST: &str = ".heligear-files";

/// Adds `files` (paths under `dir`) to `dir`'s list of heligear's files.
pub fn record_owned(dir: &Path, files: &[PathBuf]) -> Result<()> {
    let list = dir.join(OWNED_LIST);
    let mut names: std::collections::BTreeSet<String> = fs::read_to_string(&list)
        .unwrap_or_default()
        .lines()
        .map(String::from)
        .collect();
    for f in files {
        if let Ok(rel) = f.strip_prefix(dir) {
            names.insert(rel.to_string_lossy().replace('\\', "/"));
        }
    }
    let text: String = names.iter().map(|n| format!("{n}\n")).collect();
    atomic_write(&list, text.as_bytes())
}

/// The files `dir`'s list names (relative paths).
pub fn owned_list(dir: &Path) -> Vec<String> {
    fs::read_to_string(dir.join(OWNED_LIST))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.is_empty())
        .map(String::from)
        .collect()
}
