//! NanoVDB files (`.nvdb`): the sparse grids of OpenVDB in NanoVDB's flat, pointer-free layout,
//! written from the format's published layout (NanoVDB.h / PNanoVDB.h, version 32.x). Reads
//! the first float grid of a file with codec NONE or ZIP (zlib) and densifies it over its
//! index bounding box: every voxel gets the value a NanoVDB lookup returns there (leaf values,
//! tile values of internal nodes and the root, the background elsewhere). Asked for one
//! brick of the grid ([`read_nanovdb_brick`]), it densifies only the brick's window: the
//! file, sparse, is read whole, but memory holds the brick's voxels only.
//!
//! Layout used (little-endian, byte offsets):
//! - file header (16): magic `NanoVDB0`, version u32, grid count u16, codec u16;
//! - per grid, metadata (176): grid size u64 at 0, file size u64 at 8, voxel count u64 at 24,
//!   grid type u32 at 32, grid class u32 at 36, name size u32 at 136, codec u16 at 168; then
//!   the name, then the grid buffer (ZIP: a u64 compressed size, then a zlib stream);
//! - grid buffer: GridData (672; the affine map's double matrix at 384 and translation at 528,
//!   grid type u32 at 636), TreeData at 672 (node offsets `u64[4]` from the tree: leaf, lower,
//!   upper, root; node counts `u32[3]`);
//! - root: index bbox `i32[6]`, table size u32 at 24, background f32 at 28, tiles from 64, each
//!   32 bytes (key u64, child offset i64 from the root, state u32, value f32);
//! - internal nodes (upper 32^3, lower 16^3 children): bbox `i32[6]`, flags u64, value mask,
//!   child mask, 32 bytes of statistics, then one 8-byte entry per child (a tile value or a
//!   child offset from the node);
//! - leaves (8^3): origin `i32[3]` at 0, 96 bytes of header, then 512 f32 values, x slowest.

use super::memory::{check_allocation, checked_volume_bytes, memory_budget};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, VoxelWindow, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Grid, VoxelData, VoxelType};
use std::io::Read;
use std::path::Path;

const MAGIC: &[u8; 8] = b"NanoVDB0";
const FILE_HEADER: usize = 16;
const META: usize = 176;
const GRID_DATA: usize = 672;
const ROOT_TILES: usize = 64;
const ROOT_TILE: usize = 32;
const LEAF_VALUES: usize = 96;
const LEAF_SIZE: usize = LEAF_VALUES + 512 * 4;
/// NanoVDB's grid type code for 32-bit floats.
const GRID_TYPE_FLOAT: u32 = 1;

/// A dense float grid read from a NanoVDB file.
///
/// ```
/// use volray::io::nanovdb::read_nanovdb;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/data/teapot_cloud.nvdb");
/// let cloud = read_nanovdb(std::path::Path::new(path))?;
/// assert!(cloud.data.dims().iter().all(|&n| n >= 2));
/// assert!(cloud.voxel_size.min_element() > 0.0);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct DenseVdb {
    /// The voxels over the index bounding box, x fastest.
    pub data: VoxelData,
    /// World size of a voxel per axis.
    pub voxel_size: Vec3,
    /// World position of the first voxel (the bounding box's minimum corner voxel).
    pub origin: Vec3,
    /// The grid's name.
    pub name: String,
}

/// Reads the first grid of the NanoVDB file at `path`, densified.
pub fn read_nanovdb(path: &Path) -> Result<DenseVdb> {
    Ok(read_nanovdb_window(path, None)?.0)
}

/// Reads `brick` of the first grid of the NanoVDB file at `path` (all of it for `None`),
/// densified over the brick's window of the grid's index bounding box only, placed where the
/// file puts the whole grid.
pub fn read_nanovdb_brick(path: &Path, brick: Option<&BrickOf>) -> Result<LoadedVolume> {
    let (vdb, window, whole) = read_nanovdb_window(path, brick)?;
    let s = vdb.voxel_size;
    let placement = FilePlacement {
        origin: vdb.origin,
        axes: [Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z],
    };
    Ok(LoadedVolume::placed(vdb.data, Some(s), Some(placement)).in_whole(whole, window.lo))
}

