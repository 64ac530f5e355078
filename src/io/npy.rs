//! A minimal NumPy `.npy` (format 1.0) writer for C-order float32 and uint8
//! arrays, the formats `--fields-out` promises.
//!
//! Written by hand on purpose: the format is a magic string, a Python-literal
//! header and raw little-endian data, which is less code than adapting a
//! general crate's array types. Only writing is supported.

use std::io::{self, Write};
use std::path::Path;

/// Element types that can be written.
pub trait NpyElement: Copy {
    /// NumPy dtype descriptor.
    const DESCR: &'static str;
    /// Appends the little-endian bytes of `self`.
    fn put(self, out: &mut Vec<u8>);
}

impl NpyElement for f32 {
    const DESCR: &'static str = "<f4";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl NpyElement for u8 {
    const DESCR: &'static str = "|u1";
    fn put(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

/// Encodes `data` with `shape` as a complete `.npy` byte string.
///
/// ```
/// let bytes = marcopolo::io::npy::encode(&[1.0f32, 2.0], &[2]).unwrap();
/// assert!(bytes.starts_with(b"\x93NUMPY\x01\x00"));
/// assert_eq!(bytes.len() % 64, 8 % 64); // 64-byte aligned header + 8 data bytes
/// ```
pub fn encode<T: NpyElement>(data: &[T], shape: &[usize]) -> io::Result<Vec<u8>> {
    let expected: usize = shape.iter().product();
    if expected != data.len() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "shape {shape:?} holds {expected} elements, data has {}",
                data.len()
            ),
        ));
    }
    let dims = match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': {dims}, }}",
        T::DESCR
    );
    // Magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * 4);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for &x in data {
        x.put(&mut out);
    }
    Ok(out)
}

/// Writes `data` with `shape` to `path`.
pub fn write<T: NpyElement>(path: &Path, data: &[T], shape: &[usize]) -> io::Result<()> {
    let bytes = encode(data, shape)?;
    let mut f = std::fs::File::create(path)?;
    f.write_all(&bytes)?;
    f.flush()
}
