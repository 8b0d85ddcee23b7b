//! Isosurfaces in a sort-last render. A brick finds the crossings in its part of each camera
//! ray (the first one seeded with the sample a step before, in the brick in front, so a
//! crossing between bricks is found by the brick behind and by no other), and the
//! front-to-back composite of the bricks' transmittances is the ray's: each translucent
//! crossing keeps `1 - opacity` of it, an opaque one none. What the composite cannot give is
//! the light at a crossing, whose shadow rays leave the brick. So once the ranks know the
//! transmittance in front of their bricks, each rank walks its crossings again behind that
//! front, up to the first opaque one or to where the opacity passes the termination (as one
//! process's ray stops there), and sends every other rank those it keeps; every rank finds its
//! brick's transmittance along their shadow rays, sends it back, and each rank shades its
//! crossings with the products, in rank order, and sums them with the weights of the walk
//! before the colours are composited. (The brick's own render leaves its crossings unshaded,
//! [`SurfaceEnd::Defer`](crate::integrator::SurfaceEnd).)

use super::Comm;
use super::partial::PartialImage;
use super::radix_k::Traffic;
use super::surfaces::{hit_factors, image_tile, pixel_ray, rank_order_products, shade_hit};
use super::wire::{from_bytes, to_bytes};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::geometry::Hit;
use crate::integrator::{LightGridCache, RayStats, TraceContext, isosurface_crossings};
use crate::math::Vec3;
use crate::render::{RenderOptions, image_sample, thread_pool};
use crate::scene::Scene;
use rayon::prelude::*;

/// Floats a crossing takes on the wire: its pixel and material (as bits), `t` and normal.
const CROSSING_LEN: usize = 6;

/// A visible crossing of this rank's brick: the pixel, the hit on its camera ray, the index
/// of the surface material, and the weight of its shaded colour in the brick's partial
/// colour (which holds what the brick adds as if nothing lay in front).
#[derive(Clone, Copy, Debug)]
struct Crossing {
    pixel: usize,
    hit: Hit,
    material: usize,
    weight: f32,
}

/// Shades this rank's isosurface crossings of sample `s` that the bricks in front let be seen
/// (`front`, the transmittance in front of the brick per pixel) with the light that every
/// brick lets through to them, into `partial`; a pixel terminated in front gets nothing from
/// the brick, and one that terminates in it nothing from those behind. Every rank calls it;
/// returns the traffic and the rays traced.
pub(super) fn shade_visible_crossings(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    (front, s): (&[f32], u32),
    partial: &mut PartialImage,
) -> Result<(Traffic, RayStats)> {
    let (rank, n) = (comm.rank(), comm.size());
    let lights = scene.lights().len();
    let cache = LightGridCache::new();
    let base = TraceContext::new(scene, options.accel, &cache);
    let pool = thread_pool(options.threads)?;
    let (mine, mut stats) = visible_crossings(scene, &base, &pool, (front, s), partial);

    // Every rank's visible crossings, to every rank.
    let others: Vec<usize> = (0..n).filter(|&r| r != rank).collect();
    let encoded = to_bytes(&encode(&mine));
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &encoded[..])).collect();
    let received = comm.exchange(&sends, &others)?;
    let mut traffic = Traffic {
        messages: others.len() as u64,
        bytes_sent: (encoded.len() * others.len()) as u64,
        ..Traffic::default()
    };
    let pixels = partial.len();
    let mut theirs = Vec::with_capacity(others.len());
    for (&r, bytes) in others.iter().zip(&received) {
        traffic.bytes_received += bytes.len() as u64;
        theirs.push(decode(scene, bytes, (pixels, s), r)?);
    }

    // This brick's light for each rank's crossings, back to that rank.
    let factors = |crossings: &[Crossing], stats: &mut RayStats| {
        brick_factors(scene, &base, &pool, s, crossings, stats)
    };
    let back: Vec<Vec<u8>> = theirs
        .iter()
        .map(|c| to_bytes(&factors(c, &mut stats)))
        .collect();
    let sends: Vec<(usize, &[u8])> = others
        .iter()
        .zip(&back)
        .map(|(&r, b)| (r, &b[..]))
        .collect();
    let received = comm.exchange(&sends, &others)?;
    traffic.messages += others.len() as u64;
    traffic.bytes_sent += back.iter().map(|b| b.len() as u64).sum::<u64>();

    // The products, in rank order, then the shading.
    let own = factors(&mine, &mut stats);
    let products =
        rank_order_products((rank, n), &own, received, &mut traffic, "isosurface light")?;
    let tile = image_tile(scene);
    let shaded: Vec<(Rgb, RayStats)> = pool.install(|| {
        mine.par_iter()
            .enumerate()
            .map(|(k, c)| {
                let mut stats = RayStats::default();
                let ray = pixel_ray(scene, &tile, c.pixel, s);
                let material = &scene.materials()[c.material];
                let passed = &products[k * lights..(k + 1) * lights];
                let color = shade_hit(&base, (&ray, &c.hit, material), passed, &mut stats);
                (color, stats)
            })
            .collect()
    });
    // In front-to-back order, as one process's ray adds them.
    for (c, (color, st)) in mine.iter().zip(shaded) {
        partial.color[c.pixel] += color * c.weight;
        stats += st;
    }
    Ok((traffic, stats))
}

