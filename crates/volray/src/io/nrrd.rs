//! NRRD files (<http://teem.sourceforge.net/nrrd/format.html>): attached `.nrrd` and detached
//! `.nhdr` headers, raw, gzip and ascii encodings, 3D scalar data.
//!
//! Supported fields: `type`, `dimension` (3), `sizes`, `endian`, `encoding`, `spacings`,
//! `space`, `space origin` and `space directions` (the placement, in volray's RAS+ world frame:
//! see [`FilePlacement`]), `data file` / `datafile` (a single file, relative to the header's
//! folder), `line skip`, `byte skip`. Other fields (`kinds`, `units`, ...) and `key:=value`
//! pairs are accepted and ignored.

use super::memory::file_volume_bytes;
use super::raw::Endian;
use super::stream::{
    Compression, open_regular_file, read_ascii_window, read_payload, read_payload_window, skip,
};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, VoxelWindow, brick_window, read_window_seeking};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{VoxelData, VoxelType};
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// A parsed NRRD header.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct NrrdHeader {
    /// Voxel type.
    pub voxel_type: VoxelType,
    /// Voxels per axis.
    pub dims: [usize; 3],
    /// Byte order (`None` when not given; required for multi-byte binary data).
    pub endian: Option<Endian>,
    /// Data encoding.
    pub encoding: Encoding,
    /// Voxel spacing, if given.
    pub spacing: Option<Vec3>,
    /// The placement, when `space directions` are given.
    pub placement: Option<FilePlacement>,
    /// Detached data file, resolved against the header's folder.
    pub data_file: Option<PathBuf>,
    /// Lines to skip in the data file before the data.
    pub line_skip: usize,
    /// Bytes to skip (after the lines) before the data.
    pub byte_skip: ByteSkip,
}

/// Where the data starts after the skipped lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ByteSkip {
    /// This many bytes further on.
    Bytes(u64),
    /// `byte skip: -1`: the raw data are the last bytes of the data file.
    FromEnd,
}

/// NRRD data encodings volray reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Encoding {
    /// Plain binary.
    Raw,
    /// gzip-compressed binary.
    Gzip,
    /// Whitespace-separated numbers.
    Ascii,
}

/// Reads a `.nrrd` or `.nhdr` file: voxels, spacing and placement. The data is streamed (raw
/// and gzip) into the voxel array, so memory peaks near the voxels' size, not a multiple of it.
pub fn read_nrrd(path: &Path) -> Result<LoadedVolume> {
    read_nrrd_brick(path, None)
}

/// [`read_nrrd`] of one brick of the volume ([`BrickOf`]; all of it for `None`): raw data,
/// attached or in a detached data file, is read by seeking to the brick's rows, compressed
/// data decompressed in order and the rest dropped. The [`LoadedVolume`] holds the brick's
/// voxels and says where they lie in the whole.
pub fn read_nrrd_brick(path: &Path, brick: Option<&BrickOf>) -> Result<LoadedVolume> {
    let (file, len) = open_regular_file(path)?;
    read_nrrd_stream(path, BufReader::new(file), Some(len), brick)
}

/// [`read_nrrd`] from a stream (a network socket, an archive member, bytes in memory): the
/// header, then the attached data, or the detached `data file` it names (relative to `path`'s
/// folder). `path` names the source in errors.
///
/// ```
/// use std::path::Path;
/// use volray::io::nrrd::read_nrrd_from;
/// use volray::volume::VoxelType;
///
/// let mut bytes = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n".to_vec();
/// bytes.extend(0u8..8);
/// let loaded = read_nrrd_from(Path::new("memory.nrrd"), &bytes[..])?;
/// let data = &loaded.data;
/// assert_eq!((data.dims(), data.voxel_type(), loaded.spacing), ([2, 2, 2], VoxelType::U8, None));
/// assert_eq!(data.at(1, 1, 1), 7.0);
/// # Ok::<(), volray::Error>(())
/// ```
pub fn read_nrrd_from(path: &Path, reader: impl BufRead) -> Result<LoadedVolume> {
    read_nrrd_stream(path, reader, None, None)
}

