//! Reading one box of a volume file's voxels: the brick a rank of a sort-last render holds.
//! Uncompressed data is read by seeking to each run of rows the box covers; a stream
//! (compressed data) is decoded in order and the rows outside the box dropped, so memory
//! holds the box only.

use super::memory::checked_volume_bytes;
use super::raw::{Endian, FromEndian};
use crate::error::{Error, Result};
use crate::volume::{CellBox, Grid, KdSplit, VoxelData, VoxelType};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// A box of voxels: `dims` voxels from `lo` on each axis, in a file's index order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VoxelWindow {
    /// First voxel on each axis.
    pub lo: [usize; 3],
    /// Voxels on each axis.
    pub dims: [usize; 3],
}

impl VoxelWindow {
    /// The whole of a grid of `dims` voxels.
    #[must_use]
    pub fn whole(dims: [usize; 3]) -> Self {
        VoxelWindow { lo: [0; 3], dims }
    }

    /// Whether this is all of a grid of `dims` voxels.
    #[must_use]
    pub fn is_whole(&self, dims: [usize; 3]) -> bool {
        self.lo == [0; 3] && self.dims == dims
    }

    /// The same voxels after the axes `flip` names are mirrored in a grid of `dims`: voxel `i`
    /// becomes `dims - 1 - i` on those axes. Mirroring twice gives the window back.
    #[must_use]
    pub fn mirrored(&self, dims: [usize; 3], flip: [bool; 3]) -> Self {
        let lo = std::array::from_fn(|a| {
            if flip[a] {
                dims[a] - self.lo[a] - self.dims[a]
            } else {
                self.lo[a]
            }
        });
        VoxelWindow {
            lo,
            dims: self.dims,
        }
    }

    /// Errors unless the window is a box of at least 2 voxels per axis inside `dims`.
    fn check(&self, path: &Path, dims: [usize; 3]) -> Result<()> {
        let inside = (0..3).all(|a| {
            self.dims[a] >= 2
                && self.lo[a]
                    .checked_add(self.dims[a])
                    .is_some_and(|end| end <= dims[a])
        });
        if inside {
            return Ok(());
        }
        Err(Error::data(
            path,
            format!(
                "a window of {:?} voxels at {:?} is not a box of the {}x{}x{} grid",
                self.dims, self.lo, dims[0], dims[1], dims[2]
            ),
        ))
    }
}

/// Which brick of a volume to read: brick `rank` of the [`KdSplit`] of its lattice into
/// `ranks`, with `ghost` layers of points around its cells, the lattice being the file's grid
/// with the axes `flip` names mirrored (as a scene's `flip` key does after reading).
///
/// ```
/// use volray::io::window::BrickOf;
///
/// let brick = BrickOf { rank: 1, ranks: 2, ghost: 2, flip: [false; 3] };
/// // 64 cells along x: rank 1 owns cells 32..64 and reads points 30..65.
/// let window = brick.window([65, 9, 9])?;
/// assert_eq!((window.lo, window.dims), ([30, 0, 0], [35, 9, 9]));
/// // With x mirrored, those lattice points are the file's first 35.
/// let flipped = BrickOf { flip: [true, false, false], ..brick };
/// assert_eq!(flipped.file_window([65, 9, 9])?.lo, [0, 0, 0]);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BrickOf {
    /// The brick, `0..ranks`.
    pub rank: usize,
    /// Bricks in the split.
    pub ranks: usize,
    /// Layers of lattice points read around the brick's cells.
    pub ghost: usize,
    /// Axes mirrored between the file and the lattice.
    pub flip: [bool; 3],
}

impl BrickOf {
    /// The cells the brick owns in a lattice of `dims` points.
    pub fn cells(&self, dims: [usize; 3]) -> Result<CellBox> {
        let split = KdSplit::new(dims, self.ranks)?;
        split.bricks().get(self.rank).copied().ok_or_else(|| {
            Error::Invalid(format!(
                "brick {} of a split into {}",
                self.rank, self.ranks
            ))
        })
    }

