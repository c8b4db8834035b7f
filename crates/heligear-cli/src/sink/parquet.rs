//! The Parquet sink: the CSV tables of the CSV sink (they are what
//! `--resume` reads back), `summary.parquet`, and the per-run data as one
//! Parquet dataset per table: `timeseries.parquet`, `spectrum.parquet` and
//! `poincare.parquet`, each a long table with a `case` column and one row
//! group per run, in run order.
//!
//! **Streaming and resume.** A finished run's three tables are written as
//! part files `parts/<run>.<table>.parquet` (each under a temporary name,
//! then renamed) before its summary row marks it finished, so an
//! interrupted folder keeps every finished run. When the study has run, the
//! parts are merged in run order into the datasets, one part in memory at a
//! time (each dataset written under a temporary name and renamed), then
//! `summary.parquet` is written and the CSV tables made final; the parts
//! are removed last. A resumed run therefore writes the same datasets as an
//! uninterrupted one, value for value.
//!
//! Every column carries its unit as field metadata (`unit`), and every file
//! the heligear version, the config hash and its table name as key-value
//! metadata. Columns are zstd-compressed; strings (`case`, `status`,
//! `branch`) are dictionary-encoded.

use super::csv::CsvSink;
use super::{Resumed, Sink, SinkOptions};
use crate::files::{atomic_write, durable_write, tmp_name};
use anyhow::{anyhow, Context, Result};
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use heligear_core::analysis::{Band, Jump};
use heligear_core::layout::tables::{self, Table, Values};
use heligear_core::layout::{self, SummaryRecord, SummarySchema};
use heligear_core::study::outcome::{Outcome, RunKey};
use heligear_core::Study;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::column::writer::ColumnCloseResult;
use parquet::file::metadata::{KeyValue, PageIndexPolicy, ParquetMetaData, ParquetMetaDataReader};
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::ColumnPath;
use std::collections::BTreeMap;
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The folder of the part files while a run goes on.
pub const PARTS_DIR: &str = "parts";
/// The summary as Parquet.
pub const SUMMARY_FILE: &str = "summary.parquet";
/// The per-run tables, by dataset stem.
pub const TABLES: [&str; 3] = ["timeseries", "spectrum", "poincare"];

/// The dataset file of `table`.
pub fn dataset_file(table: &str) -> String {
    format!("{table}.parquet")
}

/// The part file of run `name`'s `table`.
pub fn part_file(dir: &Path, name: &str, table: &str) -> PathBuf {
    dir.join(PARTS_DIR).join(format!("{name}.{table}.parquet"))
}

/// Whether run `name` has all its part files.
pub fn parts_complete(dir: &Path, name: &str) -> bool {
    TABLES.iter().all(|t| part_file(dir, name, t).is_file())
}

pub(super) struct ParquetSink<'a> {
    tables: CsvSink<'a>,
    dir: PathBuf,
    study: &'a Study,
    schema: SummarySchema,
    options: SinkOptions,
    records: Mutex<BTreeMap<RunKey, SummaryRecord>>,
}

impl<'a> ParquetSink<'a> {
    pub(super) fn open(
        dir: &Path,
        study: &'a Study,
        resumed: Resumed,
        options: SinkOptions,
    ) -> Result<Self> {
        let records = resumed.summary.clone();
        let table_options = SinkOptions {
            case_files: false,
            ..options.clone()
        };
        if options.case_files {
            let parts = dir.join(PARTS_DIR);
            fs::create_dir_all(&parts).with_context(|| format!("creating {}", parts.display()))?;
        }
        // A finished run's datasets come back when the run finishes again.
        for f in TABLES
            .map(dataset_file)
            .iter()
            .chain([&SUMMARY_FILE.to_string()])
        {
            let _ = fs::remove_file(dir.join(f));
        }
        Ok(ParquetSink {
            tables: CsvSink::open(dir, study, resumed, table_options)?,
            dir: dir.to_path_buf(),
            study,
            schema: SummarySchema::of(study),
            options,
            records: Mutex::new(records),
        })
    }

