//! Isosurfaces of a volume: the first place along a ray segment where the reconstructed value
//! crosses one of the volume's iso-values. The walk's samples bracket the crossing (the value
//! at two consecutive samples lies on either side), then regula falsi on the trilinear field
//! along the ray refines it to 1e-5 of a step; the normal is the volume's gradient there
//! (central differences blended across the cell, as the shading of composited volumes uses).
//!
//! Macrocells whose value range holds no iso-value are skipped: the field inside lies on one
//! side of every iso-value, so a crossing can only lie between the last sample before such a
//! macrocell and its entry, which the sink brackets when it is told of the skip (and the
//! macrocell's side then stands for the samples it did not take).

use crate::geometry::Hit;
use crate::integrator::walk::{PacketRun, Sink, Skip, Walk, first_sample, sample_offset, sample_t};
use crate::integrator::{Accel, RayStats};
use crate::math::{Interval, Ray, Vec3};
use crate::simd::{Avx2, Isa};
use crate::volume::{
    CellPacket, CellSampler, Filter, Grid, IsoNormal, IsoSurface, LANES, Volume, Voxel, sampler,
};
use crate::with_grid;

/// The most refinement steps of a bracketed crossing (enough for bisection alone, which the
/// refinement falls back to, to take any bracket below float resolution).
const REFINEMENTS: usize = 40;

/// The refined crossing lies within this fraction of a step of the root.
const ROOT_TOLERANCE: f32 = 1e-5;

/// The most crossings [`for_each_crossing`] visits along one segment: far more nested
/// surfaces than a picture shows, and a bound on the work of a ray that meets a noisy field.
const MAX_CROSSINGS: usize = 1024;

/// Calls `f` with each isosurface crossing along `segment`, front to back, while it returns
/// true: the hit and the isosurface crossed. After a crossing the search goes on from the hit
/// (seeded with its iso-value, so the surface just found is not found again). `continues`:
/// the segment's first sample continues the one a step before it ([`Walk::continues`]; a
/// brick's part of a ray), so a crossing between the two is found here.
pub(crate) fn for_each_crossing(
    volume: &Volume,
    ray: &Ray,
    (segment, continues): (Interval, bool),
    accel: Accel,
    jitter: f32,
    stats: &mut RayStats,
    mut f: impl FnMut(Hit, &IsoSurface, &mut RayStats) -> bool,
) {
    let isos = volume.material.isosurfaces();
    let mut from = None;
    let mut rest = (segment, continues);
    for _ in 0..MAX_CROSSINGS {
        let Some((hit, iso)) = next_isosurface(volume, ray, rest, accel, jitter, from, stats)
        else {
            return;
        };
        // A search must move on; one that found its own start again would loop.
        if from.is_some_and(|(t, _)| hit.t <= t) || !f(hit, &isos[iso], stats) {
            return;
        }
        from = Some((hit.t, isos[iso].value));
        rest = (Interval::new(hit.t, segment.max), false);
    }
}

/// Where a walk of a segment's isosurface crossings ([`first_opaque_crossing`]) ended.
#[derive(Clone, Copy, Debug)]
pub(crate) enum CrossingsEnd {
    /// On an opaque crossing: the hit and the index of its surface material.
    Opaque(Hit, usize),
    /// Where the caller stopped it at a translucent crossing.
    Stopped,
    /// At the end of the segment.
    Through,
}

/// The crossings of `part` of `ray` ([`for_each_crossing`]) front to back up to the first
/// opaque one: each translucent one before it goes to `translucent`, which returns false to
/// stop there.
pub(crate) fn first_opaque_crossing(
    volume: &Volume,
    ray: &Ray,
    part: (Interval, bool),
    (accel, jitter): (Accel, f32),
    stats: &mut RayStats,
    mut translucent: impl FnMut(Hit, &IsoSurface, &mut RayStats) -> bool,
) -> CrossingsEnd {
    let mut end = CrossingsEnd::Through;
    for_each_crossing(
        volume,
        ray,
        part,
        accel,
        jitter,
        stats,
        |hit, iso, stats| {
            if iso.opacity >= 1.0 {
                end = CrossingsEnd::Opaque(hit, iso.material);
                return false;
            }
            if !translucent(hit, iso, stats) {
                end = CrossingsEnd::Stopped;
                return false;
            }
            true
        },
    );
    end
}

