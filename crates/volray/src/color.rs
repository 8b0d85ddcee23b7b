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

/// `quantize_u8(srgb_encode(linear))`, the 8-bit sRGB code of a linear channel, without the
/// power function: the code is the number of the 255 thresholds (the smallest linear value of
/// each code from 1 to 255, found once by bisection on the function itself) at or below
/// `linear`, eight comparisons. The same byte for every input, NaN (code 0) included.
///
/// ```
/// use volray::color::{quantize_u8, srgb8, srgb_encode};
///
/// for v in [0.0, 0.001, 0.2, 0.5, 0.999, 1.0, 7.0, -1.0, f32::NAN] {
///     assert_eq!(srgb8(v), quantize_u8(srgb_encode(v)));
/// }
/// ```
#[must_use]
#[inline]
pub fn srgb8(linear: f32) -> u8 {
    let thresholds = SRGB8_THRESHOLDS.get_or_init(srgb8_thresholds);
    // Comparisons with NaN are false, so NaN counts no threshold: code 0, as the formula.
    thresholds.partition_point(|&t| t <= linear) as u8
}

static SRGB8_THRESHOLDS: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();

/// For each code `k` in 1..=255, the smallest float in `[0, 1]` whose code is at least `k`:
/// a bisection over the bit patterns of non-negative floats, which order as the floats do.
fn srgb8_thresholds() -> [f32; 255] {
    let code = |bits: u32| quantize_u8(srgb_encode(f32::from_bits(bits)));
    let mut out = [0.0; 255];
    for (i, t) in out.iter_mut().enumerate() {
        let k = i as u8 + 1;
        let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if code(mid) >= k {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        *t = f32::from_bits(lo);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb8_equals_the_formula_at_every_threshold_and_between() {
        let direct = |v: f32| quantize_u8(srgb_encode(v));
        let thresholds = SRGB8_THRESHOLDS.get_or_init(srgb8_thresholds);
        for (i, &t) in thresholds.iter().enumerate() {
            let bits = t.to_bits();
            // Around each threshold, a thousand floats either side: where a non-monotone
            // rounding of the power function would show.
            for b in bits.saturating_sub(1000)..=bits + 1000 {
                let v = f32::from_bits(b);
                assert_eq!(srgb8(v), direct(v), "code {} near {t:e}: {v:e}", i + 1);
            }
        }
        let mut x = 0x9e37_79b9u32;
        for _ in 0..2_000_000 {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            let v = (x >> 8) as f32 / (1u32 << 24) as f32 * 1.2 - 0.1;
            assert_eq!(srgb8(v), direct(v), "{v:e}");
        }
        for v in [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::MAX,
            -0.0,
            1e-45,
        ] {
            assert_eq!(srgb8(v), direct(v), "{v:e}");
        }
    }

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