    /// zstd at level 1 (the per-run doubles are most of the bytes and
    /// compress little more at higher levels); dictionaries for `status`
    /// and `branch` only (a dictionary of distinct doubles costs a hash per
    /// value and is given up after a page; `case`, one name per row group,
    /// compresses to nothing); statistics, which cost a comparison per
    /// value, for the columns a query selects rows by (`case`, time,
    /// frequency and orders, the period), per row group.
    fn properties(&self, table: &str) -> WriterProperties {
        let mut b = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(false)
            .set_statistics_enabled(EnabledStatistics::None)
            .set_key_value_metadata(Some(vec![
                KeyValue::new(
                    "heligear_version".into(),
                    heligear_core::VERSION.to_string(),
                ),
                KeyValue::new("config_hash".into(), self.options.config_hash.clone()),
                KeyValue::new("table".into(), table.to_string()),
            ]));
        for text in ["status", "branch"] {
            b = b.set_column_dictionary_enabled(ColumnPath::from(text), true);
        }
        for key in [
            "case",
            "time_s",
            "frequency_hz",
            "mesh_order",
            "mesh_period",
        ] {
            b = b.set_column_statistics_enabled(ColumnPath::from(key), EnabledStatistics::Chunk);
        }
        b.build()
    }

    /// Merges the parts of `table` of the runs with data, in run order,
    /// into its dataset. The parts' row groups are copied as they are
    /// (their encoded, compressed column chunks), not decoded and encoded
    /// again; the dataset keeps the parts' key-value metadata, the Arrow
    /// schema with the units included.
    fn merge(&self, table: &str, names: &[String]) -> Result<()> {
        let out = self.dir.join(dataset_file(table));
        let tmp = tmp_name(&out);
        let result = (|| -> Result<()> {
            let parts: Vec<(File, ParquetMetaData)> = names
                .iter()
                .map(|name| -> Result<(File, ParquetMetaData)> {
                    let path = part_file(&self.dir, name, table);
                    let f =
                        File::open(&path).with_context(|| format!("opening {}", path.display()))?;
                    let md = ParquetMetaDataReader::new()
                        .with_page_index_policy(PageIndexPolicy::Optional)
                        .parse_and_finish(&f)
                        .with_context(|| format!("reading {}", path.display()))?;
                    Ok((f, md))
                })
                .collect::<Result<_>>()?;
            let file = File::create(&tmp)?;
            let Some((_, first)) = parts.first() else {
                // No run with data: an empty dataset of the table's schema.
                let writer =
                    ArrowWriter::try_new(file, table_schema(table), Some(self.properties(table)))?;
                writer.close()?;
                return finish_file(&tmp, &out);
            };
            let schema = first.file_metadata().schema_descr().root_schema_ptr();
            let props = WriterProperties::builder()
                .set_key_value_metadata(first.file_metadata().key_value_metadata().cloned())
                .build();
            let mut writer = SerializedFileWriter::new(file, schema, Arc::new(props))?;
            for (input, md) in &parts {
                if md.file_metadata().schema_descr().root_schema()
                    != first.file_metadata().schema_descr().root_schema()
                {
                    return Err(anyhow!("a part of {table} has another schema"));
                }
                let page_index = md.page_index();
                for (g, rg) in md.row_groups().iter().enumerate() {
                    let mut out_rg = writer.next_row_group()?;
                    for (c, column) in rg.columns().iter().enumerate() {
                        out_rg.append_column(
                            input,
                            ColumnCloseResult {
                                bytes_written: column.compressed_size() as u64,
                                rows_written: rg.num_rows() as u64,
                                metadata: column.clone(),
                                bloom_filter: None,
                                column_index: page_index
                                    .and_then(|p| p.column_index(g, c))
                                    .cloned(),
                                offset_index: page_index
                                    .and_then(|p| p.offset_index(g, c))
                                    .cloned(),
                            },
                        )?;
                    }
                    out_rg.close()?;
                }
            }
            writer.close()?;
            finish_file(&tmp, &out)
        })();
        if let Err(e) = result {
            let _ = fs::remove_file(&tmp);
            return Err(e.context(format!("writing {}", out.display())));
        }
        Ok(())
    }

