use super::Hit;
use crate::math::{Interval, Ray, Vec3};

/// Nearest hit of a sphere. Uses the `b/2` form of the quadratic with `|dir| = 1`.
pub(super) fn intersect(center: Vec3, radius: f32, ray: &Ray, range: Interval) -> Option<Hit> {
    let oc = ray.origin - center;
    let half_b = oc.dot(ray.dir);
    let c = oc.length_squared() - radius * radius;
    let discriminant = half_b * half_b - c;
    if discriminant < 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let t = [-half_b - root, -half_b + root]
        .into_iter()
        .find(|&t| range.surrounds(t))?;
    let point = ray.at(t);
    Some(Hit::flat(t, point, (point - center) / radius))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_from_outside_and_inside() {
        let ray = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let hit = intersect(Vec3::ZERO, 1.0, &ray, Interval::POSITIVE).unwrap();
        assert!((hit.t - 4.0).abs() < 1e-5);
        assert!((hit.normal - -Vec3::Z).length() < 1e-5);
        let inside = Ray::new(Vec3::ZERO, Vec3::X);
        assert!(
            (intersect(Vec3::ZERO, 1.0, &inside, Interval::POSITIVE)
                .unwrap()
                .t
                - 1.0)
                .abs()
                < 1e-6
        );
        assert!(intersect(Vec3::new(0.0, 3.0, 0.0), 1.0, &ray, Interval::POSITIVE).is_none());
    }
}
