//! Self-shadowing in a sort-last render: a light grid's shadow rays cross the bricks of
//! several ranks. A grid is small (by default about 65 points along the volume's longest
//! axis, whatever the data's size), so every rank holds all of it: each rank finds its
//! brick's grey transmittance along every point's shadow ray, the ranks multiply these point
//! by point ([`all_reduce_product`]), and each rank turns the products into the grid one
//! process builds, at every point a lookup can read.
//!
//! One process leaves dark the points no visible sample can read (and skips their shadow
//! rays); here every point is computed, since whether a point can be read depends on bricks
//! other ranks hold. The points that are read hold the same values.

use super::radix_k::Traffic;
use super::surfaces::product_scatter;
use super::wire::{from_bytes, to_bytes};
use super::{Comm, final_range};
use crate::color::Rgb;
use crate::error::Result;
use crate::integrator::{
    GridJob, LightGrid, LightGridCache, RayStats, continues_before, grey_volume_transmittance,
    grid_point, light_passed, light_visibility_with,
};
use crate::render::{RenderOptions, thread_pool};
use crate::scene::Scene;
use rayon::prelude::*;

/// The light grids of this rank's scene (its brick of the one volume), built over the ranks:
/// the cache [`render_into_with`](crate::render::render_into_with) then finds them fresh.
/// Returns the cache, the traffic and the shadow rays' counters.
pub(super) fn share_light_grids(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
) -> Result<(LightGridCache, Traffic, RayStats)> {
    let mut cache = LightGridCache::new();
    let mut traffic = Traffic::default();
    let mut stats = RayStats::default();
    let jobs = cache.stale(scene, options.accel);
    let bytes: u64 = jobs
        .iter()
        .map(|job| job.dims.iter().product::<usize>() as u64 * 16)
        .sum();
    crate::io::memory::check_working_memory(bytes, || {
        format!("{} light grid(s) of the shadowed volume need", jobs.len())
    })?;
    let pool = thread_pool(options.threads)?;
    for job in jobs {
        let (factors, rays) = pool.install(|| brick_factors(scene, job, options));
        stats += rays;
        let (products, t) = all_reduce_product(comm, &factors)?;
        traffic += t;
        let grid = pool.install(|| grid_of(scene, job, &products));
        cache.insert(job, grid);
    }
    Ok((cache, traffic, stats))
}

/// Per point of `job`'s grid (x fastest), this brick's grey transmittance along the point's
/// shadow ray; 1 where the ray misses the brick or there is no ray.
fn brick_factors(scene: &Scene, job: GridJob, options: RenderOptions) -> (Vec<f32>, RayStats) {
    let volume = &scene.volumes()[job.volume];
    let light = &scene.lights()[job.light];
    let (bounds, dims) = (volume.light_grid_bounds(), job.dims);
    let start = 0.5 * volume.world_step();
    let mut factors = vec![1.0f32; dims.iter().product()];
    let stats = factors
        .par_chunks_mut(dims[0] * dims[1])
        .enumerate()
        .map(|(k, slice)| {
            let mut stats = RayStats::default();
            for (index, out) in slice.iter_mut().enumerate() {
                let q = grid_point(bounds, dims, [index % dims[0], index / dims[0], k]);
                light_visibility_with(light, q, start, |ray, range| {
                    let segment = volume.ray_interval(ray, range);
                    if !segment.is_empty() {
                        let part = (segment, continues_before(volume, ray, range, segment, 0.0));
                        let accel = options.accel;
                        *out = grey_volume_transmittance(volume, ray, part, accel, &mut stats);
                    }
                    Rgb::ONE
                });
            }
            stats
        })
        .reduce(RayStats::default, |mut a, b| {
            a += b;
            a
        });
    (factors, stats)
}

/// `job`'s grid from the products of the bricks' factors: what one process's shadow query
/// gives at each point (nothing where a surface blocks the light).
fn grid_of(scene: &Scene, job: GridJob, products: &[f32]) -> LightGrid {
    let volume = &scene.volumes()[job.volume];
    let light = &scene.lights()[job.light];
    let (bounds, dims) = (volume.light_grid_bounds(), job.dims);
    let start = 0.5 * volume.world_step();
    let mut grid = LightGrid::new(bounds, dims);
    let slice_len = dims[0] * dims[1];
    grid.slices_mut()
        .collect::<Vec<_>>()
        .into_par_iter()
        .enumerate()
        .for_each(|(k, slice)| {
            let products = &products[k * slice_len..(k + 1) * slice_len];
            for (index, (out, &p)) in slice.iter_mut().zip(products).enumerate() {
                let q = grid_point(bounds, dims, [index % dims[0], index / dims[0], k]);
                *out = light_visibility_with(light, q, start, |ray, range| {
                    if scene.occluded(ray, range) {
                        Rgb::ZERO
                    } else {
                        light_passed(volume, p)
                    }
                });
            }
        });
    grid
}

/// The products over all ranks of `values`, on every rank: each rank multiplies one part of
/// them (the factors in rank order, [`product_scatter`]) and sends its part to every other.
pub(super) fn all_reduce_product(comm: &dyn Comm, values: &[f32]) -> Result<(Vec<f32>, Traffic)> {
    let n = comm.size();
    let identity: Vec<usize> = (0..n).collect();
    let (mine, mut traffic) = product_scatter(comm, values, 1, &identity)?;
    let bytes = to_bytes(&mine);
    let others: Vec<usize> = (0..n).filter(|&r| r != comm.rank()).collect();
    let sends: Vec<(usize, &[u8])> = others.iter().map(|&r| (r, &bytes[..])).collect();
    let received = comm.exchange(&sends, &others)?;
    traffic.bytes_sent += (bytes.len() * others.len()) as u64;
    traffic.messages += others.len() as u64;
    let mut out = vec![0.0f32; values.len()];
    let mut received = received.into_iter();
    for r in 0..n {
        let range = final_range(r, n, values.len());
        let part: Vec<f32> = if r == comm.rank() {
            mine.clone()
        } else {
            let b = received.next().unwrap_or_default();
            traffic.bytes_received += b.len() as u64;
            from_bytes(
                &b,
                range.len(),
                &format!("light-grid products from rank {r}"),
            )?
        };
        out[range].copy_from_slice(&part);
    }
    Ok((out, traffic))
}
