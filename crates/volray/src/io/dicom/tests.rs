//! Synthetic series written with dicom-object: ordering, placement, rescale, and what is
//! reported or refused.

use super::*;
use dicom_core::{DataElement, PrimitiveValue, VR};
use dicom_dictionary_std::tags;
use dicom_object::{FileMetaTableBuilder, InMemDicomObject};

/// One slice of 16-bit pixels, 3x2 unless made otherwise.
struct SliceSpec {
    series: &'static str,
    position: [f64; 3],
    orientation: [f64; 6],
    slope: f64,
    intercept: f64,
    signed: bool,
    columns: u16,
    rows: u16,
    pixels: Vec<u16>,
}

impl SliceSpec {
    fn at(z: f64) -> Self {
        SliceSpec {
            series: "1.2.3",
            position: [10.0, 20.0, z],
            orientation: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            slope: 1.0,
            intercept: 0.0,
            signed: false,
            columns: 3,
            rows: 2,
            pixels: vec![0, 1, 2, 3, 4, z as u16],
        }
    }
}

fn write(dir: &Path, name: &str, s: &SliceSpec) {
    let ds = |v: &[f64]| {
        PrimitiveValue::from(
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join("\\"),
        )
    };
    let obj = InMemDicomObject::from_element_iter([
        DataElement::new(
            tags::SERIES_INSTANCE_UID,
            VR::UI,
            PrimitiveValue::from(s.series),
        ),
        DataElement::new(tags::MODALITY, VR::CS, PrimitiveValue::from("CT")),
        DataElement::new(tags::IMAGE_POSITION_PATIENT, VR::DS, ds(&s.position)),
        DataElement::new(tags::IMAGE_ORIENTATION_PATIENT, VR::DS, ds(&s.orientation)),
        DataElement::new(tags::PIXEL_SPACING, VR::DS, ds(&[0.5, 0.25])),
        DataElement::new(tags::SAMPLES_PER_PIXEL, VR::US, PrimitiveValue::from(1u16)),
        DataElement::new(tags::ROWS, VR::US, PrimitiveValue::from(s.rows)),
        DataElement::new(tags::COLUMNS, VR::US, PrimitiveValue::from(s.columns)),
        DataElement::new(tags::BITS_ALLOCATED, VR::US, PrimitiveValue::from(16u16)),
        DataElement::new(tags::BITS_STORED, VR::US, PrimitiveValue::from(12u16)),
        DataElement::new(
            tags::PIXEL_REPRESENTATION,
            VR::US,
            PrimitiveValue::from(u16::from(s.signed)),
        ),
        DataElement::new(tags::RESCALE_SLOPE, VR::DS, ds(&[s.slope])),
        DataElement::new(tags::RESCALE_INTERCEPT, VR::DS, ds(&[s.intercept])),
        DataElement::new(
            tags::PIXEL_DATA,
            VR::OW,
            PrimitiveValue::U16(s.pixels.iter().copied().collect()),
        ),
    ]);
    let meta = FileMetaTableBuilder::new()
        .transfer_syntax(slice::EXPLICIT_LE)
        .media_storage_sop_class_uid("1.2.840.10008.5.1.4.1.1.2")
        .media_storage_sop_instance_uid(format!(
            "1.2.3.{}",
            name.bytes()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(".")
        ));
    obj.with_meta(meta)
        .unwrap()
        .write_to_file(dir.join(name))
        .unwrap();
}

