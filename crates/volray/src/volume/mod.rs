//! Layer 2: sampled volumes. Storage ([`VoxelData`]), the lattice placement ([`Lattice`]),
//! reconstruction ([`sampler`]), transfer functions ([`TransferFunction`]) and the volume object
//! that ties them together ([`Volume`]) are separate types.

mod grid;
mod lattice;
mod presets;
mod sampled;
pub mod sampler;
mod shading;
mod stats;
mod transfer;

pub use grid::{Grid, Voxel, VoxelData, VoxelType};
pub use lattice::Lattice;
pub use presets::{PRESET_NAMES, preset};
pub use sampled::{ClipPlane, StepSize, Volume};
pub use shading::{PhongParams, VolumeShading};
pub use stats::VolumeStats;
pub use transfer::{ControlPoint, RescaledTransfer, TransferFunction};