/// The grid of the file at `path` densified over `brick`'s window, the window and the whole
/// grid's dims.
fn read_nanovdb_window(path: &Path, brick: Option<&BrickOf>) -> Result<Densified> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
    check_allocation(path, size)?;
    let bytes = read_bounded(path, file)?;
    parse(path, &bytes, brick)
}

/// [`read_nanovdb`] from a stream (a socket, an archive member, bytes in memory); `path` names
/// the source in errors. The grid's nodes point anywhere in the buffer, so the stream is read
/// whole first, refused when it outgrows the memory the process may allocate.
///
/// ```
/// use std::path::Path;
/// use volray::io::nanovdb::read_nanovdb_from;
///
/// let e = read_nanovdb_from(Path::new("memory.nvdb"), &b"NanoVDB?"[..]).unwrap_err();
/// assert!(e.to_string().contains("memory.nvdb"), "{e}");
/// ```
pub fn read_nanovdb_from(path: &Path, reader: impl Read) -> Result<DenseVdb> {
    let bytes = read_bounded(path, reader)?;
    Ok(parse(path, &bytes, None)?.0)
}

/// All of `reader`, refused when it outgrows the memory the process may allocate.
fn read_bounded(path: &Path, reader: impl Read) -> Result<Vec<u8>> {
    let budget = memory_budget();
    let mut bytes = Vec::new();
    reader
        .take(budget.bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > budget.bytes {
        return Err(Error::data(
            path,
            format!("the stream is larger than the {budget} this process may allocate"),
        ));
    }
    Ok(bytes)
}

/// The first grid of the NanoVDB file held in `bytes`, densified over `brick`'s window (all
/// of it for `None`); with the window and the whole grid's dims.
fn parse(path: &Path, bytes: &[u8], brick: Option<&BrickOf>) -> Result<Densified> {
    let err = |m: String| Error::data(path, m);
    let file = Bytes {
        data: bytes,
        what: "file",
    };
    if bytes.len() < FILE_HEADER || &bytes[..8] != MAGIC {
        return Err(err("not a NanoVDB file (no `NanoVDB0` magic)".into()));
    }
    let grid_count = file.u16(12).map_err(err)?;
    let codec = file.u16(14).map_err(err)?;
    if grid_count == 0 {
        return Err(err("the file holds no grid".into()));
    }
    let meta = FILE_HEADER;
    let grid_size = file.u64(meta).map_err(err)? as usize;
    let name_size = file.u32(meta + 136).map_err(err)? as usize;
    let grid_type = file.u32(meta + 32).map_err(err)?;
    if grid_type != GRID_TYPE_FLOAT {
        return Err(err(format!(
            "grid type {grid_type} is not supported (only float grids, type {GRID_TYPE_FLOAT})"
        )));
    }
    let name_at = meta + META;
    let name_bytes = file.slice(name_at, name_size).map_err(err)?;
    let name = String::from_utf8_lossy(name_bytes)
        .trim_end_matches('\0')
        .to_string();
    let buffer_at = name_at + name_size;
    let decompressed;
    let grid: &[u8] = match codec {
        0 => file.slice(buffer_at, grid_size).map_err(err)?,
        1 => {
            let compressed = file.u64(buffer_at).map_err(err)? as usize;
            let stream = file.slice(buffer_at + 8, compressed).map_err(err)?;
            // The grid size comes from the file: check it against memory before allocating.
            super::memory::check_allocation(path, grid_size as u64)?;
            let mut out = Vec::with_capacity(grid_size);
            flate2::read::ZlibDecoder::new(stream)
                .take(grid_size as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| err(format!("the ZIP grid buffer does not inflate: {e}")))?;
            if out.len() != grid_size {
                return Err(err(format!(
                    "the ZIP grid buffer inflates to {} bytes, the header says {grid_size}",
                    out.len()
                )));
            }
            decompressed = out;
            &decompressed
        }
        2 => return Err(err("codec BLOSC is not supported (use NONE or ZIP)".into())),
        c => return Err(err(format!("unknown codec {c}"))),
    };
    densify(
        path,
        Bytes {
            data: grid,
            what: "grid buffer",
        },
        name,
        brick,
    )
}

/// Bounds-checked little-endian reads; errors say where the data ran out.
#[derive(Clone, Copy)]
struct Bytes<'a> {
    data: &'a [u8],
    what: &'static str,
}

