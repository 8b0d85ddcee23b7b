//! Cell occupancy: one bit per lattice cell, set when a trilinear sample in the cell can have a
//! non-zero opacity under the transfer-function table. The fast path tests the bits of a packet's
//! cells before fetching any voxel, and skips the packet when none is set: empty-space skipping
//! at the finest grain, inside the active macrocells. Exact: a sample is a convex combination of
//! its cell's 8 corners, so their range (widened for rounding as the macrocells are) bounds it.
//! Depends on the data and the transfer function; rebuilt with the activity mask.

use super::macrocell::min_max;
use crate::volume::{Grid, LANES, Narrow, TransferTable, Voxel, VoxelData};
use crate::with_grid;

/// The occupancy bits, indexed like voxels (the cell whose lowest corner is voxel `o` has bit
/// `o`; the bits of the last row, column and slice, which start no cell, stay clear). The
/// default has no bits (no cell).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellOccupancy {
    bits: Vec<u64>,
}

impl CellOccupancy {
    /// The occupancy of `data`'s cells under `table`.
    #[must_use]
    pub fn build(data: &VoxelData, table: &TransferTable) -> Self {
        with_grid!(data, g => build(g, table))
    }

    /// True when the cell starting at voxel offset `offset` may hold a visible sample.
    #[must_use]
    #[inline(always)]
    pub fn is_occupied(&self, offset: usize) -> bool {
        // Offsets are cell corners, below the voxel count the bits cover.
        self.bits[offset >> 6] & (1u64 << (offset & 63)) != 0
    }

    /// True when the bits cover the voxel offsets below `voxels` (the bits were built for a
    /// grid of at least that many voxels): the condition of [`CellOccupancy::any_occupied`].
    #[must_use]
    #[inline]
    pub fn covers(&self, voxels: usize) -> bool {
        voxels <= self.bits.len().saturating_mul(64)
    }

    /// True when any of the first `count` cells starting at `offsets` may hold a visible
    /// sample. Every lane's bit is read (the loads are independent and overlap) and the lanes
    /// at or past `count` are masked out: no branch per lane, whose outcome the data decides.
    ///
    /// # Safety
    /// Every offset must be below a voxel count the bits [cover](CellOccupancy::covers). (The
    /// fast marcher checks that once per run instead of once per lane.)
    #[must_use]
    #[inline(always)]
    pub unsafe fn any_occupied(&self, offsets: &[u32; LANES], count: usize) -> bool {
        // SAFETY: the caller guarantees `o < 64 * bits.len()`, so `o >> 6` indexes a word.
        let word = |o: usize| unsafe { *self.bits.get_unchecked(o >> 6) };
        if count >= LANES {
            // A whole packet: the OR of each lane's word shifted to its bit, tested once.
            let mut any = 0u64;
            for &o in offsets {
                let o = o as usize;
                any |= word(o) >> (o & 63);
            }
            return any & 1 != 0;
        }
        // Lane i's bit goes to bit i of `lanes`; one mask keeps the first `count` (< 8).
        let mut lanes = 0u32;
        for (i, &o) in offsets.iter().enumerate() {
            let o = o as usize;
            lanes |= (((word(o) >> (o & 63)) & 1) as u32) << i;
        }
        lanes & ((1u32 << count.min(LANES)) - 1) != 0
    }

    /// Fraction of cells (of all voxels' bits) that are occupied.
    #[cfg(test)]
    #[must_use]
    pub fn occupied_fraction(&self, voxels: usize) -> f32 {
        let set: u32 = self.bits.iter().map(|w| w.count_ones()).sum();
        set as f32 / voxels.max(1) as f32
    }
}

