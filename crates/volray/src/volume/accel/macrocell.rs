//! The macrocell grid: value ranges of blocks of lattice cells, and which blocks the transfer
//! function can see. The data part (ranges) is built once per volume; the transfer-function part
//! (the `active` mask) is cheap and rebuilt when the transfer function changes.

use crate::volume::{
    Grid, Narrow, RescaledTransfer, TransferFunction, TransferTable, Voxel, VoxelData,
};
use crate::with_grid;

/// Lattice cells per macrocell edge, chosen by measurement (see docs/performance.md).
pub const MACROCELL_CELLS: usize = 16;

/// Min/max of the voxel values each macrocell's samples can reconstruct, plus an activity mask.
///
/// Macrocell `(i, j, k)` covers lattice cells `[i * B, (i + 1) * B)` per axis. A trilinear sample
/// in those cells is a convex combination of voxels `i * B ..= (i + 1) * B`, so the range of those
/// voxels bounds it. The range is padded by one more voxel on every side so that a sample whose
/// position rounds across a macrocell face is still covered, and widened by a relative 1e-5 for
/// the rounding of the interpolation itself: skipping stays exact.
#[derive(Clone, Debug, PartialEq)]
pub struct MacrocellGrid {
    cells: usize,
    dims: [usize; 3],
    ranges: Vec<(f32, f32)>,
    /// Per macrocell, its activity and clearance in one byte
    /// ([`MacrocellGrid::clearance_code`]): the one record of the activity mask.
    clearance: Vec<u8>,
    majorants: Vec<f32>,
    global_majorant: f32,
}

impl MacrocellGrid {
    /// The grid of `data` with `cells` lattice cells per macrocell edge, all macrocells active.
    #[must_use]
    pub fn build(data: &VoxelData, cells: usize) -> Self {
        let cells = cells.max(1);
        let n = data.dims();
        let dims = n.map(|n| (n - 1).div_ceil(cells).max(1));
        let ranges = with_grid!(data, g => ranges(g, cells, dims, 1));
        let active = vec![true; ranges.len()];
        let majorants = vec![f32::INFINITY; ranges.len()];
        let mut grid = MacrocellGrid {
            cells,
            dims,
            ranges,
            clearance: Vec::new(),
            majorants,
            global_majorant: f32::INFINITY,
        };
        grid.set_mask(&active);
        grid
    }

    /// Lattice cells per macrocell edge.
    #[must_use]
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// Macrocells per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// Linear index of macrocell `(i, j, k)`.
    #[must_use]
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// The (padded, widened) value range of a macrocell: every trilinear sample inside it lies
    /// within.
    #[must_use]
    #[inline]
    pub fn range(&self, index: usize) -> (f32, f32) {
        self.ranges[index]
    }

    /// True when a sample in the macrocell can have non-zero opacity.
    #[must_use]
    #[inline]
    pub fn is_active(&self, index: usize) -> bool {
        self.clearance[index] & CLEARANCE_INACTIVE == 0
    }

    /// The macrocell's clearance `r`: every macrocell within Chebyshev distance `r - 1` of it
    /// (the cube of `2r - 1` macrocells around it, clipped to the grid) has its activity, and
    /// one at distance `r` has not (or the cube reached the cap of 127). The run walker crosses
    /// such a cube in one leap instead of macrocell by macrocell: through active space it only
    /// merges a run, through inactive space it skips what it would have skipped anyway.
    #[cfg(test)]
    pub fn clearance(&self, index: usize) -> u8 {
        self.clearance[index] & CLEARANCE_DISTANCE
    }

    /// Activity and clearance in one byte: bit 7 set for an inactive macrocell, the clearance
    /// in the low 7 bits (the run walker reads both with one load).
    #[must_use]
    #[inline]
    pub(crate) fn clearance_code(&self, index: usize) -> u8 {
        self.clearance[index]
    }

    /// Sets one macrocell's activity (tests of the walkers over given masks).
    #[cfg(test)]
    pub(crate) fn set_active(&mut self, index: usize, active: bool) {
        let mut mask: Vec<bool> = (0..self.clearance.len())
            .map(|i| self.is_active(i))
            .collect();
        mask[index] = active;
        self.set_mask(&mask);
    }