impl<'a> Bytes<'a> {
    fn slice(&self, at: usize, len: usize) -> std::result::Result<&'a [u8], String> {
        at.checked_add(len)
            .and_then(|end| self.data.get(at..end))
            .ok_or_else(|| {
                format!(
                    "truncated: {len} bytes at offset {at} lie past the end of the {} ({} bytes)",
                    self.what,
                    self.data.len()
                )
            })
    }
    fn array<const N: usize>(&self, at: usize) -> std::result::Result<[u8; N], String> {
        Ok(self.slice(at, N)?.try_into().expect("slice of length N"))
    }
    fn u16(&self, at: usize) -> std::result::Result<u16, String> {
        Ok(u16::from_le_bytes(self.array(at)?))
    }
    fn u32(&self, at: usize) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(at)?))
    }
    fn i32(&self, at: usize) -> std::result::Result<i32, String> {
        Ok(i32::from_le_bytes(self.array(at)?))
    }
    fn u64(&self, at: usize) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(at)?))
    }
    fn i64(&self, at: usize) -> std::result::Result<i64, String> {
        Ok(i64::from_le_bytes(self.array(at)?))
    }
    fn f32(&self, at: usize) -> std::result::Result<f32, String> {
        Ok(f32::from_le_bytes(self.array(at)?))
    }
    fn f64(&self, at: usize) -> std::result::Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(at)?))
    }
}

/// A grid densified over a window of its index bounding box: the voxels, the window and the
/// whole box's dims.
type Densified = (DenseVdb, VoxelWindow, [usize; 3]);

/// The dense target: the index box and the voxels over it.
struct Dense {
    min: [i64; 3],
    dims: [usize; 3],
    values: Vec<f32>,
}

impl Dense {
    /// Sets every voxel of the cube `[origin, origin + side)` that lies in the box to `value`.
    fn fill_cube(&mut self, origin: [i64; 3], side: i64, value: f32) {
        let lo = [0, 1, 2].map(|a| (origin[a] - self.min[a]).max(0));
        let hi = [0, 1, 2].map(|a| (origin[a] + side - self.min[a]).min(self.dims[a] as i64));
        if (0..3).any(|a| lo[a] >= hi[a]) {
            return;
        }
        for z in lo[2]..hi[2] {
            for y in lo[1]..hi[1] {
                let row = (z as usize * self.dims[1] + y as usize) * self.dims[0];
                self.values[row + lo[0] as usize..row + hi[0] as usize].fill(value);
            }
        }
    }

    /// Whether the cube `[origin, origin + side)` meets the box.
    fn meets(&self, origin: [i64; 3], side: i64) -> bool {
        (0..3).all(|a| {
            origin[a] + side > self.min[a] && origin[a] < self.min[a] + self.dims[a] as i64
        })
    }

    fn set(&mut self, ijk: [i64; 3], value: f32) {
        let l = [0, 1, 2].map(|a| ijk[a] - self.min[a]);
        if (0..3).all(|a| l[a] >= 0 && l[a] < self.dims[a] as i64) {
            let i = (l[2] as usize * self.dims[1] + l[1] as usize) * self.dims[0] + l[0] as usize;
            self.values[i] = value;
        }
    }
}

