//! PLY (Stanford polygon files), `ascii`, `binary_little_endian` and `binary_big_endian`: the
//! `vertex` element's `x`, `y`, `z` (and `nx`, `ny`, `nz` when all three are there) and the
//! `face` element's `vertex_indices` (or `vertex_index`) lists, split into fans. Other elements
//! and properties are read past by their declared types.

use super::{LoadedMesh, check_mesh_memory, fan};
use crate::error::{Error, Result};
use crate::geometry::TriangleMesh;
use crate::io::stream::{open_regular_file, read_line_bounded};
use crate::math::Vec3;
use std::io::{BufRead, BufReader};
use std::path::Path;

/// Longest header line, and longest ascii data line.
const MAX_LINE: usize = 1 << 20;
/// Most header lines: a header is a few dozen lines.
const MAX_HEADER_LINES: usize = 10_000;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

/// A scalar type of the header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> u64 {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

/// A property: a scalar, or a list with its count type and item type.
#[derive(Clone, Debug)]
struct Property {
    name: String,
    count: Option<Scalar>,
    item: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

impl Element {
    /// The fewest bytes (binary) or characters (ascii: a digit and a separator per value) one
    /// record can take, to bound the count by what the file holds.
    fn min_record(&self, encoding: Encoding) -> u64 {
        self.properties
            .iter()
            .map(|p| match (encoding, p.count) {
                (Encoding::Ascii, _) => 2,
                (_, Some(count)) => count.size(),
                (_, None) => p.item.size(),
            })
            .sum::<u64>()
            .max(1)
    }
}

/// Reads a PLY file. Errors name the file and the header line, the data line (ascii) or the
/// byte offset (binary).
pub fn read_ply(path: &Path) -> Result<LoadedMesh> {
    let (file, len) = open_regular_file(path)?;
    read_ply_from(path, &mut BufReader::new(file), len)
}

/// [`read_ply`] from `reader`, which holds `len` bytes; `path` names it in errors.
pub fn read_ply_from(path: &Path, reader: &mut dyn BufRead, len: u64) -> Result<LoadedMesh> {
    let (encoding, elements, header_len) = header(path, reader)?;
    let left = len - header_len.min(len);
    for e in &elements {
        if e.count > left / e.min_record(encoding) {
            return Err(Error::data(
                path,
                format!(
                    "the header declares {} `{}` records, more than the {left} bytes after it can hold",
                    e.count, e.name
                ),
            ));
        }
    }
    let count = |name: &str| {
        elements
            .iter()
            .find(|e| e.name == name)
            .map_or(0, |e| e.count)
    };
    let (vertices, faces) = (count("vertex"), count("face"));
    check_mesh_memory(path, vertices, faces)?;
    let mut data = Data {
        path,
        reader,
        encoding,
        offset: header_len,
        line: Vec::new(),
        words: Vec::new(),
        word: 0,
        line_number: 0,
    };
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut has_normals = false;
    let mut triangles = Vec::new();
    let mut warnings = Vec::new();
    let mut polygon = Vec::new();
    for element in &elements {
        match element.name.as_str() {
            "vertex" => {
                let find = |n: &str| {
                    element
                        .properties
                        .iter()
                        .position(|p| p.name == n && p.count.is_none())
                };
                let [Some(x), Some(y), Some(z)] = [find("x"), find("y"), find("z")] else {
                    return Err(Error::data(
                        path,
                        "the vertex element has no x, y and z properties",
                    ));
                };
                let normal = match [find("nx"), find("ny"), find("nz")] {
                    [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                    _ => None,
                };
                has_normals = normal.is_some();
                positions.reserve(element.count as usize);
                let mut values = vec![0.0f64; element.properties.len()];
                for _ in 0..element.count {
                    for (slot, p) in values.iter_mut().zip(&element.properties) {
                        *slot = match p.count {
                            None => data.scalar(p.item)?,
                            Some(c) => {
                                data.skip_list(c, p.item)?;
                                0.0
                            }
                        };
                    }
                    let point = Vec3::new(values[x] as f32, values[y] as f32, values[z] as f32);
                    if !point.is_finite() {
                        return Err(data.error(format!("vertex {} is not finite", positions.len())));
                    }
                    positions.push(point);
                    if let Some([a, b, c]) = normal {
                        let n = Vec3::new(values[a] as f32, values[b] as f32, values[c] as f32);
                        normals.push(if n.is_finite() {
                            n.normalize_or_zero()
                        } else {
                            Vec3::ZERO
                        });
                    }
                }
            }
            "face" => {
                let list = element.properties.iter().position(|p| {
                    p.count.is_some() && (p.name == "vertex_indices" || p.name == "vertex_index")
                });
                let Some(list) = list else {
                    return Err(Error::data(
                        path,
                        "the face element has no vertex_indices list",
                    ));
                };
                triangles.reserve(element.count as usize);
                // Faces of many corners make more triangles than faces: the memory is checked
                // again each time the triangles outgrow what was checked.
                let mut checked = faces.max(1024);
                let mut small = 0u64;
                for f in 0..element.count {
                    for (k, p) in element.properties.iter().enumerate() {
                        match (k == list, p.count) {
                            (true, Some(c)) => {
                                let n = data.count(c)?;
                                polygon.clear();
                                for _ in 0..n {
                                    let v = data.scalar(p.item)?;
                                    if !(v >= 0.0 && v < vertices as f64) || v.fract() != 0.0 {
                                        return Err(data.error(format!(
                                            "face {f} names vertex {v} of {vertices}"
                                        )));
                                    }
                                    polygon.push(v as u32);
                                }
                                if polygon.len() < 3 {
                                    small += 1;
                                }
                                fan(&polygon, &mut triangles);
                                if triangles.len() as u64 > checked {
                                    checked = 2 * triangles.len() as u64;
                                    check_mesh_memory(path, vertices, checked)?;
                                }
                            }
                            (_, Some(c)) => data.skip_list(c, p.item)?,
                            (_, None) => {
                                data.scalar(p.item)?;
                            }
                        }
                    }
                }
                if small > 0 {
                    warnings.push(format!(
                        "{}: {small} faces of fewer than 3 vertices left out",
                        path.display()
                    ));
                }
            }
            _ => {
                for _ in 0..element.count {
                    for p in &element.properties {
                        match p.count {
                            Some(c) => data.skip_list(c, p.item)?,
                            None => {
                                data.scalar(p.item)?;
                            }
                        }
                    }
                }
                warnings.push(format!(
                    "{}: the `{}` element ({} records) left out",
                    path.display(),
                    element.name,
                    element.count
                ));
            }
        }
    }
    let normals = has_normals.then_some(normals);
    let mesh = TriangleMesh::new(positions, triangles, normals)
        .map_err(|e| Error::data(path, e.to_string()))?;
    Ok(LoadedMesh { mesh, warnings })
}

/// Parses the header up to `end_header`: the encoding, the elements in file order and the
/// header's length in bytes.
fn header(path: &Path, reader: &mut dyn BufRead) -> Result<(Encoding, Vec<Element>, u64)> {
    let mut line = Vec::new();
    let mut consumed = 0u64;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for number in 1..=MAX_HEADER_LINES {
        let n = read_line_bounded(path, reader, &mut line, MAX_LINE, "a header line")?;
        if n == 0 {
            return Err(Error::data(path, "the header ends before `end_header`"));
        }
        consumed += n as u64;
        let at = |m: &str| Error::data(path, format!("header line {number}: {m}"));
        let text = std::str::from_utf8(&line)
            .map_err(|_| at("not text"))?
            .trim();
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        if number == 1 {
            if text != "ply" {
                return Err(Error::data(path, "not a PLY file (no `ply` line first)"));
            }
            continue;
        }
        match words.as_slice() {
            ["format", kind, _version] => {
                encoding = Some(match *kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(at(&format!("unknown format `{other}`"))),
                });
            }
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count
                    .parse::<u64>()
                    .map_err(|_| at(&format!("`{count}` is not an element count")))?;
                elements.push(Element {
                    name: (*name).to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            ["property", "list", count, item, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| at("a property before any element"))?;
                let (Some(count), Some(item)) = (Scalar::parse(count), Scalar::parse(item)) else {
                    return Err(at("unknown property type"));
                };
                if matches!(count, Scalar::F32 | Scalar::F64) {
                    return Err(at("a list count must be an integer type"));
                }
                e.properties.push(Property {
                    name: (*name).to_string(),
                    count: Some(count),
                    item,
                });
            }
            ["property", kind, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| at("a property before any element"))?;
                let item = Scalar::parse(kind)
                    .ok_or_else(|| at(&format!("unknown property type `{kind}`")))?;
                e.properties.push(Property {
                    name: (*name).to_string(),
                    count: None,
                    item,
                });
            }
            ["end_header"] => {
                let encoding =
                    encoding.ok_or_else(|| at("`end_header` before any `format` line"))?;
                return Ok((encoding, elements, consumed));
            }
            _ => return Err(at(&format!("`{text}` is not a PLY header line"))),
        }
    }
    Err(Error::data(
        path,
        format!("no `end_header` in the first {MAX_HEADER_LINES} lines"),
    ))
}

/// The data after the header, read value by value in its encoding, with the position for
/// errors.
struct Data<'a> {
    path: &'a Path,
    reader: &'a mut dyn BufRead,
    encoding: Encoding,
    offset: u64,
    line: Vec<u8>,
    /// The current ascii line's words (as byte ranges of `line`), and the next one to read.
    words: Vec<(usize, usize)>,
    word: usize,
    line_number: usize,
}

