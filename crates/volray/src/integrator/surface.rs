//! Shading of an opaque surface hit: ambient, diffuse and Phong terms, with shadows that
//! surfaces block and volumes attenuate.

use super::{RayStats, TraceContext, transmittance};
use crate::color::Rgb;
use crate::geometry::Hit;
use crate::light::LightSample;
use crate::material::{Material, SurfaceModel};
use crate::math::{Interval, Ray, Vec3, spawn_ray};

/// The local (non-mirror) colour of a surface hit seen along `ray_dir`. Surfaces are two-sided:
/// the shading normal faces the viewer.
#[must_use]
pub fn shade_local(
    ctx: &TraceContext,
    hit: &Hit,
    material: &Material,
    ray_dir: Vec3,
    stats: &mut RayStats,
) -> Rgb {
    let accel = ctx.accel;
    shade_local_with(
        ctx,
        hit,
        material,
        ray_dir,
        stats,
        |_, ray, range, stats| transmittance(ctx.scene, ray, range, accel, stats),
    )
}

/// [`shade_local`] with the light that reaches the hit along each shadow ray given by
/// `visible(light_index, shadow_ray, range, stats)`: the scene's transmittance there, or
/// (sort-last rendering) one brick's part of it, or the product the ranks agreed on.
pub(crate) fn shade_local_with(
    ctx: &TraceContext,
    hit: &Hit,
    material: &Material,
    ray_dir: Vec3,
    stats: &mut RayStats,
    mut visible: impl FnMut(usize, &Ray, Interval, &mut RayStats) -> Rgb,
) -> Rgb {
    let scene = ctx.scene;
    let to_viewer = -ray_dir;
    // The side the viewer is on follows the geometric normal; the shading normal lies on the
    // same side of the surface.
    let n = if hit.normal.dot(to_viewer) < 0.0 {
        -hit.shading_normal
    } else {
        hit.shading_normal
    };
    let mut color = scene.ambient * material.diffuse;
    for (index, light) in scene.lights.iter().enumerate() {
        let Some(ls) = light.sample(hit.point) else {
            continue;
        };
        let n_dot_l = n.dot(ls.wi);
        if n_dot_l <= 0.0 {
            continue;
        }
        let (shadow_ray, remaining) = shadow_ray(hit, &ls);
        let visible = visible(index, &shadow_ray, Interval::new(0.0, remaining), stats);
        if visible == Rgb::ZERO {
            continue;
        }
        let light_color = ls.color * visible;
        color += light_color * material.diffuse * n_dot_l;
        if let SurfaceModel::Phong {
            specular,
            shininess,
        } = material.model
        {
            let r = 2.0 * n_dot_l * n - ls.wi;
            let r_dot_v = r.dot(to_viewer);
            if r_dot_v > 0.0 {
                color += light_color * specular * r_dot_v.powf(shininess);
            }
        }
    }
    color
}

/// The shadow ray from a surface hit towards a light, and the distance left to the light.
/// The ray starts a little off the surface (the offset rule), so the distance is measured
/// from its origin.
#[must_use]
pub fn shadow_ray(hit: &Hit, ls: &LightSample) -> (Ray, f32) {
    let ray = spawn_ray(hit.shadow_origin, hit.normal, ls.wi);
    let remaining = (ls.distance - (ray.origin - hit.point).length()).max(0.0);
    (ray, remaining)
}

/// The mirror direction of `dir` about the surface normal `n`.
#[must_use]
pub fn reflect(dir: Vec3, n: Vec3) -> Vec3 {
    dir - 2.0 * dir.dot(n) * n
}
