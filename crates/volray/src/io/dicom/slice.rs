//! One DICOM file's header: what the series assembly needs of each slice.

use crate::error::{Error, Result};
use dicom_dictionary_std::tags;
use dicom_object::{DefaultDicomObject, OpenFileOptions, Tag};
use std::path::{Path, PathBuf};

/// Transfer syntaxes whose pixel data volray reads: uncompressed little endian.
pub(super) const IMPLICIT_LE: &str = "1.2.840.10008.1.2";
pub(super) const EXPLICIT_LE: &str = "1.2.840.10008.1.2.1";

/// The header of one image file.
#[derive(Clone, Debug)]
pub(super) struct Slice {
    pub path: PathBuf,
    pub series_uid: String,
    pub series_number: Option<i64>,
    pub description: String,
    pub modality: String,
    pub instance: Option<i64>,
    pub rows: usize,
    pub columns: usize,
    pub bits_allocated: u16,
    pub bits_stored: u16,
    pub signed: bool,
    /// ImagePositionPatient (LPS, mm), when given.
    pub position: Option<[f64; 3]>,
    /// ImageOrientationPatient: the row direction (along increasing column index), then the
    /// column direction, when given.
    pub orientation: Option<[f64; 6]>,
    /// PixelSpacing: between rows, then between columns (mm).
    pub pixel_spacing: Option<[f64; 2]>,
    pub slice_thickness: Option<f64>,
    pub slope: f64,
    pub intercept: f64,
    pub gantry_tilt: Option<f64>,
    pub photometric: String,
}

impl Slice {
    /// Bytes of this slice's pixel data.
    pub fn pixel_bytes(&self) -> u64 {
        (self.rows as u64) * (self.columns as u64) * u64::from(self.bits_allocated / 8)
    }
}

pub(super) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// True when `path` is a DICOM Part 10 file: `DICM` at byte 128.
pub(super) fn is_dicom_file(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 132];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok()
        && &head[128..] == b"DICM"
}

/// Opens `path` up to (not including) its pixel data, or whole, once its element lengths
/// have been checked against the file (see [`super::prescan`]).
pub(super) fn open(path: &Path, with_pixels: bool) -> Result<DefaultDicomObject> {
    super::prescan::check_element_lengths(path)?;
    let options = OpenFileOptions::new();
    let options = if with_pixels {
        options
    } else {
        options.read_until(tags::PIXEL_DATA)
    };
    options
        .open_file(path)
        .map_err(|e| Error::data(path, format!("not a readable DICOM file: {}", chain(&e))))
}

/// An error with its causes, one after the other.
fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

fn element(obj: &DefaultDicomObject, tag: Tag) -> Option<&dicom_object::mem::InMemElement> {
    obj.element_opt(tag).ok().flatten()
}

pub(super) fn text(obj: &DefaultDicomObject, tag: Tag) -> Option<String> {
    let s = element(obj, tag)?.to_str().ok()?;
    let s = s.trim_matches(|c: char| c.is_whitespace() || c == '\0');
    (!s.is_empty()).then(|| s.to_string())
}

fn int(obj: &DefaultDicomObject, tag: Tag) -> Option<i64> {
    element(obj, tag)?.to_int::<i64>().ok()
}

fn float(obj: &DefaultDicomObject, tag: Tag) -> Option<f64> {
    element(obj, tag)?
        .to_float64()
        .ok()
        .filter(|v| v.is_finite())
}

fn floats<const N: usize>(obj: &DefaultDicomObject, tag: Tag) -> Option<[f64; N]> {
    let v = element(obj, tag)?.to_multi_float64().ok()?;
    let a = <[f64; N]>::try_from(v).ok()?;
    a.iter().all(|x| x.is_finite()).then_some(a)
}

