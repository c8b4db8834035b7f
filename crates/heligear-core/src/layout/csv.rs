//! The CSV encoding of the layout's records: the one place numbers become
//! CSV text and CSV text becomes records again.
//!
//! Numbers are written in shortest round-trip exponent form (`{:e}`), so
//! that a value read back is the value written.

use super::{AnalysisRecord, SummaryRecord, SummarySchema};
use crate::analysis::{Band, Jump};
use crate::measures::{Metrics, Regime};
use crate::study::outcome::Branch;
use crate::system::CoordinateMap;
use std::borrow::Cow;

/// Quotes a CSV field when it holds a comma, a quote or a newline.
pub fn field(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"', '\n']) {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " ")))
    } else {
        Cow::Borrowed(s)
    }
}

/// Splits one CSV line (quoted fields allowed; a trailing `\r` is dropped).
pub fn split(line: &str) -> Vec<String> {
    let line = line.strip_suffix('\r').unwrap_or(line);
    if !line.contains('"') {
        return line.split(',').map(str::to_string).collect();
    }
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// A header line (with its newline).
pub fn header_line<S: AsRef<str>>(names: &[S]) -> String {
    let mut line = names
        .iter()
        .map(|n| n.as_ref())
        .collect::<Vec<_>>()
        .join(",");
    line.push('\n');
    line
}

/// A number as every table writes it: the shortest digits that read back
/// as the same double, in plain form (`0.0`, `0.61328125`,
/// `1007.9059881993076`) with an exponent only for very small or large
/// magnitudes (`1.5e-6`, `1e+16`), as Python's `repr` and most tools print.
pub fn number(v: f64) -> String {
    zmij::Buffer::new().format(v).to_string()
}

/// Appends `,` and [`number`] of `v` to `line`.
fn push_number(line: &mut String, buffer: &mut zmij::Buffer, v: f64) {
    line.push(',');
    line.push_str(buffer.format(v));
}

/// One line of the summary table (with its newline): case, status,
/// \[branch,\] the swept values, the metrics (empty for a failed run).
pub fn summary_line(schema: &SummarySchema, r: &SummaryRecord) -> String {
    let mut line = String::with_capacity(600);
    line.push_str(&r.name);
    line.push(',');
    line.push_str(&field(&r.status));
    if schema.branches {
        line.push(',');
        line.push_str(r.branch.map_or("", Branch::name));
    }
    for v in &r.values {
        line.push(',');
        line.push_str(&field(v));
    }
    match &r.metrics {
        Some(m) => {
            debug_assert_eq!(m.map, schema.map, "metrics of another map");
            let mut b = zmij::Buffer::new();
            for v in m.values() {
                // A metric without a value (Metrics::may_be_absent) is
                // an empty field.
                if v.is_nan() {
                    line.push(',');
                } else {
                    push_number(&mut line, &mut b, v);
                }
            }
        }
        None => line.push_str(&",".repeat(schema.metric_names().len())),
    }
    line.push('\n');
    line
}

/// Why a line of a table was not read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum RowError {
    /// The line ends before its newline (cut by an interruption).
    #[error("the row has no newline (cut off)")]
    Cut,
    /// The line has another number of fields than the header.
    #[error("the row has {got} fields where the header has {want}")]
    Fields {
        /// Fields found.
        got: usize,
        /// Fields of the header.
        want: usize,
    },
    /// A field does not hold what its column allows.
    #[error("{column}: {value:?} is not {expected}")]
    Field {
        /// Column name.
        column: String,
        /// The field as found.
        value: String,
        /// What the column holds.
        expected: &'static str,
    },
}

fn line_fields(line: &str, width: usize) -> Result<Vec<String>, RowError> {
    let body = line.strip_suffix('\n').ok_or(RowError::Cut)?;
    let f = split(body);
    if f.len() != width {
        return Err(RowError::Fields {
            got: f.len(),
            want: width,
        });
    }
    Ok(f)
}

fn bad(column: &str, value: &str, expected: &'static str) -> RowError {
    RowError::Field {
        column: column.to_string(),
        value: value.to_string(),
        expected,
    }
}

