//! The fast transfer-function lookup: the rescaled transfer function sampled into a dense table
//! over its value range and interpolated linearly, branch-free.
//!
//! The table differs from the exact piecewise-linear function only inside the one table cell
//! around each control point, by at most the kink's change of slope times a quarter of a table
//! cell (1/4096 of the range); tests hold the image to the reference within 1/255. Empty-space
//! skipping asks the table (not the exact function) which value ranges are transparent, so
//! skipping is exact for the fast path.

use super::RescaledTransfer;
use crate::color::Rgb;
use glam::Vec4;

/// Entries of the table.
pub const TABLE_SIZE: usize = 4096;

/// Colour and per-step opacity at equally spaced values.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferTable {
    entries: Vec<Vec4>,
    first: f32,
    scale: f32,
    last_index: f32,
}

impl TransferTable {
    /// The table of `transfer` over its control points' value range.
    #[must_use]
    pub fn new(transfer: &RescaledTransfer) -> Self {
        let (first, last) = transfer.value_range();
        let span = if last > first { last - first } else { 1.0 };
        let scale = (TABLE_SIZE - 1) as f32 / span;
        let entries = (0..TABLE_SIZE)
            .map(|i| {
                let (c, a) = transfer.lookup(first + i as f32 / scale);
                Vec4::new(c.x, c.y, c.z, a)
            })
            .collect();
        TransferTable {
            entries,
            first,
            scale,
            last_index: (TABLE_SIZE - 1) as f32,
        }
    }

    /// Continuous table position of `value`, clamped to the table (NaN maps to 0).
    #[inline(always)]
    fn position(&self, value: f32) -> f32 {
        let x = (value - self.first) * self.scale;
        // `max` first: NaN > 0 is false, so NaN becomes 0.
        (if x > 0.0 { x } else { 0.0 }).min(self.last_index)
    }

    /// Colour and per-step opacity at `value`.
    #[must_use]
    #[inline(always)]
    pub fn lookup(&self, value: f32) -> (Rgb, f32) {
        let x = self.position(value);
        // SAFETY: x is finite and in [0, TABLE_SIZE - 1]; i32 converts in vector lanes, and the
        // fraction is taken from the i32 too (a usize-to-f32 conversion costs a branch).
        let index = unsafe { x.to_int_unchecked::<i32>() }.min(TABLE_SIZE as i32 - 2);
        let f = x - index as f32;
        let i = index as usize;
        // SAFETY: i + 1 <= TABLE_SIZE - 1 < entries.len().
        let (a, b) = unsafe {
            (
                *self.entries.get_unchecked(i),
                *self.entries.get_unchecked(i + 1),
            )
        };
        let e = a + (b - a) * f;
        (Rgb::new(e.x, e.y, e.z), e.w)
    }

    /// The largest opacity [`TransferTable::lookup`] can return for a value in `[lo, hi]`: the
    /// maximum over the entries of the table cells the range touches.
    #[must_use]
    pub fn max_alpha(&self, lo: f32, hi: f32) -> f32 {
        let i0 = self.position(lo).floor() as usize;
        let i1 = (self.position(hi).ceil() as usize).min(TABLE_SIZE - 1);
        self.entries[i0.min(i1)..=i1]
            .iter()
            .map(|e| e.w)
            .fold(0.0, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{ControlPoint, TransferFunction};

    #[test]
    fn table_matches_the_exact_lookup_closely_and_zero_stays_zero() {
        let p = |value, c: f32, attenuation| ControlPoint {
            value,
            color: Rgb::splat(c),
            attenuation,
        };
        let tf = TransferFunction::new(vec![
            p(0.0, 0.0, 0.0),
            p(100.0, 0.2, 0.0),
            p(120.0, 1.0, 8.0),
            p(140.0, 0.5, 0.0),
            p(255.0, 1.0, 1.0),
        ])
        .unwrap();
        let exact = tf.rescale(0.5);
        let table = TransferTable::new(&exact);
        for k in 0..3000 {
            let v = k as f32 * 0.09 - 5.0;
            let ((c0, a0), (c1, a1)) = (exact.lookup(v), table.lookup(v));
            assert!(
                (a0 - a1).abs() < 2e-3 && (c0 - c1).abs().max_element() < 2e-3,
                "{v}: {a0} {a1}"
            );
        }
        assert_eq!(table.max_alpha(0.0, 99.0), 0.0);
        assert_eq!(table.lookup(50.0).1, 0.0);
        assert!(table.max_alpha(0.0, 101.0) > 0.0);
        assert_eq!(table.lookup(f32::NAN), table.lookup(-1.0));
        assert_eq!(table.lookup(1e9), exact.lookup(1e9));
    }
}
