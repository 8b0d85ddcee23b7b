//! MetaImage files (ITK's MetaIO): `.mha` (header and data in one file) and `.mhd` (a header
//! naming a separate data file).
//!
//! The header is `Key = Value` lines ending with `ElementDataFile`. Read: `NDims` (3),
//! `DimSize`, `ElementType` (`MET_CHAR` .. `MET_DOUBLE`; `MET_LONG` is 32-bit, as MetaIO
//! stores it), `ElementNumberOfChannels` (1), `ElementSpacing` (else `ElementSize`),
//! `ElementByteOrderMSB` / `BinaryDataByteOrderMSB`, `BinaryData` (`False`: ascii numbers),
//! `CompressedData` (zlib or gzip) with `CompressedDataSize`, `HeaderSize` (bytes to skip,
//! `-1`: the data are the file's last bytes), `Offset` / `Position` / `Origin`,
//! `TransformMatrix` / `Rotation` / `Orientation`, and `ElementDataFile`: `LOCAL` (the data
//! follow the header) or one file name, relative to the header's folder. Other keys are
//! accepted and ignored; keys are matched without regard to case.
//!
//! MetaIO's world is ITK's physical space, LPS (+x left, +y posterior): the placement is
//! turned into volray's RAS+ frame by negating x and y, so a MetaImage and a NIfTI of the same
//! scan land on the same world box. The rows of `TransformMatrix` are the directions of the
//! lattice axes i, j, k, as ITK reads them.

use super::memory::file_volume_bytes;
use super::raw::Endian;
use super::stream::{
    Compression, open_regular_file, read_ascii_window, read_line_bounded, read_payload,
    read_payload_window, skip,
};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::VoxelType;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Longest header line, and most header lines, accepted: a binary file mistaken for a header
/// fails fast instead of being read to its end.
const MAX_LINE: usize = 64 << 10;
const MAX_LINES: usize = 4096;

/// A parsed MetaImage header.
#[derive(Clone, Debug, PartialEq)]
struct Header {
    dims: [usize; 3],
    voxel_type: VoxelType,
    endian: Endian,
    binary: bool,
    compressed: bool,
    compressed_size: Option<u64>,
    header_size: HeaderSize,
    spacing: Vec3,
    origin: Vec3,
    /// Directions of the lattice axes i, j, k (unit vectors, LPS).
    directions: [Vec3; 3],
    data_file: DataFile,
}

/// Bytes before the data in the data file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum HeaderSize {
    Bytes(u64),
    /// `HeaderSize = -1`: the data are the last bytes of the data file.
    FromEnd,
}

/// Where the voxels are.
#[derive(Clone, Debug, PartialEq)]
enum DataFile {
    /// After the header, in the same file.
    Local,
    /// In this file.
    Separate(PathBuf),
}

/// Reads a `.mha` or `.mhd` file: voxels, spacing and placement (in RAS+). The data is
/// streamed into the voxel array, so memory peaks near the voxels' size.
///
/// ```
/// use volray::io::metaimage::read_metaimage;
///
/// let dir = std::env::temp_dir().join(format!("volray-mha-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let path = dir.join("cube.mha");
/// let mut bytes = b"NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n\
///                   ElementSpacing = 1 1 2.5\nElementDataFile = LOCAL\n".to_vec();
/// bytes.extend(0u8..8);
/// std::fs::write(&path, &bytes)?;
/// let loaded = read_metaimage(&path)?;
/// assert_eq!(loaded.data.at(1, 1, 1), 7.0);
/// assert_eq!(loaded.spacing, Some(volray::math::Vec3::new(1.0, 1.0, 2.5)));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn read_metaimage(path: &Path) -> Result<LoadedVolume> {
    read_metaimage_brick(path, None)
}

/// [`read_metaimage`] of one brick of the volume (all of it for `None`): binary voxels, raw
/// or compressed, are streamed up to the brick's last row, those outside it dropped, so
/// memory holds only the brick; so are ascii numbers, parsed up to the brick's last.
pub fn read_metaimage_brick(path: &Path, brick: Option<&BrickOf>) -> Result<LoadedVolume> {
    let (file, len) = open_regular_file(path)?;
    read_stream(path, BufReader::new(file), Some(len), brick)
}

