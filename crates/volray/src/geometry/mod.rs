//! Layer 2: opaque surfaces, their ray intersections, triangle meshes, and the bounding volume
//! hierarchy a scene keeps over all of them.

mod aabox;
mod bvh;
mod mesh;
mod plane;
mod sphere;
mod triangle;

pub use bvh::Bvh;
pub use mesh::TriangleMesh;

use crate::math::{Aabb, Interval, Ray, Vec3};
use std::sync::Arc;

/// A ray-surface intersection.
///
/// ```
/// use volray::geometry::Shape;
/// use volray::math::{Interval, Ray, Vec3};
///
/// let ground = Shape::Plane { point: Vec3::ZERO, normal: Vec3::Z };
/// let hit = ground.intersect(&Ray::new(Vec3::new(1.0, 2.0, 3.0), -Vec3::Z), Interval::POSITIVE).unwrap();
/// assert_eq!((hit.t, hit.point, hit.normal), (3.0, Vec3::new(1.0, 2.0, 0.0), Vec3::Z));
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter (world distance) of the hit.
    pub t: f32,
    /// Hit point in world space.
    pub point: Vec3,
    /// Unit geometric normal, oriented outward (not flipped towards the ray): which side of
    /// the surface a ray is on, and the direction secondary rays start off along.
    pub normal: Vec3,
    /// Unit normal for lighting, on the geometric normal's side: a smooth mesh's interpolated
    /// vertex normal, else the geometric normal.
    pub shading_normal: Vec3,
    /// Where shadow rays start: the hit point, or for a smooth mesh the point lifted onto the
    /// tangent planes of the triangle's vertices (Hanika, "Hacking the shadow terminator",
    /// Ray Tracing Gems II, 2021), so that where the shading normal sees a light that the flat
    /// triangle faces away from, the shadow ray does not meet the neighbouring facets.
    pub shadow_origin: Vec3,
}

impl Hit {
    /// A hit on a flat-shaded surface: the geometric normal shades it, shadow rays start at
    /// the point.
    #[must_use]
    pub fn flat(t: f32, point: Vec3, normal: Vec3) -> Self {
        Hit {
            t,
            point,
            normal,
            shading_normal: normal,
            shadow_origin: point,
        }
    }
}

/// A surface shape; a closed set.
///
/// ```
/// use volray::geometry::Shape;
/// use volray::math::{Interval, Ray, Vec3};
///
/// let ball = Shape::Sphere { center: Vec3::ZERO, radius: 1.0 };
/// let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
/// assert_eq!(ball.intersect(&ray, Interval::POSITIVE).map(|h| h.t), Some(4.0));
/// // Only hits strictly inside the range count.
/// assert!(ball.intersect(&ray, Interval::new(0.0, 4.0)).is_none());
/// ```
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum Shape {
    /// A sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius (> 0).
        radius: f32,
    },
    /// An infinite plane through `point` with unit `normal`.
    Plane {
        /// A point on the plane.
        point: Vec3,
        /// Unit normal.
        normal: Vec3,
    },
    /// An axis-aligned solid box.
    Box(crate::math::Aabb),
    /// A triangle `a b c` (normal by the right-hand rule).
    Triangle {
        /// First vertex.
        a: Vec3,
        /// Second vertex.
        b: Vec3,
        /// Third vertex.
        c: Vec3,
    },
    /// A triangle mesh (shared, so scenes and their copies do not duplicate its vertices).
    Mesh(Arc<TriangleMesh>),
}

impl Shape {
    /// The nearest hit with `t` strictly inside `range`, if any.
    #[must_use]
    /// A mesh tests each of its triangles here; a scene tests only those its hierarchy
    /// leads to ([`Shape::part_count`], [`Shape::intersect_part`]).
    pub fn intersect(&self, ray: &Ray, range: Interval) -> Option<Hit> {
        match self {
            &Shape::Sphere { center, radius } => sphere::intersect(center, radius, ray, range),
            &Shape::Plane { point, normal } => plane::intersect(point, normal, ray, range),
            Shape::Box(aabb) => aabox::intersect(aabb, ray, range),
            &Shape::Triangle { a, b, c } => triangle::intersect(a, b, c, ray, range),
            Shape::Mesh(mesh) => mesh.intersect(ray, range),
        }
    }

    /// How many parts the shape has for a bounding volume hierarchy: a mesh's triangles, 1
    /// for the other bounded shapes, 0 for a plane (unbounded, tested on its own).
    #[must_use]
    pub fn part_count(&self) -> usize {
        match self {
            Shape::Plane { .. } => 0,
            Shape::Sphere { .. } | Shape::Box(_) | Shape::Triangle { .. } => 1,
            Shape::Mesh(mesh) => mesh.triangles().len(),
        }
    }

    /// The bounds of part `i` (`i < part_count()`).
    #[must_use]
    pub fn part_bounds(&self, i: usize) -> Aabb {
        match self {
            &Shape::Sphere { center, radius } => {
                let r = Vec3::splat(radius.abs());
                Aabb::new(center - r, center + r)
            }
            Shape::Box(aabb) => *aabb,
            &Shape::Triangle { a, b, c } => Aabb {
                min: a.min(b).min(c),
                max: a.max(b).max(c),
            },
            Shape::Mesh(mesh) => mesh.triangle_bounds(i),
            Shape::Plane { .. } => Aabb::new(Vec3::splat(f32::NAN), Vec3::splat(f32::NAN)),
        }
    }

    /// The nearest hit on part `i` strictly inside `range`.
    #[must_use]
    pub fn intersect_part(&self, i: usize, ray: &Ray, range: Interval) -> Option<Hit> {
        match self {
            Shape::Mesh(mesh) => mesh.intersect_triangle(i, ray, range),
            _ => self.intersect(ray, range),
        }
    }
}
