//! Helpers shared by the library's integration tests.
#![allow(dead_code)] // Each test file uses some of them.

use volray::color::Rgb;
use volray::math::{Aabb, Vec3};
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeShading, VoxelData,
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
    let mut v = Volume::new(lattice, data, tf, StepSize::World(STEP), 1.0);
    v.shading = VolumeShading::Emission;
    v
}

/// The slab `[-1, 1]^2 x [z0, z1]`.
pub fn slab(z0: f32, z1: f32) -> Aabb {
    Aabb::new(Vec3::new(-1.0, -1.0, z0), Vec3::new(1.0, 1.0, z1))
}