/// [`read_metaimage`] from a stream (bytes in memory, an archive member): the header, then the
/// local data or the separate data file it names (relative to `path`'s folder). `path` names
/// the source in errors.
pub fn read_metaimage_from(path: &Path, reader: impl BufRead) -> Result<LoadedVolume> {
    read_stream(path, reader, None, None)
}

fn read_stream(
    path: &Path,
    reader: impl BufRead,
    len: Option<u64>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let mut reader = reader;
    let (header, header_bytes) = read_header(path, &mut reader)?;
    let window = brick_window(path, brick, header.dims)?;
    let whole = window.is_whole(header.dims);
    // The whole data's bytes, checked against the budget when the whole is read.
    let data_bytes = file_volume_bytes(path, header.dims, header.voxel_type, &window)?;
    let (data_path, mut data, data_len): (PathBuf, Box<dyn BufRead>, Option<u64>) =
        match &header.data_file {
            DataFile::Separate(file) => {
                let (mut opened, len) = open_regular_file(file)?;
                if header.header_size == HeaderSize::FromEnd {
                    let start = from_end(file, &header, len, data_bytes)?;
                    opened
                        .seek(SeekFrom::Start(start))
                        .map_err(|e| Error::io(file, e))?;
                }
                (file.clone(), Box::new(BufReader::new(opened)), Some(len))
            }
            DataFile::Local => (
                path.to_path_buf(),
                Box::new(reader),
                len.map(|l| l.saturating_sub(header_bytes)),
            ),
        };
    let skip_bytes = match header.header_size {
        HeaderSize::Bytes(n) => n,
        HeaderSize::FromEnd if header.data_file == DataFile::Local => {
            return Err(Error::data(
                path,
                "HeaderSize = -1 needs a separate data file (ElementDataFile names one)",
            ));
        }
        HeaderSize::FromEnd => 0,
    };
    if let Some(len) = data_len {
        check_length(&data_path, &header, len, skip_bytes, data_bytes)?;
    }
    skip(&data_path, &mut data, 0, skip_bytes)?;
    let voxels = if !header.binary {
        read_ascii_window(&data_path, header.dims, window, &mut data)?
    } else {
        let compression = if header.compressed {
            Compression::Detect
        } else {
            Compression::None
        };
        let mut data: Box<dyn BufRead> = match header.compressed_size {
            Some(n) if header.compressed => Box::new(data.take(n)),
            _ => data,
        };
        let (dims, voxel_type, endian) = (header.dims, header.voxel_type, header.endian);
        if whole {
            read_payload(&data_path, &mut data, compression, dims, voxel_type, endian)?
        } else {
            let data = &mut data;
            read_payload_window(
                &data_path,
                data,
                compression,
                dims,
                window,
                voxel_type,
                endian,
            )?
        }
    };
    let to_ras = Vec3::new(-1.0, -1.0, 1.0);
    let s = header.spacing;
    let axes = [0, 1, 2].map(|a| header.directions[a] * s[a] * to_ras);
    let placement = FilePlacement {
        origin: header.origin * to_ras,
        axes,
    };
    let loaded = LoadedVolume::placed(voxels, Some(s), Some(placement));
    Ok(if whole {
        loaded
    } else {
        loaded.in_whole(header.dims, window.lo)
    })
}

/// Where the data start in a separate file of `len` bytes whose header size is `-1`.
fn from_end(file: &Path, header: &Header, len: u64, data_bytes: u64) -> Result<u64> {
    if header.compressed || !header.binary {
        return Err(Error::data(
            file,
            "HeaderSize = -1 needs uncompressed binary data (its size is known only then)",
        ));
    }
    len.checked_sub(data_bytes).ok_or_else(|| {
        Error::data(
            file,
            format!("truncated: the data need {data_bytes} bytes, the file has {len}"),
        )
    })
}

