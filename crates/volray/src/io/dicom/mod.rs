//! DICOM series: a folder (or a list) of single-frame slices of one series, through the
//! `dicom-object` crate.
//!
//! The files are read in two passes. The first reads each header (up to the pixel data),
//! groups the images by SeriesInstanceUID and orders a series' slices by ImagePositionPatient
//! projected on the slice normal (the cross product of ImageOrientationPatient's two
//! directions), never by file name. The second reads the pixel data slice by slice into the
//! voxel array, RescaleSlope and RescaleIntercept applied (CT in Hounsfield units). Asked
//! for one brick of the volume ([`read_dicom_brick`]), the second pass opens only the slices
//! the brick spans and keeps only its rows and columns of each.
//!
//! The placement: voxel (i, j, k) lies at the first slice's position plus i column steps
//! along the row direction, j row steps along the column direction and k slice gaps along the
//! normal, in DICOM's LPS frame turned into volray's RAS+ (x and y negated). Slice gaps that
//! differ, or slices stacked askew to their normal (a gantry tilt), are placed at the mean gap
//! along the normal and reported in [`LoadedVolume::warnings`], not resampled.
//!
//! Read: Implicit and Explicit VR Little Endian, uncompressed, 8, 16 and 32 bits allocated,
//! signed or not. Refused with the reason: compressed transfer syntaxes, multi-frame files,
//! colour images.

mod prescan;
mod slice;

use super::memory::checked_volume_bytes;
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, VoxelWindow, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Grid, VoxelData, VoxelType};
use slice::{Slice, cross, dot, is_dicom_file, read_pixels, read_slice};
use std::path::{Path, PathBuf};

/// Most files read from one folder.
const MAX_FILES: usize = 100_000;
/// Relative spread of the slice gaps reported as uneven.
const GAP_TOLERANCE: f64 = 0.01;
/// Cosine below which the stacking direction is reported as askew of the normal (0.5°).
const TILT_COSINE: f64 = 0.999_96;

/// One series among the files, as `volray info` lists them.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesSummary {
    /// SeriesInstanceUID.
    pub uid: String,
    /// SeriesNumber, when given.
    pub number: Option<i64>,
    /// SeriesDescription (may be empty).
    pub description: String,
    /// Modality (`CT`, `MR`, ...).
    pub modality: String,
    /// Image files in the series.
    pub slices: usize,
    /// Pixels a row and rows a slice.
    pub size: [usize; 2],
}

impl std::fmt::Display for SeriesSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let number = self.number.map_or("-".to_string(), |n| n.to_string());
        write!(
            f,
            "number {number}, {} {} slices of {}x{}, \"{}\", uid {}",
            self.modality, self.slices, self.size[0], self.size[1], self.description, self.uid
        )
    }
}

/// The DICOM files `path` names: the files of a folder (sorted by name, for a stable order
/// of the listing), or the one file given.
pub fn dicom_files(path: &Path) -> Result<Vec<PathBuf>> {
    if !path.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(path).map_err(|e| Error::io(path, e))? {
        let entry = entry.map_err(|e| Error::io(path, e))?;
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            if files.len() == MAX_FILES {
                return Err(Error::data(
                    path,
                    format!("more than {MAX_FILES} files: not one series' folder"),
                ));
            }
            files.push(entry.path());
        }
    }
    files.sort();
    Ok(files)
}

/// Reads the DICOM series at `path`: a folder's (see [`read_dicom_series`]), or, given one
/// file, the series that file belongs to, from the files in its folder. `series` chooses
/// among several by SeriesInstanceUID or SeriesNumber.
pub fn read_dicom(path: &Path, series: Option<&str>) -> Result<LoadedVolume> {
    read_dicom_brick(path, series, None)
}

