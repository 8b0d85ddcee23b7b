//! Radiance along a ray: volumes in front of the nearest surface, composited in order, then the
//! surface (or the background) seen through them.

use crate::color::Rgb;
use crate::integrator::surface::{reflect, shade_local};
use crate::integrator::{Composite, MarchInput, RayStats, TraceContext, march};
use crate::math::{Interval, Ray, spawn_ray};

/// The colour seen along `ray` within `range`; `depth` counts mirror bounces so far.
///
/// The see-through material: volumes between the ray start and the nearest opaque surface are
/// marched front to back; unless the ray terminated, the exit colour (the shaded surface, or the
/// background) is added with weight `1 - opacity`. A surface inside or cutting through a volume
/// box ends that volume's march at the surface.
pub fn trace(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    depth: u32,
    stats: &mut RayStats,
) -> Rgb {
    let scene = ctx.scene;
    stats.rays += 1;
    let surface = scene.intersect_surfaces(ray, range);
    let t_end = surface.map_or(range.max, |(hit, _)| hit.t);
    let mut acc = Composite::default();
    if composite_volumes(ctx, ray, Interval::new(range.min, t_end), &mut acc, stats) {
        return acc.color;
    }
    let exit_color = match surface {
        None => scene.background,
        Some((hit, material)) => {
            let local = shade_local(ctx, &hit, material, ray.dir, stats);
            if material.reflect > 0.0 && depth < scene.max_depth {
                let dir = reflect(ray.dir, hit.normal);
                let mirror = trace(
                    ctx,
                    &spawn_ray(hit.point, hit.normal, dir),
                    Interval::POSITIVE,
                    depth + 1,
                    stats,
                );
                local * (1.0 - material.reflect) + mirror * material.reflect
            } else {
                local
            }
        }
    };
    acc.color + exit_color * (1.0 - acc.opacity)
}

/// Marches every volume the ray crosses within `range`, front to back
/// ([`Scene::volumes_along`](crate::scene::Scene::volumes_along)). Returns true when the ray
/// terminated.
fn composite_volumes(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    for (volume_index, volume, segment) in ctx.scene.volumes_along(*ray, range) {
        let input = MarchInput {
            volume,
            volume_index,
            ray,
            segment,
            ctx,
        };
        if march(&input, acc, stats) {
            return true;
        }
    }
    false
}