/// [`read_nrrd_from`] where the length of the stream may be known (a file), which bounds the
/// skips of attached data.
fn read_nrrd_stream(
    path: &Path,
    reader: impl BufRead,
    len: Option<u64>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let mut reader = reader;
    let (header_text, header_len) = read_header(path, &mut reader)?;
    let header = parse_header(path, &header_text)?;
    let window = brick_window(path, brick, header.dims)?;
    let whole = window.is_whole(header.dims);
    let data_bytes = file_volume_bytes(path, header.dims, header.voxel_type, &window)?;
    let (data_path, mut data, data_len): (PathBuf, Box<dyn BufRead>, Option<u64>) =
        match &header.data_file {
            Some(file) => {
                let (opened, len) = open_regular_file(file)?;
                (file.clone(), Box::new(BufReader::new(opened)), Some(len))
            }
            None => (path.to_path_buf(), Box::new(reader), len),
        };
    let byte_skip = match (header.byte_skip, data_len) {
        (ByteSkip::Bytes(n), _) => n,
        (ByteSkip::FromEnd, Some(len))
            if header.data_file.is_some()
                && header.encoding == Encoding::Raw
                && header.line_skip == 0 =>
        {
            len.checked_sub(data_bytes).ok_or_else(|| {
                Error::data(
                    &data_path,
                    format!("truncated: the data need {data_bytes} bytes, the data file has {len}"),
                )
            })?
        }
        (ByteSkip::FromEnd, _) => {
            return Err(Error::data(
                path,
                "byte skip -1 needs raw data in a detached data file, without line skip",
            ));
        }
    };
    if let Some(len) = data_len
        && byte_skip > len
    {
        return Err(Error::data(
            &data_path,
            format!("byte skip {byte_skip} lies past the end of the data file ({len} bytes)"),
        ));
    }
    let endian = header.endian.unwrap_or(Endian::Little);
    // Raw data in a file, at a known byte: seek to the window's rows.
    if !whole
        && header.encoding == Encoding::Raw
        && header.line_skip == 0
        && let Some(len) = data_len
    {
        let start = byte_skip
            + if header.data_file.is_some() {
                0
            } else {
                header_len
            };
        if len.saturating_sub(start) < data_bytes {
            return Err(Error::data(
                &data_path,
                format!(
                    "truncated: the data need {data_bytes} bytes from byte {start}, the file has {len}"
                ),
            ));
        }
        drop(data);
        let (mut file, _) = open_regular_file(&data_path)?;
        let voxels = read_window_seeking(
            &data_path,
            &mut file,
            start,
            header.dims,
            window,
            header.voxel_type,
            endian,
        )?;
        return Ok(placed_window(voxels, &header, header.dims, window));
    }
    skip(&data_path, &mut data, header.line_skip, byte_skip)?;
    let voxels = match header.encoding {
        Encoding::Raw | Encoding::Gzip if !whole => {
            let compression = if header.encoding == Encoding::Gzip {
                Compression::Gzip
            } else {
                Compression::None
            };
            read_payload_window(
                &data_path,
                &mut data,
                compression,
                header.dims,
                window,
                header.voxel_type,
                endian,
            )?
        }
        Encoding::Raw | Encoding::Gzip => {
            let compression = if header.encoding == Encoding::Gzip {
                Compression::Gzip
            } else {
                Compression::None
            };
            read_payload(
                &data_path,
                &mut data,
                compression,
                header.dims,
                header.voxel_type,
                endian,
            )?
        }
        Encoding::Ascii => read_ascii_window(&data_path, header.dims, window, &mut data)?,
    };
    Ok(placed_window(voxels, &header, header.dims, window))
}

/// The voxels of `window` of a grid of `dims`, with the header's spacing and placement.
fn placed_window(
    voxels: VoxelData,
    header: &NrrdHeader,
    dims: [usize; 3],
    window: VoxelWindow,
) -> LoadedVolume {
    LoadedVolume::placed(voxels, header.spacing, header.placement).in_whole(dims, window.lo)
}

