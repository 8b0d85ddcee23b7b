//! Layer 4: the parallel band loop (ray casting) and the progressive pass loop (path
//! tracing). The only module that spawns threads.
//!
//! The image is cut into bands of `TILE` (16) rows rendered in parallel (rayon work
//! stealing), each band as a row of square tiles, so neighbouring rays run together and share
//! cached voxels. A tile whose rays all miss every volume box, in a scene without surfaces, is
//! filled with the background without tracing (`tile_cull`).
//! Each band writes straight into its own rows of the image (no second image-sized buffer),
//! and the counters are summed in band order, so the output bytes and the statistics do not
//! depend on the number of threads or on scheduling.

use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::image::{BandMut, Image};
use crate::integrator::{
    Accel, Layer, LightGrid, LightGridCache, ProjectionPartial, RayStats, SurfaceEnd, TraceContext,
    fill_slice, first_depth, project_ray, trace_layer_from,
};
use crate::math::{Aabb, Interval, Ray};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use tile_cull::{Tile, tile_misses};

mod band_share;
mod cancel;
pub mod image_parallel;
mod passes;
mod pixel_samples;
pub mod sort_last;
mod tile_cull;

pub use band_share::BandShare;
pub use cancel::Cancel;
use pixel_samples::{PixelSamples, image_sample};

/// Side of a square tile in pixels.
const TILE: u32 = 16;

/// How to render.
///
/// ```
/// use volray::integrator::Accel;
/// use volray::render::RenderOptions;
///
/// // Every optimization on, one thread per logical CPU (`threads: 0`).
/// let options = RenderOptions::default();
/// assert_eq!(options.accel, Accel::ALL);
/// // The reference path, for comparison: the same image within 1/255 per channel.
/// let reference = RenderOptions { threads: 1, accel: Accel::REFERENCE };
/// assert_ne!(reference.accel, options.accel);
/// ```
#[derive(Clone, Copy, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads, at most [`MAX_THREADS`]; 0 means one per logical CPU.
    pub threads: usize,
    /// Optimizations (all on by default; [`Accel::REFERENCE`] for the plain path).
    pub accel: Accel,
}

/// The most worker threads a render starts: each has its own stack and the bands are shared
/// among them, so far more threads than cores only costs memory and start-up time (100,000
/// threads took minutes to start).
pub const MAX_THREADS: usize = 1024;

/// What a render produced besides the image.
///
/// ```
/// # use volray::camera::Camera;
/// # use volray::math::Vec3;
/// # use volray::scene::Scene;
/// use volray::render::{render, RenderOptions};
///
/// # let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 1.0, 1.0).unwrap();
/// let scene = Scene::builder(camera, 8, 4).build()?;
/// let options = RenderOptions { threads: 2, ..RenderOptions::default() };
/// let (_, stats) = render(&scene, options, &|_, _| {})?;
/// assert_eq!(stats.rays.rays, 32); // one primary ray per pixel, nothing to bounce off
/// assert!(stats.threads >= 1 && stats.threads <= 2);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Ray and sample counters summed over all pixels.
    pub rays: RayStats,
    /// Threads actually used.
    pub threads: usize,
    /// Pixels that came out NaN or infinite (an overflowing light or environment, arithmetic
    /// beyond single precision) and were written as 0 (NaN) or the largest float (+inf).
    pub non_finite_pixels: u64,
}

/// Renders `scene` at its width and height. `progress(done, total)` is called from worker
/// threads after each finished band of rows. Light grids are built for this render only; use
/// [`render_cached`] to keep them between renders.
pub fn render(
    scene: &Scene,
    options: RenderOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RenderStats)> {
    render_cached(scene, options, &mut LightGridCache::new(), progress)
}

/// [`render`] with light grids kept in `cache`: a grid is rebuilt only when its light, the
/// transfer functions, the volumes or the surfaces changed since it was built.
pub fn render_cached(
    scene: &Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Image, RenderStats)> {
    render_progressive(scene, options, cache, progress, &mut |_, _| Ok(()))
}

