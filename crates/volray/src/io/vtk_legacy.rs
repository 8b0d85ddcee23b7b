//! Legacy VTK files (`.vtk`, "# vtk DataFile Version 1.0" to 5.1) holding a
//! `DATASET STRUCTURED_POINTS`: a regular lattice with one scalar value per point.
//!
//! Read: `ASCII` and `BINARY` (big-endian, as VTK writes it) data; `DIMENSIONS`, `ORIGIN`,
//! `SPACING` and its version-1 name `ASPECT_RATIO`; the point arrays given as `SCALARS` (one
//! component, with its `LOOKUP_TABLE` line) or as one-component arrays of a `FIELD`. The first
//! point array is read unless one is named. Cell data, other point attributes (`VECTORS`,
//! `NORMALS`, `COLOR_SCALARS`, ...) and the `METADATA` blocks of version 5 are passed over.
//! Keywords are matched without regard to case, as VTK does. The lattice's axes are the world
//! axes: the format has no orientation.

use super::memory::file_volume_bytes;
use super::raw::Endian;
use super::stream::{
    Compression, open_regular_file, read_ascii_window, read_line_bounded, read_payload,
    read_payload_window,
};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{VoxelData, VoxelType};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Longest line of the text parts: a binary file mistaken for a header fails fast.
const MAX_LINE: usize = 64 << 10;

/// Reads the point array `array` (the first one when `None`) of a legacy VTK file.
///
/// ```
/// use volray::io::vtk_legacy::read_vtk_legacy_from;
///
/// let text = "# vtk DataFile Version 3.0\na cube\nASCII\nDATASET STRUCTURED_POINTS\n\
///             DIMENSIONS 2 2 2\nSPACING 1 1 2\nORIGIN 0 0 -1\nPOINT_DATA 8\n\
///             SCALARS density float 1\nLOOKUP_TABLE default\n0 1 2 3 4 5 6 7\n";
/// let loaded = read_vtk_legacy_from(std::path::Path::new("cube.vtk"), text.as_bytes(), None)?;
/// assert_eq!(loaded.data.at(1, 1, 1), 7.0);
/// assert_eq!(loaded.placement.unwrap().origin, volray::math::Vec3::new(0.0, 0.0, -1.0));
/// # Ok::<(), volray::Error>(())
/// ```
pub fn read_vtk_legacy(path: &Path, array: Option<&str>) -> Result<LoadedVolume> {
    read_vtk_legacy_brick(path, array, None)
}

/// [`read_vtk_legacy`] of one brick of the volume (all of it for `None`): binary voxels are
/// streamed up to the brick's last row, those outside it dropped, so memory holds only the
/// brick; so are ascii numbers, parsed up to the brick's last.
pub fn read_vtk_legacy_brick(
    path: &Path,
    array: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let (file, _) = open_regular_file(path)?;
    read_stream(path, BufReader::new(file), array, brick)
}

/// [`read_vtk_legacy`] from a stream; `path` names the source in errors.
pub fn read_vtk_legacy_from(
    path: &Path,
    reader: impl BufRead,
    array: Option<&str>,
) -> Result<LoadedVolume> {
    read_stream(path, reader, array, None)
}

