//! NRRD files (<http://teem.sourceforge.net/nrrd/format.html>): attached `.nrrd` and detached
//! `.nhdr` headers, raw, gzip and ascii encodings, 3D scalar data.
//!
//! Supported fields: `type`, `dimension` (3), `sizes`, `endian`, `encoding`, `spacings`,
//! `space directions` (their lengths give the spacing; the directions' orientation is not used),
//! `data file` / `datafile` (a single file, relative to the header's folder), `line skip`,
//! `byte skip`. Other fields (`space`, `space origin`, `kinds`, `units`, ...) and `key:=value`
//! pairs are accepted and ignored.

use super::memory::checked_volume_bytes;
use super::raw::{Endian, decode};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Grid, VoxelData, VoxelType};
use std::io::Read;
use std::path::{Path, PathBuf};

/// A parsed NRRD header.
#[derive(Clone, Debug, PartialEq)]
pub struct NrrdHeader {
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
    /// Detached data file, resolved against the header's folder.
    pub data_file: Option<PathBuf>,
    /// Lines to skip in the data file before the data.
    pub line_skip: usize,
    /// Bytes to skip (after the lines) before the data.
    pub byte_skip: usize,
}

/// NRRD data encodings volray reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Plain binary.
    Raw,
    /// gzip-compressed binary.
    Gzip,
    /// Whitespace-separated numbers.
    Ascii,
}

/// Reads a `.nrrd` or `.nhdr` file: voxels and spacing.
pub fn read_nrrd(path: &Path) -> Result<(VoxelData, Option<Vec3>)> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let (header_text, data_start) = split_header(path, &bytes)?;
    let header = parse_header(path, header_text)?;
    let bytes_needed =
        checked_volume_bytes(path, header.dims.map(|n| n as u64), header.voxel_type)?;
    let (data_path, payload) = match &header.data_file {
        Some(file) => {
            let data = std::fs::read(file).map_err(|e| Error::io(file, e))?;
            (file.clone(), data)
        }
        None => (path.to_path_buf(), bytes[data_start..].to_vec()),
    };
    let payload = skip(&data_path, &payload, header.line_skip, header.byte_skip)?;
    let data = match header.encoding {
        Encoding::Raw => binary(&data_path, &header, payload.to_vec(), bytes_needed)?,
        Encoding::Gzip => binary(
            &data_path,
            &header,
            gunzip(&data_path, payload, bytes_needed)?,
            bytes_needed,
        )?,
        Encoding::Ascii => ascii(&data_path, &header, payload)?,
    };
    Ok((data, header.spacing))
}

/// The header text (without the blank line ending it) and where the data starts.
fn split_header<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a str, usize)> {
    if !bytes.starts_with(b"NRRD000") {
        return Err(Error::Parse {
            path: path.into(),
            line: 1,
            message: "not a NRRD file (no NRRD000x magic)".into(),
        });
    }
    let end = bytes
        .windows(2)
        .position(|w| w == b"\n\n")
        .map(|i| (i, i + 2));
    let end = end.or_else(|| {
        bytes
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .map(|i| (i, i + 4))
    });
    let (header_end, data_start) = end.unwrap_or((bytes.len(), bytes.len()));
    let text = std::str::from_utf8(&bytes[..header_end]).map_err(|_| Error::Parse {
        path: path.into(),
        line: 1,
        message: "header is not text".into(),
    })?;
    Ok((text, data_start))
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
    let spacing =
        parse_spacing(&get("spacings"), &get("space directions")).map_err(|(l, m)| err(l, m))?;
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
    let skip_field = |key: &str, alias: &str| -> Result<usize> {
        match get(key).or(get(alias)) {
            None => Ok(0),
            Some((line, v)) => v.parse().map_err(|_| {
                err(
                    line,
                    format!("{key} `{v}`: expected a non-negative integer"),
                )
            }),
        }
    };
    Ok(NrrdHeader {
        voxel_type,
        dims,
        endian,
        encoding,
        spacing,
        data_file,
        line_skip: skip_field("line skip", "lineskip")?,
        byte_skip: skip_field("byte skip", "byteskip")?,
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

/// Spacing from `spacings` or from the lengths of `space directions` vectors `(x,y,z)`.
fn parse_spacing(
    spacings: &Option<(usize, &str)>,
    directions: &Option<(usize, &str)>,
) -> Result<Option<Vec3>, (usize, String)> {
    if let Some((line, s)) = spacings {
        let v = parse_numbers::<f32>(s)
            .filter(|v| v.len() == 3)
            .ok_or((*line, format!("spacings `{s}`: expected 3 numbers")))?;
        return Ok(
            Some(Vec3::new(v[0], v[1], v[2])).filter(|s| s.is_finite() && s.min_element() > 0.0)
        );
    }
    let Some((line, s)) = directions else {
        return Ok(None);
    };
    let bad = || {
        (
            *line,
            format!("space directions `{s}`: expected 3 vectors like (1,0,0)"),
        )
    };
    let vectors: Vec<&str> = s.split_whitespace().collect();
    if vectors.len() != 3 {
        return Err(bad());
    }
    let mut lengths = [0.0f32; 3];
    for (axis, v) in vectors.iter().enumerate() {
        let inner = v
            .strip_prefix('(')
            .and_then(|v| v.strip_suffix(')'))
            .ok_or_else(bad)?;
        let c: Vec<f32> = inner
            .split(',')
            .map(|t| t.trim().parse().map_err(|_| bad()))
            .collect::<Result<_, _>>()?;
        lengths[axis] = c.iter().map(|x| x * x).sum::<f32>().sqrt();
    }
    Ok(Some(Vec3::from_array(lengths)).filter(|s| s.is_finite() && s.min_element() > 0.0))
}

fn skip<'a>(path: &Path, data: &'a [u8], lines: usize, bytes: usize) -> Result<&'a [u8]> {
    let mut rest = data;
    for _ in 0..lines {
        let nl = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| Error::data(path, "line skip runs past the end of the data"))?;
        rest = &rest[nl + 1..];
    }
    rest.get(bytes..)
        .ok_or_else(|| Error::data(path, "byte skip runs past the end of the data"))
}