    /// Sets the activity mask and recomputes the clearances from it ([`chebyshev_clearance`]
    /// of the active and of the inactive macrocells).
    fn set_mask(&mut self, active: &[bool]) {
        let inactive: Vec<bool> = active.iter().map(|a| !a).collect();
        let to_inactive = chebyshev_clearance(active, self.dims);
        let to_active = chebyshev_clearance(&inactive, self.dims);
        self.clearance = active
            .iter()
            .zip(to_inactive.iter().zip(&to_active))
            .map(|(&a, (&r, &e))| if a { r } else { CLEARANCE_INACTIVE | e })
            .collect();
    }

    /// The largest `sigma_t` a sample in the macrocell can have (the local majorant of the
    /// trackers); infinite until [`MacrocellGrid::update_majorants`] ran.
    #[must_use]
    #[inline]
    pub fn majorant(&self, index: usize) -> f32 {
        self.majorants[index]
    }

    /// The largest local majorant: the one global majorant of the whole volume.
    #[must_use]
    pub fn global_majorant(&self) -> f32 {
        self.global_majorant
    }

    /// Recomputes the local majorants `density_scale * max attenuation` over each macrocell's
    /// value range (cheap, like the activity mask). The ranges bound every trilinear sample in
    /// the macrocell, so the majorants bound `sigma_t` there.
    pub fn update_majorants(&mut self, transfer: &TransferFunction, density_scale: f32) {
        for (m, &(lo, hi)) in self.majorants.iter_mut().zip(&self.ranges) {
            *m = density_scale * transfer.max_attenuation(lo, hi);
        }
        self.global_majorant = self.majorants.iter().copied().fold(0.0, f32::max);
    }

    /// The grid of macrocells `factor` times larger per edge (at least 1), each with the union
    /// of its children's ranges (which bound every sample in it, as theirs do), every
    /// macrocell active, and no majorants until [`MacrocellGrid::update_majorants`].
    #[must_use]
    pub fn coarsened(&self, factor: usize) -> MacrocellGrid {
        let factor = factor.max(1);
        let dims = self.dims.map(|d| d.div_ceil(factor));
        let mut ranges = vec![(f32::INFINITY, f32::NEG_INFINITY); dims.iter().product()];
        for k in 0..self.dims[2] {
            for j in 0..self.dims[1] {
                for i in 0..self.dims[0] {
                    let (lo, hi) = self.ranges[self.index(i, j, k)];
                    let parent = i / factor + dims[0] * (j / factor + dims[1] * (k / factor));
                    let range = &mut ranges[parent];
                    *range = (range.0.min(lo), range.1.max(hi));
                }
            }
        }
        let count = ranges.len();
        let mut grid = MacrocellGrid {
            cells: self.cells * factor,
            dims,
            ranges,
            clearance: Vec::new(),
            majorants: vec![f32::INFINITY; count],
            global_majorant: f32::INFINITY,
        };
        grid.set_mask(&vec![true; count]);
        grid
    }

    /// The mean of the local majorants over a lattice of `cells` cells per axis, each
    /// macrocell weighted by the cells it covers (those on the far faces may be partial).
    #[must_use]
    pub fn mean_majorant(&self, cells: [usize; 3]) -> f32 {
        let covered = |m: usize, axis: usize| {
            (cells[axis].saturating_sub(m * self.cells)).min(self.cells) as f64
        };
        let (mut sum, mut total) = (0.0f64, 0.0f64);
        for k in 0..self.dims[2] {
            for j in 0..self.dims[1] {
                for i in 0..self.dims[0] {
                    let w = covered(i, 0) * covered(j, 1) * covered(k, 2);
                    sum += w * f64::from(self.majorants[self.index(i, j, k)]);
                    total += w;
                }
            }
        }
        if total > 0.0 {
            (sum / total) as f32
        } else {
            0.0
        }
    }

    /// Fraction of macrocells that are active.
    #[must_use]
    pub fn active_fraction(&self) -> f32 {
        let active = (0..self.clearance.len())
            .filter(|&i| self.is_active(i))
            .count();
        active as f32 / self.clearance.len() as f32
    }

