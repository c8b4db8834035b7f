//! A run's part of a dataset (a whole small Parquet file, see
//! [`super::pack`]) encoded directly rather than through the Arrow writer.
//!
//! The per-run columns are required doubles (and the Poincaré section's
//! `mesh_period`, an int64) written PLAIN and uncompressed, and `case`, one
//! name dictionary-encoded. Such a column chunk is its pages' headers and
//! the values' little-endian bytes as they lie in memory, so the part is a
//! list of slices: the headers, the dictionary and the footer are formed
//! here (a few kB a run), and the doubles go from the run's table to the
//! file in the one write that appends the part. The Arrow writer copied
//! every double three times on the way (into its encoder, into the page,
//! into the file's buffer) and compared the name of every row for the
//! `case` column's statistics.
//!
//! Each page header carries the CRC-32 of its page (the Parquet format's
//! `crc` field), which the Arrow writer does not write: a reader that
//! checks page checksums (pyarrow's `page_checksum_verification`, the
//! `parquet` crate with its `crc` feature, as heligear's own reader) then
//! refuses a damaged page rather than reading a wrong value.
//!
//! Without the checksums, the bytes are the Arrow writer's, byte for byte (a test compares them):
//! the pages' headers, one data page per 24,576 rows (the Arrow writer's
//! pages of 20,000 rows or more at a batch size of 8192), the `case` dictionary page with one
//! entry and its data pages of one run-length-encoded run of
//! index 0 at bit width 0, and the footer the Arrow writer forms with the
//! same statistics: `case` and `mesh_period` at chunk level, nothing for
//! the doubles.

use anyhow::{bail, Result};
use arrow_buffer::Buffer;
use heligear_core::layout::tables::{Table, Values};
use parquet::basic::{Compression, Encoding, PageType, Type as PhysicalType};
use parquet::data_type::ByteArray;
use parquet::file::metadata::{
    ColumnChunkMetaData, FileMetaData, PageEncodingStats, ParquetMetaData, ParquetMetaDataReader,
    ParquetMetaDataWriter, RowGroupMetaData,
};
use parquet::file::statistics::{Statistics, ValueStatistics};
use parquet::schema::types::ColumnDescPtr;

const MAGIC: &[u8; 4] = b"PAR1";
/// The rows of a data page: the Arrow writer's, which closes a page after
/// the batch of 8192 rows that passes 20,000 rows.
const PAGE_VALUES: usize = 3 * 8192;
/// The most rows of a part (one row group): more are for the Arrow writer,
/// which splits them into row groups of this many.
pub(super) const MAX_ROWS: usize = 1 << 20;
/// The Thrift values of the page types and encodings written.
const DATA_PAGE: i32 = 0;
const DICTIONARY_PAGE: i32 = 2;
const PLAIN: i32 = 0;
const RLE: i32 = 3;
const RLE_DICTIONARY: i32 = 8;

/// What every part of a dataset shares: the schema and the file metadata
/// (key-value metadata with the encoded Arrow schema, writer, column
/// orders) of an empty file of the Arrow writer.
pub(super) struct PartTemplate {
    file: FileMetaData,
}

impl PartTemplate {
    /// The template of the parts of which `empty` (a whole Parquet file of
    /// no rows) is the empty one.
    pub(super) fn of_empty_file(empty: &[u8]) -> Result<PartTemplate> {
        let n = empty.len();
        if n < 12 || &empty[n - 4..] != MAGIC {
            bail!("not a Parquet file");
        }
        let footer = u32::from_le_bytes([empty[n - 8], empty[n - 7], empty[n - 6], empty[n - 5]]);
        let footer = footer as usize;
        if footer + 12 > n {
            bail!("a footer longer than its file");
        }
        let md = ParquetMetaDataReader::decode_metadata(&empty[n - 8 - footer..n - 8])?;
        Ok(PartTemplate {
            file: md.file_metadata().clone(),
        })
    }
}

/// A part: the slices that make it, in order.
pub(super) struct Part {
    pieces: Vec<Piece>,
    len: usize,
    /// Whether its page headers carry their pages' CRC-32.
    checksums: bool,
}

enum Piece {
    /// Headers, the dictionary, the footer.
    Formed(Vec<u8>),
    /// A page's values, where the table left them.
    Values(Buffer),
}

impl Part {
    fn new(checksums: bool) -> Part {
        Part {
            pieces: Vec::new(),
            len: 0,
            checksums,
        }
    }

    /// The checksum a page header of `page` carries, if parts carry them.
    fn crc(&self, page: &[u8]) -> Option<u32> {
        self.checksums.then(|| crc32fast::hash(page))
    }

    /// A part formed elsewhere, whole.
    pub(super) fn whole(bytes: Vec<u8>) -> Part {
        let mut p = Part::new(false);
        p.formed(bytes);
        p
    }

    fn formed(&mut self, bytes: Vec<u8>) {
        self.len += bytes.len();
        self.pieces.push(Piece::Formed(bytes));
    }

    fn values(&mut self, bytes: Buffer) {
        self.len += bytes.len();
        self.pieces.push(Piece::Values(bytes));
    }

