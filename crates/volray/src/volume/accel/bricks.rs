//! Range bricks: the value range of every small block of lattice cells, finer than the
//! macrocells, for the sinks that skip by value range ([`Skip::Range`]: maximum and minimum
//! projections, isosurfaces). The walk asks them once per packet of samples, inside one run,
//! so a fine grid costs a few loads per packet rather than a run per macrocell.
//!
//! [`Skip::Range`]: crate::integrator::walk

use super::macrocell::ranges;
use crate::volume::VoxelData;
use crate::with_grid;

/// Lattice cells per brick edge: a packet at the default half-cell step spans under four cells,
/// so it meets one or two bricks per axis; the ranges take 8 bytes per 64 cells.
pub const BRICK_CELLS: usize = 4;

/// The value range of each brick of [`BRICK_CELLS`]^3 cells: brick `(i, j, k)` holds cells
/// `[i * B, (i + 1) * B)` per axis, whose trilinear samples are convex combinations of voxels
/// `i * B ..= (i + 1) * B`; the range of those voxels (widened by a relative 1e-5 for the
/// rounding of the interpolation) bounds them. No padding is needed: the walk names each
/// sample's cell exactly, as the sampler located it.
#[derive(Clone, Debug, PartialEq)]
pub struct RangeBricks {
    dims: [usize; 3],
    ranges: Vec<(f32, f32)>,
}

impl RangeBricks {
    /// The bricks of `data`.
    #[must_use]
    pub fn build(data: &VoxelData) -> Self {
        let n = data.dims();
        let dims = n.map(|n| n.saturating_sub(1).div_ceil(BRICK_CELLS).max(1));
        let ranges = with_grid!(data, g => ranges(g, BRICK_CELLS, dims, 0));
        RangeBricks { dims, ranges }
    }

    /// Bricks per axis.
    #[cfg(test)]
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The value range of every trilinear sample in the cells between `first` and `last`
    /// (cell indices per axis, in either order): the union of the ranges of the bricks that
    /// box covers. A straight segment of samples from one cell to another stays in the box of
    /// the two, so this bounds every sample between them.
    #[must_use]
    #[inline(always)]
    pub fn range_between(&self, first: [i32; 3], last: [i32; 3]) -> (f32, f32) {
        let brick =
            |c: i32, axis: usize| (c.max(0) as usize / BRICK_CELLS).min(self.dims[axis] - 1);
        let a = [0, 1, 2].map(|axis| brick(first[axis], axis));
        let b = [0, 1, 2].map(|axis| brick(last[axis], axis));
        if a == b {
            // Most packets lie in one brick.
            return self.ranges[(a[2] * self.dims[1] + a[1]) * self.dims[0] + a[0]];
        }
        self.range_of_box(a, b)
    }

    /// The union of the ranges of the bricks in the box with corners `a` and `b`.
    #[inline(never)]
    fn range_of_box(&self, a: [usize; 3], b: [usize; 3]) -> (f32, f32) {
        let span = |axis: usize| a[axis].min(b[axis])..=a[axis].max(b[axis]);
        let mut range = (f32::INFINITY, f32::NEG_INFINITY);
        for k in span(2) {
            for j in span(1) {
                let row = (k * self.dims[1] + j) * self.dims[0];
                for i in span(0) {
                    let (lo, hi) = self.ranges[row + i];
                    range = (range.0.min(lo), range.1.max(hi));
                }
            }
        }
        range
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::{Grid, sampler};

    /// Every trilinear sample between two cells lies in the range of the bricks between them.
    #[test]
    fn brick_ranges_bound_every_sample_between_two_cells() {
        let n = [11usize, 9, 7];
        let values: Vec<f32> = (0..n.iter().product::<usize>())
            .map(|i| ((i * 7919) % 101) as f32 - 50.0)
            .collect();
        let grid = Grid::new(n, values).unwrap();
        let bricks = RangeBricks::build(&VoxelData::F32(grid.clone()));
        assert_eq!(bricks.dims(), [3, 2, 2]);
        let mut state = 12345u32;
        let mut next = || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..2000 {
            let a = [next() * 10.0, next() * 8.0, next() * 6.0];
            let b = [next() * 10.0, next() * 8.0, next() * 6.0];
            let cell = |p: [f32; 3]| [0, 1, 2].map(|i| (p[i] as i32).min(n[i] as i32 - 2));
            let (lo, hi) = bricks.range_between(cell(a), cell(b));
            for s in 0..=16 {
                let f = s as f32 / 16.0;
                let p = [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * f);
                let v = sampler::trilinear(&grid, crate::math::Vec3::new(p[0], p[1], p[2]));
                assert!(lo <= v && v <= hi, "{v} outside [{lo}, {hi}]");
            }
        }
        // A single brick's range is that of its own voxels, 0..=4 per axis.
        let own = (0..5usize)
            .flat_map(|z| (0..5usize).flat_map(move |y| (0..5usize).map(move |x| (x, y, z))))
            .map(|(x, y, z)| grid.data()[x + n[0] * (y + n[1] * z)]);
        let (lo0, hi0) = own.fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (lo, hi) = bricks.range_between([3, 0, 2], [0, 3, 0]);
        assert!(
            (lo - lo0).abs() < 1e-3 && (hi - hi0).abs() < 1e-3,
            "{lo} {hi} {lo0} {hi0}"
        );
    }
}
