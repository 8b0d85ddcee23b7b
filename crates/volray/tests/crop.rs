//! Cropping: each of VTK's six region modes against the same volume with the removed regions'
//! voxels set to a transparent value, the clip sphere against the same masking, a cut that
//! removes nothing, thread counts and the fast path, and scene-file errors.

mod common;
use common::{render_image, repo};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::Accel;
use volray::math::{Aabb, Vec3};
use volray::scene::Scene;
use volray::volume::{
    ClipSphere, ControlPoint, Crop, CropRegions, Grid, Lattice, StepSize, TransferFunction, Volume,
    VolumeMaterial, VolumeShading, VoxelData,
};

/// Lattice points per axis over `[-1, 1]^3`: a spacing of 1/64, so the crop planes at +-0.375
/// fall on voxels.
const N: usize = 129;

fn position(i: usize) -> f32 {
    -1.0 + 2.0 * i as f32 / (N - 1) as f32
}

/// A smooth field in `[0.45, 1]`, coloured by value, with the voxels where `keep` is false set
/// to 0, which the colormap makes transparent. Its colour is constant below 0.45 and its
/// attenuation falls to zero there, so the samples that blend kept voxels with removed ones
/// (the masking's own error, a band under a cell thick along each cut) add little.
fn volume(keep: impl Fn(Vec3) -> bool, material: VolumeMaterial) -> Volume {
    let mut data = Vec::with_capacity(N * N * N);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let p = Vec3::new(position(i), position(j), position(k));
                let v =
                    0.725 + 0.2 * (5.0 * p.x).sin() * (4.0 * p.y).cos() + 0.075 * (3.0 * p.z).sin();
                data.push(if keep(p) { v } else { 0.0 });
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::splat(-1.0), Vec3::ONE), [N; 3]).unwrap();
    let low = Rgb::new(0.9, 0.3, 0.1);
    let point = |value: f32, c: Rgb, attenuation: f32| ControlPoint {
        value,
        color: c,
        attenuation,
    };
    let tf = TransferFunction::new(vec![
        point(0.0, low, 0.0),
        point(0.45, low, 4.0),
        point(1.0, Rgb::new(0.2, 0.6, 1.0), 4.0),
    ])
    .unwrap();
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N; 3], data).unwrap()),
        tf,
        StepSize::Cells(0.25),
        1.0,
    )
    .unwrap()
    .with_material(material)
}

/// A 48x48 orthographic view of the nearly opaque cube from a corner, so that the kept
/// regions' outside shows.
fn view(volume: Volume) -> Scene {
    let camera =
        Camera::orthographic(Vec3::new(4.0, 3.0, 3.5), Vec3::ZERO, Vec3::Z, 3.6, 3.6).unwrap();
    Scene::builder(camera, 48, 48)
        .environment(Environment::Constant(Rgb::splat(0.05)))
        .volume(volume)
        .build()
        .unwrap()
}

/// Mean absolute difference per channel.
fn mean_error(a: &Image, b: &Image) -> f32 {
    let sum: f32 = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| ((*p - *q).abs()).element_sum())
        .sum();
    sum / (3 * a.pixels().len()) as f32
}

fn emission() -> VolumeMaterial {
    VolumeMaterial::new(VolumeShading::Emission)
}

const MODES: [CropRegions; 6] = [
    CropRegions::Subvolume,
    CropRegions::Inverted,
    CropRegions::Cross,
    CropRegions::InvertedCross,
    CropRegions::Fence,
    CropRegions::InvertedFence,
];