    /// The part's bytes, in order.
    pub(super) fn slices(&self) -> Vec<&[u8]> {
        self.pieces
            .iter()
            .map(|p| match p {
                Piece::Formed(v) => v.as_slice(),
                Piece::Values(b) => b.as_slice(),
            })
            .collect()
    }

    /// The part's length in bytes.
    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// The column chunk of `case`: the dictionary page of `name`, then
    /// data pages of index 0.
    fn case_column(
        &mut self,
        descr: ColumnDescPtr,
        name: &str,
        rows: usize,
    ) -> Result<ColumnChunkMetaData> {
        let start = self.len;
        let mut dictionary = Vec::with_capacity(4 + name.len());
        dictionary.extend_from_slice(&u32::try_from(name.len())?.to_le_bytes());
        dictionary.extend_from_slice(name.as_bytes());
        let crc = self.crc(&dictionary);
        self.formed(dictionary_page_header(1, dictionary.len(), crc)?);
        self.formed(dictionary);
        let data_start = self.len;
        let mut pages = 0;
        for first in (0..rows).step_by(PAGE_VALUES) {
            let n = PAGE_VALUES.min(rows - first);
            // Bit width 0, one repeated run of index 0.
            let mut page = vec![0u8];
            varint(&mut page, (n as u64) << 1);
            let crc = self.crc(&page);
            self.formed(data_page_header(n, page.len(), RLE_DICTIONARY, crc)?);
            self.formed(page);
            pages += 1;
        }
        let size = (self.len - start) as i64;
        let name_len = name.len();
        let name = || Some(ByteArray::from(name));
        Ok(ColumnChunkMetaData::builder(descr)
            .set_encodings(vec![Encoding::PLAIN, Encoding::RLE_DICTIONARY])
            .set_compression(Compression::UNCOMPRESSED)
            .set_num_values(rows as i64)
            .set_total_compressed_size(size)
            .set_total_uncompressed_size(size)
            .set_dictionary_page_offset(Some(start as i64))
            .set_data_page_offset(data_start as i64)
            .set_statistics(Statistics::byte_array(name(), name(), None, Some(0), false))
            .set_unencoded_byte_array_data_bytes(Some((rows * name_len) as i64))
            .set_page_encoding_stats(vec![
                PageEncodingStats {
                    page_type: PageType::DICTIONARY_PAGE,
                    encoding: Encoding::PLAIN,
                    count: 1,
                },
                PageEncodingStats {
                    page_type: PageType::DATA_PAGE,
                    encoding: Encoding::RLE_DICTIONARY,
                    count: pages,
                },
            ])
            .build()?)
    }

    /// The column chunk of `values`, 8-byte little-endian values, PLAIN.
    fn plain_column(
        &mut self,
        descr: ColumnDescPtr,
        values: Buffer,
        rows: usize,
        statistics: Option<Statistics>,
    ) -> Result<ColumnChunkMetaData> {
        let start = self.len;
        let mut pages = 0;
        for first in (0..rows).step_by(PAGE_VALUES) {
            let n = PAGE_VALUES.min(rows - first);
            let page = values.slice_with_length(8 * first, 8 * n);
            let crc = self.crc(page.as_slice());
            self.formed(data_page_header(n, 8 * n, PLAIN, crc)?);
            self.values(page);
            pages += 1;
        }
        let size = (self.len - start) as i64;
        let mut b = ColumnChunkMetaData::builder(descr)
            .set_encodings(vec![Encoding::PLAIN])
            .set_compression(Compression::UNCOMPRESSED)
            .set_num_values(rows as i64)
            .set_total_compressed_size(size)
            .set_total_uncompressed_size(size)
            .set_data_page_offset(start as i64)
            .set_page_encoding_stats(vec![PageEncodingStats {
                page_type: PageType::DATA_PAGE,
                encoding: Encoding::PLAIN,
                count: pages,
            }]);
        if let Some(s) = statistics {
            b = b.set_statistics(s);
        }
        Ok(b.build()?)
    }
}

