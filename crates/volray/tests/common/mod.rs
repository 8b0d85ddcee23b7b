//! Helpers shared by the library's integration tests.
#![allow(dead_code)] // Each test file uses some of them.

use std::path::{Path, PathBuf};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::Accel;
use volray::light::Light;
use volray::material::Material;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Object, Scene};
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

/// The marching step of the closed-form tests: fine enough that sums approach integrals.
pub const STEP: f32 = 1.0 / 1024.0;

/// An emission-only constant box of colour `c` and attenuation `mu` spanning `bounds`.
pub fn constant_volume(bounds: Aabb, c: Rgb, mu: f32) -> Volume {
    let lattice = Lattice::new(bounds, [4, 4, 4]).unwrap();
    let data = VoxelData::F32(Grid::new([4, 4, 4], vec![1.0; 64]).unwrap());
    let tf = TransferFunction::new(vec![ControlPoint {
        value: 1.0,
        color: c,
        attenuation: mu,
    }])
    .unwrap();
    Volume::new(lattice, data, tf, StepSize::World(STEP), 1.0)
        .unwrap()
        .with_material(VolumeMaterial::new(VolumeShading::Emission))
}

/// The slab `[-1, 1]^2 x [z0, z1]`.
pub fn slab(z0: f32, z1: f32) -> Aabb {
    Aabb::new(Vec3::new(-1.0, -1.0, z0), Vec3::new(1.0, 1.0, z1))
}

/// A 4x4 orthographic view straight down -z from z = 10 onto `volumes` and `objects` (one
/// lambert material of diffuse `(0.5, 0.6, 0.7)`), validated.
pub fn ortho_scene(
    volumes: Vec<Volume>,
    objects: Vec<Object>,
    lights: Vec<Light>,
    background: Rgb,
    ambient: Rgb,
) -> Scene {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y, 0.5, 1.0).unwrap();
    Scene::builder(camera, 4, 4)
        .background(background)
        .environment(Environment::Constant(Rgb::ZERO))
        .ambient(ambient)
        .lights(lights)
        .material(Material::lambert(Rgb::new(0.5, 0.6, 0.7)))
        .objects(objects)
        .volumes(volumes)
        .max_depth(0)
        .build()
        .unwrap()
}

/// The image of `scene` rendered with `threads` and `accel` (no progress reports).
pub fn render_image(scene: &Scene, threads: usize, accel: Accel) -> Image {
    render(scene, RenderOptions { threads, accel }, &|_, _| {})
        .unwrap()
        .0
}

/// Largest per-channel difference of two images of the same size.
pub fn max_difference(a: &Image, b: &Image) -> f32 {
    a.pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max)
}

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `../shared/data` beside the checkout. The tests that read it are `#[ignore = "needs
/// ../shared"]`, so a plain `cargo test` lists them as ignored; run where the folder is (CI
/// has it), they fail with this message if it is missing.
pub fn shared_data() -> PathBuf {
    let p = repo().join("../shared/data");
    assert!(
        p.is_dir(),
        "{} is missing: this test needs the project's shared datasets beside the checkout",
        p.display()
    );
    p
}

/// A fresh empty folder for one test, under cargo's temporary folder for tests in `target/`,
/// named by the test binary and `name`: the next run of the same test empties it, so runs do
/// not pile up folders in the system's temporary folder (and a failed run's files stay there
/// to look at).
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("volray-{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