fn read_stream(
    path: &Path,
    reader: impl BufRead,
    array: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let mut r = Lines {
        path,
        reader: Box::new(reader),
        line: 0,
        buf: Vec::new(),
        brick: brick.copied(),
    };
    let first = r.next_raw()?.unwrap_or_default();
    if !first
        .to_ascii_lowercase()
        .starts_with("# vtk datafile version")
    {
        return Err(r.err("not a legacy VTK file (no `# vtk DataFile Version` line)".into()));
    }
    r.next_raw()?; // the title
    let encoding = match r.next_tokens()?.as_deref() {
        Some([w]) if w.eq_ignore_ascii_case("ascii") => Encoding::Ascii,
        Some([w]) if w.eq_ignore_ascii_case("binary") => Encoding::Binary,
        _ => return Err(r.err("expected ASCII or BINARY".into())),
    };
    let mut geometry = Geometry::default();
    let mut section = Section::None;
    let mut seen: Vec<String> = Vec::new();
    while let Some(tokens) = r.next_tokens()? {
        let keyword = tokens[0].to_ascii_lowercase();
        match keyword.as_str() {
            "dataset" => match tokens.get(1) {
                Some(kind) if kind.eq_ignore_ascii_case("structured_points") => {}
                other => {
                    return Err(r.err(format!(
                        "DATASET {}: volray reads STRUCTURED_POINTS (a regular lattice) only",
                        other.map_or("(none)", |s| s.as_str())
                    )));
                }
            },
            "dimensions" => geometry.dims = Some(r.numbers::<usize>(&tokens, "DIMENSIONS")?),
            "origin" => geometry.origin = Some(r.numbers::<f32>(&tokens, "ORIGIN")?),
            "spacing" | "aspect_ratio" => {
                geometry.spacing = Some(r.numbers::<f32>(&tokens, "SPACING")?);
            }
            "point_data" | "cell_data" => {
                let n = r.count(&tokens)?;
                section = if keyword == "point_data" {
                    let dims = geometry.dims(&r)?;
                    let points = dims.iter().try_fold(1u64, |a, &d| a.checked_mul(d as u64));
                    if points != Some(n) {
                        return Err(r.err(format!(
                            "POINT_DATA {n} does not match DIMENSIONS {}x{}x{}",
                            dims[0], dims[1], dims[2]
                        )));
                    }
                    Section::Point(n)
                } else {
                    Section::Cell(n)
                };
            }
            "scalars" => {
                let (name, ty) = match &tokens[..] {
                    [_, name, ty] | [_, name, ty, _] => (name.clone(), ty.clone()),
                    _ => return Err(r.err("expected `SCALARS name type [components]`".into())),
                };
                let components = match tokens.get(3) {
                    None => 1,
                    Some(c) => c
                        .parse::<u64>()
                        .ok()
                        .filter(|c| (1..=4).contains(c))
                        .ok_or_else(|| {
                            r.err(format!("SCALARS components `{c}`: expected 1 to 4"))
                        })?,
                };
                match r.next_tokens()?.as_deref() {
                    Some([k, _]) if k.eq_ignore_ascii_case("lookup_table") => {}
                    _ => return Err(r.err("expected `LOOKUP_TABLE name` after SCALARS".into())),
                }
                let voxel_type = r.data_type(&ty)?;
                if let Some(loaded) = r.array(
                    section, &geometry, encoding, &name, voxel_type, components, array, &mut seen,
                )? {
                    return Ok(loaded);
                }
            }
            "field" => {
                let arrays = match tokens.get(2).map(|n| n.parse::<u64>()) {
                    Some(Ok(n)) => n,
                    _ => return Err(r.err("expected `FIELD name arrays`".into())),
                };
                for _ in 0..arrays {
                    let Some(t) = r.next_tokens()? else {
                        return Err(r.err("the file ends inside a FIELD".into()));
                    };
                    let [name, components, tuples, ty] = &t[..] else {
                        return Err(r.err("expected `name components tuples type`".into()));
                    };
                    let parse = |s: &str| s.parse::<u64>().ok();
                    let (Some(components), Some(tuples)) = (parse(components), parse(tuples))
                    else {
                        return Err(r.err("FIELD array: components and tuples are counts".into()));
                    };
                    let voxel_type = r.data_type(ty)?;
                    let tuple_section = match section {
                        Section::Point(n) if n == tuples => section,
                        _ => Section::Cell(tuples),
                    };
                    if let Some(loaded) = r.array(
                        tuple_section,
                        &geometry,
                        encoding,
                        name,
                        voxel_type,
                        components,
                        array,
                        &mut seen,
                    )? {
                        return Ok(loaded);
                    }
                }
            }
            "vectors" | "normals" => r.skip_attribute(&tokens, section, 3, encoding)?,
            "tensors" => r.skip_attribute(&tokens, section, 9, encoding)?,
            "texture_coordinates" => {
                let dim = tokens.get(2).and_then(|d| d.parse().ok()).unwrap_or(0);
                let t = [
                    tokens[0].clone(),
                    tokens[1].clone(),
                    tokens.get(3).cloned().unwrap_or_default(),
                ];
                r.skip_attribute(&t, section, dim, encoding)?;
            }
            "color_scalars" => {
                let m = tokens.get(2).and_then(|d| d.parse().ok()).unwrap_or(0);
                let ty = if encoding == Encoding::Binary {
                    "unsigned_char"
                } else {
                    "float"
                };
                let t = [tokens[0].clone(), tokens[1].clone(), ty.to_string()];
                r.skip_attribute(&t, section, m, encoding)?;
            }
            "lookup_table" => {
                let size = tokens
                    .get(2)
                    .and_then(|d| d.parse::<u64>().ok())
                    .ok_or_else(|| r.err("expected `LOOKUP_TABLE name size`".into()))?;
                let ty = if encoding == Encoding::Binary {
                    VoxelType::U8
                } else {
                    VoxelType::F32
                };
                r.skip_values(size.saturating_mul(4), ty, encoding)?;
            }
            "metadata" => r.skip_metadata()?,
            _ => {
                return Err(r.err(format!(
                    "unexpected `{}`",
                    tokens[0].chars().take(40).collect::<String>()
                )));
            }
        }
    }
    Err(Error::data(
        path,
        match (array, seen.is_empty()) {
            (Some(name), false) => {
                format!("no point array `{name}`; the file has {}", seen.join(", "))
            }
            (Some(name), true) => format!("no point array `{name}`; the file has none"),
            (None, _) => "no point data: the file has no scalar array on its points".into(),
        },
    ))
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Binary,
}

