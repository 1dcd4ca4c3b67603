//! Atomic file writes: write a temporary file in the destination's directory, flush it to disk,
//! then rename it over the destination. An interrupted run leaves either the old file or the new
//! one, never a truncated one.

use crate::IoError;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Write `bytes` to `path` atomically (temporary file in the same directory, then rename).
///
/// The parent directory must exist.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    with_temp_path(path, |tmp| {
        let mut file =
            fs::File::create(tmp).map_err(|e| IoError::os(tmp, "create temporary file", e))?;
        file.write_all(bytes)
            .map_err(|e| IoError::os(tmp, "write temporary file", e))?;
        file.sync_all()
            .map_err(|e| IoError::os(tmp, "flush temporary file", e))
    })
}

/// Let `produce` write a temporary file, then rename it to `path`.
///
/// The temporary path is in the same directory as `path` and keeps its extension (some writers,
/// like the PNG backend, choose the format from it). If `produce` fails, or the rename fails, the
/// temporary file is removed and `path` is left untouched.
pub fn with_temp_path<F>(path: &Path, produce: F) -> Result<(), IoError>
where
    F: FnOnce(&Path) -> Result<(), IoError>,
{
    let tmp = temp_path_for(path)?;
    let result = produce(&tmp).and_then(|()| {
        fs::rename(&tmp, path).map_err(|e| IoError::os(path, "rename temporary file onto", e))
    });
    if result.is_err() {
        // Best effort: the temporary file may not even exist.
        let _ = fs::remove_file(&tmp);
    } else if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        // Best effort: persist the rename itself (not supported on every platform).
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    result
}

/// A unique temporary path next to `path`: `.<stem>.tmp-<pid>-<n>[.<ext>]`.
fn temp_path_for(path: &Path) -> Result<PathBuf, IoError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let stem = path.file_stem().ok_or_else(|| {
        IoError::os(
            path,
            "write",
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut name = std::ffi::OsString::from(".");
    name.push(stem);
    name.push(format!(".tmp-{}-{n}", std::process::id()));
    if let Some(ext) = path.extension() {
        name.push(".");
        name.push(ext);
    }
    Ok(path.with_file_name(name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::test_dir;

    #[test]
    fn writes_replaces_and_leaves_no_temporary_file() {
        let dir = test_dir("atomic_write");
        let p = dir.join("a.txt");
        write_atomic(&p, b"first").unwrap();
        write_atomic(&p, b"second, longer").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"second, longer");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
    }

    #[test]
    fn failed_producer_keeps_the_old_file_and_cleans_up() {
        let dir = test_dir("atomic_fail");
        let p = dir.join("b.png");
        write_atomic(&p, b"old").unwrap();
        let err = with_temp_path(&p, |tmp| {
            assert_eq!(tmp.extension().unwrap(), "png");
            assert_eq!(tmp.parent(), p.parent());
            fs::write(tmp, b"partial").unwrap();
            Err(IoError::format(tmp, "simulated failure"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("simulated failure"));
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn missing_directory_is_an_error_naming_the_path() {
        let dir = test_dir("atomic_missing");
        let p = dir.join("no_such_dir").join("c.json");
        let err = write_atomic(&p, b"x").unwrap_err();
        assert!(err.to_string().contains("no_such_dir"), "{err}");
    }

    #[test]
    fn temp_paths_are_unique_and_hidden() {
        let a = temp_path_for(Path::new("/d/run.mcap")).unwrap();
        let b = temp_path_for(Path::new("/d/run.mcap")).unwrap();
        assert_ne!(a, b);
        let name = a.file_name().unwrap().to_str().unwrap();
        assert!(
            name.starts_with(".run.tmp-") && name.ends_with(".mcap"),
            "{name}"
        );
    }
}
