//! VTK XML ImageData files (`.vti`): one piece, one-component point arrays.
//!
//! Read: the `ascii`, `binary` (base64) and `appended` (raw or base64) formats, data compressed
//! with `vtkZLibDataCompressor` or not, `UInt32` and `UInt64` headers, either byte order,
//! `WholeExtent`, `Origin`, `Spacing` and `Direction` (the placement, in the file's own
//! coordinates: the format has no anatomical frame), and the choice of a point array by name
//! (the `Scalars` array of `PointData`, else the first, when none is named). Not read: several
//! pieces, other compressors (LZ4, LZMA), arrays of several components, 64-bit integers.
//!
//! The file is read twice, streaming both times: a scan of the tags up to the appended data
//! (the character data of inline arrays passed over byte by byte), then the chosen array from
//! where the scan found it, decoded straight into the voxel array.

mod base64;
mod scan;

use super::memory::{check_allocation, file_volume_bytes};
use super::raw::{Endian, read_voxels};
use super::stream::{open_regular_file, read_ascii_window};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, VoxelWindow, brick_window, read_window_streaming};
use crate::error::{Error, Result};
use crate::volume::{VoxelData, VoxelType};
use base64::Base64Reader;
use scan::{ArrayFormat, ArrayTag, Layout, scan};
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::Path;

/// Reads the point array `array` (when `None`: the `Scalars` array, else the first) of the
/// `.vti` file at `path`.
///
/// ```
/// use volray::io::vti::read_vti;
///
/// let dir = std::env::temp_dir().join(format!("volray-vti-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let path = dir.join("cube.vti");
/// std::fs::write(&path, r#"<VTKFile type="ImageData" version="1.0">
///   <ImageData WholeExtent="0 1 0 1 0 1" Origin="0 0 5" Spacing="1 1 2">
///     <Piece Extent="0 1 0 1 0 1"><PointData>
///       <DataArray type="UInt8" Name="density" format="ascii">0 1 2 3 4 5 6 7</DataArray>
///     </PointData></Piece>
///   </ImageData></VTKFile>"#)?;
/// let loaded = read_vti(&path, None)?;
/// assert_eq!(loaded.data.at(1, 1, 1), 7.0);
/// assert_eq!(loaded.placement.unwrap().origin, volray::math::Vec3::new(0.0, 0.0, 5.0));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_vti(path: &Path, array: Option<&str>) -> Result<LoadedVolume> {
    read_vti_brick(path, array, None)
}

/// [`read_vti`] of one brick of the volume (all of it for `None`): binary voxels (inline or
/// appended, raw, base64 or compressed) are streamed up to the brick's last row, those
/// outside it dropped, so memory holds only the brick; so are ascii numbers, parsed up to
/// the brick's last.
pub fn read_vti_brick(
    path: &Path,
    array: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let (file, len) = open_regular_file(path)?;
    read_source(path, file, len, array, brick)
}

/// [`read_vti`] from any seekable source of `len` bytes (a file, bytes in memory); `path`
/// names it in errors.
///
/// ```
/// use volray::io::vti::read_vti_from;
///
/// let bytes = br#"<VTKFile type="PolyData"></VTKFile>"#;
/// let source = std::io::Cursor::new(&bytes[..]);
/// let e = read_vti_from(std::path::Path::new("mesh.vtp"), source, bytes.len() as u64, None);
/// assert!(e.unwrap_err().to_string().contains("volray reads ImageData"));
/// ```
pub fn read_vti_from(
    path: &Path,
    source: impl Read + Seek,
    len: u64,
    array: Option<&str>,
) -> Result<LoadedVolume> {
    read_source(path, source, len, array, None)
}

fn read_source(
    path: &Path,
    source: impl Read + Seek,
    len: u64,
    array: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let mut reader = BufReader::new(source);
    let layout = scan(path, &mut reader)?;
    let (tag, voxel_type) = choose(path, &layout, array)?;
    let dims = layout.dims;
    let window = brick_window(path, brick, dims)?;
    // The whole array's bytes, checked against the budget when the whole is read.
    file_volume_bytes(path, dims, voxel_type, &window)?;
    let start = match tag.format {
        ArrayFormat::Appended { offset } => {
            let base = layout.appended.ok_or_else(|| {
                Error::data(
                    path,
                    format!(
                        "array `{}` is appended, but the file has no AppendedData",
                        tag.name
                    ),
                )
            })?;
            base.start
                .checked_add(offset)
                .filter(|&s| s <= len)
                .ok_or_else(|| {
                    Error::data(
                        path,
                        format!(
                            "array `{}`: offset {offset} lies past the end of the file",
                            tag.name
                        ),
                    )
                })?
        }
        _ => tag.content_start,
    };
    reader
        .seek(SeekFrom::Start(start))
        .map_err(|e| Error::io(path, e))?;
    let base64 = match tag.format {
        ArrayFormat::Ascii => {
            let data = read_ascii_window(path, dims, window, &mut UntilTag(reader))?;
            return Ok(located(data, &layout, &tag.name).in_whole(dims, window.lo));
        }
        ArrayFormat::Binary => true,
        ArrayFormat::Appended { .. } => layout.appended.is_some_and(|a| a.base64),
    };
    let mut source: Box<dyn Read> = if base64 {
        Box::new(Base64Reader::new(reader))
    } else {
        Box::new(reader)
    };
    let array = (tag, voxel_type, window);
    let data = read_binary(path, &layout, array, &mut source, len).map_err(|e| match e {
        Error::Io { source, .. } if source.kind() == std::io::ErrorKind::InvalidData => {
            Error::data(path, format!("array `{}`: {source}", tag.name))
        }
        other => other,
    })?;
    let loaded = located(data, &layout, &tag.name);
    Ok(if window.is_whole(dims) {
        loaded
    } else {
        loaded.in_whole(dims, window.lo)
    })
}

