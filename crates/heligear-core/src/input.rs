//! Reading a user's input file (a config, a table of pitch deviations, a
//! measured record): a regular file only, and never more than a cap.
//!
//! A FIFO or a device would block or stream for ever (`/dev/zero`), and a
//! huge or sparse file would be read whole before any check: each is
//! refused before it is read, or once the cap is passed.

use std::io::Read;
use std::path::Path;

/// Largest data file read, bytes: a table of 100,000 teeth is a few MB, a
/// record of 30 s at 100 kHz about 100 MB.
pub const MAX_DATA_FILE_BYTES: u64 = 256 << 20;

/// The bytes of the regular file `path`, at most `cap` of them; the error
/// is a sentence without the path (the caller names the file).
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(format!("cannot read: {what}; give a file"));
    }
    if meta.len() > cap {
        return Err(too_large(cap));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(cap + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read: {e}"))?;
    if bytes.len() as u64 > cap {
        return Err(too_large(cap));
    }
    Ok(bytes)
}

fn too_large(cap: u64) -> String {
    format!("larger than {} MB: not a file heligear reads", cap >> 20)
}

/// `text` without a leading UTF-8 byte-order mark (spreadsheets' "CSV
/// UTF-8" writes one).
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_within_the_cap_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.csv");
        std::fs::write(&file, "tooth\n1\n").unwrap();
        assert_eq!(read_capped(&file, 100).unwrap(), b"tooth\n1\n");
        assert_eq!(
            read_capped(&file, 4).unwrap_err(),
            "larger than 0 MB: not a file heligear reads"
        );
        assert!(read_capped(dir.path(), 100)
            .unwrap_err()
            .contains("a folder"));
        #[cfg(unix)]
        {
            // A FIFO is refused before it is opened (opening it would block).
            let fifo = dir.path().join("pipe");
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            assert!(made.is_ok_and(|s| s.success()), "mkfifo");
            assert!(read_capped(&fifo, 100)
                .unwrap_err()
                .contains("not a regular file"));
            // A device that never ends is not a regular file either.
            assert!(read_capped(Path::new("/dev/zero"), 100)
                .unwrap_err()
                .contains("not a regular file"));
        }
        assert!(read_capped(&dir.path().join("none"), 100)
            .unwrap_err()
            .starts_with("cannot read: "));
        assert_eq!(strip_bom("\u{feff}tooth"), "tooth");
        assert_eq!(strip_bom("tooth"), "tooth");
    }
}
