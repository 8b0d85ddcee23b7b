//! 3D Slicer's volume-rendering presets (`presets.xml`): colour, scalar opacity and gradient
//! opacity curves and shading parameters, turned into volray transfer functions.
//!
//! Slicer's scalar opacity is VTK's: the opacity accumulated over one "scalar opacity unit
//! distance", 1 world unit (1 mm for a medical image) unless set otherwise, corrected for the
//! sample distance as `1 - (1 - a)^(step / unit)`. volray's transfer function holds an
//! attenuation `mu` per world unit with per-step opacity `1 - exp(-mu * step)`; the two agree
//! when `mu = -ln(1 - a) / unit`. The opacity curve is linear in `a` between its points, so each
//! segment is sampled at [`SUBDIVISIONS`] points and converted there, which keeps the converted
//! curve within a small fraction of Slicer's (opacities of 1 are capped at [`MAX_OPACITY`]).

use crate::color::{Rgb, srgb_decode};
use crate::io::xml::parse_tag;
use crate::volume::{ControlPoint, TransferFunction};

/// The presets shipped with volray: Slicer's `presets.xml`, unchanged.
pub const PRESETS_XML: &str = include_str!("../../../presets/slicer_presets.xml");

/// Points per opacity segment where the opacity-to-attenuation conversion is evaluated.
pub const SUBDIVISIONS: usize = 8;
/// The largest opacity per unit distance converted: 1 would be an infinite attenuation.
pub const MAX_OPACITY: f32 = 0.9999;

/// One preset.
#[derive(Clone, Debug, PartialEq)]
pub struct SlicerPreset {
    /// Its name (`CT-Bone`).
    pub name: String,
    /// (value, opacity per unit distance) points.
    pub scalar_opacity: Vec<(f32, f32)>,
    /// (gradient magnitude, opacity factor) points.
    pub gradient_opacity: Vec<(f32, f32)>,
    /// (value, RGB) points, display colours in 0..1.
    pub color: Vec<(f32, [f32; 3])>,
    /// `shade`: lit (Phong) or emission only.
    pub shade: bool,
    /// Phong coefficients.
    pub ambient: f32,
    /// Phong coefficients.
    pub diffuse: f32,
    /// Phong coefficients.
    pub specular: f32,
    /// Phong exponent (`specularPower`).
    pub specular_power: f32,
    /// The value range the preset is meant for, when its `effectiveRange` is set and
    /// readable.
    pub effective_range: Option<(f32, f32)>,
}

/// The presets of a `presets.xml` text and, for each preset or field that could not be read,
/// a message naming the preset. A preset whose curves cannot be read is left out; one with an
/// unreadable optional field (`effectiveRange`) is kept without it.
pub fn parse_presets(xml: &str) -> (Vec<SlicerPreset>, Vec<String>) {
    let mut presets = Vec::new();
    let mut problems = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find("<VolumeProperty") {
        let after = &rest[at + 1..];
        let Some(end) = after.find('>') else {
            problems.push("a VolumeProperty tag without its `>`".to_string());
            break;
        };
        rest = &after[end..];
        let Some(tag) = parse_tag(&after[..end]) else {
            problems.push(format!(
                "a malformed VolumeProperty tag at byte {}",
                xml.len() - after.len()
            ));
            continue;
        };
        // `<VolumePropertyX` is another element.
        if tag.name != "VolumeProperty" {
            continue;
        }
        let name = tag.get("name").unwrap_or("(unnamed)").to_string();
        match preset(&tag, &name, &mut problems) {
            Ok(p) => presets.push(p),
            Err(m) => problems.push(format!("preset {name}: {m}")),
        }
    }
    (presets, problems)
}

/// The presets shipped with volray.
pub fn shipped_presets() -> (Vec<SlicerPreset>, Vec<String>) {
    parse_presets(PRESETS_XML)
}