/// Run `name`'s table `t` as a part of the dataset of `template`, its page
/// headers with their pages' CRC-32 when `checksums`. The table must have
/// rows, and its columns must be the schema's after `case`.
pub(super) fn encode(
    template: &PartTemplate,
    name: &str,
    t: Table,
    checksums: bool,
) -> Result<Part> {
    let rows = t.rows();
    if rows == 0 {
        bail!("a part of no rows");
    }
    let schema = template.file.schema_descr_ptr();
    if schema.num_columns() != t.columns.len() + 1 {
        bail!(
            "a table of {} columns for a dataset of {}",
            t.columns.len(),
            schema.num_columns() - 1
        );
    }
    let mut part = Part::new(checksums);
    part.formed(MAGIC.to_vec());
    let mut columns = Vec::with_capacity(schema.num_columns());
    columns.push(part.case_column(schema.column(0), name, rows)?);
    for (i, c) in t.columns.into_iter().enumerate() {
        let descr = schema.column(i + 1);
        if descr.name() != c.name || c.values.len() != rows {
            bail!(
                "column {} does not fit the dataset's column {}",
                c.name,
                descr.name()
            );
        }
        let (values, statistics) = match (c.values, descr.physical_type()) {
            (Values::Real(v), PhysicalType::DOUBLE) => (Buffer::from_vec(little_endian(v)), None),
            (Values::Index(v), PhysicalType::INT64) => {
                let v = v
                    .into_iter()
                    .map(i64::try_from)
                    .collect::<std::result::Result<Vec<i64>, _>>()?;
                let (min, max) = (v.iter().min().copied(), v.iter().max().copied());
                // With the deprecated min and max too, as the Arrow writer
                // writes them for a signed column.
                let statistics = Statistics::from(
                    ValueStatistics::new(min, max, None, Some(0), false)
                        .with_backwards_compatible_min_max(true),
                );
                (Buffer::from_vec(little_endian(v)), Some(statistics))
            }
            _ => bail!("column {} has values of another type", c.name),
        };
        columns.push(part.plain_column(descr, values, rows, statistics)?);
    }
    let bytes: i64 = columns.iter().map(|c| c.uncompressed_size()).sum();
    let row_group = RowGroupMetaData::builder(schema.clone())
        .set_num_rows(rows as i64)
        .set_total_byte_size(bytes)
        .set_column_metadata(columns)
        .set_file_offset(MAGIC.len() as i64)
        .set_ordinal(0)
        .build()?;
    let f = &template.file;
    let file = FileMetaData::new(
        f.version(),
        rows as i64,
        f.created_by().map(str::to_string),
        f.key_value_metadata().cloned(),
        schema,
        f.column_orders().cloned(),
    );
    let mut footer = Vec::with_capacity(8 << 10);
    ParquetMetaDataWriter::new(&mut footer, &ParquetMetaData::new(file, vec![row_group]))
        .finish()?;
    part.formed(footer);
    Ok(part)
}

/// `v` with its values' bytes little-endian in memory, as PLAIN stores them.
fn little_endian<T: Swap>(v: Vec<T>) -> Vec<T> {
    #[cfg(target_endian = "big")]
    let v = v.into_iter().map(Swap::swap).collect();
    v
}

trait Swap {
    #[cfg_attr(target_endian = "little", allow(dead_code))]
    fn swap(self) -> Self;
}

impl Swap for f64 {
    fn swap(self) -> Self {
        f64::from_bits(self.to_bits().swap_bytes())
    }
}

impl Swap for i64 {
    fn swap(self) -> Self {
        self.swap_bytes()
    }
}

/// An unsigned LEB128 varint, as the Thrift compact protocol and the RLE
/// run headers write them.
fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push(v as u8 | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A Thrift compact i32 field `delta` ids after the previous one.
fn i32_field(out: &mut Vec<u8>, delta: u8, v: i32) {
    out.push(delta << 4 | 5);
    varint(out, u64::from(((v << 1) ^ (v >> 31)) as u32));
}

/// The start of a `PageHeader`: type, uncompressed and compressed size
/// (the same, uncompressed), and the page's CRC-32 (field 4) if given.
/// Returns the header so far and the id of its last field.
fn page_header_start(page_type: i32, size: usize, crc: Option<u32>) -> Result<(Vec<u8>, u8)> {
    let size = i32::try_from(size)?;
    let mut h = Vec::with_capacity(24);
    i32_field(&mut h, 1, page_type);
    i32_field(&mut h, 1, size);
    i32_field(&mut h, 1, size);
    match crc {
        Some(crc) => {
            // The format's i32 holds the CRC's 32 bits.
            i32_field(&mut h, 1, crc as i32);
            Ok((h, 4))
        }
        None => Ok((h, 3)),
    }
}

/// The header of a data page (v1) of `values` required values in `size`
/// bytes, no levels, with the page's CRC-32 if given.
fn data_page_header(
    values: usize,
    size: usize,
    encoding: i32,
    crc: Option<u32>,
) -> Result<Vec<u8>> {
    let (mut h, last) = page_header_start(DATA_PAGE, size, crc)?;
    h.push((5 - last) << 4 | 12); // field 5, data_page_header
    i32_field(&mut h, 1, i32::try_from(values)?);
    i32_field(&mut h, 1, encoding);
    i32_field(&mut h, 1, RLE); // definition levels
    i32_field(&mut h, 1, RLE); // repetition levels
    h.push(0);
    h.push(0);
    Ok(h)
}

/// The header of a PLAIN dictionary page of `values` entries in `size`
/// bytes, with the page's CRC-32 if given.
fn dictionary_page_header(values: usize, size: usize, crc: Option<u32>) -> Result<Vec<u8>> {
    let (mut h, last) = page_header_start(DICTIONARY_PAGE, size, crc)?;
    h.push((7 - last) << 4 | 12); // field 7, dictionary_page_header
    i32_field(&mut h, 1, i32::try_from(values)?);
    i32_field(&mut h, 1, PLAIN);
    h.push(1 << 4 | 2); // is_sorted: false, as the Arrow writer has it
    h.push(0);
    h.push(0);
    Ok(h)
}
