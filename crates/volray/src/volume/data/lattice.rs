//! Where a lattice sits in the world: an affine map from index space (spacing, origin,
//! rotation) that keeps the lattice's cells rectangular boxes.

use crate::error::{Error, Result};
use crate::math::{Aabb, Mat3, Ray, Vec3};
use crate::volume::{LANES, Transform};

/// The placement of an `nx x ny x nz` lattice in the world: lattice point `(i, j, k)` sits at
/// `origin + i * axes[0] + j * axes[1] + k * axes[2]`, where the three axes are orthogonal (a
/// rotation, possibly with a reflection, times the per-axis spacing).
///
/// The walkers march in the lattice's own frame, the world rotated so the lattice is an
/// axis-aligned box: there lattice point `l` sits at `local.min + l * cellsize`. An axis-aligned
/// lattice's frame is the world itself (no rotation is stored, and every position is computed
/// exactly as without placement); a rotated one's positions cost one matrix product per ray,
/// and its gradients one per sample.
///
/// Invariant: every axis has at least 2 lattice points and a positive finite spacing, so
/// `cellsize` is finite and non-zero. Lattice coordinates are continuous: `(0, 0, 0)` is the
/// first voxel, `(n - 1)` the last.
///
/// ```
/// use volray::math::{Aabb, Vec3};
/// use volray::volume::Lattice;
///
/// let box_ = Aabb::new(Vec3::ZERO, Vec3::new(2.0, 4.0, 1.0));
/// let lattice = Lattice::new(box_, [3, 5, 2]).unwrap();
/// assert_eq!(lattice.cellsize(), Vec3::ONE);
/// assert_eq!(lattice.lattice_from_world(Vec3::new(1.0, 2.0, 0.5)), Vec3::new(1.0, 2.0, 0.5));
///
/// // The same lattice turned a quarter about z: its x axis now points along world y.
/// let turned = Lattice::from_axes([3, 5, 2], Vec3::ZERO, [Vec3::Y, -Vec3::X, Vec3::Z]).unwrap();
/// let p = turned.world_from_lattice(Vec3::new(2.0, 0.0, 0.0));
/// assert!((p - Vec3::new(0.0, 2.0, 0.0)).length() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lattice {
    dims: [usize; 3],
    cellsize: Vec3,
    /// The lattice's box in its own frame.
    local: Aabb,
    /// `world = rotation * local`; `None` for the identity.
    rotation: Option<Mat3>,
    /// The world box around the lattice (the lattice itself when it is axis-aligned).
    bounds: Aabb,
}

/// How far from orthogonal (the cosine of the angle between two axes) lattice axes may be:
/// float headers store directions to about 7 digits.
const ORTHOGONAL_COSINE: f32 = 1e-4;

impl Lattice {
    /// The axis-aligned lattice of `dims` points spanning `bounds`; `None` when an axis has
    /// fewer than 2 points or the box is flat (or not finite) along an axis.
    #[must_use]
    pub fn new(bounds: Aabb, dims: [usize; 3]) -> Option<Self> {
        if dims.iter().any(|&n| n < 2) {
            return None;
        }
        let cellsize = bounds.extent() / cells(dims);
        (cellsize.min_element() > 0.0 && cellsize.is_finite()).then_some(Lattice {
            dims,
            cellsize,
            local: bounds,
            rotation: None,
            bounds,
        })
    }

