//! Transfer functions users already have: 3D Slicer's volume-rendering presets and
//! ParaView's colour maps, shipped with volray (with their licenses in `presets/`) and named
//! in scenes as `slicer:NAME` and `paraview:NAME`.

#[cfg(feature = "formats")]
pub mod paraview;
pub mod slicer;

/// Every name a `colormap` key may give besides a file: volray's presets, then `slicer:NAME`
/// and `paraview:NAME` for the shipped tables, for front ends that list or check them.
///
/// ```
/// let names = volray::io::presets::names();
/// assert!(names.iter().any(|n| n == "ct-bone-hu"));
/// assert!(names.iter().any(|n| n.starts_with("slicer:")));
/// ```
#[cfg(feature = "formats")]
#[must_use]
pub fn names() -> Vec<String> {
    let mut names: Vec<String> = crate::volume::PRESET_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let (slicer, _) = slicer::shipped_presets();
    names.extend(slicer.into_iter().map(|p| format!("slicer:{}", p.name)));
    let (paraview, _) = paraview::shipped_color_maps();
    names.extend(paraview.into_iter().map(|m| format!("paraview:{}", m.name)));
    names
}