/// Longest header accepted: a binary file mistaken for NRRD fails fast instead of being read
/// line by line to its end.
const MAX_HEADER: usize = 1 << 20;

/// The header lines up to (not including) the blank line that ends it, or to the end of the file
/// for a detached header. Leaves `reader` at the first data byte.
fn read_header(path: &Path, reader: &mut impl BufRead) -> Result<(String, u64)> {
    let mut text = String::new();
    let mut line = Vec::new();
    // Bytes read, the blank line included: where attached data starts.
    let mut consumed = 0u64;
    loop {
        line.clear();
        // Bounded before the line is read: a file without newlines must not be read whole.
        let room = (MAX_HEADER - text.len()) as u64 + 1;
        let n = reader
            .by_ref()
            .take(room)
            .read_until(b'\n', &mut line)
            .map_err(|e| Error::io(path, e))?;
        if text.is_empty() && !line.starts_with(b"NRRD000") {
            return Err(Error::Parse {
                path: path.into(),
                line: 1,
                message: "not a NRRD file (no NRRD000x magic)".into(),
            });
        }
        consumed += n as u64;
        if n == 0 || line == b"\n" || line == b"\r\n" {
            return Ok((text, consumed));
        }
        let s = std::str::from_utf8(&line).map_err(|_| Error::Parse {
            path: path.into(),
            line: text.lines().count() + 1,
            message: "header is not text".into(),
        })?;
        text.push_str(s);
        if text.len() > MAX_HEADER || (n as u64 == room && !line.ends_with(b"\n")) {
            return Err(Error::data(
                path,
                "header longer than 1 MiB: not a NRRD file",
            ));
        }
    }
}

