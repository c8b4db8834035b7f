//! A finished run folder read back for plotting: its summary through the
//! layout's schema, its cases and their files.

use super::*;
use crate::dataset::Dataset;
use std::collections::BTreeMap;

/// A CSV file: header and rows of fields.
pub(super) struct Csv {
    pub(super) path: PathBuf,
    pub(super) header: Vec<String>,
    pub(super) rows: Vec<Vec<String>>,
}

/// Whether the CSV file at `path` has a line after its header, read from
/// its first 64 kB only.
fn has_rows(path: &Path) -> bool {
    use std::io::Read;
    let Ok(f) = fs::File::open(path) else {
        return false;
    };
    let mut head = Vec::new();
    if f.take(64 << 10).read_to_end(&mut head).is_err() {
        return false;
    }
    match head.iter().position(|&b| b == b'\n') {
        Some(end) => head[end + 1..].iter().any(|b| !b.is_ascii_whitespace()),
        // A header longer than 64 kB: the rows are past what was read.
        None => head.len() == 64 << 10,
    }
}

impl Csv {
    pub(super) fn read(path: &Path) -> Result<Csv> {
        let text =
            fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = match lines.next() {
            Some(h) => split_csv(h),
            None => bail!("{}: the file is empty", path.display()),
        };
        let rows = lines.map(split_csv).collect();
        Ok(Csv {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    pub(super) fn index(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    pub(super) fn require(&self, name: &str) -> Result<usize> {
        self.index(name).ok_or_else(|| {
            anyhow!(
                "{}: no column {name} (columns: {})",
                self.path.display(),
                self.header.join(", ")
            )
        })
    }

    pub(super) fn text(&self, row: usize, col: usize) -> &str {
        self.rows[row].get(col).map(String::as_str).unwrap_or("")
    }

    /// A column as numbers; empty or unparsable fields are NaN.
    pub(super) fn numbers(&self, name: &str) -> Result<Vec<f64>> {
        let c = self.require(name)?;
        Ok((0..self.rows.len())
            .map(|r| parse_number(self.text(r, c)))
            .collect())
    }
}

pub(super) fn parse_number(s: &str) -> f64 {
    s.trim().parse().unwrap_or(f64::NAN)
}

pub(super) fn split_csv(line: &str) -> Vec<String> {
    heligear_core::layout::csv::split(line)
}

/// One finished case of the summary.
pub(super) struct CaseRow {
    pub(super) name: String,
    pub(super) row: usize,
    pub(super) ok: bool,
    pub(super) branch: Option<String>,
    /// (swept path, value text)
    pub(super) values: Vec<(String, String)>,
}

impl CaseRow {
    pub(super) fn label(&self) -> String {
        let mut s = if self.values.is_empty() {
            self.name.clone()
        } else {
            self.values
                .iter()
                .map(|(p, v)| format!("{p} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if let Some(b) = &self.branch {
            let _ = write!(s, " ({b})");
        }
        s
    }
}

pub(super) struct Run {
    pub(super) dir: PathBuf,
    pub(super) summary: Csv,
    /// The form of the run, read from its summary's columns: the names of
    /// every table's columns and the words of the figures.
    pub(super) form: Form,
    /// The map of the run's system, read from its summary's columns: the
    /// channels, meshes and supports every table's columns are named by.
    pub(super) map: Arc<CoordinateMap>,
    pub(super) sweep_paths: Vec<String>,
    pub(super) cases: Vec<CaseRow>,
    /// The base case's mesh frequency in the unit of the spectra's
    /// frequency column (Hz, or `Ω/ω_n`).
    pub(super) base_mesh_frequency: Option<f64>,
    /// Whether the summary has the shaft block (per-tooth errors).
    pub(super) shaft_orders: bool,
    /// The summary's metric columns.
    pub(super) metric_names: Vec<String>,
    /// The per-run Parquet datasets (`--format parquet`), by the name of
    /// the CSV file they stand for; empty for a CSV folder.
    pub(super) datasets: BTreeMap<&'static str, Dataset>,
    /// Whether `run.json` says the run is a Monte Carlo study.
    pub(super) monte_carlo: bool,
    /// `run.json` itself, when the folder has one (the config of the run
    /// is its `config_toml`).
    pub(super) run_json: Option<serde_json::Value>,
}

impl Run {
    pub(super) fn load(dir: &Path) -> Result<Run> {
        if !dir.is_dir() {
            return Err(BadInput(format!("{}: no such run folder", dir.display())).into());
        }
        let mut summary_path = dir.join(layout::finished_file(layout::SUMMARY));
        if !summary_path.exists() {
            let partial = dir.join(layout::partial_file(layout::SUMMARY));
            if partial.exists() {
                summary_path = partial;
            } else {
                return Err(BadInput(format!(
                    "{}: not a heligear run folder (no summary.csv); run `heligear sweep` into it first",
                    dir.display()
                ))
                .into());
            }
        }
        let summary = Csv::read(&summary_path)?;
        let schema = SummarySchema::from_header(&summary.header).ok_or_else(|| {
            match SummarySchema::missing_metrics(&summary.header) {
                Some(missing) => BadInput(format!(
                    "{}: written by an older heligear: it lacks {} of this heligear's metric columns ({}); run the sweep again with this heligear to plot it",
                    summary_path.display(),
                    missing.len(),
                    missing.join(", ")
                )),
                None => BadInput(format!(
                    "{}: not a heligear summary: its columns are not case, status, [branch,] the swept paths and the metrics (columns: {})",
                    summary_path.display(),
                    summary.header.join(", ")
                )),
            }
        })?;
        let status = 1;
        let case_col = 0;
        let branch_col = schema.branches.then_some(2);
        let metric_names = schema.metric_names();
        let shaft_orders = schema.shaft_orders;
        let form = schema.form();
        let map = schema.map;
        let sweep_paths = schema.sweep_paths;

        let run_json = dir.join(layout::RUN_JSON);
        let mut base_mesh_frequency = None;
        let mut monte_carlo = false;
        let mut run_json_value = None;
        if run_json.exists() {
            let text = fs::read_to_string(&run_json)
                .with_context(|| format!("reading {}", run_json.display()))?;
            let v: serde_json::Value = serde_json::from_str(&text)
                .with_context(|| format!("{}: not valid JSON", run_json.display()))?;
            base_mesh_frequency = v
                .pointer(Quantities::of(form).base_mesh_frequency_pointer())
                .and_then(|f| f.as_f64())
                .filter(|f| f.is_finite() && *f > 0.0);
            monte_carlo = v.get("monte_carlo").is_some_and(|m| !m.is_null());
            run_json_value = Some(v);
        }
        let param_cols: Vec<usize> = sweep_paths
            .iter()
            .map(|p| summary.require(p))
            .collect::<Result<_>>()?;
        let cases = (0..summary.rows.len())
            .map(|r| CaseRow {
                name: summary.text(r, case_col).to_string(),
                row: r,
                ok: summary.text(r, status) == "ok",
                branch: branch_col
                    .map(|b| summary.text(r, b).to_string())
                    .filter(|b| !b.is_empty()),
                values: sweep_paths
                    .iter()
                    .zip(&param_cols)
                    .map(|(p, &c)| (p.clone(), summary.text(r, c).to_string()))
                    .collect(),
            })
            .collect();
        let mut datasets = BTreeMap::new();
        for (file, table) in [
            (layout::TIMESERIES_FILE, "timeseries"),
            (layout::SPECTRUM_FILE, "spectrum"),
            (layout::POINCARE_FILE, "poincare"),
        ] {
            let path = dir.join(crate::sink::parquet::dataset_file(table));
            if path.is_file() {
                datasets.insert(file, Dataset::open(&path)?);
            }
        }
        Ok(Run {
            datasets,
            dir: dir.to_path_buf(),
            summary,
            form,
            map,
            sweep_paths,
            cases,
            base_mesh_frequency,
            shaft_orders,
            metric_names,
            monte_carlo,
            run_json: run_json_value,
        })
    }

    /// The config the run was made from: `run.json`'s `config_toml` (a
    /// shard's), else its `config` table, its data files found where the
    /// run found them (`config_dir`, else beside `config_source`); `None`
    /// when `run.json` has neither.
    pub(super) fn config(&self) -> Result<Option<heligear_core::Config>> {
        let Some(v) = &self.run_json else {
            return Ok(None);
        };
        let path = self.dir.join(layout::RUN_JSON);
        let source = v
            .get("config_source")
            .and_then(|s| s.as_str())
            .unwrap_or("run.json");
        let mut config = match v.get("config_toml").and_then(|t| t.as_str()) {
            Some(text) => heligear_core::Config::from_toml_str(text, source).map_err(|e| {
                BadInput(format!(
                    "{}: config_toml: not a config: {e}",
                    path.display()
                ))
            })?,
            None => match v.get("config").filter(|c| c.is_object()) {
                Some(c) => {
                    let table: toml::Table = serde_json::from_value(c.clone()).map_err(|e| {
                        BadInput(format!(
                            "{}: config: not a config table: {e}",
                            path.display()
                        ))
                    })?;
                    heligear_core::Config::from_table(table, source)
                }
                None => return Ok(None),
            },
        };
        match v
            .get("config_dir")
            .and_then(|d| d.as_str())
            .map(PathBuf::from)
            .filter(|d| d.is_dir())
        {
            Some(dir) => config = config.with_base_dir(dir),
            None => {
                if let Some(parent) = Path::new(source).parent() {
                    config = config.with_base_dir(parent);
                }
            }
        }
        Ok(Some(config))
    }

    /// The words and scales of the run's figures.
    pub(super) fn quantities(&self) -> Quantities {
        Quantities::of(self.form)
    }

    pub(super) fn case_file(&self, case: &CaseRow, file: &str) -> PathBuf {
        self.dir.join(layout::CASES_DIR).join(&case.name).join(file)
    }

    /// Whether the run of `case` has the table of `file` (a CSV file of its
    /// case folder, or its rows of the Parquet dataset).
    pub(super) fn has_case_table(&self, case: &CaseRow, file: &str) -> bool {
        match self.datasets.get(file) {
            Some(d) => d.has(&case.name),
            // A header alone (a run of `output.timeseries_mesh_periods = 0`
            // writes its time series so) is no table to draw.
            None => has_rows(&self.case_file(case, file)),
        }
    }

    /// The table of `file` of the run of `case`, `None` when it has none.
    pub(super) fn case_table(&self, case: &CaseRow, file: &str) -> Result<Option<Csv>> {
        if let Some(d) = self.datasets.get(file) {
            return Ok(d.rows(&case.name)?.map(|(header, rows)| Csv {
                path: d.path().join(&case.name),
                header,
                rows,
            }));
        }
        let path = self.case_file(case, file);
        if path.exists() {
            Csv::read(&path).map(Some)
        } else {
            Ok(None)
        }
    }

    /// Up to [`MAX_OVERLAID_CASES`] cases with a time series: the first and
    /// others spread evenly over the rest, in case order.
    pub(super) fn overlaid_cases(&self) -> Vec<&CaseRow> {
        let with_files: Vec<&CaseRow> = self
            .cases
            .iter()
            .filter(|c| c.ok && self.has_case_table(c, layout::TIMESERIES_FILE))
            .collect();
        let n = with_files.len();
        if n <= MAX_OVERLAID_CASES {
            return with_files;
        }
        let m = MAX_OVERLAID_CASES - 1;
        let mut picks: Vec<usize> = (0..=m).map(|k| (k * (n - 1) + m / 2) / m).collect();
        picks.dedup();
        picks.into_iter().map(|i| with_files[i]).collect()
    }

    /// The tooth counts `(z_p, z_g)` of a case from its spectrum: the
    /// ratios of `pinion_order` and `gear_order` to `mesh_order` at the
    /// first bin above zero. `None` for a spectrum without those columns.
    pub(super) fn teeth(&self, spectrum: &Csv) -> Option<[usize; 2]> {
        let name = |c: SpectrumColumn| c.name(&self.map);
        let (o, p, g) = (
            spectrum.index(&name(SpectrumColumn::MeshOrder))?,
            spectrum.index(&name(SpectrumColumn::PinionOrder))?,
            spectrum.index(&name(SpectrumColumn::GearOrder))?,
        );
        (0..spectrum.rows.len()).find_map(|r| {
            let order = parse_number(spectrum.text(r, o));
            if !(order > 0.0 && order.is_finite()) {
                return None;
            }
            let z = |c: usize| {
                let z = (parse_number(spectrum.text(r, c)) / order).round();
                (1.0..1e9).contains(&z).then_some(z as usize)
            };
            Some([z(p)?, z(g)?])
        })
    }

    /// The mesh frequency of a case in the unit of its spectrum's frequency
    /// column (Hz, or `Ω/ω_n`): from its spectrum (frequency / mesh order,
    /// exact whatever parameter was swept), else the base case's.
    pub(super) fn mesh_frequency(&self, spectrum: Option<&Csv>) -> Option<f64> {
        if let Some(s) = spectrum {
            let name = |c: SpectrumColumn| c.name(&self.map);
            if let (Some(f), Some(o)) = (
                s.index(&name(SpectrumColumn::Frequency)),
                s.index(&name(SpectrumColumn::MeshOrder)),
            ) {
                for r in 0..s.rows.len() {
                    let (f, o) = (parse_number(s.text(r, f)), parse_number(s.text(r, o)));
                    if o > 0.0 && f > 0.0 && (f / o).is_finite() {
                        return Some(f / o);
                    }
                }
            }
        }
        self.base_mesh_frequency
    }
}