/// The grid in `g` densified over `brick`'s window of its index bounding box (all of it for
/// `None`), with the window and the whole box's dims.
fn densify(path: &Path, g: Bytes, name: String, brick: Option<&BrickOf>) -> Result<Densified> {
    let err = |m: String| Error::data(path, m);
    if g.slice(0, 8).map_err(err)? != MAGIC {
        return Err(err("the grid buffer has no `NanoVDB0` magic".into()));
    }
    if g.u32(636).map_err(err)? != GRID_TYPE_FLOAT {
        return Err(err("the grid is not a float grid".into()));
    }
    // The index-to-world map must be a scale and a translation (no rotation or shear).
    let mut scale = [0.0f64; 3];
    for r in 0..3 {
        for c in 0..3 {
            let m = g.f64(384 + 8 * (3 * r + c)).map_err(err)?;
            if r == c {
                scale[r] = m;
            } else if m != 0.0 {
                return Err(err("rotated or sheared grids are not supported".into()));
            }
        }
    }
    if scale
        .iter()
        .any(|s| s.is_nan() || *s <= 0.0 || s.is_infinite())
    {
        return Err(err(format!("voxel size {scale:?} is not positive")));
    }
    let translation = [0, 1, 2]
        .map(|a| g.f64(528 + 8 * a))
        .into_iter()
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(err)?;
    let tree = GRID_DATA;
    let offset = |i: usize| -> std::result::Result<usize, String> {
        // Within the buffer, so that the offsets added to it below cannot overflow.
        usize::try_from(g.u64(tree + 8 * i)?)
            .ok()
            .and_then(|o| o.checked_add(tree))
            .filter(|&at| at <= g.data.len())
            .ok_or_else(|| {
                format!(
                    "node offset {i} of the tree lies past the end of the grid buffer ({} bytes)",
                    g.data.len()
                )
            })
    };
    let (leaves, lowers, uppers, root) = (
        offset(0).map_err(err)?,
        offset(1).map_err(err)?,
        offset(2).map_err(err)?,
        offset(3).map_err(err)?,
    );
    let counts = [0, 1, 2]
        .map(|i| g.u32(tree + 32 + 4 * i))
        .into_iter()
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(err)?;
    let table_size = g.u32(root + 24).map_err(err)? as usize;
    // Every node array must lie in the buffer before any node is visited: counts come from
    // the file, and a few bytes must not claim billions of nodes.
    for (what, first, count, size) in [
        ("root tiles", root + ROOT_TILES, table_size, ROOT_TILE),
        (
            "upper nodes",
            uppers,
            counts[2] as usize,
            internal_node_size(5),
        ),
        (
            "lower nodes",
            lowers,
            counts[1] as usize,
            internal_node_size(4),
        ),
        ("leaves", leaves, counts[0] as usize, LEAF_SIZE),
    ] {
        let bytes = count.saturating_mul(size);
        g.slice(first, bytes)
            .map_err(|m| err(format!("{count} {what}: {m}")))?;
    }
    let bbox = [0, 1, 2, 3, 4, 5]
        .map(|i| g.i32(root + 4 * i))
        .into_iter()
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(err)?;
    let min = [bbox[0] as i64, bbox[1] as i64, bbox[2] as i64];
    let max = [bbox[3] as i64, bbox[4] as i64, bbox[5] as i64];
    if (0..3).any(|a| max[a] < min[a]) {
        return Err(err("the grid is empty (no active voxels)".into()));
    }
    let root_tiles = (0..table_size)
        .map(|t| {
            let tile = root + ROOT_TILES + t * ROOT_TILE;
            Ok(RootTile {
                origin: root_key_origin(g.u64(tile)?),
                child: g.i64(tile + 8)?,
                active: g.u32(tile + 16)? != 0,
                value: g.f32(tile + 20)?,
            })
        })
        .collect::<std::result::Result<Vec<_>, String>>()
        .map_err(err)?;
    // The bounding box is that of the active voxels, which lie in leaves and active tiles:
    // one reaching beyond them is corrupt, and densifying it would allocate for nothing.
    let mut content = Extent::EMPTY;
    for tile in root_tiles.iter().filter(|t| t.child == 0 && t.active) {
        content.add(tile.origin, 4096);
    }
    // Upper nodes (32^3 children of 128^3) and lower nodes (16^3 children of 8^3).
    let internal = [(uppers, counts[2], 5, 7), (lowers, counts[1], 4, 3)];
    visit_internal_tiles(&g, &internal, |at, side, _, active| {
        if active {
            content.add(at, side);
        }
        Ok(())
    })
    .map_err(err)?;
    for n in 0..counts[0] as usize {
        content.add(leaf_origin(&g, leaves + n * LEAF_SIZE).map_err(err)?, 8);
    }
    if !content.holds(min, max) {
        return Err(err(format!(
            "the index bounding box {min:?}..{max:?} reaches beyond the grid's leaves and \
             active tiles ({})",
            content.describe()
        )));
    }
    // The box's sides fit an i32's range, so a usize each; only the window is allocated.
    let whole = [0, 1, 2].map(|a| (max[a] - min[a] + 1) as usize);
    let window = brick_window(path, brick, whole)?;
    checked_volume_bytes(path, window.dims.map(|n| n as u64), VoxelType::F32)?;
    let background = g.f32(root + 28).map_err(err)?;
    let mut dense = Dense {
        min: [0, 1, 2].map(|a| min[a] + window.lo[a] as i64),
        dims: window.dims,
        values: vec![background; window.dims.iter().product()],
    };
    // Root tiles without a child: constant 4096^3 regions.
    for tile in root_tiles.iter().filter(|t| t.child == 0) {
        dense.fill_cube(tile.origin, 4096, tile.value);
    }
    visit_internal_tiles(&g, &internal, |at, side, entry, _| {
        dense.fill_cube(at, side, g.f32(entry)?);
        Ok(())
    })
    .map_err(err)?;
    for n in 0..counts[0] as usize {
        let leaf = leaves + n * LEAF_SIZE;
        let origin = leaf_origin(&g, leaf).map_err(err)?;
        if !dense.meets(origin, 8) {
            continue;
        }
        let values = g.slice(leaf + LEAF_VALUES, 512 * 4).map_err(err)?;
        for (i, v) in values.chunks_exact(4).enumerate() {
            let ijk = [
                origin[0] + (i >> 6) as i64,
                origin[1] + ((i >> 3) & 7) as i64,
                origin[2] + (i & 7) as i64,
            ];
            dense.set(ijk, f32::from_le_bytes(v.try_into().expect("4 bytes")));
        }
    }
    let voxel_size = Vec3::new(scale[0] as f32, scale[1] as f32, scale[2] as f32);
    let origin = Vec3::new(
        (translation[0] + scale[0] * min[0] as f64) as f32,
        (translation[1] + scale[1] * min[1] as f64) as f32,
        (translation[2] + scale[2] * min[2] as f64) as f32,
    );
    let vdb = DenseVdb {
        data: VoxelData::F32(Grid::new(window.dims, dense.values)?),
        voxel_size,
        origin,
        name,
    };
    Ok((vdb, window, whole))
}