impl Data<'_> {
    fn error(&self, message: String) -> Error {
        let at = match self.encoding {
            Encoding::Ascii => format!("data line {}", self.line_number),
            _ => format!("byte {}", self.offset),
        };
        Error::data(self.path, format!("{at}: {message}"))
    }

    /// One value of type `ty` as f64 (every PLY scalar is exact in f64).
    fn scalar(&mut self, ty: Scalar) -> Result<f64> {
        if self.encoding == Encoding::Ascii {
            let word = self.next_word()?;
            return word
                .parse::<f64>()
                .map_err(|_| self.error(format!("`{word}` is not a number")));
        }
        let mut b = [0u8; 8];
        let n = ty.size() as usize;
        if self.reader.read_exact(&mut b[..n]).is_err() {
            return Err(self.error("the file ends inside the data".into()));
        }
        self.offset += n as u64;
        let big = self.encoding == Encoding::Big;
        let bytes = &b[..n];
        macro_rules! num {
            ($t:ty) => {{
                let a: [u8; std::mem::size_of::<$t>()] = bytes.try_into().expect("sized");
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        Ok(match ty {
            Scalar::I8 => num!(i8),
            Scalar::U8 => num!(u8),
            Scalar::I16 => num!(i16),
            Scalar::U16 => num!(u16),
            Scalar::I32 => num!(i32),
            Scalar::U32 => num!(u32),
            Scalar::F32 => num!(f32),
            Scalar::F64 => num!(f64),
        })
    }

    /// A list's length, checked against what is left to read.
    fn count(&mut self, ty: Scalar) -> Result<u64> {
        let n = self.scalar(ty)?;
        if !(n >= 0.0 && n.fract() == 0.0 && n <= u32::MAX as f64) {
            return Err(self.error(format!("`{n}` is not a list length")));
        }
        Ok(n as u64)
    }

    fn skip_list(&mut self, count: Scalar, item: Scalar) -> Result<()> {
        let n = self.count(count)?;
        for _ in 0..n {
            self.scalar(item)?;
        }
        Ok(())
    }

    /// The next whitespace-separated word of the ascii data, reading lines as needed.
    fn next_word(&mut self) -> Result<String> {
        while self.word >= self.words.len() {
            let n = read_line_bounded(
                self.path,
                self.reader,
                &mut self.line,
                MAX_LINE,
                "a data line",
            )?;
            if n == 0 {
                return Err(self.error("the file ends inside the data".into()));
            }
            self.line_number += 1;
            self.words.clear();
            self.word = 0;
            let mut start = None;
            for (i, &c) in self.line.iter().enumerate() {
                match (c.is_ascii_whitespace(), start) {
                    (false, None) => start = Some(i),
                    (true, Some(s)) => {
                        self.words.push((s, i));
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s) = start {
                self.words.push((s, self.line.len()));
            }
        }
        let (a, b) = self.words[self.word];
        self.word += 1;
        Ok(String::from_utf8_lossy(&self.line[a..b]).into_owned())
    }
}
