//! The Parquet sink: the CSV tables of the CSV sink (they are what
//! `--resume` reads back), `summary.parquet`, and the per-run data as one
//! Parquet dataset per table: `timeseries.parquet`, `spectrum.parquet` and
//! `poincare.parquet`, each a long table with a `case` column and one row
//! group per run, in run order.
//!
//! **Streaming and resume.** A finished run's three tables are appended to
//! the growing datasets (`<table>.parquet.partial`, see [`super::pack`])
//! before its summary row marks it finished, so an interrupted folder keeps
//! every finished run. When the study has run, each dataset gets its
//! footer, with the runs' row groups in run order, and is renamed into
//! place; then `summary.parquet` is written and the CSV tables made final.
//! A resumed run therefore writes the same datasets as an uninterrupted
//! one, value for value and row group for row group.
//!
//! Every column carries its unit as field metadata (`unit`), and every file
//! the heligear version, the config hash and its table name as key-value
//! metadata. The per-run data is written uncompressed (the doubles of a
//! response compress by a fifth with Snappy, at the cost of a third more
//! writing time); `status` and `branch` are dictionary-encoded.
//!
//! A run's part is encoded directly ([`super::part`]): the bytes the Arrow
//! writer forms with [`ParquetSink::properties`], without its copies of
//! every double. The Arrow writer writes `summary.parquet`, the empty
//! dataset of a study without data, and a part of no rows or of more rows
//! than a row group holds.

use super::csv::CsvSink;
use super::pack::{self, Pack, PackIndex};
use super::part::{self, Part, PartTemplate};
use super::{DataClock, Resumed, Sink, SinkOptions};
use crate::files::durable_write;
use anyhow::Result;
use arrow_array::types::Int32Type;
use arrow_array::{
    ArrayRef, DictionaryArray, Float64Array, Int32Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use heligear_core::analysis::monte_carlo::MonteCarloSummary;
use heligear_core::analysis::{Band, Jump};
use heligear_core::layout::tables::{self, Table, Values};
use heligear_core::layout::{self, SummaryRecord, SummarySchema};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::system::map::CoordinateMap;
use heligear_core::Study;
use parquet::arrow::arrow_writer::ArrowWriterOptions;
use parquet::arrow::{add_encoded_arrow_schema_to_metadata, ArrowSchemaConverter, ArrowWriter};
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::schema::types::ColumnPath;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;
/// The summary as Parquet.
pub const SUMMARY_FILE: &str = "summary.parquet";
/// The per-run tables, by dataset stem.
pub const TABLES: [&str; 3] = ["timeseries", "spectrum", "poincare"];

/// The dataset file of `table`.
pub fn dataset_file(table: &str) -> String {
    format!("{table}.parquet")
}

/// Bytes held per column chunk while a dataset's footer is formed: the
/// row groups of every run read back from their parts, then the footer's
/// own encoding of them (937 and 960 measured as the peak's growth over a
/// CSV run's, for 4000 and 1000 baseline runs of 28 `timeseries` columns).
pub const FOOTER_BYTES_PER_COLUMN_CHUNK: f64 = 940.0;

/// The memory that forming the datasets' footers adds to a run's peak, for
/// `runs` runs with data of `form`: the footers are formed one dataset after
/// the other, so the widest one sets it.
pub fn footer_bytes(map: &CoordinateMap, runs: usize) -> f64 {
    let widest = [
        layout::timeseries_header(map).len(),
        layout::spectrum_header(map).len(),
        layout::poincare_header(map).len(),
    ]
    .into_iter()
    .max()
    .unwrap_or(0);
    // The `case` column besides the table's own.
    runs as f64 * (widest + 1) as f64 * FOOTER_BYTES_PER_COLUMN_CHUNK
}

/// The growing file of each dataset while a run goes on.
pub fn partial_files() -> [String; 3] {
    TABLES.map(|t| format!("{t}.parquet.partial"))
}

/// The runs an interrupted folder's growing datasets hold whole.
pub struct PackedRuns {
    files: [PathBuf; 3],
    index: [PackIndex; 3],
}

impl PackedRuns {
    /// Reads the growing datasets in `dir`.
    pub fn scan(dir: &Path) -> Result<PackedRuns> {
        let files = TABLES.map(|t| pack::partial_file(dir, t));
        let [a, b, c] = files.clone().map(|f| PackIndex::scan(&f));
        Ok(PackedRuns {
            files,
            index: [a?, b?, c?],
        })
    }

    /// The CRC-32 of run `name`'s part in each dataset, by table; `None`
    /// unless every dataset holds one.
    pub fn sums(&self, name: &str) -> Option<[u32; 3]> {
        let mut sums = [0; 3];
        for ((index, file), sum) in self.index.iter().zip(&self.files).zip(&mut sums) {
            *sum = index.crc_of(file, name)?;
        }
        Some(sums)
    }
}

pub(super) struct ParquetSink<'a> {
    tables: CsvSink<'a>,
    dir: PathBuf,
    study: &'a Study,
    schema: SummarySchema,
    options: SinkOptions,
    /// The growing datasets, by table (when runs write their data).
    packs: Option<[Pack; 3]>,
    /// How each table's parts are written.
    formats: [PartFormat; 3],
    clock: DataClock,
}

