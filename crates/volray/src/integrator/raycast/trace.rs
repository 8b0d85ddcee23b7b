//! Radiance along a ray: volumes in front of the nearest surface, composited in order, then the
//! surface (or the background) seen through them.

use super::blend::composite_blend;
use super::cap::march_capped;
use super::isosurface::{CrossingsEnd, first_opaque_crossing};
use super::projection::project;
use crate::color::Rgb;
use crate::geometry::Hit;
use crate::integrator::overlap::spans;
use crate::integrator::surface::{reflect, shade_local};
use crate::integrator::walk::sample_offset;
use crate::integrator::{
    Composite, MarchInput, RayStats, SurfaceEnd, TraceContext, continues_before, march,
};
use crate::material::Material;
use crate::math::{Interval, Ray, spawn_ray};
use crate::volume::{IsoSurface, Volume, VolumeMode};

/// What a ray sees before the background: colour premultiplied by the coverage `alpha`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layer {
    /// Premultiplied colour (no background in it).
    pub color: Rgb,
    /// Coverage in `[0, 1]`: 1 when the ray ended on a surface or stopped in a volume, the
    /// accumulated opacity when it passed through volumes only, 0 when it met nothing.
    pub alpha: f32,
}

impl Layer {
    /// The layer composited over `background`.
    #[inline]
    #[must_use]
    pub fn over(self, background: Rgb) -> Rgb {
        if self.alpha == 1.0 {
            self.color
        } else {
            self.color + background * (1.0 - self.alpha)
        }
    }
}

/// The colour seen along `ray` within `range`; `depth` counts mirror bounces so far.
pub fn trace(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    depth: u32,
    stats: &mut RayStats,
) -> Rgb {
    trace_layer(ctx, ray, range, depth, stats).over(ctx.scene.background)
}

/// What `ray` sees within `range` before the background; `depth` counts mirror bounces so far.
///
/// The see-through material: volumes between the ray start and the nearest opaque surface are
/// marched front to back; unless the ray terminated, the exit colour (the shaded surface, with
/// what its mirror sees) is added with weight `1 - opacity`, and the background is left to
/// [`Layer::over`]. A surface inside or cutting through a volume box ends that volume's march at
/// the surface.
pub fn trace_layer(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    depth: u32,
    stats: &mut RayStats,
) -> Layer {
    trace_layer_from(ctx, ray, range, depth, stats, 0.0)
}

/// [`trace_layer`] behind a front of opacity `front` that the caller composites itself (the
/// volume bricks of other processes in sort-last rendering): samples are weighted and the ray
/// terminates as if that opacity had been accumulated before `range`. The layer's colour holds
/// only what is seen here, its alpha the total opacity (front included).
pub(crate) fn trace_layer_from(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    depth: u32,
    stats: &mut RayStats,
    front: f32,
) -> Layer {
    let scene = ctx.scene;
    stats.rays += 1;
    let mut surface = scene.intersect_surfaces(ray, range);
    let t_end = surface.map_or(range.max, |(hit, _)| hit.t);
    let mut acc = Composite {
        color: Rgb::ZERO,
        opacity: front,
    };
    match composite_volumes(ctx, ray, Interval::new(range.min, t_end), &mut acc, stats) {
        VolumeEnd::Terminated => {
            return Layer {
                color: acc.color,
                alpha: 1.0,
            };
        }
        // An opaque isosurface crossing ends the ray like a terminated march; the caller
        // shades a deferred one.
        VolumeEnd::Surface(..) if ctx.surfaces == SurfaceEnd::Defer => {
            return Layer {
                color: acc.color,
                alpha: 1.0,
            };
        }
        // An isosurface in front of every other surface.
        VolumeEnd::Surface(hit, material) => surface = Some((hit, material)),
        // The caller adds the surface, if any, behind what lies in front of it.
        VolumeEnd::Through if ctx.surfaces == SurfaceEnd::Defer => surface = None,
        VolumeEnd::Through => {}
    }
    let Some((hit, material)) = surface else {
        return Layer {
            color: acc.color,
            alpha: acc.opacity,
        };
    };
    let local = shade_local(ctx, &hit, material, ray.dir, stats);
    let exit_color = if material.reflect > 0.0 && depth < scene.max_depth {
        let dir = reflect(ray.dir, hit.shading_normal);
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
    };
    Layer {
        color: acc.color + exit_color * (1.0 - acc.opacity),
        alpha: 1.0,
    }
}

/// How the volumes along a ray ended it.
enum VolumeEnd<'s> {
    /// The opacity passed a volume's termination.
    Terminated,
    /// The ray met an isosurface: an opaque surface hit and its material.
    Surface(Hit, &'s Material),
    /// The ray passed through every volume.
    Through,
}

/// Marches every volume the ray crosses within `range`, front to back
/// ([`Scene::volumes_along`](crate::scene::Scene::volumes_along)), up to the first isosurface.
/// Where volume boxes overlap, the ray is split into spans: those inside one volume are that
/// volume's march, those inside several are blended ([`composite_blend`]).
fn composite_volumes<'s>(
    ctx: &TraceContext<'s>,
    ray: &Ray,
    range: Interval,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> VolumeEnd<'s> {
    let scene = ctx.scene;
    if scene.has_overlapping_volumes() {
        for span in spans(scene, ray, range) {
            let end = match span.members[..] {
                [index] => {
                    let volume = &scene.volumes()[index];
                    composite_volume(ctx, ray, range, (index, volume, span.range), acc, stats)
                }
                _ => composite_blend(ctx, ray, &span, acc, stats).then_some(VolumeEnd::Terminated),
            };
            if let Some(end) = end {
                return end;
            }
        }
        return VolumeEnd::Through;
    }
    for segment in scene.volumes_along(*ray, range) {
        if let Some(end) = composite_volume(ctx, ray, range, segment, acc, stats) {
            return end;
        }
    }
    VolumeEnd::Through
}

