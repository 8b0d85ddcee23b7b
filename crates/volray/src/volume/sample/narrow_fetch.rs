//! AVX2 voxel fetches for the narrow integer types (u8, u16, i16) and f32, eight lanes at once:
//! the cell sampler's corner rows and gradient neighbours without single-element inserts per
//! voxel. A cell's x-adjacent voxels form a pair that one 32- or 64-bit load brings in (for u8,
//! a four-byte read placed so that it stays inside the voxels), eight lanes fill one register
//! (two for f32), and a mask and shifts, or a permute, split the pairs into two float rows.
//! Integers of these sizes convert to f32 exactly, so the values equal the portable fetch's
//! bit for bit (tested in `cell_sampler`).
//!
//! The lanes are filled by a broadcast load per lane and a blend ([`lanes_32`]): lane inserts
//! (and the extracts of lane offsets from vector registers) all run on one shuffle port, which
//! made that port the bottleneck of the sample loop, while broadcasts from memory are plain
//! loads and blends run on any vector port.

#![cfg(target_arch = "x86_64")]

use crate::simd::Avx2;
use crate::volume::LANES;
use std::arch::x86_64::*;

/// The eight lanes' voxel offsets of a fetch: `offsets[i] + delta` (the packet's cell offsets
/// and a displacement common to all lanes, which the loads' addressing absorbs).
#[derive(Clone, Copy)]
pub(super) struct Lanes<'a> {
    offsets: &'a [u32; LANES],
    delta: isize,
}

impl<'a> Lanes<'a> {
    /// The offsets `offsets[i] + delta`.
    #[inline(always)]
    pub(super) fn new(offsets: &'a [u32; LANES], delta: isize) -> Self {
        Lanes { offsets, delta }
    }

    /// The same lanes `by` voxels on.
    #[inline(always)]
    fn shifted(self, by: isize) -> Self {
        Lanes {
            offsets: self.offsets,
            delta: self.delta + by,
        }
    }

    /// Lane `i`'s voxel offset.
    #[inline(always)]
    fn at(&self, i: usize) -> usize {
        (self.offsets[i] as isize + self.delta) as usize
    }
}

/// A voxel type with AVX2 fetches of eight lanes. Implemented for `u8`, `u16`, `i16` and
/// `f32`.
pub(super) trait NarrowFetch: Copy {
    /// The pairs `(v[o], v[o + 1])` at the eight offsets `o = lanes.at(i)`, as two float rows.
    ///
    /// # Safety
    /// The CPU must support AVX2, and every `o + 1` must be inside the voxels `base` points at.
    unsafe fn pairs(base: *const Self, lanes: Lanes) -> (__m256, __m256);

    /// [`NarrowFetch::pairs`] where two more voxels after each pair are inside too (`o + 3`
    /// inside), which lets u8 read four voxels a lane.
    ///
    /// # Safety
    /// As for [`NarrowFetch::pairs`], with `o + 3` inside.
    #[inline(always)]
    unsafe fn pairs_then_two(base: *const Self, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees more than `pairs` needs.
        unsafe { Self::pairs(base, lanes) }
    }

    /// [`NarrowFetch::pairs`] where two voxels before each pair are inside too (`o >= 2`),
    /// which lets u8 read four voxels a lane.
    ///
    /// # Safety
    /// As for [`NarrowFetch::pairs`], with `o >= 2`.
    #[inline(always)]
    unsafe fn pairs_after_two(base: *const Self, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees more than `pairs` needs.
        unsafe { Self::pairs(base, lanes) }
    }

    /// The voxels `v[o]` of the eight lanes, as floats.
    ///
    /// # Safety
    /// As for [`NarrowFetch::pairs`], with `o` inside.
    unsafe fn singles(base: *const Self, lanes: Lanes) -> __m256;

