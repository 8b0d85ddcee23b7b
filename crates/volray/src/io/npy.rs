//! NumPy `.npy` files (format versions 1, 2 and 3): 3D arrays of every voxel type volray
//! stores, either byte order, C or Fortran order.
//!
//! volray's x is the axis that varies fastest in the file: the last axis of a C-order array
//! (`shape = (z, y, x)`, as napari, scikit-image and tifffile index volumes), the first of a
//! Fortran-order one (`(i, j, k)`, as nibabel's arrays are saved). Both read straight into the
//! voxel array, without a transpose. The format has no spacing or placement.

use super::memory::file_volume_bytes;
use super::raw::{Endian, read_voxels};
use super::stream::open_regular_file;
use super::volume_file::LoadedVolume;
use super::window::{BrickOf, brick_window, read_window_streaming};
use crate::error::{Error, Result};
use crate::volume::{VoxelData, VoxelType};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// The magic string that opens every `.npy` file.
const MAGIC: &[u8; 6] = b"\x93NUMPY";
/// The longest header accepted (version 1 allows 64 KiB; later ones far more, never needed).
const MAX_HEADER: usize = 1 << 20;

/// Reads a 3D array from the `.npy` file at `path`.
///
/// ```
/// use volray::io::npy::{read_npy, write_npy};
/// use volray::volume::{Grid, VoxelData};
///
/// let path = std::env::temp_dir().join(format!("volray-npy-doc-{}.npy", std::process::id()));
/// let data = VoxelData::I16(Grid::new([3, 2, 2], (0..12).map(|v| v * -7).collect())?);
/// write_npy(&path, &data)?;
/// assert_eq!(read_npy(&path)?.data, data);
/// # std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_npy(path: &Path) -> Result<LoadedVolume> {
    read_npy_brick(path, None)
}

/// [`read_npy`] of one brick of the volume (all of it for `None`): the voxels are streamed up
/// to the brick's last row, those outside it dropped, so memory holds only the brick.
pub fn read_npy_brick(path: &Path, brick: Option<&BrickOf>) -> Result<LoadedVolume> {
    let (file, len) = open_regular_file(path)?;
    read_stream(path, BufReader::new(file), Some(len), brick)
}

/// [`read_npy`] from a stream; `path` names the source in errors.
pub fn read_npy_from(path: &Path, reader: impl BufRead) -> Result<LoadedVolume> {
    read_stream(path, reader, None, None)
}

fn read_stream(
    path: &Path,
    mut reader: impl BufRead,
    len: Option<u64>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let truncated = |e: std::io::Error| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            Error::data(path, "truncated: the file ends inside its header")
        } else {
            Error::io(path, e)
        }
    };
    let mut preamble = [0u8; 8];
    reader.read_exact(&mut preamble).map_err(truncated)?;
    if &preamble[..6] != MAGIC {
        return Err(Error::data(path, "not a .npy file (no \\x93NUMPY magic)"));
    }
    let (major, minor) = (preamble[6], preamble[7]);
    let header_len = match major {
        1 => {
            let mut b = [0u8; 2];
            reader.read_exact(&mut b).map_err(truncated)?;
            usize::from(u16::from_le_bytes(b))
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            reader.read_exact(&mut b).map_err(truncated)?;
            u32::from_le_bytes(b) as usize
        }
        _ => {
            return Err(Error::data(
                path,
                format!("format version {major}.{minor}: volray reads .npy versions 1 to 3"),
            ));
        }
    };
    if header_len > MAX_HEADER {
        return Err(Error::data(
            path,
            format!("a header of {header_len} bytes: more than 1 MiB, not a volume's"),
        ));
    }
    let prefix = if major == 1 { 10 } else { 12 };
    let mut header = vec![0u8; header_len];
    reader.read_exact(&mut header).map_err(truncated)?;
    let header =
        std::str::from_utf8(&header).map_err(|_| Error::data(path, "the header is not text"))?;
    let array = parse_header(header).map_err(|m| Error::data(path, format!("header: {m}")))?;
    let window = brick_window(path, brick, array.dims)?;
    let whole = window.is_whole(array.dims);
    // The whole array's bytes, checked against the budget when the whole is read.
    let bytes = file_volume_bytes(path, array.dims, array.voxel_type, &window)?;
    if let Some(len) = len {
        let available = len.saturating_sub((prefix + header_len) as u64);
        if available < bytes {
            let [x, y, z] = array.dims;
            return Err(Error::data(
                path,
                format!(
                    "truncated: {x}x{y}x{z} {} need {bytes} bytes, the file holds {available}",
                    array.voxel_type.name()
                ),
            ));
        }
    }
    let (dims, voxel_type, endian) = (array.dims, array.voxel_type, array.endian);
    Ok(if whole {
        LoadedVolume::bare(read_voxels(path, &mut reader, dims, voxel_type, endian)?)
    } else {
        let data = read_window_streaming(path, &mut reader, dims, window, voxel_type, endian)?;
        LoadedVolume::bare(data).in_whole(dims, window.lo)
    })
}

