//! Opaque surfaces in a sort-last render. Every rank holds all of the scene's surfaces, and a
//! brick's march ends at the nearest one, which its partial image leaves out
//! ([`SurfaceEnd::Defer`]). The light that reaches a surface hit crosses the bricks of
//! several ranks, so shading waits for all of them: each rank finds its brick's grey
//! transmittance along every shadow ray ([`brick_transmittances`]), the ranks multiply these
//! per pixel and light, each receiving the products of the pixels it finishes
//! ([`product_scatter`]), and each rank shades the surfaces of those pixels and lays them
//! behind the composited volumes ([`lay_surfaces`]), as one process lays the exit colour
//! behind the volumes in front of it.
//!
//! The products are one process's shadow rays: the bricks' segments of a shadow ray are its
//! whole segment cut at the bricks' faces, sampled on the ray's one grid, and a product falls
//! to the early-out cutoff exactly when one process's march would stop.

use super::radix_k::Traffic;
use super::wire::{from_bytes, to_bytes};
use super::{Comm, PartialImage, final_range};
use crate::color::Rgb;
use crate::error::Result;
use crate::geometry::Hit;
use crate::integrator::{
    LightGridCache, RayStats, TraceContext, continues_before, grey_volume_transmittance,
    light_passed, shade_local_with,
};
use crate::material::Material;
use crate::math::{Interval, Ray};
use crate::render::tile_cull::Tile;
use crate::render::{RenderOptions, image_sample, thread_pool};
use crate::scene::Scene;
use rayon::prelude::*;
use std::ops::Range;

/// The ray of sample `s` of pixel `i` of the whole image `tile`: the render loop's ray, through
/// the centre at one sample per pixel.
pub(super) fn pixel_ray(scene: &Scene, tile: &Tile, i: usize, s: u32) -> Ray {
    let camera = scene
        .camera()
        .with_aspect(tile.width as f32 / tile.height as f32);
    let (x, y) = (i as u32 % tile.width, i as u32 / tile.width);
    image_sample(tile.width, (x, y), s, scene.spp()).ray(&camera, tile, x, y)
}

/// [`pixel_ray`] and the nearest surface it meets.
pub(super) fn pixel_hit<'s>(
    scene: &'s Scene,
    tile: &Tile,
    i: usize,
    s: u32,
) -> Option<(Ray, Hit, &'s Material)> {
    let ray = pixel_ray(scene, tile, i, s);
    let (hit, material) = scene.intersect_surfaces(&ray, Interval::POSITIVE)?;
    Some((ray, hit, material))
}

/// The whole image as one tile.
pub(super) fn image_tile(scene: &Scene) -> Tile {
    Tile::whole(scene.width(), scene.height())
}

/// Per pixel and light (pixel-major, `lights` values a pixel), the grey transmittance of this
/// rank's brick (the scene's one volume) along the shadow ray from the surface hit of the
/// pixel's sample `s` towards the light: 0 where a surface blocks the light, 1 where the pixel
/// has no surface, the light does not reach the hit's lit side, or the ray misses the brick.
pub(super) fn brick_transmittances(
    scene: &Scene,
    options: RenderOptions,
    s: u32,
) -> Result<(Vec<f32>, RayStats)> {
    let lights = scene.lights().len();
    let tile = image_tile(scene);
    let pixels = tile.width as usize * tile.height as usize;
    let mut factors = vec![1.0f32; pixels * lights];
    if lights == 0 {
        return Ok((factors, RayStats::default()));
    }
    let cache = LightGridCache::new();
    let ctx = TraceContext::new(scene, options.accel, &cache);
    let row = tile.width as usize * lights;
    let stats = thread_pool(options.threads)?.install(|| {
        factors
            .par_chunks_mut(row)
            .enumerate()
            .map(|(y, out)| {
                let mut stats = RayStats::default();
                for x in 0..tile.width as usize {
                    let i = y * tile.width as usize + x;
                    let Some((ray, hit, material)) = pixel_hit(scene, &tile, i, s) else {
                        continue;
                    };
                    let out = &mut out[x * lights..(x + 1) * lights];
                    hit_factors(&ctx, (&ray, &hit, material), out, &mut stats);
                }
                stats
            })
            .reduce(RayStats::default, |mut a, b| {
                a += b;
                a
            })
    });
    Ok((factors, stats))
}

/// Into `out` (one value a light), this rank's brick's grey transmittance along the shadow
/// ray from the surface hit `hit` of `ray` towards each light one process's shading sends one
/// to: 0 where a surface blocks the light, 1 where the ray misses the brick; lights it sends
/// none to are left as they are.
pub(super) fn hit_factors(
    ctx: &TraceContext,
    (ray, hit, material): (&Ray, &Hit, &Material),
    out: &mut [f32],
    stats: &mut RayStats,
) {
    let scene = ctx.scene;
    let volume = &scene.volumes()[0];
    let mut shadow = |light: usize, shadow: &Ray, range: Interval, s: &mut _| {
        out[light] = if scene.occluded(shadow, range) {
            0.0
        } else {
            let segment = volume.ray_interval(shadow, range);
            if segment.is_empty() {
                1.0
            } else {
                let part = (
                    segment,
                    continues_before(volume, shadow, range, segment, 0.0),
                );
                grey_volume_transmittance(volume, shadow, part, ctx.accel, s)
            }
        };
        Rgb::ONE
    };
    shade_local_with(ctx, hit, material, ray.dir, stats, &mut shadow);
}

