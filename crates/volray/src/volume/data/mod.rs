//! Volume data: voxels in their native type ([`VoxelData`], [`Grid`]), the lattice's placement
//! in the world ([`Lattice`]), statistics for `info`, and data made rather than read (analytic
//! test volumes, hypertextures).

pub(super) mod grid;
pub mod hypertexture;
pub(super) mod lattice;
pub mod procedural;
pub(super) mod split;
pub(super) mod stats;
pub(super) mod storage;
pub(super) mod transform;