/// Decompresses at most `expected + 1` bytes, so a corrupt or hostile stream cannot grow past
/// the size the header promised.
fn gunzip(path: &Path, data: &[u8], expected: usize) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(expected);
    flate2::read::GzDecoder::new(data)
        .take(expected as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| Error::data(path, format!("gzip data is corrupt: {e}")))?;
    Ok(out)
}

fn binary(path: &Path, h: &NrrdHeader, data: Vec<u8>, needed: usize) -> Result<VoxelData> {
    if data.len() < needed {
        return Err(Error::data(
            path,
            format!(
                "truncated: {} bytes of data, sizes and type need {needed}",
                data.len()
            ),
        ));
    }
    // Trailing bytes (a final newline, padding) are allowed by the format; use the first `needed`.
    decode(
        &data[..needed],
        h.dims,
        h.voxel_type,
        h.endian.unwrap_or(Endian::Little),
    )
}

fn ascii(path: &Path, h: &NrrdHeader, data: &[u8]) -> Result<VoxelData> {
    let text =
        std::str::from_utf8(data).map_err(|_| Error::data(path, "ascii data is not text"))?;
    let count = h.dims.iter().product::<usize>();
    let values: Vec<f64> = text
        .split_whitespace()
        .take(count)
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| Error::data(path, format!("ascii data: `{t}` is not a number")))
        })
        .collect::<Result<_>>()?;
    if values.len() < count {
        return Err(Error::data(
            path,
            format!("truncated: {} values, sizes need {count}", values.len()),
        ));
    }
    // Ascii values are kept as f32: the text holds no more precision than that in practice.
    Ok(VoxelData::F32(Grid::new(
        h.dims,
        values.into_iter().map(|v| v as f32).collect(),
    )?))
}

/// Writes `data` as an attached raw little-endian NRRD file (atomically), with `spacing`.
pub fn write_nrrd(path: &Path, data: &VoxelData, spacing: Vec3) -> Result<()> {
    use crate::with_grid;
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
        with_grid!(data, g => {
            for v in g.data() {
                w.write_all(&v.to_le_bytes())?;
            }
        });
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, bytes: &[u8]) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("volray-nrrd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    fn u16_be_payload() -> Vec<u8> {
        (0u16..8).flat_map(|v| (v * 300).to_be_bytes()).collect()
    }

    #[test]
    fn attached_raw_big_endian() {
        let mut f = b"NRRD0004\n# comment\ntype: unsigned short\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: raw\nspacings: 1 2 3\nkey:=value\n\n".to_vec();
        f.extend(u16_be_payload());
        let (data, spacing) = read_nrrd(&write("a.nrrd", &f)).unwrap();
        assert_eq!(data.at(1, 1, 1), 2100.0);
        assert_eq!(spacing, Some(Vec3::new(1.0, 2.0, 3.0)));
    }

    #[test]
    fn detached_gzip_with_space_directions() {
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, &u16_be_payload()).unwrap();
        write("d.raw.gz", &gz.finish().unwrap());
        let h = b"NRRD0005\ntype: uint16\ndimension: 3\nsizes: 2 2 2\nendian: big\nencoding: gzip\nspace: left-posterior-superior\nspace directions: (0.5,0,0) (0,2,0) (0,0,3)\ndata file: d.raw.gz\n";
        let (data, spacing) = read_nrrd(&write("d.nhdr", h)).unwrap();
        assert_eq!(data.at(0, 1, 0), 600.0);
        assert_eq!(spacing, Some(Vec3::new(0.5, 2.0, 3.0)));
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
            let (back, spacing) = read_nrrd(&p).unwrap();
            assert_eq!(back, data);
            assert_eq!(spacing, Some(Vec3::new(1.0, 2.0, 0.5)));
        }
    }

    #[test]
    fn ascii_encoding() {
        let f = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\nline skip: 1\n\nignored line\n1 2.5\n-3 4 5 6\n7 8\n";
        let (data, _) = read_nrrd(&write("t.nrrd", f)).unwrap();
        assert_eq!(data.at(0, 1, 0), -3.0);
        assert_eq!(data.at(1, 1, 1), 8.0);
    }
}
