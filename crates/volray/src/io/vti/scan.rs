//! The first pass over a `.vti` file: its tags and where each point array's data start.
//!
//! Only the structure a VTK XML ImageData file has is read: start and end tags with their
//! attributes, comments, processing instructions, character data (passed over), and the
//! `AppendedData` element, whose binary content ends the scan. Every tag is bounded in length,
//! so a binary file given by mistake fails fast.

use super::voxel_type;
use crate::error::{Error, Result};
use crate::io::raw::Endian;
use crate::io::xml::{Tag, parse_tag};
use crate::math::Vec3;
use crate::volume::VoxelType;
use std::io::BufRead;
use std::path::Path;

/// Longest tag accepted (its attributes included).
const MAX_TAG: usize = 64 << 10;
/// Most point arrays recorded.
const MAX_ARRAYS: usize = 4096;

/// What the scan found.
#[derive(Debug)]
pub(super) struct Layout {
    pub dims: [usize; 3],
    pub extent_min: [i64; 3],
    pub origin: Vec3,
    pub spacing: Vec3,
    /// Directions of the lattice axes i, j, k (the columns of `Direction`), unit length.
    pub direction: [Vec3; 3],
    pub endian: Endian,
    /// Bytes of a header word: 4 (`UInt32`) or 8 (`UInt64`).
    pub header_bytes: usize,
    pub compressed: bool,
    /// The point arrays, in file order.
    pub arrays: Vec<ArrayTag>,
    /// `PointData`'s `Scalars` attribute.
    pub scalars: Option<String>,
    pub appended: Option<Appended>,
}

/// Where the appended data start (the byte after `_`) and how they are encoded.
#[derive(Clone, Copy, Debug)]
pub(super) struct Appended {
    pub start: u64,
    pub base64: bool,
}

/// A point array's `DataArray` tag.
#[derive(Debug)]
pub(super) struct ArrayTag {
    pub name: String,
    /// The `type` attribute.
    pub ty: String,
    pub components: u64,
    pub format: ArrayFormat,
    /// Byte offset of the character data (inline formats).
    pub content_start: u64,
}

impl ArrayTag {
    /// The voxel type, or why volray does not store it.
    pub fn voxel_type(&self) -> std::result::Result<VoxelType, String> {
        voxel_type(&self.ty)
    }
}

/// How an array's data are stored.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum ArrayFormat {
    Ascii,
    /// Base64 inside the tag.
    Binary,
    /// In the `AppendedData` element, `offset` bytes (or base64 characters) after its `_`.
    Appended {
        offset: u64,
    },
}

/// The bytes of a stream with their offset.
struct Cursor<'a> {
    reader: &'a mut dyn BufRead,
    offset: u64,
    path: &'a Path,
}

impl Cursor<'_> {
    fn next_byte(&mut self) -> Result<Option<u8>> {
        let buf = self
            .reader
            .fill_buf()
            .map_err(|e| Error::io(self.path, e))?;
        let Some(&b) = buf.first() else {
            return Ok(None);
        };
        self.reader.consume(1);
        self.offset += 1;
        Ok(Some(b))
    }

    fn err(&self, message: String) -> Error {
        Error::data(self.path, format!("byte {}: {message}", self.offset))
    }

    /// Passes over character data up to the next `<`; false at the end of the stream.
    fn skip_to_tag(&mut self) -> Result<bool> {
        loop {
            let buf = self
                .reader
                .fill_buf()
                .map_err(|e| Error::io(self.path, e))?;
            if buf.is_empty() {
                return Ok(false);
            }
            match buf.iter().position(|&b| b == b'<') {
                Some(i) => {
                    self.reader.consume(i + 1);
                    self.offset += i as u64 + 1;
                    return Ok(true);
                }
                None => {
                    let n = buf.len();
                    self.reader.consume(n);
                    self.offset += n as u64;
                }
            }
        }
    }

    /// The text of a tag after its `<`, up to (not including) its `>`.
    fn tag(&mut self) -> Result<String> {
        let mut tag = Vec::new();
        let mut quote = None;
        loop {
            let Some(b) = self.next_byte()? else {
                return Err(self.err("the file ends inside a tag".into()));
            };
            match (quote, b) {
                (None, b'>') => break,
                (None, b'"' | b'\'') => quote = Some(b),
                (Some(q), _) if q == b => quote = None,
                _ => {}
            }
            tag.push(b);
            if tag.len() > MAX_TAG {
                return Err(self.err("a tag longer than 64 KiB: not a VTK XML file".into()));
            }
            if tag.starts_with(b"!--") {
                self.comment()?;
                return Ok(String::new());
            }
        }
        String::from_utf8(tag).map_err(|_| self.err("a tag that is not UTF-8 text".into()))
    }

    /// Passes over a comment's text up to its `-->`.
    fn comment(&mut self) -> Result<()> {
        let mut last = [0u8; 2];
        loop {
            let Some(b) = self.next_byte()? else {
                return Err(self.err("the file ends inside a comment".into()));
            };
            if b == b'>' && last == *b"--" {
                return Ok(());
            }
            last = [last[1], b];
        }
    }
}