/// The transfer syntax of `obj`, checked to be one whose pixel data volray reads.
pub(super) fn check_transfer_syntax(path: &Path, obj: &DefaultDicomObject) -> Result<()> {
    let uid = obj.meta().transfer_syntax().trim_end_matches(['\0', ' ']);
    if uid == IMPLICIT_LE || uid == EXPLICIT_LE {
        return Ok(());
    }
    Err(transfer_syntax_error(path, uid))
}

/// Why the pixel data of transfer syntax `uid` are not read.
pub(super) fn transfer_syntax_error(path: &Path, uid: &str) -> Error {
    let name = match uid {
        "1.2.840.10008.1.2.1.99" => "Deflated Explicit VR Little Endian",
        "1.2.840.10008.1.2.2" => "Explicit VR Big Endian",
        "1.2.840.10008.1.2.4.50" => "JPEG Baseline",
        "1.2.840.10008.1.2.4.51" => "JPEG Extended",
        "1.2.840.10008.1.2.4.57" | "1.2.840.10008.1.2.4.70" => "JPEG Lossless",
        "1.2.840.10008.1.2.4.80" | "1.2.840.10008.1.2.4.81" => "JPEG-LS",
        "1.2.840.10008.1.2.4.90" | "1.2.840.10008.1.2.4.91" => "JPEG 2000",
        "1.2.840.10008.1.2.5" => "RLE Lossless",
        _ => "a transfer syntax",
    };
    Error::data(
        path,
        format!(
            "{name} ({uid}): volray reads uncompressed little-endian pixel data only; \
             decompress the series first (e.g. `gdcmconv --raw` or dcmtk's `dcmdjpeg`)"
        ),
    )
}

/// The header of the image file at `path`; `None` for a DICOM file that holds no image (a
/// report, a DICOMDIR).
pub(super) fn read_slice(path: &Path, file_len: u64) -> Result<Option<Slice>> {
    let obj = open(path, false)?;
    let Some(rows) = int(&obj, tags::ROWS) else {
        return Ok(None);
    };
    let bad = |m: String| Error::data(path, m);
    let columns = int(&obj, tags::COLUMNS).ok_or_else(|| bad("Rows without Columns".into()))?;
    let samples = int(&obj, tags::SAMPLES_PER_PIXEL).unwrap_or(1);
    if samples != 1 {
        return Err(bad(format!(
            "{samples} samples a pixel (colour): volray reads greyscale images"
        )));
    }
    if let Some(frames) = int(&obj, tags::NUMBER_OF_FRAMES)
        && frames != 1
    {
        return Err(bad(format!(
            "a multi-frame image ({frames} frames): volray reads series of single-frame slices"
        )));
    }
    let bits_allocated = int(&obj, tags::BITS_ALLOCATED).unwrap_or(16);
    if !matches!(bits_allocated, 8 | 16 | 32) {
        return Err(bad(format!(
            "BitsAllocated {bits_allocated}: volray reads 8, 16 and 32"
        )));
    }
    let bits_stored = int(&obj, tags::BITS_STORED).unwrap_or(bits_allocated);
    if !(1..=bits_allocated).contains(&bits_stored) {
        return Err(bad(format!(
            "BitsStored {bits_stored} with BitsAllocated {bits_allocated}"
        )));
    }
    let (rows, columns) = match (usize::try_from(rows), usize::try_from(columns)) {
        (Ok(r), Ok(c)) if r >= 1 && c >= 1 => (r, c),
        _ => return Err(bad(format!("an image of {columns}x{rows} pixels"))),
    };
    let slice = Slice {
        path: path.to_path_buf(),
        series_uid: text(&obj, tags::SERIES_INSTANCE_UID).unwrap_or_default(),
        series_number: int(&obj, tags::SERIES_NUMBER),
        description: text(&obj, tags::SERIES_DESCRIPTION).unwrap_or_default(),
        modality: text(&obj, tags::MODALITY).unwrap_or_default(),
        instance: int(&obj, tags::INSTANCE_NUMBER),
        rows,
        columns,
        bits_allocated: bits_allocated as u16,
        bits_stored: bits_stored as u16,
        signed: int(&obj, tags::PIXEL_REPRESENTATION) == Some(1),
        position: floats(&obj, tags::IMAGE_POSITION_PATIENT),
        orientation: floats(&obj, tags::IMAGE_ORIENTATION_PATIENT),
        pixel_spacing: floats(&obj, tags::PIXEL_SPACING),
        slice_thickness: float(&obj, tags::SLICE_THICKNESS),
        slope: float(&obj, tags::RESCALE_SLOPE).unwrap_or(1.0),
        intercept: float(&obj, tags::RESCALE_INTERCEPT).unwrap_or(0.0),
        gantry_tilt: float(&obj, tags::GANTRY_DETECTOR_TILT),
        photometric: text(&obj, tags::PHOTOMETRIC_INTERPRETATION).unwrap_or_default(),
    };
    if slice.pixel_bytes() > file_len {
        return Err(bad(format!(
            "{}x{} pixels of {} bits need {} bytes, the file has {file_len}",
            slice.columns,
            slice.rows,
            slice.bits_allocated,
            slice.pixel_bytes()
        )));
    }
    check_transfer_syntax(path, &obj)?;
    Ok(Some(slice))
}

