//! Attenuated shadow rays: the fraction of light that passes along a ray through the scene's
//! volumes (opaque surfaces block it all). The same sampling rule as primary rays (samples at
//! `t = k * world_step` on the ray, the same per-step opacities), the same macrocell interval
//! iterator to skip empty space, and the same early out: a ray stops once less than
//! `1 - termination` of the light is left, and then counts as fully blocked.

use super::march::first_sample;
use super::march_fast::locate;
use super::{Accel, RayStats};
use crate::color::Rgb;
use crate::math::{Interval, Ray};
use crate::scene::Scene;
use crate::simd::{Avx2, Isa, Portable};
use crate::volume::{
    CellPacket, CellSampler, Grid, LANES, Volume, Voxel, for_each_active_run, sampler,
};
use crate::with_grid;

/// Per-channel transmittance along `ray` over `range`: zero when an opaque surface lies in the
/// range, otherwise the product of every volume's transmittance over its part of the range.
#[must_use]
pub fn transmittance(
    scene: &Scene,
    ray: &Ray,
    range: Interval,
    accel: Accel,
    stats: &mut RayStats,
) -> Rgb {
    if scene
        .objects
        .iter()
        .any(|o| o.shape.intersect(ray, range).is_some())
    {
        return Rgb::ZERO;
    }
    let mut total = Rgb::ONE;
    for volume in &scene.volumes {
        let segment = volume.ray_interval(ray, range);
        if segment.is_empty() {
            continue;
        }
        total *= volume_transmittance(volume, ray, segment, accel, stats);
        if total.max_element() == 0.0 {
            break;
        }
    }
    total
}

/// Transmittance of one volume along `segment` (already clipped to its box and clip planes).
///
/// The product of `1 - alpha` over the samples is the grey transmittance `P`; per-channel
/// absorption `a_c` scales the attenuation, so channel `c` passes `P^a_c` (since
/// `1 - alpha = exp(-mu * dt)`, `exp(-a_c * mu * dt) = (1 - alpha)^a_c`). Computing the power
/// once at the end keeps the loop a single multiply per sample.
#[must_use]
pub fn volume_transmittance(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    accel: Accel,
    stats: &mut RayStats,
) -> Rgb {
    // The march may stop once every channel is below `1 - termination`: P^a_min is the largest.
    let a_min = volume.absorption.min_element();
    let cutoff = if a_min > 0.0 {
        (1.0 - volume.termination).powf(1.0 / a_min)
    } else {
        0.0
    };
    let p = with_grid!(&volume.data, grid => grey_transmittance(volume, grid, ray, segment, cutoff, accel, stats));
    if p <= cutoff {
        return Rgb::ZERO;
    }
    if volume.absorption == Rgb::ONE {
        Rgb::splat(p)
    } else {
        Rgb::new(
            p.powf(volume.absorption.x),
            p.powf(volume.absorption.y),
            p.powf(volume.absorption.z),
        )
    }
}

/// `prod (1 - alpha_k)` over the samples in `segment`, stopping at or below `cutoff`.
fn grey_transmittance<T: Voxel>(
    volume: &Volume,
    grid: &Grid<T>,
    ray: &Ray,
    segment: Interval,
    cutoff: f32,
    accel: Accel,
    stats: &mut RayStats,
) -> f32 {
    let mut p = 1.0f32;
    if !accel.empty_space_skipping {
        run(volume, grid, ray, segment, cutoff, accel, &mut p, stats);
        return p;
    }
    for_each_active_run(&volume.macrocells, &volume.lattice, ray, segment, |o| {
        run(volume, grid, ray, o, cutoff, accel, &mut p, stats)
    });
    p
}

