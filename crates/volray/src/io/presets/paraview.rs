//! ParaView's colour maps (`ColorMaps.json`): `RGBPoints` in their colour space, spread over a
//! volume's value range, with an opacity ramp of the scene's.
//!
//! The shipped file ends its array with a trailing comma (`},\n]`), which ParaView's JSON
//! reader accepts and strict JSON does not; commas before a closing bracket are dropped before
//! parsing. Each map's points are normalised by its own first and last x (maps use [-1, 1],
//! [0, 1], [0, 255] and others). Colours are display (sRGB) values, as ParaView shows them;
//! between points they are interpolated in the map's `ColorSpace` (RGB, HSV, Lab/CIELAB,
//! Diverging as Moreland's Msh, Step) at [`SUBDIVISIONS`] points a segment, then decoded to
//! volray's linear RGB.

use crate::color::{Rgb, srgb_decode};
use crate::volume::{ControlPoint, TransferFunction};

/// The colour maps shipped with volray: ParaView's `ColorMaps.json`, unchanged.
pub const COLOR_MAPS_JSON: &str = include_str!("../../../presets/paraview_colormaps.json");

/// Points per segment where a map's colour space is evaluated.
pub const SUBDIVISIONS: usize = 16;

/// How a map interpolates between its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorSpace {
    /// Linear in display RGB.
    Rgb,
    /// Linear in hue, saturation, value.
    Hsv,
    /// Linear in CIE L*a*b* (`Lab` and `CIELAB`).
    Lab,
    /// Moreland's diverging interpolation in Msh, through white between saturated ends.
    Diverging,
    /// Each point's colour up to the next point.
    Step,
}

/// One continuous colour map.
#[derive(Clone, Debug, PartialEq)]
pub struct ColorMap {
    /// Its name (`Cool to Warm`).
    pub name: String,
    /// How it interpolates.
    pub color_space: ColorSpace,
    /// (x normalised to 0..1, display RGB) points.
    pub points: Vec<(f32, [f32; 3])>,
}

/// Drops each comma that only whitespace separates from a closing `]` or `}` (outside
/// strings), which jsoncpp accepts and strict JSON does not.
fn strip_trailing_commas(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut escaped) = (false, false);
    for (i, c) in text.char_indices() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else if c == '"' {
            in_string = true;
        } else if c == ',' {
            let next = bytes[i + 1..].iter().find(|b| !b.is_ascii_whitespace());
            if matches!(next, Some(b']' | b'}')) {
                continue;
            }
        }
        out.push(c);
    }
    out
}

/// The continuous maps of a `ColorMaps.json` text and, for each map left out, why (categorical
/// maps, unknown colour spaces, malformed points), naming the map.
pub fn parse_color_maps(json: &str) -> Result<(Vec<ColorMap>, Vec<String>), String> {
    let value: serde_json::Value =
        serde_json::from_str(&strip_trailing_commas(json)).map_err(|e| e.to_string())?;
    let entries = value.as_array().ok_or("expected an array of colour maps")?;
    let mut maps = Vec::new();
    let mut left_out = Vec::new();
    for (i, entry) in entries.iter().enumerate() {
        let name = entry
            .get("Name")
            .and_then(|n| n.as_str())
            .map_or_else(|| format!("(map {i})"), str::to_string);
        match color_map(entry, &name) {
            Ok(m) => maps.push(m),
            Err(m) => left_out.push(format!("{name}: {m}")),
        }
    }
    Ok((maps, left_out))
}

/// The maps shipped with volray.
pub fn shipped_color_maps() -> (Vec<ColorMap>, Vec<String>) {
    parse_color_maps(COLOR_MAPS_JSON).expect("the shipped ColorMaps.json parses")
}

/// The shipped map called `name`: exactly, else without regard to case, else without a
/// ` (matplotlib)` suffix (ParaView's older names for the matplotlib maps).
pub fn find_color_map(name: &str) -> Option<ColorMap> {
    let (maps, _) = shipped_color_maps();
    let bare = name.strip_suffix(" (matplotlib)").unwrap_or(name);
    maps.iter()
        .find(|m| m.name == name)
        .or_else(|| maps.iter().find(|m| m.name.eq_ignore_ascii_case(name)))
        .or_else(|| maps.iter().find(|m| m.name.eq_ignore_ascii_case(bare)))
        .cloned()
}

