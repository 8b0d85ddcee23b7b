//! Layer 2: sampled volumes, in five parts that do not know each other's insides: `data`
//! (storage [`VoxelData`], placement [`Lattice`], procedural volumes), `sample`
//! (reconstruction: [`sampler`] and the packet sampler), `accel` (macrocells, their walk, cell
//! occupancy), `classify` (transfer functions, their table, presets) and `medium` (shading and
//! scattering parameters, the phase function); the [`Volume`] object ties them together.

mod accel;
mod classify;
mod data;
mod medium;
mod names;
mod sample;
mod sampled;

pub(crate) use accel::bricks::RangeBricks;
pub(crate) use accel::intervals::{MacrocellIter, for_each_active_run};
pub(crate) use accel::macrocell::{MACROCELL_CELLS, MacrocellGrid};
pub(crate) use accel::occupancy::CellOccupancy;
pub(crate) use accel::tracking_grid::{TrackingGrid, TrackingScale};
pub use classify::gradient_opacity::GradientOpacity;
pub use classify::preintegrated::{PREINTEGRATED_SIZE, PreintegratedTable};
pub use classify::presets::{PRESET_NAMES, preset};
pub(crate) use classify::transfer::RescaledTransfer;
pub use classify::transfer::{ControlPoint, TransferError, TransferFunction};
pub(crate) use classify::transfer_table::TransferTable;
pub(crate) use data::grid::Narrow;
pub use data::grid::{Grid, Voxel, VoxelData, VoxelType};
pub use data::lattice::Lattice;
pub use data::split::{CellBox, KdSplit};
pub use data::stats::VolumeStats;
pub use data::storage::VoxelBuffer;
pub use data::transform::Transform;
pub use data::{hypertexture, procedural};
pub use medium::cut::{ClipSphere, Crop, CropRegions, CutSurface, KeptPieces};
pub use medium::iso_normal::IsoNormal;
pub use medium::material::{
    ClipPlane, DEFAULT_TERMINATION, IsoSurface, MAX_LIGHT_GRID_AXIS, VolumeMaterial,
};
pub use medium::mode::VolumeMode;
pub(crate) use medium::phase::HenyeyGreenstein;
pub(crate) use medium::reach::SampleReach;
pub use medium::shading::{Albedo, PhongParams, ScatterParams, ShadowMethod, VolumeShading};
pub(crate) use sample::cell_sampler::{CellPacket, CellSampler, LANES};
pub use sample::sampler;
pub use sample::sampler::Filter;
#[cfg(feature = "scene-files")]
pub(crate) use sampled::ghost_layers_for;
pub use sampled::{MAX_SAMPLES_PER_RAY, StepSize, Volume, default_light_grid};
