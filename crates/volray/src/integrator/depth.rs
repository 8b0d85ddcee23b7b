//! The depth a pixel shows, for compositing with other renders: the distance along its camera
//! ray to the first opaque surface, or to the sample where the opacity accumulated through the
//! volumes reaches one half, whichever comes first (`+inf` when neither happens).
//!
//! The volumes are walked with their own sink (opacity only, no shading), on the same sample
//! grid and with the same skipping as the picture's rays, so the depth is where the picture's
//! rays pass the threshold, and the colour loop pays nothing for it when no depth is asked.

use super::overlap::{Member, Span, for_each_sample, span_grid, spans};
use super::raycast::isosurface::for_each_crossing;
use super::walk::{PacketRun, Sink, Skip, Walk};
use super::{Accel, RayStats, continues_before};
use crate::math::{Interval, Ray, Vec3};
use crate::scene::Scene;
use crate::simd::{Avx2, Isa};
use crate::volume::VolumeMode;
use crate::volume::{CellPacket, CellSampler, Grid, LANES, Volume, Voxel};
use crate::with_grid;

/// The accumulated opacity at which a volume counts as the depth a pixel shows.
pub const DEPTH_OPACITY: f32 = 0.5;

/// The depth along `ray` (unit direction) within `range`: the nearest surface hit's `t`, unless
/// the volumes in front of it reach [`DEPTH_OPACITY`] first, then that sample's `t`; `+inf`
/// when the ray meets neither. Counts the samples as volume samples.
#[must_use]
pub fn first_depth(
    scene: &Scene,
    ray: &Ray,
    range: Interval,
    accel: Accel,
    stats: &mut RayStats,
) -> f32 {
    let surface = scene.intersect_surfaces(ray, range);
    let t_end = surface.map_or(range.max, |(hit, _)| hit.t);
    // The transmittance left: the opacity reaches the threshold when it falls to `1 - 0.5`.
    let mut transmittance = 1.0f32;
    let range = Interval::new(range.min, t_end);
    let found = volumes_depth(scene, ray, range, accel, &mut transmittance, stats);
    found.unwrap_or_else(|| surface.map_or(f32::INFINITY, |(hit, _)| hit.t))
}

/// The volumes' part of [`first_depth`] behind a front that lets `front` of the light through
/// (`front` above `1 - DEPTH_OPACITY`): the `t` of the sample at which the transmittance,
/// starting from `front`, falls to the threshold before the nearest surface in `range`, or
/// `None` when it does not, and the transmittance left there (at the nearest surface, or the
/// end of `range`, when it does not fall). A brick of a split volume finds with it its own
/// transmittance along the depth walk (from a `front` of 1) and the depth of the pixels whose
/// threshold lies in its cells, given the transmittance of the bricks in front.
#[must_use]
pub fn depth_behind(
    scene: &Scene,
    ray: &Ray,
    range: Interval,
    accel: Accel,
    front: f32,
    stats: &mut RayStats,
) -> (Option<f32>, f32) {
    let t_end = scene
        .intersect_surfaces(ray, range)
        .map_or(range.max, |(hit, _)| hit.t);
    let mut transmittance = front;
    let found = volumes_depth(
        scene,
        ray,
        Interval::new(range.min, t_end),
        accel,
        &mut transmittance,
        stats,
    );
    (found, transmittance)
}

/// Walks the volumes along `range` front to back, carrying `transmittance`; the `t` where it
/// falls to the threshold, if it does.
fn volumes_depth(
    scene: &Scene,
    ray: &Ray,
    range: Interval,
    accel: Accel,
    transmittance: &mut f32,
    stats: &mut RayStats,
) -> Option<f32> {
    if scene.has_overlapping_volumes() {
        spans(scene, ray, range)
            .iter()
            .find_map(|span| match span.members[..] {
                [index] => {
                    let volume = &scene.volumes()[index];
                    let part = (span.range, false);
                    segment_depth(volume, ray, part, accel, transmittance, stats)
                }
                _ => blend_depth(scene, ray, span, transmittance, stats),
            })
    } else {
        scene
            .volumes_along(*ray, range)
            .find_map(|(_, volume, segment)| {
                // A brick's first crossing may lie between its first sample and the one a
                // step before it, in the brick in front; the depth walk is unjittered.
                let part = (segment, continues_before(volume, ray, range, segment, 0.0));
                segment_depth(volume, ray, part, accel, transmittance, stats)
            })
    }
}

