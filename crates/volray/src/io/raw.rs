//! Headerless ("raw") voxel files and the byte decoding shared by all readers.

use super::memory::{checked_volume_bytes, file_volume_bytes};
use super::window::{VoxelWindow, read_window_seeking};
use crate::error::{Error, Result};
use crate::volume::{Grid, VoxelData, VoxelType};
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// Byte order of multi-byte voxels; `little` or `big` in scene files and on the command line.
///
/// ```
/// use volray::io::raw::Endian;
///
/// assert_eq!("big".parse::<Endian>(), Ok(Endian::Big));
/// assert!("middle".parse::<Endian>().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "scene-files",
    derive(serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Endian {
    /// Least significant byte first.
    Little,
    /// Most significant byte first.
    Big,
}

/// A voxel type decoded from its bytes in either order.
pub(crate) trait FromEndian: Sized {
    /// The voxel of `bytes` (exactly its size) stored in `endian` order.
    fn from_endian(bytes: &[u8], endian: Endian) -> Self;
}

macro_rules! from_endian {
    ($($t:ty),*) => {$(
        impl FromEndian for $t {
            #[inline]
            fn from_endian(bytes: &[u8], endian: Endian) -> Self {
                let a = bytes.try_into().expect("voxels are cut whole");
                match endian {
                    Endian::Little => <$t>::from_le_bytes(a),
                    Endian::Big => <$t>::from_be_bytes(a),
                }
            }
        }
    )*};
}
from_endian!(u8, i8, u16, i16, u32, i32, f32, f64);

impl std::str::FromStr for Endian {
    type Err = String;

    /// `little` or `big`.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "little" => Ok(Endian::Little),
            "big" => Ok(Endian::Big),
            _ => Err(format!("unknown byte order `{s}`, expected little or big")),
        }
    }
}

/// Bytes decoded per step by [`read_voxels`]: small enough that the staging buffer is noise next
/// to the volume, large enough that reads stay efficient.
const CHUNK: usize = 1 << 20;

/// Reads exactly `dims` voxels of `voxel_type` from `reader` and decodes them, without holding
/// the whole byte stream in memory: u8 data is read straight into the voxel array, other types
/// through a 1 MiB staging buffer, so peak memory stays near the size of the voxels. A stream
/// that ends early is reported as truncated. `path` names the source in errors. The voxel
/// count is checked against the memory the process may use before anything is allocated, and
/// the array grows with the data read (doubling, the last step exact), so a header that
/// claims more voxels than its stream holds ends at the stream's end, not in the allocator.
pub fn read_voxels(
    path: &Path,
    reader: &mut (impl Read + ?Sized),
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    checked_volume_bytes(path, dims.map(|n| n as u64), voxel_type)?;
    let count = dims.iter().product::<usize>();
    let truncated = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            Error::data(
                path,
                format!(
                    "truncated: the data ends before {count} voxels of {}",
                    voxel_type.name()
                ),
            )
        } else {
            Error::io(path, e)
        }
    };
    if voxel_type == VoxelType::U8 {
        let mut data: Vec<u8> = Vec::new();
        while data.len() < count {
            let len = data.len();
            data.reserve_exact(growth(len, count));
            data.resize(data.capacity().min(count), 0);
            reader.read_exact(&mut data[len..]).map_err(truncated)?;
        }
        return Ok(VoxelData::U8(Grid::new(dims, data)?));
    }
    macro_rules! typed {
        ($variant:ident, $t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            let mut values: Vec<$t> = Vec::new();
            let mut buf = vec![0u8; (CHUNK / N).min(count) * N];
            while values.len() < count {
                if values.len() == values.capacity() {
                    values.reserve_exact(growth(values.len(), count));
                }
                let n = ((values.capacity().min(count) - values.len()) * N).min(buf.len());
                reader.read_exact(&mut buf[..n]).map_err(truncated)?;
                values.extend(
                    buf[..n]
                        .chunks_exact(N)
                        .map(|c| <$t>::from_endian(c, endian)),
                );
            }
            VoxelData::$variant(Grid::new(dims, values)?)
        }};
    }
    Ok(match voxel_type {
        VoxelType::U8 => unreachable!("read above"),
        VoxelType::I8 => typed!(I8, i8),
        VoxelType::U16 => typed!(U16, u16),
        VoxelType::I16 => typed!(I16, i16),
        VoxelType::U32 => typed!(U32, u32),
        VoxelType::I32 => typed!(I32, i32),
        VoxelType::F32 => typed!(F32, f32),
        VoxelType::F64 => typed!(F64, f64),
    })
}

/// Decodes `bytes` (exactly the voxel count times the type size) into typed voxels.
pub fn decode(
    bytes: &[u8],
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
) -> Result<VoxelData> {
    let needed = dims.iter().product::<usize>() * voxel_type.size();
    if bytes.len() != needed {
        return Err(Error::Invalid(format!(
            "{} bytes given, {}x{}x{} {} needs {needed}",
            bytes.len(),
            dims[0],
            dims[1],
            dims[2],
            voxel_type.name()
        )));
    }
    read_voxels(
        Path::new("(memory)"),
        &mut &bytes[..],
        dims,
        voxel_type,
        endian,
    )
}