/// A finite number written by [`number`].
fn finite(column: &str, text: &str) -> Result<f64, RowError> {
    text.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| bad(column, text, "a finite number"))
}

/// Reads a summary line (with its newline) back. The fields must be what
/// their status allows: every metric a finite number for `ok` (or empty,
/// read as `NaN`, where [`Metrics::may_be_absent`]), none for a failed run.
pub fn parse_summary_line(schema: &SummarySchema, line: &str) -> Result<SummaryRecord, RowError> {
    let header = schema.header();
    let f = line_fields(line, header.len())?;
    let mut i = 2;
    if f[0].is_empty() {
        return Err(bad("case", "", "a run name"));
    }
    if f[1].is_empty() {
        return Err(bad("status", "", "ok or a message"));
    }
    let branch = if schema.branches {
        i += 1;
        Some(Branch::from_name(&f[2]).ok_or_else(|| bad("branch", &f[2], "up or down"))?)
    } else {
        None
    };
    let values = f[i..i + schema.sweep_paths.len()].to_vec();
    i += schema.sweep_paths.len();
    let ok = f[1] == "ok";
    let metrics = if ok {
        let v = f[i..]
            .iter()
            .zip(&header[i..])
            .map(|(t, c)| {
                if t.is_empty() && Metrics::may_be_absent(c) {
                    Ok(f64::NAN)
                } else {
                    finite(c, t)
                }
            })
            .collect::<Result<Vec<f64>, _>>()?;
        Some(Metrics::from_values(schema.map.clone(), &v).expect("one value per metric column"))
    } else {
        if let Some((t, c)) = f[i..].iter().zip(&header[i..]).find(|(t, _)| !t.is_empty()) {
            return Err(bad(c, t, "empty in the row of a failed run"));
        }
        None
    };
    Ok(SummaryRecord {
        name: f[0].clone(),
        status: f[1].clone(),
        branch,
        values,
        metrics,
    })
}

/// One line of `analysis.csv` (with its newline): the run's name, its
/// regime (empty for a failed run) and its case's fingerprint.
pub fn analysis_line(name: &str, r: Option<&AnalysisRecord>, params_hash: &str) -> String {
    match r {
        Some(r) => format!(
            "{name},{},{},{},{},{params_hash}\n",
            r.regime.periodicity,
            r.regime.impact,
            number(r.separation_fraction),
            number(r.backside_fraction)
        ),
        None => format!("{name},,,,,{params_hash}\n"),
    }
}

/// An `analysis.csv` line read back: the run's name, its record (`None`
/// for a failed run) and its case's fingerprint.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisLine {
    /// The run's name.
    pub name: String,
    /// The regime of a finished run, `None` for a failed one.
    pub record: Option<AnalysisRecord>,
    /// The fingerprint of the case's resolved parameters.
    pub params_hash: String,
}

/// Reads an `analysis.csv` line back.
pub fn parse_analysis_line(line: &str) -> Result<AnalysisLine, RowError> {
    let f = line_fields(line, super::ANALYSIS_HEADER.len())?;
    let params_hash = f[5].clone();
    if params_hash.len() != 16 || !params_hash.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(bad("params_hash", &f[5], "16 hexadecimal digits"));
    }
    if f[1..5].iter().all(String::is_empty) {
        return Ok(AnalysisLine {
            name: f[0].clone(),
            record: None,
            params_hash,
        });
    }
    let periodicity = super::parse_periodicity(&f[1])
        .ok_or_else(|| bad("periodicity", &f[1], "period-N or aperiodic"))?;
    let impact =
        super::parse_impact(&f[2]).ok_or_else(|| bad("impact", &f[2], "a contact regime"))?;
    Ok(AnalysisLine {
        name: f[0].clone(),
        record: Some(AnalysisRecord {
            regime: Regime {
                periodicity,
                impact,
            },
            separation_fraction: finite("separation_fraction", &f[3])?,
            backside_fraction: finite("backside_fraction", &f[4])?,
        }),
        params_hash,
    })
}

