//! Mirror surfaces in a sort-last render. A mirror's ray leaves the surface in its own
//! direction, so it meets the bricks in an order of its own, not the camera's. The surfaces
//! are replicated, so every rank finds the same mirror rays ([`mirror_rays`]: from each
//! pixel's mirror hit, bounce by bounce up to the scene's depth). Each rank marches every
//! mirror ray through its brick and finds its brick's shadow factors at the surface the ray
//! ends on; the rank that finishes the ray's pixel receives these from every rank, composites
//! the bricks front to back from the ray's origin, and where the ray terminates in a brick it
//! asks that brick's rank to march the ray again behind its true front (as the camera's rays
//! are, so the ray stops at the sample one process stops at). A projecting volume's bricks
//! give each mirror ray their projection before the transfer function instead, which the
//! pixel's rank merges in any order, as the camera's rays are merged
//! ([`projections`](super::projections)). The pixel's rank then shades the ends of the pixel's
//! mirror rays, deepest first, into what the pixel's mirror sees.

use super::radix_k::Traffic;
use super::surfaces::{hit_factors, image_tile, pixel_hit, shade_hit};
use super::wire::{from_bytes, to_bytes};
use super::{Comm, final_range};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::integrator::{
    LightGridCache, Projection, ProjectionPartial, RayStats, SurfaceEnd, TraceContext, project_ray,
    reflect, trace_layer_from,
};
use crate::math::{Interval, Ray, spawn_ray};
use crate::render::{RenderOptions, image_sample, thread_pool};
use crate::scene::Scene;
use crate::volume::{KdSplit, Lattice};
use rayon::prelude::*;
use std::ops::Range;

/// A ray from a mirror: the `depth`-th bounce of pixel `pixel`'s ray, whose volumes' sample
/// grid is offset by the camera sample's `jitter`.
#[derive(Clone, Copy, Debug)]
pub(super) struct MirrorRay {
    pixel: usize,
    ray: Ray,
    depth: u32,
    jitter: f32,
}

/// Every mirror ray of sample `s` of the image's pixels, in pixel order and by depth within a
/// pixel: the rays one process traces from the mirror hits of the camera's rays and of mirror
/// rays, up to the scene's depth.
pub(super) fn mirror_rays(scene: &Scene, s: u32) -> Vec<MirrorRay> {
    let tile = image_tile(scene);
    let pixels = tile.width as usize * tile.height as usize;
    let mut rays = Vec::new();
    for pixel in 0..pixels {
        let Some((mut ray, mut hit, mut material)) = pixel_hit(scene, &tile, pixel, s) else {
            continue;
        };
        let (x, y) = (pixel as u32 % tile.width, pixel as u32 / tile.width);
        let jitter = image_sample(tile.width, (x, y), s, scene.spp()).jitter;
        let mut depth = 0;
        while material.reflect > 0.0 && depth < scene.max_depth() {
            let dir = reflect(ray.dir, hit.shading_normal);
            ray = spawn_ray(hit.point, hit.normal, dir);
            depth += 1;
            rays.push(MirrorRay {
                pixel,
                ray,
                depth,
                jitter,
            });
            match scene.intersect_surfaces(&ray, Interval::POSITIVE) {
                Some((h, m)) => (hit, material) = (h, m),
                None => break,
            }
        }
    }
    rays
}

/// What a brick gives a mirror ray ahead of its shadow factors.
#[derive(Clone, Copy, Debug)]
enum PartKind {
    /// Its colour and transmittance along the ray, composited in the ray's brick order.
    Composited,
    /// Its projection before the transfer function (the value, the count and the kept chord,
    /// each `f64` as the bits of two `f32`s), merged in any order.
    Projected(Projection),
}

impl PartKind {
    /// The kind of `scene`'s one volume.
    fn of(scene: &Scene) -> Self {
        match Projection::of(scene.volumes()[0].material().mode()) {
            Some(projection) => PartKind::Projected(projection),
            None => PartKind::Composited,
        }
    }

    /// Its floats.
    fn len(self) -> usize {
        match self {
            PartKind::Composited => 4,
            PartKind::Projected(_) => 6,
        }
    }
}

/// Floats a rank sends per mirror ray: the brick's [`PartKind`] part along it, then its
/// shadow factor per light at the surface the ray ends on.
fn part_len(scene: &Scene) -> usize {
    PartKind::of(scene).len() + scene.lights().len()
}

/// `values` as the bits of two `f32`s each, high half first.
fn put_f64s(out: &mut [f32], values: [f64; 3]) {
    for (pair, v) in out.chunks_exact_mut(2).zip(values) {
        let bits = v.to_bits();
        pair[0] = f32::from_bits((bits >> 32) as u32);
        pair[1] = f32::from_bits(bits as u32);
    }
}

