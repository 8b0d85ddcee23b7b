//! NanoVDB files (`.nvdb`): the sparse grids of OpenVDB in NanoVDB's flat, pointer-free layout,
//! written from the format's published layout (NanoVDB.h / PNanoVDB.h, version 32.x). Reads
//! the first float grid of a file with codec NONE or ZIP (zlib) and densifies it over its
//! index bounding box: every voxel gets the value a NanoVDB lookup returns there (leaf values,
//! tile values of internal nodes and the root, the background elsewhere). The file is read
//! once, front to back: the nodes above the leaves into memory, then the leaves, the last and
//! largest array, one at a time into the dense grid. Asked for one brick of the grid
//! ([`read_nanovdb_brick`]), it densifies only the brick's window and reads only the leaves
//! that meet it (found from the lower nodes), seeking past the others in a file of codec NONE
//! and inflating past them in a ZIP one: memory holds the nodes and the brick's voxels.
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

mod source;

use super::memory::{check_allocation, checked_volume_bytes};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, VoxelWindow, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Grid, VoxelData, VoxelType};
use source::{Counted, Pass, Streamed};
use std::io::Read;
use std::path::Path;

const MAGIC: &[u8; 8] = b"NanoVDB0";
const FILE_HEADER: usize = 16;
const META: usize = 176;
const GRID_DATA: usize = 672;
const ROOT_TILES: usize = 64;
const ROOT_TILE: usize = 32;
/// Bytes of the tree's data after the grid's: node offsets, node and tile counts, voxels.
const TREE_DATA: usize = 64;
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
    parse(path, std::io::BufReader::new(file), Some(size), brick)
}

/// [`read_nanovdb`] from a stream (a socket, an archive member, bytes in memory); `path` names
/// the source in errors. The stream is read once, front to back, as a file is.
///
/// ```
/// use std::path::Path;
/// use volray::io::nanovdb::read_nanovdb_from;
///
/// let e = read_nanovdb_from(Path::new("memory.nvdb"), &b"NanoVDB?"[..]).unwrap_err();
/// assert!(e.to_string().contains("memory.nvdb"), "{e}");
/// ```
pub fn read_nanovdb_from(path: &Path, reader: impl Read) -> Result<DenseVdb> {
    Ok(parse(path, Streamed(reader), None, None)?.0)
}

