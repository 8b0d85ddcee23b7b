//! AVX2 voxel fetches for the narrow integer types (u8, u16, i16) and f32, eight lanes at once:
//! the cell sampler's corner rows and gradient neighbours without single-element inserts per
//! voxel. A cell's x-adjacent voxels form a pair that one 16-, 32- or 64-bit load brings in,
//! eight lanes fill one register (two for f32), and a byte shuffle, a mask and shifts, or a
//! permute splits the pair into two float rows. Integers of these sizes convert to f32
//! exactly, so the values equal the portable fetch's bit for bit (tested in `cell_sampler`).

#![cfg(target_arch = "x86_64")]

use super::LANES;
use std::arch::x86_64::*;

/// A voxel type with AVX2 fetches of eight lanes. Implemented for `u8`, `u16`, `i16` and
/// `f32`.
pub(super) trait NarrowFetch: Copy {
    /// The pairs `(v[o], v[o + 1])` at the eight offsets `o = offset(lane)`, as two float
    /// rows. (A closure rather than an array, so the address arithmetic inlines into the
    /// loads.)
    ///
    /// # Safety
    /// The CPU must support AVX2, and every `offset(i) + 1` must be inside the voxels `base`
    /// points at.
    unsafe fn pairs(base: *const Self, offset: impl Fn(usize) -> usize) -> (__m256, __m256);

    /// The voxels `v[offset(lane)]` of the eight lanes, as floats.
    ///
    /// # Safety
    /// As for [`NarrowFetch::pairs`], with `offset(i)` inside.
    unsafe fn singles(base: *const Self, offset: impl Fn(usize) -> usize) -> __m256;

    /// The voxels `v[offset(lane) - 1]` and `v[offset(lane) + 2]` (an interior cell's
    /// x-neighbours) of the eight lanes, as two float rows, from one load per lane of the run
    /// `v[o - 1 .. o + 3]`.
    ///
    /// # Safety
    /// The CPU must support AVX2, and every run must be inside the voxels.
    unsafe fn run_ends(base: *const Self, offset: impl Fn(usize) -> usize) -> (__m256, __m256);
}

impl NarrowFetch for u8 {
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn pairs(base: *const u8, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let at = |i: usize| base.add(o(i)).cast::<i16>().read_unaligned();
            let v = _mm_setr_epi16(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
            // Low 8 bytes: the first voxel of each pair (x), high 8: the second (x + 1).
            let split = _mm_setr_epi8(0, 2, 4, 6, 8, 10, 12, 14, 1, 3, 5, 7, 9, 11, 13, 15);
            let s = _mm_shuffle_epi8(v, split);
            (
                _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(s)),
                _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128::<8>(s))),
            )
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn singles(base: *const u8, o: impl Fn(usize) -> usize) -> __m256 {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let at = |i: usize| *base.add(o(i)) as i32;
            let v = _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
            _mm256_cvtepi32_ps(v)
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn run_ends(base: *const u8, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            // Four bytes a lane: the first is the neighbour below, the last the one above.
            let at = |i: usize| base.add(o(i) - 1).cast::<i32>().read_unaligned();
            let v = _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
            let first = _mm256_and_si256(v, _mm256_set1_epi32(0xff));
            (
                _mm256_cvtepi32_ps(first),
                _mm256_cvtepi32_ps(_mm256_srli_epi32::<24>(v)),
            )
        }
    }
}

/// The low 16 bits of each 32-bit lane, sign-extended (`SIGNED`) or zero-extended.
///
/// # Safety
/// The CPU must support AVX2 (inlined into AVX2 code).
#[inline(always)]
unsafe fn low_half<const SIGNED: bool>(v: __m256i) -> __m256i {
    // SAFETY: the caller guarantees AVX2.
    unsafe {
        if SIGNED {
            _mm256_srai_epi32::<16>(_mm256_slli_epi32::<16>(v))
        } else {
            _mm256_and_si256(v, _mm256_set1_epi32(0xffff))
        }
    }
}

/// The high 16 bits of each 32-bit lane, sign-extended (`SIGNED`) or zero-extended.
///
/// # Safety
/// The CPU must support AVX2 (inlined into AVX2 code).
#[inline(always)]
unsafe fn high_half<const SIGNED: bool>(v: __m256i) -> __m256i {
    // SAFETY: the caller guarantees AVX2.
    unsafe {
        if SIGNED {
            _mm256_srai_epi32::<16>(v)
        } else {
            _mm256_srli_epi32::<16>(v)
        }
    }
}