impl<'a> ParquetSink<'a> {
    pub(super) fn open(
        dir: &Path,
        study: &'a Study,
        resumed: Resumed,
        options: SinkOptions,
    ) -> Result<Self> {
        let table_options = SinkOptions {
            case_files: false,
            ..options.clone()
        };
        let resume = !resumed.summary.is_empty();
        let packs = if options.case_files {
            let [a, b, c] = TABLES.map(|t| Pack::open(dir, t, resume));
            Some([a?, b?, c?])
        } else {
            None
        };
        // A finished run's datasets come back when the run finishes again.
        for f in TABLES
            .map(dataset_file)
            .iter()
            .chain([&SUMMARY_FILE.to_string()])
        {
            let _ = fs::remove_file(dir.join(f));
        }
        let map = study.map();
        let [a, b, c] = TABLES.map(|t| PartFormat::of(&options.config_hash, t, &map));
        Ok(ParquetSink {
            formats: [a?, b?, c?],
            clock: DataClock::default(),
            tables: CsvSink::open(dir, study, resumed, table_options)?,
            dir: dir.to_path_buf(),
            study,
            schema: SummarySchema::of(study),
            options,
            packs,
        })
    }

    /// Uncompressed: the doubles of a response are most of the bytes, and
    /// compress by a fifth with Snappy at the cost of a third more writing
    /// time. No offset index (a reader finds a run's rows through its row
    /// group). Dictionaries for `case` (one name per row group, interned
    /// once: the run's rows hold a 4-byte index run-length encoded to a few
    /// bytes), `status` and `branch`; none for the doubles (a hash per
    /// value, given up after a page). Row-group statistics for `case` and
    /// `mesh_period`, so that a query for one run reads one row group.
    fn properties(&self, table: &str) -> WriterProperties {
        properties(&self.options.config_hash, table)
    }

    /// An empty dataset of `table`'s schema (a study with no run that
    /// finished with data).
    fn write_empty(&self, table: &str) -> Result<()> {
        let out = self.dir.join(dataset_file(table));
        let mut bytes = Vec::new();
        let writer = ArrowWriter::try_new(
            &mut bytes,
            table_schema(table, &self.schema.map),
            Some(self.properties(table)),
        )?;
        writer.close()?;
        durable_write(&out, &bytes)
    }

