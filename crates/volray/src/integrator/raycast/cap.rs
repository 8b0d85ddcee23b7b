//! Caps: the cut faces of a volume (clip planes, crop faces, the clip sphere) drawn as
//! surfaces where they cut the material, so a cut-away shows a cross-section rather than a
//! hollow shell.

use crate::integrator::{Composite, MarchInput, RayStats, march};
use crate::math::Interval;
use crate::volume::sampler;
use crate::with_grid;

/// [`march`] piece by piece through what the cuts keep, drawing the cut face where each piece
/// begins at a cut: a surface of the colormap's colour at the value there, lit with the
/// volume's shading model and the cut's normal, of opacity `mu(v) / mu_max` (opaque where the
/// transfer function is at its most opaque, fading with the material's attenuation). True
/// when the ray terminated.
pub(super) fn march_capped(
    input: &MarchInput,
    range: Interval,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let (volume, ray) = (input.volume, input.ray);
    let mu_max = volume.transfer.max_attenuation(f32::MIN, f32::MAX);
    let kept = volume.kept_pieces(ray, input.segment);
    for (&piece, &start) in kept.as_slice().iter().zip(kept.starts()) {
        if let Some(normal) = volume.cut_normal(ray, range, piece.min, start)
            && mu_max > 0.0
        {
            let p = ray.at(piece.min);
            let l = volume.lattice_coords(p);
            let filter = volume.material.filter();
            let value = with_grid!(&volume.data, g => sampler::reconstruct(g, l, filter));
            let (color, mu) = volume.transfer.lookup(value);
            let alpha = (mu / mu_max).clamp(0.0, 1.0);
            if alpha > 0.0 {
                let shaded = if volume.material.shading().is_lit() {
                    input.shade(color, normal, p, stats)
                } else {
                    color
                };
                acc.add(shaded, alpha);
                if acc.opacity > volume.material.termination() {
                    return true;
                }
            }
        }
        if march(
            &MarchInput {
                segment: piece,
                continues: input.continues && piece.min == input.segment.min,
                ..*input
            },
            acc,
            stats,
        ) {
            return true;
        }
    }
    false
}
