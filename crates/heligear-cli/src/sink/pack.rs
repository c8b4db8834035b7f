//! One Parquet dataset written once, run by run, while the study goes on.
//!
//! The dataset grows as `<table>.parquet.partial`: the Parquet magic
//! `PAR1`, then one record per finished run,
//!
//! ```text
//! [u32 LE name length][name][u64 LE part length][part: a whole Parquet file]
//! ```
//!
//! appended in the order the runs finish, each in one write under a lock.
//! A run's part is in the file before its summary row is written, so a
//! killed process leaves every finished run's data behind (a torn record at
//! the end is cut off when the file is opened again). When the study has
//! run, the footer of the whole dataset is appended: the row groups of the
//! parts, in run order, with their offsets moved to where the parts lie in
//! the file; then the file is renamed to `<table>.parquet`.
//!
//! A Parquet reader finds every column chunk through the footer, so the
//! record headers and the parts' own footers (about 1 kB per run and
//! table, against the run's hundreds of kB of data) are bytes that no
//! reader visits. The data is written to the disk once: no part files are
//! copied into a merged file.

use anyhow::{anyhow, bail, Context, Result};
use parquet::file::metadata::{
    ColumnChunkMetaData, ParquetMetaData, ParquetMetaDataReader, ParquetMetaDataWriter,
    RowGroupMetaData,
};
use std::collections::HashMap;
use std::fs::{self, File, OpenOptions};
use std::io::{IoSlice, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

const MAGIC: &[u8; 4] = b"PAR1";
/// The longest run name a record may hold (names are `case-NNN` with a
/// branch suffix; anything longer is a damaged record).
const MAX_NAME: u32 = 4096;

/// The growing file of `table`'s dataset.
pub fn partial_file(dir: &Path, table: &str) -> PathBuf {
    dir.join(format!("{table}.parquet.partial"))
}

/// Where each run's part lies in a partial dataset: `(start, length)`, the
/// last record of a name winning.
#[derive(Debug, Default, Clone)]
pub struct PackIndex {
    parts: HashMap<String, (u64, u64)>,
    /// The end of the last whole record.
    end: u64,
}

impl PackIndex {
    /// Reads the records of the partial dataset at `path`, stopping at the
    /// first torn or damaged one. A missing file holds no runs.
    pub fn scan(path: &Path) -> Result<PackIndex> {
        let mut f = match File::open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(PackIndex::default()),
            Err(e) => return Err(anyhow!(e).context(format!("opening {}", path.display()))),
        };
        let len = f.metadata()?.len();
        let mut index = PackIndex::default();
        let mut magic = [0u8; 4];
        if f.read_exact(&mut magic).is_err() || &magic != MAGIC {
            return Ok(index);
        }
        index.end = 4;
        while let Some((name, start, part_len)) = next_record(&mut f, index.end, len) {
            index.parts.insert(name, (start, part_len));
            index.end = start + part_len;
        }
        Ok(index)
    }

    /// The CRC-32 of run `name`'s part in the dataset at `path` (the file
    /// this index was read from), read whole; `None` when it has no part or
    /// the part cannot be read.
    pub fn crc_of(&self, path: &Path, name: &str) -> Option<u32> {
        let &(start, len) = self.parts.get(name)?;
        let mut f = File::open(path).ok()?;
        crate::checksums::crc_of_range(&mut f, start, len).ok()
    }
}

/// The record at `at`, if it is whole: its name, the start and the length
/// of its part. Its part must begin and end with the magic and hold a
/// footer that decodes.
fn next_record(f: &mut File, at: u64, len: u64) -> Option<(String, u64, u64)> {
    f.seek(SeekFrom::Start(at)).ok()?;
    let mut n = [0u8; 4];
    f.read_exact(&mut n).ok()?;
    let name_len = u32::from_le_bytes(n);
    if name_len == 0 || name_len > MAX_NAME {
        return None;
    }
    let mut name = vec![0u8; name_len as usize];
    f.read_exact(&mut name).ok()?;
    let name = String::from_utf8(name).ok()?;
    let mut l = [0u8; 8];
    f.read_exact(&mut l).ok()?;
    let part_len = u64::from_le_bytes(l);
    let start = at + 4 + u64::from(name_len) + 8;
    if part_len < 12 || start.checked_add(part_len)? > len {
        return None;
    }
    read_footer(f, start, part_len).ok()?;
    Some((name, start, part_len))
}