/// Scans `reader` (a `.vti` file from its start) for its layout.
pub(super) fn scan(path: &Path, reader: &mut dyn BufRead) -> Result<Layout> {
    let mut c = Cursor {
        reader,
        offset: 0,
        path,
    };
    let mut file_tag: Option<Tag> = None;
    let mut image: Option<Tag> = None;
    let mut pieces = Vec::new();
    let mut in_point_data = false;
    let mut scalars = None;
    let mut arrays = Vec::new();
    let mut appended = None;
    while c.skip_to_tag()? {
        let text = c.tag()?;
        if text.is_empty() || text.starts_with('?') || text.starts_with('!') {
            continue;
        }
        if let Some(end) = text.strip_prefix('/') {
            if end.trim() == "PointData" {
                in_point_data = false;
            }
            continue;
        }
        let tag = parse_tag(&text).ok_or_else(|| {
            c.err(format!(
                "a malformed tag `<{}>`",
                text.chars().take(60).collect::<String>()
            ))
        })?;
        match tag.name.as_str() {
            "VTKFile" => {
                if let Some(kind) = tag.get("type")
                    && kind != "ImageData"
                {
                    return Err(Error::data(
                        path,
                        format!(
                            "a VTK XML file of type {kind}: volray reads ImageData (.vti) only"
                        ),
                    ));
                }
                file_tag = Some(tag);
            }
            "ImageData" => image = Some(tag),
            "Piece" => pieces.push(tag),
            "PointData" => {
                in_point_data = !text.trim_end().ends_with('/');
                scalars = tag.get("Scalars").map(str::to_string);
            }
            "DataArray" if in_point_data => {
                if arrays.len() == MAX_ARRAYS {
                    return Err(c.err(format!("more than {MAX_ARRAYS} point arrays")));
                }
                arrays.push(array_tag(&c, &tag)?);
            }
            "AppendedData" => {
                let base64 = match tag.get("encoding") {
                    Some("raw") => false,
                    Some("base64") => true,
                    other => {
                        return Err(c.err(format!(
                            "AppendedData encoding `{}`: expected raw or base64",
                            other.unwrap_or("(none)")
                        )));
                    }
                };
                loop {
                    match c.next_byte()? {
                        Some(b'_') => break,
                        Some(b) if b.is_ascii_whitespace() => {}
                        _ => return Err(c.err("AppendedData must start with `_`".into())),
                    }
                }
                appended = Some(Appended {
                    start: c.offset,
                    base64,
                });
                break;
            }
            _ => {}
        }
    }
    let file_tag =
        file_tag.ok_or_else(|| Error::data(path, "not a VTK XML file (no <VTKFile> tag)"))?;
    let image = image.ok_or_else(|| Error::data(path, "no <ImageData> element"))?;
    layout(path, &file_tag, &image, &pieces, arrays, scalars, appended)
}

fn array_tag(c: &Cursor, tag: &Tag) -> Result<ArrayTag> {
    let name = tag.get("Name").unwrap_or("").to_string();
    let bad = |what: String| c.err(format!("DataArray `{name}`: {what}"));
    let ty = tag.get("type").ok_or_else(|| bad("no type".into()))?;
    let components = match tag.get("NumberOfComponents") {
        None => 1,
        Some(n) => n
            .trim()
            .parse::<u64>()
            .map_err(|_| bad(format!("NumberOfComponents `{n}` is not a count")))?,
    };
    let format = match tag.get("format") {
        Some("ascii") => ArrayFormat::Ascii,
        Some("binary") => ArrayFormat::Binary,
        Some("appended") => {
            let offset = tag.get("offset").unwrap_or("");
            ArrayFormat::Appended {
                offset: offset
                    .trim()
                    .parse()
                    .map_err(|_| bad(format!("offset `{offset}` is not a byte count")))?,
            }
        }
        other => {
            return Err(bad(format!(
                "format `{}`: expected ascii, binary or appended",
                other.unwrap_or("(none)")
            )));
        }
    };
    Ok(ArrayTag {
        name,
        ty: ty.to_string(),
        components,
        format,
        content_start: c.offset,
    })
}