/// What the header says.
#[derive(Debug, PartialEq)]
struct ArrayHeader {
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
}

/// Parses the header's Python dict literal:
/// `{'descr': '<f4', 'fortran_order': False, 'shape': (4, 3, 2), }`.
fn parse_header(text: &str) -> std::result::Result<ArrayHeader, String> {
    let body = text
        .trim()
        .strip_prefix('{')
        .and_then(|t| t.trim_end().strip_suffix('}'))
        .ok_or("expected a {...} dictionary")?;
    let value = |key: &str| -> std::result::Result<&str, String> {
        for quote in ['\'', '"'] {
            let k = format!("{quote}{key}{quote}");
            if let Some(at) = body.find(&k) {
                let rest = body[at + k.len()..].trim_start();
                return rest
                    .strip_prefix(':')
                    .map(str::trim_start)
                    .ok_or_else(|| format!("no value after `{key}`"));
            }
        }
        Err(format!("no `{key}` key"))
    };
    let descr = value("descr")?;
    let q = descr.chars().next().filter(|&c| c == '\'' || c == '"');
    let descr = q
        .and_then(|q| descr[1..].split(q).next())
        .ok_or("descr is not a string (structured arrays are not volumes)")?;
    let (voxel_type, endian) = dtype(descr)?;
    let fortran = value("fortran_order")?;
    let fortran = if fortran.starts_with("True") {
        true
    } else if fortran.starts_with("False") {
        false
    } else {
        return Err("fortran_order is neither True nor False".into());
    };
    let shape = value("shape")?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("shape is not a tuple")?;
    let shape: Vec<usize> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.trim_end_matches('L')
                .parse()
                .map_err(|_| format!("shape entry `{s}` is not a count"))
        })
        .collect::<std::result::Result<_, String>>()?;
    let [a, b, c] = <[usize; 3]>::try_from(shape.clone()).map_err(|_| {
        format!(
            "shape ({}) has {} axes; volray reads 3D arrays",
            inner.trim(),
            shape.len()
        )
    })?;
    let dims = if fortran { [a, b, c] } else { [c, b, a] };
    Ok(ArrayHeader {
        dims,
        voxel_type,
        endian,
    })
}

/// The voxel type and byte order of a NumPy dtype string such as `<f4` or `|u1`.
fn dtype(descr: &str) -> std::result::Result<(VoxelType, Endian), String> {
    let (order, code) = match descr.chars().next() {
        Some(c @ ('<' | '>' | '|' | '=')) => (c, &descr[1..]),
        _ => ('=', descr),
    };
    let voxel_type = match code {
        "u1" | "B" => VoxelType::U8,
        "i1" | "b" => VoxelType::I8,
        "u2" | "H" => VoxelType::U16,
        "i2" | "h" => VoxelType::I16,
        "u4" | "I" => VoxelType::U32,
        "i4" | "i" => VoxelType::I32,
        "f4" | "f" => VoxelType::F32,
        "f8" | "d" => VoxelType::F64,
        "i8" | "u8" | "q" | "Q" => {
            return Err(format!(
                "dtype {descr}: 64-bit integers are not stored by volray (save as float64 or a 32-bit type)"
            ));
        }
        _ => {
            return Err(format!(
                "dtype `{descr}` is not a scalar type volray stores"
            ));
        }
    };
    // '=' is the writer's native order; every platform NumPy writes such files on today is
    // little-endian.
    let endian = if order == '>' {
        Endian::Big
    } else {
        Endian::Little
    };
    Ok((voxel_type, endian))
}

