//! The emission-absorption ray marcher for one volume along one ray segment.

use super::{RayStats, shade_sample};
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{Interval, Ray};
use crate::volume::{Grid, Volume, VolumeShading, Voxel, sampler};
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

/// Marches `volume` along `ray` over `segment` (already clipped to the box and clip planes),
/// compositing into `acc`. Returns true when the opacity passed the volume's termination.
///
/// Samples sit on a global grid `t = k * world_step` with `t` in `[segment.min, segment.max)`,
/// so the pieces of one ray (split at surfaces or at other volumes) sample consistently and
/// never twice.
pub fn march(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    lights: &[Light],
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    with_grid!(&volume.data, grid => march_grid(volume, grid, ray, segment, lights, acc, stats))
}

fn march_grid<T: Voxel>(
    volume: &Volume,
    grid: &Grid<T>,
    ray: &Ray,
    segment: Interval,
    lights: &[Light],
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let step = volume.world_step;
    let cellsize = volume.lattice.cellsize();
    let first = (segment.min / step).ceil();
    // Integer sample indices avoid drift from repeated `t += step`.
    let mut k = first as i64;
    loop {
        let t = k as f32 * step;
        if t >= segment.max {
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
