//! Where a ray caster samples a pixel: the point of the film each of the pixel's rays passes
//! through and the offset of the volumes' sample grid along it (the jitter).
//!
//! One sample per pixel takes the pixel centre, with a jitter drawn per pixel. With `n`, the
//! samples are the points of a Hammersley set (`s / n`, the base-2 radical inverse of `s`)
//! rotated by a per-pixel random shift, each with its jitter from the base-3 radical inverse,
//! also shifted: stratified in the pixel and in the offsets of the sample grid. The random
//! numbers come from the pixel's index alone, so an image does not depend on the thread count,
//! and a render that composites each sample's rays itself (sort-last rendering) traces the
//! very rays one process averages.

use super::tile_cull::Tile;
use crate::camera::Camera;
use crate::math::{Ray, Rng};

/// The seed of the ray caster's per-pixel random numbers.
const RAYCAST_SEED: u64 = 0x5eed_ca57;

/// Which of each pixel's samples a ray-cast render traces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum PixelSamples {
    /// All of the scene's samples per pixel, averaged: the image.
    All,
    /// Only sample `s` of the scene's samples per pixel, at full weight: one of the passes of
    /// a render that composites each sample's rays itself.
    Only(u32),
}

/// One sample of a pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PixelSample {
    /// The film position within the pixel, each in `[0, 1)` from its top-left corner.
    pub offset: (f32, f32),
    /// The fraction of a step by which jittered volumes offset their sample grid, in `[0, 1)`.
    pub jitter: f32,
}

impl PixelSample {
    /// The ray of this sample of pixel `(x, y)` of `tile`'s image, through `camera`.
    pub fn ray(&self, camera: &Camera, tile: &Tile, x: u32, y: u32) -> Ray {
        tile.ray(camera, x as f32 + self.offset.0, y as f32 + self.offset.1)
    }
}

/// The per-pixel random shift of the samples of pixel `pixel` (its row-major index): the
/// first three numbers of the pixel's random stream, the first of them the jitter at one
/// sample per pixel.
pub(super) fn pixel_shift(pixel: u64) -> [f32; 3] {
    let mut rng = Rng::for_sample(RAYCAST_SEED, pixel, 0);
    [rng.uniform(), rng.uniform(), rng.uniform()]
}

/// Sample `s` of `n` of pixel `(x, y)` of an image `width` pixels wide: the sample every
/// render of the image takes there, whichever part of it a thread or rank traces.
pub(super) fn image_sample(width: u32, (x, y): (u32, u32), s: u32, n: u32) -> PixelSample {
    pixel_sample(
        pixel_shift(u64::from(y) * u64::from(width) + u64::from(x)),
        s,
        n,
    )
}

/// Sample `s` of `n` of the pixel whose random shift is `shift` ([`pixel_shift`]).
pub(super) fn pixel_sample(shift: [f32; 3], s: u32, n: u32) -> PixelSample {
    if n <= 1 {
        return PixelSample {
            offset: (0.5, 0.5),
            jitter: shift[0],
        };
    }
    let point = [
        s as f32 / n as f32,
        radical_inverse(2, s),
        radical_inverse(3, s),
    ];
    let [dx, dy, jitter] = [0, 1, 2].map(|a| (point[a] + shift[a]).fract());
    PixelSample {
        offset: (dx, dy),
        jitter,
    }
}

/// The radical inverse of `i` in `base`: its digits mirrored about the radix point, in `[0, 1)`.
fn radical_inverse(base: u32, mut i: u32) -> f32 {
    let (mut inverse, mut scale) = (0.0f64, 1.0f64 / f64::from(base));
    while i > 0 {
        inverse += f64::from(i % base) * scale;
        i /= base;
        scale /= f64::from(base);
    }
    (inverse as f32).min(1.0 - f32::EPSILON / 2.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_pixel_centre_with_a_jitter_of_its_own() {
        let jitters: Vec<f32> = (0..64)
            .map(|pixel| {
                let s = pixel_sample(pixel_shift(pixel), 0, 1);
                assert_eq!(s.offset, (0.5, 0.5));
                assert!((0.0..1.0).contains(&s.jitter));
                assert_eq!(s, pixel_sample(pixel_shift(pixel), 0, 1), "not repeatable");
                s.jitter
            })
            .collect();
        let mean = jitters.iter().sum::<f32>() / 64.0;
        assert!(
            (mean - 0.5).abs() < 0.15,
            "jitters not spread over [0, 1): mean {mean}"
        );
    }

    #[test]
    fn samples_are_stratified_in_each_axis() {
        let n = 8;
        let samples: Vec<PixelSample> = (0..n)
            .map(|s| pixel_sample(pixel_shift(123), s, n))
            .collect();
        // A shifted stratified set keeps one point in every stratum of 1/n (mod 1).
        let strata = |f: &dyn Fn(&PixelSample) -> f32| {
            let mut seen = vec![false; n as usize];
            for s in &samples {
                let v = f(s);
                assert!((0.0..1.0).contains(&v), "{v} outside [0, 1)");
                seen[(v * n as f32) as usize % n as usize] = true;
            }
            seen.iter().filter(|&&b| b).count()
        };
        assert_eq!(strata(&|s| s.offset.0), n as usize);
        assert_eq!(strata(&|s| s.offset.1), n as usize);
    }
}