/// A tile of the root table.
struct RootTile {
    origin: [i64; 3],
    /// Offset of the child node from the root; 0 for a tile without one.
    child: i64,
    active: bool,
    value: f32,
}

/// The union of axis-aligned cubes of index space, as a box.
struct Extent {
    min: [i64; 3],
    max: [i64; 3],
}

impl Extent {
    const EMPTY: Self = Self {
        min: [i64::MAX; 3],
        max: [i64::MIN; 3],
    };

    fn add(&mut self, origin: [i64; 3], side: i64) {
        for a in 0..3 {
            self.min[a] = self.min[a].min(origin[a]);
            self.max[a] = self.max[a].max(origin[a] + side - 1);
        }
    }

    fn holds(&self, min: [i64; 3], max: [i64; 3]) -> bool {
        (0..3).all(|a| self.min[a] <= min[a] && max[a] <= self.max[a])
    }

    fn describe(&self) -> String {
        if self.min[0] > self.max[0] {
            "there are none".into()
        } else {
            format!("{:?}..{:?}", self.min, self.max)
        }
    }
}

/// The origin of the leaf at `leaf`: the stored minimum of its active voxels, rounded down
/// to 8.
fn leaf_origin(g: &Bytes, leaf: usize) -> std::result::Result<[i64; 3], String> {
    let mut origin = [0i64; 3];
    for (a, o) in origin.iter_mut().enumerate() {
        *o = i64::from(g.i32(leaf + 4 * a)?).div_euclid(8) * 8;
    }
    Ok(origin)
}

/// Bytes of an internal node of `log2dim`: bbox and flags, value and child masks, statistics,
/// one 8-byte entry per child.
const fn internal_node_size(log2dim: u32) -> usize {
    let entries = 1usize << (3 * log2dim);
    32 + 2 * (entries / 8) + 32 + 8 * entries
}