fn color_map(entry: &serde_json::Value, name: &str) -> Result<ColorMap, String> {
    let Some(points) = entry.get("RGBPoints").and_then(|p| p.as_array()) else {
        return Err(if entry.get("IndexedColors").is_some() {
            "a categorical map (IndexedColors), not a continuous one".into()
        } else {
            "no RGBPoints".into()
        });
    };
    let color_space = match entry.get("ColorSpace").and_then(|c| c.as_str()) {
        None | Some("RGB") => ColorSpace::Rgb,
        Some("HSV") => ColorSpace::Hsv,
        Some("Lab" | "CIELAB") => ColorSpace::Lab,
        Some("Diverging") => ColorSpace::Diverging,
        Some("Step") => ColorSpace::Step,
        Some(other) => return Err(format!("ColorSpace {other} is not known")),
    };
    let numbers: Vec<f32> = points
        .iter()
        .map(|v| v.as_f64().map(|x| x as f32).filter(|x| x.is_finite()))
        .collect::<Option<_>>()
        .ok_or("RGBPoints holds a value that is not a number")?;
    if numbers.len() < 8 || !numbers.len().is_multiple_of(4) {
        return Err(format!(
            "{} RGBPoints numbers: expected groups of 4, at least 2",
            numbers.len()
        ));
    }
    let (lo, hi) = (numbers[0], numbers[numbers.len() - 4]);
    if hi <= lo {
        return Err(format!(
            "RGBPoints span {lo} .. {hi}, not an increasing range"
        ));
    }
    let mut out: Vec<(f32, [f32; 3])> = Vec::with_capacity(numbers.len() / 4);
    for c in numbers.chunks_exact(4) {
        let x = (c[0] - lo) / (hi - lo);
        if out.last().is_some_and(|p| x < p.0) {
            return Err(format!("RGBPoints x {} is out of order", c[0]));
        }
        out.push((x, [c[1], c[2], c[3]].map(|v| v.clamp(0.0, 1.0))));
    }
    Ok(ColorMap {
        name: name.to_string(),
        color_space,
        points: out,
    })
}

impl ColorMap {
    /// The display colour at normalised `x` in 0..1.
    #[must_use]
    pub fn color_at(&self, x: f32) -> [f32; 3] {
        let p = &self.points;
        if x <= p[0].0 {
            return p[0].1;
        }
        for w in p.windows(2) {
            let ((x0, a), (x1, b)) = (w[0], w[1]);
            if x < x1 {
                let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 1.0 };
                return interpolate(self.color_space, a, b, t);
            }
        }
        p[p.len() - 1].1
    }

    /// The transfer function spreading the map over `range` with attenuations from
    /// `opacity` ((value, attenuation per world unit) points, linear between, clamped).
    pub fn transfer_function(
        &self,
        range: (f32, f32),
        opacity: &[(f32, f32)],
    ) -> Result<TransferFunction, crate::Error> {
        let (lo, hi) = range;
        let span = if hi > lo { hi - lo } else { 1.0 };
        let mut xs: Vec<f32> = Vec::new();
        for w in self.points.windows(2) {
            for k in 0..SUBDIVISIONS {
                xs.push(w[0].0 + (w[1].0 - w[0].0) * k as f32 / SUBDIVISIONS as f32);
            }
        }
        xs.push(1.0);
        let mut values: Vec<f32> = xs.iter().map(|x| lo + x * span).collect();
        values.extend(opacity.iter().map(|p| p.0));
        values.sort_by(f32::total_cmp);
        values.dedup();
        let points = values
            .into_iter()
            .map(|v| {
                let c = self.color_at((v - lo) / span);
                ControlPoint {
                    value: v,
                    color: Rgb::new(srgb_decode(c[0]), srgb_decode(c[1]), srgb_decode(c[2])),
                    attenuation: ramp(opacity, v),
                }
            })
            .collect();
        TransferFunction::new(points)
            .map_err(|e| crate::Error::Invalid(format!("ParaView map {}: {e}", self.name)))
    }
}

/// The piecewise-linear `(x, y)` curve at `x`, clamped at its ends.
fn ramp(points: &[(f32, f32)], x: f32) -> f32 {
    let Some(&(x0, y0)) = points.first() else {
        return 0.0;
    };
    if x <= x0 {
        return y0;
    }
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x < x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    points[points.len() - 1].1
}

