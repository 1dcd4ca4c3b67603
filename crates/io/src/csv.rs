//! `series.csv`: a [`ScalarSeries`] as comma-separated values.
//!
//! The first line holds the column names (`time_s,stress_mpa,...`); every following line is one
//! row, each value printed with Rust's shortest round-trip `f64` formatting (so reading the file
//! back gives the identical numbers, including `NaN` and `inf`). Units are not stored in the CSV;
//! they live in the MCAP schema.

use crate::{atomic::write_atomic, IoError};
use hotfrac_core::record::ScalarSeries;
use std::fmt::Write as _;
use std::path::Path;

/// Write `series` to `path` as CSV (atomically).
///
/// Fails without touching `path` if a column name contains a comma, quote or line break, or a
/// row's length does not match the columns.
pub fn write_series_csv(path: &Path, series: &ScalarSeries) -> Result<(), IoError> {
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
    let mut text = series.columns.join(",");
    text.push('\n');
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
        for (c, v) in row.iter().enumerate() {
            if c > 0 {
                text.push(',');
            }
            // Writing to a String cannot fail.
            let _ = write!(text, "{v}");
        }
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())
}

/// Read a CSV written by [`write_series_csv`]. Units are unknown and come back as empty strings
/// (one per column).
pub fn read_series_csv(path: &Path) -> Result<ScalarSeries, IoError> {
    let text = std::fs::read_to_string(path).map_err(|e| IoError::os(path, "read", e))?;
    let mut lines = text.lines().enumerate();
    let header = match lines.next() {
        Some((_, h)) if !h.trim().is_empty() => h,
        _ => return Err(IoError::format(path, "empty file: no header line")),
    };
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    let mut rows = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| IoError::format(path, format!("line {}: {e}", k + 1)))?;
        if row.len() != columns.len() {
            return Err(IoError::format(
                path,
                format!(
                    "line {} has {} values, expected {}",
                    k + 1,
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