    /// `summary.parquet` from the records, in run order.
    fn write_summary(&self, records: &BTreeMap<RunKey, SummaryRecord>) -> Result<()> {
        let rows: Vec<(&RunKey, &SummaryRecord)> = records.iter().collect();
        let text = |f: &dyn Fn(&SummaryRecord) -> String| -> ArrayRef {
            Arc::new(StringArray::from_iter_values(
                rows.iter().map(|(_, r)| f(r)),
            ))
        };
        let mut fields = vec![
            Field::new("case", DataType::Utf8, false),
            Field::new("status", DataType::Utf8, false),
        ];
        let mut columns = vec![text(&|r| r.name.clone()), text(&|r| r.status.clone())];
        if self.schema.branches {
            fields.push(Field::new("branch", DataType::Utf8, true));
            columns.push(Arc::new(StringArray::from_iter(
                rows.iter().map(|(_, r)| r.branch.map(|b| b.name())),
            )));
        }
        // A swept path whose values are all numbers is a number column.
        for (i, path) in self.schema.sweep_paths.iter().enumerate() {
            let numbers: Option<Vec<f64>> = rows
                .iter()
                .map(|(k, _)| self.study.case_values(k.case)[i].number)
                .collect();
            match numbers {
                Some(v) => {
                    fields.push(Field::new(path, DataType::Float64, false));
                    columns.push(Arc::new(Float64Array::from(v)));
                }
                None => {
                    fields.push(Field::new(path, DataType::Utf8, false));
                    columns.push(text(&|r| r.values[i].clone()));
                }
            }
        }
        for (j, c) in self.schema.metric_columns().iter().enumerate() {
            let unit = [("unit".to_string(), c.unit.to_string())];
            fields.push(Field::new(&c.name, DataType::Float64, true).with_metadata(unit));
            columns.push(Arc::new(Float64Array::from_iter(
                // A metric without a value (an empty CSV field) is null.
                rows.iter().map(|(_, r)| {
                    r.metrics
                        .as_ref()
                        .map(|m| m.values()[j])
                        .filter(|v| !v.is_nan())
                }),
            )));
        }
        let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), columns)?;
        let mut bytes = Vec::new();
        let mut writer =
            ArrowWriter::try_new(&mut bytes, batch.schema(), Some(self.properties("summary")))?;
        writer.write(&batch)?;
        writer.close()?;
        durable_write(&self.dir.join(SUMMARY_FILE), &bytes)
    }

    /// Appends run `name`'s tables to the datasets; returns the CRC-32 of
    /// each part, by table.
    fn write_parts(
        &self,
        packs: &[Pack; 3],
        name: &str,
        tables: [(&str, Table); 3],
    ) -> Result<[u32; 3]> {
        let mut sums = [0; 3];
        for (((pack, format), (_, t)), sum) in
            packs.iter().zip(&self.formats).zip(tables).zip(&mut sums)
        {
            let part = format.part(name, t)?;
            let slices = part.slices();
            *sum = crate::checksums::crc_of_slices(&slices);
            pack.append(name, &slices, part.len())?;
        }
        Ok(sums)
    }
}