/// The first grid of the NanoVDB file read from `reader` (of `file_len` bytes where known),
/// densified over `brick`'s window (all of it for `None`); with the window and the whole
/// grid's dims. A ZIP grid buffer is inflated as it streams.
fn parse(
    path: &Path,
    reader: impl Pass,
    file_len: Option<u64>,
    brick: Option<&BrickOf>,
) -> Result<Densified> {
    let err = |m: String| Error::data(path, m);
    let mut file = Counted::new(reader);
    let magic = file.read_part(FILE_HEADER as u64, "file header");
    let header = match magic {
        Ok(h) if &h[..8] == MAGIC => h,
        _ => return Err(err("not a NanoVDB file (no `NanoVDB0` magic)".into())),
    };
    let header = Bytes {
        data: &header,
        what: "file header",
    };
    let grid_count = header.u16(12).map_err(err)?;
    let codec = header.u16(14).map_err(err)?;
    if grid_count == 0 {
        return Err(err("the file holds no grid".into()));
    }
    let meta = file.read_part(META as u64, "grid metadata").map_err(err)?;
    let meta = Bytes {
        data: &meta,
        what: "grid metadata",
    };
    let grid_size = meta.u64(0).map_err(err)?;
    let name_size = u64::from(meta.u32(136).map_err(err)?);
    let grid_type = meta.u32(32).map_err(err)?;
    if grid_type != GRID_TYPE_FLOAT {
        return Err(err(format!(
            "grid type {grid_type} is not supported (only float grids, type {GRID_TYPE_FLOAT})"
        )));
    }
    let name_bytes = file.read_part(name_size, "grid name").map_err(err)?;
    let name = String::from_utf8_lossy(&name_bytes)
        .trim_end_matches('\0')
        .to_string();
    // The declared sizes must fit in what the file holds before any of them is read.
    let fits = |what: &str, at: u64, len: u64| -> Result<()> {
        match file_len {
            Some(file_len) if at.saturating_add(len) > file_len => Err(err(format!(
                "truncated: the {what} of {len} bytes at byte {at} lies past the end of the file \
                 ({file_len} bytes)"
            ))),
            _ => Ok(()),
        }
    };
    match codec {
        0 => {
            fits("grid buffer", file.at, grid_size)?;
            let grid = file.by_ref().take(grid_size);
            densify(path, grid, grid_size, "grid buffer", name, brick)
        }
        1 => {
            let size = file.read_part(8, "ZIP size").map_err(err)?;
            let compressed = u64::from_le_bytes(size.try_into().expect("8 bytes"));
            fits("ZIP grid buffer", file.at, compressed)?;
            let stream = file.by_ref().take(compressed);
            let mut grid = Counted::new(Streamed(flate2::read::ZlibDecoder::new(stream)));
            let what = "ZIP grid buffer";
            let densified = densify(
                path,
                &mut grid.by_ref().take(grid_size),
                grid_size,
                what,
                name,
                brick,
            )?;
            // Inflating to the end checks the stream's checksum and that it holds exactly the
            // buffer the header declares.
            std::io::copy(
                &mut grid.by_ref().take(grid_size.saturating_add(1)),
                &mut std::io::sink(),
            )
            .map_err(|e| err(format!("the ZIP grid buffer does not inflate: {e}")))?;
            if grid.at != grid_size {
                return Err(err(format!(
                    "the ZIP grid buffer inflates to {} bytes, the header says {grid_size}",
                    grid.at
                )));
            }
            Ok(densified)
        }
        2 => Err(err("codec BLOSC is not supported (use NONE or ZIP)".into())),
        c => Err(err(format!("unknown codec {c}"))),
    }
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

    /// Sets the voxels of the leaf at `at` in `g` where it meets the box.
    fn add_leaf(&mut self, g: &Bytes, at: usize) -> std::result::Result<(), String> {
        let origin = leaf_origin(g, at)?;
        if !self.meets(origin, 8) {
            return Ok(());
        }
        let values = g.slice(at + LEAF_VALUES, 512 * 4)?;
        for (i, v) in values.chunks_exact(4).enumerate() {
            let ijk = [
                origin[0] + (i >> 6) as i64,
                origin[1] + ((i >> 3) & 7) as i64,
                origin[2] + (i & 7) as i64,
            ];
            self.set(ijk, f32::from_le_bytes(v.try_into().expect("4 bytes")));
        }
        Ok(())
    }

    fn set(&mut self, ijk: [i64; 3], value: f32) {
        let l = [0, 1, 2].map(|a| ijk[a] - self.min[a]);
        if (0..3).all(|a| l[a] >= 0 && l[a] < self.dims[a] as i64) {
            let i = (l[2] as usize * self.dims[1] + l[1] as usize) * self.dims[0] + l[0] as usize;
            self.values[i] = value;
        }
    }
}

/// The front of a grid buffer, read from its stream as far as the nodes reach.
struct Front<R> {
    stream: Counted<R>,
    bytes: Vec<u8>,
    /// The buffer's declared size.
    size: u64,
    what: &'static str,
}

impl<R: Pass> Front<R> {
    /// Reads the buffer up to byte `end`, refusing an end past the declared size.
    fn extend_to(&mut self, end: usize) -> std::result::Result<(), String> {
        if end as u64 > self.size {
            return Err(format!(
                "truncated: {} bytes from offset {} lie past the end of the {} ({} bytes)",
                end - self.bytes.len().min(end),
                self.bytes.len().min(end),
                self.what,
                self.size
            ));
        }
        let more = (end - self.bytes.len().min(end)) as u64;
        let part = self.stream.read_part(more, self.what)?;
        self.bytes.extend_from_slice(&part);
        Ok(())
    }

    fn bytes(&self) -> Bytes<'_> {
        Bytes {
            data: &self.bytes,
            what: self.what,
        }
    }
}