fn parse_header(path: &Path, text: &str) -> Result<NrrdHeader> {
    let err = |line: usize, message: String| Error::Parse {
        path: path.into(),
        line,
        message,
    };
    let mut fields = std::collections::HashMap::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let line = line.trim_end_matches('\r');
        if line.starts_with('#') || line.trim().is_empty() || line.contains(":=") {
            continue;
        }
        let Some((key, value)) = line.split_once(": ") else {
            return Err(err(i + 1, format!("expected `field: value`, got `{line}`")));
        };
        fields.insert(
            key.trim().to_ascii_lowercase(),
            (i + 1, value.trim().to_string()),
        );
    }
    let get = |key: &str| fields.get(key).map(|(l, v)| (*l, v.as_str()));
    let require =
        |key: &str| get(key).ok_or_else(|| err(1, format!("missing required field `{key}`")));

    let (line, ty) = require("type")?;
    let voxel_type = parse_type(ty).ok_or_else(|| err(line, format!("unsupported type `{ty}`")))?;
    let (line, dim) = require("dimension")?;
    if dim != "3" {
        return Err(err(
            line,
            format!("dimension {dim}: only 3D scalar volumes are supported"),
        ));
    }
    let (line, sizes) = require("sizes")?;
    let dims = parse_numbers::<usize>(sizes)
        .filter(|v| v.len() == 3)
        .ok_or_else(|| err(line, format!("sizes `{sizes}`: expected 3 integers")))?;
    let dims = [dims[0], dims[1], dims[2]];
    let endian = match get("endian") {
        None => None,
        Some((_, "little")) => Some(Endian::Little),
        Some((_, "big")) => Some(Endian::Big),
        Some((line, e)) => return Err(err(line, format!("endian `{e}`: expected little or big"))),
    };
    let (line, enc) = require("encoding")?;
    let encoding = match enc {
        "raw" => Encoding::Raw,
        "gzip" | "gz" => Encoding::Gzip,
        "ascii" | "text" | "txt" => Encoding::Ascii,
        other => {
            return Err(err(
                line,
                format!("encoding `{other}` is not supported (raw, gzip, ascii are)"),
            ));
        }
    };
    if voxel_type.size() > 1 && encoding != Encoding::Ascii && endian.is_none() {
        return Err(err(
            line,
            "multi-byte binary data needs an `endian` field".into(),
        ));
    }
    let directions = match get("space directions") {
        None => None,
        Some((line, s)) => Some(parse_directions(s).ok_or_else(|| {
            err(
                line,
                format!("space directions `{s}`: expected 3 vectors like (1,0,0)"),
            )
        })?),
    };
    let spacing = match get("spacings") {
        Some((line, s)) => Some(
            parse_numbers::<f32>(s)
                .filter(|v| v.len() == 3)
                .ok_or_else(|| err(line, format!("spacings `{s}`: expected 3 numbers")))?,
        )
        .map(|v| Vec3::new(v[0], v[1], v[2])),
        None => directions.map(|d| Vec3::new(d[0].length(), d[1].length(), d[2].length())),
    }
    .filter(|s| s.is_finite() && s.min_element() > 0.0);
    let placement = match directions {
        None => None,
        Some(axes) => {
            let origin = match get("space origin") {
                None => Vec3::ZERO,
                Some((line, s)) => parse_vector(s).ok_or_else(|| {
                    err(
                        line,
                        format!("space origin `{s}`: expected a vector like (0,0,0)"),
                    )
                })?,
            };
            let to_ras = match get("space") {
                None => Vec3::ONE,
                Some((line, s)) => space_to_ras(s).ok_or_else(|| {
                    err(
                        line,
                        format!(
                            "space `{s}` is not a 3D space (right-anterior-superior, \
                             left-posterior-superior, left-anterior-superior, scanner-xyz, \
                             3D-right-handed, 3D-left-handed, or their initials)"
                        ),
                    )
                })?,
            };
            Some(FilePlacement {
                origin: origin * to_ras,
                axes: axes.map(|a| a * to_ras),
            })
        }
    };
    let data_file = match get("data file").or(get("datafile")) {
        None => None,
        Some((line, f)) if f.starts_with("LIST") || f.split_whitespace().count() > 1 => {
            return Err(err(
                line,
                format!("data file `{f}`: multi-file data is not supported"),
            ));
        }
        Some((_, f)) => Some(path.parent().unwrap_or(Path::new("")).join(f)),
    };
    let line_skip = match get("line skip").or(get("lineskip")) {
        None => 0,
        Some((line, v)) => v.parse().map_err(|_| {
            err(
                line,
                format!("line skip `{v}`: expected a non-negative integer"),
            )
        })?,
    };
    let byte_skip = match get("byte skip").or(get("byteskip")) {
        None => ByteSkip::Bytes(0),
        Some((_, "-1")) => ByteSkip::FromEnd,
        Some((line, v)) => ByteSkip::Bytes(v.parse().map_err(|_| {
            err(
                line,
                format!("byte skip `{v}`: expected a non-negative integer or -1"),
            )
        })?),
    };
    Ok(NrrdHeader {
        voxel_type,
        dims,
        endian,
        encoding,
        spacing,
        placement,
        data_file,
        line_skip,
        byte_skip,
    })
}

fn parse_type(ty: &str) -> Option<VoxelType> {
    Some(match ty {
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => VoxelType::U8,
        "signed char" | "int8" | "int8_t" => VoxelType::I8,
        "ushort" | "unsigned short" | "unsigned short int" | "uint16" | "uint16_t" => {
            VoxelType::U16
        }
        "short" | "short int" | "signed short" | "signed short int" | "int16" | "int16_t" => {
            VoxelType::I16
        }
        "uint" | "unsigned int" | "uint32" | "uint32_t" => VoxelType::U32,
        "int" | "signed int" | "int32" | "int32_t" => VoxelType::I32,
        "float" => VoxelType::F32,
        "double" => VoxelType::F64,
        _ => return None,
    })
}

fn parse_numbers<T: std::str::FromStr>(s: &str) -> Option<Vec<T>> {
    s.split_whitespace().map(|t| t.parse().ok()).collect()
}

