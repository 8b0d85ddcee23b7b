//! The fast transfer-function lookup: the rescaled transfer function sampled into a dense table
//! over its value range and interpolated linearly, branch-free.
//!
//! The table differs from the exact piecewise-linear function only inside the one table cell
//! around each control point, by at most the kink's change of slope times a quarter of a table
//! cell (1/4096 of the range); tests hold the image to the reference within 1/255. Empty-space
//! skipping asks the table (not the exact function) which value ranges are transparent, so
//! skipping is exact for the fast path.

use crate::color::Rgb;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx2;
use crate::simd::Isa;
use crate::volume::RescaledTransfer;
use glam::Vec4;

/// Entries of the table (32 bytes each with their differences: 128 KiB per volume).
pub const TABLE_SIZE: usize = 4096;

/// The index of the transparent entry after the table, read for non-finite values.
const TRANSPARENT: usize = TABLE_SIZE;

/// Colour and per-step opacity at equally spaced values.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferTable {
    /// Entry `i` and its difference to entry `i + 1` (zero for the last), side by side: a
    /// lookup is `e + d * f`, the same float operations as `e + (next - e) * f`, from one
    /// 32-byte pair. One more, all zero, at [`TRANSPARENT`]: what a NaN or infinite value
    /// reads (a sample that is not a number is no material).
    entries: Vec<[Vec4; 2]>,
    first: f32,
    scale: f32,
    last_index: f32,
    /// `visible_before[i]`: how many of the entries before `i` have a non-zero opacity, so
    /// "is a value range transparent?" costs two lookups.
    visible_before: Vec<u32>,
}

impl TransferTable {
    /// The table of `transfer` over its control points' value range.
    #[must_use]
    pub fn new(transfer: &RescaledTransfer) -> Self {
        let (first, last) = transfer.value_range();
        let span = if last > first { last - first } else { 1.0 };
        let scale = (TABLE_SIZE - 1) as f32 / span;
        // The span of points at -2e38 and 2e38 overflows f32 (its scale does not): then the
        // scale and the entries' values are taken in f64.
        let wide = (!span.is_finite())
            .then(|| (TABLE_SIZE - 1) as f64 / (f64::from(last) - f64::from(first)));
        let scale = wide.map_or(scale, |s| s as f32);
        let value_at = |i: usize| match wide {
            None => first + i as f32 / scale,
            Some(s) => (f64::from(first) + i as f64 / s) as f32,
        };
        let values = (0..TABLE_SIZE)
            .map(|i| {
                let (c, a) = transfer.lookup(value_at(i));
                Vec4::new(c.x, c.y, c.z, a)
            })
            .collect::<Vec<Vec4>>();
        let mut visible_before = Vec::with_capacity(TABLE_SIZE + 1);
        let mut count = 0u32;
        visible_before.push(0);
        for e in &values {
            count += u32::from(e.w != 0.0);
            visible_before.push(count);
        }
        let entries = (0..TABLE_SIZE)
            .map(|i| {
                let next = values.get(i + 1).copied().unwrap_or(values[i]);
                [values[i], next - values[i]]
            })
            .chain([[Vec4::ZERO; 2]])
            .collect();
        TransferTable {
            entries,
            first,
            scale,
            last_index: (TABLE_SIZE - 1) as f32,
            visible_before,
        }
    }

    /// Continuous table position of `value`, clamped to the table (NaN maps to 0).
    #[inline(always)]
    fn position(&self, value: f32) -> f32 {
        let x = (value - self.first) * self.scale;
        // `max` first: NaN > 0 is false, so NaN becomes 0.
        (if x > 0.0 { x } else { 0.0 }).min(self.last_index)
    }

    /// Colour and per-step opacity at `value`; none (transparent) at a NaN or infinite value.
    #[must_use]
    #[inline(always)]
    pub fn lookup(&self, value: f32) -> (Rgb, f32) {
        let x = self.position(value);
        // SAFETY: x is finite and in [0, TABLE_SIZE - 1]; i32 converts in vector lanes, and the
        // fraction is taken from the i32 too (a usize-to-f32 conversion costs a branch).
        let index = unsafe { x.to_int_unchecked::<i32>() }.min(TABLE_SIZE as i32 - 2);
        let (i, f) = if value.is_finite() {
            (index as usize, x - index as f32)
        } else {
            (TRANSPARENT, 0.0)
        };
        // SAFETY: i <= TABLE_SIZE - 2, or TRANSPARENT, both < entries.len().
        let [a, d] = unsafe { *self.entries.get_unchecked(i) };
        let e = a + d * f;
        (Rgb::new(e.x, e.y, e.z), e.w)
    }