fn numbers<T: std::str::FromStr, const N: usize>(s: &str) -> Option<[T; N]> {
    let v: Vec<T> = s
        .split_whitespace()
        .map(|t| t.parse().ok())
        .collect::<Option<_>>()?;
    <[T; N]>::try_from(v).ok()
}

fn layout(
    path: &Path,
    file: &Tag,
    image: &Tag,
    pieces: &[Tag],
    arrays: Vec<ArrayTag>,
    scalars: Option<String>,
    appended: Option<Appended>,
) -> Result<Layout> {
    let err = |m: String| Error::data(path, m);
    let endian = match file.get("byte_order") {
        None | Some("LittleEndian") => Endian::Little,
        Some("BigEndian") => Endian::Big,
        Some(o) => {
            return Err(err(format!(
                "byte_order `{o}`: expected LittleEndian or BigEndian"
            )));
        }
    };
    let header_bytes = match file.get("header_type") {
        None | Some("UInt32") => 4,
        Some("UInt64") => 8,
        Some(t) => return Err(err(format!("header_type `{t}`: expected UInt32 or UInt64"))),
    };
    let compressed = match file.get("compressor") {
        None | Some("") => false,
        Some("vtkZLibDataCompressor") => true,
        Some(other) => {
            return Err(err(format!(
                "compressor {other} is not read (vtkZLibDataCompressor is; re-save the file \
                 with zlib or no compression)"
            )));
        }
    };
    let extent_text = image.get("WholeExtent").unwrap_or("");
    let extent: [i64; 6] = numbers(extent_text)
        .ok_or_else(|| err(format!("WholeExtent `{extent_text}`: expected 6 integers")))?;
    let mut dims = [0usize; 3];
    for a in 0..3 {
        let n = extent[2 * a + 1]
            .checked_sub(extent[2 * a])
            .and_then(|d| d.checked_add(1))
            .filter(|&n| n >= 1)
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| {
                err(format!(
                    "WholeExtent `{extent_text}`: an empty or reversed range"
                ))
            })?;
        dims[a] = n;
    }
    match pieces {
        [] => return Err(err("no <Piece> in the ImageData".into())),
        [piece] => {
            let e: Option<[i64; 6]> = piece.get("Extent").and_then(numbers);
            if e != Some(extent) {
                return Err(err(format!(
                    "the piece's Extent `{}` is not the WholeExtent `{extent_text}`",
                    piece.get("Extent").unwrap_or("")
                )));
            }
        }
        _ => {
            return Err(err(format!(
                "{} pieces: volray reads single-piece .vti files (merge the pieces, e.g. with \
                 ParaView's Merge Blocks, and save again)",
                pieces.len()
            )));
        }
    }
    let vector = |key: &str, default: Vec3| -> Result<Vec3> {
        match image.get(key) {
            None => Ok(default),
            Some(s) => numbers::<f32, 3>(s)
                .map(Vec3::from_array)
                .filter(|v| v.is_finite())
                .ok_or_else(|| err(format!("{key} `{s}`: expected 3 numbers"))),
        }
    };
    let origin = vector("Origin", Vec3::ZERO)?;
    let spacing = vector("Spacing", Vec3::ONE)?;
    if spacing.min_element() <= 0.0 {
        return Err(err(format!("Spacing {spacing}: spacings must be positive")));
    }
    let direction = match image.get("Direction") {
        None => [Vec3::X, Vec3::Y, Vec3::Z],
        Some(s) => numbers::<f32, 9>(s)
            .map(|d| [0, 1, 2].map(|a| Vec3::new(d[a], d[3 + a], d[6 + a])))
            .filter(|axes| axes.iter().all(|a| a.is_finite() && a.length() > 0.0))
            .map(|axes| axes.map(Vec3::normalize))
            .ok_or_else(|| {
                err(format!(
                    "Direction `{s}`: expected 9 numbers, three non-zero axes"
                ))
            })?,
    };
    Ok(Layout {
        dims,
        extent_min: [extent[0], extent[2], extent[4]],
        origin,
        spacing,
        direction,
        endian,
        header_bytes,
        compressed,
        arrays,
        scalars,
        appended,
    })
}
