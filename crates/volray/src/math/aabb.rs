use super::{Interval, Ray};
use glam::Vec3;

/// An axis-aligned box `[min, max]`.
///
/// ```
/// use volray::math::{Aabb, Interval, Ray, Vec3};
///
/// let unit = Aabb::new(Vec3::ZERO, Vec3::ONE);
/// let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X);
/// let inside = unit.clip(&ray, Interval::POSITIVE);
/// assert_eq!((inside.min, inside.max), (1.0, 2.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Corner with the smallest coordinates.
    pub min: Vec3,
    /// Corner with the largest coordinates.
    pub max: Vec3,
}

impl Aabb {
    /// The box spanned by two corners (in any order).
    #[must_use]
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Aabb {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// Size along each axis.
    #[must_use]
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }

    /// True when the interiors of the two boxes share a point (touching faces do not count).
    #[must_use]
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.cmplt(other.max).all() && other.min.cmplt(self.max).all()
    }

    /// The part of `range` in which the ray is inside the box (slab method), possibly empty.
    ///
    /// A ray starting inside the box gets `range.min` as its entry. A ray parallel to a face
    /// (direction component zero, or subnormal) is inside that slab for all `t` when its origin lies
    /// in the closed slab and nowhere otherwise; handling it apart avoids the `0 * inf = NaN`
    /// of the plain slab formula for a ray lying in a face plane.
    #[must_use]
    pub fn clip(&self, ray: &Ray, range: Interval) -> Interval {
        let mut out = range;
        for axis in 0..3 {
            let (o, d) = (ray.origin[axis], ray.dir[axis]);
            let (lo, hi) = (self.min[axis], self.max[axis]);
            // A direction component below the smallest normal float is parallel to the slab:
            // its reciprocal would overflow (and `0 * inf` make a NaN), while the slab's t
            // range then is the whole line or nothing, which the parallel test gives.
            if d.abs() < f32::MIN_POSITIVE {
                if o < lo || o > hi {
                    return Interval::EMPTY;
                }
                continue;
            }
            let inv = 1.0 / d;
            let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
            // Finite here (for finite rays), so plain compares replace `f32::min`/`max`,
            // whose NaN rules cost a compare and a blend each.
            let (near, far) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
            out.min = if near > out.min { near } else { out.min };
            out.max = if far < out.max { far } else { out.max };
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb::new(Vec3::ZERO, Vec3::ONE)
    }

    #[test]
    fn ray_from_outside() {
        let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X);
        let i = unit_box().clip(&ray, Interval::POSITIVE);
        assert!((i.min - 1.0).abs() < 1e-6 && (i.max - 2.0).abs() < 1e-6);
    }

    #[test]
    fn ray_from_inside_starts_at_range_min() {
        let ray = Ray::new(Vec3::splat(0.5), Vec3::new(1.0, 1.0, 0.0));
        let i = unit_box().clip(&ray, Interval::POSITIVE);
        assert_eq!(i.min, 0.0);
        assert!((i.max - 0.5 * 2f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn ray_pointing_away_misses() {
        let ray = Ray::new(Vec3::new(-1.0, 0.5, 0.5), -Vec3::X);
        assert!(unit_box().clip(&ray, Interval::POSITIVE).is_empty());
    }

    #[test]
    fn grazing_an_edge_gives_a_degenerate_interval() {
        // Touches the box only along the edge x = 1, y = 0 (at the point (1, 0, 0.5)).
        let ray = Ray::new(Vec3::new(0.0, -1.0, 0.5), Vec3::new(1.0, 1.0, 0.0));
        let i = unit_box().clip(&ray, Interval::POSITIVE);
        assert!(i.length() < 1e-5, "{i:?}");
        // Slightly outside the edge misses.
        let ray = Ray::new(Vec3::new(0.01, -1.0, 0.5), Vec3::new(1.0, 1.0, 0.0));
        assert!(unit_box().clip(&ray, Interval::POSITIVE).is_empty());
    }

    #[test]
    fn parallel_to_a_face() {
        let inside = Ray::new(Vec3::new(-1.0, 0.5, 0.25), Vec3::X);
        let i = unit_box().clip(&inside, Interval::POSITIVE);
        assert!((i.length() - 1.0).abs() < 1e-6);
        let outside = Ray::new(Vec3::new(-1.0, 1.5, 0.25), Vec3::X);
        assert!(unit_box().clip(&outside, Interval::POSITIVE).is_empty());
        // Exactly in the face plane counts as inside (closed box).
        let on_face = Ray::new(Vec3::new(-1.0, 1.0, 0.25), Vec3::X);
        assert!(!unit_box().clip(&on_face, Interval::POSITIVE).is_empty());
        // A subnormal direction component is parallel too: in the face plane it neither
        // makes a NaN nor misses, and off the slab it misses.
        let tiny = Vec3::new(1.0, 1e-40, 0.0);
        let grazing = Ray {
            origin: Vec3::new(-1.0, 1.0, 0.25),
            dir: tiny,
        };
        let i = unit_box().clip(&grazing, Interval::POSITIVE);
        assert!(
            (i.min - 1.0).abs() < 1e-6 && (i.max - 2.0).abs() < 1e-6,
            "{i:?}"
        );
        let off = Ray {
            origin: Vec3::new(-1.0, 1.5, 0.25),
            dir: tiny,
        };
        assert!(unit_box().clip(&off, Interval::POSITIVE).is_empty());
    }

    #[test]
    fn overlap_test_ignores_touching_faces() {
        let a = unit_box();
        let b = Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0));
        let c = Aabb::new(Vec3::splat(0.5), Vec3::splat(1.5));
        assert!(!a.overlaps(&b));
        assert!(a.overlaps(&c));
    }
}
