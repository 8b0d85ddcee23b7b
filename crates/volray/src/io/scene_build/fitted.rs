//! Classifications spread over a volume's value range, kept as recipes so that a brick's can
//! be spread again over the whole volume's range without reading its voxels again.

use crate::error::{Error, Result};
use crate::volume::{TransferFunction, preset};

/// The attenuation per world unit at the top of the default opacity ramp of a ParaView colour
/// map, as the `grey` preset's.
#[cfg(feature = "formats")]
const DEFAULT_OPACITY: f32 = 4.0;

/// A transfer function spread over the data's value range, as a scene's colormap asks: a
/// named preset, or a ParaView colour map without `range`. A brick's build spreads it over
/// the brick's values; [`LoadedScene::classify_over`](super::LoadedScene::classify_over)
/// spreads it again over the whole volume's.
///
/// ```
/// use volray::io::scene_build::FittedTransfer;
///
/// let grey = FittedTransfer::Preset("grey".into());
/// let (narrow, wide) = (grey.over((0.0, 1.0))?, grey.over((0.0, 100.0))?);
/// assert!(narrow.lookup(1.0).1 > 0.0);
/// assert_eq!(narrow.lookup(1.0), wide.lookup(100.0));
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum FittedTransfer {
    /// A preset of [`PRESET_NAMES`](crate::volume::PRESET_NAMES).
    Preset(String),
    /// A ParaView colour map of that name with its opacity ramp, `(value, attenuation per
    /// world unit)` points; `None` ramps from 0 at the range's low end to 4 at its high end,
    /// as the `grey` preset does.
    ParaView {
        /// The map's name in ParaView's `ColorMaps.json`.
        name: String,
        /// The opacity ramp given, if any.
        opacity: Option<Vec<(f32, f32)>>,
    },
}

impl FittedTransfer {
    /// The transfer function spread over `range` (low below high, both finite).
    pub fn over(&self, range: (f32, f32)) -> Result<TransferFunction> {
        match self {
            FittedTransfer::Preset(name) => preset(name, range).ok_or_else(|| {
                Error::Invalid(format!(
                    "the preset `{name}` cannot span the value range {} .. {}",
                    range.0, range.1
                ))
            }),
            FittedTransfer::ParaView { name, opacity } => paraview(name, opacity.as_deref(), range),
        }
    }
}

#[cfg(feature = "formats")]
fn paraview(
    name: &str,
    opacity: Option<&[(f32, f32)]>,
    range: (f32, f32),
) -> Result<TransferFunction> {
    let map = crate::io::presets::paraview::find_color_map(name).ok_or_else(|| {
        Error::Invalid(format!(
            "no ParaView colour map `{name}` (the names are those of ParaView's \
             ColorMaps.json, e.g. \"Cool to Warm\", \"Viridis\", \"Jet\")"
        ))
    })?;
    let default = [(range.0, 0.0), (range.1, DEFAULT_OPACITY)];
    map.transfer_function(range, opacity.unwrap_or(&default))
}

#[cfg(not(feature = "formats"))]
fn paraview(
    _name: &str,
    _opacity: Option<&[(f32, f32)]>,
    _range: (f32, f32),
) -> Result<TransferFunction> {
    Err(Error::Invalid(
        "ParaView colour maps need the `formats` feature".into(),
    ))
}