/// The three vectors `(x,y,z)` of `space directions` (the lattice's axes in the header's
/// space).
fn parse_directions(s: &str) -> Option<[Vec3; 3]> {
    let vectors: Vec<Vec3> = s
        .split_whitespace()
        .map(parse_vector)
        .collect::<Option<_>>()?;
    <[Vec3; 3]>::try_from(vectors).ok()
}

/// A vector `(x,y,z)` of finite numbers.
fn parse_vector(s: &str) -> Option<Vec3> {
    let inner = s.trim().strip_prefix('(')?.strip_suffix(')')?;
    let c: Vec<f32> = inner
        .split(',')
        .map(|t| t.trim().parse().ok())
        .collect::<Option<_>>()?;
    let v = Vec3::from_array(<[f32; 3]>::try_from(c).ok()?);
    v.is_finite().then_some(v)
}

/// The signs that take coordinates of a NRRD `space` to RAS+ (`None` for a space that is not
/// 3D). Spaces without an anatomical meaning keep their coordinates.
fn space_to_ras(space: &str) -> Option<Vec3> {
    Some(match space.trim().to_ascii_lowercase().as_str() {
        "right-anterior-superior" | "ras" => Vec3::ONE,
        "left-anterior-superior" | "las" => Vec3::new(-1.0, 1.0, 1.0),
        "left-posterior-superior" | "lps" => Vec3::new(-1.0, -1.0, 1.0),
        "scanner-xyz" | "3d-right-handed" | "3d-left-handed" => Vec3::ONE,
        _ => return None,
    })
}

