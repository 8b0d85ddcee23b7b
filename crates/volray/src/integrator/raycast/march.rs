//! What one march of a volume along a ray segment needs and keeps: the front-to-back
//! compositing state and the march's inputs, with the shading of a visible sample
//! (self-shadowed through shadow rays or a light grid). The march itself is the composite sink's
//! ([`march`](super::march)).

use crate::color::Rgb;
use crate::integrator::{RayStats, TraceContext, light_visibility, shade_sample_lit};
use crate::light::LightSample;
use crate::math::{Interval, Ray, Vec3};
use crate::volume::{ShadowMethod, Volume, VolumeShading};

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
    /// The segment's first sample continues the sample one step before it, which lies
    /// outside (a brick's segment inside the whole volume's march,
    /// [`continues_before`](crate::integrator::continues_before)).
    pub continues: bool,
}

impl MarchInput<'_> {
    /// The light from light `index` reaching the sample at `p` for self-shadowed shading: an
    /// exact shadow ray, or the light grid's interpolated value.
    pub(super) fn visibility(&self, index: usize, p: Vec3, stats: &mut RayStats) -> Rgb {
        let scene = self.ctx.scene;
        match self.volume.material.shadows() {
            None | Some(ShadowMethod::Grid { .. }) => {
                if let Some(grid) = self.ctx.light_grids.get(self.volume_index, index) {
                    return grid.lookup(p);
                }
                // No grid was built (a scene rendered without preparing its grids): fall back to
                // the exact query rather than drop the shadow.
            }
            Some(ShadowMethod::Exact) => {}
        }
        let start = 0.5 * self.volume.world_step;
        light_visibility(scene, &scene.lights[index], p, start, self.ctx.accel, stats)
    }

    /// The shaded colour of a visible sample (lit models only): Phong/Lambert as
    /// [`shade_sample_lit`], with self-shadowing when the model asks for it.
    pub(super) fn shade(&self, color: Rgb, gradient: Vec3, p: Vec3, stats: &mut RayStats) -> Rgb {
        let shadowed = self.volume.material.shading() == VolumeShading::PhongShadowed;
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
