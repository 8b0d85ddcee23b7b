//! Scenes built in code that break an invariant of the renderer are refused with an error, not
//! rendered forever or read out of bounds.

mod common;

use common::{constant_volume, ortho_scene, slab};
use volray::color::Rgb;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::volume::{ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VoxelData};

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
fn a_scene_whose_volume_step_was_set_to_zero_is_refused_before_rendering() {
    let mut scene = ortho_scene(
        vec![constant_volume(slab(0.0, 1.0), Rgb::ONE, 1.0)],
        vec![],
        vec![],
        Rgb::ZERO,
        Rgb::ZERO,
    );
    scene.volumes[0].world_step = 0.0;
    let err = scene.validate().unwrap_err().to_string();
    assert!(err.contains("volume 0") && err.contains("step"), "{err}");
    // The render checks the same, so it returns at once instead of marching forever.
    let err = render(&scene, RenderOptions::default(), &|_, _| {}).unwrap_err();
    assert!(err.to_string().contains("step"), "{err}");
    scene.volumes[0].world_step = 1e-3;
    scene.volumes[0].termination = 0.0;
    assert!(
        scene
            .validate()
            .unwrap_err()
            .to_string()
            .contains("termination")
    );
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
