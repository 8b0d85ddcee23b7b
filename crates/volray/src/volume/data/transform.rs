//! A move of a volume in the world (the scene file's `transform`).

use crate::math::{Mat3, Vec3};

/// A move of a volume in the world: `world = translate + rotate * (scale * p)`, the scale per
/// axis of the world (uniform for a rotated lattice, which a non-uniform scale would shear).
///
/// ```
/// use volray::math::{Aabb, Mat3, Vec3};
/// use volray::volume::{Lattice, Transform};
///
/// let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
/// let transform = Transform {
///     translate: Vec3::new(0.0, 0.0, 5.0),
///     rotate: Mat3::from_rotation_z(std::f32::consts::FRAC_PI_4),
///     scale: Vec3::splat(2.0),
/// };
/// let moved = lattice.transformed(&transform).unwrap();
/// assert!(!moved.is_axis_aligned());
/// assert!((moved.origin() - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-6);
/// assert!((moved.cellsize() - Vec3::splat(2.0)).length() < 1e-5);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Added last.
    pub translate: Vec3,
    /// A rotation (orthonormal, determinant 1; any matrix that keeps the lattice's axes
    /// orthogonal is accepted, its column lengths scaling them).
    pub rotate: Mat3,
    /// Per-axis factors, applied first.
    pub scale: Vec3,
}

impl Default for Transform {
    /// No move at all.
    fn default() -> Self {
        Transform {
            translate: Vec3::ZERO,
            rotate: Mat3::IDENTITY,
            scale: Vec3::ONE,
        }
    }
}
