//! Scenes built in code that break an invariant of the renderer are refused with an error, not
//! rendered forever or read out of bounds. (A zero step cannot reach a scene at all: the step is
//! set only by `Volume::new`, which refuses it.)

mod common;

use common::{constant_volume, ortho_scene, slab};
use volray::color::Rgb;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Integrator, PathSettings};
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeShading, VoxelData,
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
fn a_scene_whose_volume_termination_was_set_out_of_range_is_refused_before_rendering() {
    let mut scene = one_box_scene();
    for termination in [0.0, -1.0, 1.5, f32::NAN] {
        scene.volumes[0].termination = termination;
        let err = scene.validate().unwrap_err().to_string();
        assert!(
            err.contains("volume 0") && err.contains("termination"),
            "{err}"
        );
        // The render checks the same before tracing a ray.
        let err = render(&scene, RenderOptions::default(), &|_, _| {}).unwrap_err();
        assert!(err.to_string().contains("termination"), "{err}");
    }
    scene.volumes[0].termination = 0.99;
    scene.volumes[0].absorption = Rgb::new(1.0, -0.5, 1.0);
    assert!(
        scene
            .validate()
            .unwrap_err()
            .to_string()
            .contains("absorption")
    );
    scene.volumes[0].absorption = Rgb::ONE;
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
    scene.volumes[0].shading = VolumeShading::Scatter;
    let err = scene.validate().unwrap_err().to_string();
    assert!(
        err.contains("volume 0 scatters in a ray-cast scene"),
        "{err}"
    );
    // The path tracer with it is fine; with a ray-cast volume it is not.
    scene.integrator = Integrator::PathTrace(PathSettings::default());
    assert!(scene.validate().is_ok());
    scene.volumes[0].shading = VolumeShading::Emission;
    let err = scene.validate().unwrap_err().to_string();
    assert!(err.contains("volume 0 is ray cast"), "{err}");
    scene.volumes[0].shading = VolumeShading::Scatter;
    scene.path_settings_mut().unwrap().spp = 0;
    assert!(scene.validate().unwrap_err().to_string().contains("spp"));
}