/// Which values the arrays being read belong to, with their tuple count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Section {
    None,
    Point(u64),
    Cell(u64),
}

#[derive(Default)]
struct Geometry {
    dims: Option<[usize; 3]>,
    origin: Option<[f32; 3]>,
    spacing: Option<[f32; 3]>,
}

impl Geometry {
    fn dims(&self, r: &Lines) -> Result<[usize; 3]> {
        self.dims
            .ok_or_else(|| r.err("POINT_DATA before DIMENSIONS".into()))
    }
}

/// The file read line by line, with the number of the last line read for errors.
struct Lines<'a> {
    path: &'a Path,
    reader: Box<dyn BufRead + 'a>,
    line: usize,
    buf: Vec<u8>,
    /// The brick of binary voxels to keep; all of them for `None`.
    brick: Option<BrickOf>,
}

impl Lines<'_> {
    fn err(&self, message: String) -> Error {
        Error::Parse {
            path: self.path.into(),
            line: self.line.max(1),
            message,
        }
    }

    /// The next line as text, `None` at the end of the file.
    fn next_raw(&mut self) -> Result<Option<String>> {
        let n = read_line_bounded(
            self.path,
            &mut *self.reader,
            &mut self.buf,
            MAX_LINE,
            "a line",
        )?;
        if n == 0 {
            return Ok(None);
        }
        self.line += 1;
        let text = std::str::from_utf8(&self.buf)
            .map_err(|_| self.err("expected a text line, found binary bytes".into()))?;
        Ok(Some(text.trim_end().to_string()))
    }

    /// The tokens of the next line that has any, `None` at the end of the file.
    fn next_tokens(&mut self) -> Result<Option<Vec<String>>> {
        while let Some(line) = self.next_raw()? {
            let tokens: Vec<String> = line.split_whitespace().map(str::to_string).collect();
            if !tokens.is_empty() {
                return Ok(Some(tokens));
            }
        }
        Ok(None)
    }

    /// The three numbers after a keyword.
    fn numbers<T: std::str::FromStr>(&self, tokens: &[String], name: &str) -> Result<[T; 3]> {
        let v: Option<Vec<T>> = tokens[1..].iter().map(|t| t.parse().ok()).collect();
        v.and_then(|v| <[T; 3]>::try_from(v).ok())
            .ok_or_else(|| self.err(format!("{name}: expected 3 numbers")))
    }

    /// The count after `POINT_DATA` or `CELL_DATA`.
    fn count(&self, tokens: &[String]) -> Result<u64> {
        match tokens {
            [_, n] => n
                .parse()
                .map_err(|_| self.err(format!("`{n}` is not a count"))),
            _ => Err(self.err(format!("expected `{} count`", tokens[0]))),
        }
    }

    fn data_type(&self, ty: &str) -> Result<VoxelType> {
        Ok(match ty.to_ascii_lowercase().as_str() {
            "unsigned_char" => VoxelType::U8,
            "char" | "signed_char" => VoxelType::I8,
            "unsigned_short" => VoxelType::U16,
            "short" => VoxelType::I16,
            "unsigned_int" => VoxelType::U32,
            "int" => VoxelType::I32,
            "float" => VoxelType::F32,
            "double" => VoxelType::F64,
            "long" | "unsigned_long" | "vtktypeint64" | "vtktypeuint64" | "vtkidtype" => {
                return Err(self.err(format!(
                    "data type {ty}: 64-bit integers are not stored by volray"
                )));
            }
            _ => return Err(self.err(format!("unknown data type `{ty}`"))),
        })
    }

    /// Reads the array `name` when it is the one asked for on the points, or passes over it
    /// and notes its name; `None` when passed over.
    #[allow(clippy::too_many_arguments)]
    fn array(
        &mut self,
        section: Section,
        geometry: &Geometry,
        encoding: Encoding,
        name: &str,
        voxel_type: VoxelType,
        components: u64,
        wanted: Option<&str>,
        seen: &mut Vec<String>,
    ) -> Result<Option<LoadedVolume>> {
        let tuples = match section {
            Section::None => return Err(self.err("an array before POINT_DATA".into())),
            Section::Point(n) | Section::Cell(n) => n,
        };
        let on_points = matches!(section, Section::Point(_));
        if on_points {
            seen.push(name.to_string());
        }
        let chosen = on_points && wanted.is_none_or(|w| w == name);
        if !chosen {
            return self
                .skip_values(tuples.saturating_mul(components), voxel_type, encoding)
                .map(|()| None);
        }
        if components != 1 {
            return Err(self.err(format!(
                "point array `{name}` has {components} components; volray reads one value per voxel"
            )));
        }
        let dims = geometry.dims(self)?;
        let window = brick_window(self.path, self.brick.as_ref(), dims)?;
        // The whole array's bytes, checked against the budget when the whole is read.
        file_volume_bytes(self.path, dims, voxel_type, &window)?;
        let (path, reader) = (self.path, &mut *self.reader);
        let data = match encoding {
            Encoding::Binary if !window.is_whole(dims) => {
                let none = Compression::None;
                let data =
                    read_payload_window(path, reader, none, dims, window, voxel_type, Endian::Big)?;
                return Ok(Some(
                    located(data, geometry, name).in_whole(dims, window.lo),
                ));
            }
            Encoding::Binary => read_payload(
                path,
                reader,
                Compression::None,
                dims,
                voxel_type,
                Endian::Big,
            )?,
            Encoding::Ascii => {
                let data = read_ascii_window(path, dims, window, reader)?;
                return Ok(Some(
                    located(data, geometry, name).in_whole(dims, window.lo),
                ));
            }
        };
        Ok(Some(located(data, geometry, name)))
    }

    /// Passes over an attribute line `KEYWORD name type` of `per_tuple` values a tuple.
    fn skip_attribute(
        &mut self,
        tokens: &[String],
        section: Section,
        per_tuple: u64,
        encoding: Encoding,
    ) -> Result<()> {
        let tuples = match section {
            Section::None => return Err(self.err(format!("{} before POINT_DATA", tokens[0]))),
            Section::Point(n) | Section::Cell(n) => n,
        };
        let ty = tokens
            .get(2)
            .ok_or_else(|| self.err(format!("expected `{} name type`", tokens[0])))?;
        let voxel_type = self.data_type(ty)?;
        self.skip_values(tuples.saturating_mul(per_tuple), voxel_type, encoding)
    }

    /// Passes over `count` values.
    fn skip_values(&mut self, count: u64, voxel_type: VoxelType, encoding: Encoding) -> Result<()> {
        match encoding {
            Encoding::Binary => {
                let bytes = count.saturating_mul(voxel_type.size() as u64);
                let skipped =
                    std::io::copy(&mut (&mut self.reader).take(bytes), &mut std::io::sink())
                        .map_err(|e| Error::io(self.path, e))?;
                if skipped < bytes {
                    return Err(self.err("truncated: the file ends inside an array".into()));
                }
            }
            Encoding::Ascii => {
                let mut left = count;
                while left > 0 {
                    let Some(tokens) = self.next_tokens()? else {
                        return Err(self.err("truncated: the file ends inside an array".into()));
                    };
                    left = left.saturating_sub(tokens.len() as u64);
                }
            }
        }
        Ok(())
    }

    /// Passes over a version-5 `METADATA` block, which ends at a blank line.
    fn skip_metadata(&mut self) -> Result<()> {
        while let Some(line) = self.next_raw()? {
            if line.trim().is_empty() {
                break;
            }
        }
        Ok(())
    }
}

