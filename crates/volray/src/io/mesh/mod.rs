//! Triangle mesh files: Wavefront OBJ and PLY (ascii and binary), as segmentations exported from
//! 3D Slicer, ParaView or a marching-cubes script come. Both read positions, triangles (polygons
//! split into fans) and vertex normals when the file has them, into a [`TriangleMesh`].
//!
//! Every count is bounded before it is used: an OBJ file's entries by its length (each needs a
//! line), a PLY header's element counts by the bytes left after the header; the memory the mesh
//! and its hierarchy will take is checked against what the process may allocate first.

mod obj;
mod ply;

use crate::error::{Error, Result};
use crate::geometry::TriangleMesh;
use std::path::Path;

pub use obj::{read_obj, read_obj_from};
pub use ply::{read_ply, read_ply_from};

/// A mesh read from a file, and what the reader left out that the file holds (texture
/// coordinates, materials, lines, degenerate faces), one sentence each.
#[derive(Clone, Debug)]
pub struct LoadedMesh {
    /// The mesh, in the file's coordinates.
    pub mesh: TriangleMesh,
    /// What was ignored or worked around.
    pub warnings: Vec<String>,
}

/// Reads `path` as OBJ (`.obj`) or PLY (`.ply`), by its extension.
///
/// ```
/// # let dir = std::env::temp_dir().join(format!("volray-doc-mesh-{}", std::process::id()));
/// # std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("quad.obj");
/// std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
/// let loaded = volray::io::mesh::read_mesh(&path)?;
/// assert_eq!(loaded.mesh.triangles(), [[0, 1, 2], [0, 2, 3]]);
/// # std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), volray::Error>(())
/// ```
pub fn read_mesh(path: &Path) -> Result<LoadedMesh> {
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("obj") => read_obj(path),
        Some("ply") => read_ply(path),
        _ => Err(Error::Invalid(format!(
            "{}: unknown mesh format (use .obj or .ply)",
            path.display()
        ))),
    }
}

/// Bytes a vertex and a triangle take once read, with the scene's hierarchy over them: a
/// position and a normal, the triangle's indices, its primitive entry, bounds while building
/// and about two nodes.
const VERTEX_BYTES: u64 = 24;
const TRIANGLE_BYTES: u64 = 12 + 8 + 28 + 2 * 36;

/// Checks that a mesh of `vertices` and `triangles` fits in the memory the process may use.
fn check_mesh_memory(path: &Path, vertices: u64, triangles: u64) -> Result<()> {
    let bytes = vertices
        .saturating_mul(VERTEX_BYTES)
        .saturating_add(triangles.saturating_mul(TRIANGLE_BYTES));
    crate::io::memory::check_working_memory(bytes, || {
        format!(
            "{}: a mesh of {vertices} vertices and {triangles} triangles needs",
            path.display()
        )
    })
}

/// The triangles of a polygon's fan `v0 v1 v2`, `v0 v2 v3`, ... appended to `out`.
fn fan(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[i], polygon[i + 1]]);
    }
}

#[cfg(test)]
mod tests;
