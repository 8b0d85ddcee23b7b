//! Free-flight sampling and transmittance in heterogeneous media by null-collision tracking
//! (pbrt-v4 section 14.2; Novak et al. 2018, "Monte Carlo Methods for Volumetric Light
//! Transport Simulation"): delta tracking samples the first real collision, ratio tracking
//! estimates transmittance. Both walk the macrocell interval iterator the ray marcher uses and
//! take a local majorant per macrocell from its value range (or one global majorant, for
//! comparison). Both are unbiased whenever the majorant bounds `sigma_t`, which the padded
//! macrocell ranges guarantee.

use crate::color::Rgb;
use crate::integrator::RayStats;
use crate::math::{Interval, Ray, Rng, Vec3};
use crate::scene::MajorantKind;
use crate::volume::{CellSampler, Filter, MacrocellIter, Volume, sampler};
use crate::with_grid;

/// Extinction `sigma_t` and transfer-function colour of a medium at world point `p`: the
/// value reconstructed with the volume's filter (trilinear: the cell sampler's, equal to the
/// reference sampler's up to rounding) through the exact transfer function, times
/// `density_scale`.
#[must_use]
pub fn medium_at(volume: &Volume, p: Vec3) -> (f32, Rgb) {
    let l = volume.lattice_coords(p);
    let cellsize = volume.lattice.cellsize();
    let value = match volume.material.filter() {
        Filter::Trilinear => with_grid!(&volume.data, g => {
            CellSampler::with(g, cellsize, |cells| cells.value(&cells.cell(l)))
        }),
        filter => with_grid!(&volume.data, g => sampler::reconstruct(g, l, filter)),
    };
    if !value.is_finite() {
        // Non-finite voxels (and samples next to them) are no medium.
        return (0.0, Rgb::ZERO);
    }
    let (color, attenuation) = volume.transfer.lookup(value);
    (attenuation * volume.density_scale, color)
}

/// A real collision found by [`delta_track`].
///
/// ```
/// use volray::color::Rgb;
/// use volray::integrator::{RayStats, delta_track};
/// use volray::math::{Aabb, Interval, Ray, Rng, Vec3};
/// use volray::scene::MajorantKind;
/// use volray::volume::*;
///
/// // A homogeneous medium, sigma_t = 3 per unit, filling the unit cube.
/// let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
/// let data = VoxelData::F32(Grid::new([2, 2, 2], vec![1.0; 8])?);
/// let point = ControlPoint { value: 1.0, color: Rgb::ONE, attenuation: 3.0 };
/// let tf = TransferFunction::new(vec![point]).unwrap();
/// let medium = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0)?;
/// let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
/// let inside = Interval::new(1.0, 2.0);
/// let (mut rng, mut stats) = (Rng::new(7, 0), RayStats::default());
/// let hits = (0..2000)
///     .filter_map(|_| delta_track(&medium, &ray, inside, MajorantKind::Local, &mut rng, &mut stats))
///     .inspect(|c| assert!(inside.contains(c.t) && (c.sigma_t - 3.0).abs() < 1e-4))
///     .count();
/// // Beer-Lambert: a collision before the exit with probability 1 - exp(-3).
/// assert!((hits as f32 / 2000.0 - (1.0 - (-3.0f32).exp())).abs() < 0.03);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Collision {
    /// Distance along the ray.
    pub t: f32,
    /// `sigma_t` there.
    pub sigma_t: f32,
    /// Transfer-function colour there.
    pub color: Rgb,
}

/// Calls `f(span, majorant)` for consecutive pieces of `segment` that the crop box and clip
/// sphere keep, front to back, until it returns false: one piece per macrocell (of the
/// volume's own grid for `Local`, of the grid `Auto` chose) with its local majorant, or each
/// kept piece with the volume's global majorant (`Global`, or `Auto`'s choice). Cut-away
/// space holds no medium, so no collision is drawn there.
fn for_each_span(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    mut f: impl FnMut(Interval, f32) -> bool,
) {
    let grid = match kind {
        MajorantKind::Auto => volume.tracking_grid(),
        MajorantKind::Local => Some(&volume.macrocells),
        MajorantKind::Global => None,
    };
    for &piece in volume.kept_pieces(ray, segment).as_slice() {
        match grid {
            None => {
                if !f(piece, volume.macrocells.global_majorant()) {
                    return;
                }
            }
            Some(m) => {
                for span in MacrocellIter::new(m, &volume.lattice, ray, piece) {
                    if !f(span.t, m.majorant(span.index)) {
                        return;
                    }
                }
            }
        }
    }
}

/// An exponential step of rate `majorant`: `-ln(1 - u) / majorant`.
#[inline]
fn free_step(majorant: f32, rng: &mut Rng) -> f32 {
    -(1.0 - rng.uniform()).ln() / majorant
}

/// A tentative collision: where, `sigma_t` and colour there, and the majorant it was drawn with.
struct Tentative {
    t: f32,
    sigma_t: f32,
    color: Rgb,
    majorant: f32,
}