/// The grid of the buffer streamed from `grid` (`size` bytes, named `what` in errors)
/// densified over `brick`'s window of its index bounding box (all of it for `None`), with the
/// window and the whole box's dims. The nodes above the leaves are read into memory; the
/// leaves, NanoVDB's last and largest array, stream past one at a time, and only those that
/// meet the window are kept.
fn densify(
    path: &Path,
    grid: impl Pass,
    size: u64,
    what: &'static str,
    name: String,
    brick: Option<&BrickOf>,
) -> Result<Densified> {
    let err = |m: String| Error::data(path, m);
    let mut front = Front {
        stream: Counted::new(grid),
        bytes: Vec::new(),
        size,
        what,
    };
    let tree = GRID_DATA;
    front.extend_to(tree + TREE_DATA).map_err(err)?;
    let g = front.bytes();
    if g.slice(0, 8).map_err(err)? != MAGIC {
        return Err(err(format!("the {what} has no `NanoVDB0` magic")));
    }
    if g.u32(636).map_err(err)? != GRID_TYPE_FLOAT {
        return Err(err("the grid is not a float grid".into()));
    }
    let (scale, translation) = index_to_world(&g).map_err(err)?;
    let offset = |i: usize| -> std::result::Result<usize, String> {
        // Within the buffer, so that the offsets added to it below cannot overflow.
        usize::try_from(g.u64(tree + 8 * i)?)
            .ok()
            .and_then(|o| o.checked_add(tree))
            .filter(|&at| at as u64 <= size)
            .ok_or_else(|| {
                format!(
                    "node offset {i} of the tree lies past the end of the {what} ({size} bytes)"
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
    front
        .extend_to(front.bytes.len().max(root + ROOT_TILES))
        .map_err(err)?;
    let table_size = front.bytes().u32(root + 24).map_err(err)? as usize;
    // Every node array must lie in the buffer before any node is read: counts come from the
    // file, and a few bytes must not claim billions of nodes.
    let arrays = [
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
    ];
    let mut ends = [0usize; 4];
    for (end, (what_nodes, first, count, node_size)) in ends.iter_mut().zip(arrays) {
        let bytes = count.saturating_mul(node_size);
        *end = first.saturating_add(bytes);
        if *end as u64 > size {
            return Err(err(format!(
                "{count} {what_nodes}: truncated: {bytes} bytes at offset {first} lie past the \
                 end of the {what} ({size} bytes)"
            )));
        }
    }
    let nodes_end = ends[..3].iter().copied().max().unwrap_or(0);
    // The leaves stream when they follow the other nodes, as NanoVDB writes them; a buffer
    // laid out otherwise is read whole up to its last leaf.
    let leaves_stream = leaves >= nodes_end;
    let front_end = if leaves_stream {
        nodes_end
    } else {
        nodes_end.max(ends[3])
    };
    check_allocation(path, front_end as u64)?;
    front
        .extend_to(front.bytes.len().max(front_end))
        .map_err(err)?;
    let g = front.bytes();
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
    // one reaching beyond them is corrupt, and densifying it would allocate for nothing. The
    // leaves are where the lower nodes' children are, known before the leaves are read.
    let mut content = Extent::EMPTY;
    for tile in root_tiles.iter().filter(|t| t.child == 0 && t.active) {
        content.add(tile.origin, 4096);
    }
    // Upper nodes (32^3 children of 128^3) and lower nodes (16^3 children of 8^3).
    let internal = [(uppers, counts[2], 5, 7), (lowers, counts[1], 4, 3)];
    visit_internal_entries(&g, &internal, |at, side, entry| {
        match entry {
            Entry::Tile { active: true, .. } => content.add(at, side),
            Entry::Child { .. } if side == 8 => content.add(at, side),
            Entry::Tile { .. } | Entry::Child { .. } => {}
        }
        Ok(())
    })
    .map_err(err)?;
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
    // The leaves a brick needs: the lower nodes' children whose cubes meet its window (a
    // NanoVDB lookup reaches no other leaf); the whole grid reads them all.
    let leaf_count = counts[0] as usize;
    let mut needed = Vec::new();
    visit_internal_entries(&g, &internal, |at, side, entry| {
        match entry {
            Entry::Tile { value_at, .. } => dense.fill_cube(at, side, g.f32(value_at)?),
            Entry::Child { node, entry_at } if side == 8 && brick.is_some() => {
                let n = leaf_index(&g, (node, entry_at), (leaves, leaf_count))?;
                if dense.meets(at, 8) {
                    needed.push(n);
                }
            }
            Entry::Child { .. } => {}
        }
        Ok(())
    })
    .map_err(err)?;
    needed.sort_unstable();
    needed.dedup();
    let chosen = match brick {
        None => (0..leaf_count).collect(),
        Some(_) => needed,
    };
    if leaves_stream {
        stream_leaves(&mut front, (leaves, leaf_count), &chosen, &mut dense).map_err(err)?;
    } else {
        for n in chosen {
            dense.add_leaf(&g, leaves + n * LEAF_SIZE).map_err(err)?;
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

/// The index of the leaf that the child entry at `entry_at` of the lower node at `node`
/// points to, among the `leaf_count` leaves at `leaves`; an error for an entry pointing
/// anywhere else. Child offsets are signed, from the node.
fn leaf_index(
    g: &Bytes,
    (node, entry_at): (usize, usize),
    (leaves, leaf_count): (usize, usize),
) -> std::result::Result<usize, String> {
    i64::try_from(node)
        .ok()
        .and_then(|node| node.checked_add(g.i64(entry_at).ok()?))
        .and_then(|at| usize::try_from(at).ok()?.checked_sub(leaves))
        .filter(|d| d % LEAF_SIZE == 0 && d / LEAF_SIZE < leaf_count)
        .map(|d| d / LEAF_SIZE)
        .ok_or_else(|| {
            format!(
                "a lower node at offset {node} points to a leaf outside the {leaf_count} \
                 leaves at offset {leaves}"
            )
        })
}

/// Reads the leaves `chosen` (indices in increasing order) of the `leaf_count` at offset
/// `leaves` from the stream behind `front`, which has read the buffer up to them, into
/// `dense`, passing the others by one at a time: only one leaf is held at once.
fn stream_leaves<R: Pass>(
    front: &mut Front<R>,
    (leaves, leaf_count): (usize, usize),
    chosen: &[usize],
    dense: &mut Dense,
) -> std::result::Result<(), String> {
    let what = front.what;
    front
        .stream
        .skip((leaves - front.bytes.len()) as u64, what)?;
    // `next`: the leaf the stream has come to.
    let mut next = 0;
    let mut leaf = vec![0u8; LEAF_SIZE];
    for &n in chosen {
        front.stream.skip(((n - next) * LEAF_SIZE) as u64, what)?;
        next = n + 1;
        let at = front.stream.at;
        front.stream.read_exact(&mut leaf).map_err(|e| {
            format!(
                "truncated: the {what} ends within leaf {n} of {leaf_count}, at byte {at} or \
                 after ({e})"
            )
        })?;
        let leaf = Bytes {
            data: &leaf,
            what: "leaf",
        };
        dense.add_leaf(&leaf, 0)?;
    }
    Ok(())
}

/// The grid's index-to-world map, which must be a scale and a translation (no rotation or
/// shear): the scale and the translation per axis.
fn index_to_world(g: &Bytes) -> std::result::Result<([f64; 3], [f64; 3]), String> {
    let mut scale = [0.0f64; 3];
    for r in 0..3 {
        for c in 0..3 {
            let m = g.f64(384 + 8 * (3 * r + c))?;
            if r == c {
                scale[r] = m;
            } else if m != 0.0 {
                return Err("rotated or sheared grids are not supported".into());
            }
        }
    }
    if scale
        .iter()
        .any(|s| s.is_nan() || *s <= 0.0 || s.is_infinite())
    {
        return Err(format!("voxel size {scale:?} is not positive"));
    }
    let mut translation = [0.0f64; 3];
    for (a, t) in translation.iter_mut().enumerate() {
        *t = g.f64(528 + 8 * a)?;
    }
    Ok((scale, translation))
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

/// One entry of an internal node.
#[derive(Clone, Copy)]
enum Entry {
    /// A constant region: where its value lies in the buffer, and whether it is active.
    Tile { value_at: usize, active: bool },
    /// A child node: the node's offset in the buffer and where the child's offset from it
    /// lies.
    Child { node: usize, entry_at: usize },
}

/// Calls `visit(origin, side, entry)` for each entry of the
/// internal nodes of each level `(first, count, log2dim, child_log2)`: `count` nodes of
/// `2^log2dim` children of `2^child_log2` voxels each, at `first`.
fn visit_internal_entries(
    g: &Bytes,
    levels: &[(usize, u32, u32, u32)],
    mut visit: impl FnMut([i64; 3], i64, Entry) -> std::result::Result<(), String>,
) -> std::result::Result<(), String> {
    for &(first, count, log2dim, child_log2) in levels {
        visit_level(g, first, count as usize, log2dim, child_log2, &mut visit)?;
    }
    Ok(())
}

/// [`visit_internal_entries`] for one level.
fn visit_level(
    g: &Bytes,
    first: usize,
    count: usize,
    log2dim: u32,
    child_log2: u32,
    visit: &mut impl FnMut([i64; 3], i64, Entry) -> std::result::Result<(), String>,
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
            let at = [
                origin[0] + (i / (dim * dim)) as i64 * side,
                origin[1] + ((i / dim) % dim) as i64 * side,
                origin[2] + (i % dim) as i64 * side,
            ];
            let entry = if bit(child_mask) {
                Entry::Child {
                    node,
                    entry_at: table + 8 * i,
                }
            } else {
                Entry::Tile {
                    value_at: table + 8 * i,
                    active: bit(value_mask),
                }
            };
            visit(at, side, entry)?;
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
        file_of(grid)
    }

    fn read(bytes: &[u8]) -> Result<DenseVdb> {
        Ok(parse(
            Path::new("s.nvdb"),
            Streamed(bytes),
            Some(bytes.len() as u64),
            None,
        )?
        .0)
    }

    /// A NanoVDB file (codec NONE) of a grid buffer `grid`, named "".
    fn file_of(grid: Vec<u8>) -> Vec<u8> {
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

    /// The entry of child `i` of the internal node at `node` (of `log2dim`) in `g`.
    fn entry_at(node: usize, log2dim: u32, i: usize) -> usize {
        let mask_bytes = (1usize << (3 * log2dim)) / 8;
        node + 32 + 2 * mask_bytes + 32 + 8 * i
    }

    /// The lower node's entry of the leaf in [`tree_file`].
    const LEAF_ENTRY: usize = 258;

    /// A NanoVDB file (codec NONE) with one node of each level, as NanoVDB lays them out
    /// (leaves last) or with the leaves first: the root's tile points to an upper node whose
    /// first child is a lower node; the lower node's first entry is an active tile of 3.0,
    /// its entry 258 the leaf at (8, 0, 16), whose voxel `i` (x slowest) holds `i`, and its
    /// other entries inactive tiles of the background, 0.25. Index box (0, 0, 0)..(15, 7, 23).
    /// Returns the file and the offset of the lower node's leaf entry in it.
    fn tree_file(leaves_first: bool) -> (Vec<u8>, usize) {
        let (upper_size, lower_size) = (internal_node_size(5), internal_node_size(4));
        let root = GRID_DATA + TREE_DATA;
        let tiles_end = root + ROOT_TILES + ROOT_TILE;
        let (leaf, upper, lower) = if leaves_first {
            let upper = tiles_end + LEAF_SIZE;
            (tiles_end, upper, upper + upper_size)
        } else {
            (
                tiles_end + upper_size + lower_size,
                tiles_end,
                tiles_end + upper_size,
            )
        };
        let mut g = vec![0u8; tiles_end + upper_size + lower_size + LEAF_SIZE];
        let mut put = |at: usize, bytes: &[u8]| g[at..at + bytes.len()].copy_from_slice(bytes);
        put(0, MAGIC);
        for a in 0..3 {
            put(384 + 8 * (3 * a + a), &1.0f64.to_le_bytes());
        }
        put(636, &GRID_TYPE_FLOAT.to_le_bytes());
        for (i, at) in [leaf, lower, upper, root].into_iter().enumerate() {
            put(GRID_DATA + 8 * i, &((at - GRID_DATA) as u64).to_le_bytes());
            if i < 3 {
                put(GRID_DATA + 32 + 4 * i, &1u32.to_le_bytes());
            }
        }
        for (i, c) in [0i32, 0, 0, 15, 7, 23].iter().enumerate() {
            put(root + 4 * i, &c.to_le_bytes());
        }
        put(root + 24, &1u32.to_le_bytes());
        put(root + 28, &0.25f32.to_le_bytes());
        put(
            root + ROOT_TILES + 8,
            &((upper - root) as i64).to_le_bytes(),
        );
        // Child masks, then the child offsets (signed, from the node).
        let child_of = |node: usize, log2dim: u32, i: usize, child: usize| {
            let mask_bytes = (1usize << (3 * log2dim)) / 8;
            (
                node + 32 + mask_bytes + i / 8,
                1u8 << (i % 8),
                child as i64 - node as i64,
            )
        };
        for a in 0..4096 {
            put(entry_at(lower, 4, a), &0.25f32.to_le_bytes());
        }
        put(entry_at(lower, 4, 0), &3.0f32.to_le_bytes());
        put(lower + 32, &[1]);
        for (node, log2dim, i, child) in [(upper, 5, 0, lower), (lower, 4, LEAF_ENTRY, leaf)] {
            let (mask_at, bit, offset) = child_of(node, log2dim, i, child);
            put(mask_at, &[bit]);
            put(entry_at(node, log2dim, i), &offset.to_le_bytes());
        }
        put(leaf, &8i32.to_le_bytes());
        put(leaf + 8, &16i32.to_le_bytes());
        for i in 0..512 {
            put(leaf + LEAF_VALUES + 4 * i, &(i as f32).to_le_bytes());
        }
        let leaf_entry = FILE_HEADER + META + entry_at(lower, 4, LEAF_ENTRY);
        (file_of(g), leaf_entry)
    }

    #[test]
    fn a_tree_densifies_from_its_tiles_and_leaves_in_either_layout_and_by_bricks() {
        for leaves_first in [false, true] {
            let (bytes, _) = tree_file(leaves_first);
            let grid = read(&bytes).unwrap();
            assert_eq!(
                grid.data.dims(),
                [16, 8, 24],
                "leaves first: {leaves_first}"
            );
            // The active tile, a leaf voxel (1, 2, 3) = 64 + 16 + 3, an inactive tile.
            assert_eq!(grid.data.at(0, 0, 0), 3.0);
            assert_eq!(grid.data.at(9, 2, 19), 83.0);
            assert_eq!(grid.data.at(15, 7, 0), 0.25);
            let path =
                crate::test_files::write("nanovdb", &format!("tree-{leaves_first}.nvdb"), &bytes);
            let whole = read_nanovdb_brick(&path, None).unwrap();
            assert_eq!(whole.data, grid.data);
            crate::io::window::assert_bricks_read_as_cut("tree.nvdb", &whole, |brick| {
                read_nanovdb_brick(&path, Some(brick))
            });
        }
        // A lower node whose leaf lies outside the leaves: a brick, which follows the lower
        // nodes to its leaves, refuses it.
        let (mut bytes, leaf_entry) = tree_file(false);
        bytes[leaf_entry..leaf_entry + 8].copy_from_slice(&(1i64 << 40).to_le_bytes());
        let path = crate::test_files::write("nanovdb", "tree-astray.nvdb", &bytes);
        let brick = BrickOf {
            rank: 0,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let e = read_nanovdb_brick(&path, Some(&brick))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("tree-astray.nvdb") && e.contains("points to a leaf outside"),
            "{e}"
        );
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

    /// The shipped teapot cloud (codec ZIP) rewritten with codec NONE: the same header and
    /// the inflated grid buffer.
    fn teapot_uncompressed() -> (Vec<u8>, Vec<u8>) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/data/teapot_cloud.nvdb"
        );
        let zip = std::fs::read(path).unwrap();
        let field = |at: usize, n: usize| {
            u64::from_le_bytes(std::array::from_fn(|i| if i < n { zip[at + i] } else { 0 }))
                as usize
        };
        assert_eq!(field(14, 2), 1, "the shipped cloud is ZIP");
        let buffer_at = FILE_HEADER + META + field(FILE_HEADER + 136, 4);
        let compressed = field(buffer_at, 8);
        let mut grid = Vec::new();
        flate2::read::ZlibDecoder::new(&zip[buffer_at + 8..buffer_at + 8 + compressed])
            .read_to_end(&mut grid)
            .unwrap();
        let mut none = zip[..buffer_at].to_vec();
        none[14..16].copy_from_slice(&0u16.to_le_bytes());
        none[FILE_HEADER + 168..FILE_HEADER + 170].copy_from_slice(&0u16.to_le_bytes());
        none.extend(grid);
        (zip, none)
    }

    #[test]
    fn leaves_stream_past_as_read_and_a_file_cut_among_them_names_the_leaf() {
        let (zip, none) = teapot_uncompressed();
        let (a, b) = (read(&zip).unwrap(), read(&none).unwrap());
        assert_eq!(a.data, b.data, "codec NONE and ZIP give the same grid");
        // From a stream of unknown length too (no size to check against up front).
        let cut = &none[..none.len() - 3 * LEAF_SIZE];
        let e = read_nanovdb_from(Path::new("s.nvdb"), cut)
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.nvdb") && e.contains("truncated"), "{e}");
        assert!(e.contains("ends within leaf"), "{e}");
        let e = read(cut).unwrap_err().to_string();
        assert!(e.contains("lies past the end of the file"), "{e}");
        // From a file of codec NONE, bricks seek past the leaves they do not need.
        let path = crate::test_files::write("nanovdb", "teapot-none.nvdb", &none);
        let whole = read_nanovdb_brick(&path, None).unwrap();
        assert_eq!(whole.data, a.data);
        crate::io::window::assert_bricks_read_as_cut("teapot-none.nvdb", &whole, |brick| {
            read_nanovdb_brick(&path, Some(brick))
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