/// Calls `visit(origin, side, entry_offset, active)` for each entry without a child of the
/// internal nodes of each level `(first, count, log2dim, child_log2)`: `count` nodes of
/// `2^log2dim` children of `2^child_log2` voxels each, at `first`.
fn visit_internal_tiles(
    g: &Bytes,
    levels: &[(usize, u32, u32, u32)],
    mut visit: impl FnMut([i64; 3], i64, usize, bool) -> std::result::Result<(), String>,
) -> std::result::Result<(), String> {
    for &(first, count, log2dim, child_log2) in levels {
        visit_level(g, first, count as usize, log2dim, child_log2, &mut visit)?;
    }
    Ok(())
}

/// [`visit_internal_tiles`] for one level.
fn visit_level(
    g: &Bytes,
    first: usize,
    count: usize,
    log2dim: u32,
    child_log2: u32,
    visit: &mut impl FnMut([i64; 3], i64, usize, bool) -> std::result::Result<(), String>,
) -> std::result::Result<(), String> {
    let entries = 1usize << (3 * log2dim);
    let mask_bytes = entries / 8;
    let side = 1i64 << child_log2;
    for n in 0..count {
        let node = first + n * internal_node_size(log2dim);
        let origin = [g.i32(node)?, g.i32(node + 4)?, g.i32(node + 8)?].map(i64::from);
        // The bbox minimum is of the active voxels; the node's own origin is it rounded down
        // to the node size.
        let node_side = side << log2dim;
        let origin = origin.map(|c| c.div_euclid(node_side) * node_side);
        let value_mask = g.slice(node + 32, mask_bytes)?;
        let child_mask = g.slice(node + 32 + mask_bytes, mask_bytes)?;
        let table = node + 32 + 2 * mask_bytes + 32;
        let dim = 1usize << log2dim;
        for i in 0..entries {
            let bit = |mask: &[u8]| mask[i / 8] & (1 << (i % 8)) != 0;
            if bit(child_mask) {
                continue;
            }
            let at = [
                origin[0] + (i / (dim * dim)) as i64 * side,
                origin[1] + ((i / dim) % dim) as i64 * side,
                origin[2] + (i % dim) as i64 * side,
            ];
            visit(at, side, table + 8 * i, bit(value_mask))?;
        }
    }
    Ok(())
}