    /// `summary.parquet` from the records, in run order.
    fn write_summary(&self, records: &BTreeMap<RunKey, SummaryRecord>) -> Result<()> {
        let rows: Vec<(&RunKey, &SummaryRecord)> = records.iter().collect();
        let text = |f: &dyn Fn(&SummaryRecord) -> String| -> ArrayRef {
            Arc::new(StringArray::from_iter_values(
                rows.iter().map(|(_, r)| f(r)),
            ))
        };
        let unit = |name: &str| [("unit".to_string(), tables::unit_of(name).to_string())];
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
                .map(|(k, _)| self.study.cases[k.case].values[i].number)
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
        for (j, name) in self.schema.metric_names().iter().enumerate() {
            fields.push(Field::new(name, DataType::Float64, true).with_metadata(unit(name)));
            columns.push(Arc::new(Float64Array::from_iter(
                rows.iter().map(|(_, r)| r.metrics.map(|m| m.values()[j])),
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

    /// Writes run `name`'s tables as part files.
    fn write_parts(&self, name: &str, tables: [(&str, Table); 3]) -> Result<()> {
        for (table, t) in tables {
            let batch = case_batch(table, name, t)?;
            let mut bytes = Vec::new();
            let mut writer =
                ArrowWriter::try_new(&mut bytes, batch.schema(), Some(self.properties(table)))?;
            writer.write(&batch)?;
            writer.close()?;
            atomic_write(&part_file(&self.dir, name, table), &bytes)?;
        }
        Ok(())
    }
}

impl Sink for ParquetSink<'_> {
    fn record(&self, outcome: &Outcome) -> Result<()> {
        let key = outcome.key;
        let case = &self.study.cases[key.case];
        let name = key.name(case);
        if self.options.case_files {
            if let Ok(m) = &outcome.result {
                let sim = m
                    .record
                    .as_ref()
                    .expect("a run that writes case files keeps its record");
                let teeth = [case.pair.pinion.teeth, case.pair.gear.teeth].map(|z| z as usize);
                let output = &self.study.output;
                self.write_parts(
                    &name,
                    [
                        ("timeseries", tables::timeseries(sim, output)),
                        ("spectrum", tables::spectrum(sim, teeth, output)),
                        ("poincare", tables::poincare(sim)),
                    ],
                )?;
            }
        }
        // The CSV tables last: their summary row marks the run finished.
        self.tables.record(outcome)?;
        self.records
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .insert(key, SummaryRecord::of(self.study, outcome));
        Ok(())
    }

    fn finished(&self) -> usize {
        self.tables.finished()
    }

    fn finish(&mut self) -> Result<BTreeMap<RunKey, SummaryRecord>> {
        let records = std::mem::take(&mut *self.records.lock().unwrap_or_else(|p| p.into_inner()));
        if self.options.case_files {
            let names: Vec<String> = records
                .iter()
                .filter(|(_, r)| r.is_ok())
                .map(|(_, r)| r.name.clone())
                .collect();
            for table in TABLES {
                self.merge(table, &names)?;
            }
        }
        self.write_summary(&records)?;
        // summary.csv last: its presence means the others are complete.
        let from_tables = self.tables.finish()?;
        if self.options.case_files {
            let parts = self.dir.join(PARTS_DIR);
            fs::remove_dir_all(&parts)
                .map_err(|e| anyhow!(e).context(format!("removing {}", parts.display())))?;
        }
        Ok(from_tables)
    }

    fn sweep_analysis(&mut self, jumps: &[Jump], bands: &[Band]) -> Result<()> {
        self.tables.sweep_analysis(jumps, bands)
    }
}

/// Flushes a written temporary file to the disk and renames it into place.
fn finish_file(tmp: &Path, out: &Path) -> Result<()> {
    File::open(tmp)?.sync_all()?;
    fs::rename(tmp, out)?;
    Ok(())
}

/// The Arrow type of a per-run column.
fn column_type(name: &str) -> DataType {
    if name == "mesh_period" {
        DataType::Int64
    } else {
        DataType::Float64
    }
}

/// The schema of a per-run dataset: `case`, then the table's columns with
/// their units.
fn table_schema(table: &str) -> SchemaRef {
    let header = match table {
        "timeseries" => layout::timeseries_header(),
        "spectrum" => layout::spectrum_header(),
        _ => layout::poincare_header(),
    };
    let mut fields = vec![Field::new("case", DataType::Utf8, false)];
    fields.extend(header.iter().map(|n| {
        Field::new(n, column_type(n), false)
            .with_metadata([("unit".to_string(), tables::unit_of(n).to_string())])
    }));
    Arc::new(Schema::new(fields))
}

/// One run's table as a record batch of the dataset's schema.
fn case_batch(table: &str, name: &str, t: Table) -> Result<RecordBatch> {
    let schema = table_schema(table);
    let rows = t.rows();
    let mut columns: Vec<ArrayRef> = vec![Arc::new(StringArray::from_iter_values(
        std::iter::repeat_n(name, rows),
    ))];
    for (c, f) in t.columns.into_iter().zip(schema.fields().iter().skip(1)) {
        debug_assert_eq!(&c.name, f.name());
        columns.push(match c.values {
            Values::Real(v) => Arc::new(Float64Array::from(v)),
            Values::Index(v) => Arc::new(Int64Array::from_iter_values(
                v.into_iter().map(|i| i as i64),
            )),
        });
    }
    Ok(RecordBatch::try_new(schema, columns)?)
}