fn build<T: Voxel>(grid: &Grid<T>, table: &TransferTable) -> CellOccupancy {
    match T::narrow(grid.data()) {
        Narrow::U8(v) => return build_integer(v, grid.dims(), table, |x| x as usize, 0.0),
        Narrow::U16(v) => return build_integer(v, grid.dims(), table, |x| x as usize, 0.0),
        Narrow::I16(v) => {
            return build_integer(
                v,
                grid.dims(),
                table,
                |x| (x as i32 + 32768) as usize,
                -32768.0,
            );
        }
        Narrow::F32(_) | Narrow::Other => {}
    }
    // Float path: each cell's range through the table, a row of cells at a time.
    let nx = grid.dims()[0];
    let mut lo = vec![0.0f32; nx - 1];
    let mut hi = vec![0.0f32; nx - 1];
    let mut transparent = vec![false; nx - 1];
    rows_of_cells(grid.data(), grid.dims(), |rows, occupied| {
        for x in 0..nx - 1 {
            let (mut l, mut h) = (f32::INFINITY, f32::NEG_INFINITY);
            for r in &rows {
                let (a, b) = (r[x].to_f32(), r[x + 1].to_f32());
                l = l.min(a).min(b);
                h = h.max(a).max(b);
            }
            // The same widening as the macrocell ranges, for the interpolation's rounding.
            let pad = 1e-5 * l.abs().max(h.abs()).max(1.0);
            (lo[x], hi[x]) = (l - pad, h + pad);
        }
        table.transparent_ranges(&lo, &hi, &mut transparent);
        for (o, t) in occupied.iter_mut().zip(&transparent) {
            *o = !t;
        }
    })
}

/// The occupancy bits of a lattice of `dims`, a row of cells at a time: `classify(rows,
/// occupied)` gets the four voxel rows `(y, z)`, `(y + 1, z)`, `(y, z + 1)`, `(y + 1, z + 1)`
/// that the cells of row `(y, z)` span and marks `occupied[x]` for each cell `x`.
fn rows_of_cells<V: Copy>(
    data: &[V],
    [nx, ny, nz]: [usize; 3],
    mut classify: impl FnMut([&[V]; 4], &mut [bool]),
) -> CellOccupancy {
    let mut bits = vec![0u64; data.len().div_ceil(64)];
    let mut occupied = vec![false; nx - 1];
    let row = |y: usize, z: usize| &data[(z * ny + y) * nx..][..nx];
    for z in 0..nz - 1 {
        for y in 0..ny - 1 {
            classify(
                [row(y, z), row(y + 1, z), row(y, z + 1), row(y + 1, z + 1)],
                &mut occupied,
            );
            let base = (z * ny + y) * nx;
            for (x, &set) in occupied.iter().enumerate() {
                let o = base + x;
                bits[o >> 6] |= u64::from(set) << (o & 63);
            }
        }
    }
    CellOccupancy { bits }
}

/// [`build`] for 8- and 16-bit integer voxels, all in integers: the table entries each value
/// can reach are looked up once per value present (`index(v)` maps a voxel to 0..2^bits,
/// `first` is the value of index 0), with the widening of the largest magnitude in the data
/// (at least the float path's), and each cell is a min and max of 8 voxels and one lookup.
///
/// The 8 voxels' range is formed in two vectorizable passes per slab of cells: the range of
/// each 2x2 block `(x, x + 1) x (z, z + 1)` of every voxel row, then of two such blocks of
/// neighbouring rows; each block serves the two cell rows beside it.
fn build_integer<V: Voxel + Ord>(
    data: &[V],
    dims: [usize; 3],
    table: &TransferTable,
    index: impl Fn(V) -> usize,
    first: f32,
) -> CellOccupancy {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx) = crate::simd::Avx2::detect() {
        // SAFETY: the token proves the CPU has the function's feature.
        return unsafe { build_integer_avx2(avx, data, dims, table, index, first) };
    }
    build_integer_in(data, dims, table, index, first)
}

/// [`build_integer`] compiled for AVX2 (the same source, so the same bits): 16-bit minima and
/// maxima are single instructions there, where the x86-64 baseline has them only for bytes
/// and signed words.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn build_integer_avx2<V: Voxel + Ord>(
    _: crate::simd::Avx2,
    data: &[V],
    dims: [usize; 3],
    table: &TransferTable,
    index: impl Fn(V) -> usize,
    first: f32,
) -> CellOccupancy {
    build_integer_in(data, dims, table, index, first)
}

