//! Linear RGB colour and the sRGB transfer curve.
//!
//! All shading happens in linear RGB, stored as a [`glam::Vec3`] (`x = r`, `y = g`, `z = b`).
//! Only image output converts to sRGB.

/// A linear RGB colour.
///
/// ```
/// use volray::color::{Rgb, srgb_encode};
///
/// let orange = Rgb::new(1.0, 0.5, 0.0);
/// assert_eq!((orange * 0.5).x, 0.5); // channels scale like vectors
/// assert!((srgb_encode(orange.y) - 0.7354).abs() < 1e-3); // mid grey is lighter in sRGB
/// ```
pub type Rgb = glam::Vec3;

/// The sRGB encoding of one linear channel (IEC 61966-2-1), input clamped to `[0, 1]`.
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The linear value of one sRGB-encoded channel in `[0, 1]`.
#[must_use]
pub fn srgb_decode(encoded: f32) -> f32 {
    let c = encoded.clamp(0.0, 1.0);
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A value in `[0, 1]` quantized to 8 bits with rounding.
#[must_use]
pub fn quantize_u8(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_and_hits_known_points() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
        // Linear 0.214 is about sRGB 0.5 (the usual mid-grey check).
        assert!((srgb_encode(0.214_041) - 0.5).abs() < 1e-3);
        for i in 0..=20 {
            let v = i as f32 / 20.0;
            assert!((srgb_decode(srgb_encode(v)) - v).abs() < 1e-5);
        }
        assert_eq!(quantize_u8(2.0), 255);
        assert_eq!(quantize_u8(-1.0), 0);
    }
}