/// Multiplies `p` by `1 - alpha` of the samples `k * world_step` in `[t.min, t.max)`; true when
/// `p` fell to `cutoff`. The fast form uses incremental lattice coordinates, the cell sampler
/// and the table; the reference form the plain sampler and the exact transfer function.
#[allow(clippy::too_many_arguments)]
fn run<T: Voxel>(
    volume: &Volume,
    grid: &Grid<T>,
    ray: &Ray,
    t: Interval,
    cutoff: f32,
    accel: Accel,
    p: &mut f32,
    stats: &mut RayStats,
) -> bool {
    let step = volume.world_step;
    let mut k = first_sample(t.min, step);
    if accel.fast_sampling {
        let cells = CellSampler::new(grid, volume.lattice.cellsize());
        if cells.packets_fit_i32() {
            let skip = accel.empty_space_skipping;
            #[cfg(target_arch = "x86_64")]
            if let Some(avx) = Avx2::detect() {
                // SAFETY: the token proves the CPU has the features the function is compiled
                // for.
                return unsafe {
                    packets_avx2(avx, volume, &cells, ray, t, k, cutoff, skip, p, stats)
                };
            }
            return packets(Portable, volume, &cells, ray, t, k, cutoff, skip, p, stats);
        }
        let l_origin = volume.lattice.lattice_from_world(ray.origin);
        let dl = ray.dir * step / volume.lattice.cellsize();
        while (k as f32) * step < t.max {
            let l = l_origin + dl * k as f32;
            let value = cells.value(&cells.cell(l));
            stats.shadow_samples += 1;
            *p *= 1.0 - volume.table.lookup(value).1;
            if *p <= cutoff {
                return true;
            }
            k += 1;
        }
    } else {
        while (k as f32) * step < t.max {
            let l = volume.lattice.lattice_from_world(ray.at(k as f32 * step));
            stats.shadow_samples += 1;
            *p *= 1.0 - volume.rescaled.lookup(sampler::trilinear(grid, l)).1;
            if *p <= cutoff {
                return true;
            }
            k += 1;
        }
    }
    false
}

/// The AVX2 instantiation of the shadow packets.
///
/// # Safety
/// Compiled with [`AVX2_FEATURES`](crate::simd::AVX2_FEATURES); `avx` proves the CPU has them.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi2,popcnt")]
#[allow(clippy::too_many_arguments)]
unsafe fn packets_avx2<T: Voxel>(
    avx: Avx2,
    volume: &Volume,
    cells: &CellSampler<T>,
    ray: &Ray,
    t: Interval,
    k: i64,
    cutoff: f32,
    skip: bool,
    p: &mut f32,
    stats: &mut RayStats,
) -> bool {
    packets(avx, volume, cells, ray, t, k, cutoff, skip, p, stats)
}

/// The fast shadow march in packets of [`LANES`] samples, like the primary rays' fast path:
/// cells (skipped when none is occupied and `skip` is on), trilinear values and table
/// opacities 8 at a time (`isa`: the portable loops or the AVX2 kernels), the packet's `prod (1 - alpha)`
/// multiplied into `p`. `p` only falls, so checking the cutoff after each packet stops at the
/// same answer (zero) as checking after each sample.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn packets<T: Voxel, I: Isa>(
    isa: I,
    volume: &Volume,
    cells: &CellSampler<T>,
    ray: &Ray,
    t: Interval,
    mut k: i64,
    cutoff: f32,
    skip: bool,
    p: &mut f32,
    stats: &mut RayStats,
) -> bool {
    let step = volume.world_step;
    let l_origin = volume.lattice.lattice_from_world(ray.origin);
    let dl = ray.dir * step / volume.lattice.cellsize();
    // The unchecked occupancy test below needs bits that cover the grid (they always do).
    let skip = skip && volume.occupancy.covers(cells.voxel_count());
    // One packet for the whole run: each iteration replaces its cells and then its corners.
    let mut packet = CellPacket::default();
    let occupancy = skip.then_some(&volume.occupancy);
    loop {
        // SAFETY: the bits, when given, cover the voxels (`skip`); the offsets fit an i32 (the
        // caller checks `packets_fit_i32`).
        let (count, visible) = unsafe {
            locate(
                isa,
                cells,
                occupancy,
                l_origin,
                dl,
                k,
                step,
                t.max,
                &mut packet,
            )
        };
        if count == 0 {
            return false;
        }
        if visible {
            let values = cells.values_of(isa, &mut packet);
            let alpha = volume.table.lookup_lanes(isa, &values).1;
            let mut pass = 1.0f32;
            for (i, a) in alpha.iter().enumerate() {
                pass *= if i < count { 1.0 - a } else { 1.0 };
            }
            stats.shadow_samples += count as u64;
            *p *= pass;
            if *p <= cutoff {
                return true;
            }
        }
        if count < LANES {
            return false;
        }
        k += LANES as i64;
    }
}
