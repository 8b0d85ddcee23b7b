use super::Hit;
use crate::math::{Interval, Ray, Vec3};

/// Hit of an infinite plane; none for a ray parallel to it.
pub(super) fn intersect(point: Vec3, normal: Vec3, ray: &Ray, range: Interval) -> Option<Hit> {
    let denom = normal.dot(ray.dir);
    if denom == 0.0 {
        return None;
    }
    let t = (point - ray.origin).dot(normal) / denom;
    range.surrounds(t).then(|| Hit::flat(t, ray.at(t), normal))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_in_front_only() {
        let ray = Ray::new(Vec3::new(0.0, 2.0, 0.0), -Vec3::Y);
        let hit = intersect(Vec3::ZERO, Vec3::Y, &ray, Interval::POSITIVE).unwrap();
        assert!((hit.t - 2.0).abs() < 1e-6);
        let away = Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::Y);
        assert!(intersect(Vec3::ZERO, Vec3::Y, &away, Interval::POSITIVE).is_none());
        let parallel = Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::X);
        assert!(intersect(Vec3::ZERO, Vec3::Y, &parallel, Interval::POSITIVE).is_none());
    }
}
