//! `summary.json`: the run [`Summary`] as pretty-printed JSON.
//!
//! Note: JSON has no NaN or infinity; serde_json writes such a non-optional `f64` as `null`,
//! which then does not read back. Producers should store "not applicable" as `None`.

use crate::{atomic::write_atomic, IoError};
use hotfrac_core::record::Summary;
use std::path::Path;

/// Write `summary` to `path` as pretty JSON (atomically, with a trailing newline).
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), IoError> {
    let mut bytes = serde_json::to_vec_pretty(summary).map_err(|e| IoError::json(path, e))?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}

/// Read a [`Summary`] written by [`write_summary`].
pub fn read_summary(path: &Path) -> Result<Summary, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, "read", e))?;
    serde_json::from_slice(&bytes).map_err(|e| IoError::json(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{sample_summary, test_dir};

    #[test]
    fn round_trip_is_exact_and_pretty() {
        let dir = test_dir("json_rt");
        let p = dir.join("summary.json");
        let s = sample_summary();
        write_summary(&p, &s).unwrap();
        assert_eq!(read_summary(&p).unwrap(), s);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.contains("\n  \"scenario\": \"ucs_25c\""), "{text}");
    }

    #[test]
    fn bad_file_is_an_error_naming_it() {
        let dir = test_dir("json_bad");
        let p = dir.join("broken.json");
        std::fs::write(&p, b"{\"scenario\": 3").unwrap();
        let err = read_summary(&p).unwrap_err();
        assert!(matches!(err, IoError::Json { .. }));
        assert!(err.to_string().contains("broken.json"));
        let err = read_summary(&dir.join("missing.json")).unwrap_err();
        assert!(err.to_string().contains("missing.json"), "{err}");
    }
}