/// This brick's crossings of sample `s` that its pixels show behind their front, in pixel
/// order and front to back along each ray; the pixels' colour and transmittance in `partial`
/// made what the brick adds behind that front (no colour yet where it shows crossings, full
/// transmittance where the ray terminated in front, none where it ends in the brick).
fn visible_crossings(
    scene: &Scene,
    base: &TraceContext,
    pool: &rayon::ThreadPool,
    (front, s): (&[f32], u32),
    partial: &mut PartialImage,
) -> (Vec<Crossing>, RayStats) {
    let tile = image_tile(scene);
    let termination = scene.volumes()[0].material().termination();
    let walked: Vec<(usize, Vec<Crossing>, f32, RayStats)> = pool.install(|| {
        (0..partial.len())
            .into_par_iter()
            .filter(|&pixel| partial.transmittance[pixel] < 1.0)
            // One list of crossings per worker, emptied into each pixel's (no allocation
            // where a pixel shows none).
            .map_init(Vec::new, |seen, pixel| {
                let mut stats = RayStats::default();
                let tf = front[pixel];
                if tf == 0.0 || 1.0 - tf > termination {
                    // One process's ray stopped in front: the brick counts for nothing.
                    return (pixel, Vec::new(), 1.0, stats);
                }
                let (x, y) = (pixel as u32 % tile.width, pixel as u32 / tile.width);
                let ctx = TraceContext {
                    jitter: image_sample(tile.width, (x, y), s, scene.spp()).jitter,
                    ..*base
                };
                let ray = pixel_ray(scene, &tile, pixel, s);
                seen.clear();
                let ended = isosurface_crossings(&ctx, &ray, 1.0 - tf, seen, &mut stats);
                // The weights are behind the front; the partial colour is as if none lay there.
                let crossings = seen
                    .drain(..)
                    .map(|c| Crossing {
                        pixel,
                        hit: c.hit,
                        material: c.material,
                        weight: c.weight / tf,
                    })
                    .collect();
                let t = if ended {
                    0.0
                } else {
                    partial.transmittance[pixel]
                };
                (pixel, crossings, t, stats)
            })
            .collect()
    });
    let mut stats = RayStats::default();
    let mut crossings = Vec::new();
    for (pixel, found, t, st) in walked {
        stats += st;
        (partial.color[pixel], partial.transmittance[pixel]) = (Rgb::ZERO, t);
        crossings.extend(found);
    }
    (crossings, stats)
}

/// Per crossing and light, this brick's transmittance along the crossing's shadow rays
/// ([`hit_factors`]; 1 for a light its shading sends no ray to).
fn brick_factors(
    scene: &Scene,
    base: &TraceContext,
    pool: &rayon::ThreadPool,
    s: u32,
    crossings: &[Crossing],
    stats: &mut RayStats,
) -> Vec<f32> {
    let lights = scene.lights().len();
    let tile = image_tile(scene);
    let mut factors = vec![1.0f32; crossings.len() * lights];
    if lights == 0 {
        return factors;
    }
    let found: RayStats = pool.install(|| {
        factors
            .par_chunks_mut(lights)
            .zip(crossings.par_iter())
            .map(|(out, c)| {
                let mut stats = RayStats::default();
                let ray = pixel_ray(scene, &tile, c.pixel, s);
                let material = &scene.materials()[c.material];
                hit_factors(base, (&ray, &c.hit, material), out, &mut stats);
                stats
            })
            .reduce(RayStats::default, |mut a, b| {
                a += b;
                a
            })
    });
    *stats += found;
    factors
}

/// `crossings` on the wire: pixel and material as bits, `t`, the normal.
fn encode(crossings: &[Crossing]) -> Vec<f32> {
    crossings
        .iter()
        .flat_map(|c| {
            let n = c.hit.normal;
            [
                f32::from_bits(c.pixel as u32),
                f32::from_bits(c.material as u32),
                c.hit.t,
                n.x,
                n.y,
                n.z,
            ]
        })
        .collect()
}

/// The crossings of sample `s` rank `rank` sent: in pixel order, each with a pixel of an
/// image of `pixels` and a material the scene has; the hit lies on the pixel's camera ray at
/// `t`, where the sender found it. (The weight stays with the sender.)
fn decode(
    scene: &Scene,
    bytes: &[u8],
    (pixels, s): (usize, u32),
    rank: usize,
) -> Result<Vec<Crossing>> {
    let what = format!("isosurface crossings from rank {rank}");
    let count = bytes.len() / (4 * CROSSING_LEN);
    let values = from_bytes(bytes, count * CROSSING_LEN, &what)?;
    let tile = image_tile(scene);
    let mut crossings: Vec<Crossing> = Vec::with_capacity(count);
    for v in values.chunks_exact(CROSSING_LEN) {
        let (pixel, material) = (v[0].to_bits() as usize, v[1].to_bits() as usize);
        if pixel >= pixels || material >= scene.materials().len() {
            return Err(Error::Invalid(format!(
                "{what}: pixel {pixel} or material {material} out of range"
            )));
        }
        if crossings.last().is_some_and(|c| c.pixel > pixel) {
            return Err(Error::Invalid(format!(
                "{what}: pixel {pixel} out of order"
            )));
        }
        let t = v[2];
        let ray = pixel_ray(scene, &tile, pixel, s);
        crossings.push(Crossing {
            pixel,
            hit: Hit::flat(t, ray.at(t), Vec3::new(v[3], v[4], v[5])),
            material,
            weight: 0.0,
        });
    }
    Ok(crossings)
}