/// The first isosurface crossing of `volume` along `segment` of `ray`: the hit (geometric and
/// shading normal the unit gradient, pointing towards larger values) and the index of the
/// iso-value crossed in the volume's [`isosurfaces`](crate::volume::VolumeMaterial::isosurfaces).
/// A previous crossing `from` (its `t` and value) seeds the search as its last sample, as does
/// the sample before the segment when it `continues`.
fn next_isosurface(
    volume: &Volume,
    ray: &Ray,
    (segment, continues): (Interval, bool),
    accel: Accel,
    jitter: f32,
    from: Option<(f32, f32)>,
    stats: &mut RayStats,
) -> Option<(Hit, usize)> {
    let isos = volume.material.isosurfaces();
    if isos.is_empty() || segment.is_empty() {
        return None;
    }
    let walk = Walk {
        volume,
        ray,
        segment,
        accel,
        avx: Avx2::detect(),
        offset: sample_offset(volume, jitter),
        continues,
    };
    let step = volume.world_step;
    with_grid!(&volume.data, grid => {
        let mut sink = IsoSink {
            isos,
            step,
            offset: walk.offset,
            before_t: sample_t(first_sample(segment.min, step, walk.offset) - 1, walk.offset, step),
            previous: from,
            after: from.map_or(f32::NEG_INFINITY, |(t, _)| t),
            bracket: None,
            samples: 0,
        };
        walk.run(grid, &mut sink);
        stats.volume_samples += sink.samples;
        let (t0, t1, iso) = sink.bracket?;
        let lattice = &volume.lattice;
        // The field along the ray in lattice coordinates: one transform, then a line; in the
        // whole lattice's coordinates, then moved into a brick's own (exact, as the walk's
        // samples are, so a brick refines and shades a crossing as the whole volume does).
        let (frame, shift) = volume.sample_frame();
        let (l0, dl) = (frame.lattice_from_world(ray.origin), frame.lattice_step(ray.dir));
        let filter = volume.material.filter();
        let value = |t: f32| sampler::reconstruct(grid, l0 + dl * t - shift, filter);
        let tol = ROOT_TOLERANCE * volume.world_step;
        let t = refine(value, t0, t1, isos[iso].value, tol);
        let point = ray.at(t);
        let l = volume.lattice_coords(point);
        let g = match (volume.material.iso_normal(), filter) {
            (IsoNormal::Analytic, Filter::Trilinear | Filter::Nearest) => {
                sampler::trilinear_gradient(grid, l, lattice.cellsize())
            }
            _ => sampler::reconstruct_gradient(grid, l, lattice.cellsize(), filter),
        };
        let g = lattice.world_from_local(g);
        let normal = g.try_normalize().unwrap_or(-ray.dir);
        Some((Hit::flat(t, point, normal), iso))
    })
}

