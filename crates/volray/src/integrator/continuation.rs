//! Where a brick's walk continues the whole volume's. A pre-integrated sample stands for the
//! segment from the sample one step before it (and an isosurface crossing lies between two
//! samples), so the first sample of a brick's segment needs
//! the value of a sample that lies in the brick in front of it whenever one process's walk of
//! the whole volume takes that sample in the same kept piece. The brick reconstructs it from
//! its ghost layers, which sort-last rendering makes reach a step beyond its cells.

use super::walk::{first_sample, sample_t};
use crate::math::{Interval, Ray};
use crate::volume::Volume;

/// Whether the first sample of `segment`, a brick's part of `ray` within the trace's `range`
/// on the sample grid of `offset`, continues the sample one step before it: one process's
/// walk of the whole volume takes both in the same kept piece, and the volume pre-integrates
/// or shows isosurfaces (only then does a sample depend on the one before: a segment's, or a
/// crossing's bracket). False for a whole volume.
#[must_use]
pub(crate) fn continues_before(
    volume: &Volume,
    ray: &Ray,
    range: Interval,
    segment: Interval,
    offset: f32,
) -> bool {
    let depends = volume.material.sample_reach().depends_on_previous();
    if !(volume.is_brick() && depends) || segment.is_empty() {
        return false;
    }
    let whole = volume.whole_ray_interval(ray, Interval::new(range.min, segment.max));
    let step = volume.world_step;
    let k = first_sample(segment.min, step, offset);
    if whole.is_empty() || first_sample(whole.min, step, offset) >= k {
        return false;
    }
    // The whole walk's kept piece must hold both samples (a piece's samples are those with
    // `t` in `[min, max)`).
    let (before, first) = (sample_t(k - 1, offset, step), sample_t(k, offset, step));
    volume
        .kept_pieces(ray, whole)
        .as_slice()
        .iter()
        .any(|p| p.min <= before && first < p.max)
}
