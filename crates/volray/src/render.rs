//! Layer 4: the parallel tile loop. The only module that spawns threads.
//!
//! The image is cut into square tiles rendered in parallel (rayon work stealing); each tile's
//! pixels and counters are gathered in tile order, so the output bytes and the statistics do not
//! depend on the number of threads or on scheduling.

use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::integrator::{Accel, RayStats, trace};
use crate::math::Interval;
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Side of a square tile in pixels.
const TILE: u32 = 16;

/// How to render.
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads; 0 means one per logical CPU.
    pub threads: usize,
    /// Optimizations (all on by default; [`Accel::REFERENCE`] for the plain path).
    pub accel: Accel,
}

/// What a render produced besides the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Ray and sample counters summed over all pixels.
    pub rays: RayStats,
    /// Threads actually used.
    pub threads: usize,
}

/// Renders `scene` at its width and height. `progress(done, total)` is called from worker
/// threads after each finished tile.
pub fn render(
    scene: &Scene,
    options: RenderOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RenderStats)> {
    let (width, height) = (scene.width, scene.height);
    if width == 0 || height == 0 {
        return Err(Error::Invalid(format!(
            "image size {width}x{height} has no pixels"
        )));
    }
    let camera = scene.camera.with_aspect(width as f32 / height as f32);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start render threads: {e}")))?;
    let tiles = tiles(width, height);
    let done = AtomicUsize::new(0);
    let rendered: Vec<(Vec<Rgb>, RayStats)> = pool.install(|| {
        tiles
            .par_iter()
            .map(|&tile| {
                let out = render_tile(scene, &camera, options.accel, tile);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, tiles.len());
                out
            })
            .collect()
    });
    let mut image = Image::new(width, height);
    let mut stats = RenderStats {
        threads: pool.current_num_threads(),
        ..RenderStats::default()
    };
    for (tile, (pixels, tile_stats)) in tiles.iter().zip(rendered) {
        stats.rays += tile_stats;
        for (i, c) in pixels.into_iter().enumerate() {
            let (x, y) = (tile.x0 + i as u32 % tile.w, tile.y0 + i as u32 / tile.w);
            image.set(x, y, c);
        }
    }
    Ok((image, stats))
}

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
}

fn tiles(width: u32, height: u32) -> Vec<Tile> {
    let mut out = Vec::new();
    for y0 in (0..height).step_by(TILE as usize) {
        for x0 in (0..width).step_by(TILE as usize) {
            out.push(Tile {
                x0,
                y0,
                w: TILE.min(width - x0),
                h: TILE.min(height - y0),
            });
        }
    }
    out
}

/// The pixels of one tile, row by row, and its counters. One ray through each pixel centre.
fn render_tile(scene: &Scene, camera: &Camera, accel: Accel, tile: Tile) -> (Vec<Rgb>, RayStats) {
    let mut stats = RayStats::default();
    let mut pixels = Vec::with_capacity((tile.w * tile.h) as usize);
    let (w, h) = (scene.width as f32, scene.height as f32);
    for y in tile.y0..tile.y0 + tile.h {
        for x in tile.x0..tile.x0 + tile.w {
            let u = 2.0 * (x as f32 + 0.5) / w - 1.0;
            let v = 1.0 - 2.0 * (y as f32 + 0.5) / h;
            let ray = camera.ray(u, v);
            pixels.push(trace(scene, &ray, Interval::POSITIVE, 0, accel, &mut stats));
        }
    }
    (pixels, stats)
}
