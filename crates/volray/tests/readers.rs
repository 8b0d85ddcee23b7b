//! The readers on the real datasets in ../shared/data (ignored tests: `cargo test -- --ignored`
//! runs them where the folder is) and on the files shipped in examples/data.

mod common;
use common::{repo, scratch, shared_data};
use volray::io::raw::Endian;
use volray::io::{RawLayout, load_volume};
use volray::math::Vec3;
use volray::volume::{VoxelData, VoxelType};

fn raw(dims: [usize; 3], voxel_type: VoxelType, endian: Endian) -> Option<RawLayout> {
    Some(RawLayout {
        dims,
        voxel_type,
        endian,
        offset: 0,
    })
}

#[test]
#[ignore = "needs ../shared"]
fn ct_head_big_endian_u16() {
    let d = shared_data();
    let v = load_volume(
        &d.join("cthead_256x256x113_uint16_be.raw"),
        raw([256, 256, 113], VoxelType::U16, Endian::Big),
    )
    .unwrap();
    assert_eq!(v.data.dims(), [256, 256, 113]);
    assert_eq!(v.data.value_range(), Some((0.0, 3272.0)));
    // Read with the wrong byte order, the values are nonsense (the data README's check).
    let wrong = load_volume(
        &d.join("cthead_256x256x113_uint16_be.raw"),
        raw([256, 256, 113], VoxelType::U16, Endian::Little),
    )
    .unwrap();
    assert_eq!(wrong.data.value_range().unwrap().1, 65291.0);
}

#[test]
#[ignore = "needs ../shared"]
fn nifti_gz_files() {
    let d = shared_data();
    let engine = load_volume(&d.join("engine.nii.gz"), None).unwrap();
    assert_eq!(engine.data.dims(), [256, 256, 128]);
    assert_eq!(engine.data.voxel_type(), VoxelType::U8);
    assert_eq!(engine.spacing, Some(volray::math::Vec3::ONE));
    let mni = load_volume(
        &d.join("mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz"),
        None,
    )
    .unwrap();
    assert_eq!(mni.data.dims(), [197, 233, 189]);
    let (lo, hi) = mni.data.value_range().unwrap();
    assert!(lo >= 0.0 && hi <= 255.0 && hi > 100.0, "{lo} {hi}");
    // The README: a 1 mm RAS sform (code 2) with voxel 0 at (-98, -134, -72) mm.
    let placement = mni.placement.expect("the MNI template has an sform");
    assert_eq!(placement.origin, Vec3::new(-98.0, -134.0, -72.0));
    assert_eq!(placement.axes, [Vec3::X, Vec3::Y, Vec3::Z]);
    let lattice = mni.file_lattice().unwrap();
    assert!(lattice.is_axis_aligned());
    assert_eq!(lattice.bounds().max, Vec3::new(98.0, 98.0, 116.0));
}

#[test]
#[ignore = "needs ../shared"]
fn raw_u8_and_f32() {
    let d = shared_data();
    let tooth = load_volume(
        &d.join("tooth_103x94x161_uint8.raw"),
        raw([103, 94, 161], VoxelType::U8, Endian::Little),
    )
    .unwrap();
    assert_eq!(tooth.data.dims(), [103, 94, 161]);
    let (_, hi) = tooth.data.value_range().unwrap();
    assert!(hi > 200.0, "{hi}");
    let h = load_volume(
        &d.join("hydrogen_64x64x64_float32_le.raw"),
        raw([64, 64, 64], VoxelType::F32, Endian::Little),
    )
    .unwrap();
    assert_eq!(h.data.value_range(), Some((0.0, 1.0)));
    let headsq = load_volume(
        &d.join("headsq_quarter_64x64x93_int16_le.raw"),
        raw([64, 64, 93], VoxelType::I16, Endian::Little),
    )
    .unwrap();
    assert_eq!(headsq.data.value_range(), Some((0.0, 3926.0)));
}