#[inline(always)]
fn build_integer_in<V: Voxel + Ord>(
    data: &[V],
    [nx, ny, nz]: [usize; 3],
    table: &TransferTable,
    index: impl Fn(V) -> usize,
    first: f32,
) -> CellOccupancy {
    let Some((lo_all, hi_all)) = min_max(data) else {
        return CellOccupancy { bits: Vec::new() };
    };
    // Tables over the values present only (a u16 CT uses a few thousand of 65536).
    let (i_lo, i_hi) = (index(lo_all), index(hi_all));
    let pad = 1e-5 * lo_all.to_f32().abs().max(hi_all.to_f32().abs()).max(1.0);
    let value_of = |i: usize| first + i as f32;
    let first_entry: Vec<u32> = (i_lo..=i_hi)
        .map(|i| table.first_entry(value_of(i) - pad))
        .collect();
    let last_entry: Vec<u32> = (i_lo..=i_hi)
        .map(|i| table.last_entry(value_of(i) + pad))
        .collect();
    let reach = transparent_reach(&first_entry, &last_entry, table);
    let cells_x = nx - 1;
    // Rows of block ranges padded to whole words of cells with the empty range (`hi_all`,
    // `lo_all`), neutral in the minima and maxima below: every chunk is 64 cells, so its loops
    // have a fixed length and vectorize whole; the padding's bits are masked off.
    let stride = cells_x.next_multiple_of(64);
    let mut bits = vec![0u64; data.len().div_ceil(64)];
    let mut lo = vec![hi_all; ny * stride];
    let mut hi = vec![lo_all; ny * stride];
    let row = |y: usize, z: usize| &data[(z * ny + y) * nx..][..nx];
    let (mut l, mut h) = ([lo_all; 64], [lo_all; 64]);
    for z in 0..nz - 1 {
        for y in 0..ny {
            let (a, b) = (row(y, z), row(y, z + 1));
            // Equal lengths throughout, so the loops carry no bounds checks and vectorize.
            let (a0, a1, b0, b1) = (&a[..cells_x], &a[1..], &b[..cells_x], &b[1..]);
            let lo_row = &mut lo[y * stride..][..cells_x];
            for (x, out) in lo_row.iter_mut().enumerate() {
                *out = a0[x].min(a1[x]).min(b0[x].min(b1[x]));
            }
            let hi_row = &mut hi[y * stride..][..cells_x];
            for (x, out) in hi_row.iter_mut().enumerate() {
                *out = a0[x].max(a1[x]).max(b0[x].max(b1[x]));
            }
        }
        for y in 0..ny - 1 {
            let base = (z * ny + y) * nx;
            for x0 in (0..cells_x).step_by(64) {
                let (lo0, lo1) = (
                    &lo[y * stride + x0..][..64],
                    &lo[(y + 1) * stride + x0..][..64],
                );
                let (hi0, hi1) = (
                    &hi[y * stride + x0..][..64],
                    &hi[(y + 1) * stride + x0..][..64],
                );
                for j in 0..64 {
                    (l[j], h[j]) = (lo0[j].min(lo1[j]), hi0[j].max(hi1[j]));
                }
                // A run of cells whose joint range is clear is clear cell by cell (each
                // cell's range lies inside it): air and background cost no lookups.
                let l_min = l.iter().fold(hi_all, |m, &v| m.min(v));
                let h_max = h.iter().fold(lo_all, |m, &v| m.max(v));
                if l_min > h_max || reach[index(h_max) - i_lo] as usize <= index(l_min) - i_lo {
                    continue;
                }
                let mut word = 0u64;
                for j in 0..64 {
                    let occupied = reach[index(h[j]) - i_lo] as usize > index(l[j]) - i_lo;
                    word |= u64::from(occupied) << j;
                }
                let n = 64.min(cells_x - x0);
                let mask = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
                or_bits(&mut bits, base + x0, word & mask);
            }
        }
    }
    CellOccupancy { bits }
}