/// `u16` and `i16`: a pair is one 32-bit load; its halves come out by a mask and a logical
/// shift (unsigned) or by sign-extending shifts (signed).
macro_rules! impl_fetch_16 {
    ($t:ty, $signed:expr) => {
        impl NarrowFetch for $t {
            #[target_feature(enable = "avx2")]
            #[inline]
            unsafe fn pairs(base: *const $t, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    let at = |i: usize| base.add(o(i)).cast::<i32>().read_unaligned();
                    let v =
                        _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
                    // The voxel at the lower address is the low half (little-endian).
                    (
                        _mm256_cvtepi32_ps(low_half::<{ $signed }>(v)),
                        _mm256_cvtepi32_ps(high_half::<{ $signed }>(v)),
                    )
                }
            }

            #[target_feature(enable = "avx2")]
            #[inline]
            unsafe fn singles(base: *const $t, o: impl Fn(usize) -> usize) -> __m256 {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    let at = |i: usize| *base.add(o(i)) as i32;
                    let v =
                        _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
                    _mm256_cvtepi32_ps(v)
                }
            }

            #[target_feature(enable = "avx2")]
            #[inline]
            unsafe fn run_ends(base: *const $t, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    // Four voxels (64 bits) a lane; the low 32 bits hold v[o - 1] and v[o], the
                    // high 32 bits v[o + 1] and v[o + 2] (little-endian).
                    let at = |i: usize| base.add(o(i) - 1).cast::<i64>().read_unaligned();
                    let lanes_0_3 = _mm256_setr_epi64x(at(0), at(1), at(2), at(3));
                    let lanes_4_7 = _mm256_setr_epi64x(at(4), at(5), at(6), at(7));
                    let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
                    let a = _mm256_permutevar8x32_epi32(lanes_0_3, split);
                    let b = _mm256_permutevar8x32_epi32(lanes_4_7, split);
                    let low = _mm256_permute2x128_si256::<0x20>(a, b);
                    let high = _mm256_permute2x128_si256::<0x31>(a, b);
                    // The neighbour below is the low half of `low`, the one above the high
                    // half of `high`.
                    (
                        _mm256_cvtepi32_ps(low_half::<{ $signed }>(low)),
                        _mm256_cvtepi32_ps(high_half::<{ $signed }>(high)),
                    )
                }
            }
        }
    };
}
impl_fetch_16!(u16, false);
impl_fetch_16!(i16, true);

/// `f32`: a pair is one 64-bit load; a permute splits four lanes' pairs into their first and
/// second halves, and a lane swap joins the two groups of four. No conversion, so the values
/// are the voxels themselves.
impl NarrowFetch for f32 {
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn pairs(base: *const f32, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let at = |i: usize| base.add(o(i)).cast::<i64>().read_unaligned();
            let lanes_0_3 = _mm256_setr_epi64x(at(0), at(1), at(2), at(3));
            let lanes_4_7 = _mm256_setr_epi64x(at(4), at(5), at(6), at(7));
            let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
            let a = _mm256_permutevar8x32_epi32(lanes_0_3, split);
            let b = _mm256_permutevar8x32_epi32(lanes_4_7, split);
            (
                _mm256_castsi256_ps(_mm256_permute2x128_si256::<0x20>(a, b)),
                _mm256_castsi256_ps(_mm256_permute2x128_si256::<0x31>(a, b)),
            )
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn singles(base: *const f32, o: impl Fn(usize) -> usize) -> __m256 {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let at = |i: usize| *base.add(o(i));
            _mm256_setr_ps(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7))
        }
    }

    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn run_ends(base: *const f32, o: impl Fn(usize) -> usize) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2. A run is 16 bytes; its two ends
        // are fetched as singles.
        unsafe {
            (
                Self::singles(base, |i| o(i) - 1),
                Self::singles(base, |i| o(i) + 2),
            )
        }
    }
}

/// A packet's 8 corner rows `[corner][lane]` (ordered `[z][y][x]`): each of the cell's four
/// x-rows (`rows`, offsets from the lowest corner) is one pair fetch.
///
/// # Safety
/// The CPU must support AVX2, and every `offsets[i] + rows[r] + 1` must be inside the voxels.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn corners<F: NarrowFetch>(
    base: *const F,
    offsets: &[usize; LANES],
    rows: [usize; 4],
) -> [[f32; LANES]; 8] {
    let mut c = [[0.0f32; LANES]; 8];
    for (r, &row) in rows.iter().enumerate() {
        // SAFETY: the caller guarantees the bounds and AVX2; the stores cover one row each.
        unsafe {
            let (x0, x1) = F::pairs(base, |i| offsets[i] + row);
            _mm256_storeu_ps(c[2 * r].as_mut_ptr(), x0);
            _mm256_storeu_ps(c[2 * r + 1].as_mut_ptr(), x1);
        }
    }
    c
}

