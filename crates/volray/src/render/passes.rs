//! Progressive rendering of path-traced scenes: passes of samples per pixel, accumulated in
//! sample order per pixel, so the image does not depend on the thread count.

use super::{BandShare, Cancel, TILE};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::image::BandMut;
use crate::image::Image;
use crate::integrator::{RayStats, TraceContext, first_depth, path_radiance};
use crate::math::Interval;
use crate::math::Rng;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The samples per pixel of each pass for `spp` in all: 1, 1, 2, 4, ... (doubling the total
/// each time), the last pass cut to fit.
#[must_use]
fn pass_sizes(spp: u32) -> Vec<u32> {
    let mut sizes = Vec::new();
    let mut done = 0;
    while done < spp {
        let n = done.max(1).min(spp - done);
        sizes.push(n);
        done += n;
    }
    sizes
}

/// Renders every pass of the bands `share` holds into a running sum, calling `on_pass` with the mean after each pass but
/// the last; writes the mean of all samples into `image`, and returns with the ray statistics
/// how many of its pixels were not finite (see [`Image::replace_non_finite`]; every image
/// handed out has none). Stops between bands once `cancel` is raised.
#[allow(clippy::too_many_arguments)]
pub(super) fn render_paths(
    pool: &rayon::ThreadPool,
    ctx: &TraceContext,
    camera: &Camera,
    image: &mut Image,
    share: BandShare,
    progress: &(dyn Fn(usize, usize) + Sync),
    on_pass: &mut dyn FnMut(&Image, u32) -> Result<()>,
    cancel: &Cancel,
) -> Result<(RayStats, u64)> {
    let scene = ctx.scene;
    let (width, height) = (scene.width, scene.height);
    let mut sum = Image::with_channels(width, height, image.channels());
    let bands = share.bands_of(height.div_ceil(TILE) as usize);
    let settings = scene.path_settings().copied().unwrap_or_default();
    let sizes = pass_sizes(settings.spp);
    let total = bands * sizes.len();
    let done = AtomicUsize::new(0);
    let mut stats = RayStats::default();
    let mut first = 0u32;
    for (pass, &count) in sizes.iter().enumerate() {
        let band_stats: Vec<RayStats> = pool.install(|| {
            sum.bands_mut(TILE)
                .into_par_iter()
                .enumerate()
                .map(|(band, rows)| {
                    if cancel.is_cancelled() || !share.holds(band) {
                        return RayStats::default();
                    }
                    let samples = first..first + count;
                    let s = path_band(ctx, camera, band as u32 * TILE, samples, rows);
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    s
                })
                .collect()
        });
        if cancel.is_cancelled() {
            return Err(Error::Cancelled);
        }
        for s in band_stats {
            stats += s;
        }
        first += count;
        if pass + 1 < sizes.len() {
            mean_into(&sum, first, image);
            on_pass(image, first)?;
        }
    }
    let non_finite = mean_into(&sum, first, image);
    Ok((stats, non_finite))
}

/// `out = sum / samples`, pixel by pixel (both of one size and channels), without non-finite
/// channels; returns how many pixels had one. The depth is not a sum: it is copied.
fn mean_into(sum: &Image, samples: u32, out: &mut Image) -> u64 {
    let scale = 1.0 / samples as f32;
    for (o, s) in out.pixels_mut().iter_mut().zip(sum.pixels()) {
        *o = *s * scale;
    }
    if let (Some(o), Some(s)) = (out.alpha_mut(), sum.alpha()) {
        for (o, s) in o.iter_mut().zip(s) {
            *o = *s * scale;
        }
    }
    if let (Some(o), Some(s)) = (out.depth_mut(), sum.depth()) {
        o.copy_from_slice(s);
    }
    out.replace_non_finite()
}

/// Adds samples `samples` of every pixel of the band starting at row `y0` to `band`. Each
/// sample has its own random numbers, seeded by the scene seed, the pixel and the sample index,
/// with the position jittered inside the pixel. With an alpha channel, a path that leaves the
/// scene at once adds nothing to the colour and 0 to the alpha, every other path 1; the depth
/// is taken once, on the first pass, along the pixel centre's ray.
fn path_band(
    ctx: &TraceContext,
    camera: &Camera,
    y0: u32,
    samples: std::ops::Range<u32>,
    band: BandMut,
) -> RayStats {
    let scene = ctx.scene;
    let BandMut {
        pixels,
        mut alpha,
        mut depth,
    } = band;
    let seed = scene.path_settings().map_or(0, |p| p.seed);
    let mut stats = RayStats::default();
    let (width, height) = (scene.width, scene.height);
    let rows = pixels.len() as u32 / width;
    let (w, h) = (width as f32, height as f32);
    for dy in 0..rows {
        let y = y0 + dy;
        for x in 0..width {
            let pixel = y as u64 * width as u64 + x as u64;
            let mut acc = Rgb::ZERO;
            let mut covered = 0u32;
            for s in samples.clone() {
                let mut rng = Rng::for_sample(seed, pixel, s as u64);
                let u = 2.0 * (x as f32 + rng.uniform()) / w - 1.0;
                let v = 1.0 - 2.0 * (y as f32 + rng.uniform()) / h;
                let ray = camera.ray(u, v);
                let (l, escaped) = path_radiance(ctx, &ray, &mut rng, &mut stats);
                if alpha.is_some() && escaped {
                    continue;
                }
                covered += 1;
                // A NaN or infinite sample would poison the pixel for good; drop it.
                if l.is_finite() {
                    acc += l;
                }
            }
            let i = (dy * width + x) as usize;
            pixels[i] += acc;
            if let Some(alpha) = alpha.as_deref_mut() {
                alpha[i] += covered as f32;
            }
            if let Some(depth) = depth.as_deref_mut()
                && samples.start == 0
            {
                let u = 2.0 * (x as f32 + 0.5) / w - 1.0;
                let v = 1.0 - 2.0 * (y as f32 + 0.5) / h;
                let ray = camera.ray(u, v);
                depth[i] = first_depth(scene, &ray, Interval::POSITIVE, ctx.accel, &mut stats);
            }
        }
    }
    stats
}

#[cfg(test)]
mod tests {
    use super::pass_sizes;

    #[test]
    fn passes_double_and_sum_to_spp() {
        assert_eq!(pass_sizes(1), [1]);
        assert_eq!(pass_sizes(5), [1, 1, 2, 1]);
        assert_eq!(pass_sizes(64), [1, 1, 2, 4, 8, 16, 32]);
        for spp in 1..100 {
            assert_eq!(pass_sizes(spp).iter().sum::<u32>(), spp);
        }
    }
}