    /// [`TransferTable::lookup`] for 8 values at once, as `(colour[channel][lane], alpha[lane])`;
    /// with the AVX2 token, by [`TransferTable::lookup_lanes_avx2`] (the same bits).
    #[must_use]
    #[inline(always)]
    pub(crate) fn lookup_lanes<I: Isa>(
        &self,
        isa: I,
        values: &[f32; 8],
    ) -> ([[f32; 8]; 3], [f32; 8]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            // SAFETY: the token proves AVX2, the function's feature.
            return unsafe { self.lookup_lanes_avx2(avx, values) };
        }
        let _ = isa;
        let mut color = [[0.0f32; 8]; 3];
        let mut alpha = [0.0f32; 8];
        for i in 0..8 {
            let (c, a) = self.lookup(values[i]);
            (color[0][i], color[1][i], color[2][i], alpha[i]) = (c.x, c.y, c.z, a);
        }
        (color, alpha)
    }

    /// [`TransferTable::lookup_lanes`] in explicit AVX2 code: positions and indices 8-wide,
    /// lanes `i` and `i + 4` sharing a register (their entries and differences loaded into its
    /// halves, `e + d * f` on both), and a transpose into channel rows. Same formula, no fused
    /// operations, so the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[must_use]
    #[inline]
    fn lookup_lanes_avx2(&self, _: Avx2, values: &[f32; 8]) -> ([[f32; 8]; 3], [f32; 8]) {
        use std::arch::x86_64::*;
        // SAFETY: loads and stores cover exactly [f32; 8] / [i32; 8] arrays or one entry pair;
        // every index is clamped to [0, TABLE_SIZE - 2] or is TRANSPARENT, all entries.
        unsafe {
            let v = _mm256_loadu_ps(values.as_ptr());
            let x = _mm256_mul_ps(
                _mm256_sub_ps(v, _mm256_set1_ps(self.first)),
                _mm256_set1_ps(self.scale),
            );
            // max(x, 0) returns its second operand for NaN, like `position`.
            let x = _mm256_min_ps(
                _mm256_max_ps(x, _mm256_setzero_ps()),
                _mm256_set1_ps(self.last_index),
            );
            let index = _mm256_min_epi32(
                _mm256_cvttps_epi32(x),
                _mm256_set1_epi32(TABLE_SIZE as i32 - 2),
            );
            let f = _mm256_sub_ps(x, _mm256_cvtepi32_ps(index));
            // Non-finite lanes read the transparent entry with no fraction: `v - v` is 0 for a
            // finite `v` and NaN otherwise, which ordered equality rejects.
            let finite = _mm256_cmp_ps::<_CMP_EQ_OQ>(_mm256_sub_ps(v, v), _mm256_setzero_ps());
            let index = _mm256_blendv_epi8(
                _mm256_set1_epi32(TRANSPARENT as i32),
                index,
                _mm256_castps_si256(finite),
            );
            let f = _mm256_and_ps(f, finite);
            // Byte offsets of the entry pairs (32 bytes each), as unsigned 32-bit lanes: the
            // index is at most TABLE_SIZE, so the shift cannot overflow and each lane
            // widens to an address by a plain 32-bit move. They are read back from memory
            // (volatile, so the compiler does not turn the reads into lane extracts, which
            // compete with the shuffles below for one port).
            let mut byte = [0u32; 8];
            _mm256_storeu_si256(byte.as_mut_ptr().cast(), _mm256_slli_epi32::<5>(index));
            let base = self.entries.as_ptr().cast::<u8>();
            let entry = |lane: usize| {
                base.add(std::ptr::read_volatile(&byte[lane]) as usize)
                    .cast::<f32>()
            };
            // Lanes `lo` and `lo + 4` in the two halves of one register: both entries, both
            // differences, and each lane's fraction in its half; then `e + d * f` on both.
            let pair = |lo: usize| {
                let (e0, e1) = (entry(lo), entry(lo + 4));
                let e = _mm256_loadu2_m128(e1, e0);
                let d = _mm256_loadu2_m128(e1.add(4), e0.add(4));
                let lo = lo as i32;
                let spread = _mm256_setr_epi32(lo, lo, lo, lo, lo + 4, lo + 4, lo + 4, lo + 4);
                let fr = _mm256_permutevar8x32_ps(f, spread);
                _mm256_add_ps(e, _mm256_mul_ps(d, fr))
            };
            let (t0, t1, t2, t3) = (pair(0), pair(1), pair(2), pair(3));
            let (u0, u1) = (_mm256_unpacklo_ps(t0, t1), _mm256_unpackhi_ps(t0, t1));
            let (u2, u3) = (_mm256_unpacklo_ps(t2, t3), _mm256_unpackhi_ps(t2, t3));
            let mut color = [[0.0f32; 8]; 3];
            let mut alpha = [0.0f32; 8];
            _mm256_storeu_ps(color[0].as_mut_ptr(), _mm256_shuffle_ps::<0x44>(u0, u2));
            _mm256_storeu_ps(color[1].as_mut_ptr(), _mm256_shuffle_ps::<0xEE>(u0, u2));
            _mm256_storeu_ps(color[2].as_mut_ptr(), _mm256_shuffle_ps::<0x44>(u1, u3));
            _mm256_storeu_ps(alpha.as_mut_ptr(), _mm256_shuffle_ps::<0xEE>(u1, u3));
            (color, alpha)
        }
    }

    /// The largest opacity [`TransferTable::lookup`] can return for a value in `[lo, hi]`: the
    /// maximum over the entries of the table cells the range touches.
    #[must_use]
    pub fn max_alpha(&self, lo: f32, hi: f32) -> f32 {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return 0.0; // an empty range (or NaN ends) holds no value
        }
        let (i0, i1) = self.entries_touched(lo, hi);
        self.entries[i0..=i1]
            .iter()
            .map(|e| e[0].w)
            .fold(0.0, f32::max)
    }

    /// True when [`TransferTable::lookup`] gives zero opacity for every value in `[lo, hi]`:
    /// the same entries as [`TransferTable::max_alpha`], counted in constant time.
    #[inline(always)]
    pub fn is_transparent(&self, lo: f32, hi: f32) -> bool {
        let (i0, i1) = self.entries_touched(lo, hi);
        self.entries_transparent(i0 as u32, i1 as u32)
    }

    /// True when [`TransferTable::lookup`] gives a non-zero opacity for every value in
    /// `[lo, hi]`: every entry it can read is visible.
    #[must_use]
    pub fn all_visible(&self, lo: f32, hi: f32) -> bool {
        let (i0, i1) = self.entries_touched(lo, hi);
        (self.visible_before[i1 + 1] - self.visible_before[i0]) as usize == i1 - i0 + 1
    }

    /// [`TransferTable::is_transparent`] for many ranges `[lo[i], hi[i]]` at once, into
    /// `out[i]`: the entry bounds of a chunk first (positions vectorize), then the lookups.
    pub fn transparent_ranges(&self, lo: &[f32], hi: &[f32], out: &mut [bool]) {
        const CHUNK: usize = 64;
        let n = out.len().min(lo.len()).min(hi.len());
        let mut bounds = [(0u32, 0u32); CHUNK];
        for start in (0..n).step_by(CHUNK) {
            let len = CHUNK.min(n - start);
            for (j, b) in bounds[..len].iter_mut().enumerate() {
                let last = self.last_entry(hi[start + j]);
                *b = (self.first_entry(lo[start + j]).min(last), last);
            }
            for (j, &(first, last)) in bounds[..len].iter().enumerate() {
                out[start + j] = self.entries_transparent(first, last);
            }
        }
    }

    /// The first table entry a lookup of a value at or above `lo` can read. Positions are
    /// finite and in [0, TABLE_SIZE - 1], so truncation is the floor (no libm call: the
    /// occupancy build asks this for every cell).
    #[inline]
    pub(crate) fn first_entry(&self, lo: f32) -> u32 {
        self.position(lo) as u32
    }

    /// The last table entry a lookup of a value at or below `hi` can read: the ceiling of the
    /// position, one more than its truncation unless it is whole.
    #[inline]
    pub(crate) fn last_entry(&self, hi: f32) -> u32 {
        let x = self.position(hi);
        let f = x as u32;
        (f + u32::from((f as f32) < x)).min(TABLE_SIZE as u32 - 1)
    }

    /// True when no entry in `first..=last` has a non-zero opacity (`first <= last`).
    #[inline(always)]
    pub(crate) fn entries_transparent(&self, first: u32, last: u32) -> bool {
        self.visible_before[last as usize + 1] == self.visible_before[first as usize]
    }

    /// The first and last table entries a lookup of a value in `[lo, hi]` can read.
    #[inline]
    fn entries_touched(&self, lo: f32, hi: f32) -> (usize, usize) {
        let last = self.last_entry(hi);
        (self.first_entry(lo).min(last) as usize, last as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::{Avx2, Portable};
    use crate::volume::classify::transfer::white_transfer;

    #[test]
    fn transparency_query_agrees_with_max_alpha() {
        let tf = white_transfer(&[
            (0.0, 0.0),
            (40.0, 0.0),
            (50.0, 2.0),
            (60.0, 0.0),
            (90.0, 0.0),
            (100.0, 1.0),
        ])
        .rescale(0.5);
        let table = TransferTable::new(&tf);
        let mut checked = [0, 0];
        for i in 0..2000 {
            let lo = (i as f32 * 0.618).fract() * 120.0 - 10.0;
            let hi = lo + (i as f32 * 0.377).fract() * 30.0;
            let transparent = table.is_transparent(lo, hi);
            assert_eq!(transparent, table.max_alpha(lo, hi) == 0.0, "[{lo}, {hi}]");
            let mut row = [false];
            table.transparent_ranges(&[lo], &[hi], &mut row);
            assert_eq!(row[0], transparent);
            checked[usize::from(transparent)] += 1;
        }
        assert!(checked[0] > 100 && checked[1] > 100, "{checked:?}");
    }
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
        let values = [-3.0, 0.0, 55.5, 119.9, 120.0, f32::NAN, 254.99, 1e6];
        let lanes = table.lookup_lanes(Portable, &values);
        for (i, &v) in values.iter().enumerate() {
            let (c, a) = table.lookup(v);
            assert_eq!(
                (lanes.0[0][i], lanes.0[1][i], lanes.0[2][i], lanes.1[i]),
                (c.x, c.y, c.z, a),
                "lane {i}"
            );
        }
        if let Some(avx) = Avx2::detect() {
            assert_eq!(table.lookup_lanes(avx, &values), lanes);
        }
    }
}
