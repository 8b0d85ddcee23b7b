use glam::Vec3;

/// A ray `p(t) = origin + t * dir`.
///
/// Invariant: `dir` has unit length, so `t` is a world-space distance. The volume marcher relies
/// on it: sample positions are multiples of a world step along `t`.
///
/// ```
/// use volray::math::{Ray, Vec3};
///
/// let ray = Ray::new(Vec3::ZERO, Vec3::new(0.0, 3.0, 4.0)); // normalized here
/// assert_eq!(ray.at(5.0), Vec3::new(0.0, 3.0, 4.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin in world space.
    pub origin: Vec3,
    /// Unit direction in world space.
    pub dir: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir`, which is normalized here.
    #[must_use]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Ray {
            origin,
            dir: dir.normalize(),
        }
    }

    /// The point at distance `t` along the ray.
    #[must_use]
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}