fn preset(
    tag: &crate::io::xml::Tag,
    name: &str,
    problems: &mut Vec<String>,
) -> Result<SlicerPreset, String> {
    let attr = |k: &str| tag.get(k).ok_or_else(|| format!("no `{k}`"));
    let number = |k: &str, default: f32| -> Result<f32, String> {
        match tag.get(k) {
            None => Ok(default),
            Some(v) => v
                .trim()
                .parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{k}` = `{v}` is not a number")),
        }
    };
    let pairs = |k: &str| -> Result<Vec<(f32, f32)>, String> {
        let v = curve(attr(k)?, 2).map_err(|m| format!("`{k}`: {m}"))?;
        Ok(v.chunks_exact(2).map(|c| (c[0], c[1])).collect())
    };
    let color = curve(attr("colorTransfer")?, 4)
        .map_err(|m| format!("`colorTransfer`: {m}"))?
        .chunks_exact(4)
        .map(|c| (c[0], [c[1], c[2], c[3]]))
        .collect();
    let effective_range = match tag.get("effectiveRange") {
        None => None,
        Some(v) => match curve_numbers(v) {
            Some(r) if r.len() == 2 && r[0] <= r[1] => Some((r[0], r[1])),
            // Slicer writes an empty range (`0 -1`) for "not set".
            Some(r) if r.len() == 2 => None,
            _ => {
                problems.push(format!(
                    "preset {name}: `effectiveRange` = `{v}` is not two numbers; left unset"
                ));
                None
            }
        },
    };
    Ok(SlicerPreset {
        name: name.to_string(),
        scalar_opacity: pairs("scalarOpacity")?,
        gradient_opacity: pairs("gradientOpacity")?,
        color,
        shade: tag.get("shade") == Some("1"),
        ambient: number("ambient", 0.1)?,
        diffuse: number("diffuse", 0.9)?,
        specular: number("specular", 0.2)?,
        specular_power: number("specularPower", 10.0)?,
        effective_range,
    })
}

fn curve_numbers(s: &str) -> Option<Vec<f32>> {
    s.split_whitespace()
        .map(|t| t.parse::<f32>().ok().filter(|x| x.is_finite()))
        .collect()
}

/// `"N x1 y1 ..."`: the N numbers after the count, in groups of `group`, x non-decreasing.
fn curve(s: &str, group: usize) -> Result<Vec<f32>, String> {
    let mut tokens = s.split_whitespace();
    let n: usize = tokens
        .next()
        .and_then(|t| t.parse().ok())
        .ok_or("no count")?;
    let values: Vec<f32> = tokens
        .map(|t| {
            t.parse::<f32>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{t}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if values.len() != n || n == 0 || !n.is_multiple_of(group) {
        return Err(format!(
            "the count {n} does not match the {} numbers (groups of {group})",
            values.len()
        ));
    }
    if values
        .chunks_exact(group)
        .zip(values.chunks_exact(group).skip(1))
        .any(|(a, b)| b[0] < a[0])
    {
        return Err("the values are not in order".into());
    }
    Ok(values)
}

/// The value of a piecewise-linear curve at `x` (clamped at its ends; at a repeated `x`, a
/// step, the later point wins past it).
fn at<const N: usize>(points: &[(f32, [f32; N])], x: f32) -> [f32; N] {
    let first = points[0];
    if x <= first.0 {
        return first.1;
    }
    for w in points.windows(2) {
        let ((x0, a), (x1, b)) = (w[0], w[1]);
        if x < x1 {
            let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 1.0 };
            return std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t);
        }
    }
    points[points.len() - 1].1
}

/// The attenuation per world unit of an opacity `a` per `unit` world units.
#[must_use]
pub fn attenuation(a: f32, unit: f32) -> f32 {
    -(1.0 - a.clamp(0.0, MAX_OPACITY)).ln() / unit
}

impl SlicerPreset {
    /// True when the gradient opacity is 1 for every gradient magnitude (what 30 of the 31
    /// shipped presets have), so leaving it out changes nothing.
    #[must_use]
    pub fn gradient_opacity_is_one(&self) -> bool {
        let g = &self.gradient_opacity;
        // Magnitudes are never negative: the curve matters from 0 on, clamped past its ends.
        let from = g.iter().rposition(|p| p.0 <= 0.0).unwrap_or(0);
        g[from..].iter().all(|p| (p.1 - 1.0).abs() < 1e-6)
    }

    /// The transfer function for a volume whose world unit is `unit` of Slicer's unit
    /// distance (`unit = 1` when the volume is in millimetres; a volume scaled into a box
    /// where one world unit is 100 mm has `unit = 0.01`). Colours are taken as sRGB display
    /// values, as Slicer shows them, and turned into linear RGB.
    pub fn transfer_function(&self, unit: f32) -> Result<TransferFunction, crate::Error> {
        let opacity: Vec<(f32, [f32; 1])> =
            self.scalar_opacity.iter().map(|&(x, a)| (x, [a])).collect();
        let mut xs: Vec<f32> = self
            .scalar_opacity
            .iter()
            .map(|p| p.0)
            .chain(self.color.iter().map(|p| p.0))
            .collect();
        xs.sort_by(f32::total_cmp);
        xs.dedup();
        let mut samples = Vec::new();
        for w in xs.windows(2) {
            for k in 0..SUBDIVISIONS {
                samples.push(w[0] + (w[1] - w[0]) * k as f32 / SUBDIVISIONS as f32);
            }
        }
        samples.push(xs[xs.len() - 1]);
        samples.dedup();
        let points = samples
            .into_iter()
            .map(|x| {
                let c = at(&self.color, x);
                ControlPoint {
                    value: x,
                    color: Rgb::new(srgb_decode(c[0]), srgb_decode(c[1]), srgb_decode(c[2])),
                    attenuation: attenuation(at(&opacity, x)[0], 1.0) / unit,
                }
            })
            .collect();
        TransferFunction::new(points)
            .map_err(|e| crate::Error::Invalid(format!("Slicer preset {}: {e}", self.name)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_31_shipped_presets_read_and_only_ct_x_ray_has_a_problem() {
        let (presets, problems) = shipped_presets();
        assert_eq!(presets.len(), 31, "{problems:?}");
        assert_eq!(
            problems,
            [
                "preset CT-X-ray: `effectiveRange` = `-250.0.0 1550.0` is not two numbers; left unset"
            ]
        );
        let bone = presets.iter().find(|p| p.name == "CT-Bone").unwrap();
        assert_eq!(bone.scalar_opacity[2], (641.385, 0.715686));
        assert_eq!(bone.color.len(), 4);
        assert!(bone.shade && bone.gradient_opacity_is_one());
        assert_eq!(
            (
                bone.ambient,
                bone.diffuse,
                bone.specular,
                bone.specular_power
            ),
            (0.1, 0.9, 0.2, 10.0)
        );
        let flat = presets
            .iter()
            .filter(|p| p.gradient_opacity_is_one())
            .count();
        assert_eq!(flat, 30, "presets whose gradient opacity is 1 everywhere");
        for p in &presets {
            p.transfer_function(1.0)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
    }

    #[test]
    fn opacity_per_unit_distance_becomes_the_same_per_step_opacity() {
        let (presets, _) = shipped_presets();
        let bone = presets.iter().find(|p| p.name == "CT-Bone").unwrap();
        let tf = bone.transfer_function(1.0).unwrap();
        for &(x, a) in &bone.scalar_opacity {
            let (_, mu) = tf.lookup(x);
            // Over one unit of distance the attenuation lets 1 - a through, as VTK's
            // correction does.
            assert!(
                ((1.0 - (-mu).exp()) - a.min(MAX_OPACITY)).abs() < 1e-4,
                "{x}: {mu} vs {a}"
            );
            // Half a unit: VTK's 1 - (1 - a)^0.5.
            let half = 1.0 - (1.0 - a.min(MAX_OPACITY)).powf(0.5);
            assert!(((1.0 - (-mu * 0.5).exp()) - half).abs() < 1e-4);
        }
        // Between points the converted curve follows Slicer's linear opacity closely.
        let (x0, a0) = bone.scalar_opacity[1];
        let (x1, a1) = bone.scalar_opacity[2];
        for t in [0.1, 0.37, 0.5, 0.93] {
            let x = x0 + (x1 - x0) * t;
            let a = a0 + (a1 - a0) * t;
            let (_, mu) = tf.lookup(x);
            assert!(((1.0 - (-mu).exp()) - a).abs() < 0.01, "{x}");
        }
        // A volume in units of 10 mm: ten times the attenuation per world unit.
        let tf10 = bone.transfer_function(0.1).unwrap();
        assert!((tf10.lookup(641.385).1 - 10.0 * tf.lookup(641.385).1).abs() < 1e-3);
    }

    #[test]
    fn malformed_curves_name_the_preset_and_spare_the_others() {
        let xml = r#"<MRML>
          <VolumeProperty name="Good" scalarOpacity="4 0 0 1 1" gradientOpacity="4 0 1 255 1" colorTransfer="8 0 0 0 0 1 1 1 1"/>
          <VolumeProperty name="Bad" scalarOpacity="4 0 0 x 1" gradientOpacity="4 0 1 255 1" colorTransfer="8 0 0 0 0 1 1 1 1"/>
          <VolumeProperty name="Short" scalarOpacity="6 0 0 1 1" gradientOpacity="4 0 1 255 1" colorTransfer="8 0 0 0 0 1 1 1 1"/>
          <VolumeProperty name="Unsorted" scalarOpacity="4 1 0 0 1" gradientOpacity="4 0 1 255 1" colorTransfer="8 0 0 0 0 1 1 1 1"/>
        </MRML>"#;
        let (presets, problems) = parse_presets(xml);
        assert_eq!(presets.len(), 1);
        assert_eq!(presets[0].name, "Good");
        assert!(
            problems[0].contains("preset Bad: `scalarOpacity`: `x` is not a number"),
            "{problems:?}"
        );
        assert!(
            problems[1].contains("preset Short: `scalarOpacity`: the count 6"),
            "{problems:?}"
        );
        assert!(
            problems[2].contains("preset Unsorted: `scalarOpacity`: the values are not in order")
        );
    }
}