/// [`render_cached`] that also shows intermediate images: a path-traced scene is rendered in
/// passes of 1, 1, 2, 4, ... samples per pixel up to `spp`, and after each pass but the last
/// `on_pass(image so far, samples per pixel so far)` is called (to write a preview, say). The
/// final image is the same whether or not anyone looks. A ray-cast scene takes one pass.
pub fn render_progressive(
    scene: &Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    progress: &(dyn Fn(usize, usize) + Sync),
    on_pass: &mut dyn FnMut(&Image, u32) -> Result<()>,
) -> Result<(Image, RenderStats)> {
    let mut image = Image::with_channels(scene.width, scene.height, scene.channels);
    let stats = render_into(
        scene,
        options,
        cache,
        &mut image,
        progress,
        on_pass,
        &Cancel::new(),
    )?;
    Ok((image, stats))
}

/// [`render_progressive`] into the caller's `image` (of the scene's width, height and
/// [`channels`](Scene::channels); its memory is reused from frame to frame), stopping early when `cancel` is raised: the bands
/// of rows in progress finish, no new one starts, and the call returns
/// [`Error::Cancelled`] with `image` unfinished.
///
/// ```
/// # use volray::camera::Camera;
/// # use volray::color::Rgb;
/// # use volray::math::Vec3;
/// # use volray::scene::Scene;
/// use volray::image::Image;
/// use volray::integrator::LightGridCache;
/// use volray::render::{Cancel, RenderOptions, render_into};
///
/// # let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 1.0, 1.0).unwrap();
/// # let scene = Scene::builder(camera, 32, 16).background(Rgb::new(0.2, 0.3, 0.4)).build()?;
/// let mut image = Image::new(32, 16);
/// let mut cache = LightGridCache::new();
/// let cancel = Cancel::new();
/// let options = RenderOptions::default();
/// render_into(&scene, options, &mut cache, &mut image, &|_, _| {}, &mut |_, _| Ok(()), &cancel)?;
/// assert_eq!(image.get(3, 3), Rgb::new(0.2, 0.3, 0.4));
///
/// cancel.cancel();
/// let stopped = render_into(&scene, options, &mut cache, &mut image, &|_, _| {}, &mut |_, _| Ok(()), &cancel);
/// assert!(matches!(stopped, Err(volray::Error::Cancelled)));
/// # Ok::<(), volray::Error>(())
/// ```
#[allow(clippy::too_many_arguments)]
pub fn render_into(
    scene: &Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    image: &mut Image,
    progress: &(dyn Fn(usize, usize) + Sync),
    on_pass: &mut dyn FnMut(&Image, u32) -> Result<()>,
    cancel: &Cancel,
) -> Result<RenderStats> {
    let part = (SurfaceEnd::Shade, BandShare::WHOLE, PixelSamples::All);
    render_into_with(
        scene, options, cache, image, progress, on_pass, cancel, part,
    )
}

/// [`render_into`] of the bands of rows `share` holds (the others are left as they are), the
/// ray caster doing `surfaces` at the nearest surface (sort-last rendering defers them) and
/// tracing `samples` of each pixel's (sort-last rendering traces one at a time).
#[allow(clippy::too_many_arguments)]
fn render_into_with(
    scene: &Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    image: &mut Image,
    progress: &(dyn Fn(usize, usize) + Sync),
    on_pass: &mut dyn FnMut(&Image, u32) -> Result<()>,
    cancel: &Cancel,
    (surfaces, share, samples): (SurfaceEnd, BandShare, PixelSamples),
) -> Result<RenderStats> {
    scene.validate()?;
    let (width, height) = (scene.width, scene.height);
    if (image.width(), image.height()) != (width, height) {
        return Err(Error::Invalid(format!(
            "the image is {}x{} pixels but the scene renders {width}x{height}",
            image.width(),
            image.height()
        )));
    }
    if image.channels() != scene.channels {
        return Err(Error::Invalid(format!(
            "the image keeps {:?} but the scene renders {:?}",
            image.channels(),
            scene.channels
        )));
    }
    if cancel.is_cancelled() {
        return Err(Error::Cancelled);
    }
    if options.threads > MAX_THREADS {
        return Err(Error::Invalid(format!(
            "{} render threads asked for; at most {MAX_THREADS} are started",
            options.threads
        )));
    }
    let camera = scene.camera.with_aspect(width as f32 / height as f32);
    let pool = thread_pool(options.threads)?;
    let grid_stats = pool.install(|| build_light_grids(scene, options.accel, cache))?;
    let ctx = TraceContext {
        surfaces,
        ..TraceContext::new(scene, options.accel, cache)
    };
    if scene.is_path_traced() {
        let (rays, non_finite_pixels) = passes::render_paths(
            &pool, &ctx, &camera, image, share, progress, on_pass, cancel,
        )?;
        let stats = RenderStats {
            rays,
            threads: pool.current_num_threads(),
            non_finite_pixels,
        };
        return Ok(stats);
    }
    let bands = share.bands_of(height.div_ceil(TILE) as usize);
    let done = AtomicUsize::new(0);
    let band_stats: Vec<RayStats> = pool.install(|| {
        image
            .bands_mut(TILE)
            .into_par_iter()
            .enumerate()
            .map(|(band, rows)| {
                if cancel.is_cancelled() || !share.holds(band) {
                    return RayStats::default();
                }
                let stats = render_band(&ctx, &camera, band as u32 * TILE, rows, samples);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, bands);
                stats
            })
            .collect()
    });
    if cancel.is_cancelled() {
        return Err(Error::Cancelled);
    }
    let mut stats = RenderStats {
        threads: pool.current_num_threads(),
        non_finite_pixels: image.replace_non_finite(),
        ..RenderStats::default()
    };
    stats.rays += grid_stats;
    for s in band_stats {
        stats.rays += s;
    }
    Ok(stats)
}