/// Reads a raw file of `dims` voxels of `voxel_type` starting `offset` bytes into the file.
/// The file must hold exactly that many bytes after the offset: a shorter file is truncated, a
/// longer one almost always means wrong dims or type, and both are refused with the sizes.
pub fn read_raw(
    path: &Path,
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
    offset: u64,
) -> Result<VoxelData> {
    read_raw_window(
        path,
        dims,
        voxel_type,
        endian,
        offset,
        VoxelWindow::whole(dims),
    )
}

/// [`read_raw`] of the voxels in `window` only, read by seeking past the rest: memory holds
/// the window. The file is checked as for the whole grid.
pub fn read_raw_window(
    path: &Path,
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
    offset: u64,
    window: VoxelWindow,
) -> Result<VoxelData> {
    let needed = file_volume_bytes(path, dims, voxel_type, &window)?;
    let mut file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let available = len.saturating_sub(offset);
    let desc = format!("{}x{}x{} {}", dims[0], dims[1], dims[2], voxel_type.name());
    if available < needed {
        return Err(Error::data(
            path,
            format!(
                "truncated: dims {desc} need {needed} bytes after offset {offset}, the file has {available}"
            ),
        ));
    }
    if available > needed {
        return Err(Error::data(
            path,
            format!(
                "dims {desc} need {needed} bytes after offset {offset}, the file has {available}: check dims, type and offset"
            ),
        ));
    }
    if !window.is_whole(dims) {
        return read_window_seeking(path, &mut file, offset, dims, window, voxel_type, endian);
    }
    file.seek(SeekFrom::Start(offset))
        .map_err(|e| Error::io(path, e))?;
    read_voxels(
        path,
        &mut std::io::BufReader::new(file),
        dims,
        voxel_type,
        endian,
    )
}

/// Writes the voxels of `data`, x fastest, little-endian: the payload of the files volray
/// writes.
#[cfg(feature = "formats")]
pub(crate) fn write_voxels_le(
    w: &mut impl std::io::Write,
    data: &VoxelData,
) -> std::io::Result<()> {
    crate::with_grid!(data, g => {
        for v in g.data() {
            w.write_all(&v.to_le_bytes())?;
        }
    });
    Ok(())
}

/// Voxels to add to an array of `len` on its way to `count`: as many as it holds (at least
/// 64 Ki), never past `count`.
fn growth(len: usize, count: usize) -> usize {
    (count - len).min(len.max(1 << 16))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_swapping_round_trips() {
        let values: Vec<u16> = vec![0, 1, 0x1234, 0xffff, 3272, 256, 2, 7];
        let be: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        let le: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let from_be = decode(&be, [2, 2, 2], VoxelType::U16, Endian::Big).unwrap();
        let from_le = decode(&le, [2, 2, 2], VoxelType::U16, Endian::Little).unwrap();
        assert_eq!(from_be, from_le);
        assert_eq!(from_be.at(0, 1, 0), 0x1234 as f32);
        // Reading big-endian bytes as little-endian swaps each value.
        let swapped = decode(&be, [2, 2, 2], VoxelType::U16, Endian::Little).unwrap();
        assert_eq!(swapped.at(0, 1, 0), 0x3412 as f32);

        let floats: Vec<f64> = vec![1.5, -2.25, 1e-300, 3.0, 0.0, -0.0, 7.0, 8.0];
        let be: Vec<u8> = floats.iter().flat_map(|v| v.to_be_bytes()).collect();
        let d = decode(&be, [2, 2, 2], VoxelType::F64, Endian::Big).unwrap();
        assert_eq!(d.at(1, 0, 0), -2.25);
        let ints: Vec<i32> = vec![-5, 5, i32::MIN, i32::MAX, 0, 1, 2, 3];
        let le: Vec<u8> = ints.iter().flat_map(|v| v.to_le_bytes()).collect();
        assert_eq!(
            decode(&le, [2, 2, 2], VoxelType::I32, Endian::Little)
                .unwrap()
                .at(0, 0, 0),
            -5.0
        );
    }

    #[test]
    fn streaming_decode_equals_decode_across_chunk_boundaries() {
        // More than one staging chunk of u16, rows of odd length.
        let row = CHUNK / 2 + 12_345;
        let count = 4 * row;
        let values: Vec<u16> = (0..count)
            .map(|i| ((i * 2654435761usize) >> 7) as u16)
            .collect();
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        let dims = [row, 2, 2];
        let streamed = read_voxels(
            Path::new("s"),
            &mut &bytes[..],
            dims,
            VoxelType::U16,
            Endian::Big,
        )
        .unwrap();
        assert_eq!(
            streamed,
            decode(&bytes, dims, VoxelType::U16, Endian::Big).unwrap()
        );
        let e = read_voxels(
            Path::new("s"),
            &mut &bytes[..bytes.len() - 1],
            dims,
            VoxelType::U16,
            Endian::Big,
        )
        .unwrap_err();
        assert!(e.to_string().contains("truncated"), "{e}");
    }

    #[test]
    fn wrong_byte_count_is_refused() {
        assert!(decode(&[0u8; 15], [2, 2, 2], VoxelType::U16, Endian::Little).is_err());
    }
}
