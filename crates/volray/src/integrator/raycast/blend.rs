//! Compositing a span where volumes overlap: each sample is every member's sample at the
//! same `t`, blended by the mixture rule of [`overlap`](crate::integrator::overlap) (summed
//! extinction, extinction-weighted shaded colour) and composited "under" like one volume's.
//! Reference kernels only: overlaps are where a scene's volumes meet, seldom most of a
//! picture.

use super::march::{Composite, MarchInput};
use crate::color::Rgb;
use crate::integrator::overlap::{Member, Span, for_each_sample, span_grid};
use crate::integrator::{RayStats, TraceContext};
use crate::math::Ray;

/// Composites `span` (of several volumes) of `ray` into `acc`. Returns true when the opacity
/// passed the termination (the largest of the members').
pub(super) fn composite_blend(
    ctx: &TraceContext,
    ray: &Ray,
    span: &Span,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let scene = ctx.scene;
    let mut members = Member::of_span(scene, ray, span);
    let (step, offset) = span_grid(&members, ctx.jitter);
    let termination = members
        .iter()
        .map(|m| m.volume.material.termination())
        .fold(0.0, f32::max);
    for_each_sample(span.range, step, offset, |t| {
        let p = ray.at(t);
        let mut sigma_t = 0.0;
        let mut emitted = Rgb::ZERO;
        for member in &mut members {
            if !member.keeps(t) {
                continue;
            }
            stats.volume_samples += 1;
            let Some(sample) = member.sample(p) else {
                continue;
            };
            let volume = member.volume;
            let color = if volume.material.shading().is_lit() {
                let input = MarchInput {
                    volume,
                    volume_index: member.index,
                    ray,
                    segment: span.range,
                    ctx,
                    continues: false,
                };
                input.shade(sample.color, member.gradient(sample.l), p, stats)
            } else {
                sample.color
            };
            sigma_t += sample.sigma;
            emitted += color * sample.sigma;
        }
        if sigma_t <= 0.0 {
            return false;
        }
        acc.add(emitted / sigma_t, 1.0 - (-sigma_t * step).exp());
        acc.opacity > termination
    })
}
