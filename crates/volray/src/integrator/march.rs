//! The emission-absorption ray marcher for one volume along one ray segment, and its plain
//! reference path. The fast path (empty-space skipping, packets of samples) is in
//! [`march_fast`](super::march_fast). Both take the same samples (`t = k * world_step`):
//! skipping leaves out only samples of zero opacity (exact), and fast sampling stays within
//! 1/255 of the reference (its transfer function is a table).

use super::march_fast::march_fast;
use super::{RayStats, TraceContext, light_visibility, shade_sample_lit};
use crate::color::Rgb;
use crate::light::LightSample;
use crate::math::{Interval, Ray, Vec3};
use crate::volume::{Grid, ShadowMethod, Volume, VolumeShading, Voxel, sampler};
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
    /// Its index in the scene (to find its light grids).
    pub volume_index: usize,
    /// The ray (unit direction).
    pub ray: &'a Ray,
    /// The part of the ray to march, clipped to the box and the clip planes.
    pub segment: Interval,
    /// The scene, optimizations and light grids.
    pub ctx: &'a TraceContext<'a>,
}

impl MarchInput<'_> {
    /// The light from light `index` reaching the sample at `p` for self-shadowed shading: an
    /// exact shadow ray, or the light grid's interpolated value.
    pub(super) fn visibility(&self, index: usize, p: Vec3, stats: &mut RayStats) -> Rgb {
        let scene = self.ctx.scene;
        match self.volume.shadows {
            ShadowMethod::Grid { .. } => {
                if let Some(grid) = self.ctx.light_grids.get(self.volume_index, index) {
                    return grid.lookup(p);
                }
                // No grid was built (a scene rendered without preparing its grids): fall back to
                // the exact query rather than drop the shadow.
            }
            ShadowMethod::Exact => {}
        }
        let start = 0.5 * self.volume.world_step;
        light_visibility(scene, &scene.lights[index], p, start, self.ctx.accel, stats)
    }

    /// The shaded colour of a visible sample (lit models only): Phong/Lambert as
    /// [`shade_sample_lit`], with self-shadowing when the model asks for it.
    pub(super) fn shade(&self, color: Rgb, gradient: Vec3, p: Vec3, stats: &mut RayStats) -> Rgb {
        let shadowed = self.volume.shading == VolumeShading::PhongShadowed;
        shade_sample_lit(
            self.volume,
            color,
            gradient,
            p,
            self.ray.dir,
            &self.ctx.scene.lights,
            &mut |index, _: &LightSample| {
                if shadowed {
                    self.visibility(index, p, stats)
                } else {
                    Rgb::ONE
                }
            },
        )
    }
}

/// Marches `input.segment`, compositing into `acc`. Returns true when the opacity passed the
/// volume's termination.
///
/// Samples sit on a global grid `t = k * world_step` with `t` in `[segment.min, segment.max)`,
/// so the pieces of one ray (split at surfaces or at other volumes) sample consistently and
/// never twice.
pub fn march(input: &MarchInput, acc: &mut Composite, stats: &mut RayStats) -> bool {
    with_grid!(&input.volume.data, grid => {
        let accel = input.ctx.accel;
        if accel.fast_sampling || accel.empty_space_skipping {
            march_fast(input, grid, acc, stats)
        } else {
            march_reference(input, grid, acc, stats)
        }
    })
}

/// Index of the first grid sample at or after `t`.
#[inline]
pub(super) fn first_sample(t: f32, step: f32) -> i64 {
    (t / step).ceil() as i64
}

/// The plain path: every sample reconstructed from its world position with the reference
/// sampler and the exact transfer-function lookup.
fn march_reference<T: Voxel>(
    input: &MarchInput,
    grid: &Grid<T>,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    reference_run(
        input,
        grid,
        input.segment.min,
        input.segment.max,
        acc,
        stats,
    )
}

/// Reference samples `k * world_step` in `[t0, t1)`.
pub(super) fn reference_run<T: Voxel>(
    input: &MarchInput,
    grid: &Grid<T>,
    t0: f32,
    t1: f32,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let MarchInput { volume, ray, .. } = *input;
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
        let shaded = if volume.shading.is_lit() {
            let g = sampler::gradient(grid, l, cellsize);
            input.shade(color, g, p, stats)
        } else {
            color
        };
        acc.add(shaded, alpha);
        if acc.opacity > volume.termination {
            return true;
        }
    }
}