impl Sink for ParquetSink<'_> {
    fn record(&self, outcome: &Outcome) -> Result<()> {
        let key = outcome.key;
        let name = key.name_in(self.study);
        let mut files = None;
        if let Some(packs) = &self.packs {
            if let Ok(m) = &outcome.result {
                let sim = m
                    .record
                    .as_ref()
                    .expect("a run that writes case files keeps its record");
                let pair = &self.study.case(key.case).pair;
                let teeth = [pair.pinion.teeth, pair.gear.teeth].map(|z| z as usize);
                let output = &self.study.output;
                let started = std::time::Instant::now();
                let tables = [
                    ("timeseries", tables::timeseries(sim, output)),
                    ("spectrum", tables::spectrum(sim, teeth, output)),
                    ("poincare", tables::poincare(sim)),
                ];
                let formed = self.clock.tables_since(started);
                files = Some(self.write_parts(packs, &name, tables)?);
                self.clock.writing_since(formed);
            }
        }
        // The CSV tables last: their summary row marks the run finished.
        self.tables.record_rows(outcome, files)
    }

    fn finished(&self) -> usize {
        self.tables.finished()
    }

    fn finish(&mut self) -> Result<BTreeMap<RunKey, SummaryRecord>> {
        // The CSV sink's records: every finished run, resumed ones included.
        let records = self.tables.records();
        let started = std::time::Instant::now();
        if let Some(packs) = self.packs.take() {
            let names: Vec<String> = records
                .iter()
                .filter(|(_, r)| r.is_ok())
                .map(|(_, r)| r.name.clone())
                .collect();
            for (pack, table) in packs.into_iter().zip(TABLES) {
                if names.is_empty() {
                    self.write_empty(table)?;
                    let _ = fs::remove_file(pack::partial_file(&self.dir, table));
                } else {
                    pack.finish(&names, &self.dir.join(dataset_file(table)))?;
                }
            }
        }
        self.clock.writing_since(started);
        self.write_summary(&records)?;
        // summary.csv last: its presence means the others are complete.
        self.tables.finish()
    }

    fn sweep_analysis(&mut self, jumps: &[Jump], bands: &[Band]) -> Result<()> {
        self.tables.sweep_analysis(jumps, bands)
    }

    fn monte_carlo(&mut self, summary: &MonteCarloSummary) -> Result<()> {
        self.tables.monte_carlo(summary)
    }

    fn clock(&self) -> &DataClock {
        &self.clock
    }
}

/// The writer properties of `table`'s files (see [`ParquetSink::properties`]).
fn properties(config_hash: &str, table: &str) -> WriterProperties {
    let mut b = WriterProperties::builder()
        .set_compression(Compression::UNCOMPRESSED)
        .set_offset_index_disabled(true)
        .set_write_batch_size(8192)
        .set_dictionary_enabled(false)
        .set_statistics_enabled(EnabledStatistics::None)
        .set_key_value_metadata(Some(vec![
            KeyValue::new(
                "heligear_version".into(),
                heligear_core::VERSION.to_string(),
            ),
            KeyValue::new("config_hash".into(), config_hash.to_string()),
            KeyValue::new("table".into(), table.to_string()),
        ]));
    for text in ["case", "status", "branch"] {
        b = b.set_column_dictionary_enabled(ColumnPath::from(text), true);
    }
    for key in ["case", "mesh_period"] {
        b = b.set_column_statistics_enabled(ColumnPath::from(key), EnabledStatistics::Chunk);
    }
    b.build()
}

/// How a run's part of a dataset is written: the dataset's schema, the
/// Arrow writer's options with the Parquet schema and the encoded Arrow
/// schema formed once, and the parts' file metadata (from an empty file of
/// that writer).
struct PartFormat {
    schema: SchemaRef,
    options: ArrowWriterOptions,
    template: PartTemplate,
}

impl PartFormat {
    fn of(config_hash: &str, table: &str, map: &CoordinateMap) -> Result<PartFormat> {
        let schema = table_schema(table, map);
        let mut props = properties(config_hash, table);
        add_encoded_arrow_schema_to_metadata(&schema, &mut props);
        let descr = ArrowSchemaConverter::new().convert(&schema)?;
        let options = ArrowWriterOptions::new()
            .with_properties(props)
            .with_parquet_schema(descr)
            .with_skip_arrow_metadata(true);
        let mut empty = Vec::new();
        ArrowWriter::try_new_with_options(&mut empty, Arc::clone(&schema), options.clone())?
            .close()?;
        Ok(PartFormat {
            schema,
            options,
            template: PartTemplate::of_empty_file(&empty)?,
        })
    }

    /// Run `name`'s table `t` as a part: encoded directly (see
    /// [`super::part`]), with its pages' CRC-32, or by the Arrow writer
    /// (whose pages carry none) when it has no rows or more than one row
    /// group's.
    fn part(&self, name: &str, t: Table) -> Result<Part> {
        let rows = t.rows();
        if rows > 0 && rows <= part::MAX_ROWS {
            part::encode(&self.template, name, t, true)
        } else {
            Ok(Part::whole(self.arrow_part(name, t)?))
        }
    }

