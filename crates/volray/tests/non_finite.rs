//! Non-finite voxels and numbers that overflow: a path-traced medium treats NaN and infinite
//! samples as no medium (it used to track them forever), ray casting treats them as
//! transparent in the fast and the reference path alike, and an extinction that overflows to
//! infinity is refused when the volume is built.

mod common;
use common::scratch;

use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::io::load_scene;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Integrator, PathSettings, Scene};
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

const N: usize = 6;

/// A scattering medium in the unit cube with `voxels`, grey, attenuation 4 at value 1.
fn medium(voxels: Vec<f32>) -> Volume {
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N, N, N]).unwrap();
    let point = |value, attenuation| ControlPoint {
        value,
        color: Rgb::ONE,
        attenuation,
    };
    let tf = TransferFunction::new(vec![point(0.0, 0.0), point(1.0, 4.0)]).unwrap();
    let data = VoxelData::F32(Grid::new([N, N, N], voxels).unwrap());
    Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0)
        .unwrap()
        .with_material(VolumeMaterial::new(VolumeShading::Scatter))
}

/// An orthographic view of the unit cube from -y, z up.
fn side_view() -> Camera {
    Camera::orthographic(
        Vec3::new(0.5, -3.0, 0.5),
        Vec3::splat(0.5),
        Vec3::Z,
        1.2,
        1.0,
    )
    .unwrap()
}

/// `volume` path traced at 8x8, 2 paths per pixel, under a constant environment `sky`.
fn path_traced(volume: Volume, sky: Rgb) -> volray::image::Image {
    let camera = side_view();
    let settings = PathSettings {
        spp: 2,
        ..PathSettings::default()
    };
    let scene = Scene::builder(camera, 8, 8)
        .environment(Environment::Constant(sky))
        .volume(volume)
        .integrator(Integrator::PathTrace(settings))
        .build()
        .unwrap();
    render(&scene, RenderOptions::default(), &|_, _| {})
        .unwrap()
        .0
}

#[test]
fn a_medium_of_nan_voxels_is_no_medium() {
    let sky = Rgb::new(0.2, 0.4, 0.8);
    let image = path_traced(medium(vec![f32::NAN; N * N * N]), sky);
    assert!(image.pixels().iter().all(|&p| p == sky));
}

#[test]
fn nan_and_infinite_voxels_inside_a_medium_leave_finite_pixels() {
    // The lower half NaN and infinite voxels in turn, the upper half dense.
    let voxels = (0..N * N * N)
        .map(|i| match (i / (N * N) < N / 2, i % 2) {
            (true, 0) => f32::NAN,
            (true, _) => f32::INFINITY,
            (false, _) => 1.0,
        })
        .collect();
    let sky = Rgb::ONE;
    let image = path_traced(medium(voxels), sky);
    assert!(image.pixels().iter().all(|p| p.is_finite()));
    // The dense half still scatters and absorbs.
    assert!(image.pixels().iter().any(|&p| p != sky));
}

/// A procedural scattering volume whose density overflows to `inf - inf = NaN` everywhere.
const OVERFLOWING: &str = r#"
[image]
width = 8
height = 8

[camera]
kind = "perspective"
eye = [0.0, -3.4, 0.0]
lookat = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]

[[light]]
kind = "directional"
direction = [0.8, 0.3, -0.5]

[path]
spp = 1

[[volume]]
density = "1e38 * 1e38 - 1e38 * 1e38"
resolution = [8, 8, 8]
center = [0.0, 0.0, 0.0]
size = 2.0
colormap = "grey"
shading = "scatter"
"#;

#[test]
fn an_expression_that_overflows_to_nan_renders_as_no_medium() {
    let dir = scratch("non-finite");
    std::fs::write(dir.join("nan.toml"), OVERFLOWING).unwrap();
    let scene = load_scene(&dir.join("nan.toml")).unwrap().scene;
    std::fs::remove_dir_all(&dir).unwrap();
    let (image, stats) = render(&scene, RenderOptions::default(), &|_, _| {}).unwrap();
    assert!(image.pixels().iter().all(|p| p.is_finite()));
    assert_eq!(stats.rays.real_collisions, 0, "nothing to collide with");
}

#[test]
fn an_extinction_that_overflows_is_refused() {
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
    let data = VoxelData::U8(Grid::new([2, 2, 2], vec![1; 8]).unwrap());
    let huge = TransferFunction::new(vec![ControlPoint {
        value: 0.0,
        color: Rgb::ONE,
        attenuation: 3e38,
    }])
    .unwrap();
    let step = StepSize::Cells(0.5);
    let err = Volume::new(lattice, data.clone(), huge.clone(), step, 10.0).unwrap_err();
    assert!(err.to_string().contains("overflows"), "{err}");
    let mut v = Volume::new(lattice, data, huge.clone(), step, 1.0).unwrap();
    assert!(v.set_density_scale(10.0).is_err());
    assert_eq!(v.density_scale(), 1.0);
    v.set_density_scale(0.5).unwrap();
    let bigger = TransferFunction::new(vec![ControlPoint {
        value: 0.0,
        color: Rgb::ONE,
        attenuation: f32::MAX,
    }])
    .unwrap();
    v.set_density_scale(1.0).unwrap();
    v.set_transfer(bigger).unwrap();
    assert!(v.set_density_scale(2.0).is_err());
    assert_eq!(v.transfer().lookup(0.0).1, f32::MAX);
}

#[test]
fn ray_casting_treats_non_finite_samples_as_transparent_in_both_paths() {
    use volray::integrator::Accel;
    use volray::light::Light;
    // NaN and infinite voxels in the lower third; a ramp above them.
    let voxels: Vec<f32> = (0..N * N * N)
        .map(|i| match (i / (N * N), i % 2) {
            (z, 0) if z < 2 => f32::NAN,
            (z, _) if z < 2 => f32::INFINITY,
            (z, _) => z as f32 / N as f32,
        })
        .collect();
    let camera = side_view();
    let light = Light::Directional {
        direction: Vec3::new(0.0, 1.0, 0.0),
        color: Rgb::ONE,
    };
    for shading in [
        VolumeShading::Emission,
        VolumeShading::Lambert,
        VolumeShading::Phong,
        VolumeShading::PhongShadowed,
    ] {
        let volume = medium(voxels.clone()).with_material(VolumeMaterial::new(shading));
        let scene = Scene::builder(camera, 12, 12)
            .volume(volume)
            .light(light)
            .build()
            .unwrap();
        let image =
            |accel| render(&scene, RenderOptions { threads: 1, accel }, &|_, _| {}).unwrap();
        let ((fast, fast_stats), (reference, reference_stats)) =
            (image(Accel::default()), image(Accel::REFERENCE));
        assert_eq!(fast_stats.non_finite_pixels, 0, "{shading:?}");
        assert_eq!(reference_stats.non_finite_pixels, 0, "{shading:?}");
        let bottom = |img: &volray::image::Image| img.get(6, 11);
        let top = |img: &volray::image::Image| img.get(6, 1);
        // The rows that see only the non-finite voxels show nothing; the ramp shows.
        assert_eq!(
            (bottom(&fast), bottom(&reference)),
            (Rgb::ZERO, Rgb::ZERO),
            "{shading:?}"
        );
        assert!(
            top(&fast).max_element() > 0.05,
            "{shading:?}: {}",
            top(&fast)
        );
        for (a, b) in fast.pixels().iter().zip(reference.pixels()) {
            assert!(
                (*a - *b).abs().max_element() < 1.0 / 255.0,
                "{shading:?}: {a} vs {b}"
            );
        }
    }
}