/// The metadata of the part at `start` (its offsets relative to the part).
fn read_footer(f: &mut File, start: u64, part_len: u64) -> Result<ParquetMetaData> {
    let mut head = [0u8; 4];
    f.seek(SeekFrom::Start(start))?;
    f.read_exact(&mut head)?;
    let mut tail = [0u8; 8];
    f.seek(SeekFrom::Start(start + part_len - 8))?;
    f.read_exact(&mut tail)?;
    if &head != MAGIC || &tail[4..] != MAGIC {
        bail!("not a Parquet part");
    }
    let footer_len = u64::from(u32::from_le_bytes([tail[0], tail[1], tail[2], tail[3]]));
    if footer_len + 12 > part_len {
        bail!("a footer longer than its part");
    }
    let mut footer = vec![0u8; footer_len as usize];
    f.seek(SeekFrom::Start(start + part_len - 8 - footer_len))?;
    f.read_exact(&mut footer)?;
    Ok(ParquetMetaDataReader::decode_metadata(&footer)?)
}

/// A dataset being written.
pub struct Pack {
    partial: PathBuf,
    state: Mutex<PackState>,
}

struct PackState {
    file: File,
    index: PackIndex,
}

impl Pack {
    /// Opens `table`'s partial dataset in `dir`: a new one, or (`resume`)
    /// the one an interrupted run left, cut after its last whole record.
    pub fn open(dir: &Path, table: &str, resume: bool) -> Result<Pack> {
        let partial = partial_file(dir, table);
        let index = if resume {
            PackIndex::scan(&partial)?
        } else {
            PackIndex::default()
        };
        let context = || format!("opening {}", partial.display());
        let file = if index.end == 0 {
            let mut f = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(true)
                .open(&partial)
                .with_context(context)?;
            f.write_all(MAGIC).with_context(context)?;
            f
        } else {
            let f = OpenOptions::new()
                .read(true)
                .write(true)
                .open(&partial)
                .with_context(context)?;
            f.set_len(index.end).with_context(context)?;
            f
        };
        let mut index = index;
        if index.end == 0 {
            index.end = 4;
        }
        Ok(Pack {
            partial,
            state: Mutex::new(PackState { file, index }),
        })
    }

    /// Appends run `name`'s part (a whole Parquet file of `len` bytes, the
    /// slices `part` in order) in one vectored write. A failed write is
    /// cut off again, so that the records after it stay readable.
    pub fn append(&self, name: &str, part: &[&[u8]], len: usize) -> Result<()> {
        debug_assert_eq!(part.iter().map(|p| p.len()).sum::<usize>(), len);
        let mut record = Vec::with_capacity(12 + name.len());
        record.extend_from_slice(&(name.len() as u32).to_le_bytes());
        record.extend_from_slice(name.as_bytes());
        record.extend_from_slice(&(len as u64).to_le_bytes());
        let mut slices: Vec<IoSlice> = std::iter::once(record.as_slice())
            .chain(part.iter().copied())
            .map(IoSlice::new)
            .collect();
        let mut s = self.state.lock().unwrap_or_else(|p| p.into_inner());
        let at = s.index.end;
        let written = (|| -> std::io::Result<()> {
            s.file.seek(SeekFrom::Start(at))?;
            write_all_vectored(&mut s.file, &mut slices)
        })();
        if let Err(e) = written {
            let _ = s.file.set_len(at);
            return Err(anyhow!(e).context(format!("writing {}", self.partial.display())));
        }
        let start = at + record.len() as u64;
        s.index.parts.insert(name.to_string(), (start, len as u64));
        s.index.end = start + len as u64;
        Ok(())
    }