/// Refuses a data file too short for its voxels (uncompressed binary data only: the size of
/// other encodings is not known before they are read).
fn check_length(file: &Path, header: &Header, len: u64, skip: u64, data_bytes: u64) -> Result<()> {
    if skip > len {
        return Err(Error::data(
            file,
            format!("HeaderSize {skip} lies past the end of the data ({len} bytes)"),
        ));
    }
    if header.binary && !header.compressed && len - skip < data_bytes {
        return Err(Error::data(
            file,
            format!(
                "truncated: dims {}x{}x{} {} need {data_bytes} bytes, the data hold {}",
                header.dims[0],
                header.dims[1],
                header.dims[2],
                header.voxel_type.name(),
                len - skip
            ),
        ));
    }
    Ok(())
}

/// Reads the header lines up to and including `ElementDataFile`, leaving `reader` at the first
/// data byte. Returns the header and its length in bytes.
fn read_header(path: &Path, reader: &mut dyn BufRead) -> Result<(Header, u64)> {
    let mut fields: Vec<(usize, String, String)> = Vec::new();
    let mut line = Vec::new();
    let mut bytes = 0u64;
    for number in 1..=MAX_LINES {
        let n = read_line_bounded(path, reader, &mut line, MAX_LINE, "a header line")?;
        bytes += n as u64;
        if n == 0 {
            return Err(Error::data(
                path,
                if fields.is_empty() {
                    "empty: not a MetaImage file"
                } else {
                    "truncated: the header ends before its ElementDataFile line"
                },
            ));
        }
        let parse_err = |message: String| Error::Parse {
            path: path.into(),
            line: number,
            message,
        };
        let text = std::str::from_utf8(&line)
            .map_err(|_| parse_err("not a MetaImage header line (not text)".into()))?
            .trim();
        if text.is_empty() {
            continue;
        }
        let Some((key, value)) = text.split_once('=') else {
            return Err(parse_err(format!(
                "expected `Key = Value`, got `{}`",
                shorten(text)
            )));
        };
        let key = key.trim().to_ascii_lowercase();
        let value = value.trim().to_string();
        let last = key == "elementdatafile";
        fields.push((number, key, value));
        if last {
            return Ok((parse_header(path, &fields)?, bytes));
        }
    }
    Err(Error::data(
        path,
        format!("more than {MAX_LINES} header lines without ElementDataFile: not a MetaImage file"),
    ))
}