    /// The voxels `v[o - 1]` and `v[o + 2]` (an interior cell's x-neighbours) of the eight
    /// lanes, as two float rows, from one load per lane of the run `v[o - 1 .. o + 3]`.
    ///
    /// # Safety
    /// The CPU must support AVX2, and every run must be inside the voxels.
    unsafe fn run_ends(base: *const Self, lanes: Lanes) -> (__m256, __m256);
}

/// The 32-bit value at byte address `base + SCALE * index` in every lane: a load-port
/// operation, its address formed by the load. In assembly because the compiler would otherwise
/// merge the broadcast and the blend that follows it into a lane insert. `SCALE` is 1, 2 or 4.
///
/// # Safety
/// The CPU must support AVX2, and the address must be valid for a 4-byte read.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn broadcast_32<const SCALE: usize>(base: *const u8, index: usize) -> __m256i {
    let v: __m256i;
    // SAFETY: the caller guarantees AVX2 and the read; the instruction only reads there.
    unsafe {
        match SCALE {
            1 => std::arch::asm!(
                "vpbroadcastd {v}, dword ptr [{b} + {i}]",
                v = out(ymm_reg) v, b = in(reg) base, i = in(reg) index,
                options(pure, readonly, nostack, preserves_flags)
            ),
            2 => std::arch::asm!(
                "vpbroadcastd {v}, dword ptr [{b} + 2 * {i}]",
                v = out(ymm_reg) v, b = in(reg) base, i = in(reg) index,
                options(pure, readonly, nostack, preserves_flags)
            ),
            _ => std::arch::asm!(
                "vpbroadcastd {v}, dword ptr [{b} + 4 * {i}]",
                v = out(ymm_reg) v, b = in(reg) base, i = in(reg) index,
                options(pure, readonly, nostack, preserves_flags)
            ),
        }
    }
    v
}

/// The 64-bit value at byte address `base + SCALE * index` in every 64-bit lane, as
/// [`broadcast_32`].
///
/// # Safety
/// The CPU must support AVX2, and the address must be valid for an 8-byte read.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn broadcast_64<const SCALE: usize>(base: *const u8, index: usize) -> __m256i {
    let v: __m256i;
    // SAFETY: the caller guarantees AVX2 and the read; the instruction only reads there.
    unsafe {
        match SCALE {
            2 => std::arch::asm!(
                "vpbroadcastq {v}, qword ptr [{b} + 2 * {i}]",
                v = out(ymm_reg) v, b = in(reg) base, i = in(reg) index,
                options(pure, readonly, nostack, preserves_flags)
            ),
            _ => std::arch::asm!(
                "vpbroadcastq {v}, qword ptr [{b} + 4 * {i}]",
                v = out(ymm_reg) v, b = in(reg) base, i = in(reg) index,
                options(pure, readonly, nostack, preserves_flags)
            ),
        }
    }
    v
}

/// The byte address of `lanes`' common displacement from `base` (voxels of `size_of::<T>()`
/// bytes), so that lane `i` lies `offsets[i]` voxels beyond it. Formed with wrapping
/// arithmetic: the displacement may point before the voxels (the reads themselves do not).
#[inline(always)]
fn displaced<T>(base: *const T, lanes: Lanes) -> *const u8 {
    base.cast::<u8>()
        .wrapping_offset(lanes.delta * std::mem::size_of::<T>() as isize)
}

/// Eight 32-bit reads at voxel offsets `lanes` of `base` (`SCALE` bytes a voxel) as the
/// lanes of one register: a broadcast load per lane ([`broadcast_32`]) and a blend.
///
/// # Safety
/// The CPU must support AVX2, and every read must be inside the voxels.
#[inline(always)]
unsafe fn lanes_32<T, const SCALE: usize>(base: *const T, lanes: Lanes) -> __m256i {
    let b = displaced(base, lanes);
    // SAFETY: the caller guarantees AVX2 and the reads.
    unsafe {
        let at = |i: usize| broadcast_32::<SCALE>(b, lanes.offsets[i] as usize);
        let v = at(0);
        let v = _mm256_blend_epi32::<0b0000_0010>(v, at(1));
        let v = _mm256_blend_epi32::<0b0000_0100>(v, at(2));
        let v = _mm256_blend_epi32::<0b0000_1000>(v, at(3));
        let v = _mm256_blend_epi32::<0b0001_0000>(v, at(4));
        let v = _mm256_blend_epi32::<0b0010_0000>(v, at(5));
        let v = _mm256_blend_epi32::<0b0100_0000>(v, at(6));
        _mm256_blend_epi32::<0b1000_0000>(v, at(7))
    }
}

