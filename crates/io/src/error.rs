//! The one error type of `hotfrac-io`: every variant names the file and what failed.

use std::path::{Path, PathBuf};

/// A failure to read or write one of the project's files.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// The operating system refused an operation on the file.
    #[error("could not {action} {}: {source}", path.display())]
    Os {
        /// The file (or directory) concerned.
        path: PathBuf,
        /// What was attempted, e.g. `"create temporary file for"`.
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A JSON document could not be encoded or decoded.
    #[error("invalid JSON in {}: {source}", path.display())]
    Json {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: serde_json::Error,
    },
    /// The MCAP library rejected the file or the data written to it.
    #[error("MCAP error in {}: {source}", path.display())]
    Mcap {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: ::mcap::McapError,
    },
    /// The file was readable but its content is not what the format requires.
    #[error("bad content in {}: {message}", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
        /// What was wrong, e.g. `"line 3 has 2 values, expected 4"`.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("could not draw {}: {message}", path.display())]
    Plot {
        /// The PNG file concerned.
        path: PathBuf,
        /// What went wrong in the drawing backend.
        message: String,
    },
}

impl IoError {
    /// An operating-system error on `path` while doing `action`.
    pub fn os(path: &Path, action: &'static str, source: std::io::Error) -> Self {
        Self::Os {
            path: path.to_path_buf(),
            action,
            source,
        }
    }

    /// A JSON error in `path`.
    pub fn json(path: &Path, source: serde_json::Error) -> Self {
        Self::Json {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An MCAP error in `path`.
    pub fn mcap(path: &Path, source: ::mcap::McapError) -> Self {
        Self::Mcap {
            path: path.to_path_buf(),
            source,
        }
    }

    /// Malformed content in `path`.
    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        Self::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    /// A drawing failure for the figure `path`.
    pub fn plot(path: &Path, message: impl std::fmt::Display) -> Self {
        Self::Plot {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_path_and_the_failure() {
        let e = IoError::format(Path::new("/x/run.csv"), "line 3 is empty");
        assert_eq!(e.to_string(), "bad content in /x/run.csv: line 3 is empty");
        let e = IoError::os(
            Path::new("/x/y.json"),
            "read",
            std::io::Error::new(std::io::ErrorKind::NotFound, "gone"),
        );
        assert_eq!(e.to_string(), "could not read /x/y.json: gone");
    }
}
