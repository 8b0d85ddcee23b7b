//! What an application does with volray, through the public interface alone: build a scene in
//! code, render it (whole, or into its own buffer with a cancellation flag), read a volume file
//! and a scene file, write images. Only `volray::...` paths a user would import appear here.

mod common;
use common::scratch;

use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::LightGridCache;
use volray::io::image_out::{read_pfm, write_image};
use volray::io::{load_scene, load_volume};
use volray::light::Light;
use volray::math::{Aabb, Vec3};
use volray::render::{Cancel, RenderOptions, render, render_into};
use volray::scene::Scene;
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData, preset,
};

fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A lit sphere-shaped density in a unit box, seen from the front.
fn scene_in_code() -> Scene {
    let n = 24;
    let c = (n as f32 - 1.0) / 2.0;
    let voxels: Vec<u8> = (0..n * n * n)
        .map(|i| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            let r =
                ((x as f32 - c).powi(2) + (y as f32 - c).powi(2) + (z as f32 - c).powi(2)).sqrt();
            (255.0 * (1.0 - r / c).clamp(0.0, 1.0)) as u8
        })
        .collect();
    let data = VoxelData::U8(Grid::new([n, n, n], voxels).unwrap());
    let bounds = Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5));
    let lattice = Lattice::new(bounds, [n, n, n]).unwrap();
    let point = |value, attenuation| ControlPoint {
        value,
        color: Rgb::new(1.0, 0.6, 0.3),
        attenuation,
    };
    let tf = TransferFunction::new(vec![point(0.0, 0.0), point(255.0, 8.0)]).unwrap();
    let volume = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0)
        .unwrap()
        .with_material(VolumeMaterial::new(VolumeShading::Phong));
    let camera =
        Camera::perspective(Vec3::new(0.0, -2.5, 0.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0).unwrap();
    Scene::builder(camera, 32, 32)
        .background(Rgb::new(0.1, 0.1, 0.2))
        .environment(Environment::Constant(Rgb::ZERO))
        .light(Light::Directional {
            direction: Vec3::new(0.3, 1.0, -0.5).normalize(),
            color: Rgb::ONE,
        })
        .volume(volume)
        .max_depth(0)
        .build()
        .unwrap()
}

#[test]
fn a_scene_built_in_code_renders_the_same_into_a_reused_buffer() {
    let scene = scene_in_code();
    let (image, stats) = render(&scene, RenderOptions::default(), &|_, _| {}).unwrap();
    assert!(stats.rays.volume_samples > 0);
    let centre = image.get(16, 16);
    let corner = image.get(0, 0);
    assert_eq!(
        corner,
        Rgb::new(0.1, 0.1, 0.2),
        "the background around the volume"
    );
    assert_ne!(centre, corner, "the volume in the middle");

    let mut buffer = Image::new(32, 32);
    let mut cache = LightGridCache::new();
    let cancel = Cancel::new();
    let again = render_into(
        &scene,
        RenderOptions::default(),
        &mut cache,
        &mut buffer,
        &|_, _| {},
        &mut |_, _| Ok(()),
        &cancel,
    )
    .unwrap();
    assert_eq!(buffer.pixels(), image.pixels());
    assert_eq!(again, stats);
}

#[test]
fn files_in_and_images_out() {
    let volume = load_volume(&repo().join("examples/data/hydrogen.nrrd"), None).unwrap();
    assert_eq!(volume.data.dims(), [64, 64, 64]);
    let mut scene = load_scene(&repo().join("examples/hydrogen.toml"))
        .unwrap()
        .scene;
    scene.set_size(16, 16).unwrap();
    let (image, _) = render(&scene, RenderOptions::default(), &|_, _| {}).unwrap();
    let dir = scratch("api");
    let pfm = dir.join("hydrogen.pfm");
    write_image(&pfm, &image, false).unwrap();
    write_image(&dir.join("hydrogen.png"), &image, true).unwrap();
    assert_eq!(read_pfm(&pfm).unwrap().pixels(), image.pixels());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_values_built_in_code_are_errors_not_panics() {
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
    let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0; 8]).unwrap());
    let tf = preset("ct-bone", (0.0, 1.0)).unwrap();
    assert!(Volume::new(lattice, data, tf, StepSize::World(0.0), 1.0).is_err());
    assert!(Grid::new([1, 4, 4], vec![0u8; 16]).is_err());
    let mut scene = scene_in_code();
    assert!(scene.set_size(0, 16).is_err());
    assert_eq!((scene.width(), scene.height()), (32, 32));
    // A scattering volume in a ray-cast scene: refused when rendered.
    scene.volumes_mut()[0]
        .material_mut()
        .set_shading(VolumeShading::Scatter);
    assert!(render(&scene, RenderOptions::default(), &|_, _| {}).is_err());
}