/// The x-neighbours of interior cells on their four x-rows (`rows`, offsets from the lowest
/// corner): one run load per lane and row instead of two single loads.
///
/// # Safety
/// The CPU must support AVX2, and every `offsets[i] + rows[r] - 1 .. + 3` must be inside the
/// voxels (cells at least one voxel inside the lattice along x).
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn x_neighbours_interior<F: NarrowFetch>(
    base: *const F,
    offsets: &[usize; LANES],
    rows: [usize; 4],
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    for (r, &row) in rows.iter().enumerate() {
        // SAFETY: the caller guarantees the bounds and AVX2; the stores cover one row each.
        unsafe {
            let (b, a) = F::run_ends(base, |i| offsets[i] + row);
            _mm256_storeu_ps(below[r].as_mut_ptr(), b);
            _mm256_storeu_ps(above[r].as_mut_ptr(), a);
        }
    }
    (below, above)
}

/// The y- or z-neighbours of interior cells (`stride` the axis' voxel stride, `lines` the
/// cell's four lines along it, in x-adjacent pairs): one step below and two above the base on
/// every lane, each x-adjacent pair of lines one pair fetch.
///
/// # Safety
/// The CPU must support AVX2, and the neighbours must be inside the voxels (interior cells).
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn pair_neighbours_interior<F: NarrowFetch>(
    base: *const F,
    offsets: &[usize; LANES],
    lines: [usize; 4],
    stride: usize,
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    for pair in 0..2 {
        let off = lines[2 * pair];
        // SAFETY: the caller guarantees the bounds and AVX2; the stores cover one row each.
        unsafe {
            let (b0, b1) = F::pairs(base, |i| offsets[i] + off - stride);
            let (a0, a1) = F::pairs(base, |i| offsets[i] + off + 2 * stride);
            _mm256_storeu_ps(below[2 * pair].as_mut_ptr(), b0);
            _mm256_storeu_ps(below[2 * pair + 1].as_mut_ptr(), b1);
            _mm256_storeu_ps(above[2 * pair].as_mut_ptr(), a0);
            _mm256_storeu_ps(above[2 * pair + 1].as_mut_ptr(), a1);
        }
    }
    (below, above)
}

/// The voxels one step below and above a packet's cells along `axis` (voxel stride `stride`)
/// on the cell's four lines (`lines`, offsets from the lowest corner), lane `i` stepping
/// `steps[i] = (below, above)` strides. Along y and z the lines come in x-adjacent pairs,
/// fetched as pairs; along x each neighbour is a single fetch.
///
/// # Safety
/// The CPU must support AVX2, and every neighbour must be inside the voxels.
#[target_feature(enable = "avx2")]
#[inline]
pub(super) unsafe fn neighbours<F: NarrowFetch>(
    base: *const F,
    offsets: &[usize; LANES],
    lines: [usize; 4],
    axis: usize,
    stride: usize,
    steps: &[(usize, usize); LANES],
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    // Lane i's neighbour below / above the line at `off`; `steps` keeps both inside.
    let down = |off: usize| move |i: usize| offsets[i] + off - steps[i].0 * stride;
    let up = |off: usize| move |i: usize| offsets[i] + off + steps[i].1 * stride;
    // SAFETY: the caller guarantees the bounds and AVX2; the stores cover one row each.
    unsafe {
        if axis == 0 {
            for (line, &off) in lines.iter().enumerate() {
                _mm256_storeu_ps(below[line].as_mut_ptr(), F::singles(base, down(off)));
                _mm256_storeu_ps(above[line].as_mut_ptr(), F::singles(base, up(off)));
            }
        } else {
            // Lines (0, 1) and (2, 3) are x-adjacent pairs along y and along z.
            for pair in 0..2 {
                let off = lines[2 * pair];
                let (b0, b1) = F::pairs(base, down(off));
                let (a0, a1) = F::pairs(base, up(off));
                _mm256_storeu_ps(below[2 * pair].as_mut_ptr(), b0);
                _mm256_storeu_ps(below[2 * pair + 1].as_mut_ptr(), b1);
                _mm256_storeu_ps(above[2 * pair].as_mut_ptr(), a0);
                _mm256_storeu_ps(above[2 * pair + 1].as_mut_ptr(), a1);
            }
        }
    }
    (below, above)
}