/// Walks the tentative collisions along `segment`, front to back: exponential steps of rate
/// `majorant` within each span (memoryless, so restarting at each span boundary with the next
/// span's majorant is exact), calling `f` at each until it returns false. Spans of majorant 0
/// hold no medium and are crossed for free.
fn for_each_tentative(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    rng: &mut Rng,
    mut f: impl FnMut(Tentative, &mut Rng) -> bool,
) {
    for_each_span(volume, ray, segment, kind, |span, majorant| {
        // No medium in the span (a NaN majorant cannot arise; it would be crossed the same).
        if majorant.is_nan() || majorant <= 0.0 {
            return true;
        }
        let mut t = span.min;
        loop {
            t += free_step(majorant, rng);
            if t >= span.max {
                return true;
            }
            let (sigma_t, color) = medium_at(volume, ray.at(t));
            let tentative = Tentative {
                t,
                sigma_t,
                color,
                majorant,
            };
            if !f(tentative, rng) {
                return false;
            }
        }
    });
}

/// The medium `MajorantKind::Auto` samples in closed form: a homogeneous volume's
/// ([`Volume::homogeneous_medium`]), where a majorant equal to `sigma_t` makes every tentative
/// collision real and tracking reduces to the exponential distribution. `Local` and `Global`
/// always track (for comparison).
fn closed_form(volume: &Volume, kind: MajorantKind) -> Option<(f32, Rgb)> {
    match kind {
        MajorantKind::Auto => volume.homogeneous_medium(),
        MajorantKind::Local | MajorantKind::Global => None,
    }
}

/// The first collision in a homogeneous medium of extinction `sigma_t` along `segment`: one
/// exponential free flight of rate `sigma_t`, laid along the kept pieces of the segment in
/// turn (cut-away space holds no medium, and the distribution is memoryless, so the flight
/// left over at a piece's end continues in the next). The same distribution delta tracking
/// gives, from one random number.
#[inline(never)]
fn closed_form_collision(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    (sigma_t, color): (f32, Rgb),
    rng: &mut Rng,
    stats: &mut RayStats,
) -> Option<Collision> {
    if !(sigma_t > 0.0 && sigma_t.is_finite()) {
        return None;
    }
    let mut flight = free_step(sigma_t, rng);
    for &piece in volume.kept_pieces(ray, segment).as_slice() {
        let t = piece.min + flight;
        if t < piece.max {
            stats.real_collisions += 1;
            return Some(Collision { t, sigma_t, color });
        }
        flight -= piece.max - piece.min;
    }
    None
}

/// Beer-Lambert transmittance `exp(-sigma_t d)` of a homogeneous medium over the length `d`
/// of `segment` that its cuts keep: what ratio tracking estimates, exactly.
#[inline(never)]
fn closed_form_transmittance(volume: &Volume, ray: &Ray, segment: Interval, sigma_t: f32) -> f32 {
    let kept: f32 = volume
        .kept_pieces(ray, segment)
        .as_slice()
        .iter()
        .map(|p| p.max - p.min)
        .sum();
    if sigma_t > 0.0 {
        (-sigma_t * kept).exp()
    } else {
        1.0
    }
}

/// Delta (Woodcock) tracking along `segment`: tentative collisions at rate `majorant`, each
/// real with probability `sigma_t / majorant`. Returns the first real collision, or `None`
/// when the ray leaves the segment (with probability equal to the segment's transmittance).
/// A homogeneous medium under `Auto` is sampled in closed form instead.
pub fn delta_track(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> Option<Collision> {
    match closed_form(volume, kind) {
        Some(medium) => closed_form_collision(volume, ray, segment, medium, rng, stats),
        None => tracked_collision(volume, ray, segment, kind, rng, stats),
    }
}

/// [`delta_track`] by tentative collisions.
fn tracked_collision(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> Option<Collision> {
    let mut found = None;
    for_each_tentative(volume, ray, segment, kind, rng, |c, rng| {
        if rng.uniform() * c.majorant < c.sigma_t {
            stats.real_collisions += 1;
            found = Some(Collision {
                t: c.t,
                sigma_t: c.sigma_t,
                color: c.color,
            });
            return false;
        }
        stats.null_collisions += 1;
        true
    });
    found
}

/// Below this weight, ratio tracking plays Russian roulette (survivors carry the threshold).
const ROULETTE_BELOW: f32 = 0.1;

/// Ratio tracking along `segment`: at each tentative collision the transmittance estimate is
/// multiplied by `1 - sigma_t / majorant`. Unbiased; once the estimate is small, Russian
/// roulette ends most walks early without bias. A homogeneous medium under `Auto` gives its
/// exact transmittance instead (no variance, no random numbers).
pub fn ratio_track(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> f32 {
    match closed_form(volume, kind) {
        Some((sigma_t, _)) => closed_form_transmittance(volume, ray, segment, sigma_t),
        None => tracked_transmittance(volume, ray, segment, kind, rng, stats),
    }
}

/// [`ratio_track`] by tentative collisions.
fn tracked_transmittance(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    kind: MajorantKind,
    rng: &mut Rng,
    stats: &mut RayStats,
) -> f32 {
    let mut transmittance = 1.0f32;
    for_each_tentative(volume, ray, segment, kind, rng, |c, rng| {
        stats.null_collisions += 1;
        transmittance *= (1.0 - c.sigma_t / c.majorant).max(0.0);
        if transmittance < ROULETTE_BELOW {
            // Survive with probability T / threshold, carrying the threshold: E = T.
            if transmittance <= 0.0 || rng.uniform() * ROULETTE_BELOW >= transmittance {
                transmittance = 0.0;
                return false;
            }
            transmittance = ROULETTE_BELOW;
        }
        true
    });
    transmittance
}
