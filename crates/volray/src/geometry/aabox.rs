use super::Hit;
use crate::math::{Aabb, Interval, Ray, Vec3};

/// Nearest hit of a solid box: its entry point, or its exit point for a ray starting inside.
pub(super) fn intersect(aabb: &Aabb, ray: &Ray, range: Interval) -> Option<Hit> {
    let inside = aabb.clip(ray, Interval::new(f32::NEG_INFINITY, f32::INFINITY));
    if inside.is_empty() {
        return None;
    }
    let t = [inside.min, inside.max]
        .into_iter()
        .find(|&t| range.surrounds(t))?;
    let point = ray.at(t);
    Some(Hit::flat(t, point, face_normal(aabb, point)))
}

/// The outward normal of the face nearest to `p` (relative to the box size).
fn face_normal(aabb: &Aabb, p: Vec3) -> Vec3 {
    let half = 0.5 * aabb.extent();
    let local = (p - 0.5 * (aabb.min + aabb.max)) / half.max(Vec3::splat(f32::MIN_POSITIVE));
    let a = local.abs();
    if a.x >= a.y && a.x >= a.z {
        Vec3::new(local.x.signum(), 0.0, 0.0)
    } else if a.y >= a.z {
        Vec3::new(0.0, local.y.signum(), 0.0)
    } else {
        Vec3::new(0.0, 0.0, local.z.signum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_normal_faces_the_ray() {
        let aabb = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let ray = Ray::new(Vec3::new(0.2, 5.0, 0.1), -Vec3::Y);
        let hit = intersect(&aabb, &ray, Interval::POSITIVE).unwrap();
        assert!((hit.t - 4.0).abs() < 1e-5);
        assert_eq!(hit.normal, Vec3::Y);
    }
}