    /// Run `name`'s table `t` as a part written by the Arrow writer.
    fn arrow_part(&self, name: &str, t: Table) -> Result<Vec<u8>> {
        let batch = case_batch(&self.schema, name, t)?;
        // The data, a few kB of metadata, and no growing on the way.
        let data: usize = batch
            .columns()
            .iter()
            .map(|c| c.get_buffer_memory_size())
            .sum();
        let mut bytes = Vec::with_capacity(data + (64 << 10));
        let mut writer =
            ArrowWriter::try_new_with_options(&mut bytes, batch.schema(), self.options.clone())?;
        writer.write(&batch)?;
        writer.close()?;
        Ok(bytes)
    }
}

/// The Arrow type of a per-run column.
fn column_type(name: &str) -> DataType {
    if name == "mesh_period" {
        DataType::Int64
    } else {
        DataType::Float64
    }
}

/// The schema of a per-run dataset of a study in `form`: `case`, then the
/// table's columns with their units.
fn table_schema(table: &str, map: &CoordinateMap) -> SchemaRef {
    let columns = match table {
        "timeseries" => layout::timeseries_columns(map),
        "spectrum" => layout::spectrum_columns(map),
        _ => layout::poincare_columns(map),
    };
    let mut fields = vec![Field::new(
        "case",
        DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8)),
        false,
    )];
    fields.extend(columns.iter().map(|c| {
        Field::new(&c.name, column_type(&c.name), false)
            .with_metadata([("unit".to_string(), c.unit.to_string())])
    }));
    Arc::new(Schema::new(fields))
}

