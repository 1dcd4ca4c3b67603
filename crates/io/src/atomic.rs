//! Atomic file writes with the `tempfile` crate: write a named temporary file in the
//! destination's directory, flush it to disk, then rename (persist) it over the destination. An interrupted run leaves either the old file or the new
//! one, never a truncated one.

use crate::IoError;
use std::fs;
use std::io::Write;
use std::path::Path;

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
/// The temporary file (a `tempfile` named temporary file: created exclusively, removed when
/// dropped) is in the same directory as `path`, hidden (`.<stem>.tmp-…`) and keeps its
/// extension (some writers, like the PNG backend, choose the format from it). If `produce`
/// fails, or the rename fails, the temporary file is removed and `path` is left untouched.
pub fn with_temp_path<F>(path: &Path, produce: F) -> Result<(), IoError>
where
    F: FnOnce(&Path) -> Result<(), IoError>,
{
    let invalid = || {
        IoError::os(
            path,
            "write",
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name"),
        )
    };
    let stem = path.file_stem().ok_or_else(invalid)?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut prefix = std::ffi::OsString::from(".");
    prefix.push(stem);
    prefix.push(".tmp-");
    let suffix = path
        .extension()
        .map(|e| {
            let mut s = std::ffi::OsString::from(".");
            s.push(e);
            s
        })
        .unwrap_or_default();
    let tmp = tempfile::Builder::new()
        .prefix(&prefix)
        .suffix(&suffix)
        .tempfile_in(dir)
        .map_err(|e| IoError::os(path, "create temporary file for", e))?;
    produce(tmp.path())?;
    // A named temporary file is created private (0600); the output is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(tmp.path(), fs::Permissions::from_mode(0o644))
            .map_err(|e| IoError::os(tmp.path(), "set permissions of", e))?;
    }
    tmp.persist(path)
        .map_err(|e| IoError::os(path, "rename temporary file onto", e.error))?;
    // Best effort: persist the rename itself (not supported on every platform).
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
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
    fn temp_paths_are_unique_hidden_and_beside_the_target() {
        let dir = test_dir("atomic_names");
        let p = dir.join("run.mcap");
        let mut seen = Vec::new();
        for _ in 0..2 {
            with_temp_path(&p, |tmp| {
                let name = tmp.file_name().unwrap().to_str().unwrap().to_string();
                assert!(
                    name.starts_with(".run.tmp-") && name.ends_with(".mcap"),
                    "{name}"
                );
                assert_eq!(tmp.parent(), p.parent());
                seen.push(name);
                fs::write(tmp, b"x").map_err(|e| IoError::os(tmp, "write", e))
            })
            .unwrap();
        }
        assert_ne!(seen[0], seen[1]);
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o644, "{mode:o}");
        }
    }
}