/// Reads `brick` of the DICOM series at `path` (all of it for `None`), as [`read_dicom`]
/// chooses the series: every header is read, to order the stack, but only the slices the
/// brick spans are opened for their pixels.
pub fn read_dicom_brick(
    path: &Path,
    series: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    if path.is_dir() {
        let files = dicom_files(path)?;
        return read_series(path, &files, series, brick);
    }
    let len = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    let own =
        read_slice(path, len)?.ok_or_else(|| Error::data(path, "a DICOM file without an image"))?;
    let folder = path.parent().unwrap_or(Path::new("."));
    let folder = if folder.as_os_str().is_empty() {
        Path::new(".")
    } else {
        folder
    };
    let files = dicom_files(folder)?;
    read_series(
        folder,
        &files,
        Some(series.unwrap_or(&own.series_uid)),
        brick,
    )
}

/// The image headers of `files`, with how many files were not DICOM.
fn headers(files: &[PathBuf]) -> Result<(Vec<Slice>, usize)> {
    let mut slices = Vec::new();
    let mut foreign = 0;
    for file in files {
        if !is_dicom_file(file) {
            foreign += 1;
            continue;
        }
        let len = std::fs::metadata(file)
            .map_err(|e| Error::io(file, e))?
            .len();
        if let Some(s) = read_slice(file, len)? {
            slices.push(s);
        }
    }
    Ok((slices, foreign))
}

/// The series among `files`, the largest first.
pub fn list_dicom_series(files: &[PathBuf]) -> Result<Vec<SeriesSummary>> {
    let (slices, _) = headers(files)?;
    Ok(summaries(&slices))
}

fn summaries(slices: &[Slice]) -> Vec<SeriesSummary> {
    let mut out: Vec<SeriesSummary> = Vec::new();
    for s in slices {
        match out.iter_mut().find(|o| o.uid == s.series_uid) {
            Some(o) => o.slices += 1,
            None => out.push(SeriesSummary {
                uid: s.series_uid.clone(),
                number: s.series_number,
                description: s.description.clone(),
                modality: s.modality.clone(),
                slices: 1,
                size: [s.columns, s.rows],
            }),
        }
    }
    out.sort_by(|a, b| b.slices.cmp(&a.slices).then(a.number.cmp(&b.number)));
    out
}

/// Reads one series of `files` as a volume: the one whose SeriesInstanceUID or SeriesNumber
/// is `series`, or, when `None`, the only one (the largest, with a warning naming the others,
/// when there are several). `origin` names the files in errors (the folder).
///
/// ```no_run
/// use std::path::Path;
/// use volray::io::dicom::{dicom_files, read_dicom_series};
///
/// let files = dicom_files(Path::new("ct_series"))?;
/// let ct = read_dicom_series(Path::new("ct_series"), &files, None)?;
/// println!("{:?} {:?}", ct.data.dims(), ct.data.value_range()); // values in HU
/// # Ok::<(), volray::Error>(())
/// ```
pub fn read_dicom_series(
    origin: &Path,
    files: &[PathBuf],
    series: Option<&str>,
) -> Result<LoadedVolume> {
    read_series(origin, files, series, None)
}