#[test]
fn shipped_files_match_their_sources() {
    let examples = repo().join("examples/data");
    let nrrd = load_volume(&examples.join("hydrogen.nrrd"), None).unwrap();
    assert_eq!(nrrd.data.dims(), [64, 64, 64]);
    assert_eq!(nrrd.data.value_range(), Some((0.0, 1.0)));
    let headsq = load_volume(
        &examples.join("headsq_quarter_64x64x93_int16_le.raw"),
        raw([64, 64, 93], VoxelType::I16, Endian::Little),
    )
    .unwrap();
    assert_eq!(headsq.data.value_range(), Some((0.0, 3926.0)));
}

#[test]
#[ignore = "needs ../shared"]
fn the_shipped_gzip_nrrd_holds_the_shared_raw_floats() {
    let nrrd = load_volume(&repo().join("examples/data/hydrogen.nrrd"), None).unwrap();
    let h = load_volume(
        &shared_data().join("hydrogen_64x64x64_float32_le.raw"),
        raw([64, 64, 64], VoxelType::F32, Endian::Little),
    )
    .unwrap();
    assert_eq!(h.data, nrrd.data);
}

#[test]
#[ignore = "needs ../shared"]
fn nanovdb_teapot_cloud_none_and_zip_give_the_same_grid() {
    let dir = shared_data();
    let none =
        volray::io::nanovdb::read_nanovdb(&dir.join("teapot_cloud_codec-none.nvdb")).unwrap();
    let zip =
        volray::io::nanovdb::read_nanovdb(&dir.join("teapot_cloud-RENDER-0.85.nvdb")).unwrap();
    // The README: index bbox (-136,-60,-90)..(130,73,87), voxel size 0.0076714745, values
    // 3.5e-7..50 with a background of 0, 1,963,736 active voxels, ~83% of them 50.
    assert_eq!(none.data.dims(), [267, 134, 178]);
    assert_eq!(none.name, "density");
    assert!(
        (none.voxel_size - Vec3::splat(0.007_671_474_5))
            .abs()
            .max_element()
            < 1e-9
    );
    assert!(
        (none.origin.x - (-136.0 * 0.007_671_474_5)).abs() < 1e-3,
        "{}",
        none.origin
    );
    let loaded = load_volume(&dir.join("teapot_cloud_codec-none.nvdb"), None).unwrap();
    let lattice = loaded.file_lattice().unwrap();
    assert!((lattice.origin() - none.origin).length() < 1e-6);
    assert!((lattice.cellsize() - none.voxel_size).length() < 1e-9);
    let VoxelData::F32(a) = &none.data else {
        panic!("float grid")
    };
    let VoxelData::F32(b) = &zip.data else {
        panic!("float grid")
    };
    assert!(
        a.data() == b.data(),
        "codec NONE and ZIP files differ after densifying"
    );
    let (lo, hi) = none.data.value_range().unwrap();
    assert_eq!(lo, 0.0);
    assert_eq!(hi, 50.0);
    let nonzero = a.data().iter().filter(|v| **v > 0.0).count();
    let fifty = a.data().iter().filter(|v| **v == 50.0).count();
    eprintln!("teapot cloud: {nonzero} non-zero voxels, {fifty} at 50");
    assert!(
        (1_900_000..=1_963_736).contains(&nonzero),
        "{nonzero} non-zero voxels"
    );
    assert!(
        (fifty as f64 / 1_963_736.0 - 0.83).abs() < 0.02,
        "{fifty} voxels at 50"
    );
}