/// One run's table as a record batch of the dataset's schema.
fn case_batch(schema: &SchemaRef, name: &str, t: Table) -> Result<RecordBatch> {
    let rows = t.rows();
    // One name, its index repeated: the writer interns it once.
    let case = DictionaryArray::<Int32Type>::try_new(
        Int32Array::from(vec![0; rows]),
        Arc::new(StringArray::from(vec![name])),
    )?;
    let mut columns: Vec<ArrayRef> = vec![Arc::new(case)];
    for (c, f) in t.columns.into_iter().zip(schema.fields().iter().skip(1)) {
        debug_assert_eq!(&c.name, f.name());
        columns.push(match c.values {
            Values::Real(v) => Arc::new(Float64Array::from(v)),
            Values::Index(v) => Arc::new(Int64Array::from_iter_values(
                v.into_iter().map(|i| i as i64),
            )),
        });
    }
    Ok(RecordBatch::try_new(Arc::clone(schema), columns)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use heligear_core::layout::tables::Column;
    use heligear_core::Form;

    /// A table of `rows` rows in `table`'s columns: counts for
    /// `mesh_period`, doubles of every kind (signs, zeros, NaN, infinities,
    /// subnormals) for the others.
    fn table(table: &str, map: &CoordinateMap, rows: usize) -> Table {
        let schema = table_schema(table, map);
        let specials = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            5e-324,
            1.0 / 3.0,
        ];
        let columns = schema
            .fields()
            .iter()
            .skip(1)
            .enumerate()
            .map(|(j, f)| Column {
                name: f.name().clone(),
                unit: "1",
                values: if f.name() == "mesh_period" {
                    Values::Index((0..rows as u64).map(|i| i * 3 % 1000).collect())
                } else {
                    Values::Real(
                        (0..rows)
                            .map(|i| match (i + j) % 11 {
                                k if k < specials.len() => specials[k],
                                _ => (i as f64 * 0.37 - j as f64).sin() * 1e3,
                            })
                            .collect(),
                    )
                },
            })
            .collect();
        Table { columns }
    }

    /// A part with its pages' checksums reads back (the reader checking
    /// each page's CRC-32) as the Arrow writer's part without them, value
    /// for value; and a byte changed in any page's values is refused by
    /// the reader, not read as another value.
    #[test]
    fn parts_carry_page_checksums_that_the_reader_checks() {
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let tmp = tempfile::tempdir().unwrap();
        let read = |b: &[u8]| -> std::result::Result<Vec<RecordBatch>, String> {
            let path = tmp.path().join("part.parquet");
            fs::write(&path, b).unwrap();
            let file = fs::File::open(&path).unwrap();
            let reader = ParquetRecordBatchReaderBuilder::try_new(file)
                .and_then(|r| r.build())
                .map_err(|e| e.to_string())?;
            reader
                .collect::<std::result::Result<Vec<_>, _>>()
                .map_err(|e| e.to_string())
        };
        let map = CoordinateMap::of_pair(Form::Physical);
        for t in TABLES {
            let format = PartFormat::of("0123abcd", t, &map).unwrap();
            for rows in [1, 24_577] {
                let part = part::encode(&format.template, "case-007", table(t, &map, rows), true)
                    .unwrap()
                    .slices()
                    .concat();
                let arrow = format.arrow_part("case-007", table(t, &map, rows)).unwrap();
                assert_ne!(part, arrow, "{t}: no checksums written");
                // Arrow compares floats' bytes: NaN reads as the same NaN.
                assert!(
                    read(&part).unwrap() == read(&arrow).unwrap(),
                    "{t}, {rows} rows: other values"
                );
                // 0xff over the last value of the last column (the one
                // value of its last page, for both row counts).
                let mut damaged = part.clone();
                let n = damaged.len();
                let footer = u32::from_le_bytes(damaged[n - 8..n - 4].try_into().unwrap()) as usize;
                let at = n - 8 - footer - 8;
                damaged[at..at + 8].fill(0xff);
                let err = read(&damaged).expect_err("a damaged page was read");
                assert!(
                    err.to_lowercase().contains("checksum") || err.to_lowercase().contains("crc"),
                    "{t}, {rows} rows: {err}"
                );
            }
        }
    }

    /// A part encoded directly is the Arrow writer's, byte for byte: one
    /// page, several pages (a page closes at 24,576 rows), every table and
    /// both forms.
    #[test]
    fn parts_are_the_arrow_writers_bytes() {
        for form in [Form::Physical, Form::Dimensionless] {
            let map = CoordinateMap::of_pair(form);
            let map = &map;
            for t in TABLES {
                let format = PartFormat::of("0123abcd", t, map).unwrap();
                for rows in [1, 2, 129, 4096, 24_576, 24_577, 60_000] {
                    for name in ["case-000", "case-0042-up"] {
                        let direct =
                            part::encode(&format.template, name, table(t, map, rows), false)
                                .unwrap()
                                .slices()
                                .concat();
                        let arrow = format.arrow_part(name, table(t, map, rows)).unwrap();
                        if direct != arrow {
                            let at = direct
                                .iter()
                                .zip(&arrow)
                                .take_while(|(a, b)| a == b)
                                .count();
                            let md = |b: &[u8]| {
                                let n = b.len();
                                let f = u32::from_le_bytes(b[n - 8..n - 4].try_into().unwrap())
                                    as usize;
                                format!("{:#?}", parquet::file::metadata::ParquetMetaDataReader::decode_metadata(&b[n - 8 - f..n - 8]).unwrap().row_group(0).column(0))
                            };
                            panic!(
                                "{t}, {form:?}, {rows} rows: {} bytes against {}, first difference at {at}: {:?} against {:?}\n{}\n{}",
                                direct.len(),
                                arrow.len(),
                                &direct[at.saturating_sub(8)..(at + 16).min(direct.len())],
                                &arrow[at.saturating_sub(8)..(at + 16).min(arrow.len())],
                                md(&direct), md(&arrow)
                            );
                        }
                    }
                }
            }
        }
    }
}
