//! Reading input files of bounded size: a file is never buffered past its bound, so that a
//! link to `/dev/zero` fails fast instead of filling memory.

use std::io::Read as _;
use std::path::{Path, PathBuf};

use thiserror::Error;

/// Why a bounded file could not be read; each names the file.
#[derive(Debug, Error)]
pub enum BoundedReadError {
    /// The file could not be opened.
    #[error("cannot open {path}: {source}")]
    Open {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file holds more than its bound.
    #[error("{path} is larger than {max_bytes} bytes ({setting})")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The bound, bytes.
        max_bytes: u64,
        /// The name of the bound.
        setting: String,
    },
    /// The file is not UTF-8 text.
    #[error("{path}:{line}: not UTF-8 text")]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The line (from 1) holding the first invalid byte.
        line: usize,
    },
}

/// Reads a file of at most `max_bytes` bytes (`setting` names the bound in the error), never
/// buffering more, so that a link to `/dev/zero` fails fast.
pub fn read_bounded_bytes(
    path: &Path,
    max_bytes: u64,
    setting: &str,
) -> Result<Vec<u8>, BoundedReadError> {
    let file = std::fs::File::open(path).map_err(|source| BoundedReadError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|source| BoundedReadError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    if bytes.len() as u64 > max_bytes {
        return Err(BoundedReadError::TooLarge {
            path: path.to_path_buf(),
            max_bytes,
            setting: setting.to_string(),
        });
    }
    Ok(bytes)
}

/// Reads a UTF-8 text file of at most `max_bytes` bytes (`setting` names the bound in the
/// error), never buffering more; a leading byte-order mark is dropped.
pub fn read_bounded_text(
    path: &Path,
    max_bytes: u64,
    setting: &str,
) -> Result<String, BoundedReadError> {
    let bytes = read_bounded_bytes(path, max_bytes, setting)?;
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    String::from_utf8(bytes.to_vec()).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = bytes
            .get(..at)
            .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
            + 1;
        BoundedReadError::NotUtf8 {
            path: path.to_path_buf(),
            line,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bom_is_dropped_and_bad_text_names_its_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.txt");
        std::fs::write(&path, b"\xEF\xBB\xBFhello\n").unwrap();
        assert_eq!(read_bounded_text(&path, 100, "MAX").unwrap(), "hello\n");
        std::fs::write(&path, b"a\n\xE9\n").unwrap();
        let msg = read_bounded_text(&path, 100, "MAX")
            .unwrap_err()
            .to_string();
        assert!(msg.ends_with("t.txt:2: not UTF-8 text"), "{msg}");
        let msg = read_bounded_text(&path, 2, "MAX_T")
            .unwrap_err()
            .to_string();
        assert!(msg.contains("larger than 2 bytes (MAX_T)"), "{msg}");
    }
}