/// Writes `data` as a version-1 `.npy` file (atomically): C order, little-endian, shape
/// `(z, y, x)`.
pub fn write_npy(path: &Path, data: &VoxelData) -> Result<()> {
    use std::io::Write;
    let [nx, ny, nz] = data.dims();
    let descr = match data.voxel_type() {
        VoxelType::U8 => "|u1",
        VoxelType::I8 => "|i1",
        VoxelType::U16 => "<u2",
        VoxelType::I16 => "<i2",
        VoxelType::U32 => "<u4",
        VoxelType::I32 => "<i4",
        VoxelType::F32 => "<f4",
        VoxelType::F64 => "<f8",
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({nz}, {ny}, {nx}), }}");
    // The data start on a multiple of 64 bytes, the header ending in a newline.
    while !(MAGIC.len() + 4 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    super::write_atomically(path, |w| {
        w.write_all(MAGIC)?;
        w.write_all(&[1, 0])?;
        w.write_all(&(header.len() as u16).to_le_bytes())?;
        w.write_all(header.as_bytes())?;
        super::raw::write_voxels_le(w, data)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Grid;

    fn npy(major: u8, header: &str, payload: &[u8]) -> Vec<u8> {
        let mut f = MAGIC.to_vec();
        f.extend([major, 0]);
        if major == 1 {
            f.extend((header.len() as u16).to_le_bytes());
        } else {
            f.extend((header.len() as u32).to_le_bytes());
        }
        f.extend(header.as_bytes());
        f.extend(payload);
        f
    }

    #[test]
    fn c_and_fortran_order_put_the_fastest_axis_on_x() {
        let payload: Vec<u8> = (0u16..24).flat_map(|v| v.to_be_bytes()).collect();
        let c = npy(
            1,
            "{'descr': '>u2', 'fortran_order': False, 'shape': (4, 3, 2), }\n",
            &payload,
        );
        let c = read_npy_from(Path::new("c.npy"), &c[..]).unwrap().data;
        assert_eq!(c.dims(), [2, 3, 4]);
        // Element [z=1][y=2][x=1] of a C array is at 1*6 + 2*2 + 1 = 11.
        assert_eq!(c.at(1, 2, 1), 11.0);
        let f = npy(
            2,
            "{\"descr\": \">u2\", \"fortran_order\": True, \"shape\": (2, 3, 4)}",
            &payload,
        );
        let f = read_npy_from(Path::new("f.npy"), &f[..]).unwrap().data;
        assert_eq!(f, c);
    }

    #[test]
    fn a_brick_streamed_from_the_array_equals_the_whole_volume_cut() {
        use crate::io::window::assert_bricks_read_as_cut;
        let dims = [9usize, 7, 6];
        let payload: Vec<u8> = (0..9 * 7 * 6)
            .flat_map(|i| ((i * 37 % 1009) as i16 - 300).to_be_bytes())
            .collect();
        let header = "{'descr': '>i2', 'fortran_order': False, 'shape': (6, 7, 9), }\n";
        let file = npy(1, header, &payload);
        let path = Path::new("memory.npy");
        let whole = read_npy_from(path, &file[..]).unwrap();
        assert_eq!(whole.data.dims(), dims);
        assert_bricks_read_as_cut("memory.npy", &whole, |brick| {
            read_stream(path, &file[..], None, Some(brick))
        });
        // Cut short inside the data: an error naming the source, for a brick too.
        let brick = BrickOf {
            rank: 1,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let short = &file[..file.len() - 40];
        let err = read_stream(path, short, None, Some(&brick))
            .unwrap_err()
            .to_string();
        assert!(err.contains("memory.npy"), "{err}");
    }

    #[test]
    fn every_stored_type_round_trips() {
        let dir = std::env::temp_dir().join(format!("volray-npy-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("rt.npy");
        let dims = [3, 2, 2];
        let all = [
            VoxelData::U8(Grid::new(dims, (0..12).collect()).unwrap()),
            VoxelData::I8(Grid::new(dims, (-6..6).collect()).unwrap()),
            VoxelData::U16(Grid::new(dims, (0..12).map(|v| v * 5000).collect()).unwrap()),
            VoxelData::I16(Grid::new(dims, (-6..6).map(|v| v * 5000).collect()).unwrap()),
            VoxelData::U32(Grid::new(dims, (0..12).map(|v| v << 28).collect()).unwrap()),
            VoxelData::I32(Grid::new(dims, (-6..6).map(|v| v << 28).collect()).unwrap()),
            VoxelData::F32(Grid::new(dims, (0..12).map(|v| v as f32 * -0.3).collect()).unwrap()),
            VoxelData::F64(
                Grid::new(dims, (0..12).map(|v| f64::from(v) * 1e300).collect()).unwrap(),
            ),
        ];
        for data in all {
            write_npy(&p, &data).unwrap();
            let bytes = std::fs::read(&p).unwrap();
            let header_end = 10 + usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
            assert_eq!(header_end % 64, 0, "{:?}", data.voxel_type());
            assert_eq!(read_npy(&p).unwrap().data, data);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_headers_are_refused_with_the_reason() {
        let cases = [
            (
                "{'descr': '<i8', 'fortran_order': False, 'shape': (2, 2, 2), }",
                "64-bit integers",
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }",
                "has 2 axes",
            ),
            (
                "{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (2, 2, 2), }",
                "structured arrays",
            ),
            (
                "{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2, 2, 2), }",
                "neither True nor False",
            ),
            (
                "{'descr': '<f4', 'shape': (2, 2, 2), }",
                "no `fortran_order` key",
            ),
            (
                "{'descr': '<c8', 'fortran_order': False, 'shape': (2, 2, 2), }",
                "`<c8` is not a scalar type",
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (1048576, 1048576, 1048576), }",
                "of memory, more than",
            ),
            (
                "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2, 2), }",
                "truncated",
            ),
        ];
        for (header, expect) in cases {
            let e = read_npy_from(Path::new("bad.npy"), &npy(1, header, &[0; 4])[..])
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("bad.npy: ") && e.contains(expect),
                "{header}: {e}"
            );
        }
        let e = read_npy_from(Path::new("v9.npy"), &npy(9, "{}", &[])[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("format version 9.0"), "{e}");
        let mut big = MAGIC.to_vec();
        big.extend([2, 0]);
        big.extend(u32::MAX.to_le_bytes());
        let e = read_npy_from(Path::new("h.npy"), &big[..])
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than 1 MiB"), "{e}");
    }
}