/// Four 64-bit reads at the voxel offsets of lanes `first .. first + 4` as the 64-bit lanes of
/// one register, as [`lanes_32`] does.
///
/// # Safety
/// The CPU must support AVX2, and every read must be inside the voxels.
#[inline(always)]
unsafe fn lanes_64<T, const SCALE: usize>(base: *const T, lanes: Lanes, first: usize) -> __m256i {
    let b = displaced(base, lanes);
    // SAFETY: the caller guarantees AVX2 and the reads.
    unsafe {
        let at = |i: usize| broadcast_64::<SCALE>(b, lanes.offsets[first + i] as usize);
        let v = at(0);
        let v = _mm256_blend_epi32::<0b0000_1100>(v, at(1));
        let v = _mm256_blend_epi32::<0b0011_0000>(v, at(2));
        _mm256_blend_epi32::<0b1100_0000>(v, at(3))
    }
}

/// The bytes `K` and `K + 1` of each 32-bit lane (the pair a four-byte read holds there) as
/// two float rows.
///
/// # Safety
/// The CPU must support AVX2 (inlined into AVX2 code).
#[inline(always)]
unsafe fn byte_pair<const K: i32>(v: __m256i) -> (__m256, __m256) {
    // SAFETY: the caller guarantees AVX2.
    unsafe {
        let byte = _mm256_set1_epi32(0xff);
        let (first, second) = match K {
            0 => (
                _mm256_and_si256(v, byte),
                _mm256_and_si256(_mm256_srli_epi32::<8>(v), byte),
            ),
            _ => (
                _mm256_and_si256(_mm256_srli_epi32::<16>(v), byte),
                _mm256_srli_epi32::<24>(v),
            ),
        };
        (_mm256_cvtepi32_ps(first), _mm256_cvtepi32_ps(second))
    }
}