    /// The lattice of `dims` points with point 0 at `origin` and one index step along axis `a`
    /// moving by `axes[a]` (NRRD's space directions, the columns of NIfTI's sform). Errors
    /// unless every axis has 2 points or more and the axes are finite, non-zero and orthogonal
    /// (a sheared lattice, whose cells are not boxes, is not supported).
    pub fn from_axes(dims: [usize; 3], origin: Vec3, axes: [Vec3; 3]) -> Result<Self> {
        if dims.iter().any(|&n| n < 2) {
            return Err(Error::Invalid(format!(
                "a lattice needs at least 2 points on every axis, got {}x{}x{}",
                dims[0], dims[1], dims[2]
            )));
        }
        let spacing = Vec3::new(axes[0].length(), axes[1].length(), axes[2].length());
        if !(origin.is_finite() && spacing.is_finite() && spacing.min_element() > 0.0) {
            return Err(Error::Invalid(format!(
                "lattice origin {origin} and axes {axes:?} must be finite and non-zero"
            )));
        }
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            let cosine = axes[a].dot(axes[b]) / (spacing[a] * spacing[b]);
            if cosine.abs() > ORTHOGONAL_COSINE {
                return Err(Error::Invalid(format!(
                    "lattice axes {a} and {b} are not orthogonal (cosine {cosine}): sheared \
                     lattices are not supported"
                )));
            }
        }
        let extent = cells(dims) * spacing;
        if axes_are_world_axes(axes) {
            let bounds = Aabb::new(origin, origin + extent);
            return Lattice::new(bounds, dims).ok_or_else(|| {
                Error::Invalid(format!("the lattice's extent {extent} is not finite"))
            });
        }
        let rotation = orthonormalize(Mat3::from_cols(
            axes[0] / spacing[0],
            axes[1] / spacing[1],
            axes[2] / spacing[2],
        ));
        let local_min = rotation.transpose() * origin;
        let local = Aabb::new(local_min, local_min + extent);
        if !local.max.is_finite() {
            return Err(Error::Invalid(format!(
                "the lattice's extent {extent} is not finite"
            )));
        }
        Ok(Lattice {
            dims,
            cellsize: spacing,
            local,
            rotation: Some(rotation),
            bounds: world_box(rotation, local),
        })
    }

    /// The lattice moved by `transform` (scaled, then rotated, then translated). Errors when
    /// the result is not a lattice: a non-uniform scale of a rotated lattice shears it.
    pub fn transformed(&self, transform: &Transform) -> Result<Self> {
        let map = |p: Vec3| transform.translate + transform.rotate * (transform.scale * p);
        let origin = map(self.origin());
        let axes = self
            .axes()
            .map(|a| transform.rotate * (transform.scale * a));
        Lattice::from_axes(self.dims, origin, axes)
    }

    /// The lattice of the `dims` points starting at point `lo` of this one: the same frame and
    /// spacing bit for bit (so steps and gradients computed in either agree exactly), only its
    /// box moved. `None` when the window leaves the lattice or has fewer than 2 points on an
    /// axis.
    #[must_use]
    pub fn window(&self, lo: [usize; 3], dims: [usize; 3]) -> Option<Self> {
        let fits = (0..3).all(|a| dims[a] >= 2 && lo[a] + dims[a] <= self.dims[a]);
        if !fits {
            return None;
        }
        let hi = std::array::from_fn(|a| lo[a] + dims[a] - 1);
        let local = self.local_box_of_points(lo, hi);
        let bounds = match self.rotation {
            None => local,
            Some(r) => world_box(r, local),
        };
        Some(Lattice {
            dims,
            cellsize: self.cellsize,
            local,
            rotation: self.rotation,
            bounds,
        })
    }

    /// The box in the lattice's frame from point `lo` to point `hi` (inclusive). A face on
    /// the lattice's own face is that face exactly, and an inner face `i` is always
    /// `local.min + i * cellsize`, so boxes that meet share the face's coordinate bit for bit.
    #[must_use]
    pub(crate) fn local_box_of_points(&self, lo: [usize; 3], hi: [usize; 3]) -> Aabb {
        let face = |a: usize, i: usize| {
            if i == 0 {
                self.local.min[a]
            } else if i + 1 == self.dims[a] {
                self.local.max[a]
            } else {
                self.local.min[a] + i as f32 * self.cellsize[a]
            }
        };
        let min = Vec3::new(face(0, lo[0]), face(1, lo[1]), face(2, lo[2]));
        let max = Vec3::new(face(0, hi[0]), face(1, hi[1]), face(2, hi[2]));
        Aabb::new(min, max)
    }

    /// The world box around the lattice (the lattice's own box when it is axis-aligned).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Lattice points per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The spacing: world size of one cell along each lattice axis.
    #[must_use]
    pub fn cellsize(&self) -> Vec3 {
        self.cellsize
    }

    /// True when the lattice axes are the world's, in the same directions.
    #[must_use]
    pub fn is_axis_aligned(&self) -> bool {
        self.rotation.is_none()
    }

    /// World position of lattice point 0.
    #[must_use]
    pub fn origin(&self) -> Vec3 {
        self.world_from_local(self.local.min)
    }

    /// The world step of one index along each lattice axis (orthogonal, of the spacing's
    /// lengths).
    #[must_use]
    pub fn axes(&self) -> [Vec3; 3] {
        let r = self.rotation.unwrap_or(Mat3::IDENTITY);
        [0, 1, 2].map(|a| r.col(a) * self.cellsize[a])
    }

    /// Continuous lattice coordinates of the world point `p`.
    #[must_use]
    #[inline]
    pub fn lattice_from_world(&self, p: Vec3) -> Vec3 {
        (self.local_from_world(p) - self.local.min) / self.cellsize
    }

    /// World position of continuous lattice coordinates `l`.
    #[must_use]
    pub fn world_from_lattice(&self, l: Vec3) -> Vec3 {
        self.world_from_local(self.local.min + l * self.cellsize)
    }

    /// The lattice's box in its own frame.
    #[must_use]
    pub(crate) fn local_bounds(&self) -> Aabb {
        self.local
    }

    /// The point or direction `v` in the lattice's frame.
    #[must_use]
    #[inline]
    pub(crate) fn local_from_world(&self, v: Vec3) -> Vec3 {
        match &self.rotation {
            None => v,
            Some(r) => r.transpose() * v,
        }
    }

    /// The point or direction `v` of the lattice's frame in the world.
    #[must_use]
    #[inline]
    pub(crate) fn world_from_local(&self, v: Vec3) -> Vec3 {
        match &self.rotation {
            None => v,
            Some(r) => *r * v,
        }
    }

    /// A packet's vectors of the lattice's frame (one per lane) in the world. Inlined into the
    /// packet kernels, where the lane loops become vector code.
    #[must_use]
    #[inline(always)]
    pub(crate) fn world_from_local_lanes(&self, v: [[f32; LANES]; 3]) -> [[f32; LANES]; 3] {
        let Some(r) = &self.rotation else { return v };
        let mut out = [[0.0f32; LANES]; 3];
        for (axis, row) in out.iter_mut().enumerate() {
            let m = r.row(axis);
            for (i, x) in row.iter_mut().enumerate() {
                *x = m.x * v[0][i] + m.y * v[1][i] + m.z * v[2][i];
            }
        }
        out
    }

    /// The rotation from the lattice's frame to the world, `None` for the identity.
    #[must_use]
    #[inline]
    pub(crate) fn rotation(&self) -> Option<&Mat3> {
        self.rotation.as_ref()
    }

    /// `ray` in the lattice's frame: the same `t` reaches the same point (the rotation keeps the
    /// direction's length), so intervals found there hold in the world.
    #[must_use]
    #[inline]
    pub(crate) fn local_ray(&self, ray: &Ray) -> Ray {
        match &self.rotation {
            None => *ray,
            Some(r) => {
                let to_local = r.transpose();
                Ray {
                    origin: to_local * ray.origin,
                    dir: to_local * ray.dir,
                }
            }
        }
    }

    /// Lattice coordinates moved by the world vector `v`.
    #[must_use]
    #[inline]
    pub(crate) fn lattice_step(&self, v: Vec3) -> Vec3 {
        self.local_from_world(v) / self.cellsize
    }
}