/// The three `f64`s [`put_f64s`] put in `part`.
fn get_f64s(part: &[f32]) -> [f64; 3] {
    let f = |k: usize| {
        let (hi, lo) = (part[2 * k].to_bits(), part[2 * k + 1].to_bits());
        f64::from_bits((u64::from(hi) << 32) | u64::from(lo))
    };
    [f(0), f(1), f(2)]
}

/// The context of `ray`'s march: its camera sample's jitter, surfaces left to the caller.
fn ray_context<'a>(base: &TraceContext<'a>, ray: &MirrorRay) -> TraceContext<'a> {
    TraceContext {
        jitter: ray.jitter,
        surfaces: SurfaceEnd::Defer,
        ..*base
    }
}

/// This rank's part of every mirror ray ([`part_len`] floats each).
fn brick_parts(
    scene: &Scene,
    options: RenderOptions,
    grids: &LightGridCache,
    rays: &[MirrorRay],
) -> Result<(Vec<f32>, RayStats)> {
    let kind = PartKind::of(scene);
    let len = part_len(scene);
    let mut parts = vec![1.0f32; rays.len() * len];
    let base = TraceContext::new(scene, options.accel, grids);
    let stats = thread_pool(options.threads)?.install(|| {
        parts
            .par_chunks_mut(len)
            .zip(rays.par_iter())
            .map(|(out, r)| {
                let mut stats = RayStats::default();
                let ctx = ray_context(&base, r);
                let range = Interval::POSITIVE;
                let end = scene.intersect_surfaces(&r.ray, range);
                match kind {
                    PartKind::Composited => {
                        let layer = trace_layer_from(&ctx, &r.ray, range, r.depth, &mut stats, 0.0);
                        let c = layer.color;
                        out[..4].copy_from_slice(&[c.x, c.y, c.z, 1.0 - layer.alpha]);
                    }
                    PartKind::Projected(projection) => {
                        // As one process projects: up to the nearest opaque surface.
                        let t_end = end.map_or(range.max, |(hit, _)| hit.t);
                        let segment = Interval::new(range.min, t_end);
                        let p = project_ray(&ctx, &r.ray, segment, &mut stats)
                            .unwrap_or_else(|| ProjectionPartial::empty(projection));
                        put_f64s(&mut out[..6], [p.value, p.summed as f64, p.chord]);
                    }
                }
                if let Some((hit, material)) = end {
                    let factors = &mut out[kind.len()..];
                    hit_factors(&base, (&r.ray, &hit, material), factors, &mut stats);
                }
                stats
            })
            .reduce(RayStats::default, |mut a, b| {
                a += b;
                a
            })
    });
    Ok((parts, stats))
}

/// The state of one mirror ray's compositing at its pixel's rank.
#[derive(Clone, Copy, Debug)]
struct RayComposite {
    color: Rgb,
    transmittance: f32,
    /// The position in the ray's brick order to composite next.
    next: usize,
    /// Whether the ray terminated.
    terminated: bool,
}

