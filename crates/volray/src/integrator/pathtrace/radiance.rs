//! The volumetric path tracer for scenes whose volumes scatter: delta tracking for free paths,
//! next-event estimation towards point and directional lights with ratio-tracked
//! transmittance, Henyey-Greenstein scattering, Lambertian (and mirror) surfaces, the
//! environment seen by escaping paths, and Russian roulette.
//!
//! Light units follow the ray caster: a light's `color` is the irradiance it gives a surface
//! facing it, with no distance falloff. Surfaces reflect `diffuse / pi` (energy conserving), so
//! a white floor under a unit light has radiance `1 / pi`; the environment is a radiance.

use super::tracking::{Collision, delta_track, ratio_track};
use crate::color::Rgb;
use crate::geometry::Hit;
use crate::integrator::surface::{reflect, shadow_ray};
use crate::integrator::{RayStats, TraceContext};
use crate::material::Material;
use crate::math::{Interval, Ray, Rng, Vec3, spawn_ray};
use crate::scene::{MajorantKind, Scene};
use crate::volume::{Albedo, HenyeyGreenstein, Volume};
use std::f32::consts::PI;

/// Events after which Russian roulette starts.
const ROULETTE_DEPTH: u32 = 3;

/// One path's estimate of the radiance arriving along `ray`, and whether the path left the
/// scene at once (its first ray met no medium and no surface: it sees the environment only).
pub fn path_radiance(
    ctx: &TraceContext,
    ray: &Ray,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> (Rgb, bool) {
    let scene = ctx.scene;
    let settings = scene.path_settings().copied().unwrap_or_default();
    let max_depth = settings.max_depth;
    let mut ray = *ray;
    let mut throughput = Rgb::ONE;
    let mut radiance = Rgb::ZERO;
    let mut depth = 0;
    loop {
        stats.rays += 1;
        let surface = scene.intersect_surfaces(&ray, Interval::POSITIVE);
        let t_end = surface.map_or(f32::INFINITY, |(hit, _)| hit.t);
        if let Some((volume, c)) = medium_collision(scene, &ray, t_end, rng, stats) {
            let p = ray.at(c.t);
            let albedo = match volume.material.scatter().albedo {
                Albedo::Constant(a) => Rgb::splat(a),
                Albedo::FromColor => c.color.min(Rgb::ONE),
            };
            // Collision estimator of emission: sigma_a / sigma_t of the collisions emit.
            if volume.material.scatter().emission > 0.0 {
                radiance +=
                    throughput * (Rgb::ONE - albedo) * c.color * volume.material.scatter().emission;
            }
            if depth >= max_depth {
                break;
            }
            let phase = HenyeyGreenstein {
                g: volume.material.scatter().g,
            };
            for light in &scene.lights {
                let Some(ls) = light.sample(p) else { continue };
                let tr = transmittance_tracked(scene, &Ray::new(p, ls.wi), ls.distance, rng, stats);
                radiance += throughput * albedo * ls.color * tr * phase.eval(ray.dir.dot(ls.wi));
            }
            throughput *= albedo;
            // The phase function's samples are unit vectors already.
            ray = Ray {
                origin: p,
                dir: phase.sample(ray.dir, rng.uniform(), rng.uniform()),
            };
        } else if let Some((hit, material)) = surface {
            if depth >= max_depth {
                break;
            }
            let Some(next) = bounce(
                scene,
                &hit,
                material,
                &ray,
                &mut throughput,
                &mut radiance,
                rng,
                stats,
            ) else {
                break;
            };
            ray = next;
        } else {
            radiance += throughput * scene.environment.radiance(ray.dir);
            return (radiance, depth == 0);
        }
        depth += 1;
        if depth > ROULETTE_DEPTH {
            let survive = throughput.max_element().min(1.0);
            if survive <= 0.0 || rng.uniform() >= survive {
                break;
            }
            throughput /= survive;
        }
    }
    (radiance, false)
}

/// The nearest real collision in a scattering volume before `t_end`: delta tracking through
/// each volume in entry order, up to the nearest collision found so far.
///
/// Where boxes overlap this is the mixture of media exactly: the first collision of the
/// summed extinction `sigma_t = sum_i sigma_i` is the nearest of independent collisions in
/// each volume (the probability of none before `t` is the product of the volumes'
/// transmittances), and it lies in volume `i` with probability `sigma_i / sigma_t`. Where they
/// do not, the first volume with a collision ends the search, as the next one starts behind it.
fn medium_collision<'s>(
    scene: &'s Scene,
    ray: &Ray,
    t_end: f32,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> Option<(&'s Volume, Collision)> {
    let mut nearest: Option<(&'s Volume, Collision)> = None;
    for (_, volume, segment) in scene.volumes_along(*ray, Interval::new(0.0, t_end)) {
        let end = nearest.map_or(segment.max, |(_, c)| c.t.min(segment.max));
        if segment.min >= end {
            if nearest.is_some() {
                // Entries only grow: no later volume can collide before the nearest.
                break;
            }
            continue;
        }
        let segment = Interval::new(segment.min, end);
        if let Some(c) = delta_track(volume, ray, segment, path_majorant(scene), rng, stats) {
            nearest = Some((volume, c));
        }
    }
    nearest
}

/// Transmittance along `ray` up to `distance`: zero behind an opaque surface, otherwise the
/// product of the ratio-tracking estimates of the volumes crossed.
fn transmittance_tracked(
    scene: &Scene,
    ray: &Ray,
    distance: f32,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> f32 {
    let range = Interval::new(0.0, distance);
    if scene.occluded(ray, range) {
        return 0.0;
    }
    let mut tr = 1.0;
    for volume in &scene.volumes {
        let segment = volume.ray_interval(ray, range);
        if !segment.is_empty() {
            tr *= ratio_track(volume, ray, segment, path_majorant(scene), rng, stats);
            if tr == 0.0 {
                break;
            }
        }
    }
    tr
}

/// A surface bounce: a mirror with probability `reflect`, else Lambertian with next-event
/// estimation and a cosine-distributed new direction. Updates the throughput and adds direct
/// light; `None` ends the path (a black surface).
#[allow(clippy::too_many_arguments)]
fn bounce(
    scene: &Scene,
    hit: &Hit,
    material: &Material,
    ray: &Ray,
    throughput: &mut Rgb,
    radiance: &mut Rgb,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> Option<Ray> {
    // Two-sided: the normal on the side the ray came from.
    let n = if hit.normal.dot(ray.dir) < 0.0 {
        hit.shading_normal
    } else {
        -hit.shading_normal
    };
    if material.reflect > 0.0 && rng.uniform() < material.reflect {
        return Some(spawn_ray(hit.point, hit.normal, reflect(ray.dir, n)));
    }
    let brdf = material.diffuse / PI;
    for light in &scene.lights {
        let Some(ls) = light.sample(hit.point) else {
            continue;
        };
        let cos = n.dot(ls.wi);
        if cos <= 0.0 {
            continue;
        }
        let (shadow, remaining) = shadow_ray(hit, &ls);
        let tr = transmittance_tracked(scene, &shadow, remaining, rng, stats);
        *radiance += *throughput * brdf * ls.color * (cos * tr);
    }
    if material.diffuse.max_element() <= 0.0 {
        return None;
    }
    // Cosine-weighted sampling: pdf cos / pi, so the weight brdf * cos / pdf is `diffuse`.
    *throughput *= material.diffuse;
    Some(spawn_ray(hit.point, hit.normal, cosine_direction(n, rng)))
}

/// A direction about unit `n` with density `cos / pi` (Malley's method).
fn cosine_direction(n: Vec3, rng: &mut Rng) -> Vec3 {
    let (u1, u2) = (rng.uniform(), rng.uniform());
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let (t, b) = n.any_orthonormal_pair();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

/// The tracking majorant of a path-traced scene (the default for any other).
fn path_majorant(scene: &Scene) -> MajorantKind {
    scene
        .path_settings()
        .map_or(MajorantKind::Auto, |p| p.majorant)
}