/// Marches one volume's `segment` of the ray (`range` is the whole trace's), by its mode;
/// `Some` when the ray ends there.
fn composite_volume<'s>(
    ctx: &TraceContext<'s>,
    ray: &Ray,
    range: Interval,
    (volume_index, volume, segment): (usize, &'s Volume, Interval),
    acc: &mut Composite,
    stats: &mut RayStats,
) -> Option<VolumeEnd<'s>> {
    let scene = ctx.scene;
    if volume.material.mode() == VolumeMode::Isosurface {
        // Opaque surfaces end the ray; translucent ones are shaded (local light, no mirror
        // image) and composited like a sample, and the search goes on behind them. A
        // deferred render leaves them unshaded too: only their opacity is composited here
        // (the caller shades them, `isosurface_crossings`).
        let part = (volume, segment);
        let end =
            composite_crossings(
                ctx,
                ray,
                range,
                part,
                acc,
                stats,
                |hit, iso, _, stats| match ctx.surfaces {
                    SurfaceEnd::Shade => {
                        let material = &scene.materials[iso.material];
                        shade_local(ctx, &hit, material, ray.dir, stats)
                    }
                    SurfaceEnd::Defer => Rgb::ZERO,
                },
            );
        return match end {
            CrossingsEnd::Opaque(hit, material) => {
                Some(VolumeEnd::Surface(hit, &scene.materials[material]))
            }
            CrossingsEnd::Stopped => Some(VolumeEnd::Terminated),
            CrossingsEnd::Through => None,
        };
    }
    let offset = sample_offset(volume, ctx.jitter);
    let input = MarchInput {
        volume,
        volume_index,
        ray,
        segment,
        ctx,
        continues: continues_before(volume, ray, range, segment, offset),
    };
    let stopped = if volume.material.mode().is_projection() {
        project(&input, acc, stats)
    } else if volume.material.cap() {
        march_capped(&input, range, acc, stats)
    } else {
        march(&input, acc, stats)
    };
    stopped.then_some(VolumeEnd::Terminated)
}

/// Composites the isosurface crossings of `volume`'s `segment` of `ray` (`range` is the whole
/// trace's) into `acc`, front to back: each translucent one with the colour `shade` gives it
/// (called with the crossing's weight in the ray, its opacity times the transmittance in
/// front of it), up to the first opaque one or to the one at which the opacity passes the
/// volume's termination.
fn composite_crossings(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    (volume, segment): (&Volume, Interval),
    acc: &mut Composite,
    stats: &mut RayStats,
    mut shade: impl FnMut(Hit, &IsoSurface, f32, &mut RayStats) -> Rgb,
) -> CrossingsEnd {
    let offset = sample_offset(volume, ctx.jitter);
    let part = (
        segment,
        continues_before(volume, ray, range, segment, offset),
    );
    let termination = volume.material.termination();
    let walk = (ctx.accel, ctx.jitter);
    first_opaque_crossing(volume, ray, part, walk, stats, |hit, iso, stats| {
        let color = shade(hit, iso, iso.opacity * (1.0 - acc.opacity), stats);
        acc.add(color, iso.opacity);
        acc.opacity <= termination
    })
}

/// An isosurface crossing a camera ray shows: the hit, the index of its surface material in
/// the scene's, and the weight of its shaded colour in the ray's.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SeenCrossing {
    /// The crossing on the camera ray.
    pub hit: Hit,
    /// The index of its surface material.
    pub material: usize,
    /// Its opacity times the transmittance in front of it.
    pub weight: f32,
}

/// The isosurface crossings a camera ray (traced over [`Interval::POSITIVE`], as
/// [`trace_layer_from`] traces it behind a front of opacity `front`) shows in front of every
/// other surface, into `seen`, front to back, each with the weight [`trace_layer_from`] gives
/// its shaded colour: the translucent ones up to the first opaque one (included) or to the
/// one at which the opacity passes the volume's termination. Returns whether the ray ended
/// there (on an opaque crossing, or terminated). In a sort-last render the scene holds one
/// brick, so the crossings are the brick's, and `front` is the bricks' in front.
pub(crate) fn isosurface_crossings(
    ctx: &TraceContext,
    ray: &Ray,
    front: f32,
    seen: &mut Vec<SeenCrossing>,
    stats: &mut RayStats,
) -> bool {
    let scene = ctx.scene;
    let range = Interval::POSITIVE;
    let t_end = scene
        .intersect_surfaces(ray, range)
        .map_or(range.max, |(hit, _)| hit.t);
    let range = Interval::new(range.min, t_end);
    let mut acc = Composite {
        color: Rgb::ZERO,
        opacity: front,
    };
    for (_, volume, segment) in scene.volumes_along(*ray, range) {
        if volume.material.mode() != VolumeMode::Isosurface {
            continue;
        }
        let part = (volume, segment);
        let end = composite_crossings(
            ctx,
            ray,
            range,
            part,
            &mut acc,
            stats,
            |hit, iso, weight, _| {
                seen.push(SeenCrossing {
                    hit,
                    material: iso.material,
                    weight,
                });
                Rgb::ZERO
            },
        );
        match end {
            CrossingsEnd::Opaque(hit, material) => {
                seen.push(SeenCrossing {
                    hit,
                    material,
                    weight: 1.0 - acc.opacity,
                });
                return true;
            }
            CrossingsEnd::Stopped => return true,
            CrossingsEnd::Through => {}
        }
    }
    false
}
