//! The one rule for starting secondary rays (shadow, reflection) at a surface.
//!
//! A hit point computed in f32 lies within a few ulps of the true surface, on either side. A ray
//! started exactly there can hit the same surface again ("shadow acne"). Rather than scattering
//! epsilons through the code, every secondary ray moves its origin off the surface along the
//! geometric normal, to the side the new ray leaves towards, by a distance that grows with the
//! magnitude of the coordinates (f32 error is relative): `RELATIVE_OFFSET * (1 + max|p_i|)`.

use super::Ray;
use glam::Vec3;

/// Relative size of the offset: 2^-13 of the coordinate magnitude, well above f32 rounding error
/// of intersection routines (about 2^-20 relative) and far below any feature size of a scene.
const RELATIVE_OFFSET: f32 = 1.0 / 8192.0;

/// `p` moved off the surface with geometric normal `n` towards the side `dir` points to.
#[must_use]
pub fn offset_origin(p: Vec3, n: Vec3, dir: Vec3) -> Vec3 {
    let magnitude = RELATIVE_OFFSET * (1.0 + p.abs().max_element());
    if n.dot(dir) >= 0.0 {
        p + magnitude * n
    } else {
        p - magnitude * n
    }
}

/// A secondary ray leaving the surface point `p` (geometric normal `n`) along `dir`.
#[must_use]
pub fn spawn_ray(p: Vec3, n: Vec3, dir: Vec3) -> Ray {
    Ray::new(offset_origin(p, n, dir), dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_moves_to_the_side_of_the_new_ray() {
        let p = Vec3::new(100.0, 0.0, 0.0);
        let n = Vec3::Z;
        assert!(offset_origin(p, n, Vec3::new(0.0, 1.0, 1.0)).z > 0.0);
        assert!(offset_origin(p, n, Vec3::new(0.0, 1.0, -1.0)).z < 0.0);
        // The offset grows with the coordinates: relative, not absolute.
        assert!(offset_origin(p, n, n).z > offset_origin(Vec3::ZERO, n, n).z);
    }
}
