use super::Hit;
use crate::math::{Interval, Ray, Vec3};

/// Möller-Trumbore ray-triangle intersection (Möller and Trumbore 1997).
pub(super) fn intersect(a: Vec3, b: Vec3, c: Vec3, ray: &Ray, range: Interval) -> Option<Hit> {
    let (t, _, _) = barycentric_hit(a, b, c, ray, range)?;
    Some(Hit::flat(t, ray.at(t), (b - a).cross(c - a).normalize()))
}

/// The ray's distance `t` to triangle `a b c`, strictly inside `range`, and the barycentric
/// coordinates `(u, v)` of the hit (weights of `b` and `c`).
#[inline]
pub(super) fn barycentric_hit(
    a: Vec3,
    b: Vec3,
    c: Vec3,
    ray: &Ray,
    range: Interval,
) -> Option<(f32, f32, f32)> {
    let e1 = b - a;
    let e2 = c - a;
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv_det = 1.0 / det;
    let s = ray.origin - a;
    let u = s.dot(p) * inv_det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv_det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv_det;
    range.surrounds(t).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_and_outside_the_triangle() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), -Vec3::Z);
        let hit = intersect(a, b, c, &ray, Interval::POSITIVE).unwrap();
        assert!((hit.t - 1.0).abs() < 1e-6);
        assert_eq!(hit.normal, Vec3::Z);
        let miss = Ray::new(Vec3::new(0.75, 0.75, 1.0), -Vec3::Z);
        assert!(intersect(a, b, c, &miss, Interval::POSITIVE).is_none());
    }
}