/// The local colour one process's shading gives `hit` (of `ray`) with the light `passed`
/// lets through (the products of the bricks' factors, one a light).
pub(super) fn shade_hit(
    ctx: &TraceContext,
    (ray, hit, material): (&Ray, &Hit, &Material),
    passed: &[f32],
    stats: &mut RayStats,
) -> Rgb {
    let volume = &ctx.scene.volumes()[0];
    let mut shadow =
        |light: usize, _: &Ray, _: Interval, _: &mut _| light_passed(volume, passed[light]);
    shade_local_with(ctx, hit, material, ray.dir, stats, &mut shadow)
}

/// The products over all ranks of `factors` (`per_pixel` values a pixel of an image of
/// `pixels`), for the pixels this rank finishes ([`final_range`] at its position,
/// `position_of[r]` being rank `r`'s): every rank sends each other rank its factors of that
/// rank's pixels. The factors are multiplied in rank order, so the products do not depend on
/// the order messages arrive in.
pub(super) fn product_scatter(
    comm: &dyn Comm,
    factors: &[f32],
    per_pixel: usize,
    position_of: &[usize],
) -> Result<(Vec<f32>, Traffic)> {
    let (rank, n) = (comm.rank(), comm.size());
    let pixels = factors.len().checked_div(per_pixel).unwrap_or(0);
    let values = |r: usize| {
        let range = final_range(position_of[r], n, pixels);
        range.start * per_pixel..range.end * per_pixel
    };
    let bytes: Vec<Vec<u8>> = (0..n)
        .map(|r| {
            if r == rank {
                Vec::new()
            } else {
                to_bytes(&factors[values(r)])
            }
        })
        .collect();
    let others: Vec<usize> = (0..n).filter(|&r| r != rank).collect();
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &bytes[r][..])).collect();
    let received = comm.exchange(&sends, &others)?;
    let mine = values(rank);
    let mut traffic = Traffic {
        messages: others.len() as u64,
        ..Traffic::default()
    };
    for (_, b) in &sends {
        traffic.bytes_sent += b.len() as u64;
    }
    let products = rank_order_products(
        (rank, n),
        &factors[mine],
        received,
        &mut traffic,
        "shadow factors",
    )?;
    Ok((products, traffic))
}

/// The products of every rank's factors, multiplied in rank order so that they do not depend
/// on the order messages arrive in: this rank's `own`, and the others' `received` (in the
/// order of the ranks other than this one, each as many factors as `own`), the bytes they
/// took counted in `traffic`.
pub(super) fn rank_order_products(
    (rank, n): (usize, usize),
    own: &[f32],
    received: Vec<Vec<u8>>,
    traffic: &mut Traffic,
    what: &str,
) -> Result<Vec<f32>> {
    let mut products = vec![1.0f32; own.len()];
    let mut received = received.into_iter();
    for r in 0..n {
        let from_r = if r == rank {
            own.to_vec()
        } else {
            let b = received.next().unwrap_or_default();
            traffic.bytes_received += b.len() as u64;
            from_bytes(&b, own.len(), &format!("{what} from rank {r}"))?
        };
        for (p, f) in products.iter_mut().zip(from_r) {
            *p *= f;
        }
    }
    Ok(products)
}

/// Shades the surfaces of sample `s` of the pixels `range` (those this rank finished
/// compositing, in `partial`) with the light `products` let through (per pixel of the range
/// and light), and what a mirror's ray sees (`mirrors`, per pixel of the range), and lays each
/// behind the volumes in front of it; a pixel whose ray terminated in a volume shows no
/// surface.
pub(super) fn lay_surfaces(
    scene: &Scene,
    options: RenderOptions,
    (range, s): (Range<usize>, u32),
    products: &[f32],
    mirrors: &[Option<Rgb>],
    partial: &mut PartialImage,
) -> Result<RayStats> {
    let lights = scene.lights().len();
    let tile = image_tile(scene);
    let cache = LightGridCache::new();
    let ctx = TraceContext::new(scene, options.accel, &cache);
    let start = range.start;
    let color = &mut partial.color[range.clone()];
    let transmittance = &mut partial.transmittance[range];
    let stats = thread_pool(options.threads)?.install(|| {
        color
            .par_iter_mut()
            .zip(transmittance.par_iter_mut())
            .enumerate()
            .map(|(k, (c, t))| {
                let mut stats = RayStats::default();
                if *t == 0.0 {
                    return stats;
                }
                let Some((ray, hit, material)) = pixel_hit(scene, &tile, start + k, s) else {
                    return stats;
                };
                let passed = &products[k * lights..(k + 1) * lights];
                let local = shade_hit(&ctx, (&ray, &hit, material), passed, &mut stats);
                // A mirror adds what its ray sees (`super::mirrors`).
                let surface = match mirrors[k] {
                    Some(seen) => local * (1.0 - material.reflect) + seen * material.reflect,
                    None => local,
                };
                (*c, *t) = (*c + surface * *t, 0.0);
                stats
            })
            .reduce(RayStats::default, |mut a, b| {
                a += b;
                a
            })
    });
    Ok(stats)
}