    /// The lattice points the brick reads in a lattice of `dims` points.
    pub fn window(&self, dims: [usize; 3]) -> Result<VoxelWindow> {
        let (lo, hi) = self.cells(dims)?.points(dims, self.ghost);
        Ok(VoxelWindow {
            lo,
            dims: std::array::from_fn(|a| hi[a] - lo[a]),
        })
    }

    /// [`BrickOf::window`] in the file's index order (before the flips).
    pub fn file_window(&self, dims: [usize; 3]) -> Result<VoxelWindow> {
        Ok(self.window(dims)?.mirrored(dims, self.flip))
    }
}

/// The window of a file's `dims` grid a reader reads for `brick`: the brick's
/// ([`BrickOf::file_window`]), or the whole grid for `None`; an error names the file at
/// `path`.
pub(crate) fn brick_window(
    path: &Path,
    brick: Option<&BrickOf>,
    dims: [usize; 3],
) -> Result<VoxelWindow> {
    match brick {
        Some(b) => b.file_window(dims).map_err(|e| match e {
            Error::Invalid(message) => Error::data(path, message),
            other => other,
        }),
        None => Ok(VoxelWindow::whole(dims)),
    }
}

/// Asserts that `read` gives every rank's brick of `whole` (2, 3 and 5 ranks, some flipped,
/// two ghost layers) as the window of `whole` the brick covers, placed as `whole` is.
#[cfg(test)]
pub(crate) fn assert_bricks_read_as_cut(
    what: &str,
    whole: &super::volume_file::LoadedVolume,
    read: impl Fn(&BrickOf) -> Result<super::volume_file::LoadedVolume>,
) {
    let dims = whole.data.dims();
    for (ranks, flip) in [
        (2, [false; 3]),
        (3, [true, false, true]),
        (5, [false, true, false]),
    ] {
        for rank in 0..ranks {
            let brick = BrickOf {
                rank,
                ranks,
                ghost: 2,
                flip,
            };
            let window = brick.file_window(dims).unwrap();
            let got = read(&brick).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!((got.whole_dims, got.window_lo), (dims, window.lo), "{what}");
            let cut = whole.data.window(window.lo, window.dims).unwrap();
            assert_eq!(got.data, cut, "{what}: rank {rank} of {ranks}");
            assert_eq!(got.placement, whole.placement, "{what}");
        }
    }
}

/// Where the bytes of a volume's rows come from, in increasing offsets.
trait RowSource {
    /// Fills `buf` with the bytes at `offset` (from the first voxel), at or past the end of
    /// the previous read.
    fn read_at(&mut self, offset: u64, buf: &mut [u8]) -> std::io::Result<()>;
}

/// A file read by seeking: rows far outside the window are never read. Reads go through a
/// buffer of [`RUN_BYTES`], so rows a short gap apart (a window cut across x) cost one read
/// of the span, not a system call each.
struct Seeking<'a> {
    file: std::io::BufReader<&'a mut std::fs::File>,
    /// The file offset the reader is at.
    position: u64,
}

impl RowSource for Seeking<'_> {
    fn read_at(&mut self, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
        // Offsets only grow, and what lies in the buffer is kept by a relative seek.
        let gap = offset - self.position;
        let gap = i64::try_from(gap).map_err(|_| std::io::ErrorKind::InvalidInput)?;
        self.file.seek_relative(gap)?;
        self.file.read_exact(buf)?;
        self.position = offset + buf.len() as u64;
        Ok(())
    }
}

/// A stream read in order: the bytes between two reads are decoded and dropped.
// Compressed and NIfTI data only, which the `formats` feature reads.
#[cfg_attr(not(feature = "formats"), allow(dead_code))]
struct Streaming<'a, R: ?Sized> {
    reader: &'a mut R,
    position: u64,
}

impl<R: Read + ?Sized> RowSource for Streaming<'_, R> {
    fn read_at(&mut self, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
        let gap = offset - self.position;
        let skipped = std::io::copy(&mut self.reader.take(gap), &mut std::io::sink())?;
        if skipped < gap {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        self.reader.read_exact(buf)?;
        self.position = offset + buf.len() as u64;
        Ok(())
    }
}