/// The origin of a root tile from its 64-bit key: per axis the coordinate's 32 bits shifted
/// right by 12 (as unsigned), in 21-bit fields with z lowest. Shifting back and reading the
/// 32 bits as signed restores the (4096-aligned) origin.
fn root_key_origin(key: u64) -> [i64; 3] {
    let axis = |shift: u32| {
        let bits = ((key >> shift) & 0x1f_ffff) as u32;
        i64::from((bits << 12) as i32)
    };
    [axis(42), axis(21), axis(0)]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NanoVDB file (codec NONE) of one float grid of unit voxels whose tree has only a
    /// root: `bbox` as min and max corners, `tiles` as (key, child, active, value), and the
    /// node counts `counts` (leaf, lower, upper) claimed by the tree.
    fn synthetic(bbox: [i32; 6], tiles: &[(u64, i64, bool, f32)], counts: [u32; 3]) -> Vec<u8> {
        let root = GRID_DATA + 64;
        let mut grid = vec![0u8; root + ROOT_TILES + ROOT_TILE * tiles.len()];
        grid[..8].copy_from_slice(MAGIC);
        for a in 0..3 {
            let at = 384 + 8 * (3 * a + a);
            grid[at..at + 8].copy_from_slice(&1.0f64.to_le_bytes());
        }
        grid[636..640].copy_from_slice(&GRID_TYPE_FLOAT.to_le_bytes());
        for i in 0..4 {
            let at = GRID_DATA + 8 * i;
            grid[at..at + 8].copy_from_slice(&64u64.to_le_bytes());
        }
        for (i, c) in counts.iter().enumerate() {
            let at = GRID_DATA + 32 + 4 * i;
            grid[at..at + 4].copy_from_slice(&c.to_le_bytes());
        }
        for (i, c) in bbox.iter().enumerate() {
            grid[root + 4 * i..root + 4 * i + 4].copy_from_slice(&c.to_le_bytes());
        }
        let table = tiles.len() as u32;
        grid[root + 24..root + 28].copy_from_slice(&table.to_le_bytes());
        grid[root + 28..root + 32].copy_from_slice(&0.25f32.to_le_bytes());
        for (t, &(key, child, active, value)) in tiles.iter().enumerate() {
            let at = root + ROOT_TILES + ROOT_TILE * t;
            grid[at..at + 8].copy_from_slice(&key.to_le_bytes());
            grid[at + 8..at + 16].copy_from_slice(&child.to_le_bytes());
            grid[at + 16..at + 20].copy_from_slice(&u32::from(active).to_le_bytes());
            grid[at + 20..at + 24].copy_from_slice(&value.to_le_bytes());
        }
        let mut file = MAGIC.to_vec();
        file.extend(0x0020_0000u32.to_le_bytes());
        file.extend(1u16.to_le_bytes());
        file.extend(0u16.to_le_bytes());
        let mut meta = vec![0u8; META];
        meta[..8].copy_from_slice(&(grid.len() as u64).to_le_bytes());
        meta[32..36].copy_from_slice(&GRID_TYPE_FLOAT.to_le_bytes());
        file.extend(meta);
        file.extend(grid);
        file
    }

    fn read(bytes: &[u8]) -> Result<DenseVdb> {
        Ok(parse(Path::new("s.nvdb"), bytes, None)?.0)
    }

    #[test]
    fn an_active_root_tile_densifies_to_its_value() {
        let grid = read(&synthetic([0, 0, 0, 3, 4, 5], &[(0, 0, true, 2.0)], [0; 3])).unwrap();
        assert_eq!(grid.data.dims(), [4, 5, 6]);
        assert_eq!((grid.data.at(0, 0, 0), grid.data.at(3, 4, 5)), (2.0, 2.0));
    }

    #[test]
    fn bricks_densify_as_the_whole_grid_cut() {
        // The shipped teapot cloud: leaves, internal tiles and the background.
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/data/teapot_cloud.nvdb"
        ));
        let whole = read_nanovdb_brick(path, None).unwrap();
        assert!(!whole.is_window());
        crate::io::window::assert_bricks_read_as_cut("teapot_cloud.nvdb", &whole, |brick| {
            read_nanovdb_brick(path, Some(brick))
        });
    }

    #[test]
    fn claims_beyond_the_buffer_or_the_nodes_are_refused() {
        let cases: [(Vec<u8>, &str); 4] = [
            (
                synthetic([0, 0, 0, 2047, 2047, 2047], &[], [0; 3]),
                "reaches beyond the grid's leaves and active tiles (there are none)",
            ),
            (
                synthetic([0, 0, 0, 4096, 3, 3], &[(0, 0, true, 1.0)], [0; 3]),
                "reaches beyond the grid's leaves and active tiles ([0, 0, 0]..[4095, 4095, 4095])",
            ),
            (
                synthetic([0, 0, 0, 3, 3, 3], &[(0, 0, false, 1.0)], [0; 3]),
                "(there are none)",
            ),
            (
                synthetic([0, 0, 0, 3, 3, 3], &[], [u32::MAX, 0, 0]),
                "4294967295 leaves: truncated",
            ),
        ];
        for (bytes, expect) in cases {
            let e = read(&bytes).unwrap_err().to_string();
            assert!(e.contains("s.nvdb") && e.contains(expect), "{expect}: {e}");
        }
        let mut bytes = synthetic([0, 0, 0, 3, 3, 3], &[], [0; 3]);
        let table = FILE_HEADER + META + GRID_DATA + 64 + 24;
        bytes[table..table + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        let e = read(&bytes).unwrap_err().to_string();
        assert!(e.contains("4294967295 root tiles: truncated"), "{e}");
        let mut bytes = synthetic([0, 0, 0, 3, 3, 3], &[], [0; 3]);
        let offset = FILE_HEADER + META + GRID_DATA;
        bytes[offset..offset + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        let e = read(&bytes).unwrap_err().to_string();
        assert!(e.contains("node offset 0"), "{e}");
    }
}
