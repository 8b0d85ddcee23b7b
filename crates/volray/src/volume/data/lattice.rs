//! Where a lattice sits in the world: voxel 0 at `min`, the last voxel at `max`.

use crate::math::{Aabb, Vec3};

/// The placement of an `nx x ny x nz` lattice in a world box.
///
/// Invariant: every axis has at least 2 lattice points, so `cellsize` is finite and non-zero:
/// `cellsize = (max - min) / (n - 1)` per axis. Lattice coordinates are continuous: `(0, 0, 0)`
/// is the first voxel, `(n - 1)` the last.
///
/// ```
/// use volray::math::{Aabb, Vec3};
/// use volray::volume::Lattice;
///
/// let box_ = Aabb::new(Vec3::ZERO, Vec3::new(2.0, 4.0, 1.0));
/// let lattice = Lattice::new(box_, [3, 5, 2]).unwrap();
/// assert_eq!(lattice.cellsize(), Vec3::ONE);
/// assert_eq!(lattice.lattice_from_world(Vec3::new(1.0, 2.0, 0.5)), Vec3::new(1.0, 2.0, 0.5));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    bounds: Aabb,
    dims: [usize; 3],
    cellsize: Vec3,
}

impl Lattice {
    /// The lattice of `dims` points spanning `bounds`; `None` when an axis has fewer than 2
    /// points or the box is flat along an axis.
    #[must_use]
    pub fn new(bounds: Aabb, dims: [usize; 3]) -> Option<Self> {
        if dims.iter().any(|&n| n < 2) {
            return None;
        }
        let cells = Vec3::new(
            dims[0] as f32 - 1.0,
            dims[1] as f32 - 1.0,
            dims[2] as f32 - 1.0,
        );
        let cellsize = bounds.extent() / cells;
        (cellsize.min_element() > 0.0 && cellsize.is_finite()).then_some(Lattice {
            bounds,
            dims,
            cellsize,
        })
    }

    /// The world box the lattice spans.
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Lattice points per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// World size of one cell per axis.
    #[must_use]
    pub fn cellsize(&self) -> Vec3 {
        self.cellsize
    }

    /// Continuous lattice coordinates of the world point `p`.
    #[must_use]
    #[inline]
    pub fn lattice_from_world(&self, p: Vec3) -> Vec3 {
        (p - self.bounds.min) / self.cellsize
    }

    /// World position of continuous lattice coordinates `l`.
    #[must_use]
    pub fn world_from_lattice(&self, l: Vec3) -> Vec3 {
        self.bounds.min + l * self.cellsize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_voxel_at_min_last_at_max() {
        let b = Aabb::new(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(1.0, 4.0, 3.0));
        let l = Lattice::new(b, [3, 5, 2]).unwrap();
        assert_eq!(l.cellsize(), Vec3::new(1.0, 1.0, 1.0));
        assert_eq!(l.lattice_from_world(b.min), Vec3::ZERO);
        assert_eq!(l.lattice_from_world(b.max), Vec3::new(2.0, 4.0, 1.0));
        assert_eq!(l.world_from_lattice(Vec3::new(2.0, 4.0, 1.0)), b.max);
        assert!(Lattice::new(b, [1, 5, 2]).is_none());
    }
}