/// Reads `window` of a raw grid of `dims` voxels that starts `start` bytes into `file`
/// (whose length the caller has checked), seeking past the rest.
pub(crate) fn read_window_seeking(
    path: &Path,
    file: &mut std::fs::File,
    start: u64,
    dims: [usize; 3],
    window: VoxelWindow,
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    file.seek(SeekFrom::Start(start))
        .map_err(|e| Error::io(path, e))?;
    let mut source = Seeking {
        file: std::io::BufReader::with_capacity(RUN_BYTES, file),
        position: 0,
    };
    read_window(path, &mut source, dims, window, voxel_type, endian)
}

/// Reads `window` of a grid of `dims` voxels from a stream in order (decompressed data),
/// dropping the voxels outside it and stopping after its last row.
#[cfg_attr(not(feature = "formats"), allow(dead_code))]
pub(crate) fn read_window_streaming(
    path: &Path,
    reader: &mut (impl Read + ?Sized),
    dims: [usize; 3],
    window: VoxelWindow,
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    let mut source = Streaming {
        reader,
        position: 0,
    };
    read_window(path, &mut source, dims, window, voxel_type, endian)
}

/// Bytes read per step at most: rows are read in runs up to this size.
const RUN_BYTES: usize = 1 << 20;

/// Reads the rows of `window` from `source`, merging rows that lie next to each other in the
/// file (a window spanning whole rows, or whole slices) into one read.
fn read_window(
    path: &Path,
    source: &mut dyn RowSource,
    dims: [usize; 3],
    window: VoxelWindow,
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    window.check(path, dims)?;
    checked_volume_bytes(path, window.dims.map(|n| n as u64), voxel_type)?;
    macro_rules! typed {
        ($variant:ident, $t:ty) => {{
            let values: Vec<$t> = read_rows(path, source, dims, window, voxel_type, |b| {
                <$t>::from_endian(b, endian)
            })?;
            VoxelData::$variant(Grid::new(window.dims, values)?)
        }};
    }
    Ok(match voxel_type {
        VoxelType::U8 => typed!(U8, u8),
        VoxelType::I8 => typed!(I8, i8),
        VoxelType::U16 => typed!(U16, u16),
        VoxelType::I16 => typed!(I16, i16),
        VoxelType::U32 => typed!(U32, u32),
        VoxelType::I32 => typed!(I32, i32),
        VoxelType::F32 => typed!(F32, f32),
        VoxelType::F64 => typed!(F64, f64),
    })
}