/// Renders the rows `y0..` of one band into `band` (row-major, full width), tile by tile
/// from left to right. The `samples` of each pixel's ([`pixel_layer`]); its depth, when the
/// film keeps it, along the ray through the pixel centre.
fn render_band(
    ctx: &TraceContext,
    camera: &Camera,
    y0: u32,
    band: BandMut,
    samples: PixelSamples,
) -> RayStats {
    let scene = ctx.scene;
    let mut stats = RayStats::default();
    let (width, height) = (scene.width, scene.height);
    let BandMut {
        pixels,
        mut alpha,
        mut depth,
    } = band;
    let rows = pixels.len() as u32 / width;
    // Tiles whose rays all miss every volume box are background (what `trace` returns for a
    // ray that meets nothing), when there are no surfaces to hit instead. Part of empty-space
    // skipping, so the reference path traces every ray.
    let cull = ctx.accel.empty_space_skipping && scene.objects.is_empty();
    let boxes: Vec<Aabb> = scene.volumes.iter().map(|v| v.bounds()).collect();
    // With an alpha channel the background is left out of the colour.
    let miss = if alpha.is_some() {
        Rgb::ZERO
    } else {
        Rgb::ZERO + scene.background * 1.0
    };
    for x0 in (0..width).step_by(TILE as usize) {
        let x1 = (x0 + TILE).min(width);
        let tile = Tile {
            x0,
            x1,
            y0,
            y1: y0 + rows,
            width,
            height,
        };
        if cull && tile_misses(camera, tile, &boxes) {
            for dy in 0..rows {
                let span = (dy * width + x0) as usize..(dy * width + x1) as usize;
                pixels[span.clone()].fill(miss);
                if let Some(alpha) = alpha.as_deref_mut() {
                    alpha[span.clone()].fill(0.0);
                }
                if let Some(depth) = depth.as_deref_mut() {
                    depth[span].fill(f32::INFINITY);
                }
            }
            stats.rays += u64::from((x1 - x0) * rows);
            continue;
        }
        for dy in 0..rows {
            let y = y0 + dy;
            for x in x0..x1 {
                let i = (dy * width + x) as usize;
                let pixel = (x, y, samples);
                let layer = pixel_layer(ctx, camera, &tile, pixel, 0.0, &mut stats);
                match alpha.as_deref_mut() {
                    Some(alpha) => (pixels[i], alpha[i]) = (layer.color, layer.alpha),
                    None => pixels[i] = layer.over(scene.background),
                }
                if let Some(depth) = depth.as_deref_mut() {
                    // The depth is along the pixel centre's ray, formed as the culling test
                    // forms its rays.
                    let ray = tile.ray(camera, x as f32 + 0.5, y as f32 + 0.5);
                    depth[i] = first_depth(scene, &ray, Interval::POSITIVE, ctx.accel, &mut stats);
                }
            }
        }
    }
    stats
}