/// [`read_dicom_series`] of `brick` of the volume (all of it for `None`).
fn read_series(
    origin: &Path,
    files: &[PathBuf],
    series: Option<&str>,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let (slices, foreign) = headers(files)?;
    let all = summaries(&slices);
    let chosen = match series {
        Some(wanted) => all
            .iter()
            .find(|s| s.uid == wanted || s.number.is_some_and(|n| n.to_string() == wanted))
            .ok_or_else(|| {
                Error::data(
                    origin,
                    format!("no series `{wanted}`; the files hold {}", listing(&all)),
                )
            })?,
        None => all
            .first()
            .ok_or_else(|| Error::data(origin, "no DICOM image among the files"))?,
    };
    let mut warnings = Vec::new();
    if series.is_none() && all.len() > 1 {
        warnings.push(format!(
            "{} series among the files; read the largest, series {} (choose with `series`): {}",
            all.len(),
            chosen.number.map_or(chosen.uid.clone(), |n| n.to_string()),
            listing(&all)
        ));
    }
    if foreign > 0 {
        warnings.push(format!(
            "{foreign} files that are not DICOM (no DICM at byte 128) were passed over"
        ));
    }
    let mut slices: Vec<Slice> = slices
        .into_iter()
        .filter(|s| s.series_uid == chosen.uid)
        .collect();
    let geometry = stack(&mut slices, &mut warnings)?;
    let window = brick_window(origin, brick, geometry.dims)?;
    let data = read_voxels(&slices, window)?;
    let to_ras = Vec3::new(-1.0, -1.0, 1.0);
    let placement = FilePlacement {
        origin: geometry.origin * to_ras,
        axes: geometry.axes.map(|a| a * to_ras),
    };
    let spacing = Vec3::new(
        geometry.axes[0].length(),
        geometry.axes[1].length(),
        geometry.axes[2].length(),
    );
    let first = &slices[0];
    let mut loaded = LoadedVolume::placed(data, Some(spacing), Some(placement))
        .in_whole(geometry.dims, window.lo);
    loaded.details = vec![
        ("series".into(), chosen.to_string()),
        ("modality".into(), first.modality.clone()),
        ("slices".into(), slices.len().to_string()),
    ];
    for other in all.iter().filter(|s| s.uid != chosen.uid) {
        loaded
            .details
            .push(("other series".into(), other.to_string()));
    }
    if first.slope != 1.0 || first.intercept != 0.0 {
        loaded.details.push((
            "rescale".into(),
            format!("slope {} intercept {}", first.slope, first.intercept),
        ));
    }
    if first.photometric == "MONOCHROME1" {
        warnings.push(
            "MONOCHROME1: low values display bright in this series; the values are kept as stored"
                .into(),
        );
    }
    loaded.warnings = warnings;
    Ok(loaded)
}

