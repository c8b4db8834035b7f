//! The advisory lock of a run folder: one heligear run, resume or report
//! writes a folder at a time.
//!
//! The lock is the OS's file lock (`flock` on Unix) on `.heligear.lock` in
//! the folder, held for the life of the run; the file holds the holder's
//! PID, for the message another run gets. The OS releases the lock when
//! its process ends, however it ends, so a killed run leaves no stale lock:
//! the next run takes it. A run removes the file when it is done.

use crate::BadInput;
use anyhow::{anyhow, Context, Result};
use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// The lock file's name in a run folder.
pub(crate) const LOCK_FILE: &str = ".heligear.lock";

/// A held folder lock, released (and its file removed) when dropped.
pub(crate) struct FolderLock {
    path: PathBuf,
    _file: File,
}

impl FolderLock {
    /// Takes the lock of `dir` (created if missing), or refuses with the
    /// holder's PID (exit 2) when another process holds it.
    pub(crate) fn take(dir: &Path) -> Result<FolderLock> {
        fs::create_dir_all(dir)
            .with_context(|| format!("creating output folder {}", dir.display()))?;
        let path = dir.join(LOCK_FILE);
        let context = || format!("locking {}", path.display());
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .with_context(context)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    let mut pid = String::new();
                    let _ = file.read_to_string(&mut pid);
                    let holder = match pid.trim() {
                        "" => "another heligear process".to_string(),
                        p => format!("heligear process {p}"),
                    };
                    return Err(BadInput(format!(
                        "{}: the folder is in use by {holder} (it holds {LOCK_FILE}); wait for it to finish, or choose another --out folder",
                        dir.display()
                    ))
                    .into());
                }
                Err(TryLockError::Error(e)) => return Err(anyhow!(e).context(context())),
            }
            // A holder that finished removed the file after we opened it:
            // our lock is on a file no one else will open. Take the new one.
            if !same_file(&file, &path) {
                continue;
            }
            file.set_len(0).with_context(context)?;
            file.seek(SeekFrom::Start(0)).with_context(context)?;
            write!(file, "{}", std::process::id()).with_context(context)?;
            return Ok(FolderLock { path, _file: file });
        }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while held: a process waiting on the old file sees it
        // gone and opens the path again.
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}