    /// Recomputes the activity mask for a transfer function (the cheap part of a rebuild). A
    /// macrocell is active when either the exact function or its table (the fast path's lookup)
    /// can give a non-zero opacity in its range, so skipping is exact for both sample paths.
    pub fn update_active(&mut self, exact: &RescaledTransfer, table: &TransferTable) {
        let active: Vec<bool> = self
            .ranges
            .iter()
            .map(|&(lo, hi)| exact.max_alpha(lo, hi) > 0.0 || table.max_alpha(lo, hi) > 0.0)
            .collect();
        self.set_mask(&active);
    }
}

/// The bit of a clearance code that marks an inactive macrocell.
pub(crate) const CLEARANCE_INACTIVE: u8 = 0x80;
/// The bits of a clearance code that hold the clearance (at most 127).
const CLEARANCE_DISTANCE: u8 = 0x7f;

/// For each cell of `set` (a mask over a grid of `dims` cells), 1 + the number of 3x3x3
/// erosions of the set it survives, capped at 127: the Chebyshev distance to the nearest cell
/// outside the set (cells beyond the grid count as in the set, since no segment reaches them).
/// Zero for cells outside the set. Each erosion runs separably along x, y and z; the grids are
/// small (16^3 for a 256^3 volume), and the erosions stop as soon as one changes nothing.
fn chebyshev_clearance(set: &[bool], dims: [usize; 3]) -> Vec<u8> {
    let [nx, ny, nz] = dims;
    let idx = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let mut alive = set.to_vec();
    let mut out: Vec<u8> = alive.iter().map(|&a| u8::from(a)).collect();
    let mut next = alive.clone();
    // Erode along one axis: a cell stays alive when it and both neighbours are.
    let erode = |from: &[bool], to: &mut [bool], axis: usize| {
        let n = dims[axis];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = [i, j, k];
                    let at = |d: isize| {
                        let v = c[axis] as isize + d;
                        if v < 0 || v >= n as isize {
                            return true;
                        }
                        let mut q = c;
                        q[axis] = v as usize;
                        from[idx(q[0], q[1], q[2])]
                    };
                    to[idx(i, j, k)] = at(0) && at(-1) && at(1);
                }
            }
        }
    };
    for level in 2..=CLEARANCE_DISTANCE {
        let before = alive.clone();
        erode(&alive, &mut next, 0);
        erode(&next, &mut alive, 1);
        erode(&alive, &mut next, 2);
        std::mem::swap(&mut alive, &mut next);
        if alive == before {
            // Nothing eroded (every cell left is far from the set's outside, or none is
            // left): the survivors keep surviving, so they take the cap at once.
            for (c, &a) in out.iter_mut().zip(&alive) {
                if a {
                    *c = CLEARANCE_DISTANCE;
                }
            }
            break;
        }
        for (c, &a) in out.iter_mut().zip(&alive) {
            if a {
                *c = level;
            }
        }
    }
    out
}

/// The value range of every macrocell of `cells` cells per edge, padded by `pad` voxels on
/// every side and widened for rounding: integer voxels in their own type (compiled for AVX2
/// where the CPU has it), others as floats. Both read each voxel a few times, not the
/// `((B + 3) / B)^3` of a triple loop per macrocell.
pub(super) fn ranges<T: Voxel>(
    grid: &Grid<T>,
    cells: usize,
    dims: [usize; 3],
    pad: usize,
) -> Vec<(f32, f32)> {
    let blocks = Blocks {
        lattice: grid.dims(),
        cells,
        dims,
        pad,
    };
    match T::narrow(grid.data()) {
        Narrow::U8(v) => integer_ranges(v, blocks),
        Narrow::U16(v) => integer_ranges(v, blocks),
        Narrow::I16(v) => integer_ranges(v, blocks),
        Narrow::F32(_) | Narrow::Other => float_ranges(grid.data(), blocks),
    }
}

/// [`ranges`] of integer voxels, compiled for AVX2 where the CPU has it (the same source, so
/// the same ranges; 16-bit minima are single instructions there).
fn integer_ranges<V: Voxel + Ord>(data: &[V], blocks: Blocks) -> Vec<(f32, f32)> {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx) = crate::simd::Avx2::detect() {
        // SAFETY: the token proves the CPU has the function's feature.
        return unsafe { integer_ranges_avx2(avx, data, blocks) };
    }
    integer_ranges_in(data, blocks)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn integer_ranges_avx2<V: Voxel + Ord>(
    _: crate::simd::Avx2,
    data: &[V],
    blocks: Blocks,
) -> Vec<(f32, f32)> {
    integer_ranges_in(data, blocks)
}

