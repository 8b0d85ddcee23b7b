//! Layer 5: files. Scene descriptions (parsed, then built into a [`Scene`](crate::scene::Scene)
//! with located errors), volume readers, colormap files and image writers. The only module that
//! touches the file system. Scene files need the `scene-files` feature, NRRD, NIfTI, NanoVDB
//! and PNG the `formats` feature (both on by default); raw voxels and PFM images are always
//! there.

pub mod atomic;
pub mod colormap;
#[cfg(feature = "dicom")]
pub mod dicom;
pub mod image_out;
pub mod memory;
#[cfg(feature = "formats")]
pub mod mesh;
#[cfg(feature = "formats")]
pub mod metaimage;
#[cfg(feature = "formats")]
pub mod nanovdb;
#[cfg(feature = "formats")]
pub mod nifti;
#[cfg(feature = "formats")]
pub mod npy;
#[cfg(feature = "formats")]
pub mod nrrd;
pub mod presets;
pub mod raw;
#[cfg(feature = "scene-files")]
pub mod scene_build;
#[cfg(feature = "scene-files")]
pub(crate) mod scene_file;
#[cfg(feature = "formats")]
pub(crate) mod stream;
pub(crate) mod text;
pub mod volume_file;
#[cfg(feature = "formats")]
pub mod vti;
#[cfg(feature = "formats")]
pub mod vtk_legacy;
pub mod window;
pub(crate) mod xml;

pub use atomic::write_atomically;
#[cfg(feature = "scene-files")]
pub use scene_build::{load_scene, scene_from_text, scene_from_text_with};
pub use volume_file::{LoadedVolume, RawLayout, ReadOptions, load_volume, read_volume};
