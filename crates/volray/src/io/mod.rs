//! Layer 5: files. Scene descriptions (parsed, then built into a [`Scene`](crate::scene::Scene)
//! with located errors), volume readers, colormap files and image writers. The only module that
//! touches the file system.

mod atomic;
pub mod colormap;
pub mod image_out;
pub mod memory;
pub mod nanovdb;
pub mod nifti;
pub mod nrrd;
pub mod raw;
pub mod scene_build;
pub mod scene_file;
pub mod volume_file;

pub use atomic::write_atomically;
pub use scene_build::load_scene;
pub use volume_file::{LoadedVolume, RawLayout, load_volume};
