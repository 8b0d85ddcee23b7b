//! Reconstruction: the reference trilinear value and gradient at a point ([`sampler`]), and the
//! same in packets of 8 with the cell located once ([`cell_sampler`]), with the AVX2 voxel
//! fetches of the narrow types (`narrow_fetch`).

pub(super) mod cell_sampler;
mod narrow_fetch;
pub mod sampler;