/// The least and greatest of `values`, `None` when there are none. Folds rather than
/// `Iterator::min`, whose "first of equals" rule keeps the loop from vectorizing.
#[inline(always)]
pub(super) fn min_max<V: Ord + Copy>(values: &[V]) -> Option<(V, V)> {
    let &first = values.first()?;
    let lo = values.iter().fold(first, |m, &v| m.min(v));
    let hi = values.iter().fold(first, |m, &v| m.max(v));
    Some((lo, hi))
}

/// A grid of blocks over a lattice, as [`ranges`] takes them: `cells` cells per block edge,
/// `dims` blocks per axis, each block's voxels padded by `pad` on every side.
#[derive(Clone, Copy, Debug)]
struct Blocks {
    /// Voxels per axis of the lattice.
    lattice: [usize; 3],
    cells: usize,
    dims: [usize; 3],
    pad: usize,
}

impl Blocks {
    /// The voxel indices block `m` spans along `axis`: its cells' corners and `pad` more on
    /// each side, clipped to the lattice (never empty).
    fn span(self, m: usize, axis: usize) -> std::ops::RangeInclusive<usize> {
        let lo = (m * self.cells).saturating_sub(self.pad);
        let hi = ((m + 1) * self.cells + self.pad).min(self.lattice[axis] - 1);
        lo..=hi
    }
}

/// A voxel range widened by a relative 1e-5 for the interpolation's rounding; an empty range
/// (no finite voxel) stays empty, since padding it would make it NaN.
fn widened((lo, hi): (f32, f32)) -> (f32, f32) {
    if lo > hi {
        return (f32::INFINITY, f32::NEG_INFINITY);
    }
    let pad = 1e-5 * lo.abs().max(hi.abs()).max(1.0);
    (lo - pad, hi + pad)
}

/// [`ranges`] of integer voxels: for each row of macrocells `(j, k)`, the voxel rows of its y-
/// and z-spans are folded into one row of minima and one of maxima, element by element over
/// whole rows (which vectorizes), and each macrocell takes the range of its x-span of those.
/// Each voxel is read about `((B + 3) / B)^2` times.
#[inline(always)]
fn integer_ranges_in<V: Voxel + Ord>(data: &[V], blocks: Blocks) -> Vec<(f32, f32)> {
    let [nx, ny, _] = blocks.lattice;
    let dims = blocks.dims;
    let mut out = Vec::with_capacity(dims.iter().product());
    let (mut lo, mut hi) = (data[..nx].to_vec(), data[..nx].to_vec());
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            let starts = blocks
                .span(k, 2)
                .flat_map(|z| blocks.span(j, 1).map(move |y| (z * ny + y) * nx));
            for (r, start) in starts.enumerate() {
                let row = &data[start..][..nx];
                if r == 0 {
                    lo.copy_from_slice(row);
                    hi.copy_from_slice(row);
                    continue;
                }
                for (l, &v) in lo.iter_mut().zip(row) {
                    *l = (*l).min(v);
                }
                for (h, &v) in hi.iter_mut().zip(row) {
                    *h = (*h).max(v);
                }
            }
            for i in 0..dims[0] {
                let xs = blocks.span(i, 0);
                let l = lo[xs.clone()]
                    .iter()
                    .fold(lo[*xs.start()], |m, &v| m.min(v));
                let h = hi[xs.clone()]
                    .iter()
                    .fold(hi[*xs.start()], |m, &v| m.max(v));
                out.push(widened((l.to_f32(), h.to_f32())));
            }
        }
    }
    out
}