fn lerp3(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

fn interpolate(space: ColorSpace, a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    match space {
        ColorSpace::Rgb => lerp3(a, b, t),
        ColorSpace::Step => a,
        ColorSpace::Hsv => hsv_to_rgb(lerp_hue(rgb_to_hsv(a), rgb_to_hsv(b), t)),
        ColorSpace::Lab => lab_to_rgb(lerp3(rgb_to_lab(a), rgb_to_lab(b), t)),
        ColorSpace::Diverging => diverging(a, b, t),
    }
}

/// HSV with the hue taking the shorter way round.
fn lerp_hue(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    let mut d = b[0] - a[0];
    if d > 0.5 {
        d -= 1.0;
    } else if d < -0.5 {
        d += 1.0;
    }
    let h = (a[0] + d * t).rem_euclid(1.0);
    [h, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

fn rgb_to_hsv(c: [f32; 3]) -> [f32; 3] {
    let max = c[0].max(c[1]).max(c[2]);
    let min = c[0].min(c[1]).min(c[2]);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == c[0] {
        ((c[1] - c[2]) / d).rem_euclid(6.0) / 6.0
    } else if max == c[1] {
        ((c[2] - c[0]) / d + 2.0) / 6.0
    } else {
        ((c[0] - c[1]) / d + 4.0) / 6.0
    };
    let s = if max == 0.0 { 0.0 } else { d / max };
    [h, s, max]
}

fn hsv_to_rgb([h, s, v]: [f32; 3]) -> [f32; 3] {
    let h6 = (h * 6.0).rem_euclid(6.0);
    let f = h6 - h6.floor();
    let (p, q, r) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match h6 as u32 {
        0 => [v, r, p],
        1 => [q, v, p],
        2 => [p, v, r],
        3 => [p, q, v],
        4 => [r, p, v],
        _ => [v, p, q],
    }
}

/// The D65 white of CIE XYZ.
const WHITE: [f32; 3] = [0.950_47, 1.0, 1.088_83];

/// Display sRGB to CIE L*a*b* (D65).
fn rgb_to_lab(c: [f32; 3]) -> [f32; 3] {
    let [r, g, b] = c.map(srgb_decode);
    let xyz = [
        0.412_456_4 * r + 0.357_576_1 * g + 0.180_437_5 * b,
        0.212_672_9 * r + 0.715_152_2 * g + 0.072_175 * b,
        0.019_333_9 * r + 0.119_192 * g + 0.950_304_1 * b,
    ];
    let f = |t: f32| {
        if t > 0.008_856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let [fx, fy, fz] = [0, 1, 2].map(|i| f(xyz[i] / WHITE[i]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// CIE L*a*b* (D65) to display sRGB, clamped to 0..1.
fn lab_to_rgb([l, a, b]: [f32; 3]) -> [f32; 3] {
    let fy = (l + 16.0) / 116.0;
    let (fx, fz) = (fy + a / 500.0, fy - b / 200.0);
    let inv = |t: f32| {
        if t.powi(3) > 0.008_856 {
            t.powi(3)
        } else {
            (t - 16.0 / 116.0) / 7.787
        }
    };
    let [x, y, z] = [inv(fx) * WHITE[0], inv(fy) * WHITE[1], inv(fz) * WHITE[2]];
    let linear = [
        3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
        -0.969_266 * x + 1.876_010_8 * y + 0.041_556 * z,
        0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
    ];
    linear.map(|v| crate::color::srgb_encode(v.clamp(0.0, 1.0)))
}

/// Lab to Moreland's Msh: magnitude, saturation angle, hue angle.
fn lab_to_msh([l, a, b]: [f32; 3]) -> [f32; 3] {
    let m = (l * l + a * a + b * b).sqrt();
    let s = if m > 0.0 {
        (l / m).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    };
    [m, s, b.atan2(a)]
}

fn msh_to_lab([m, s, h]: [f32; 3]) -> [f32; 3] {
    [m * s.cos(), m * s.sin() * h.cos(), m * s.sin() * h.sin()]
}

/// The hue that an unsaturated colour of magnitude `m` takes next to the saturated
/// `(ms, ss, hs)`, so that the path leaves white along the saturated colour's hue.
fn adjust_hue([ms, ss, hs]: [f32; 3], m: f32) -> f32 {
    if ms >= m {
        return hs;
    }
    let spin = ss * (m * m - ms * ms).sqrt() / (ms * ss.sin());
    if hs > -std::f32::consts::FRAC_PI_3 {
        hs + spin
    } else {
        hs - spin
    }
}

/// Moreland's diverging interpolation ("Diverging Color Maps for Scientific Visualization",
/// 2009): in Msh, through white when both ends are saturated and far apart in hue.
fn diverging(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    let (mut m1, mut m2) = (lab_to_msh(rgb_to_lab(a)), lab_to_msh(rgb_to_lab(b)));
    let mut t = t;
    let pi3 = std::f32::consts::FRAC_PI_3;
    let hue_gap = (m1[2] - m2[2]).abs();
    if m1[1] > 0.05 && m2[1] > 0.05 && hue_gap.min(std::f32::consts::TAU - hue_gap) > pi3 {
        let mid = m1[0].max(m2[0]).max(88.0);
        if t < 0.5 {
            m2 = [mid, 0.0, 0.0];
            t *= 2.0;
        } else {
            m1 = [mid, 0.0, 0.0];
            t = 2.0 * t - 1.0;
        }
    }
    if m1[1] < 0.05 && m2[1] > 0.05 {
        m1[2] = adjust_hue(m2, m1[0]);
    } else if m2[1] < 0.05 && m1[1] > 0.05 {
        m2[2] = adjust_hue(m1, m2[0]);
    }
    lab_to_rgb(msh_to_lab(lerp3(m1, m2, t)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_with_its_trailing_comma_gives_every_continuous_map() {
        let (maps, left_out) = shipped_color_maps();
        assert_eq!(maps.len(), 132, "{left_out:?}");
        assert_eq!(left_out.len(), 67);
        assert!(
            left_out.iter().all(|m| m.contains("categorical")),
            "{left_out:?}"
        );
        for name in [
            "Cool to Warm",
            "Viridis (matplotlib)",
            "jet",
            "Black-Body Radiation",
        ] {
            let m = find_color_map(name).unwrap_or_else(|| panic!("{name}"));
            m.transfer_function((-1.0, 1.0), &[(-1.0, 0.0), (1.0, 2.0)])
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        assert!(find_color_map("No Such Map").is_none());
        assert_eq!(
            strip_trailing_commas(r#"[1, "a,]", {"b": 2,},]"#),
            r#"[1, "a,]", {"b": 2}]"#
        );
    }

    #[test]
    fn colours_at_the_points_and_between_them_in_each_space() {
        let ctw = find_color_map("Cool to Warm").unwrap();
        assert_eq!(ctw.color_space, ColorSpace::Diverging);
        // Its ends and the middle point as given; between them, Moreland's path.
        assert_eq!(ctw.color_at(0.0), [0.231_372_55, 0.298_039_23, 0.752_941_2]);
        let mid = ctw.color_at(0.5);
        assert!(
            (mid[0] - 0.865).abs() < 1e-6 && (mid[1] - 0.865).abs() < 1e-6,
            "{mid:?}"
        );
        let quarter = ctw.color_at(0.25);
        // Moreland's table for Cool to Warm at 0.25: about (0.552, 0.690, 0.996).
        for (c, m) in quarter.iter().zip([0.552, 0.690, 0.996]) {
            assert!((c - m).abs() < 0.03, "{quarter:?}");
        }
        let lab = |c: [f32; 3]| lab_to_rgb(rgb_to_lab(c));
        for c in [
            [0.2, 0.5, 0.9],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 1.0],
        ] {
            let back = lab(c);
            assert!(
                c.iter().zip(back).all(|(a, b)| (a - b).abs() < 1e-3),
                "{c:?} {back:?}"
            );
        }
        let hsv = hsv_to_rgb(rgb_to_hsv([0.3, 0.6, 0.9]));
        assert!(
            hsv.iter()
                .zip([0.3, 0.6, 0.9])
                .all(|(a, b)| (a - b).abs() < 1e-5)
        );
        // The hue of HSV maps takes the short way: red to magenta passes no green.
        let short = interpolate(ColorSpace::Hsv, [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], 0.5);
        assert!(short[1] < 1e-6, "{short:?}");
    }

    #[test]
    fn the_map_spans_the_value_range_and_the_ramp_gives_the_attenuation() {
        let xray = find_color_map("X Ray").unwrap();
        let tf = xray
            .transfer_function((100.0, 300.0), &[(150.0, 0.0), (250.0, 5.0)])
            .unwrap();
        let (white, a0) = tf.lookup(100.0);
        let (black, a1) = tf.lookup(300.0);
        assert_eq!((white, black), (Rgb::ONE, Rgb::ZERO));
        assert_eq!((a0, a1), (0.0, 5.0));
        assert!((tf.lookup(200.0).1 - 2.5).abs() < 1e-5);
        // Display grey 0.5 is linear 0.214.
        assert!((tf.lookup(200.0).0.x - 0.214).abs() < 1e-3);
    }
}