/// What the pixels `range` (this rank's finished pixels, of a render whose ranks finish
/// `final_range` at `position_of`) see in their mirrors, one entry a pixel of the range
/// (`None` for pixels without a mirror). Every rank calls it. `split` and `whole` are the
/// k-d split and the whole volume's lattice.
#[allow(clippy::too_many_arguments)]
pub(super) fn mirror_colors(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    (grids, s): (&LightGridCache, u32),
    (split, whole): (&KdSplit, &Lattice),
    position_of: &[usize],
    range: Range<usize>,
) -> Result<(Vec<Option<Rgb>>, Traffic, RayStats)> {
    let (rank, n) = (comm.rank(), comm.size());
    let rays = mirror_rays(scene, s);
    let mut traffic = Traffic::default();
    let (parts, mut stats) = brick_parts(scene, options, grids, &rays)?;
    let kind = PartKind::of(scene);
    let len = part_len(scene);
    let pixels = scene.width() as usize * scene.height() as usize;
    // The mirror rays each rank finishes: a run of the list, which is in pixel order.
    let owned = |r: usize| {
        let p = final_range(position_of[r], n, pixels);
        rays.partition_point(|m| m.pixel < p.start)..rays.partition_point(|m| m.pixel < p.end)
    };
    let mine = owned(rank);
    let others: Vec<usize> = (0..n).filter(|&r| r != rank).collect();

    // Every rank's parts of this rank's rays.
    let bytes: Vec<Vec<u8>> = (0..n)
        .map(|r| {
            let o = owned(r);
            to_bytes(&parts[o.start * len..o.end * len])
        })
        .collect();
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &bytes[r][..])).collect();
    let received = exchange(comm, &sends, &others, &mut traffic)?;
    let mut of_rank: Vec<Vec<f32>> = Vec::with_capacity(n);
    let mut received = received.into_iter();
    for r in 0..n {
        of_rank.push(if r == rank {
            parts[mine.start * len..mine.end * len].to_vec()
        } else {
            from_bytes(
                &received.next().unwrap_or_default(),
                mine.len() * len,
                "mirror rays",
            )?
        });
    }

    let parts = RayParts {
        rays: &rays,
        mine: mine.clone(),
        of_rank: &of_rank,
        len,
    };
    let states = match kind {
        PartKind::Composited => {
            let bricks = (split, whole);
            composite_in_order(
                comm,
                (scene, options, grids),
                bricks,
                &parts,
                &mut traffic,
                &mut stats,
            )?
        }
        PartKind::Projected(projection) => merge_projections(scene, projection, &parts),
    };

    // The ends of each pixel's mirror rays, deepest first.
    let ctx = TraceContext::new(scene, options.accel, grids);
    let head = kind.len();
    let mut seen = vec![None; range.len()];
    let mut k = mine.len();
    let mut behind: Option<Rgb> = None;
    while k > 0 {
        k -= 1;
        let m = &rays[mine.start + k];
        let state = &states[k];
        let end = if state.terminated {
            Rgb::ZERO
        } else {
            match scene.intersect_surfaces(&m.ray, Interval::POSITIVE) {
                Some((hit, material)) => {
                    let passed: Vec<f32> = (head..len)
                        .map(|l| (0..n).map(|r| of_rank[r][k * len + l]).product())
                        .collect();
                    let local = shade_hit(&ctx, (&m.ray, &hit, material), &passed, &mut stats);
                    let deeper = k + 1 < mine.len() && rays[mine.start + k + 1].pixel == m.pixel;
                    match behind.filter(|_| deeper) {
                        Some(b) => local * (1.0 - material.reflect) + b * material.reflect,
                        None => local,
                    }
                }
                None => scene.background(),
            }
        };
        let color = state.color + end * state.transmittance;
        if m.depth == 1 {
            seen[m.pixel - range.start] = Some(color);
        }
        behind = Some(color);
    }
    Ok((seen, traffic, stats))
}

/// Every rank's parts of the mirror rays this rank finishes.
struct RayParts<'a> {
    /// Every mirror ray, in pixel order.
    rays: &'a [MirrorRay],
    /// The run of `rays` this rank finishes.
    mine: Range<usize>,
    /// Per rank, its parts of the rays of `mine` ([`part_len`] floats each).
    of_rank: &'a [Vec<f32>],
    /// Floats per part.
    len: usize,
}

/// Each of this rank's mirror rays of a projecting volume: the bricks' projections merged and
/// mapped through the transfer function, a layer opaque once past the termination, as the
/// camera's rays are.
fn merge_projections(scene: &Scene, projection: Projection, parts: &RayParts) -> Vec<RayComposite> {
    let volume = &scene.volumes()[0];
    let termination = volume.material().termination();
    let len = parts.len;
    (0..parts.mine.len())
        .map(|k| {
            let mut merged = ProjectionPartial::empty(projection);
            for of_rank in parts.of_rank {
                let [value, summed, chord] = get_f64s(&of_rank[k * len..k * len + 6]);
                merged.merge(&ProjectionPartial {
                    value,
                    summed: summed as u64,
                    chord,
                    ..merged
                });
            }
            let (color, alpha) = merged.layer(volume).unwrap_or((Rgb::ZERO, 0.0));
            let terminated = alpha > termination;
            RayComposite {
                color: color * alpha,
                transmittance: if terminated { 0.0 } else { 1.0 - alpha },
                next: parts.of_rank.len(),
                terminated,
            }
        })
        .collect()
}