/// The lattice cells per axis, as floats.
fn cells(dims: [usize; 3]) -> Vec3 {
    Vec3::new(
        dims[0] as f32 - 1.0,
        dims[1] as f32 - 1.0,
        dims[2] as f32 - 1.0,
    )
}

/// True when each axis points along the world axis of its index, positively.
fn axes_are_world_axes(axes: [Vec3; 3]) -> bool {
    (0..3).all(|a| {
        (0..3).all(|b| {
            if a == b {
                axes[a][b] > 0.0
            } else {
                axes[a][b] == 0.0
            }
        })
    })
}

/// The orthonormal matrix nearest `m`'s columns (Gram-Schmidt, the third column keeping its
/// side, so a reflection stays one): headers store directions to a few digits, and a rotation
/// must keep lengths for `t` to mean the same in the lattice's frame.
fn orthonormalize(m: Mat3) -> Mat3 {
    let x = m.x_axis.normalize();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize();
    let z = x.cross(y);
    let z = if z.dot(m.z_axis) < 0.0 { -z } else { z };
    Mat3::from_cols(x, y, z)
}

/// The world box around the box `local` of a frame rotated by `r`.
fn world_box(r: Mat3, local: Aabb) -> Aabb {
    let c = (local.min + local.max) * 0.5;
    let h = (local.max - local.min) * 0.5;
    let abs = Mat3::from_cols(r.x_axis.abs(), r.y_axis.abs(), r.z_axis.abs());
    let (wc, wh) = (r * c, abs * h);
    Aabb::new(wc - wh, wc + wh)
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

    #[test]
    fn world_axes_give_the_axis_aligned_lattice() {
        let axes = [Vec3::X * 0.5, Vec3::Y * 2.0, Vec3::Z];
        let l = Lattice::from_axes([3, 2, 5], Vec3::new(1.0, 2.0, 3.0), axes).unwrap();
        assert!(l.is_axis_aligned());
        let b = Aabb::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(2.0, 4.0, 7.0));
        assert_eq!(l, Lattice::new(b, [3, 2, 5]).unwrap());
    }

    #[test]
    fn oriented_lattices_map_both_ways() {
        let r = Mat3::from_axis_angle(Vec3::new(1.0, 2.0, -0.5).normalize(), 0.7);
        let spacing = Vec3::new(0.5, 1.5, 2.0);
        let axes = [0, 1, 2].map(|a| r.col(a) * spacing[a]);
        let origin = Vec3::new(-3.0, 4.0, 1.0);
        let l = Lattice::from_axes([4, 6, 3], origin, axes).unwrap();
        assert!(!l.is_axis_aligned());
        assert!((l.cellsize() - spacing).length() < 1e-6);
        for p in [
            Vec3::ZERO,
            Vec3::new(3.0, 5.0, 2.0),
            Vec3::new(1.25, 0.5, 1.75),
        ] {
            let w = origin + axes[0] * p.x + axes[1] * p.y + axes[2] * p.z;
            assert!((l.world_from_lattice(p) - w).length() < 1e-5, "{p}");
            assert!((l.lattice_from_world(w) - p).length() < 1e-5, "{p}");
            // Every lattice point lies in the world box.
            let b = l.bounds();
            assert!(w.cmpge(b.min - 1e-5).all() && w.cmple(b.max + 1e-5).all());
        }
        // A mirrored lattice (left-handed axes) is a lattice too.
        let mirrored = [axes[0], axes[1], -axes[2]];
        let m = Lattice::from_axes([4, 6, 3], origin, mirrored).unwrap();
        let p = Vec3::new(1.0, 2.0, 2.0);
        let w = origin + mirrored[0] + mirrored[1] * 2.0 + mirrored[2] * 2.0;
        assert!((m.world_from_lattice(p) - w).length() < 1e-5);
    }

    #[test]
    fn sheared_flat_and_thin_lattices_are_refused() {
        let origin = Vec3::ZERO;
        let sheared = [Vec3::X, Vec3::new(0.1, 1.0, 0.0), Vec3::Z];
        assert!(Lattice::from_axes([2, 2, 2], origin, sheared).is_err());
        let flat = [Vec3::X, Vec3::ZERO, Vec3::Z];
        assert!(Lattice::from_axes([2, 2, 2], origin, flat).is_err());
        let nan = [Vec3::X, Vec3::Y, Vec3::new(0.0, 0.0, f32::NAN)];
        assert!(Lattice::from_axes([2, 2, 2], origin, nan).is_err());
        assert!(Lattice::from_axes([2, 1, 2], origin, [Vec3::X, Vec3::Y, Vec3::Z]).is_err());
    }

    #[test]
    fn rays_keep_their_parameter_in_the_lattice_frame() {
        let r = Mat3::from_rotation_y(0.4) * Mat3::from_rotation_x(-1.1);
        let axes = [0, 1, 2].map(|a| r.col(a) * 0.25);
        let l = Lattice::from_axes([9, 9, 9], Vec3::new(0.3, -0.2, 0.1), axes).unwrap();
        let ray = Ray::new(Vec3::new(-2.0, 1.0, 0.5), Vec3::new(1.0, -0.4, 0.2));
        let local = l.local_ray(&ray);
        for t in [0.0, 0.7, 3.2] {
            let via_local = (local.at(t) - l.local_bounds().min) / l.cellsize();
            assert!((via_local - l.lattice_from_world(ray.at(t))).length() < 1e-5);
        }
        let moved = l.transformed(&Transform {
            scale: Vec3::new(1.0, 2.0, 1.0),
            ..Transform::default()
        });
        assert!(
            moved.is_err(),
            "a non-uniform scale shears a rotated lattice"
        );
    }
}
