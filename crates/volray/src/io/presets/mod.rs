//! Transfer functions users already have: 3D Slicer's volume-rendering presets and
//! ParaView's colour maps, shipped with volray (with their licenses in `presets/`) and named
//! in scenes as `slicer:NAME` and `paraview:NAME`.

#[cfg(feature = "formats")]
pub mod paraview;
pub mod slicer;