/// What `samples` of pixel `(x, y)` see ([`pixel_samples`]): with one sample per pixel the
/// layer along the ray through its centre, with `n` the mean layer of the `n` samples' rays,
/// or the layer of the one sample `samples` selects, at full weight.
fn pixel_layer(
    ctx: &TraceContext,
    camera: &Camera,
    tile: &Tile,
    (x, y, samples): (u32, u32, PixelSamples),
    front: f32,
    stats: &mut RayStats,
) -> Layer {
    let scene = ctx.scene;
    let n = scene.spp;
    let trace = |s: u32, stats: &mut RayStats| {
        let sample = image_sample(scene.width, (x, y), s, n);
        let ctx = TraceContext {
            jitter: sample.jitter,
            ..*ctx
        };
        let ray = sample.ray(camera, tile, x, y);
        trace_layer_from(&ctx, &ray, Interval::POSITIVE, 0, stats, front)
    };
    match samples {
        PixelSamples::Only(s) => return trace(s, stats),
        PixelSamples::All if n == 1 => return trace(0, stats),
        PixelSamples::All => {}
    }
    let (mut color, mut alpha) = (Rgb::ZERO, 0.0f32);
    for s in 0..n {
        let layer = trace(s, stats);
        color += layer.color;
        alpha += layer.alpha;
    }
    let scale = 1.0 / n as f32;
    Layer {
        color: color * scale,
        alpha: alpha * scale,
    }
}

/// The layers of `pixels` (row-major indices into the scene's image), each seen behind a
/// front of opacity `front` accumulated before the ray's start ([`trace_layer_from`]): the
/// same rays, jitter and samples as [`render`], for a ray caster that composites the front
/// itself, with the light grids in `cache` (none built here), of the `samples` of each pixel's.
/// Ray casting only (a path-traced scene is refused).
fn render_pixels_behind(
    scene: &Scene,
    options: RenderOptions,
    cache: &LightGridCache,
    pixels: &[(u32, f32)],
    (surfaces, samples): (SurfaceEnd, PixelSamples),
) -> Result<(Vec<Layer>, RayStats)> {
    scene.validate()?;
    if scene.is_path_traced() {
        return Err(Error::Invalid(
            "pixels behind a front are ray cast; this scene is path traced".into(),
        ));
    }
    let ctx = TraceContext {
        surfaces,
        ..TraceContext::new(scene, options.accel, cache)
    };
    map_pixels(
        scene,
        options,
        pixels,
        |camera, tile, x, y, front, stats| {
            pixel_layer(&ctx, camera, tile, (x, y, samples), front, stats)
        },
    )
}

/// `f` of the ray through the centre of each of `pixels` (row-major indices into the scene's
/// image, each with a value for `f`): the ray [`render`] takes a pixel's depth along. In
/// parallel; the results in the order of `pixels`.
pub(crate) fn map_centre_rays<R: Send>(
    scene: &Scene,
    options: RenderOptions,
    pixels: &[(u32, f32)],
    f: impl Fn(&Ray, f32, &mut RayStats) -> R + Sync,
) -> Result<(Vec<R>, RayStats)> {
    map_pixels(
        scene,
        options,
        pixels,
        |camera, tile, x, y, value, stats| {
            let ray = tile.ray(camera, x as f32 + 0.5, y as f32 + 0.5);
            f(&ray, value, stats)
        },
    )
}

/// `f(camera, tile, x, y, value, stats)` for each of `pixels` (row-major indices into the
/// scene's image, each with a value), with the camera and the whole image's tile the band loop
/// forms its rays with; in parallel, the results in the order of `pixels`.
fn map_pixels<R: Send>(
    scene: &Scene,
    options: RenderOptions,
    pixels: &[(u32, f32)],
    f: impl Fn(&Camera, &Tile, u32, u32, f32, &mut RayStats) -> R + Sync,
) -> Result<(Vec<R>, RayStats)> {
    let (width, height) = (scene.width, scene.height);
    let camera = scene.camera.with_aspect(width as f32 / height as f32);
    let pool = thread_pool(options.threads)?;
    let tile = Tile::whole(width, height);
    let chunks: Vec<(Vec<R>, RayStats)> = pool.install(|| {
        pixels
            .par_chunks(64)
            .map(|chunk| {
                let mut stats = RayStats::default();
                let results = chunk
                    .iter()
                    .map(|&(i, value)| f(&camera, &tile, i % width, i / width, value, &mut stats))
                    .collect();
                (results, stats)
            })
            .collect()
    });
    let mut results = Vec::with_capacity(pixels.len());
    let mut stats = RayStats::default();
    for (r, s) in chunks {
        results.extend(r);
        stats += s;
    }
    Ok((results, stats))
}