    /// Appends the footer of the runs `names`, in this order, and renames
    /// the file to `out`. Every name must have a part; at least one must
    /// be given.
    pub fn finish(self, names: &[String], out: &Path) -> Result<()> {
        let partial = self.partial.clone();
        let PackState { mut file, index } =
            self.state.into_inner().unwrap_or_else(|p| p.into_inner());
        let result = (|| -> Result<()> {
            let mut first: Option<ParquetMetaData> = None;
            let mut row_groups = Vec::new();
            for name in names {
                let &(start, len) = index
                    .parts
                    .get(name)
                    .ok_or_else(|| anyhow!("no data for run {name}"))?;
                let md = read_footer(&mut file, start, len)
                    .with_context(|| format!("reading the data of run {name}"))?;
                if let Some(f) = &first {
                    if md.file_metadata().schema_descr().root_schema()
                        != f.file_metadata().schema_descr().root_schema()
                    {
                        bail!("the data of run {name} has another schema");
                    }
                }
                let schema = first
                    .as_ref()
                    .unwrap_or(&md)
                    .file_metadata()
                    .schema_descr_ptr();
                for rg in md.row_groups() {
                    row_groups.push(moved(rg, start as i64, &schema)?);
                }
                if first.is_none() {
                    first = Some(md);
                }
            }
            let first = first.ok_or_else(|| anyhow!("a dataset of no runs"))?;
            let metadata = first.into_builder().set_row_groups(row_groups).build();
            file.seek(SeekFrom::Start(index.end))?;
            file.set_len(index.end)?;
            let mut w = std::io::BufWriter::new(&mut file);
            ParquetMetaDataWriter::new(&mut w, &metadata)
                .with_preserve_page_index_locations(false)
                .finish()?;
            w.flush()?;
            drop(w);
            drop(file);
            fs::rename(&partial, out)?;
            Ok(())
        })();
        result.with_context(|| format!("writing {}", out.display()))
    }
}

/// Writes every byte of `slices`, as few system calls as the kernel takes.
fn write_all_vectored(f: &mut File, mut slices: &mut [IoSlice<'_>]) -> std::io::Result<()> {
    IoSlice::advance_slices(&mut slices, 0);
    while !slices.is_empty() {
        match f.write_vectored(slices) {
            Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
            Ok(n) => IoSlice::advance_slices(&mut slices, n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Row group `rg` of a part that starts at `base` in the file, with its
/// offsets moved there; its columns described by `schema` (the dataset's).
fn moved(
    rg: &RowGroupMetaData,
    base: i64,
    schema: &parquet::schema::types::SchemaDescPtr,
) -> Result<RowGroupMetaData> {
    let columns = rg
        .columns()
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mut b = ColumnChunkMetaData::builder(schema.column(i))
                .set_compression_codec(c.compression_codec())
                .set_encodings_mask(*c.encodings_mask())
                .set_total_compressed_size(c.compressed_size())
                .set_total_uncompressed_size(c.uncompressed_size())
                .set_num_values(c.num_values())
                .set_data_page_offset(c.data_page_offset() + base)
                .set_dictionary_page_offset(c.dictionary_page_offset().map(|o| o + base))
                .set_unencoded_byte_array_data_bytes(c.unencoded_byte_array_data_bytes());
            if let Some(s) = c.statistics() {
                b = b.set_statistics(s.clone());
            }
            if let Some(s) = c.page_encoding_stats() {
                b = b.set_page_encoding_stats(s.clone());
            }
            Ok(b.build()?)
        })
        .collect::<Result<Vec<_>>>()?;
    let mut b = RowGroupMetaData::builder(Arc::clone(schema))
        .set_num_rows(rg.num_rows())
        .set_total_byte_size(rg.total_byte_size())
        .set_column_metadata(columns);
    if let Some(o) = rg.file_offset() {
        b = b.set_file_offset(o + base);
    }
    Ok(b.build()?)
}
