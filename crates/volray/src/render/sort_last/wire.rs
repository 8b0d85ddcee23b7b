//! Values on the wire between ranks: `f32`s as little-endian bytes.

use crate::error::{Error, Result};

/// `values` as little-endian bytes.
pub(crate) fn to_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The `expected` values in `bytes`; an error naming `what` when there are not exactly that
/// many.
pub(crate) fn from_bytes(bytes: &[u8], expected: usize, what: &str) -> Result<Vec<f32>> {
    if bytes.len() != expected * 4 {
        return Err(Error::Invalid(format!(
            "{} bytes of {what} received; {} were expected",
            bytes.len(),
            expected * 4
        )));
    }
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}