/// Each of this rank's mirror rays composited front to back from its origin over the bricks'
/// parts, up to the brick it terminates in, which marches it again behind its front (every
/// rank answers the others' requests).
fn composite_in_order(
    comm: &dyn Comm,
    (scene, options, grids): (&Scene, RenderOptions, &LightGridCache),
    (split, whole): (&KdSplit, &Lattice),
    parts: &RayParts,
    traffic: &mut Traffic,
    stats: &mut RayStats,
) -> Result<Vec<RayComposite>> {
    let (rank, n) = (comm.rank(), comm.size());
    let (rays, mine, of_rank, len) = (parts.rays, parts.mine.clone(), parts.of_rank, parts.len);
    let others: Vec<usize> = (0..n).filter(|&r| r != rank).collect();
    // Front to back from each ray's origin, up to the brick the ray terminates in.
    let termination = scene.volumes()[0].material().termination();
    let orders: Vec<Vec<usize>> = rays[mine.clone()]
        .iter()
        .map(|m| split.front_to_back(whole.lattice_from_world(m.ray.origin)))
        .collect();
    let mut states: Vec<RayComposite> = vec![
        RayComposite {
            color: Rgb::ZERO,
            transmittance: 1.0,
            next: 0,
            terminated: false,
        };
        mine.len()
    ];
    // requests[b]: (ray index in the list, front opacity) for rank b to march again.
    let mut requests: Vec<Vec<f32>> = vec![Vec::new(); n];
    let mut asked: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (k, state) in states.iter_mut().enumerate() {
        if let Some(b) =
            composite_until_termination(state, &orders[k], of_rank, k, len, termination)
        {
            // The ray's index travels as the bits of a u32.
            let index = f32::from_bits(u32::try_from(mine.start + k).unwrap_or(u32::MAX));
            requests[b].extend_from_slice(&[index, 1.0 - state.transmittance]);
            asked[b].push(k);
        }
    }

    // The marches behind their fronts: requests out, answers (colour, alpha) back.
    let request_bytes: Vec<Vec<u8>> = requests.iter().map(|r| to_bytes(r)).collect();
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &request_bytes[r][..])).collect();
    let incoming = exchange(comm, &sends, &others, traffic)?;
    let base = TraceContext::new(scene, options.accel, grids);
    let answer = |asks: &[f32], stats: &mut RayStats| -> Result<Vec<f32>> {
        let mut out = Vec::with_capacity(asks.len() * 2);
        for pair in asks.chunks_exact(2) {
            let index = pair[0].to_bits() as usize;
            let r = rays.get(index).ok_or_else(|| {
                Error::Invalid(format!(
                    "a request for mirror ray {index} of {}",
                    rays.len()
                ))
            })?;
            let ctx = ray_context(&base, r);
            let layer = trace_layer_from(&ctx, &r.ray, Interval::POSITIVE, r.depth, stats, pair[1]);
            let c = layer.color;
            out.extend_from_slice(&[c.x, c.y, c.z, layer.alpha]);
        }
        Ok(out)
    };
    let mut answers: Vec<Vec<u8>> = vec![Vec::new(); n];
    let mut incoming = incoming.into_iter();
    for r in 0..n {
        let asks = if r == rank {
            requests[rank].clone()
        } else {
            let b = incoming.next().unwrap_or_default();
            from_bytes(&b, b.len() / 4, "requests")?
        };
        answers[r] = to_bytes(&answer(&asks, stats)?);
    }
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &answers[r][..])).collect();
    let replies = exchange(comm, &sends, &others, traffic)?;
    let mut replies = replies.into_iter();
    for b in 0..n {
        let values = if b == rank {
            from_bytes(&answers[rank], asked[rank].len() * 4, "answers")?
        } else {
            from_bytes(
                &replies.next().unwrap_or_default(),
                asked[b].len() * 4,
                "answers",
            )?
        };
        for (&k, v) in asked[b].iter().zip(values.chunks_exact(4)) {
            let state = &mut states[k];
            // The march behind the front weighs its colour by the front's transmittance and
            // reports the total opacity.
            state.color += Rgb::new(v[0], v[1], v[2]);
            state.next += 1;
            if v[3] >= 1.0 {
                state.terminated = true;
            } else {
                state.transmittance = 1.0 - v[3];
                // Not terminated after all (rounding): the bricks behind follow as they are,
                // with no termination left to find.
                composite_until_termination(state, &orders[k], of_rank, k, len, f32::INFINITY);
            }
        }
    }
    Ok(states)
}

/// Composites the bricks' parts of ray `k` (`of_rank[b][k * len ..]`) into `state` in
/// `order`, from `state.next`; returns the brick the ray terminates in (opacity past
/// `termination`), which must march it again behind its front, or `None` when it passed
/// every brick.
fn composite_until_termination(
    state: &mut RayComposite,
    order: &[usize],
    of_rank: &[Vec<f32>],
    k: usize,
    len: usize,
    termination: f32,
) -> Option<usize> {
    while state.next < order.len() && !state.terminated {
        let b = order[state.next];
        let p = &of_rank[b][k * len..k * len + 4];
        if 1.0 - state.transmittance * p[3] > termination {
            return Some(b);
        }
        state.color += Rgb::new(p[0], p[1], p[2]) * state.transmittance;
        state.transmittance *= p[3];
        state.next += 1;
    }
    None
}

/// `comm.exchange`, with the traffic counted.
fn exchange(
    comm: &dyn Comm,
    sends: &[(usize, &[u8])],
    from: &[usize],
    traffic: &mut Traffic,
) -> Result<Vec<Vec<u8>>> {
    let received = comm.exchange(sends, from)?;
    traffic.messages += sends.len() as u64;
    traffic.bytes_sent += sends.iter().map(|(_, b)| b.len() as u64).sum::<u64>();
    traffic.bytes_received += received.iter().map(|b| b.len() as u64).sum::<u64>();
    Ok(received)
}