#[test]
fn every_crop_mode_matches_its_masked_data_and_no_other() {
    let crop = |regions| Crop::new(Vec3::splat(-0.375), Vec3::splat(0.375), regions).unwrap();
    let masked: Vec<Image> = MODES
        .iter()
        .map(|&m| {
            let c = crop(m);
            render_image(&view(volume(|p| c.keeps(p), emission())), 2, Accel::ALL)
        })
        .collect();
    for (i, &mode) in MODES.iter().enumerate() {
        let mut material = emission();
        material.set_crop(Some(crop(mode)));
        let scene = view(volume(|_| true, material));
        let cropped = render_image(&scene, 2, Accel::ALL);
        // Masking differs from cropping only in the cells that straddle a crop plane (their
        // samples blend kept voxels with the zeros).
        let own = mean_error(&cropped, &masked[i]);
        assert!(own < 0.007, "{}: {own} from its masked data", mode.name());
        for (j, other) in masked.iter().enumerate() {
            if j != i {
                let e = mean_error(&cropped, other);
                assert!(
                    e > 2.0 * own,
                    "{} is as close to {}'s mask ({e}) as to its own ({own})",
                    mode.name(),
                    MODES[j].name()
                );
            }
        }
        let reference = render_image(&scene, 1, Accel::REFERENCE);
        let worst = cropped
            .pixels()
            .iter()
            .zip(reference.pixels())
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f32::max);
        assert!(
            worst <= 1.0 / 255.0,
            "{}: fast and reference differ by {worst}",
            mode.name()
        );
        assert_eq!(
            render_image(&scene, 1, Accel::ALL),
            cropped,
            "{}: threads",
            mode.name()
        );
    }
}

#[test]
fn a_clip_sphere_cuts_away_its_inside_and_a_cut_outside_the_box_changes_nothing() {
    let sphere = ClipSphere::new(Vec3::new(1.0, 0.75, 1.0), 1.0).unwrap();
    let mut material = emission();
    material.set_clip_sphere(Some(sphere));
    let clipped = render_image(&view(volume(|_| true, material)), 2, Accel::ALL);
    let masked = render_image(
        &view(volume(|p| sphere.keeps(p), emission())),
        2,
        Accel::ALL,
    );
    let plain = render_image(&view(volume(|_| true, emission())), 2, Accel::ALL);
    let own = mean_error(&clipped, &masked);
    let cut = mean_error(&clipped, &plain);
    assert!(
        own < 0.007 && cut > 4.0 * own,
        "{own} from the mask, {cut} from the whole"
    );
    // A sphere and a crop box that hold the whole volume remove nothing: the same bytes.
    let mut material = emission();
    material.set_clip_sphere(Some(ClipSphere::new(Vec3::splat(9.0), 1.0).unwrap()));
    let subvolume = Crop::new(Vec3::splat(-2.0), Vec3::splat(2.0), CropRegions::Subvolume);
    material.set_crop(Some(subvolume.unwrap()));
    let uncut = render_image(&view(volume(|_| true, material)), 2, Accel::ALL);
    assert_eq!(uncut, plain);
}

#[test]
fn bad_crops_name_their_key() {
    let base = std::fs::read_to_string(repo().join("examples/head.toml")).unwrap();
    let cases = [
        (
            "crop = { min = [0.5, 0.0, 0.0], max = [0.0, 1.0, 1.0] }",
            "volume[0].crop",
            "above its max x",
        ),
        (
            "crop = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0], regions = \"box\" }",
            "volume[0].crop.regions",
            "unknown regions `box`",
        ),
        (
            "crop = { min = [0.0, 0.0], max = [1.0, 1.0, 1.0] }",
            "examples/head.toml:",
            "expected an array of length 3",
        ),
        (
            "clip_sphere = [0.0, 0.0, 0.0, -1.0]",
            "volume[0].clip_sphere",
            "r > 0",
        ),
        (
            "clip_sphere = [0.0, 0.0, 1.0e40, 1.0]",
            "volume[0].clip_sphere",
            "",
        ),
    ];
    for (line, key, message) in cases {
        let text = base.replace("shininess = 24", &format!("shininess = 24\n{line}"));
        let err = volray::io::scene_from_text(&repo().join("examples/head.toml"), &text)
            .err()
            .unwrap_or_else(|| panic!("`{line}` was accepted"))
            .to_string();
        assert!(
            err.contains(key) && err.contains(message),
            "`{line}`: {err}"
        );
    }
}
