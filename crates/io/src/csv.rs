//! `series.csv`: a [`ScalarSeries`] as comma-separated values, read and written with the
//! `csv` crate.
//!
//! The first line holds the column names (`time_s,stress_mpa,...`); every following line is one
//! row, each value printed with Rust's shortest round-trip `f64` formatting (so reading the file
//! back gives the identical numbers, including `NaN` and `inf`). Units are not stored in the CSV;
//! they live in the MCAP schema. Column names that would need quoting are refused, so a line is
//! the same whether written whole ([`write_series_csv`]) or row by row
//! (`StreamWriter` (the `stream` module), [`format_row`]).

use crate::{atomic::write_atomic, IoError};
use hotfrac_core::record::ScalarSeries;
use std::fmt::Write as _;
use std::path::Path;

/// Refuse column names that cannot be written without quoting (comma, quote, line break).
pub(crate) fn check_columns(path: &Path, series: &ScalarSeries) -> Result<(), IoError> {
    if let Some(bad) = series
        .columns
        .iter()
        .find(|c| c.contains([',', '"', '\n', '\r']))
    {
        return Err(IoError::format(
            path,
            format!("column name {bad:?} cannot be written to CSV"),
        ));
    }
    Ok(())
}

/// Append one row as a CSV line (shortest round-trip `f64` text; numbers need no quoting, so
/// this is the line the `csv` crate writes for the same fields).
pub(crate) fn format_row(out: &mut String, row: &[f64]) {
    for (c, v) in row.iter().enumerate() {
        if c > 0 {
            out.push(',');
        }
        // Writing to a String cannot fail.
        let _ = write!(out, "{v}");
    }
    out.push('\n');
}

/// Write `series` to `path` as CSV (atomically).
///
/// Fails without touching `path` if a column name contains a comma, quote or line break, or a
/// row's length does not match the columns.
pub fn write_series_csv(path: &Path, series: &ScalarSeries) -> Result<(), IoError> {
    check_columns(path, series)?;
    let csv_err = |e: ::csv::Error| IoError::format(path, format!("CSV: {e}"));
    let mut w = ::csv::WriterBuilder::new()
        .terminator(::csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // A series without columns still has its (empty) header line, which the csv crate would
    // write as `""`.
    let mut head = Vec::new();
    if series.columns.is_empty() {
        head.push(b'\n');
    } else {
        w.write_record(&series.columns).map_err(csv_err)?;
    }
    let mut field = String::new();
    for (k, row) in series.rows.iter().enumerate() {
        if row.len() != series.columns.len() {
            return Err(IoError::format(
                path,
                format!(
                    "row {k} has {} values but there are {} columns",
                    row.len(),
                    series.columns.len()
                ),
            ));
        }
        for v in row {
            field.clear();
            let _ = write!(field, "{v}");
            w.write_field(&field).map_err(csv_err)?;
        }
        w.write_record(None::<&[u8]>).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| IoError::format(path, format!("CSV: {e}")))?;
    head.extend_from_slice(&bytes);
    write_atomic(path, &head)
}

/// Read a CSV written by [`write_series_csv`]. Units are unknown and come back as empty strings
/// (one per column).
pub fn read_series_csv(path: &Path) -> Result<ScalarSeries, IoError> {
    let file = std::fs::File::open(path).map_err(|e| IoError::os(path, "read", e))?;
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(::csv::Trim::All)
        .from_reader(std::io::BufReader::new(file));
    let header = r
        .headers()
        .map_err(|e| IoError::format(path, format!("header: {e}")))?
        .clone();
    if header.iter().all(|c| c.is_empty()) {
        return Err(IoError::format(path, "empty file: no header line"));
    }
    let columns: Vec<String> = header.iter().map(str::to_string).collect();
    let mut rows = Vec::new();
    for record in r.records() {
        let record = record.map_err(|e| IoError::format(path, format!("{e}")))?;
        let line = record.position().map_or(0, |p| p.line());
        let row = record
            .iter()
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| IoError::format(path, format!("line {line}: {e}")))?;
        if row.len() != columns.len() {
            return Err(IoError::format(
                path,
                format!(
                    "line {line} has {} values, expected {}",
                    row.len(),
                    columns.len()
                ),
            ));
        }
        rows.push(row);
    }
    Ok(ScalarSeries {
        units: vec![String::new(); columns.len()],
        columns,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{sample_series, test_dir};

    #[test]
    fn round_trip_keeps_every_bit() {
        let dir = test_dir("csv_rt");
        let p = dir.join("series.csv");
        let mut s = sample_series();
        s.push(vec![0.1 + 0.2, f64::NAN, f64::INFINITY, -1.0e-300]);
        write_series_csv(&p, &s).unwrap();
        let back = read_series_csv(&p).unwrap();
        assert_eq!(back.columns, s.columns);
        assert_eq!(back.units, vec![""; 4]);
        assert_eq!(back.rows.len(), s.rows.len());
        for (a, b) in back.rows.iter().flatten().zip(s.rows.iter().flatten()) {
            assert!(a.to_bits() == b.to_bits(), "{a} != {b}");
        }
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with("time_s,stress_mpa,strain,cracks\n"),
            "{text}"
        );
        // The row-by-row text is the same line for line.
        let mut lines = format!("{}\n", s.columns.join(","));
        for row in &s.rows {
            format_row(&mut lines, row);
        }
        assert_eq!(lines, text);
    }

    #[test]
    fn malformed_rows_are_errors_with_line_numbers() {
        let dir = test_dir("csv_bad");
        let p = dir.join("bad.csv");
        std::fs::write(&p, "time_s,a\n0,1\n1,x\n").unwrap();
        let err = read_series_csv(&p).unwrap_err().to_string();
        assert!(err.contains("bad.csv") && err.contains("line 3"), "{err}");
        std::fs::write(&p, "time_s,a\n0,1,2\n").unwrap();
        let err = read_series_csv(&p).unwrap_err().to_string();
        assert!(err.contains("line 2 has 3 values, expected 2"), "{err}");
        std::fs::write(&p, "").unwrap();
        assert!(read_series_csv(&p).is_err());
    }

    #[test]
    fn unwritable_column_names_are_rejected() {
        let dir = test_dir("csv_names");
        let p = dir.join("s.csv");
        let s = ScalarSeries::new(&[("time_s", "s"), ("a,b", "")]);
        assert!(write_series_csv(&p, &s).is_err());
        assert!(!p.exists());
    }
}