/// The voxels with the file's spacing and origin, the lattice along the world axes.
fn located(data: VoxelData, geometry: &Geometry, name: &str) -> LoadedVolume {
    let s = Vec3::from_array(geometry.spacing.unwrap_or([1.0; 3]));
    let origin = Vec3::from_array(geometry.origin.unwrap_or([0.0; 3]));
    let placement = FilePlacement {
        origin,
        axes: [Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z],
    };
    let mut loaded = LoadedVolume::placed(data, Some(s), Some(placement));
    loaded.details.push(("array".into(), name.to_string()));
    loaded
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "# vtk DataFile Version 3.0\ntitle\n";

    fn read(bytes: &[u8], array: Option<&str>) -> Result<LoadedVolume> {
        read_vtk_legacy_from(Path::new("t.vtk"), bytes, array)
    }

    #[test]
    fn binary_big_endian_with_a_chosen_array_after_others() {
        let mut f = format!(
            "{HEAD}BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING 0.5 1 2\n\
             ORIGIN 1 2 3\nCELL_DATA 1\nSCALARS c float\nLOOKUP_TABLE default\n"
        )
        .into_bytes();
        f.extend(9f32.to_be_bytes());
        f.extend(b"\nPOINT_DATA 8\nSCALARS first unsigned_char\nLOOKUP_TABLE default\n");
        f.extend(0u8..8);
        f.extend(b"\nVECTORS v float\n");
        f.extend([0u8; 8 * 3 * 4]);
        f.extend(b"\nSCALARS second short 1\nLOOKUP_TABLE default\n");
        f.extend((0i16..8).flat_map(|v| (v * -100).to_be_bytes()));
        let first = read(&f, None).unwrap();
        assert_eq!(first.data.voxel_type(), VoxelType::U8);
        assert_eq!(first.data.at(1, 1, 1), 7.0);
        assert_eq!(first.spacing, Some(Vec3::new(0.5, 1.0, 2.0)));
        assert_eq!(first.placement.unwrap().origin, Vec3::new(1.0, 2.0, 3.0));
        let second = read(&f, Some("second")).unwrap();
        assert_eq!(second.data.at(1, 1, 1), -700.0);
        let e = read(&f, Some("third")).unwrap_err().to_string();
        assert!(
            e.contains("no point array `third`; the file has first, second"),
            "{e}"
        );
    }

    #[test]
    fn a_brick_streamed_from_binary_points_equals_the_whole_volume_cut() {
        use crate::io::window::assert_bricks_read_as_cut;
        // 9 x 7 x 6 big-endian shorts after a cell array.
        let dims = [9usize, 7, 6];
        let mut f = format!(
            "{HEAD}BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 9 7 6\nSPACING 0.5 1 2\n\
             ORIGIN 1 2 3\nCELL_DATA 1\nSCALARS c float\nLOOKUP_TABLE default\n"
        )
        .into_bytes();
        f.extend(9f32.to_be_bytes());
        f.extend(b"\nPOINT_DATA 378\nSCALARS v short\nLOOKUP_TABLE default\n");
        f.extend((0..9 * 7 * 6).flat_map(|i| ((i * 37 % 1009) as i16 - 300).to_be_bytes()));
        let path = Path::new("t.vtk");
        let whole = read(&f, None).unwrap();
        assert_eq!(whole.data.dims(), dims);
        assert_bricks_read_as_cut("t.vtk", &whole, |brick| {
            read_stream(path, &f[..], None, Some(brick))
        });
        // Cut short inside the data: an error naming the source, for a brick too.
        let brick = BrickOf {
            rank: 1,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let err = read_stream(path, &f[..f.len() - 40], None, Some(&brick)).unwrap_err();
        assert!(err.to_string().contains("t.vtk"), "{err}");
    }

    #[test]
    fn ascii_field_arrays_and_aspect_ratio() {
        let f = format!(
            "{HEAD}\nASCII\n\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nASPECT_RATIO 3 3 3\n\
             POINT_DATA 8\nFIELD FieldData 2\nskip 1 8 int\n1 2 3 4\n5 6 7 8\n\
             keep 1 8 double\n0 0.5 1 1.5 2 2.5 3 3.5\n"
        );
        let loaded = read(f.as_bytes(), Some("keep")).unwrap();
        assert_eq!(loaded.data.at(1, 1, 1), 3.5);
        assert_eq!(loaded.spacing, Some(Vec3::splat(3.0)));
    }

    #[test]
    fn bad_files_name_the_line() {
        let cases = [
            ("# not vtk\n", ":1:", "not a legacy VTK file"),
            (&format!("{HEAD}HEX\n"), ":3:", "expected ASCII or BINARY"),
            (
                &format!("{HEAD}ASCII\nDATASET POLYDATA\n"),
                ":4:",
                "STRUCTURED_POINTS (a regular lattice) only",
            ),
            (
                &format!(
                    "{HEAD}ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 9\n"
                ),
                ":6:",
                "POINT_DATA 9 does not match",
            ),
            (
                &format!(
                    "{HEAD}ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s long\nLOOKUP_TABLE default\n"
                ),
                ":8:",
                "64-bit integers",
            ),
            (
                &format!(
                    "{HEAD}ASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s float 3\nLOOKUP_TABLE default\n"
                ),
                ":8:",
                "has 3 components",
            ),
        ];
        for (text, line, message) in cases {
            let e = read(text.as_bytes(), None).unwrap_err().to_string();
            assert!(
                e.contains(&format!("t.vtk{line}")) && e.contains(message),
                "{text}: {e}"
            );
        }
        let mut short = format!(
            "{HEAD}BINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nPOINT_DATA 8\nSCALARS s float\nLOOKUP_TABLE default\n"
        )
        .into_bytes();
        short.extend([0u8; 31]);
        let e = read(&short, None).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
