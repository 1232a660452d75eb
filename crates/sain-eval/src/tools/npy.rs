//! A minimal reader and writer of NumPy's `.npy` format (version 1.0 and 2.0 headers, C
//! order), enough for images and grids.

use std::fs;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::store::bounded_file::{read_bounded_bytes, BoundedReadError};

/// The largest depth `.npy` read, bytes (a 4096 x 4096 float32 image is 64 MiB).
pub const MAX_NPY_BYTES: u64 = 80 << 20;

/// Errors of `.npy` files.
#[derive(Debug, Error)]
pub enum NpyError {
    /// The bytes are not an array this module reads or writes.
    #[error("{message}")]
    Malformed {
        /// What is wrong.
        message: String,
    },
    /// A file's content is not an array this module reads.
    #[error("in {path}: {message}")]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An array to be written does not fit its shape.
    #[error("encoding {path}: {message}")]
    Encoding {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The file could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file could not be read.
    #[error(transparent)]
    Read(#[from] BoundedReadError),
}

fn malformed(message: impl Into<String>) -> NpyError {
    NpyError::Malformed {
        message: message.into(),
    }
}

/// Element types this module writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dtype {
    /// 32-bit float, little-endian (`<f4`).
    F32,
    /// 8-bit unsigned (`|u1`).
    U8,
    /// 32-bit unsigned, little-endian (`<u4`).
    U32,
}

impl Dtype {
    fn descr(self) -> &'static str {
        match self {
            Dtype::F32 => "<f4",
            Dtype::U8 => "|u1",
            Dtype::U32 => "<u4",
        }
    }

    fn size(self) -> usize {
        match self {
            Dtype::F32 | Dtype::U32 => 4,
            Dtype::U8 => 1,
        }
    }
}

/// Little-endian bytes of f32 values.
pub fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The full file content of an array (raw little-endian `data`).
pub fn encode(shape: &[usize], dtype: Dtype, data: &[u8]) -> Result<Vec<u8>, NpyError> {
    let count: usize = shape.iter().product();
    if count * dtype.size() != data.len() {
        return Err(malformed(format!(
            "{} bytes do not make a {:?} array of shape {shape:?}",
            data.len(),
            dtype
        )));
    }
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}",
        dtype.descr(),
        shape_text
    );
    // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    Ok(out)
}

/// Writes an array to `path`.
pub fn write(path: &Path, shape: &[usize], dtype: Dtype, data: &[u8]) -> Result<(), NpyError> {
    let bytes = encode(shape, dtype, data).map_err(|e| NpyError::Encoding {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    fs::write(path, bytes).map_err(|source| NpyError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses `(descr, fortran_order, shape, data offset)` from a file's bytes.
fn parse_header(bytes: &[u8]) -> Result<(String, bool, Vec<usize>, usize), NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(malformed("not a .npy file (bad magic)"));
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        v => return Err(malformed(format!("unsupported .npy version {v}"))),
    };
    let header = bytes
        .get(start..start + len)
        .ok_or_else(|| malformed("truncated .npy header"))?;
    let header = std::str::from_utf8(header)
        .map_err(|e| malformed(format!(".npy header is not text: {e}")))?;
    let field = |key: &str| -> Result<&str, NpyError> {
        let at = header
            .find(&format!("'{key}'"))
            .ok_or_else(|| malformed(format!(".npy header lacks '{key}'")))?;
        let rest = &header[at + key.len() + 2..];
        let colon = rest
            .find(':')
            .ok_or_else(|| malformed("malformed .npy header"))?;
        Ok(rest[colon + 1..].trim_start())
    };
    let descr_text = field("descr")?;
    let descr = descr_text
        .trim_start_matches('\'')
        .split('\'')
        .next()
        .unwrap_or("")
        .to_string();
    let fortran = field("fortran_order")?.starts_with("True");
    let shape_text = field("shape")?;
    let close = shape_text
        .find(')')
        .ok_or_else(|| malformed("malformed .npy shape"))?;
    let mut shape = Vec::new();
    let dims = shape_text
        .get(1..close)
        .ok_or_else(|| malformed("malformed .npy shape"))?;
    for part in dims.split(',') {
        let p = part.trim();
        if !p.is_empty() {
            shape.push(
                p.parse::<usize>()
                    .map_err(|e| malformed(format!("bad .npy dimension {p:?}: {e}")))?,
            );
        }
    }
    Ok((descr, fortran, shape, start + len))
}

/// Reads a float32 array (`<f4`, C order); returns its shape and values.
pub fn read_f32(path: &Path) -> Result<(Vec<usize>, Vec<f32>), NpyError> {
    let bytes = read_bounded_bytes(path, MAX_NPY_BYTES, "MAX_NPY_BYTES")?;
    decode_f32(&bytes).map_err(|e| NpyError::InFile {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Decodes a float32 array from a file's bytes.
pub fn decode_f32(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f32>), NpyError> {
    let (descr, fortran, shape, offset) = parse_header(bytes)?;
    if descr != "<f4" {
        return Err(malformed(format!(
            "dtype is {descr:?}, expected '<f4' (float32, little-endian)"
        )));
    }
    if fortran {
        return Err(malformed("array is in Fortran order; save it with C order"));
    }
    let count: usize = shape.iter().product();
    let data = bytes.get(offset..).unwrap_or(&[]);
    if data.len() != count * 4 {
        return Err(malformed(format!(
            "holds {} data bytes, shape {shape:?} needs {}",
            data.len(),
            count * 4
        )));
    }
    let values = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Ok((shape, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_round_trips_and_is_aligned() {
        let values = [1.0f32, -2.5, 3.25, 0.0, 10.0, 7.5];
        let bytes = encode(&[2, 3], Dtype::F32, &f32_bytes(&values)).unwrap();
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        assert_eq!(bytes[10 + header_len - 1], b'\n');
        let (shape, back) = decode_f32(&bytes).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(back, values);
        // Wrong dtype and truncation are reported.
        let u8s = encode(&[2], Dtype::U8, &[1, 2]).unwrap();
        assert!(decode_f32(&u8s).unwrap_err().to_string().contains("<f4"));
        assert!(decode_f32(&bytes[..bytes.len() - 1]).is_err());
        assert!(encode(&[2, 2], Dtype::F32, &[0; 4]).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_depth_file_linked_to_dev_zero_fails_fast_naming_the_bound() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("depth.npy");
        std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
        let error = read_f32(&path).unwrap_err().to_string();
        assert!(error.contains("MAX_NPY_BYTES"), "{error}");
    }
}
