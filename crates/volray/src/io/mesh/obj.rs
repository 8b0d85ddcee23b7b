//! Wavefront OBJ: `v` positions, `vn` normals and `f` faces (`v`, `v/vt`, `v//vn`, `v/vt/vn`,
//! negative indices counting back from the last vertex); polygons become fans. Groups,
//! smoothing groups and materials are left to the scene (one material per object); texture
//! coordinates, lines and points are left out, with a warning.

use super::{LoadedMesh, check_mesh_memory, fan};
use crate::error::{Error, Result};
use crate::geometry::TriangleMesh;
use crate::io::stream::{open_regular_file, read_line_bounded};
use crate::math::Vec3;
use std::io::{BufRead, BufReader};
use std::path::Path;

/// Longest line read: a face of thousands of corners fits, a file without newlines does not
/// become one line.
const MAX_LINE: usize = 1 << 20;

/// Reads an OBJ file. Normals are kept when every face corner names one: each vertex takes
/// the mean of the normals its corners name (a vertex shared by corners with different normals,
/// a crease, is smoothed). Errors name the file and line.
pub fn read_obj(path: &Path) -> Result<LoadedMesh> {
    let (file, len) = open_regular_file(path)?;
    read_obj_from(path, &mut BufReader::new(file), len)
}

/// [`read_obj`] from `reader`, which holds `len` bytes; `path` names it in errors.
pub fn read_obj_from(path: &Path, reader: &mut dyn BufRead, len: u64) -> Result<LoadedMesh> {
    // Each vertex needs at least `v 0 0 0\n` (8 bytes) and each triangle corner 2, so the
    // file's length bounds what it can hold.
    check_mesh_memory(path, len / 8, len / 2)?;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut normals: Vec<Vec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    // The normal each face corner names, per triangle corner (None once a corner has none).
    let mut corner_normals: Option<Vec<[u32; 3]>> = Some(Vec::new());
    let mut ignored: Vec<(&'static str, usize)> = Vec::new();
    let mut line = Vec::new();
    let mut number = 0usize;
    let mut polygon: Vec<u32> = Vec::new();
    let mut polygon_normals: Vec<Option<u32>> = Vec::new();
    let mut fans: Vec<[u32; 3]> = Vec::new();
    loop {
        if read_line_bounded(path, reader, &mut line, MAX_LINE, "a line")? == 0 {
            break;
        }
        number += 1;
        let at = |m: String| Error::data(path, format!("line {number}: {m}"));
        let text = std::str::from_utf8(&line).map_err(|_| at("not UTF-8 text".into()))?;
        let text = text.split('#').next().unwrap_or("").trim();
        let mut words = text.split_ascii_whitespace();
        let Some(keyword) = words.next() else {
            continue;
        };
        match keyword {
            "v" => positions.push(vector(&mut words).map_err(at)?),
            "vn" => normals.push(vector(&mut words).map_err(at)?),
            "f" => {
                polygon.clear();
                polygon_normals.clear();
                for corner in words {
                    let (v, n) = face_corner(corner, positions.len(), normals.len()).map_err(at)?;
                    polygon.push(v);
                    polygon_normals.push(n);
                }
                if polygon.len() < 3 {
                    return Err(at(format!(
                        "a face needs at least 3 corners, this one has {}",
                        polygon.len()
                    )));
                }
                fans.clear();
                fan(&polygon, &mut fans);
                triangles.extend_from_slice(&fans);
                if let Some(corners) = &mut corner_normals {
                    if polygon_normals.iter().all(Option::is_some) {
                        let ns: Vec<u32> = polygon_normals.iter().flatten().copied().collect();
                        fan(&ns, corners);
                    } else {
                        corner_normals = None;
                    }
                }
            }
            "vt" | "vp" => note(&mut ignored, "texture coordinates (vt)"),
            "l" | "p" => note(&mut ignored, "lines and points (l, p)"),
            "usemtl" | "mtllib" => note(
                &mut ignored,
                "materials (usemtl, mtllib: the scene gives the object's material)",
            ),
            "o" | "g" | "s" => {}
            other => {
                return Err(at(format!(
                    "unknown statement `{other}` (volray reads v, vn and f)"
                )));
            }
        }
    }
    let vertex_normals = corner_normals
        .filter(|c| !normals.is_empty() && c.len() == triangles.len())
        .map(|corners| mean_normals(positions.len(), &triangles, &corners, &normals));
    let mesh = TriangleMesh::new(positions, triangles, vertex_normals)
        .map_err(|e| Error::data(path, e.to_string()))?;
    let warnings = ignored
        .into_iter()
        .map(|(what, count)| format!("{}: {count} lines of {what} left out", path.display()))
        .collect();
    Ok(LoadedMesh { mesh, warnings })
}

/// Counts one more line of `what` left out.
fn note(ignored: &mut Vec<(&'static str, usize)>, what: &'static str) {
    match ignored.iter_mut().find(|(w, _)| *w == what) {
        Some((_, n)) => *n += 1,
        None => ignored.push((what, 1)),
    }
}

/// Three finite numbers (a fourth, `w`, is allowed and ignored).
fn vector<'a>(words: &mut impl Iterator<Item = &'a str>) -> std::result::Result<Vec3, String> {
    let mut v = [0.0f32; 3];
    for (axis, slot) in v.iter_mut().enumerate() {
        let word = words
            .next()
            .ok_or_else(|| format!("{} numbers where 3 are needed", axis))?;
        *slot = word
            .parse::<f32>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{word}` is not a finite number"))?;
    }
    Ok(Vec3::from_array(v))
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: the vertex index (0-based) and the
/// normal index if any, checked against the `vertices` and `normals` read so far.
fn face_corner(
    corner: &str,
    vertices: usize,
    normals: usize,
) -> std::result::Result<(u32, Option<u32>), String> {
    let mut parts = corner.split('/');
    let v = index(parts.next().unwrap_or(""), vertices, "vertex", corner)?;
    let _texture = parts.next();
    let n = match parts.next() {
        None | Some("") => None,
        Some(n) => Some(index(n, normals, "normal", corner)?),
    };
    Ok((v, n))
}

/// An OBJ index (1-based, or negative from the end) into `count` entries, 0-based.
fn index(text: &str, count: usize, what: &str, corner: &str) -> std::result::Result<u32, String> {
    let i: i64 = text
        .parse()
        .map_err(|_| format!("face corner `{corner}`: `{text}` is not a {what} index"))?;
    let resolved = if i > 0 { i - 1 } else { count as i64 + i };
    if i == 0 || resolved < 0 || resolved >= count as i64 {
        return Err(format!(
            "face corner `{corner}` names {what} {i}, but {count} {what}s are defined before it"
        ));
    }
    u32::try_from(resolved).map_err(|_| format!("{what} index {i} is beyond 2^32"))
}

/// Per-vertex normals: the mean of the normals the triangles' corners name at each vertex.
fn mean_normals(
    vertices: usize,
    triangles: &[[u32; 3]],
    corners: &[[u32; 3]],
    normals: &[Vec3],
) -> Vec<Vec3> {
    let mut sum = vec![Vec3::ZERO; vertices];
    for (tri, ns) in triangles.iter().zip(corners) {
        for k in 0..3 {
            sum[tri[k] as usize] += normals[ns[k] as usize].normalize_or_zero();
        }
    }
    sum.into_iter().map(Vec3::normalize_or_zero).collect()
}
