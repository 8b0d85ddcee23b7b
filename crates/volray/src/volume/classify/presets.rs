//! Built-in transfer functions, documented with their control points in `docs/colormaps.md`.
//!
//! The CT presets use the storage convention of the classic CT heads shipped with volray and of
//! most unsigned CT files: stored value = Hounsfield units + 1024 (air 0, water about 1024, soft
//! tissue 1050-1100, bone above 1300). Attenuations are per world unit and assume a volume box
//! of about 1 to 3 world units; scale them with the volume's `density_scale`.

use crate::color::Rgb;
use crate::volume::{ControlPoint, TransferFunction};

/// The names [`preset`] accepts.
pub const PRESET_NAMES: [&str; 6] = [
    "grey",
    "fire",
    "ct-bone",
    "ct-skin-bone",
    "ct-bone-hu",
    "ct-skin-bone-hu",
];

/// The built-in transfer function `name`, or `None` for an unknown name. `grey` and `fire` span
/// the data's `value_range` (`(min, max)`); the CT presets are in absolute CT numbers, stored
/// as HU + 1024, or in Hounsfield units themselves for the `-hu` variants (DICOM CT after its
/// rescale, most CT NIfTI files).
#[must_use]
pub fn preset(name: &str, value_range: (f32, f32)) -> Option<TransferFunction> {
    if let Some(stored) = name.strip_suffix("-hu")
        && stored.starts_with("ct-")
    {
        let shifted = preset(stored, value_range)?
            .points()
            .iter()
            .map(|p| ControlPoint {
                value: p.value - 1024.0,
                ..*p
            })
            .collect();
        return TransferFunction::new(shifted).ok();
    }
    let (lo, hi) = value_range;
    // A flat (or nearly flat) data set still gets a valid, strictly increasing ramp: the span
    // is at least a thousandth of the values' size, so the control points stay distinct in f32.
    let span = (hi - lo).max(lo.abs().max(hi.abs()) * 1e-3).max(1.0e-6);
    let hi = lo + span;
    let at = |f: f32| lo + f * (hi - lo);
    let p = |value: f32, r: f32, g: f32, b: f32, attenuation: f32| ControlPoint {
        value,
        color: Rgb::new(r, g, b),
        attenuation,
    };
    let points = match name {
        "grey" => vec![
            p(at(0.0), 0.0, 0.0, 0.0, 0.0),
            p(at(1.0), 1.0, 1.0, 1.0, 4.0),
        ],
        "fire" => vec![
            p(at(0.0), 0.0, 0.0, 0.0, 0.0),
            p(at(0.05), 0.3, 0.0, 0.0, 0.5),
            p(at(0.3), 1.0, 0.35, 0.0, 4.0),
            p(at(0.6), 1.0, 0.85, 0.2, 12.0),
            p(at(1.0), 1.0, 1.0, 1.0, 30.0),
        ],
        "ct-bone" => vec![
            p(0.0, 0.0, 0.0, 0.0, 0.0),
            p(1250.0, 0.9, 0.8, 0.6, 0.0),
            p(1500.0, 0.95, 0.9, 0.8, 40.0),
            p(3000.0, 1.0, 1.0, 0.95, 60.0),
        ],
        "ct-skin-bone" => vec![
            p(0.0, 0.0, 0.0, 0.0, 0.0),
            p(450.0, 0.9, 0.6, 0.5, 0.0),
            p(700.0, 0.9, 0.6, 0.5, 20.0),
            p(950.0, 0.9, 0.6, 0.5, 0.0),
            p(1250.0, 0.9, 0.8, 0.6, 0.0),
            p(1500.0, 0.95, 0.9, 0.8, 40.0),
            p(3000.0, 1.0, 1.0, 0.95, 60.0),
        ],
        _ => return None,
    };
    // The tables above are increasing by construction, so validation cannot fail.
    TransferFunction::new(points).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_builds_and_unknown_names_do_not() {
        for name in PRESET_NAMES {
            assert!(preset(name, (0.0, 255.0)).is_some(), "{name}");
            assert!(preset(name, (3.0, 3.0)).is_some(), "{name} on flat data");
        }
        assert!(preset("nope", (0.0, 1.0)).is_none());
        let grey = preset("grey", (10.0, 20.0)).unwrap();
        assert_eq!(grey.lookup(15.0).0, Rgb::splat(0.5));
    }
}