/// The root of `value(t) = iso` in `[t0, t1]`, where `value - iso` changes sign (or is zero at
/// an end), by the Illinois variant of regula falsi: the secant through the bracket's ends,
/// with the stale end's value halved when the same end moves twice, so the bracket shrinks
/// superlinearly even where the field is curved. Stops when the bracket is shorter than `tol`
/// or than float resolution, or after [`REFINEMENTS`] steps (bisection would need about 17 to
/// take a half-cell bracket to 1e-5 of a cell; this takes 3 to 6).
fn refine(value: impl Fn(f32) -> f32, t0: f32, t1: f32, iso: f32, tol: f32) -> f32 {
    let (mut a, mut b) = (t0, t1);
    let (mut fa, mut fb) = (value(a) - iso, value(b) - iso);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 || !(fa.is_finite() && fb.is_finite()) {
        return b;
    }
    // Which end moved last: -1 for `b`, 1 for `a`, 0 for neither yet.
    let mut side = 0;
    let mut m = 0.5 * (a + b);
    for _ in 0..REFINEMENTS {
        if b - a <= tol {
            break;
        }
        m = b - fb * (b - a) / (fb - fa);
        if !(a < m && m < b) {
            m = 0.5 * (a + b);
            if m <= a || m >= b {
                break; // a and b are adjacent floats
            }
        }
        let fm = value(m) - iso;
        if fm == 0.0 {
            return m;
        }
        if (fm < 0.0) == (fb < 0.0) {
            b = m;
            fb = fm;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = m;
            fa = fm;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    m
}

/// The index of the first iso-value (in `isos` order) that lies between `a` and `b`
/// (inclusive of `b`, so a sample exactly on the surface counts once), if any.
fn crossed(isos: &[IsoSurface], a: f32, b: f32) -> Option<usize> {
    if !(a.is_finite() && b.is_finite()) {
        return None;
    }
    isos.iter()
        .map(|s| s.value)
        .position(|iso| (a < iso && iso <= b) || (b <= iso && iso < a))
}

/// The isosurface sink: the previous sample's `t` and value, and the first bracket found.
struct IsoSink<'a> {
    isos: &'a [IsoSurface],
    step: f32,
    /// The walk's sample-grid offset.
    offset: f32,
    /// The `t` of the sample one step before the segment's first.
    before_t: f32,
    previous: Option<(f32, f32)>,
    /// The previous crossing's `t`: a sample there is the crossing itself, whose value the
    /// walk may reconstruct a rounding away from the iso-value the refinement found there
    /// (on its side of the surface or the other), so it brackets nothing.
    after: f32,
    bracket: Option<(f32, f32, usize)>,
    samples: u64,
}

impl IsoSink<'_> {
    /// One sample at `t` with `value`; true once a crossing is bracketed.
    #[inline(always)]
    fn take(&mut self, t: f32, value: f32) -> bool {
        self.samples += 1;
        if t <= self.after {
            return false;
        }
        if let Some((t0, v0)) = self.previous
            && let Some(iso) = crossed(self.isos, v0, value)
        {
            self.bracket = Some((t0, t, iso));
            return true;
        }
        if value.is_finite() {
            self.previous = Some((t, value));
        }
        false
    }
}

impl<'a> Sink for IsoSink<'a> {
    type Run<'r>
        = &'r mut IsoSink<'a>
    where
        Self: 'r;

    #[inline]
    fn skip(&self) -> Skip {
        Skip::Range
    }

    /// A macrocell can hold a crossing only when an iso-value lies in its value range.
    #[inline]
    fn may_change(&self, lo: f32, hi: f32) -> bool {
        self.isos.iter().any(|s| lo <= s.value && s.value <= hi)
    }

    /// Every value in the skipped macrocell (its entry included) is on the side of each
    /// iso-value that `lo` is: a crossing since the last sample lies before its entry.
    #[inline]
    fn skipped(&mut self, lo: f32, _: f32, t: Interval) -> bool {
        if let Some((t0, v0)) = self.previous
            && let Some(iso) = crossed(self.isos, v0, lo)
        {
            self.bracket = Some((t0, t.min, iso));
            return true;
        }
        // The macrocell's exit stands for its samples: on their side of every iso-value.
        self.previous = Some((t.max, lo));
        false
    }

    /// No crossing is bracketed across cut-away space.
    #[inline]
    fn cut(&mut self) {
        self.previous = None;
    }