/// The stored pixel values of the slice at `path` (opened again, whole), masked to
/// BitsStored and sign-extended when signed, row by row.
pub(super) fn read_pixels(slice: &Slice) -> Result<Vec<i64>> {
    use dicom_object::mem::InMemElement;
    let path = &slice.path;
    let obj = open(path, true)?;
    check_transfer_syntax(path, &obj)?;
    let pixels: &InMemElement =
        element(&obj, tags::PIXEL_DATA).ok_or_else(|| Error::data(path, "no PixelData element"))?;
    let count = slice.rows * slice.columns;
    let value = pixels.value().primitive().ok_or_else(|| {
        Error::data(
            path,
            "encapsulated (compressed) pixel data: volray reads uncompressed pixel data only",
        )
    })?;
    use dicom_core::PrimitiveValue as P;
    use dicom_core::value::DicomValueType;
    let raw: Vec<i64> = match (value, slice.bits_allocated) {
        (P::U8(b), 8) => b.iter().take(count).map(|&v| i64::from(v)).collect(),
        (P::U8(b), 16) => b
            .chunks_exact(2)
            .take(count)
            .map(|c| i64::from(u16::from_le_bytes([c[0], c[1]])))
            .collect(),
        (P::U8(b), 32) => b
            .chunks_exact(4)
            .take(count)
            .map(|c| i64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]])))
            .collect(),
        (P::U16(v), 16) => v.iter().take(count).map(|&v| i64::from(v)).collect(),
        (P::I16(v), 16) => v.iter().take(count).map(|&v| i64::from(v as u16)).collect(),
        (P::U32(v), 32) => v.iter().take(count).map(|&v| i64::from(v)).collect(),
        (P::I32(v), 32) => v.iter().take(count).map(|&v| i64::from(v as u32)).collect(),
        (other, bits) => {
            return Err(Error::data(
                path,
                format!(
                    "PixelData of {:?} values does not match BitsAllocated {bits}",
                    other.value_type()
                ),
            ));
        }
    };
    if raw.len() < count {
        return Err(Error::data(
            path,
            format!(
                "truncated: PixelData holds {} of the {count} pixels of {}x{}",
                raw.len(),
                slice.columns,
                slice.rows
            ),
        ));
    }
    let bits = u32::from(slice.bits_stored);
    let mask = (1i64 << bits) - 1;
    Ok(raw
        .into_iter()
        .map(|v| {
            let v = v & mask;
            if slice.signed && v >> (bits - 1) & 1 == 1 {
                v - (1i64 << bits)
            } else {
                v
            }
        })
        .collect())
}