/// Each pixel's projection of the scene's volumes before the transfer function, row-major,
/// along the ray of sample `sample` of the pixel's (the ray [`render`] traces, with its
/// jitter) up to the nearest opaque surface, with no light grids (a projection is not
/// shaded). For a scene of projecting volumes, ray cast; `None` where a ray meets none.
pub(crate) fn render_projections(
    scene: &Scene,
    options: RenderOptions,
    sample: u32,
) -> Result<(Vec<Option<ProjectionPartial>>, RayStats)> {
    scene.validate()?;
    if scene.is_path_traced() {
        return Err(Error::Invalid(
            "projections before the transfer function are ray cast".into(),
        ));
    }
    let (width, height) = (scene.width, scene.height);
    let camera = scene.camera.with_aspect(width as f32 / height as f32);
    let pool = thread_pool(options.threads)?;
    let cache = LightGridCache::new();
    let base = TraceContext::new(scene, options.accel, &cache);
    let tile = Tile::whole(width, height);
    let rows: Vec<(Vec<Option<ProjectionPartial>>, RayStats)> = pool.install(|| {
        (0..height)
            .into_par_iter()
            .map(|y| {
                let mut stats = RayStats::default();
                let row = (0..width)
                    .map(|x| {
                        let sample = image_sample(width, (x, y), sample, scene.spp);
                        let ctx = TraceContext {
                            jitter: sample.jitter,
                            ..base
                        };
                        let ray = sample.ray(&camera, &tile, x, y);
                        stats.rays += 1;
                        // As the ray caster projects: up to the nearest opaque surface.
                        let range = Interval::POSITIVE;
                        let end = scene
                            .intersect_surfaces(&ray, range)
                            .map_or(range.max, |(hit, _)| hit.t);
                        project_ray(&ctx, &ray, Interval::new(range.min, end), &mut stats)
                    })
                    .collect();
                (row, stats)
            })
            .collect()
    });
    let mut partials = Vec::with_capacity(width as usize * height as usize);
    let mut stats = RayStats::default();
    for (row, s) in rows {
        partials.extend(row);
        stats += s;
    }
    Ok((partials, stats))
}

/// A pool of `threads` render threads (0: one per logical CPU).
pub(crate) fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Invalid(format!("cannot start render threads: {e}")))
}

/// Builds the light grids `cache` lacks (or holds for other inputs), one z-slice per task.
/// Each point is computed on its own, so the grids do not depend on the thread count; the
/// statistics are summed in slice order. Their memory is checked against what the process
/// may allocate before any is built.
fn build_light_grids(scene: &Scene, accel: Accel, cache: &mut LightGridCache) -> Result<RayStats> {
    let mut total = RayStats::default();
    let jobs = cache.stale(scene, accel);
    let bytes: u64 = jobs
        .iter()
        .map(|job| job.dims.iter().product::<usize>() as u64 * std::mem::size_of::<Rgb>() as u64)
        .sum();
    crate::io::memory::check_working_memory(bytes, || {
        format!("{} light grid(s) of the shadowed volumes need", jobs.len())
    })?;
    for job in jobs {
        let mut grid = LightGrid::new(scene.volumes[job.volume].light_grid_bounds(), job.dims);
        let slice_stats: Vec<RayStats> = grid
            .slices_mut()
            .collect::<Vec<_>>()
            .into_par_iter()
            .enumerate()
            .map(|(k, slice)| fill_slice(scene, job, k, slice, accel))
            .collect();
        for s in slice_stats {
            total += s;
        }
        cache.insert(job, grid);
    }
    Ok(total)
}