/// [`ranges`] of voxels taken as floats, in two separable passes per layer of macrocells: first
/// the range of each voxel row's x-span, then the ranges of those row results over each
/// macrocell's y- and z-span. One layer's row results (the slices its z-span covers) are kept
/// at a time, so the extra memory is a few hundred KiB. `f32::min`/`max` skip NaN, so NaN
/// voxels do not widen (or poison) a range.
fn float_ranges<V: Voxel>(data: &[V], blocks: Blocks) -> Vec<(f32, f32)> {
    let [nx, ny, _] = blocks.lattice;
    let (dims, span) = (blocks.dims, |m: usize, axis: usize| blocks.span(m, axis));
    let empty = (f32::INFINITY, f32::NEG_INFINITY);
    let fold = |acc: (f32, f32), (lo, hi): (f32, f32)| (acc.0.min(lo), acc.1.max(hi));
    let mut out = Vec::with_capacity(dims.iter().product());
    let mut rows: Vec<(f32, f32)> = Vec::new();
    for k in 0..dims[2] {
        let zs = span(k, 2);
        rows.clear();
        for z in zs.clone() {
            for y in 0..ny {
                let row = &data[(z * ny + y) * nx..][..nx];
                for i in 0..dims[0] {
                    let values = row[span(i, 0)].iter().map(|v| v.to_f32());
                    rows.push(values.fold(empty, |acc, v| fold(acc, (v, v))));
                }
            }
        }
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let mut range = empty;
                for zi in 0..zs.clone().count() {
                    for y in span(j, 1) {
                        range = fold(range, rows[(zi * ny + y) * dims[0] + i]);
                    }
                }
                out.push(widened(range));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::TransferTable;
    use crate::volume::classify::transfer::white_transfer;

    /// The plain triple loop the separable passes replace.
    fn brute_force(grid: &Grid<f32>, cells: usize, dims: [usize; 3]) -> Vec<(f32, f32)> {
        let n = grid.dims();
        let span = |m: usize, axis: usize| {
            (m * cells).saturating_sub(1)..=((m + 1) * cells + 1).min(n[axis] - 1)
        };
        let mut out = Vec::new();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for z in span(k, 2) {
                        for y in span(j, 1) {
                            for x in span(i, 0) {
                                lo = lo.min(grid.at(x, y, z));
                                hi = hi.max(grid.at(x, y, z));
                            }
                        }
                    }
                    let pad = 1e-5 * lo.abs().max(hi.abs()).max(1.0);
                    out.push((lo - pad, hi + pad));
                }
            }
        }
        out
    }

    #[test]
    fn separable_ranges_equal_the_brute_force_ones() {
        let dims = [13, 9, 22];
        let count: usize = dims.iter().product();
        let data: Vec<f32> = (0..count)
            .map(|i| ((i * 7919) % 1013) as f32 - 500.0)
            .collect();
        let grid = Grid::new(dims, data).unwrap();
        for cells in [1, 2, 4, 8] {
            let m = MacrocellGrid::build(&VoxelData::F32(grid.clone()), cells);
            let expected = brute_force(&grid, cells, m.dims());
            assert_eq!(m.ranges, expected, "cells {cells}");
        }
    }

    #[test]
    fn coarsened_ranges_hold_their_children() {
        let dims = [40, 23, 35];
        let count: usize = dims.iter().product();
        let data: Vec<f32> = (0..count).map(|i| ((i * 7919) % 1013) as f32).collect();
        let fine = MacrocellGrid::build(&VoxelData::F32(Grid::new(dims, data).unwrap()), 4);
        for factor in [2, 3, 8] {
            let coarse = fine.coarsened(factor);
            assert_eq!(coarse.cells(), 4 * factor);
            assert_eq!(coarse.dims(), dims.map(|n| (n - 1).div_ceil(4 * factor)));
            for k in 0..fine.dims()[2] {
                for j in 0..fine.dims()[1] {
                    for i in 0..fine.dims()[0] {
                        let (lo, hi) = fine.range(fine.index(i, j, k));
                        let parent = coarse.index(i / factor, j / factor, k / factor);
                        let (c_lo, c_hi) = coarse.range(parent);
                        assert!(c_lo <= lo && hi <= c_hi, "factor {factor} ({i}, {j}, {k})");
                    }
                }
            }
        }
    }

    #[test]
    fn integer_ranges_equal_the_brute_force_ones() {
        // Rows longer than a vector of 16-bit lanes, and axes that are no multiple of the
        // macrocell: each integer type's pass against the triple loop over the same values.
        let dims = [37, 11, 20];
        let count: usize = dims.iter().product();
        let values: Vec<i32> = (0..count).map(|i| ((i * 7919) % 1013) as i32).collect();
        let as_float = |v: &[i32], shift: i32| {
            Grid::new(dims, v.iter().map(|&x| (x + shift) as f32).collect()).unwrap()
        };
        let narrow: Vec<u8> = values.iter().map(|&v| (v / 4) as u8).collect();
        let narrow_values: Vec<i32> = narrow.iter().map(|&v| i32::from(v)).collect();
        let grids = [
            (
                VoxelData::U8(Grid::new(dims, narrow).unwrap()),
                as_float(&narrow_values, 0),
            ),
            (
                VoxelData::U16(
                    Grid::new(dims, values.iter().map(|&v| v as u16).collect()).unwrap(),
                ),
                as_float(&values, 0),
            ),
            (
                VoxelData::I16(
                    Grid::new(dims, values.iter().map(|&v| (v - 600) as i16).collect()).unwrap(),
                ),
                as_float(&values, -600),
            ),
        ];
        for (data, float) in &grids {
            for cells in [1, 4, 16] {
                let m = MacrocellGrid::build(data, cells);
                let expected = brute_force(float, cells, m.dims());
                assert_eq!(m.ranges, expected, "cells {cells}");
                // The baseline instantiation too (the dispatch takes AVX2 where it can).
                let blocks = Blocks {
                    lattice: data.dims(),
                    cells,
                    dims: m.dims(),
                    pad: 1,
                };
                let portable = match data {
                    VoxelData::U8(g) => integer_ranges_in(g.data(), blocks),
                    VoxelData::U16(g) => integer_ranges_in(g.data(), blocks),
                    VoxelData::I16(g) => integer_ranges_in(g.data(), blocks),
                    _ => unreachable!("the grids above are 8- and 16-bit"),
                };
                assert_eq!(portable, expected, "cells {cells}");
            }
        }
    }

    #[test]
    fn ranges_cover_their_voxels_and_the_mask_follows_the_transfer_function() {
        // 17 voxels per axis = 16 cells = 2 macrocells of 8; value = x.
        let n = 17;
        let data: Vec<f32> = (0..n * n * n).map(|i| (i % n) as f32).collect();
        let v = VoxelData::F32(Grid::new([n, n, n], data).unwrap());
        let mut m = MacrocellGrid::build(&v, 8);
        assert_eq!(m.dims(), [2, 2, 2]);
        let (lo, hi) = m.range(m.index(0, 0, 0));
        assert!(lo <= 0.0 && (9.0..9.01).contains(&hi), "{lo} {hi}");
        let (lo, hi) = m.range(m.index(1, 1, 1));
        assert!(lo <= 7.0 && lo > 6.99 && hi >= 16.0, "{lo} {hi}");
        // Opaque only above 12: the x = 0 macrocells (values up to 9) are inactive.
        let tf = white_transfer(&[(0.0, 0.0), (12.0, 0.0), (13.0, 1.0)]);
        let exact = tf.rescale(0.5);
        m.update_active(&exact, &TransferTable::new(&exact));
        assert!(!m.is_active(m.index(0, 1, 0)));
        assert!(m.is_active(m.index(1, 0, 1)));
        assert_eq!(m.active_fraction(), 0.5);
    }

    #[test]
    fn macrocells_of_only_nan_voxels_are_empty_inactive_and_hold_no_medium() {
        // Half the voxels NaN (z < 8 of 17): those macrocells see no value at all.
        let n = 17;
        let data: Vec<f32> = (0..n * n * n)
            .map(|i| if i / (n * n) < 8 { f32::NAN } else { 1.0 })
            .collect();
        let v = VoxelData::F32(Grid::new([n, n, n], data).unwrap());
        let mut m = MacrocellGrid::build(&v, 4);
        let tf = white_transfer(&[(0.0, 1.0), (1.0, 1.0)]);
        let exact = tf.rescale(0.5);
        m.update_active(&exact, &TransferTable::new(&exact));
        m.update_majorants(&tf, 1.0);
        let (nan_only, finite) = (m.index(0, 0, 0), m.index(0, 0, 3));
        assert_eq!(m.range(nan_only), (f32::INFINITY, f32::NEG_INFINITY));
        assert!(!m.is_active(nan_only));
        assert_eq!(m.majorant(nan_only), 0.0);
        assert!(m.is_active(finite) && m.majorant(finite) == 1.0);
        assert_eq!(m.global_majorant(), 1.0);
    }
}