/// At most 60 characters of `s`, for an error message.
fn shorten(s: &str) -> String {
    match s.char_indices().nth(60) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

fn parse_header(path: &Path, fields: &[(usize, String, String)]) -> Result<Header> {
    let get = |keys: &[&str]| {
        keys.iter().find_map(|k| {
            fields
                .iter()
                .rev()
                .find(|(_, key, _)| key == k)
                .map(|(l, _, v)| (*l, v.as_str()))
        })
    };
    let err = |line: usize, message: String| Error::Parse {
        path: path.into(),
        line,
        message,
    };
    let last_line = fields.last().map_or(1, |f| f.0);
    let require = |key: &str, name: &str| {
        get(&[key]).ok_or_else(|| err(last_line, format!("missing required key `{name}`")))
    };
    if let Some((line, kind)) = get(&["objecttype"])
        && !kind.eq_ignore_ascii_case("image")
    {
        return Err(err(
            line,
            format!("ObjectType {kind}: only images are volumes"),
        ));
    }
    let (line, ndims) = require("ndims", "NDims")?;
    if ndims != "3" {
        return Err(err(
            line,
            format!("NDims {ndims}: volray reads 3D volumes only"),
        ));
    }
    let (line, sizes) = require("dimsize", "DimSize")?;
    let dims: [usize; 3] = numbers::<usize>(sizes).ok_or_else(|| {
        err(
            line,
            format!("DimSize `{}`: expected 3 integers", shorten(sizes)),
        )
    })?;
    if let Some((line, channels)) = get(&["elementnumberofchannels"])
        && channels != "1"
    {
        return Err(err(
            line,
            format!("ElementNumberOfChannels {channels}: volray reads one value per voxel"),
        ));
    }
    let (line, ty) = require("elementtype", "ElementType")?;
    let voxel_type = element_type(ty).map_err(|m| err(line, m))?;
    let flag = |keys: &[&str], default: bool| -> Result<bool> {
        match get(keys) {
            None => Ok(default),
            Some((line, v)) => boolean(v)
                .ok_or_else(|| err(line, format!("`{}`: expected True or False", shorten(v)))),
        }
    };
    let msb = flag(&["binarydatabyteordermsb", "elementbyteordermsb"], false)?;
    let binary = flag(&["binarydata"], true)?;
    let compressed = flag(&["compresseddata"], false)?;
    let compressed_size = match get(&["compresseddatasize"]) {
        None => None,
        Some((line, v)) => Some(v.parse::<u64>().map_err(|_| {
            err(
                line,
                format!("CompressedDataSize `{}`: expected a byte count", shorten(v)),
            )
        })?),
    };
    let header_size = match get(&["headersize"]) {
        None => HeaderSize::Bytes(0),
        Some((_, "-1")) => HeaderSize::FromEnd,
        Some((line, v)) => HeaderSize::Bytes(v.parse().map_err(|_| {
            err(
                line,
                format!("HeaderSize `{}`: expected a byte count or -1", shorten(v)),
            )
        })?),
    };
    let vector = |keys: &[&str], name: &str, default: Vec3| -> Result<Vec3> {
        match get(keys) {
            None => Ok(default),
            Some((line, v)) => numbers::<f32>(v)
                .map(Vec3::from_array)
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(line, format!("{name} `{}`: expected 3 numbers", shorten(v)))),
        }
    };
    let spacing = vector(
        &["elementspacing", "elementsize"],
        "ElementSpacing",
        Vec3::ONE,
    )?;
    if spacing.min_element() <= 0.0 {
        let (line, _) = get(&["elementspacing", "elementsize"]).unwrap_or((last_line, ""));
        return Err(err(
            line,
            format!("ElementSpacing {spacing}: spacings must be positive"),
        ));
    }
    let origin = vector(&["offset", "position", "origin"], "Offset", Vec3::ZERO)?;
    let directions = match get(&["transformmatrix", "rotation", "orientation"]) {
        None => [Vec3::X, Vec3::Y, Vec3::Z],
        Some((line, v)) => transform_matrix(v).ok_or_else(|| {
            err(
                line,
                format!(
                    "TransformMatrix `{}`: expected 9 numbers, three non-zero axes",
                    shorten(v)
                ),
            )
        })?,
    };
    let (_, file) = require("elementdatafile", "ElementDataFile")?;
    let data_file = if file.eq_ignore_ascii_case("local") {
        DataFile::Local
    } else if file.starts_with("LIST") || file.split_whitespace().count() > 1 {
        return Err(err(
            last_line,
            format!(
                "ElementDataFile `{}`: data split over several files is not read; join the \
                 slices into one file",
                shorten(file)
            ),
        ));
    } else {
        DataFile::Separate(path.parent().unwrap_or(Path::new("")).join(file))
    };
    Ok(Header {
        dims,
        voxel_type,
        endian: if msb { Endian::Big } else { Endian::Little },
        binary,
        compressed,
        compressed_size,
        header_size,
        spacing,
        origin,
        directions,
        data_file,
    })
}

/// The voxel type of a MetaIO `ElementType`.
fn element_type(ty: &str) -> std::result::Result<VoxelType, String> {
    Ok(match ty {
        "MET_CHAR" => VoxelType::I8,
        "MET_UCHAR" => VoxelType::U8,
        "MET_SHORT" => VoxelType::I16,
        "MET_USHORT" => VoxelType::U16,
        "MET_INT" | "MET_LONG" => VoxelType::I32,
        "MET_UINT" | "MET_ULONG" => VoxelType::U32,
        "MET_FLOAT" => VoxelType::F32,
        "MET_DOUBLE" => VoxelType::F64,
        "MET_LONG_LONG" | "MET_ULONG_LONG" => {
            return Err(format!(
                "ElementType {ty}: 64-bit integers are not stored by volray (convert to \
                 MET_DOUBLE or a 32-bit type)"
            ));
        }
        other => {
            return Err(format!(
                "ElementType `{}` is not a scalar type volray reads",
                shorten(other)
            ));
        }
    })
}