#[test]
fn readers_take_a_stream_as_well_as_a_path() {
    let dir = repo().join("examples/data");
    for name in ["teapot_cloud.nvdb", "hydrogen.nrrd"] {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).unwrap();
        let from_path = load_volume(&path, None).unwrap();
        let from_stream = if name.ends_with(".nvdb") {
            volray::io::nanovdb::read_nanovdb_from(&path, &bytes[..])
                .unwrap()
                .data
        } else {
            volray::io::nrrd::read_nrrd_from(&path, &bytes[..])
                .unwrap()
                .data
        };
        assert_eq!(from_stream, from_path.data, "{name}");
        // A stream cut short is an error naming the source.
        let short = &bytes[..bytes.len() / 2];
        let e = if name.ends_with(".nvdb") {
            volray::io::nanovdb::read_nanovdb_from(&path, short).map(|_| ())
        } else {
            volray::io::nrrd::read_nrrd_from(&path, short).map(|_| ())
        }
        .unwrap_err()
        .to_string();
        assert!(e.contains(name), "{name}: {e}");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn metaimage_head_mr_equals_its_raw_file_read_alone() {
    let d = shared_data();
    let mhd = load_volume(&d.join("HeadMRVolume.mhd"), None).unwrap();
    let raw_file = load_volume(
        &d.join("HeadMRVolume.raw"),
        raw([48, 62, 42], VoxelType::U8, Endian::Little),
    )
    .unwrap();
    assert_eq!(mhd.data, raw_file.data);
    assert_eq!(mhd.spacing, Some(Vec3::splat(4.0)));
    // No Offset or TransformMatrix: ITK's default identity in LPS, which is x and y
    // reversed in volray's RAS+ frame.
    let placement = mhd.placement.unwrap();
    assert_eq!(placement.origin, Vec3::ZERO);
    assert_eq!(
        placement.axes,
        [Vec3::X * -4.0, Vec3::Y * -4.0, Vec3::Z * 4.0]
    );
    let (lo, hi) = mhd.data.value_range().unwrap();
    assert_eq!((lo, hi), (0.0, 255.0));
}

#[test]
#[ignore = "needs ../shared"]
fn legacy_vtk_iron_protein_equals_its_bytes_after_the_header() {
    let d = shared_data();
    let vtk = load_volume(&d.join("ironProt.vtk"), None).unwrap();
    // The data README: the 68^3 u8 voxels start at byte 209.
    let bytes = std::fs::read(d.join("ironProt.vtk")).unwrap();
    let independent = volray::io::raw::decode(
        &bytes[209..209 + 68 * 68 * 68],
        [68, 68, 68],
        VoxelType::U8,
        Endian::Big,
    )
    .unwrap();
    assert_eq!(vtk.data, independent);
    assert_eq!(vtk.spacing, Some(Vec3::ONE));
    assert_eq!(vtk.placement.unwrap().origin, Vec3::ZERO);
    assert_eq!(
        vtk.details,
        vec![("array".to_string(), "scalars".to_string())]
    );
    let zeros = (0..68 * 68 * 68)
        .filter(|&i| independent.at(i % 68, (i / 68) % 68, i / (68 * 68)) == 0.0)
        .count();
    // The README: 66% zeros.
    assert!(
        (0.65..0.67).contains(&(zeros as f64 / 314_432.0)),
        "{zeros}"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn vti_hydrogen_equals_the_raw_floats_vtk_decoded() {
    let d = shared_data();
    let vti = load_volume(&d.join("hydrogen.vti"), None).unwrap();
    let raw_file = load_volume(
        &d.join("hydrogen_64x64x64_float32_le.raw"),
        raw([64, 64, 64], VoxelType::F32, Endian::Little),
    )
    .unwrap();
    assert_eq!(vti.data, raw_file.data);
    assert_eq!(vti.spacing, Some(Vec3::ONE));
    let placement = vti.placement.unwrap();
    assert_eq!(placement.origin, Vec3::ZERO);
    assert_eq!(placement.axes, [Vec3::X, Vec3::Y, Vec3::Z]);
    assert_eq!(
        vti.details,
        vec![("array".to_string(), "probability_density".to_string())]
    );
    let by_name = volray::io::read_volume(
        &d.join("hydrogen.vti"),
        &volray::io::ReadOptions {
            array: Some("probability_density".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(by_name.data, raw_file.data);
}

/// Runs `script` with python3 and returns its standard output; panics with its errors.
fn python(script: &str) -> String {
    let out = std::process::Command::new("python3")
        .args(["-c", script])
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
#[ignore = "needs python3 with numpy"]
fn npy_files_round_trip_through_numpy() {
    use volray::io::npy::{read_npy, write_npy};
    use volray::volume::Grid;
    let dir = scratch("npy-numpy");
    // volray writes, NumPy reads: shape (z, y, x) and element [z][y][x] = voxel (x, y, z).
    let values: Vec<i16> = (0..5 * 4 * 3).map(|i| (i * 37 % 101 - 50) as i16).collect();
    let data = VoxelData::I16(Grid::new([5, 4, 3], values).unwrap());
    let written = dir.join("volray.npy");
    write_npy(&written, &data).unwrap();
    let seen = python(&format!(
        "import numpy as np; a = np.load({:?}); print(a.shape, a.dtype, a[2, 3, 4], a[1, 0, 2])",
        written.display().to_string()
    ));
    let expect = format!(
        "(3, 4, 5) int16 {} {}\n",
        data.at(4, 3, 2),
        data.at(2, 0, 1)
    );
    assert_eq!(seen, expect);
    // NumPy writes every stored dtype in both orders, big-endian too; volray reads each the same.
    let script = format!(
        "import numpy as np\n\
         base = np.arange(24).reshape(2, 3, 4) * 3 - 20\n\
         for i, t in enumerate(['u1', 'i1', '<u2', '>i2', '<u4', '>i4', '<f4', '>f8']):\n\
         \x20   a = (base + 20 if 'u' in t else base).astype(t)\n\
         \x20   kind = 'u' if 'u' in t else 's'\n\
         \x20   np.save('{0}/c-%d%s.npy' % (i, kind), a)\n\
         \x20   np.save('{0}/f-%d%s.npy' % (i, kind), np.asfortranarray(a.transpose()))\n\
         print('ok')",
        dir.display()
    );
    assert_eq!(python(&script), "ok\n");
    let mut read = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if !name.starts_with("c-") {
            continue;
        }
        let c = read_npy(&p).unwrap().data;
        let f = read_npy(&dir.join(name.replacen("c-", "f-", 1)))
            .unwrap()
            .data;
        // The C array is (z, y, x) = (2, 3, 4); its Fortran transpose is (x, y, z) with x
        // fastest: both are the same 4x3x2 lattice.
        assert_eq!(c.dims(), [4, 3, 2], "{name}");
        assert_eq!(c, f, "{name}");
        let unsigned = name.ends_with("u.npy");
        let expect = |i: usize| i as f32 * 3.0 - if unsigned { 0.0 } else { 20.0 };
        assert_eq!(c.at(3, 2, 1), expect(23), "{name}");
        assert_eq!(c.at(1, 0, 1), expect(13), "{name}");
        read += 1;
    }
    assert_eq!(read, 8);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Reads the DICOM series in `folder` with pydicom: slices sorted by ImagePositionPatient
/// along the slice normal, rescale applied, saved as a (z, y, x) float64 .npy in `out`;
/// prints the first slice's position and the spacings.
fn pydicom_stack(folder: &std::path::Path, out: &std::path::Path) -> String {
    python(&format!(
        "import os, numpy as np, pydicom\n\
         d = {folder:?}\n\
         ds = [pydicom.dcmread(os.path.join(d, f)) for f in sorted(os.listdir(d))]\n\
         o = np.array(ds[0].ImageOrientationPatient, float)\n\
         n = np.cross(o[:3], o[3:])\n\
         ds.sort(key=lambda s: float(np.dot(np.array(s.ImagePositionPatient, float), n)))\n\
         v = np.stack([s.pixel_array * float(getattr(s, 'RescaleSlope', 1)) + float(getattr(s, 'RescaleIntercept', 0)) for s in ds])\n\
         np.save({out:?}, v)\n\
         p = [float(x) for x in ds[0].ImagePositionPatient]\n\
         gap = float(np.dot(np.array(ds[1].ImagePositionPatient, float) - np.array(ds[0].ImagePositionPatient, float), n))\n\
         print(p, [float(x) for x in ds[0].PixelSpacing], gap, os.path.basename(ds[0].filename), os.path.basename(ds[-1].filename))",
        folder = folder.display().to_string(),
        out = out.display().to_string()
    ))
}

#[test]
#[ignore = "needs ../shared and python3 with numpy and pydicom"]
fn dicom_series_equal_pydicom_stacks_sorted_by_position() {
    let d = shared_data();
    let tmp = scratch("dicom");
    // CT: Explicit VR, HU through RescaleIntercept -1024, names that sort wrongly as text.
    // MR: Implicit VR, no rescale.
    for (folder, voxel_type, first, last, range) in [
        (
            "dicom_ct_series",
            VoxelType::I16,
            "I10",
            "I280",
            (-1024.0, 782.0),
        ),
        (
            "dicom_mr_series",
            VoxelType::U16,
            "1-001.dcm",
            "1-120.dcm",
            (0.0, 1826.0),
        ),
    ] {
        let npy = tmp.join(format!("{folder}.npy"));
        let seen = pydicom_stack(&d.join(folder), &npy);
        let volume = load_volume(&d.join(folder), None).unwrap();
        let reference = volray::io::npy::read_npy(&npy).unwrap().data;
        assert_eq!(volume.data.voxel_type(), voxel_type, "{folder}");
        assert_eq!(volume.data.dims(), reference.dims(), "{folder}");
        let [nx, ny, nz] = reference.dims();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    assert_eq!(
                        volume.data.at(i, j, k),
                        reference.at(i, j, k),
                        "{folder} ({i}, {j}, {k})"
                    );
                }
            }
        }
        assert_eq!(volume.data.value_range(), Some(range), "{folder}");
        // pydicom's first and last files after the sort, the position and spacings.
        let words: Vec<&str> = seen.split_whitespace().collect();
        assert_eq!(words[words.len() - 2..], [first, last], "{folder}: {seen}");
        let numbers: Vec<f32> = seen
            .replace(['[', ']', ','], " ")
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        let (p, spacing, gap) = (
            Vec3::new(numbers[0], numbers[1], numbers[2]),
            [numbers[3], numbers[4]],
            numbers[5],
        );
        let placement = volume.placement.unwrap();
        // LPS to RAS: x and y negated.
        assert!(
            (placement.origin - Vec3::new(-p.x, -p.y, p.z)).length() < 1e-3,
            "{folder}: {} vs {p}",
            placement.origin
        );
        assert_eq!(
            volume.spacing,
            Some(Vec3::new(spacing[1], spacing[0], gap)),
            "{folder}"
        );
        // Axial slices, z superior: i to the patient's left (-x in RAS), j posterior (-y).
        assert!(
            placement.axes[0].x < 0.0 && placement.axes[1].y < 0.0 && placement.axes[2].z > 0.0
        );
        let slices = volume.details.iter().find(|(k, _)| k == "slices").unwrap();
        assert_eq!(slices.1, nz.to_string());
        assert!(
            volume.warnings.is_empty(),
            "{folder}: {:?}",
            volume.warnings
        );
    }
    std::fs::remove_dir_all(&tmp).unwrap();
}

#[test]
#[ignore = "needs ../shared and dcm2niix"]
fn a_dicom_series_and_its_dcm2niix_nifti_land_on_the_same_world_box() {
    let d = shared_data();
    let tmp = scratch("dcm2niix");
    for folder in ["dicom_ct_series", "dicom_mr_series"] {
        let status = std::process::Command::new("dcm2niix")
            .args(["-z", "n", "-f", folder, "-o"])
            .arg(&tmp)
            .arg(d.join(folder))
            .output()
            .expect("dcm2niix runs");
        assert!(
            status.status.success(),
            "{folder}: {}",
            String::from_utf8_lossy(&status.stderr)
        );
        let dicom = load_volume(&d.join(folder), None).unwrap();
        let nifti = load_volume(&tmp.join(format!("{folder}.nii")), None).unwrap();
        let (a, b) = (dicom.file_lattice().unwrap(), nifti.file_lattice().unwrap());
        let (ba, bb) = (a.bounds(), b.bounds());
        assert!(
            (ba.min - bb.min).length() < 1e-2 && (ba.max - bb.max).length() < 1e-2,
            "{folder}: DICOM box {ba:?}, NIfTI box {bb:?}"
        );
        // The same world point holds the same value, whichever way each file orders its axes.
        let [nx, ny, nz] = dicom.data.dims();
        let mut compared = 0;
        for k in (0..nz).step_by(3) {
            for j in (0..ny).step_by(37) {
                for i in (0..nx).step_by(29) {
                    let world = a.world_from_lattice(Vec3::new(i as f32, j as f32, k as f32));
                    let l = b.lattice_from_world(world).round();
                    let v = nifti.data.at(l.x as usize, l.y as usize, l.z as usize);
                    assert_eq!(dicom.data.at(i, j, k), v, "{folder} ({i}, {j}, {k}) -> {l}");
                    compared += 1;
                }
            }
        }
        assert!(compared > 1000, "{compared}");
    }
    std::fs::remove_dir_all(&tmp).unwrap();
}