    /// The sample before the segment, in the brick in front, brackets a crossing with the
    /// segment's first as it does in the whole volume's walk.
    #[inline]
    fn continues(&mut self, before: f32) {
        if before.is_finite() {
            self.previous = Some((self.before_t, before));
        }
    }

    /// The sample's `t` is its grid index's, as the packets and the sample before a
    /// segment have it, so a bracket and its refined crossing do not depend on which kernel
    /// took the sample, or on where a brick's segment begins.
    #[inline]
    fn sample<T: Voxel>(&mut self, _: &Grid<T>, t: f32, _: Vec3, _: Vec3, value: f32) -> bool {
        self.take(t, value)
    }

    #[inline(always)]
    fn begin_run(&mut self, _: f32) -> &mut IsoSink<'a> {
        self
    }
}

impl PacketRun for &mut IsoSink<'_> {
    #[inline(always)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        _: I,
        _: &CellSampler<'_, 'id, T>,
        _: &CellPacket<'id>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> bool {
        for (i, &v) in values[..count].iter().enumerate() {
            let t = sample_t(k + i as i64, self.offset, self.step);
            if self.take(t, v) {
                return true;
            }
        }
        false
    }

    #[inline(always)]
    fn finish(self) {}

    #[inline(always)]
    fn may_change(&self, lo: f32, hi: f32) -> bool {
        Sink::may_change(&**self, lo, hi)
    }

    /// As for a skipped macrocell: the packet's last sample stands for its samples.
    #[inline(always)]
    fn skipped(&mut self, lo: f32, hi: f32, t: Interval) -> bool {
        Sink::skipped(&mut **self, lo, hi, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_and_refinement() {
        let iso = |values: &[f32]| -> Vec<IsoSurface> {
            values
                .iter()
                .map(|&value| IsoSurface {
                    value,
                    material: 0,
                    opacity: 1.0,
                })
                .collect()
        };
        assert_eq!(crossed(&iso(&[0.5]), 0.2, 0.7), Some(0));
        assert_eq!(crossed(&iso(&[0.5]), 0.7, 0.2), Some(0));
        assert_eq!(crossed(&iso(&[0.5]), 0.2, 0.4), None);
        assert_eq!(crossed(&iso(&[0.9, 0.5]), 0.2, 0.7), Some(1));
        assert_eq!(crossed(&iso(&[0.5]), f32::NAN, 0.7), None);
        for (iso, tol) in [(2.0f32, 1e-6), (3.9, 1e-6), (0.01, 1e-3)] {
            let root = refine(|t| t * t, 0.0, 2.0, iso, tol);
            assert!((root - iso.sqrt()).abs() <= tol, "{iso}: {root}");
        }
        // A crossing at an end is that end; a step function still converges by bisection.
        assert_eq!(refine(|t| t, 0.0, 1.0, 0.0, 1e-6), 0.0);
        let step = refine(|t| if t < 0.3 { 0.0 } else { 1.0 }, 0.0, 1.0, 0.5, 1e-6);
        assert!((step - 0.3).abs() < 1e-6, "{step}");
    }

    #[test]
    fn a_sample_at_the_previous_crossing_brackets_nothing() {
        // The refinement put a crossing of 90 exactly on a sample, which the walk
        // reconstructs a rounding below 90: the search from there must not find that crossing
        // again (which would end the search), but the next one.
        let isos = [90.0, 170.0].map(|value| IsoSurface {
            value,
            material: 0,
            opacity: 0.5,
        });
        let mut sink = IsoSink {
            isos: &isos,
            step: 0.5,
            offset: 0.0,
            before_t: 876.5,
            previous: Some((877.0, 90.0)),
            after: 877.0,
            bracket: None,
            samples: 0,
        };
        assert!(!sink.take(877.0, 89.99999));
        assert!(!sink.take(877.5, 95.0));
        assert!(sink.take(878.0, 171.0));
        assert_eq!(sink.bracket, Some((877.5, 878.0, 1)));
    }
}
