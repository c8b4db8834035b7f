//! The checksums of a run folder: `checksums.partial.csv` while a study
//! runs, `checksums.csv` when it has run.
//!
//! Each finished run has one line: the CRC-32 (IEEE, as zlib and Parquet
//! compute it) of its row in `summary`, `analysis` and (for a
//! continuation) `final_states`, each row with its newline, and of its
//! three case files (the CSV format) or its three dataset parts (the
//! Parquet format: each part a whole Parquet file, as it lies in the
//! dataset). The line is written after the run's rows, so a run whose line
//! is missing was cut off and is redone.
//!
//! A resume keeps a run, and a merge takes a shard's run, only when its
//! rows and files hash to what its line says: an edited number, a file cut
//! at a line boundary, a byte overwritten in a part, all change the CRC.
//! A CRC is a check against damage and edits by mistake, not a signature:
//! whoever edits a row on purpose can compute the new CRC too.

use heligear_core::layout::csv;

/// The table's stem (`checksums.csv`, `checksums.partial.csv`).
pub const STEM: &str = "checksums";

/// The columns: the run, its three rows, its three files.
pub const HEADER: [&str; 7] = [
    "case",
    "summary_crc32",
    "analysis_crc32",
    "final_state_crc32",
    "timeseries_crc32",
    "spectrum_crc32",
    "poincare_crc32",
];

/// The CRC-32 of `bytes`.
pub fn crc(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// The CRC-32 of the concatenation of `slices`.
pub fn crc_of_slices(slices: &[&[u8]]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    for s in slices {
        h.update(s);
    }
    h.finalize()
}

/// The CRC-32 of the `len` bytes of `f` from `start`, read in blocks; an
/// error when the file ends before.
pub fn crc_of_range(f: &mut std::fs::File, start: u64, len: u64) -> std::io::Result<u32> {
    use std::io::{Read, Seek, SeekFrom};
    f.seek(SeekFrom::Start(start))?;
    let mut h = crc32fast::Hasher::new();
    let mut block = vec![0u8; 1 << 16];
    let mut left = len;
    while left > 0 {
        let n = left.min(block.len() as u64) as usize;
        f.read_exact(&mut block[..n])?;
        h.update(&block[..n]);
        left -= n as u64;
    }
    Ok(h.finalize())
}

/// The CRC-32 of the file at `path`, read whole.
pub fn crc_of_file(path: &std::path::Path) -> std::io::Result<u32> {
    let mut f = std::fs::File::open(path)?;
    let len = f.metadata()?.len();
    crc_of_range(&mut f, 0, len)
}

/// One run's checksums.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunSums {
    /// Of its `summary` row.
    pub summary: u32,
    /// Of its `analysis` row.
    pub analysis: u32,
    /// Of its `final_states` row (a continuation's runs only).
    pub final_state: Option<u32>,
    /// Of its time series, spectrum and Poincaré section, in that order
    /// (a run that wrote case data only).
    pub files: Option<[u32; 3]>,
}

impl RunSums {
    /// The checksums of the rows `summary`, `analysis` and `final_state`
    /// (each with its newline), with the files' `files`.
    pub fn of_rows(
        summary: &str,
        analysis: &str,
        final_state: Option<&str>,
        files: Option<[u32; 3]>,
    ) -> RunSums {
        RunSums {
            summary: crc(summary.as_bytes()),
            analysis: crc(analysis.as_bytes()),
            final_state: final_state.map(|s| crc(s.as_bytes())),
            files,
        }
    }

    /// Run `name`'s line (with its newline).
    pub fn line(&self, name: &str) -> String {
        let hex = |v: Option<u32>| v.map(|v| format!("{v:08x}")).unwrap_or_default();
        let files = self.files.map_or([None; 3], |f| f.map(Some));
        format!(
            "{},{},{},{},{},{},{}\n",
            csv::field(name),
            hex(Some(self.summary)),
            hex(Some(self.analysis)),
            hex(self.final_state),
            hex(files[0]),
            hex(files[1]),
            hex(files[2]),
        )
    }

    /// A line back as `(run name, checksums)`; `None` when it is not one
    /// that [`RunSums::line`] writes.
    pub fn parse(line: &str) -> Option<(String, RunSums)> {
        let f = csv::split(line.strip_suffix('\n')?);
        if f.len() != HEADER.len() {
            return None;
        }
        let hex = |s: &str| -> Option<Option<u32>> {
            match s {
                "" => Some(None),
                s if s.len() == 8 => u32::from_str_radix(s, 16).ok().map(Some),
                _ => None,
            }
        };
        let files = [hex(&f[4])?, hex(&f[5])?, hex(&f[6])?];
        let files = match files {
            [Some(a), Some(b), Some(c)] => Some([a, b, c]),
            [None, None, None] => None,
            _ => return None,
        };
        let sums = RunSums {
            summary: hex(&f[1])??,
            analysis: hex(&f[2])??,
            final_state: hex(&f[3])?,
            files,
        };
        Some((f[0].clone(), sums))
    }

    /// Whether the rows `summary`, `analysis` and `final_state` (each with
    /// its newline) are the ones these checksums were taken of.
    pub fn rows_agree(&self, summary: &str, analysis: &str, final_state: Option<&str>) -> bool {
        crc(summary.as_bytes()) == self.summary
            && crc(analysis.as_bytes()) == self.analysis
            && final_state.map(|s| crc(s.as_bytes())) == self.final_state
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_reads_back_as_written() {
        let sums = RunSums {
            summary: 0xdead_beef,
            analysis: 7,
            final_state: Some(0),
            files: Some([1, u32::MAX, 0x1234_5678]),
        };
        let line = sums.line("case-001-up");
        assert_eq!(
            line,
            "case-001-up,deadbeef,00000007,00000000,00000001,ffffffff,12345678\n"
        );
        assert_eq!(RunSums::parse(&line), Some(("case-001-up".into(), sums)));
        let bare = RunSums {
            final_state: None,
            files: None,
            ..sums
        };
        assert_eq!(
            RunSums::parse(&bare.line("case-002")),
            Some(("case-002".into(), bare))
        );
    }

    #[test]
    fn a_damaged_line_is_none() {
        for line in [
            "case-001,deadbeef,00000007,,,,\n".replace('\n', ""),
            "case-001,deadbee,00000007,,,,\n".into(),
            "case-001,deadbeef,0000000g,,,,\n".into(),
            "case-001,,00000007,,,,\n".into(),
            "case-001,deadbeef,00000007,,00000001,,\n".into(),
            "case-001,deadbeef,00000007,,,\n".into(),
        ] {
            assert_eq!(RunSums::parse(&line), None, "{line:?}");
        }
    }

    #[test]
    fn the_crc_is_ieee_crc32() {
        // The check value of CRC-32/ISO-HDLC.
        assert_eq!(crc(b"123456789"), 0xcbf4_3926);
        assert_eq!(crc_of_slices(&[b"1234", b"56789"]), 0xcbf4_3926);
    }
}
