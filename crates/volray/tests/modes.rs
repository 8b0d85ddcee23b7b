//! The projection modes (maximum, minimum and mean intensity): closed forms along axis-aligned
//! rays, the opacity rule against compositing, skipping by value range that changes nothing,
//! the fast path against the reference path, thread counts, and scene-file errors.

mod common;
use common::repo;
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::Accel;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, RenderStats, render};
use volray::scene::Scene;
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeMode,
    VolumeShading, VoxelData,
};

const N: usize = 65;

/// The unit cube holding `v = 0.25 x + 0.5 sin(pi z)` on an N^3 lattice, with a grey ramp
/// colormap (colour = value) of attenuation `mu` everywhere, in `mode`.
fn field(mode: VolumeMode, mu: f32) -> Volume {
    let mut data = Vec::with_capacity(N * N * N);
    let at = |i: usize| i as f32 / (N - 1) as f32;
    for k in 0..N {
        for _j in 0..N {
            for i in 0..N {
                data.push(0.25 * at(i) + 0.5 * (std::f32::consts::PI * at(k)).sin());
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N, N, N]).unwrap();
    let point = |value: f32| ControlPoint {
        value,
        color: Rgb::splat(value),
        attenuation: mu,
    };
    let tf = TransferFunction::new(vec![point(0.0), point(1.0)]).unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Emission);
    material.set_mode(mode);
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N, N, N], data).unwrap()),
        tf,
        StepSize::World(1.0 / 512.0),
        1.0,
    )
    .unwrap()
    .with_material(material)
}

/// A 16x16 orthographic view straight down -z onto the unit cube.
fn view(volume: Volume) -> Scene {
    let camera = Camera::orthographic(
        Vec3::new(0.5, 0.5, 5.0),
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::Y,
        1.0,
        1.0,
    )
    .unwrap();
    Scene::builder(camera, 16, 16)
        .environment(Environment::Constant(Rgb::ZERO))
        .volume(volume)
        .build()
        .unwrap()
}

fn render_with(scene: &Scene, threads: usize, accel: Accel) -> (Image, RenderStats) {
    render(scene, RenderOptions { threads, accel }, &|_, _| {}).unwrap()
}