/// For each value index `h` (counted from the lowest value present), the lowest index `l` such
/// that no table entry a sample with a value in `[l, h]` can read is visible; `h + 1` when `h`
/// itself is visible. A cell whose voxels range over `[l, h]` is then clear exactly when
/// `l >= reach[h]`: widening `[l, h]` only adds entries, so the clear `l` of one `h` are an
/// interval ending at `h`, and those of `h` are clear for `h - 1` too (the reach never falls,
/// which the walk below relies on).
fn transparent_reach(first: &[u32], last: &[u32], table: &TransferTable) -> Vec<u32> {
    let clear = |l: usize, h: usize| table.entries_transparent(first[l].min(last[h]), last[h]);
    let mut reach = Vec::with_capacity(last.len());
    let mut l = 0;
    for h in 0..last.len() {
        while l <= h && !clear(l, h) {
            l += 1;
        }
        reach.push(l as u32);
    }
    reach
}

/// ORs the bits of `word` into `bits` starting at bit `at` (the bits past the end of `bits`
/// are zero by construction: they stand for cells past the lattice).
fn or_bits(bits: &mut [u64], at: usize, word: u64) {
    let (k, r) = (at >> 6, at & 63);
    bits[k] |= word << r;
    if r != 0
        && let Some(next) = bits.get_mut(k + 1)
    {
        *next |= word >> (64 - r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::volume::CellSampler;
    use crate::volume::classify::transfer::white_transfer;

    #[test]
    fn unoccupied_cells_only_hold_transparent_samples() {
        let dims = [11, 9, 7];
        let count: usize = dims.iter().product();
        // A smooth field (so cell ranges are narrow): 20 per x step, 3 per y step, 1 per z step.
        let data: Vec<u8> = (0..count)
            .map(|i| {
                let (x, y, z) = (
                    i % dims[0],
                    (i / dims[0]) % dims[1],
                    i / (dims[0] * dims[1]),
                );
                (x * 20 + y * 3 + z) as u8
            })
            .collect();
        let grid = Grid::new(dims, data).unwrap();
        // Visible only in a narrow band of values.
        let tf = white_transfer(&[
            (0.0, 0.0),
            (120.0, 0.0),
            (125.0, 5.0),
            (130.0, 0.0),
            (255.0, 0.0),
        ])
        .rescale(0.5);
        let table = TransferTable::new(&tf);
        let occupancy = CellOccupancy::build(&VoxelData::U8(grid.clone()), &table);
        let (empty, full) = CellSampler::with(&grid, Vec3::ONE, |sampler| {
            let (mut empty, mut full) = (0, 0);
            for i in 0..20_000 {
                let f = i as f32;
                let l = Vec3::new(
                    (f * 0.137).fract() * 10.0,
                    (f * 0.291).fract() * 8.0,
                    (f * 0.533).fract() * 6.0,
                );
                let cell = sampler.cell(l);
                let offset = cell_offset(l, dims);
                if occupancy.is_occupied(offset) {
                    full += 1;
                } else {
                    empty += 1;
                    assert_eq!(table.lookup(sampler.value(&cell)).1, 0.0, "{l}");
                }
            }
            (empty, full)
        });
        assert!(empty > 1000 && full > 1000, "{empty} {full}");
    }

    #[test]
    fn byte_build_covers_the_float_build() {
        // The integer build of u8 data marks at least the cells the float build marks (its
        // widening is never smaller), and on this data exactly those.
        let dims = [19, 7, 5];
        let count: usize = dims.iter().product();
        let bytes: Vec<u8> = (0..count)
            .map(|i| ((i * 37) % 200 + (i % 19) * 2) as u8)
            .collect();
        let tf = white_transfer(&[
            (0.0, 0.0),
            (60.0, 0.0),
            (61.0, 3.0),
            (62.0, 0.0),
            (255.0, 0.0),
        ])
        .rescale(0.5);
        let table = TransferTable::new(&tf);
        let grid = Grid::new(dims, bytes.clone()).unwrap();
        let as_float = Grid::new(dims, bytes.iter().map(|&b| b as f32).collect()).unwrap();
        let fast = CellOccupancy::build(&VoxelData::U8(grid), &table);
        let float = CellOccupancy::build(&VoxelData::F32(as_float), &table);
        for o in 0..count {
            assert!(!float.is_occupied(o) || fast.is_occupied(o), "cell {o}");
        }
        assert_eq!(fast, float);
        // 16-bit voxels (unsigned, and signed shifted down by 100) take the same integer build.
        let wide = Grid::new(dims, bytes.iter().map(|&b| b as u16).collect()).unwrap();
        assert_eq!(CellOccupancy::build(&VoxelData::U16(wide), &table), float);
        let shifted = white_transfer(&[
            (-100.0, 0.0),
            (-40.0, 0.0),
            (-39.0, 3.0),
            (-38.0, 0.0),
            (155.0, 0.0),
        ])
        .rescale(0.5);
        let shifted_table = TransferTable::new(&shifted);
        let signed = Grid::new(dims, bytes.iter().map(|&b| b as i16 - 100).collect()).unwrap();
        let signed_float =
            Grid::new(dims, bytes.iter().map(|&b| b as f32 - 100.0).collect()).unwrap();
        assert_eq!(
            CellOccupancy::build(&VoxelData::I16(signed), &shifted_table),
            CellOccupancy::build(&VoxelData::F32(signed_float), &shifted_table)
        );
        assert!(fast.occupied_fraction(count) > 0.05 && fast.occupied_fraction(count) < 0.95);
    }

    #[test]
    fn integer_build_equals_the_float_build_on_rough_data() {
        // Rows longer than a word of bits (words split across rows), values over a wide range
        // with rough neighbours, and tables with several visible bands, clear edges and a
        // visible end: the integer build's one-lookup test against the float path's.
        let dims = [131, 6, 5];
        let count: usize = dims.iter().product();
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            state >> 16
        };
        let raw: Vec<u16> = (0..count)
            .map(|i| ((next() % 900) + (i % 7) as u32 * 10) as u16)
            .collect();
        let tables = [
            vec![
                (0.0, 0.0),
                (300.0, 0.0),
                (301.0, 2.0),
                (302.0, 0.0),
                (960.0, 0.0),
            ],
            vec![
                (0.0, 1.0),
                (100.0, 0.0),
                (500.0, 0.0),
                (600.0, 3.0),
                (700.0, 0.0),
                (960.0, 4.0),
            ],
            vec![(0.0, 0.0), (940.0, 0.0), (959.0, 1.0)],
        ];
        for points in &tables {
            let table = TransferTable::new(&white_transfer(points).rescale(0.5));
            let float = Grid::new(dims, raw.iter().map(|&v| f32::from(v)).collect()).unwrap();
            let float = CellOccupancy::build(&VoxelData::F32(float), &table);
            let wide = Grid::new(dims, raw.clone()).unwrap();
            assert_eq!(CellOccupancy::build(&VoxelData::U16(wide), &table), float);
            // The baseline instantiation too (the dispatch takes AVX2 where the CPU has it).
            let portable = build_integer_in(&raw, dims, &table, |x| x as usize, 0.0);
            assert_eq!(portable, float);
            // Of the cells (the bits of the last row, column and slice start none).
            let fraction = float.occupied_fraction(130 * 5 * 4);
            assert!(fraction > 0.0 && fraction < 1.0, "{fraction}");
        }
        let bytes: Vec<u8> = raw.iter().map(|&v| (v / 4) as u8).collect();
        let table = TransferTable::new(
            &white_transfer(&[
                (0.0, 0.0),
                (80.0, 0.0),
                (81.0, 1.0),
                (82.0, 0.0),
                (255.0, 0.0),
            ])
            .rescale(0.5),
        );
        let float = Grid::new(dims, bytes.iter().map(|&v| f32::from(v)).collect()).unwrap();
        let narrow = Grid::new(dims, bytes).unwrap();
        assert_eq!(
            CellOccupancy::build(&VoxelData::U8(narrow), &table),
            CellOccupancy::build(&VoxelData::F32(float), &table)
        );
    }

    fn cell_offset(l: Vec3, dims: [usize; 3]) -> usize {
        let b = [0, 1, 2].map(|a| (l[a] as usize).min(dims[a] - 2));
        b[0] + dims[0] * (b[1] + dims[1] * b[2])
    }
}