fn folder(name: &str, slices: &[(&str, SliceSpec)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("volray-dicom-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (file, s) in slices {
        write(&dir, file, s);
    }
    dir
}

#[test]
fn slices_are_ordered_by_position_not_name_and_placed_in_ras() {
    // Names that sort 10, 2, 3 as text; positions 3, 1, 2 mm along the normal.
    let dir = folder(
        "order",
        &[
            ("10", SliceSpec::at(3.0)),
            ("2", SliceSpec::at(1.0)),
            ("3", SliceSpec::at(2.0)),
        ],
    );
    let v = read_dicom(&dir, None).unwrap();
    assert_eq!(v.data.dims(), [3, 2, 3]);
    assert_eq!(v.data.voxel_type(), VoxelType::U16);
    // Pixel 5 holds the slice's z: the stack runs 1, 2, 3.
    assert_eq!([0, 1, 2].map(|k| v.data.at(2, 1, k)), [1.0, 2.0, 3.0]);
    let p = v.placement.unwrap();
    assert_eq!(p.origin, Vec3::new(-10.0, -20.0, 1.0));
    // Columns 0.25 mm apart along the row direction, rows 0.5 mm apart, slices 1 mm.
    assert_eq!(
        p.axes,
        [
            Vec3::new(-0.25, 0.0, 0.0),
            Vec3::new(0.0, -0.5, 0.0),
            Vec3::new(0.0, 0.0, 1.0)
        ]
    );
    assert!(v.warnings.is_empty(), "{:?}", v.warnings);
    // One file of the series reads the whole series from its folder.
    let from_one = read_dicom(&dir.join("3"), None).unwrap();
    assert_eq!(from_one.data, v.data);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rescale_picks_the_narrowest_type_that_holds_every_value() {
    let with = |slope: f64, intercept: f64, signed: bool| {
        let slices: Vec<(&str, SliceSpec)> = ["a", "b"]
            .into_iter()
            .zip([1.0, 2.0])
            .map(|(n, z)| {
                let mut s = SliceSpec::at(z);
                (s.slope, s.intercept, s.signed) = (slope, intercept, signed);
                s.pixels[0] = 0xF000; // bits above BitsStored (12): masked off
                (n, s)
            })
            .collect();
        let dir = folder("rescale", &slices);
        let v = read_dicom(&dir, None).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        v.data
    };
    let hu = with(1.0, -1024.0, false);
    assert_eq!(hu.voxel_type(), VoxelType::I16);
    assert_eq!((hu.at(0, 0, 0), hu.at(1, 0, 0)), (-1024.0, -1023.0));
    let scaled = with(0.5, 0.25, false);
    assert_eq!(scaled.voxel_type(), VoxelType::F32);
    assert_eq!(scaled.at(1, 0, 1), 0.75);
    let wide = with(100.0, 0.0, false);
    assert_eq!(wide.voxel_type(), VoxelType::I32);
    assert_eq!(wide.at(2, 0, 0), 200.0);
    // 12-bit signed: 0xFFF is -1 after sign extension.
    let signed = {
        let mut a = SliceSpec::at(1.0);
        let mut b = SliceSpec::at(2.0);
        a.signed = true;
        b.signed = true;
        a.pixels[1] = 0x0FFF;
        b.pixels[1] = 0xF801;
        let dir = folder("signed", &[("a", a), ("b", b)]);
        let v = read_dicom(&dir, None).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        v.data
    };
    assert_eq!(signed.voxel_type(), VoxelType::I16);
    assert_eq!((signed.at(1, 0, 0), signed.at(1, 0, 1)), (-1.0, -2047.0));
}

#[test]
fn uneven_gaps_tilt_and_other_series_are_reported() {
    let tilted = |z: f64| {
        let mut s = SliceSpec::at(z);
        s.position[1] += z * 0.3; // stacked 16.7° askew of the normal
        s
    };
    let dir = folder(
        "reported",
        &[
            ("a", tilted(0.0)),
            ("b", tilted(1.0)),
            ("c", tilted(3.0)),
            (
                "d",
                SliceSpec {
                    series: "9.9",
                    ..SliceSpec::at(0.0)
                },
            ),
            (
                "e",
                SliceSpec {
                    series: "9.9",
                    ..SliceSpec::at(5.0)
                },
            ),
        ],
    );
    std::fs::write(dir.join("README"), "not DICOM").unwrap();
    let v = read_dicom(&dir, None).unwrap();
    assert_eq!(v.data.dims(), [3, 2, 3]);
    let all = v.warnings.join("\n");
    for expect in [
        "2 series among the files; read the largest",
        "uneven slice gaps, 1.000 to 2.000 mm",
        "mean gap of 1.500 mm",
        "16.70° askew of their normal",
        "1 files that are not DICOM",
    ] {
        assert!(all.contains(expect), "{expect}: {all}");
    }
    assert!(
        v.details
            .iter()
            .any(|(k, t)| k == "other series" && t.contains("uid 9.9"))
    );
    let other = read_dicom(&dir, Some("9.9")).unwrap();
    assert_eq!(other.data.dims(), [3, 2, 2]);
    assert_eq!(other.spacing.unwrap().z, 5.0);
    let e = read_dicom(&dir, Some("7")).unwrap_err().to_string();
    assert!(e.contains("no series `7`; the files hold"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn stacks_that_are_not_one_volume_are_refused() {
    let dir = folder(
        "dup",
        &[("a", SliceSpec::at(1.0)), ("b", SliceSpec::at(1.0))],
    );
    let e = read_dicom(&dir, None).unwrap_err().to_string();
    assert!(
        e.contains("lies at the position of") && e.contains("time series"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    let mut sagittal = SliceSpec::at(2.0);
    sagittal.orientation = [0.0, 1.0, 0.0, 0.0, 0.0, -1.0];
    let dir = folder("mixed", &[("a", SliceSpec::at(1.0)), ("b", sagittal)]);
    let e = read_dicom(&dir, None).unwrap_err().to_string();
    assert!(e.contains("several stacks"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
    let dir = folder("single", &[("a", SliceSpec::at(1.0))]);
    let e = read_dicom(&dir, None).unwrap_err().to_string();
    assert!(e.contains("a series of one slice is an image"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bricks_open_only_their_slices_and_read_as_the_whole_series_cut() {
    // 7x6 pixels in 8 slices, named against their order, rescaled to signed integers.
    let (columns, rows) = (7u16, 6u16);
    let names: Vec<String> = (0..8).map(|k| (7 - k).to_string()).collect();
    let named: Vec<(&str, SliceSpec)> = (0..8u16)
        .map(|k| {
            let pixels = (0..columns * rows)
                .map(|i| (i * 37 + k * 101) % 4001)
                .collect();
            let spec = SliceSpec {
                columns,
                rows,
                pixels,
                slope: 2.0,
                intercept: -1024.0,
                ..SliceSpec::at(f64::from(k) * 1.5)
            };
            (names[usize::from(k)].as_str(), spec)
        })
        .collect();
    let dir = folder("bricks", &named);
    let whole = read_dicom(&dir, None).unwrap();
    assert_eq!(whole.data.dims(), [7, 6, 8]);
    assert_eq!(whole.data.voxel_type(), VoxelType::I16);
    crate::io::window::assert_bricks_read_as_cut("a DICOM series", &whole, |brick| {
        read_dicom_brick(&dir, None, Some(brick))
    });
    // A brick opens the pixels of its own slices only: the far slice's pixel data, made
    // floats, is refused when the whole series is read, not when the front brick is.
    let brick = BrickOf {
        rank: 0,
        ranks: 2,
        ghost: 2,
        flip: [false; 3],
    };
    let window = brick.file_window([7, 6, 8]).unwrap();
    assert!(window.lo[2] + window.dims[2] < 8, "{window:?}");
    let far = dir.join("0");
    let mut bytes = std::fs::read(&far).unwrap();
    let at = bytes
        .windows(6)
        .position(|w| w == b"\xe0\x7f\x10\x00OW")
        .unwrap();
    bytes[at + 4..at + 6].copy_from_slice(b"OF");
    std::fs::write(&far, &bytes).unwrap();
    let front = read_dicom_brick(&dir, None, Some(&brick)).unwrap();
    assert_eq!(
        front.data,
        whole.data.window(window.lo, window.dims).unwrap()
    );
    let e = read_dicom(&dir, None).unwrap_err().to_string();
    assert!(e.contains("does not match BitsAllocated"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
