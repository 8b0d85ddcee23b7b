//! Triangle meshes: shared vertex positions, triangles as index triples, and optional vertex
//! normals interpolated across each triangle for smooth shading.

use super::Hit;
use crate::error::{Error, Result};
use crate::math::{Aabb, Interval, Ray, Vec3};

/// An indexed triangle mesh in world space, checked by [`TriangleMesh::new`]: every index
/// names a vertex, every position is finite, and the normals (when given) are one per vertex.
///
/// ```
/// use volray::geometry::TriangleMesh;
/// use volray::math::{Interval, Ray, Vec3};
///
/// // A unit square in the z = 0 plane, as two triangles.
/// let positions = vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
/// let square = TriangleMesh::new(positions, vec![[0, 1, 2], [0, 2, 3]], None)?;
/// let ray = Ray::new(Vec3::new(0.25, 0.75, 2.0), -Vec3::Z);
/// assert_eq!(square.intersect_triangle(1, &ray, Interval::POSITIVE).map(|h| h.t), Some(2.0));
/// assert!(TriangleMesh::new(vec![Vec3::ZERO], vec![[0, 0, 1]], None).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, PartialEq)]
pub struct TriangleMesh {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Option<Vec<Vec3>>,
    /// A hash of the whole mesh, which `Debug` prints instead of the vertices: scenes are
    /// fingerprinted through their `Debug` text (the light-grid cache), and a million
    /// triangles printed would be hundreds of megabytes.
    digest: u64,
}

impl std::fmt::Debug for TriangleMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TriangleMesh")
            .field("vertices", &self.positions.len())
            .field("triangles", &self.triangles.len())
            .field("normals", &self.normals.is_some())
            .field("digest", &format_args!("{:016x}", self.digest))
            .finish()
    }
}

/// FNV-1a over the bits of the positions, the triangles and the normals.
fn digest(positions: &[Vec3], triangles: &[[u32; 3]], normals: Option<&[Vec3]>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut add = |word: u32| {
        for byte in word.to_le_bytes() {
            h = (h ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    let points = positions.iter().chain(normals.unwrap_or(&[]));
    for p in points {
        p.to_array().iter().for_each(|c| add(c.to_bits()));
    }
    for t in triangles {
        t.iter().for_each(|&v| add(v));
    }
    add(u32::from(normals.is_some()));
    h
}

impl TriangleMesh {
    /// The mesh of `triangles` (vertex indices, counter-clockwise seen from outside) over
    /// `positions`, with optional per-vertex `normals`. Errors name the first bad triangle or
    /// vertex.
    pub fn new(
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        normals: Option<Vec<Vec3>>,
    ) -> Result<Self> {
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::Invalid(format!(
                "mesh vertex {i} is not finite ({})",
                positions[i]
            )));
        }
        let n = positions.len();
        if let Some(t) = triangles
            .iter()
            .position(|tri| tri.iter().any(|&v| v as usize >= n))
        {
            return Err(Error::Invalid(format!(
                "mesh triangle {t} names vertex {:?} of {n}",
                triangles[t]
            )));
        }
        if let Some(normals) = &normals {
            if normals.len() != n {
                return Err(Error::Invalid(format!(
                    "the mesh has {} normals for {n} vertices",
                    normals.len()
                )));
            }
            if let Some(i) = normals.iter().position(|v| !v.is_finite()) {
                return Err(Error::Invalid(format!("mesh normal {i} is not finite")));
            }
        }
        let digest = digest(&positions, &triangles, normals.as_deref());
        Ok(TriangleMesh {
            positions,
            triangles,
            normals,
            digest,
        })
    }

    /// Vertex positions.
    #[must_use]
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangles as vertex index triples.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Per-vertex normals, when the mesh has them.
    #[must_use]
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// The mesh moved by the affine map `m` (positions as points; normals by the inverse
    /// transpose, renormalized). Errors when `m` is singular or not finite.
    pub fn transformed(&self, m: glam::Affine3A) -> Result<Self> {
        let linear = glam::Mat3::from(m.matrix3);
        let det = linear.determinant();
        if !(det.is_finite() && det != 0.0 && m.translation.is_finite()) {
            return Err(Error::Invalid(
                "a mesh transform must be finite and invertible".into(),
            ));
        }
        let normal_map = linear.inverse().transpose();
        let normals = self.normals.as_ref().map(|ns| {
            ns.iter()
                .map(|&n| (normal_map * n).normalize_or_zero())
                .collect()
        });
        // A mirroring map turns the triangles' winding, so keep them facing out.
        let triangles = if det < 0.0 {
            self.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect()
        } else {
            self.triangles.clone()
        };
        TriangleMesh::new(
            self.positions
                .iter()
                .map(|&p| m.transform_point3(p))
                .collect(),
            triangles,
            normals,
        )
    }

    /// The bounds of triangle `i`.
    #[must_use]
    pub fn triangle_bounds(&self, i: usize) -> Aabb {
        let [a, b, c] = self.corners(i);
        Aabb {
            min: a.min(b).min(c),
            max: a.max(b).max(c),
        }
    }

    fn corners(&self, i: usize) -> [Vec3; 3] {
        self.triangles[i].map(|v| self.positions[v as usize])
    }

    /// The hit of `ray` on triangle `i` strictly inside `range` (Möller-Trumbore). With vertex
    /// normals, the shading normal interpolates them (when on the geometric normal's side, so a
    /// hit is never lit from behind its surface) and shadow rays start from the point lifted
    /// onto the vertices' tangent planes (see [`Hit::shadow_origin`]).
    #[must_use]
    pub fn intersect_triangle(&self, i: usize, ray: &Ray, range: Interval) -> Option<Hit> {
        let [a, b, c] = self.corners(i);
        let (t, u, v) = super::triangle::barycentric_hit(a, b, c, ray, range)?;
        let geometric = (b - a).cross(c - a).normalize();
        if !geometric.is_finite() {
            return None;
        }
        let point = ray.at(t);
        let Some(ns) = &self.normals else {
            return Some(Hit::flat(t, point, geometric));
        };
        let [ia, ib, ic] = self.triangles[i].map(|v| v as usize);
        let w = [1.0 - u - v, u, v];
        let n = (ns[ia] * w[0] + ns[ib] * w[1] + ns[ic] * w[2]).normalize_or_zero();
        if n.dot(geometric) <= 0.0 {
            return Some(Hit::flat(t, point, geometric));
        }
        // Each vertex's tangent plane through the point where it lies below it (a convex
        // patch), blended by the barycentric weights.
        let mut lifted = Vec3::ZERO;
        for (k, (corner, normal)) in [(a, ns[ia]), (b, ns[ib]), (c, ns[ic])]
            .into_iter()
            .enumerate()
        {
            let below = (point - corner).dot(normal).min(0.0);
            lifted += w[k] * (point - below * normal);
        }
        Some(Hit {
            t,
            point,
            normal: geometric,
            shading_normal: n,
            shadow_origin: if lifted.is_finite() { lifted } else { point },
        })
    }

    /// The nearest hit over every triangle, tested one by one (scenes index their meshes in one
    /// hierarchy instead; see [`Bvh`](super::Bvh)).
    #[must_use]
    pub fn intersect(&self, ray: &Ray, range: Interval) -> Option<Hit> {
        let mut range = range;
        let mut best = None;
        for i in 0..self.triangles.len() {
            if let Some(hit) = self.intersect_triangle(i, ray, range) {
                range.max = hit.t;
                best = Some(hit);
            }
        }
        best
    }
}
