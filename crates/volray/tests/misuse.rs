//! Scenes built in code that break an invariant of the renderer are refused with an error, not
//! rendered forever or read out of bounds. (A zero step cannot reach a scene at all: the step is
//! set only by `Volume::new`, which refuses it.)

mod common;

use common::{constant_volume, ortho_scene, slab};
use volray::color::Rgb;
use volray::light::Light;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Integrator, PathSettings, Scene};
use volray::volume::{
    Albedo, ClipPlane, ControlPoint, DEFAULT_TERMINATION, Grid, Lattice, PhongParams,
    ScatterParams, ShadowMethod, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

fn grey() -> TransferFunction {
    TransferFunction::new(vec![ControlPoint {
        value: 0.0,
        color: Rgb::ONE,
        attenuation: 1.0,
    }])
    .unwrap()
}

fn unit_lattice() -> Lattice {
    Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap()
}

/// A valid ray-cast scene of one emission-only box.
fn one_box_scene() -> volray::scene::Scene {
    ortho_scene(
        vec![constant_volume(slab(0.0, 1.0), Rgb::ONE, 1.0)],
        vec![],
        vec![],
        Rgb::ZERO,
        Rgb::ZERO,
    )
}

fn bytes() -> VoxelData {
    VoxelData::U8(Grid::new([2, 2, 2], vec![100; 8]).unwrap())
}

#[test]
fn a_volume_with_a_zero_or_invalid_step_is_refused() {
    for step in [
        StepSize::World(0.0),
        StepSize::World(-1.0),
        StepSize::World(f32::NAN),
        StepSize::World(f32::INFINITY),
        StepSize::Cells(0.0),
        StepSize::Cells(f32::NAN),
    ] {
        let err = Volume::new(unit_lattice(), bytes(), grey(), step, 1.0).unwrap_err();
        assert!(err.to_string().contains("step"), "{step:?}: {err}");
    }
    let err = Volume::new(unit_lattice(), bytes(), grey(), StepSize::Cells(0.5), -1.0);
    assert!(err.unwrap_err().to_string().contains("density_scale"));
}

#[test]
fn material_setters_refuse_values_the_marchers_cannot_use_and_keep_the_material() {
    let mut scene = one_box_scene();
    let material = scene.volumes_mut()[0].material_mut();
    for termination in [0.0, -1.0, 1.5, f32::NAN] {
        let err = material.set_termination(termination).unwrap_err();
        assert!(err.to_string().contains("termination"), "{err}");
        assert_eq!(material.termination(), DEFAULT_TERMINATION);
    }
    for absorption in [Rgb::new(1.0, -0.5, 1.0), Rgb::splat(f32::INFINITY)] {
        let err = material.set_absorption(absorption).unwrap_err();
        assert!(err.to_string().contains("absorption"), "{err}");
        assert_eq!(material.absorption(), Rgb::ONE);
    }
    let bad_phong = PhongParams {
        shininess: 0.0,
        ..PhongParams::default()
    };
    assert!(material.set_phong(bad_phong).is_err());
    for g in [1.0, -1.0, f32::NAN] {
        let bad = ScatterParams {
            g,
            ..ScatterParams::default()
        };
        assert!(material.set_scatter(bad).is_err(), "g = {g}");
    }
    let bright = ScatterParams {
        albedo: Albedo::Constant(1.5),
        ..ScatterParams::default()
    };
    assert!(material.set_scatter(bright).is_err());
    for dims in [[1, 8, 8], [8, 8, 513]] {
        let err = material
            .set_shadows(ShadowMethod::Grid { dims })
            .unwrap_err();
        assert!(err.to_string().contains("light grid"), "{dims:?}: {err}");
    }
    assert!(ClipPlane::new(Vec3::ZERO, 1.0).is_err());
    assert!(ClipPlane::new(Vec3::Z, f32::NAN).is_err());
    assert_eq!(*material, VolumeMaterial::new(VolumeShading::Emission));
    assert!(scene.validate().is_ok());
}

#[test]
fn density_scale_setter_refuses_bad_values_and_keeps_the_volume() {
    let mut v = constant_volume(slab(0.0, 1.0), Rgb::ONE, 1.0);
    for bad in [-1.0, f32::NAN, f32::INFINITY] {
        assert!(v.set_density_scale(bad).is_err());
        assert_eq!(v.density_scale(), 1.0);
    }
    v.set_density_scale(2.0).unwrap();
    assert_eq!(v.density_scale(), 2.0);
}

#[test]
fn a_grid_with_one_voxel_on_an_axis_is_refused() {
    for dims in [[1, 1, 1], [1, 4, 4], [4, 1, 4], [4, 4, 1]] {
        let count = dims.iter().product();
        let err = Grid::new(dims, vec![0u8; count]).unwrap_err().to_string();
        assert!(err.contains("at least 2 voxels"), "{dims:?}: {err}");
    }
}

#[test]
fn data_of_other_dims_than_the_lattice_is_refused() {
    let data = VoxelData::U8(Grid::new([2, 2, 3], vec![0; 12]).unwrap());
    let err = Volume::new(unit_lattice(), data, grey(), StepSize::Cells(0.5), 1.0).unwrap_err();
    assert!(err.to_string().contains("lattice"), "{err}");
}

#[test]
fn the_integrator_and_the_volumes_shading_must_agree() {
    let mut scene = one_box_scene();
    assert!(!scene.is_path_traced() && scene.path_settings().is_none());
    // A scattering volume in a ray-cast scene.
    let shading = |scene: &mut Scene, s| scene.volumes_mut()[0].material_mut().set_shading(s);
    shading(&mut scene, VolumeShading::Scatter);
    let err = scene.validate().unwrap_err().to_string();
    assert!(
        err.contains("volume 0 scatters in a ray-cast scene"),
        "{err}"
    );
    // The path tracer with it is fine; with a ray-cast volume it is not.
    scene.set_integrator(Integrator::PathTrace(PathSettings::default()));
    assert!(scene.validate().is_ok());
    shading(&mut scene, VolumeShading::Emission);
    let err = scene.validate().unwrap_err().to_string();
    assert!(err.contains("volume 0 is ray cast"), "{err}");
    shading(&mut scene, VolumeShading::Scatter);
    scene.path_settings_mut().unwrap().spp = 0;
    assert!(scene.validate().unwrap_err().to_string().contains("spp"));
}

#[test]
fn more_render_threads_than_the_bound_are_refused_before_any_start() {
    let scene = one_box_scene();
    let options = RenderOptions {
        threads: 100_000,
        ..RenderOptions::default()
    };
    let err = render(&scene, options, &|_, _| {}).unwrap_err().to_string();
    assert!(err.contains("at most 1024"), "{err}");
}

#[test]
fn lights_the_shading_cannot_use_are_refused() {
    let camera = *one_box_scene().camera();
    let long = Light::Directional {
        direction: Vec3::new(0.0, 0.0, -2.0),
        color: Rgb::ONE,
    };
    let err = Scene::builder(camera, 4, 4)
        .light(long)
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("light 0: the direction"), "{err}");
    let nowhere = Light::Point {
        position: Vec3::splat(f32::NAN),
        color: Rgb::ONE,
    };
    assert!(Scene::builder(camera, 4, 4).light(nowhere).build().is_err());
    // Moved afterwards, checked when rendered.
    let mut scene = one_box_scene();
    let sun = Light::Directional {
        direction: -Vec3::Z,
        color: Rgb::ONE,
    };
    scene = Scene::builder(*scene.camera(), 4, 4)
        .volumes(scene.volumes().to_vec())
        .light(sun)
        .build()
        .unwrap();
    scene.lights_mut()[0] = long;
    assert!(render(&scene, RenderOptions::default(), &|_, _| {}).is_err());
}
