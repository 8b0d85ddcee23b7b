//! Layer 2: sampled volumes. Storage ([`VoxelData`]), the lattice placement ([`Lattice`]),
//! reconstruction ([`sampler`]), transfer functions ([`TransferFunction`]) and the volume object
//! that ties them together ([`Volume`]) are separate types.

mod cell_sampler;
mod grid;
pub mod hypertexture;
mod intervals;
mod lattice;
mod macrocell;
mod narrow_fetch;
mod occupancy;
mod phase;
mod presets;
pub mod procedural;
mod sampled;
pub mod sampler;
mod shading;
mod stats;
mod transfer;
mod transfer_table;

pub(crate) use cell_sampler::{CellPacket, CellSampler, LANES};
pub(crate) use grid::Narrow;
pub use grid::{Grid, Voxel, VoxelData, VoxelType};
pub use intervals::{MacrocellIter, MacrocellSpan, for_each_active_run};
pub use lattice::Lattice;
pub use macrocell::{MACROCELL_CELLS, MacrocellGrid};
pub(crate) use occupancy::CellOccupancy;
pub use phase::HenyeyGreenstein;
pub use presets::{PRESET_NAMES, preset};
pub use sampled::{ClipPlane, DEFAULT_TERMINATION, StepSize, Volume, default_light_grid};
pub use shading::{Albedo, PhongParams, ScatterParams, ShadowMethod, VolumeShading};
pub use stats::VolumeStats;
pub use transfer::{ControlPoint, RescaledTransfer, TransferFunction};
pub use transfer_table::{TABLE_SIZE, TransferTable};