/// "3 series: number 2 (MR, 120 slices), ...".
fn listing(all: &[SeriesSummary]) -> String {
    all.iter()
        .map(|s| format!("[{s}]"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The lattice of a sorted stack.
struct Stack {
    dims: [usize; 3],
    origin: Vec3,
    axes: [Vec3; 3],
}

/// Sorts the slices along their normal (by InstanceNumber when they have no position),
/// checks that they form one stack, and returns its lattice.
fn stack(slices: &mut [Slice], warnings: &mut Vec<String>) -> Result<Stack> {
    let first = slices[0].clone();
    let path = |s: &Slice| s.path.clone();
    for s in slices.iter() {
        let same = s.rows == first.rows
            && s.columns == first.columns
            && s.bits_allocated == first.bits_allocated
            && s.signed == first.signed;
        if !same {
            return Err(Error::data(
                path(s),
                format!(
                    "a {}x{} slice of {} bits in a series of {}x{} slices of {} bits (first: {})",
                    s.columns,
                    s.rows,
                    s.bits_allocated,
                    first.columns,
                    first.rows,
                    first.bits_allocated,
                    first.path.display()
                ),
            ));
        }
    }
    if slices.len() < 2 {
        return Err(Error::data(
            path(&first),
            "a series of one slice is an image, not a volume",
        ));
    }
    let orientation = first.orientation.unwrap_or([1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let row = [orientation[0], orientation[1], orientation[2]];
    let column = [orientation[3], orientation[4], orientation[5]];
    let normal = cross(row, column);
    let normal_length = dot(normal, normal).sqrt();
    if normal_length.is_nan() || normal_length <= 0.5 {
        return Err(Error::data(
            path(&first),
            "ImageOrientationPatient's directions are not two unit vectors at right angles",
        ));
    }
    let normal = normal.map(|c| c / normal_length);
    let positioned = slices
        .iter()
        .all(|s| s.position.is_some() && s.orientation.is_some());
    let gap = if positioned {
        for s in slices.iter() {
            let o = s.orientation.expect("checked");
            let off = o
                .iter()
                .zip(&orientation)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if off > 1e-3 {
                return Err(Error::data(
                    path(s),
                    format!(
                        "its ImageOrientationPatient differs from {}'s: the series holds \
                         several stacks (a localizer?)",
                        first.path.display()
                    ),
                ));
            }
        }
        slices.sort_by(|a, b| {
            let da = dot(a.position.expect("checked"), normal);
            let db = dot(b.position.expect("checked"), normal);
            da.total_cmp(&db)
        });
        let along: Vec<f64> = slices
            .iter()
            .map(|s| dot(s.position.expect("checked"), normal))
            .collect();
        let gaps: Vec<f64> = along.windows(2).map(|w| w[1] - w[0]).collect();
        if let Some(i) = gaps.iter().position(|&g| g.abs() < 1e-4) {
            return Err(Error::data(
                path(&slices[i + 1]),
                format!(
                    "lies at the position of {} (a time series, several echoes or a \
                     repeated slice?): volray reads one stack of distinct slices",
                    slices[i].path.display()
                ),
            ));
        }
        let mean = (along[along.len() - 1] - along[0]) / gaps.len() as f64;
        let (lo, hi) = gaps
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &g| {
                (lo.min(g), hi.max(g))
            });
        if hi - lo > GAP_TOLERANCE * mean {
            warnings.push(format!(
                "uneven slice gaps, {lo:.3} to {hi:.3} mm: the slices are placed at their mean \
                 gap of {mean:.3} mm, not resampled"
            ));
        }
        let first_p = slices[0].position.expect("checked");
        let last_p = slices[slices.len() - 1].position.expect("checked");
        let stacking = [0, 1, 2].map(|a| last_p[a] - first_p[a]);
        let stacking_length = dot(stacking, stacking).sqrt();
        let cosine = dot(stacking, normal) / stacking_length;
        if cosine < TILT_COSINE {
            let tag = first
                .gantry_tilt
                .map_or(String::new(), |t| format!(", GantryDetectorTilt {t}°"));
            warnings.push(format!(
                "the slices are stacked {:.2}° askew of their normal (a gantry tilt{tag}): \
                 they are placed along the normal, so the volume is not sheared back",
                cosine.clamp(-1.0, 1.0).acos().to_degrees()
            ));
        }
        mean
    } else {
        slices.sort_by_key(|s| s.instance.unwrap_or(i64::MAX));
        let thickness = first.slice_thickness.filter(|t| *t > 0.0).unwrap_or(1.0);
        warnings.push(format!(
            "no ImagePositionPatient/ImageOrientationPatient on every slice: ordered by \
             InstanceNumber, {thickness} mm apart (SliceThickness)"
        ));
        thickness
    };
    let [row_spacing, column_spacing] = first.pixel_spacing.unwrap_or_else(|| {
        warnings.push("no PixelSpacing: 1 mm pixels".into());
        [1.0, 1.0]
    });
    if !(row_spacing > 0.0 && column_spacing > 0.0) {
        return Err(Error::data(
            path(&first),
            format!("PixelSpacing {row_spacing}\\{column_spacing}: spacings must be positive"),
        ));
    }
    let v =
        |a: [f64; 3], s: f64| Vec3::new((a[0] * s) as f32, (a[1] * s) as f32, (a[2] * s) as f32);
    let origin = slices[0].position.unwrap_or([0.0; 3]);
    Ok(Stack {
        dims: [first.columns, first.rows, slices.len()],
        origin: v(origin, 1.0),
        axes: [
            v(row, column_spacing),
            v(column, row_spacing),
            v(normal, gap),
        ],
    })
}

/// How stored values become voxels.
enum Storage {
    /// Kept as stored (no rescale), in this type.
    Stored(VoxelType),
    /// Rescaled to integers that fit this type.
    Integer(VoxelType),
    /// Rescaled to f32.
    Float,
}

/// The narrowest storage for the rescaled values of every slice.
fn storage(slices: &[Slice]) -> Storage {
    let s = &slices[0];
    let identity = slices.iter().all(|s| s.slope == 1.0 && s.intercept == 0.0);
    let stored_type = match (s.bits_allocated, s.signed) {
        (8, false) => VoxelType::U8,
        (8, true) => VoxelType::I8,
        (16, false) => VoxelType::U16,
        (16, true) => VoxelType::I16,
        (_, false) => VoxelType::U32,
        (_, true) => VoxelType::I32,
    };
    if identity {
        return Storage::Stored(stored_type);
    }
    let integral = slices
        .iter()
        .all(|s| s.slope.fract() == 0.0 && s.intercept.fract() == 0.0);
    if !integral {
        return Storage::Float;
    }
    let bits = i32::from(s.bits_stored);
    let (lo, hi) = if s.signed {
        (-(2f64.powi(bits - 1)), 2f64.powi(bits - 1) - 1.0)
    } else {
        (0.0, 2f64.powi(bits) - 1.0)
    };
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in slices {
        for v in [lo * s.slope + s.intercept, hi * s.slope + s.intercept] {
            min = min.min(v);
            max = max.max(v);
        }
    }
    let fits = |lo: f64, hi: f64| min >= lo && max <= hi;
    if fits(f64::from(i16::MIN), f64::from(i16::MAX)) {
        Storage::Integer(VoxelType::I16)
    } else if fits(0.0, f64::from(u16::MAX)) {
        Storage::Integer(VoxelType::U16)
    } else if fits(f64::from(i32::MIN), f64::from(i32::MAX)) {
        Storage::Integer(VoxelType::I32)
    } else {
        Storage::Float
    }
}

/// Reads `window` of the sorted slices' pixels into one voxel array (x along a row, y down
/// the rows, z along the stack), rescaled as [`storage`] decides for the whole series: only
/// the slices the window spans are opened, and only its rows and columns of each are kept.
fn read_voxels(slices: &[Slice], window: VoxelWindow) -> Result<VoxelData> {
    let storage = storage(slices);
    let (lo, dims) = (window.lo, window.dims);
    let voxel_type = match storage {
        Storage::Stored(t) | Storage::Integer(t) => t,
        Storage::Float => VoxelType::F32,
    };
    let total = checked_volume_bytes(&slices[0].path, dims.map(|n| n as u64), voxel_type)?
        / voxel_type.size();
    macro_rules! fill {
        ($variant:ident, $t:ty, $convert:expr) => {{
            let mut out: Vec<$t> = Vec::with_capacity(total);
            for s in &slices[lo[2]..lo[2] + dims[2]] {
                let convert = $convert;
                let pixels = read_pixels(s)?;
                for row in pixels.chunks_exact(s.columns).skip(lo[1]).take(dims[1]) {
                    let kept = &row[lo[0]..lo[0] + dims[0]];
                    out.extend(kept.iter().map(|&v| convert(s, v)));
                }
            }
            VoxelData::$variant(Grid::new(dims, out)?)
        }};
    }
    let rescaled = |s: &Slice, v: i64| v as f64 * s.slope + s.intercept;
    Ok(match (storage, voxel_type) {
        (Storage::Float, _) => fill!(F32, f32, |s: &Slice, v| rescaled(s, v) as f32),
        (_, VoxelType::U8) => fill!(U8, u8, |s: &Slice, v| rescaled(s, v) as u8),
        (_, VoxelType::I8) => fill!(I8, i8, |s: &Slice, v| rescaled(s, v) as i8),
        (_, VoxelType::U16) => fill!(U16, u16, |s: &Slice, v| rescaled(s, v) as u16),
        (_, VoxelType::I16) => fill!(I16, i16, |s: &Slice, v| rescaled(s, v) as i16),
        (_, VoxelType::U32) => fill!(U32, u32, |s: &Slice, v| rescaled(s, v) as u32),
        (_, VoxelType::I32) => fill!(I32, i32, |s: &Slice, v| rescaled(s, v) as i32),
        (_, VoxelType::F32 | VoxelType::F64) => {
            fill!(F32, f32, |s: &Slice, v| rescaled(s, v) as f32)
        }
    })
}

#[cfg(test)]
mod tests;