/// The depth within one volume's `segment`, if the transmittance falls to the threshold there.
/// `continues`: the segment's first sample continues the one a step before it (a brick's
/// part of the ray, [`continues_before`]), which brackets an isosurface crossing with it.
fn segment_depth(
    volume: &Volume,
    ray: &Ray,
    (segment, continues): (Interval, bool),
    accel: Accel,
    transmittance: &mut f32,
    stats: &mut RayStats,
) -> Option<f32> {
    if volume.material.mode() == VolumeMode::Isosurface {
        // Each surface crossed keeps `1 - opacity` of the transmittance.
        let mut found = None;
        for_each_crossing(
            volume,
            ray,
            (segment, continues),
            accel,
            0.0,
            stats,
            |hit, iso, _| {
                *transmittance *= 1.0 - iso.opacity;
                if *transmittance <= 1.0 - DEPTH_OPACITY {
                    found = Some(hit.t);
                }
                found.is_none()
            },
        );
        return found;
    }
    with_grid!(&volume.data, grid => {
        volume_depth(volume, grid, ray, segment, accel, transmittance, stats)
    })
}

/// The depth within a span where volumes overlap: their extinctions add at each sample.
fn blend_depth(
    scene: &Scene,
    ray: &Ray,
    span: &Span,
    transmittance: &mut f32,
    stats: &mut RayStats,
) -> Option<f32> {
    let mut members = Member::of_span(scene, ray, span);
    let (step, _) = span_grid(&members, 0.0);
    let mut found = None;
    for_each_sample(span.range, step, 0.0, |t| {
        let p = ray.at(t);
        let mut sigma_t = 0.0;
        for member in &mut members {
            if member.keeps(t) {
                stats.volume_samples += 1;
                sigma_t += member.sample(p).map_or(0.0, |s| s.sigma);
            }
        }
        *transmittance *= (-sigma_t * step).exp();
        if *transmittance <= 1.0 - DEPTH_OPACITY {
            found = Some(t);
        }
        found.is_some()
    });
    found
}

/// Walks one volume's `segment`, multiplying `transmittance` by `1 - alpha` per sample; the
/// `t` of the sample at which it falls to `1 - DEPTH_OPACITY` or below, if one does.
fn volume_depth<T: Voxel>(
    volume: &Volume,
    grid: &Grid<T>,
    ray: &Ray,
    segment: Interval,
    accel: Accel,
    transmittance: &mut f32,
    stats: &mut RayStats,
) -> Option<f32> {
    let walk = Walk {
        volume,
        ray,
        segment,
        accel,
        avx: Avx2::detect(),
        // The depth is taken along the pixel centre's ray, on the unjittered grid.
        offset: 0.0,
        continues: false,
    };
    let mut sink = DepthSink {
        volume,
        p: *transmittance,
        t: None,
        stats,
    };
    walk.run(grid, &mut sink);
    *transmittance = sink.p;
    sink.t
}

/// The depth sink: the transmittance so far and the `t` where it fell to the threshold.
struct DepthSink<'a> {
    volume: &'a Volume,
    p: f32,
    t: Option<f32>,
    stats: &'a mut RayStats,
}

/// The transmittance at which the opacity has reached [`DEPTH_OPACITY`].
const THRESHOLD: f32 = 1.0 - DEPTH_OPACITY;

impl<'a> Sink for DepthSink<'a> {
    type Run<'r>
        = DepthRun<'r, 'a>
    where
        Self: 'r;

    /// Transparent samples leave the opacity as it is.
    #[inline]
    fn skip(&self) -> Skip {
        Skip::Transparent
    }

    #[inline]
    fn sample<T: Voxel>(&mut self, grid: &Grid<T>, t: f32, _: Vec3, l: Vec3, value: f32) -> bool {
        self.stats.volume_samples += 1;
        let alpha = self.volume.rescaled.lookup(value).1;
        if alpha > 0.0 {
            self.p *= 1.0 - alpha * self.volume.gradient_factor(grid, l);
        }
        if self.p <= THRESHOLD {
            self.t = Some(t);
            return true;
        }
        false
    }

    #[inline(always)]
    fn begin_run(&mut self, _: f32) -> DepthRun<'_, 'a> {
        DepthRun { sink: self }
    }
}

/// The depth sink over one run of packets.
struct DepthRun<'r, 'a> {
    sink: &'r mut DepthSink<'a>,
}

impl PacketRun for DepthRun<'_, '_> {
    #[inline(always)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        isa: I,
        _: &CellSampler<'_, 'id, T>,
        _: &CellPacket<'id>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> bool {
        let sink = &mut *self.sink;
        let alpha = sink.volume.table.lookup_lanes(isa, values).1;
        for (i, a) in alpha.iter().enumerate().take(count) {
            sink.stats.volume_samples += 1;
            sink.p *= 1.0 - a;
            if sink.p <= THRESHOLD {
                sink.t = Some((k + i as i64) as f32 * sink.volume.world_step);
                return true;
            }
        }
        false
    }

    #[inline(always)]
    fn finish(self) {}
}
