//! Checkpoint files: the whole state of a run at a safe point, written into its run directory
//! as `checkpoint.bin` so that `hotfrac resume DIR` can continue it.
//!
//! # Layout (format version [`FORMAT_VERSION`])
//! | bytes | content |
//! |---|---|
//! | 8 | the magic `HOTFRACK` |
//! | 4 | format version, u32 little endian |
//! | 8 | payload length n, u64 little endian |
//! | n | payload: the state in postcard's wire format (serde) |
//! | 8 | FNV-1a hash of the payload, u64 little endian |
//!
//! The payload is whatever serde type the caller gives (the coupler's checkpoint: scenario,
//! schedule lines, executor position, scene state); this module knows no physics. Postcard
//! (rather than JSON or RON) because the state is mostly long `f64` arrays, which it stores
//! as their 8 raw bytes (exact, no text round trip) while its integers are varints, and its
//! wire format is specified and stable across its 1.x releases. The version is bumped
//! whenever a serialized state type changes: a file of another version is refused with a
//! message saying both versions, never misread. The hash catches a truncated or damaged file.

use crate::{atomic::write_atomic, IoError};
use serde::{de::DeserializeOwned, Serialize};
use std::path::{Path, PathBuf};

/// The file name of a run directory's checkpoint.
pub const FILE_NAME: &str = "checkpoint.bin";

/// The first 8 bytes of every checkpoint file.
pub const MAGIC: &[u8; 8] = b"HOTFRACK";

/// The version of the checkpoint format and of the state types it holds, written into every
/// file. Bump it when a serialized type of the coupler, mechanics, heat or hydraulics changes.
pub const FORMAT_VERSION: u32 = 1;

const HEADER: usize = 8 + 4 + 8;

fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100_0000_01b3);
    }
    h
}

fn format_err(path: &Path, message: String) -> IoError {
    IoError::Format {
        path: path.to_path_buf(),
        message,
    }
}

/// Encode `state` as a checkpoint of [`FORMAT_VERSION`] (the bytes of a checkpoint file).
pub fn encode<T: Serialize>(state: &T) -> Result<Vec<u8>, IoError> {
    encode_version(state, FORMAT_VERSION)
}

/// [`encode`] with another version number (tests of the refusal of other versions).
pub fn encode_version<T: Serialize>(state: &T, version: u32) -> Result<Vec<u8>, IoError> {
    let mut out = Vec::with_capacity(1 << 16);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&version.to_le_bytes());
    out.extend_from_slice(&0u64.to_le_bytes());
    let out = postcard::to_extend(state, out).map_err(|e| {
        format_err(
            Path::new(FILE_NAME),
            format!("cannot encode the state: {e}"),
        )
    })?;
    let mut out = out;
    let n = (out.len() - HEADER) as u64;
    out[12..HEADER].copy_from_slice(&n.to_le_bytes());
    let h = fnv(&out[HEADER..]);
    out.extend_from_slice(&h.to_le_bytes());
    Ok(out)
}

/// Decode the bytes of a checkpoint file (`path` names it in errors). Refuses a file that is
/// not a checkpoint, one of another format version, and a truncated or damaged one.
pub fn decode<T: DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T, IoError> {
    if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
        return Err(format_err(
            path,
            "not a hotfrac checkpoint (it does not start with `HOTFRACK`)".into(),
        ));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
    if version != FORMAT_VERSION {
        return Err(format_err(
            path,
            format!(
                "checkpoint format version {version}, but this hotfrac reads version \
                 {FORMAT_VERSION} only: resume it with the hotfrac that wrote it, or run the \
                 scenario again"
            ),
        ));
    }
    let n = u64::from_le_bytes(bytes[12..HEADER].try_into().expect("8 bytes"));
    let len = bytes.len() - HEADER - 8;
    if n != len as u64 {
        return Err(format_err(
            path,
            format!("truncated or damaged checkpoint: {len} payload bytes, the header says {n}"),
        ));
    }
    let payload = &bytes[HEADER..HEADER + len];
    let h = u64::from_le_bytes(bytes[HEADER + len..].try_into().expect("8 bytes"));
    if fnv(payload) != h {
        return Err(format_err(
            path,
            "damaged checkpoint: its payload does not match its hash".into(),
        ));
    }
    postcard::from_bytes(payload).map_err(|e| {
        format_err(
            path,
            format!(
                "the checkpoint's state does not decode ({e}); was it written by another build?"
            ),
        )
    })
}

/// The checkpoint path of the run directory `dir`.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

/// Write `state` as the checkpoint of the run directory `dir` (created if needed),
/// atomically: an interrupted write leaves the previous checkpoint. Returns the path and the
/// number of bytes written.
pub fn write<T: Serialize>(dir: &Path, state: &T) -> Result<(PathBuf, usize), IoError> {
    std::fs::create_dir_all(dir).map_err(|e| IoError::os(dir, "create directory", e))?;
    let path = path_in(dir);
    let bytes = encode(state).map_err(|e| match e {
        IoError::Format { message, .. } => format_err(&path, message),
        e => e,
    })?;
    write_atomic(&path, &bytes)?;
    Ok((path, bytes.len()))
}

/// Read the checkpoint of the run directory `dir` (or the checkpoint file `dir` itself).
pub fn read<T: DeserializeOwned>(dir: &Path) -> Result<T, IoError> {
    let path = if dir.is_dir() {
        path_in(dir)
    } else {
        dir.to_path_buf()
    };
    let bytes = std::fs::read(&path).map_err(|e| IoError::os(&path, "read checkpoint", e))?;
    decode(&bytes, &path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize, serde::Deserialize, Debug, PartialEq)]
    struct S {
        a: Vec<f64>,
        b: Option<String>,
        c: [u64; 3],
    }

    fn sample() -> S {
        S {
            a: vec![0.1 + 0.2, f64::MIN_POSITIVE / 4.0, -0.0, 1e300],
            b: Some("x".into()),
            c: [1, u64::MAX, 0],
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let bytes = encode(&sample()).unwrap();
        let back: S = decode(&bytes, Path::new("x")).unwrap();
        assert_eq!(back, sample());
        for (x, y) in back.a.iter().zip(&sample().a) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
    }

    #[test]
    fn another_version_is_refused_with_both_versions() {
        let bytes = encode_version(&sample(), FORMAT_VERSION + 1).unwrap();
        let e = decode::<S>(&bytes, Path::new("run/checkpoint.bin"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("run/checkpoint.bin"), "{e}");
        assert!(
            e.contains(&format!("version {}", FORMAT_VERSION + 1))
                && e.contains(&format!("reads version {FORMAT_VERSION} only")),
            "{e}"
        );
    }

    #[test]
    fn truncated_damaged_and_foreign_files_are_refused() {
        let bytes = encode(&sample()).unwrap();
        let e = decode::<S>(&bytes[..bytes.len() - 3], Path::new("c"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
        let mut bad = bytes.clone();
        bad[HEADER + 2] ^= 1;
        let e = decode::<S>(&bad, Path::new("c")).unwrap_err().to_string();
        assert!(e.contains("hash"), "{e}");
        let e = decode::<S>(b"{\"json\": true}........", Path::new("c"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a hotfrac checkpoint"), "{e}");
    }
}