/// The window's voxels, decoded by `decode` from their bytes, x fastest. The array grows with
/// the data read (a stream may end early), each step exact.
fn read_rows<T>(
    path: &Path,
    source: &mut dyn RowSource,
    dims: [usize; 3],
    window: VoxelWindow,
    voxel_type: VoxelType,
    decode: impl Fn(&[u8]) -> T,
) -> Result<Vec<T>> {
    let size = voxel_type.size();
    let (w, lo) = (window.dims, window.lo);
    let row_bytes = w[0] * size;
    // Rows of the window that follow each other in the file, read as one run.
    let contiguous_rows = if w[0] == dims[0] {
        if w[1] == dims[1] { w[1] * w[2] } else { w[1] }
    } else {
        1
    };
    let per_run = contiguous_rows.min((RUN_BYTES / row_bytes).max(1));
    let count = w.iter().product::<usize>();
    let mut values: Vec<T> = Vec::new();
    let mut buf = vec![0u8; per_run * row_bytes];
    let truncated = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            Error::data(
                path,
                format!(
                    "truncated: the data ends before the {}x{}x{} voxels of {} at {:?}",
                    w[0],
                    w[1],
                    w[2],
                    voxel_type.name(),
                    lo
                ),
            )
        } else {
            Error::io(path, e)
        }
    };
    let rows = w[1] * w[2];
    let mut row = 0;
    while row < rows {
        let (y, z) = (lo[1] + row % w[1], lo[2] + row / w[1]);
        // A run stays within one slice unless the window spans whole slices.
        let in_slice = if contiguous_rows > w[1] {
            rows - row
        } else {
            w[1] - row % w[1]
        };
        let n = per_run.min(in_slice).min(contiguous_rows);
        let first = (z * dims[1] + y) * dims[0] + lo[0];
        let bytes = &mut buf[..n * row_bytes];
        source
            .read_at((first * size) as u64, bytes)
            .map_err(truncated)?;
        if values.len() + n * w[0] > values.capacity() {
            values.reserve_exact((count - values.len()).min(values.len().max(1 << 16)));
        }
        values.extend(bytes.chunks_exact(size).map(&decode));
        row += n;
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_bytes(dims: [usize; 3]) -> (Vec<u16>, Vec<u8>) {
        let values: Vec<u16> = (0..dims.iter().product::<usize>())
            .map(|i| ((i * 2654435761usize) >> 9) as u16)
            .collect();
        let bytes = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        (values, bytes)
    }

    #[test]
    fn windows_read_by_seeking_and_streaming_equal_the_whole_grid_cut() {
        let dims = [7, 5, 6];
        let (values, bytes) = grid_bytes(dims);
        let whole = VoxelData::U16(Grid::new(dims, values).unwrap());
        let path = std::env::temp_dir().join(format!("volray-window-{}.raw", std::process::id()));
        let mut file_bytes = vec![9u8; 13];
        file_bytes.extend_from_slice(&bytes);
        std::fs::write(&path, &file_bytes).unwrap();
        // Partial rows, whole rows, whole slices, and the whole grid.
        for (lo, w) in [
            ([1, 2, 0], [3, 2, 4]),
            ([0, 1, 2], [7, 3, 4]),
            ([0, 0, 1], [7, 5, 4]),
            ([0, 0, 0], dims),
            ([5, 3, 4], [2, 2, 2]),
        ] {
            let window = VoxelWindow { lo, dims: w };
            let cut = whole.window(lo, w).unwrap();
            let mut file = std::fs::File::open(&path).unwrap();
            let seeking = read_window_seeking(
                &path,
                &mut file,
                13,
                dims,
                window,
                VoxelType::U16,
                Endian::Big,
            )
            .unwrap();
            assert_eq!(seeking, cut, "seeking {lo:?} {w:?}");
            let streamed = read_window_streaming(
                &path,
                &mut &bytes[..],
                dims,
                window,
                VoxelType::U16,
                Endian::Big,
            )
            .unwrap();
            assert_eq!(streamed, cut, "streaming {lo:?} {w:?}");
        }
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_stream_ending_inside_the_window_is_truncated_and_a_window_outside_is_refused() {
        let dims = [4, 4, 4];
        let (_, bytes) = grid_bytes(dims);
        let window = VoxelWindow {
            lo: [1, 1, 1],
            dims: [2, 3, 3],
        };
        let short = &bytes[..bytes.len() - 40];
        let e = read_window_streaming(
            Path::new("s"),
            &mut &short[..],
            dims,
            window,
            VoxelType::U16,
            Endian::Big,
        )
        .unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
        // Ending after the window's last row is fine: the rest is never read.
        let after = &bytes[..(3 * 16 + 3 * 4) * 2];
        assert!(
            read_window_streaming(
                Path::new("s"),
                &mut &after[..],
                dims,
                VoxelWindow {
                    lo: [0, 0, 0],
                    dims: [4, 3, 3]
                },
                VoxelType::U16,
                Endian::Big
            )
            .is_ok()
        );
        let outside = VoxelWindow {
            lo: [3, 0, 0],
            dims: [2, 2, 2],
        };
        let e = read_window_streaming(
            Path::new("s"),
            &mut &bytes[..],
            dims,
            outside,
            VoxelType::U16,
            Endian::Big,
        )
        .unwrap_err();
        assert!(e.to_string().contains("is not a box"), "{e}");
    }

    #[test]
    fn mirroring_a_window_twice_gives_it_back() {
        let dims = [10, 8, 6];
        let w = VoxelWindow {
            lo: [1, 2, 3],
            dims: [4, 5, 2],
        };
        let flip = [true, false, true];
        let m = w.mirrored(dims, flip);
        assert_eq!(m.lo, [5, 2, 1]);
        assert_eq!(m.mirrored(dims, flip), w);
    }
}