/// One line of `final_states.csv` (with its newline): the state entries of
/// `map` ([`state_columns`](super::state_columns)) in shortest round-trip
/// form (so that a resumed successor starts from the same doubles), empty
/// after a failed run.
pub fn final_state_line(map: &CoordinateMap, name: &str, state: Option<&[f64]>) -> String {
    let mut row = name.to_string();
    let mut b = zmij::Buffer::new();
    for (k, _) in super::state_columns(map) {
        match state {
            Some(s) => push_number(&mut row, &mut b, s[k]),
            None => row.push(','),
        }
    }
    row.push('\n');
    row
}

/// Reads a `final_states.csv` line of `map` back: the run's name and its
/// state (`None` after a failed run); the entries the form's table does not
/// hold (held at zero) are zero.
pub fn parse_final_state_line(
    map: &CoordinateMap,
    line: &str,
) -> Result<(String, Option<Vec<f64>>), RowError> {
    let columns = super::state_columns(map);
    let f = line_fields(line, 1 + columns.len())?;
    if f[1..].iter().all(String::is_empty) {
        return Ok((f[0].clone(), None));
    }
    let mut s = vec![0.0; map.state_len()];
    for ((k, c), t) in columns.iter().zip(&f[1..]) {
        s[*k] = finite(&c.name, t)?;
    }
    Ok((f[0].clone(), Some(s)))
}

/// One line of `jumps.csv` (with its newline).
pub fn jump_line(j: &Jump) -> String {
    let s = &j.step;
    let (from, to, fraction) = j.refinement.as_ref().map_or_else(
        || (String::new(), String::new(), String::new()),
        |r| {
            (
                r.x[0].to_string(),
                r.x[1].to_string(),
                number(r.remaining_fraction),
            )
        },
    );
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{from},{to},{fraction}\n",
        j.parameter,
        j.branch.map_or("", Branch::name),
        j.others,
        j.column,
        s.x[0],
        s.x[1],
        number(s.y[0]),
        number(s.y[1]),
        number(s.increment),
        number(s.expected),
        j.kind.name(),
        j.basis.name()
    )
}