impl NarrowFetch for u8 {
    #[inline(always)]
    unsafe fn pairs(base: *const u8, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2. Two bytes a lane (a wider read
        // could leave the voxels): lane inserts.
        unsafe {
            let at = |i: usize| base.add(lanes.at(i)).cast::<i16>().read_unaligned();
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

    #[inline(always)]
    unsafe fn pairs_then_two(base: *const u8, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees AVX2 and that `o .. o + 4` is inside.
        unsafe { byte_pair::<0>(lanes_32::<u8, 1>(base, lanes)) }
    }

    #[inline(always)]
    unsafe fn pairs_after_two(base: *const u8, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees AVX2 and that `o - 2 .. o + 2` is inside.
        unsafe { byte_pair::<2>(lanes_32::<u8, 1>(base, lanes.shifted(-2))) }
    }

    #[inline(always)]
    unsafe fn singles(base: *const u8, lanes: Lanes) -> __m256 {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let at = |i: usize| *base.add(lanes.at(i)) as i32;
            let v = _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
            _mm256_cvtepi32_ps(v)
        }
    }

    #[inline(always)]
    unsafe fn run_ends(base: *const u8, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            // Four bytes a lane: the first is the neighbour below, the last the one above.
            let v = lanes_32::<u8, 1>(base, lanes.shifted(-1));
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

/// `u16` and `i16`: a pair is one 32-bit read; its halves come out by a mask and a logical
/// shift (unsigned) or by sign-extending shifts (signed).
macro_rules! impl_fetch_16 {
    ($t:ty, $signed:expr) => {
        impl NarrowFetch for $t {
            #[inline(always)]
            unsafe fn pairs(base: *const $t, lanes: Lanes) -> (__m256, __m256) {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    let v = lanes_32::<$t, 2>(base, lanes);
                    // The voxel at the lower address is the low half (little-endian).
                    (
                        _mm256_cvtepi32_ps(low_half::<{ $signed }>(v)),
                        _mm256_cvtepi32_ps(high_half::<{ $signed }>(v)),
                    )
                }
            }

            #[inline(always)]
            unsafe fn singles(base: *const $t, lanes: Lanes) -> __m256 {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    let at = |i: usize| *base.add(lanes.at(i)) as i32;
                    let v =
                        _mm256_setr_epi32(at(0), at(1), at(2), at(3), at(4), at(5), at(6), at(7));
                    _mm256_cvtepi32_ps(v)
                }
            }

            #[inline(always)]
            unsafe fn run_ends(base: *const $t, lanes: Lanes) -> (__m256, __m256) {
                // SAFETY: the caller guarantees the bounds and AVX2.
                unsafe {
                    // Four voxels (64 bits) a lane; the low 32 bits hold v[o - 1] and v[o], the
                    // high 32 bits v[o + 1] and v[o + 2] (little-endian).
                    let run = lanes.shifted(-1);
                    let lanes_0_3 = lanes_64::<$t, 2>(base, run, 0);
                    let lanes_4_7 = lanes_64::<$t, 2>(base, run, 4);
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

/// `f32`: a pair is one 64-bit read; a permute splits four lanes' pairs into their first and
/// second halves, and a lane swap joins the two groups of four. No conversion, so the values
/// are the voxels themselves.
impl NarrowFetch for f32 {
    #[inline(always)]
    unsafe fn pairs(base: *const f32, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe {
            let lanes_0_3 = lanes_64::<f32, 4>(base, lanes, 0);
            let lanes_4_7 = lanes_64::<f32, 4>(base, lanes, 4);
            let split = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
            let a = _mm256_permutevar8x32_epi32(lanes_0_3, split);
            let b = _mm256_permutevar8x32_epi32(lanes_4_7, split);
            (
                _mm256_castsi256_ps(_mm256_permute2x128_si256::<0x20>(a, b)),
                _mm256_castsi256_ps(_mm256_permute2x128_si256::<0x31>(a, b)),
            )
        }
    }

    #[inline(always)]
    unsafe fn singles(base: *const f32, lanes: Lanes) -> __m256 {
        // SAFETY: the caller guarantees the bounds and AVX2.
        unsafe { _mm256_castsi256_ps(lanes_32::<f32, 4>(base, lanes)) }
    }

    #[inline(always)]
    unsafe fn run_ends(base: *const f32, lanes: Lanes) -> (__m256, __m256) {
        // SAFETY: the caller guarantees the bounds and AVX2. A run is 16 bytes; its two ends
        // are fetched as singles.
        unsafe {
            (
                Self::singles(base, lanes.shifted(-1)),
                Self::singles(base, lanes.shifted(2)),
            )
        }
    }
}

/// A packet's 8 corner rows `[corner][lane]` (ordered `[z][y][x]`): each of the cell's four
/// x-rows (`rows`, offsets from the lowest corner) is one pair fetch.
///
/// # Safety
/// The offsets must be cells of a lattice whose row offsets are
/// `rows` (`[0, nx, nx ny, nx ny + nx]`, every axis at least 2 voxels).
#[inline(always)]
pub(super) unsafe fn corners<F: NarrowFetch>(
    _: Avx2,
    base: *const F,
    offsets: &[u32; LANES],
    rows: [usize; 4],
) -> [[f32; LANES]; 8] {
    let mut c = [[0.0f32; LANES]; 8];
    for (r, &row) in rows.iter().enumerate() {
        // SAFETY: the token proves AVX2 and the caller guarantees the bounds; the stores cover
        // one row each.
        // The lowest corner's row is followed by the three other rows (at least three more
        // voxels), and the other rows start at least `nx >= 2` voxels in, so the wider reads
        // stay inside too.
        unsafe {
            let lanes = Lanes::new(offsets, row as isize);
            let (x0, x1) = if r == 0 {
                F::pairs_then_two(base, lanes)
            } else {
                F::pairs_after_two(base, lanes)
            };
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
/// Every `offsets[i] + rows[r] - 1 .. + 3` must be inside the
/// voxels (cells at least one voxel inside the lattice along x).
#[inline(always)]
pub(super) unsafe fn x_neighbours_interior<F: NarrowFetch>(
    _: Avx2,
    base: *const F,
    offsets: &[u32; LANES],
    rows: [usize; 4],
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    for (r, &row) in rows.iter().enumerate() {
        // SAFETY: the token proves AVX2 and the caller guarantees the bounds; the stores cover
        // one row each.
        unsafe {
            let (b, a) = F::run_ends(base, Lanes::new(offsets, row as isize));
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
/// The neighbours must be inside the voxels (interior cells).
#[inline(always)]
pub(super) unsafe fn pair_neighbours_interior<F: NarrowFetch>(
    _: Avx2,
    base: *const F,
    offsets: &[u32; LANES],
    lines: [usize; 4],
    stride: usize,
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    let stride = stride as isize;
    for pair in 0..2 {
        let off = lines[2 * pair] as isize;
        // SAFETY: the token proves AVX2 and the caller guarantees the bounds; the stores cover
        // one row each.
        // The neighbour pair below is followed by the cell's own pair (`stride >= 2` voxels
        // on), the one above preceded by it, so the wider reads stay inside.
        unsafe {
            let (b0, b1) = F::pairs_then_two(base, Lanes::new(offsets, off - stride));
            let (a0, a1) = F::pairs_after_two(base, Lanes::new(offsets, off + 2 * stride));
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
/// Every neighbour must be inside the voxels.
#[inline(always)]
pub(super) unsafe fn neighbours<F: NarrowFetch>(
    _: Avx2,
    base: *const F,
    offsets: &[u32; LANES],
    lines: [usize; 4],
    axis: usize,
    stride: usize,
    steps: &[(usize, usize); LANES],
) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
    let mut below = [[0.0f32; LANES]; 4];
    let mut above = [[0.0f32; LANES]; 4];
    // Lane i's neighbours below and above its cell's lowest corner; `steps` keeps them inside
    // (offsets below the voxel count, which fits an i32).
    let down: [u32; LANES] =
        std::array::from_fn(|i| (offsets[i] as usize - steps[i].0 * stride) as u32);
    let up: [u32; LANES] =
        std::array::from_fn(|i| (offsets[i] as usize + steps[i].1 * stride) as u32);
    // SAFETY: the token proves AVX2 and the caller guarantees the bounds; the stores cover
    // one row each.
    unsafe {
        if axis == 0 {
            for (line, &off) in lines.iter().enumerate() {
                let off = off as isize;
                let b = F::singles(base, Lanes::new(&down, off));
                let a = F::singles(base, Lanes::new(&up, off));
                _mm256_storeu_ps(below[line].as_mut_ptr(), b);
                _mm256_storeu_ps(above[line].as_mut_ptr(), a);
            }
        } else {
            // Lines (0, 1) and (2, 3) are x-adjacent pairs along y and along z.
            for pair in 0..2 {
                let off = lines[2 * pair] as isize;
                let (b0, b1) = F::pairs(base, Lanes::new(&down, off));
                let (a0, a1) = F::pairs(base, Lanes::new(&up, off));
                _mm256_storeu_ps(below[2 * pair].as_mut_ptr(), b0);
                _mm256_storeu_ps(below[2 * pair + 1].as_mut_ptr(), b1);
                _mm256_storeu_ps(above[2 * pair].as_mut_ptr(), a0);
                _mm256_storeu_ps(above[2 * pair + 1].as_mut_ptr(), a1);
            }
        }
    }
    (below, above)
}