#[test]
fn projections_of_a_known_field_equal_their_closed_forms() {
    // With an attenuation this large every ray through the cube is opaque, so each pixel is
    // the colour (here the value) of its projection: along z at column x,
    // max = 0.25 x + 0.5, min = 0.25 x (at the faces), mean = 0.25 x + 0.5 * 2 / pi.
    for (mode, offset) in [
        (VolumeMode::Mip, 0.5),
        (VolumeMode::Minip, 0.0),
        (VolumeMode::Average, 1.0 / std::f32::consts::PI),
    ] {
        let scene = view(field(mode, 1e4));
        for accel in [Accel::REFERENCE, Accel::ALL] {
            let (image, _) = render_with(&scene, 2, accel);
            for y in 0..16 {
                for x in 0..16 {
                    let px = (x as f32 + 0.5) / 16.0;
                    let want = 0.25 * px + offset;
                    let got = image.get(x, y);
                    assert!(
                        (got.x - want).abs() < 3e-3 && got.x == got.z,
                        "{mode:?} {accel:?} pixel ({x}, {y}): {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_projected_layer_has_the_opacity_of_a_chord_full_of_its_value() {
    // A constant volume looks the same projected as composited with emission shading:
    // c (1 - exp(-mu L)) over a black background.
    let constant = |mode: VolumeMode| {
        let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [4, 4, 4]).unwrap();
        let tf = TransferFunction::new(vec![ControlPoint {
            value: 0.7,
            color: Rgb::new(0.9, 0.5, 0.2),
            attenuation: 1.5,
        }])
        .unwrap();
        let mut material = VolumeMaterial::new(VolumeShading::Emission);
        material.set_mode(mode);
        let data = VoxelData::F32(Grid::new([4, 4, 4], vec![0.7; 64]).unwrap());
        Volume::new(lattice, data, tf, StepSize::World(1.0 / 1024.0), 1.0)
            .unwrap()
            .with_material(material)
    };
    let composite = render_with(&view(constant(VolumeMode::Composite)), 1, Accel::ALL).0;
    let want = Rgb::new(0.9, 0.5, 0.2) * (1.0 - (-1.5f32).exp());
    for mode in [VolumeMode::Mip, VolumeMode::Minip, VolumeMode::Average] {
        let projected = render_with(&view(constant(mode)), 1, Accel::ALL).0;
        for (p, c) in projected.pixels().iter().zip(composite.pixels()) {
            assert!(
                (*p - want).abs().max_element() < 1e-5,
                "{mode:?}: {p} vs {want}"
            );
            assert!(
                (*p - *c).abs().max_element() < 2e-3,
                "{mode:?}: {p} vs composite {c}"
            );
        }
    }
}

/// Fails with how many pixels differ, and by how much, unless `a` and `b` are the same image.
fn assert_same(a: &Image, b: &Image, what: &str) {
    let differ: Vec<f32> = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .filter(|(p, q)| p != q)
        .map(|(p, q)| (*p - *q).abs().max_element())
        .collect();
    let worst = differ.iter().copied().fold(0.0, f32::max);
    assert!(
        differ.is_empty(),
        "{what}: {} pixels differ, by up to {worst}",
        differ.len()
    );
}

/// The shipped CT head in `mode` with `colormap`, at 96x96, without its floor (whose shadow
/// rays would compare the shadow path too).
fn head(mode: &str, colormap: &str) -> Scene {
    let text = std::fs::read_to_string(repo().join("examples/head.toml")).unwrap();
    let (floor, volume) = (
        text.find("[[object]]").unwrap(),
        text.find("[[volume]]").unwrap(),
    );
    let text = format!("{}{}", &text[..floor], &text[volume..])
        .replace(
            "shading = \"phong-shadowed\"",
            &format!("shading = \"emission\"\nmode = \"{mode}\""),
        )
        .replace(
            "colormap = \"ct-skin-bone\"",
            &format!("colormap = \"{colormap}\""),
        );
    let path = repo().join("examples/head-mode.toml");
    let mut scene = volray::io::scene_from_text(&path, &text).unwrap().scene;
    scene.set_size(96, 96).unwrap();
    scene
}

#[test]
fn range_skipping_changes_nothing_and_the_fast_path_matches_the_reference() {
    // `grey` sees every value; `ct-bone` only bone, so a maximum below it is skipped too.
    let cases = [
        ("mip", "grey"),
        ("minip", "grey"),
        ("average", "grey"),
        ("mip", "ct-bone"),
    ];
    let mut mip_bright = 0;
    for (mode, colormap) in cases {
        let scene = head(mode, colormap);
        let (all, fast) = render_with(&scene, 2, Accel::ALL);
        let unskipped = Accel {
            empty_space_skipping: false,
            ..Accel::ALL
        };
        let (plain, plain_stats) = render_with(&scene, 2, unskipped);
        assert_same(&all, &plain, &format!("{mode} {colormap}: skipping"));
        let reference_skipping = Accel {
            fast_sampling: false,
            ..Accel::ALL
        };
        let (reference, _) = render_with(&scene, 1, Accel::REFERENCE);
        assert_same(
            &render_with(&scene, 1, reference_skipping).0,
            &reference,
            &format!("{mode} {colormap}: skipping with the reference kernels"),
        );
        if colormap == "ct-bone" {
            // Below the window nothing can show: most of the head is skipped.
            assert!(
                2 * fast.rays.volume_samples < plain_stats.rays.volume_samples,
                "{mode} {colormap}: {} samples with skipping, {} without",
                fast.rays.volume_samples,
                plain_stats.rays.volume_samples
            );
        } else if mode == "mip" {
            // Macrocells below the running maximum are skipped (this small head has few
            // macrocells along a ray; `volray bench` shows the saving on larger data).
            assert!(
                fast.rays.volume_samples < plain_stats.rays.volume_samples,
                "{mode}: {} samples with skipping, {} without",
                fast.rays.volume_samples,
                plain_stats.rays.volume_samples
            );
        }
        let worst = all
            .pixels()
            .iter()
            .zip(reference.pixels())
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f32::max);
        assert!(
            worst <= 1.0 / 255.0,
            "{mode}: fast and reference differ by {worst}"
        );
        // Most rays through the head also cross air, whose minimum the colormap makes
        // transparent: the minimum projection shows little but the background, the others
        // the head.
        let bright = all.pixels().iter().filter(|c| c.x > 0.15).count();
        if mode == "minip" {
            assert!(bright * 10 < mip_bright, "{mode}: {bright} bright pixels");
        } else {
            assert!(bright > 500, "{mode} {colormap}: a blank image");
        }
        if mode == "mip" {
            mip_bright = mip_bright.max(bright);
        }
        assert_eq!(
            render_with(&scene, 1, Accel::ALL).0,
            all,
            "{mode}: thread counts differ"
        );
    }
}

#[test]
fn bad_modes_name_their_key() {
    let base = std::fs::read_to_string(repo().join("examples/head.toml")).unwrap();
    let path = repo().join("examples/bad-mode.toml");
    for (replace, expect) in [
        (
            "mode = \"maximum\"",
            "volume[0].mode: unknown mode `maximum` (use composite, mip, minip, average, isosurface)",
        ),
        ("mode = \"mip\"\nshading = \"scatter\"", "volume[0].mode"),
    ] {
        let text = base.replace("shading = \"phong-shadowed\"", replace);
        let err = volray::io::scene_from_text(&path, &text)
            .unwrap_err()
            .to_string();
        assert!(err.contains(expect), "{err}");
    }
}