/// The character data of an element: the bytes of `R` up to the next `<`.
struct UntilTag<R>(R);

impl<R: BufRead> Read for UntilTag<R> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = {
            let buf = self.fill_buf()?;
            let n = buf.len().min(out.len());
            out[..n].copy_from_slice(&buf[..n]);
            n
        };
        self.consume(n);
        Ok(n)
    }
}

impl<R: BufRead> BufRead for UntilTag<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        let buf = self.0.fill_buf()?;
        let end = buf.iter().position(|&b| b == b'<').unwrap_or(buf.len());
        Ok(&buf[..end])
    }

    fn consume(&mut self, n: usize) {
        self.0.consume(n);
    }
}

/// The array to read: the one named, else the `Scalars` one of `PointData`, else the first.
fn choose<'a>(
    path: &Path,
    layout: &'a Layout,
    array: Option<&str>,
) -> Result<(&'a ArrayTag, VoxelType)> {
    let names = || {
        layout
            .arrays
            .iter()
            .map(|a| a.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let wanted = array.or(layout.scalars.as_deref());
    let tag = match wanted {
        Some(name) => layout.arrays.iter().find(|a| a.name == name),
        None => layout.arrays.first(),
    };
    let Some(tag) = tag else {
        return Err(Error::data(
            path,
            match (array, layout.arrays.is_empty()) {
                (_, true) => "no point data: the file has no array on its points".to_string(),
                (Some(name), false) => format!("no point array `{name}`; the file has {}", names()),
                (None, false) => format!(
                    "PointData names Scalars `{}`, which is not among its arrays ({})",
                    wanted.unwrap_or_default(),
                    names()
                ),
            },
        ));
    };
    if tag.components != 1 {
        return Err(Error::data(
            path,
            format!(
                "point array `{}` has {} components; volray reads one value per voxel",
                tag.name, tag.components
            ),
        ));
    }
    let voxel_type = tag
        .voxel_type()
        .map_err(|m| Error::data(path, format!("point array `{}`: {m}", tag.name)))?;
    Ok((tag, voxel_type))
}

/// Reads the binary data of `tag` (after any base64 decoding): the header words, then the
/// voxels of `window`, decompressed block by block when the file names a compressor.
fn read_binary(
    path: &Path,
    layout: &Layout,
    (tag, voxel_type, window): (&ArrayTag, VoxelType, VoxelWindow),
    source: &mut dyn Read,
    file_len: u64,
) -> Result<VoxelData> {
    let dims = layout.dims;
    let expected = file_volume_bytes(path, dims, voxel_type, &window)?;
    let voxels = |source: &mut dyn Read| {
        let endian = layout.endian;
        if window.is_whole(dims) {
            read_voxels(path, source, dims, voxel_type, endian)
        } else {
            read_window_streaming(path, source, dims, window, voxel_type, endian)
        }
        .map_err(|e| retag(path, tag, e))
    };
    let word = |source: &mut dyn Read| -> Result<u64> {
        let mut b = [0u8; 8];
        let n = layout.header_bytes;
        source
            .read_exact(&mut b[..n])
            .map_err(|e| truncated(path, tag, e))?;
        Ok(match (layout.endian, n) {
            (Endian::Little, 4) => u64::from(u32::from_le_bytes(b[..4].try_into().expect("4"))),
            (Endian::Big, 4) => u64::from(u32::from_be_bytes(b[..4].try_into().expect("4"))),
            (Endian::Little, _) => u64::from_le_bytes(b),
            (Endian::Big, _) => u64::from_be_bytes(b),
        })
    };
    if !layout.compressed {
        let bytes = word(source)?;
        if bytes != expected {
            return Err(Error::data(
                path,
                format!(
                    "array `{}`: its header gives {bytes} bytes, WholeExtent and type need {expected}",
                    tag.name
                ),
            ));
        }
        return voxels(source);
    }
    let blocks = word(source)?;
    let block_size = word(source)?;
    let last_size = word(source)?;
    let last = if last_size == 0 {
        block_size
    } else {
        last_size
    };
    let total = blocks
        .checked_sub(1)
        .and_then(|full| full.checked_mul(block_size))
        .and_then(|b| b.checked_add(last));
    if total != Some(expected) || last > block_size {
        return Err(Error::data(
            path,
            format!(
                "array `{}`: its compression header gives {blocks} blocks of {block_size} bytes \
                 (the last {last}), WholeExtent and type need {expected} bytes",
                tag.name
            ),
        ));
    }
    // A block decompresses to one byte or more, so the block count is bounded by the voxel
    // bytes checked above; the compressed sizes by the file.
    check_allocation(path, blocks.saturating_mul(8))?;
    let mut compressed = Vec::with_capacity(blocks as usize);
    for _ in 0..blocks {
        let size = word(source)?;
        if size > file_len {
            return Err(Error::data(
                path,
                format!(
                    "array `{}`: a compressed block of {size} bytes is larger than the file",
                    tag.name
                ),
            ));
        }
        compressed.push(size);
    }
    let mut stream = Blocks {
        source,
        compressed,
        block_size,
        last,
        next: 0,
        buf: Vec::new(),
        pos: 0,
    };
    voxels(&mut stream)
}

/// The data of a truncated header word.
fn truncated(path: &Path, tag: &ArrayTag, e: std::io::Error) -> Error {
    if e.kind() == std::io::ErrorKind::UnexpectedEof {
        Error::data(
            path,
            format!(
                "array `{}`: truncated: the data end inside its header",
                tag.name
            ),
        )
    } else {
        Error::io(path, e)
    }
}

/// Names the array in a decoding error.
fn retag(path: &Path, tag: &ArrayTag, e: Error) -> Error {
    match e {
        Error::Io { source, .. } => Error::data(path, format!("array `{}`: {source}", tag.name)),
        Error::Data { message, .. } => {
            Error::data(path, format!("array `{}`: {message}", tag.name))
        }
        other => other,
    }
}

/// The decompressed bytes of zlib blocks, one block held at a time.
struct Blocks<'a> {
    source: &'a mut dyn Read,
    compressed: Vec<u64>,
    block_size: u64,
    last: u64,
    next: usize,
    buf: Vec<u8>,
    pos: usize,
}

impl Read for Blocks<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.pos == self.buf.len() {
            let Some(&size) = self.compressed.get(self.next) else {
                return Ok(0);
            };
            let raw = if self.next + 1 == self.compressed.len() {
                self.last
            } else {
                self.block_size
            };
            self.buf.clear();
            let mut z = flate2::read::ZlibDecoder::new((&mut *self.source).take(size));
            (&mut z).take(raw).read_to_end(&mut self.buf).map_err(|e| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!("compressed block {} is corrupt: {e}", self.next),
                )
            })?;
            if self.buf.len() as u64 != raw {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "compressed block {} gives {} bytes, the header says {raw}",
                        self.next,
                        self.buf.len()
                    ),
                ));
            }
            // The decoder may stop before the block's last compressed bytes (its checksum):
            // the next block starts after all of them.
            std::io::copy(&mut z.into_inner(), &mut std::io::sink())?;
            self.next += 1;
            self.pos = 0;
        }
        let n = (self.buf.len() - self.pos).min(out.len());
        out[..n].copy_from_slice(&self.buf[self.pos..self.pos + n]);
        self.pos += n;
        Ok(n)
    }
}

