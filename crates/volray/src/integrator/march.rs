//! The emission-absorption ray marcher for one volume along one ray segment: the plain
//! reference path, and the fast path (empty-space skipping through the macrocell iterator, and
//! the cell sampler). Both take exactly the same samples (`t = k * world_step`); the fast path
//! only leaves out samples whose opacity is zero, so the images agree up to float rounding.

use super::{Accel, RayStats, shade_sample};
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{Interval, Ray};
use crate::volume::{CellSampler, Grid, MacrocellIter, Volume, VolumeShading, Voxel, sampler};
use crate::with_grid;

/// Front-to-back compositing state of one ray: premultiplied colour and opacity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Composite {
    /// Accumulated colour.
    pub color: Rgb,
    /// Accumulated opacity in `[0, 1]`.
    pub opacity: f32,
}

impl Composite {
    /// Adds a sample of colour `c` and opacity `alpha` behind what is there (the "under" operator).
    #[inline]
    pub fn add(&mut self, c: Rgb, alpha: f32) {
        let weight = alpha * (1.0 - self.opacity);
        self.color += c * weight;
        self.opacity += weight;
    }
}

/// What one march needs besides the compositing state.
#[derive(Clone, Copy, Debug)]
pub struct MarchInput<'a> {
    /// The volume.
    pub volume: &'a Volume,
    /// The ray (unit direction).
    pub ray: &'a Ray,
    /// The part of the ray to march, clipped to the box and the clip planes.
    pub segment: Interval,
    /// Lights for shading.
    pub lights: &'a [Light],
    /// Which optimizations to use.
    pub accel: Accel,
}

/// Marches `input.segment`, compositing into `acc`. Returns true when the opacity passed the
/// volume's termination.
///
/// Samples sit on a global grid `t = k * world_step` with `t` in `[segment.min, segment.max)`,
/// so the pieces of one ray (split at surfaces or at other volumes) sample consistently and
/// never twice.
pub fn march(input: &MarchInput, acc: &mut Composite, stats: &mut RayStats) -> bool {
    with_grid!(&input.volume.data, grid => {
        if input.accel.fast_sampling || input.accel.empty_space_skipping {
            march_fast(input, grid, acc, stats)
        } else {
            march_reference(input, grid, acc, stats)
        }
    })
}

/// Index of the first grid sample at or after `t`.
#[inline]
fn first_sample(t: f32, step: f32) -> i64 {
    (t / step).ceil() as i64
}

/// The plain path: every sample reconstructed from its world position with the reference
/// sampler and the exact transfer-function lookup.
fn march_reference<T: Voxel>(input: &MarchInput, grid: &Grid<T>, acc: &mut Composite, stats: &mut RayStats) -> bool {
    reference_run(input, grid, input.segment.min, input.segment.max, acc, stats)
}

/// Reference samples `k * world_step` in `[t0, t1)`.
fn reference_run<T: Voxel>(input: &MarchInput, grid: &Grid<T>, t0: f32, t1: f32, acc: &mut Composite, stats: &mut RayStats) -> bool {
    let MarchInput { volume, ray, lights, .. } = *input;
    let step = volume.world_step;
    let cellsize = volume.lattice.cellsize();
    let mut k = first_sample(t0, step);
    loop {
        let t = k as f32 * step;
        if t >= t1 {
            return false;
        }
        k += 1;
        let p = ray.at(t);
        let l = volume.lattice.lattice_from_world(p);
        let value = sampler::trilinear(grid, l);
        stats.volume_samples += 1;
        let (color, alpha) = volume.rescaled.lookup(value);
        if alpha == 0.0 {
            continue;
        }
        let shaded = match volume.shading {
            VolumeShading::Emission => color,
            VolumeShading::Lambert | VolumeShading::Phong => {
                let g = sampler::gradient(grid, l, cellsize);
                shade_sample(volume, color, g, p, ray.dir, lights)
            }
        };
        acc.add(shaded, alpha);
        if acc.opacity > volume.termination {
            return true;
        }
    }
}

/// The optimized path: skips runs of inactive macrocells (empty-space skipping) and/or samples
/// with the cell sampler and the table lookup (fast sampling), as `input.accel` says.
fn march_fast<T: Voxel>(input: &MarchInput, grid: &Grid<T>, acc: &mut Composite, stats: &mut RayStats) -> bool {
    let volume = input.volume;
    let sampler = CellSampler::new(grid, volume.lattice.cellsize());
    let run = |t0: f32, t1: f32, acc: &mut Composite, stats: &mut RayStats| {
        if input.accel.fast_sampling {
            fast_run(input, &sampler, t0, t1, acc, stats)
        } else {
            reference_run(input, grid, t0, t1, acc, stats)
        }
    };
    if !input.accel.empty_space_skipping {
        return run(input.segment.min, input.segment.max, acc, stats);
    }
    // Merge consecutive active macrocells into one run, so the sample loop restarts only where
    // empty space was actually skipped.
    let mut open: Option<Interval> = None;
    for span in MacrocellIter::new(&volume.macrocells, &volume.lattice, input.ray, input.segment) {
        if volume.macrocells.is_active(span.index) {
            open = Some(open.map_or(span.t, |o| Interval::new(o.min, span.t.max)));
        } else if let Some(o) = open.take() {
            if run(o.min, o.max, acc, stats) {
                return true;
            }
        }
    }
    open.is_some_and(|o| run(o.min, o.max, acc, stats))
}

/// Fast samples `k * world_step` in `[t0, t1)`. Lattice coordinates come from
/// `l_origin + k * dl` (one multiply-add per axis), the cell is located once for value and
/// gradient, and the transfer function is a table lookup.
#[inline]
fn fast_run<T: Voxel>(input: &MarchInput, sampler: &CellSampler<T>, t0: f32, t1: f32, acc: &mut Composite, stats: &mut RayStats) -> bool {
    let MarchInput { volume, ray, lights, .. } = *input;
    let step = volume.world_step;
    let lattice = &volume.lattice;
    let l_origin = lattice.lattice_from_world(ray.origin);
    let dl = ray.dir * step / lattice.cellsize();
    let mut k = first_sample(t0, step);
    loop {
        let t = k as f32 * step;
        if t >= t1 {
            return false;
        }
        let l = l_origin + dl * k as f32;
        k += 1;
        let cell = sampler.cell(l);
        let value = sampler.value(&cell);
        stats.volume_samples += 1;
        let (color, alpha) = volume.table.lookup(value);
        if alpha == 0.0 {
            continue;
        }
        let shaded = match volume.shading {
            VolumeShading::Emission => color,
            VolumeShading::Lambert | VolumeShading::Phong => {
                let g = sampler.gradient(&cell);
                shade_sample(volume, color, g, ray.at(t), ray.dir, lights)
            }
        };
        acc.add(shaded, alpha);
        if acc.opacity > volume.termination {
            return true;
        }
    }
}