/// One line of `hysteresis.csv` (with its newline).
pub fn band_line(b: &Band) -> String {
    format!(
        "{},{},{},{},{},{}\n",
        b.parameter,
        b.others,
        b.column,
        b.band.x[0],
        b.band.x[1],
        number(b.band.max_relative_difference)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_split_back_to_what_was_quoted() {
        let status = "failed: step 3, \"x\" diverged";
        let line = format!("case-001,{},1.5e0\r", field(status));
        assert_eq!(split(&line), ["case-001", status, "1.5e0"]);
        assert_eq!(field("plain"), "plain");
    }

    fn pair(form: crate::vocab::Form) -> std::sync::Arc<CoordinateMap> {
        std::sync::Arc::new(CoordinateMap::of_pair(form))
    }

    #[test]
    fn summary_lines_read_back_into_their_records_and_bad_fields_are_refused() {
        use crate::vocab::Form;
        let schema = SummarySchema {
            map: pair(Form::Physical),
            sweep_paths: vec!["pitch_error.scale".into()],
            branches: true,
            shaft_orders: false,
        };
        let n = Metrics::columns(&schema.map, false).len();
        let metrics = Metrics::from_values(
            schema.map.clone(),
            &(0..n).map(|k| k as f64 * 0.37).collect::<Vec<_>>(),
        );
        let ok = SummaryRecord {
            name: "case-002-down".into(),
            status: "ok".into(),
            branch: Some(Branch::Down),
            values: vec!["3".into()],
            metrics,
        };
        let line = summary_line(&schema, &ok);
        assert_eq!(parse_summary_line(&schema, &line).unwrap(), ok);
        let failed = SummaryRecord {
            status: "diverged: x, at t = 1".into(),
            metrics: None,
            ..ok.clone()
        };
        let line = summary_line(&schema, &failed);
        assert_eq!(parse_summary_line(&schema, &line).unwrap(), failed);
        let header = schema.header();
        assert_eq!(SummarySchema::from_header(&header), Some(schema.clone()));
        // A metric replaced by text or an overflow, a row without its newline.
        let good = summary_line(&schema, &ok);
        for bad in ["GARBAGE", "-1e999"] {
            let tampered = good.replacen("0.37", bad, 1);
            assert!(matches!(
                parse_summary_line(&schema, &tampered),
                Err(RowError::Field { .. })
            ));
        }
        assert_eq!(
            parse_summary_line(&schema, good.trim_end()),
            Err(RowError::Cut)
        );
    }

    #[test]
    fn dimensionless_summary_and_final_state_lines_read_back() {
        use crate::vocab::Form;
        let d = pair(Form::Dimensionless);
        let schema = SummarySchema {
            map: d.clone(),
            sweep_paths: vec!["dimensionless.omega".into()],
            branches: true,
            shaft_orders: false,
        };
        let n = Metrics::columns(&d, false).len();
        let values: Vec<f64> = (0..n).map(|k| k as f64 * 0.37).collect();
        let ok = SummaryRecord {
            name: "case-002-down".into(),
            status: "ok".into(),
            branch: Some(Branch::Down),
            values: vec!["0.8".into()],
            metrics: Metrics::from_values(d.clone(), &values),
        };
        let line = summary_line(&schema, &ok);
        assert_eq!(line.split(',').count(), schema.header().len());
        assert_eq!(parse_summary_line(&schema, &line).unwrap(), ok);
        assert_eq!(SummarySchema::from_header(&schema.header()), Some(schema));
        // The state of the torsional coordinate alone; the others are zero.
        let x = d.meshes[0].coordinate;
        let mut state = vec![0.0; d.state_len()];
        state[x] = 1.0977876105456987;
        state[x + d.len()] = -0.06659292257513526;
        let line = final_state_line(&d, "case-001-up", Some(&state));
        assert_eq!(
            line,
            "case-001-up,1.0977876105456987,-0.06659292257513526\n"
        );
        assert_eq!(
            parse_final_state_line(&d, &line).unwrap(),
            ("case-001-up".to_string(), Some(state.clone()))
        );
        let failed = final_state_line(&d, "case-001-up", None);
        assert_eq!(failed, "case-001-up,,\n");
        assert_eq!(
            parse_final_state_line(&d, &failed).unwrap(),
            ("case-001-up".to_string(), None)
        );
        // A physical line is not a dimensionless one.
        let physical = final_state_line(&pair(Form::Physical), "case-001-up", Some(&state));
        assert!(parse_final_state_line(&d, &physical).is_err());
    }

    #[test]
    fn analysis_lines_read_back_with_their_fingerprint() {
        use crate::measures::{Impact, Periodicity};
        let r = AnalysisRecord {
            regime: Regime {
                periodicity: Periodicity::Period(2),
                impact: Impact::SingleSided,
            },
            separation_fraction: 0.25,
            backside_fraction: 0.0,
        };
        let hash = "0123456789abcdef";
        for rec in [Some(r), None] {
            let line = analysis_line("case-007", rec.as_ref(), hash);
            let back = parse_analysis_line(&line).unwrap();
            assert_eq!(
                back,
                AnalysisLine {
                    name: "case-007".into(),
                    record: rec,
                    params_hash: hash.into(),
                }
            );
        }
        // A fingerprint that is not one, or none at all.
        for bad in ["", "xyz", "0123456789abcdeg", "0123456789abcdef0"] {
            let line = analysis_line("case-007", Some(&r), bad);
            assert!(matches!(
                parse_analysis_line(&line),
                Err(RowError::Field { .. })
            ));
        }
    }

    #[test]
    fn numbers_are_plain_shortest_round_trip_with_exponents_only_at_the_extremes() {
        for (v, text) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (0.61328125, "0.61328125"),
            (1007.9059881993076, "1007.9059881993076"),
            (0.0001, "0.0001"),
            (1.5e-6, "1.5e-6"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (-2.5e300, "-2.5e+300"),
        ] {
            assert_eq!(number(v), text);
            assert_eq!(text.parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
        // Every double reads back as itself: a spread of magnitudes and the
        // awkward ones.
        let mut x: u64 = 0x9E3779B97F4A7C15;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if v.is_finite() {
                assert_eq!(number(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
            }
        }
        for v in [f64::MIN_POSITIVE, f64::MAX, 5e-324, 0.1 + 0.2] {
            assert_eq!(number(v).parse::<f64>().unwrap().to_bits(), v.to_bits());
        }
    }
}