/// The voxels where the file puts them: point `(i, j, k)` of the extent at
/// `Origin + Direction * ((extent_min + (i, j, k)) * Spacing)`.
fn located(data: VoxelData, layout: &Layout, name: &str) -> LoadedVolume {
    let s = layout.spacing;
    let axes = [0, 1, 2].map(|a| layout.direction[a] * s[a]);
    let first = layout.extent_min.map(|e| e as f32);
    let origin = layout.origin + axes[0] * first[0] + axes[1] * first[1] + axes[2] * first[2];
    let mut loaded = LoadedVolume::placed(data, Some(s), Some(FilePlacement { origin, axes }));
    loaded.details.push(("array".into(), name.to_string()));
    loaded
}

/// The voxel type of a VTK XML `type` attribute.
fn voxel_type(ty: &str) -> std::result::Result<VoxelType, String> {
    Ok(match ty {
        "Int8" | "Char" => VoxelType::I8,
        "UInt8" | "UnsignedChar" => VoxelType::U8,
        "Int16" | "Short" => VoxelType::I16,
        "UInt16" | "UnsignedShort" => VoxelType::U16,
        "Int32" | "Int" => VoxelType::I32,
        "UInt32" | "UnsignedInt" => VoxelType::U32,
        "Float32" | "Float" => VoxelType::F32,
        "Float64" | "Double" => VoxelType::F64,
        "Int64" | "UInt64" | "Long" | "UnsignedLong" | "IdType" => {
            return Err(format!(
                "type {ty}: 64-bit integers are not stored by volray"
            ));
        }
        other => return Err(format!("unknown type `{other}`")),
    })
}

#[cfg(test)]
mod tests;
