//! Reading the per-run Parquet datasets of a run folder
//! (`timeseries.parquet`, `spectrum.parquet`, `poincare.parquet`): one row
//! group per run, found by its `case` column, read one run at a time.

use anyhow::{anyhow, Context, Result};
use arrow_array::types::Int32Type;
use arrow_array::{Array, DictionaryArray, Float64Array, Int64Array, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ProjectionMask;
use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};

/// A run's rows as text: the header and each row.
pub type TextRows = (Vec<String>, Vec<Vec<String>>);

/// A dataset's runs: the row group of each run by name.
pub struct Dataset {
    path: PathBuf,
    groups: BTreeMap<String, usize>,
}

impl Dataset {
    /// Opens `path` and indexes its row groups by the `case` column (only
    /// that column is read).
    pub fn open(path: &Path) -> Result<Dataset> {
        let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file)
            .with_context(|| format!("{}: not a Parquet file", path.display()))?;
        let case = builder
            .schema()
            .index_of("case")
            .map_err(|_| anyhow!("{}: no case column", path.display()))?;
        let sizes: Vec<usize> = builder
            .metadata()
            .row_groups()
            .iter()
            .map(|g| g.num_rows() as usize)
            .collect();
        // Each row group holds one run: its name is the statistics' minimum
        // and maximum of `case`, when it has them (heligear writes them).
        let from_statistics: Option<BTreeMap<String, usize>> = builder
            .metadata()
            .row_groups()
            .iter()
            .enumerate()
            .map(|(g, rg)| {
                let s = rg.column(case).statistics()?;
                let (lo, hi) = (s.min_bytes_opt()?, s.max_bytes_opt()?);
                (lo == hi && rg.num_rows() > 0)
                    .then(|| String::from_utf8(lo.to_vec()).ok())
                    .flatten()
                    .map(|name| (name, g))
            })
            .collect();
        if let Some(groups) = from_statistics {
            return Ok(Dataset {
                path: path.to_path_buf(),
                groups,
            });
        }
        let mask = ProjectionMask::roots(builder.parquet_schema(), [case]);
        let mut names: Vec<String> = Vec::new();
        for batch in builder.with_projection(mask).build()? {
            let batch = batch?;
            let column = batch.column(0);
            let not_text = || anyhow!("{}: the case column is not text", path.display());
            if let Some(a) = column.as_any().downcast_ref::<StringArray>() {
                names.extend((0..a.len()).map(|k| a.value(k).to_string()));
            } else {
                // Dictionary-encoded names, as heligear writes them.
                let d = column
                    .as_any()
                    .downcast_ref::<DictionaryArray<Int32Type>>()
                    .ok_or_else(not_text)?;
                let values = d
                    .values()
                    .as_any()
                    .downcast_ref::<StringArray>()
                    .ok_or_else(not_text)?;
                names.extend(d.keys().iter().map(|k| {
                    k.map(|k| values.value(k as usize).to_string())
                        .unwrap_or_default()
                }));
            }
        }
        let mut groups = BTreeMap::new();
        let mut start = 0;
        for (g, n) in sizes.iter().enumerate() {
            if let Some(name) = names.get(start) {
                groups.insert(name.clone(), g);
            }
            start += n;
        }
        Ok(Dataset {
            path: path.to_path_buf(),
            groups,
        })
    }

    /// The dataset's file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether run `name` has rows.
    pub fn has(&self, name: &str) -> bool {
        self.groups.contains_key(name)
    }

    /// Run `name`'s rows without the `case` column: the header and each row
    /// as text (numbers in shortest round-trip form, as in the CSV files).
    pub fn rows(&self, name: &str) -> Result<Option<TextRows>> {
        let Some(&g) = self.groups.get(name) else {
            return Ok(None);
        };
        let file = File::open(&self.path)?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file)?;
        let header: Vec<String> = builder
            .schema()
            .fields()
            .iter()
            .skip(1)
            .map(|f| f.name().clone())
            .collect();
        let mut rows = Vec::new();
        for batch in builder.with_row_groups(vec![g]).build()? {
            let batch = batch?;
            let columns: Vec<Vec<String>> = (1..batch.num_columns())
                .map(|c| text_column(batch.column(c).as_ref()))
                .collect::<Result<_>>()
                .with_context(|| format!("reading {}", self.path.display()))?;
            for r in 0..batch.num_rows() {
                rows.push(columns.iter().map(|c| c[r].clone()).collect());
            }
        }
        Ok(Some((header, rows)))
    }
}

fn text_column(a: &dyn Array) -> Result<Vec<String>> {
    let cell = |valid: bool, s: String| if valid { s } else { String::new() };
    if let Some(a) = a.as_any().downcast_ref::<Float64Array>() {
        return Ok((0..a.len())
            .map(|k| cell(a.is_valid(k), format!("{:?}", a.value(k))))
            .collect());
    }
    if let Some(a) = a.as_any().downcast_ref::<Int64Array>() {
        return Ok((0..a.len())
            .map(|k| cell(a.is_valid(k), a.value(k).to_string()))
            .collect());
    }
    if let Some(a) = a.as_any().downcast_ref::<StringArray>() {
        return Ok((0..a.len())
            .map(|k| cell(a.is_valid(k), a.value(k).to_string()))
            .collect());
    }
    Err(anyhow!("a column of type {}", a.data_type()))
}