/// Writes `data` as an attached raw little-endian NRRD file (atomically), with `spacing`.
pub fn write_nrrd(path: &Path, data: &VoxelData, spacing: Vec3) -> Result<()> {
    use std::io::Write;
    let [nx, ny, nz] = data.dims();
    let type_name = match data.voxel_type() {
        VoxelType::U8 => "uint8",
        VoxelType::I8 => "int8",
        VoxelType::U16 => "uint16",
        VoxelType::I16 => "int16",
        VoxelType::U32 => "uint32",
        VoxelType::I32 => "int32",
        VoxelType::F32 => "float",
        VoxelType::F64 => "double",
    };
    super::write_atomically(path, |w| {
        write!(
            w,
            "NRRD0004\ntype: {type_name}\ndimension: 3\nsizes: {nx} {ny} {nz}\nspacings: {} {} {}\nendian: little\nencoding: raw\n\n",
            spacing.x, spacing.y, spacing.z
        )?;
        super::raw::write_voxels_le(w, data)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Grid;

    fn write(name: &str, bytes: &[u8]) -> PathBuf {
        crate::test_files::write("nrrd", name, bytes)
    }

    fn u16_be_payload() -> Vec<u8> {
        (0u16..8).flat_map(|v| (v * 300).to_be_bytes()).collect()
    }

    #[test]
    fn attached_raw_big_endian() {
        let mut f = b"NRRD0004\n# comment\ntype: unsigned short\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: raw\nspacings: 1 2 3\nkey:=value\n\n".to_vec();
        f.extend(u16_be_payload());
        let loaded = read_nrrd(&write("a.nrrd", &f)).unwrap();
        assert_eq!(loaded.data.at(1, 1, 1), 2100.0);
        assert_eq!(loaded.spacing, Some(Vec3::new(1.0, 2.0, 3.0)));
        assert_eq!(loaded.placement, None);
    }

    #[test]
    fn detached_gzip_with_space_directions() {
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, &u16_be_payload()).unwrap();
        write("d.raw.gz", &gz.finish().unwrap());
        let h = b"NRRD0005\ntype: uint16\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: gzip\nspace: left-posterior-superior\nspace directions: (0.5,0,0) (0,2,0) (0,0,3)\ndata file: d.raw.gz\n";
        let loaded = read_nrrd(&write("d.nhdr", h)).unwrap();
        assert_eq!(loaded.data.at(0, 1, 0), 600.0);
        assert_eq!(loaded.spacing, Some(Vec3::new(0.5, 2.0, 3.0)));
    }

    #[test]
    fn lps_space_origin_and_directions_become_ras() {
        let mut f = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nspace: LPS\nspace origin: (10,-20,5)\nspace directions: (0,0.5,0) (-2,0,0) (0,0,3)\n\n".to_vec();
        f.extend(0u8..8);
        let loaded = read_nrrd(&write("lps.nrrd", &f)).unwrap();
        let placement = loaded.placement.unwrap();
        assert_eq!(placement.origin, Vec3::new(-10.0, 20.0, 5.0));
        assert_eq!(
            placement.axes,
            [
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 3.0)
            ]
        );
        assert_eq!(loaded.spacing, Some(Vec3::new(0.5, 2.0, 3.0)));
        let lattice = loaded.file_lattice().unwrap();
        let p = lattice.world_from_lattice(Vec3::new(1.0, 1.0, 1.0));
        assert!((p - Vec3::new(-8.0, 19.5, 8.0)).length() < 1e-5, "{p}");
        let unit = "space directions: (1,0,0) (0,1,0) (0,0,1)\n";
        for fields in [
            format!("space: 4D-time\n{unit}"),
            format!("space origin: (1,2)\n{unit}"),
            "space directions: (1,0,0) (0,1,0)\n".to_string(),
        ] {
            let head = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
            let mut bytes = format!("{head}{fields}\n").into_bytes();
            bytes.extend(0u8..8);
            let e = read_nrrd(&write("badspace.nrrd", &bytes))
                .unwrap_err()
                .to_string();
            assert!(e.contains("badspace.nrrd:6:"), "{fields}: {e}");
        }
    }

    #[test]
    fn errors_name_the_line() {
        let h = b"NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n";
        let e = read_nrrd(&write("bad.nrrd", h)).unwrap_err().to_string();
        assert!(e.contains("bad.nrrd:2:") && e.contains("quaternion"), "{e}");
        let mut t =
            b"NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nendian: little\nencoding: raw\n\n"
                .to_vec();
        t.extend([0u8; 10]);
        let e = read_nrrd(&write("short.nrrd", &t)).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }

    #[test]
    fn write_then_read_round_trips() {
        for data in [
            VoxelData::U8(Grid::new([2, 3, 2], (0u8..12).collect()).unwrap()),
            VoxelData::I16(Grid::new([2, 2, 2], vec![-300i16, 2, 3, 4, 5, 6, 7, 30000]).unwrap()),
            VoxelData::F64(
                Grid::new(
                    [2, 2, 2],
                    vec![0.5f64, -1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 1e300],
                )
                .unwrap(),
            ),
        ] {
            let p = write("rt.nrrd", b"");
            write_nrrd(&p, &data, Vec3::new(1.0, 2.0, 0.5)).unwrap();
            let back = read_nrrd(&p).unwrap();
            assert_eq!(back.data, data);
            assert_eq!(back.spacing, Some(Vec3::new(1.0, 2.0, 0.5)));
        }
    }

    #[test]
    fn ascii_encoding() {
        let f = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\nline skip: 1\n\nignored line\n1 2.5\n-3 4 5 6\n7 8\n";
        let data = read_nrrd(&write("t.nrrd", f)).unwrap().data;
        assert_eq!(data.at(0, 1, 0), -3.0);
        assert_eq!(data.at(1, 1, 1), 8.0);
    }

    #[test]
    fn endless_or_oversized_inputs_fail_fast_with_their_bound() {
        let head = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n";
        let mut long_line = b"NRRD0004\n".to_vec();
        long_line.extend(vec![b'a'; 3 << 20]);
        let e = read_nrrd(&write("longline.nrrd", &long_line))
            .unwrap_err()
            .to_string();
        assert!(e.contains("longer than 1 MiB"), "{e}");
        write("eight.raw", &[1u8; 8]);
        let cases = [
            (
                "encoding: raw\ndata file: /dev/zero\n",
                "not a regular file",
            ),
            (
                "encoding: raw\nbyte skip: 1000000000000000000\ndata file: eight.raw\n",
                "byte skip 1000000000000000000 lies past the end of the data file (8 bytes)",
            ),
            ("encoding: raw\nbyte skip: -1\n", "byte skip -1 needs"),
            (
                "encoding: raw\nbyte skip: -2\n",
                "expected a non-negative integer or -1",
            ),
        ];
        for (fields, expect) in cases {
            let path = write("endless.nhdr", format!("{head}{fields}").as_bytes());
            let e = read_nrrd(&path).unwrap_err().to_string();
            assert!(e.contains(expect), "{fields}: {e}");
        }
        let mut no_newline = vec![b'x'; 2 << 20];
        no_newline.extend([5u8; 8]);
        write("nonl.raw", &no_newline);
        let path = write(
            "nonl.nhdr",
            format!("{head}encoding: raw\nline skip: 1\ndata file: nonl.raw\n").as_bytes(),
        );
        let e = read_nrrd(&path).unwrap_err().to_string();
        assert!(e.contains("line 1 is longer than 1 MiB"), "{e}");
        let mut endless_token = format!("{head}encoding: ascii\n\n1 2 ").into_bytes();
        endless_token.extend(vec![b'7'; 1 << 20]);
        let e = read_nrrd(&write("token.nrrd", &endless_token))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bytes 4 on are not a number"), "{e}");
    }

    #[test]
    fn byte_skip_minus_one_reads_the_last_bytes() {
        let mut bytes = b"a preamble of another program".to_vec();
        bytes.extend(0u8..8);
        write("tail.raw", &bytes);
        let h = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nbyte skip: -1\ndata file: tail.raw\n";
        let data = read_nrrd(&write("tail.nhdr", h)).unwrap().data;
        assert_eq!((data.at(0, 0, 0), data.at(1, 1, 1)), (0.0, 7.0));
    }

    #[test]
    fn ascii_errors_give_the_byte_offset() {
        let f =
            b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2\n3 x4 5";
        let e = read_nrrd(&write("tx.nrrd", f)).unwrap_err().to_string();
        assert!(e.contains("`x4` at byte 6 is not a number"), "{e}");
        let f = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2 3 4 5 6 7 8";
        let data = read_nrrd(&write("t8.nrrd", f)).unwrap().data;
        assert_eq!(data.at(1, 1, 1), 8.0);
    }

    #[test]
    fn a_brick_read_by_seeking_or_streaming_equals_the_whole_volume_cut() {
        use crate::io::window::assert_bricks_read_as_cut;
        let dims = [9, 7, 6];
        let values: Vec<u16> = (0..9 * 7 * 6).map(|i| (i * 37 % 1009) as u16).collect();
        let payload: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, &payload).unwrap();
        write("w.raw.gz", &gz.finish().unwrap());
        let mut skipped = vec![0u8; 5];
        skipped.extend_from_slice(&payload);
        write("w.raw", &skipped);
        let header = |encoding: &str, tail: &str| {
            format!(
                "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 9 7 6\nendian: big\n\
                 encoding: {encoding}\n{tail}"
            )
        };
        let mut attached = header("raw", "\n").into_bytes();
        attached.extend_from_slice(&payload);
        let files = [
            write("w-attached.nrrd", &attached),
            write(
                "w-detached.nhdr",
                header("raw", "byte skip: 5\ndata file: w.raw\n").as_bytes(),
            ),
            write(
                "w-gzip.nhdr",
                header("gzip", "data file: w.raw.gz\n").as_bytes(),
            ),
        ];
        for file in &files {
            let whole = read_nrrd(file).unwrap();
            assert_eq!(whole.data.dims(), dims);
            assert_bricks_read_as_cut(&file.display().to_string(), &whole, |brick| {
                read_nrrd_brick(file, Some(brick))
            });
        }
        // Attached raw data shorter than the header says is truncated, for a brick too.
        let short = write("w-short.nrrd", &attached[..attached.len() - 3]);
        let brick = BrickOf {
            rank: 0,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let e = read_nrrd_brick(&short, Some(&brick))
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