fn boolean(v: &str) -> Option<bool> {
    match v.to_ascii_lowercase().as_str() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Exactly three whitespace-separated numbers.
fn numbers<T: std::str::FromStr>(s: &str) -> Option<[T; 3]> {
    let v: Vec<T> = s
        .split_whitespace()
        .map(|t| t.parse().ok())
        .collect::<Option<_>>()?;
    <[T; 3]>::try_from(v).ok()
}

/// The three axis directions of a `TransformMatrix`, normalised; `None` unless it has nine
/// finite numbers making three non-zero axes.
fn transform_matrix(s: &str) -> Option<[Vec3; 3]> {
    let v: Vec<f32> = s
        .split_whitespace()
        .map(|t| t.parse().ok())
        .collect::<Option<_>>()?;
    if v.len() != 9 {
        return None;
    }
    let axes = [0, 1, 2].map(|a| Vec3::new(v[3 * a], v[3 * a + 1], v[3 * a + 2]));
    axes.iter()
        .all(|a| a.is_finite() && a.length() > 0.0)
        .then(|| axes.map(Vec3::normalize))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, bytes: &[u8]) -> PathBuf {
        crate::test_files::write("mha", name, bytes)
    }

    const HEAD: &str = "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\n";

    #[test]
    fn local_big_endian_shorts_with_offset_and_rotation() {
        let mut f = format!(
            "{HEAD}ElementType = MET_SHORT\nBinaryDataByteOrderMSB = True\n\
             ElementSpacing = 0.5 2 3\nOffset = 10 -20 5\n\
             TransformMatrix = 0 1 0 -1 0 0 0 0 1\nElementDataFile = LOCAL\n"
        )
        .into_bytes();
        f.extend((0i16..8).flat_map(|v| (v * -300).to_be_bytes()));
        let loaded = read_metaimage(&write("a.mha", &f)).unwrap();
        assert_eq!(loaded.data.at(1, 1, 1), -2100.0);
        assert_eq!(loaded.spacing, Some(Vec3::new(0.5, 2.0, 3.0)));
        let placement = loaded.placement.unwrap();
        // LPS to RAS: x and y negated.
        assert_eq!(placement.origin, Vec3::new(-10.0, 20.0, 5.0));
        assert_eq!(
            placement.axes,
            [
                Vec3::new(0.0, -0.5, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 3.0)
            ]
        );
    }

    #[test]
    fn separate_compressed_data_and_header_size_minus_one() {
        use std::io::Write;
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&(0u8..8).collect::<Vec<_>>()).unwrap();
        write("c.zraw", &z.finish().unwrap());
        let h = format!(
            "{HEAD}ElementType = MET_UCHAR\nCompressedData = True\nElementDataFile = c.zraw\n"
        );
        let data = read_metaimage(&write("c.mhd", h.as_bytes())).unwrap().data;
        assert_eq!((data.at(0, 0, 0), data.at(1, 1, 1)), (0.0, 7.0));
        let mut tail = b"another program's header".to_vec();
        tail.extend((0u8..8).map(|v| v * 10));
        write("t.raw", &tail);
        let h =
            format!("{HEAD}ElementType = MET_UCHAR\nHeaderSize = -1\nElementDataFile = t.raw\n");
        let data = read_metaimage(&write("t.mhd", h.as_bytes())).unwrap().data;
        assert_eq!(data.at(1, 1, 1), 70.0);
    }

    #[test]
    fn a_brick_streamed_from_raw_or_compressed_data_equals_the_whole_volume_cut() {
        use crate::io::window::assert_bricks_read_as_cut;
        use std::io::Write;
        // 9 x 7 x 6 big-endian shorts, local and raw, then in a separate zlib file.
        let dims = [9usize, 7, 6];
        let voxels: Vec<u8> = (0..9 * 7 * 6)
            .flat_map(|i| ((i * 37 % 1009) as i16 - 300).to_be_bytes())
            .collect();
        let head = "ObjectType = Image\nNDims = 3\nDimSize = 9 7 6\nElementType = MET_SHORT\n\
                    BinaryDataByteOrderMSB = True\n";
        let mut local = format!("{head}ElementDataFile = LOCAL\n").into_bytes();
        local.extend(&voxels);
        let local = write("brick.mha", &local);
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
        z.write_all(&voxels).unwrap();
        write("brick.zraw", &z.finish().unwrap());
        let separate = format!("{head}CompressedData = True\nElementDataFile = brick.zraw\n");
        let separate = write("brick.mhd", separate.as_bytes());
        for path in [&local, &separate] {
            let whole = read_metaimage(path).unwrap();
            assert_eq!(whole.data.dims(), dims);
            let what = path.display().to_string();
            assert_bricks_read_as_cut(&what, &whole, |brick| {
                read_metaimage_brick(path, Some(brick))
            });
        }
        // Cut short inside the data: an error naming the file, for a brick too.
        let bytes = std::fs::read(&local).unwrap();
        let short = write("short-brick.mha", &bytes[..bytes.len() - 40]);
        let brick = BrickOf {
            rank: 1,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let err = read_metaimage_brick(&short, Some(&brick))
            .unwrap_err()
            .to_string();
        assert!(err.contains("short-brick.mha"), "{err}");
    }

    #[test]
    fn ascii_data() {
        let f = format!(
            "{HEAD}ElementType = MET_FLOAT\nBinaryData = False\nElementDataFile = LOCAL\n1 2 3 4\n5 6 7 8.5\n"
        );
        let data = read_metaimage(&write("ascii.mha", f.as_bytes()))
            .unwrap()
            .data;
        assert_eq!(data.at(1, 1, 1), 8.5);
    }

    #[test]
    fn bad_headers_name_their_line() {
        let cases = [
            (
                "NDims = 2\nElementDataFile = LOCAL\n",
                ":1:",
                "3D volumes only",
            ),
            (
                "NDims = 3\nDimSize = 2 2\nElementDataFile = LOCAL\n",
                ":2:",
                "expected 3 integers",
            ),
            (
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n",
                ":3:",
                "64-bit integers",
            ),
            (
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nTransformMatrix = 1 0 0\nElementDataFile = LOCAL\n",
                ":4:",
                "expected 9 numbers",
            ),
            (
                "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = LIST\n",
                ":4:",
                "several files",
            ),
            ("this is not a header\n", ":1:", "expected `Key = Value`"),
        ];
        for (text, line, message) in cases {
            let e = read_metaimage(&write("bad.mha", text.as_bytes()))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&format!("bad.mha{line}")) && e.contains(message),
                "{text}: {e}"
            );
        }
        let e = read_metaimage(&write("nodata.mha", b"NDims = 3\nDimSize = 2 2 2\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("before its ElementDataFile line"), "{e}");
    }

    #[test]
    fn short_data_is_refused_before_reading() {
        let mut f =
            format!("{HEAD}ElementType = MET_USHORT\nElementDataFile = LOCAL\n").into_bytes();
        f.extend([0u8; 15]);
        let e = read_metaimage(&write("short.mha", &f))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("truncated: dims 2x2x2 u16 need 16 bytes, the data hold 15"),
            "{e}"
        );
        let h = format!(
            "{HEAD}ElementType = MET_UCHAR\nHeaderSize = 1000\nElementDataFile = short.mha\n"
        );
        let e = read_metaimage(&write("skip.mhd", h.as_bytes()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("HeaderSize 1000 lies past the end"), "{e}");
    }
}
