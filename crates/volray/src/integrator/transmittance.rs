//! Attenuated shadow rays: the fraction of light that passes along a ray through the scene's
//! volumes (opaque surfaces block it all). The same sampling rule as primary rays (samples at
//! `t = k * world_step` on the ray, the same per-step opacities), the same macrocell interval
//! iterator to skip empty space, and the same early out: a ray stops once less than
//! `1 - termination` of the light is left, and then counts as fully blocked.

use super::raycast::isosurface::for_each_crossing;
use super::segments::{PacketFronts, SampleFront, transparent_skip};
use super::walk::{PacketRun, Sink, Skip, Walk};
use super::{Accel, RayStats};
use crate::color::Rgb;
use crate::math::{Interval, Ray, Vec3};
use crate::scene::Scene;
use crate::simd::{Avx2, Isa};
use crate::volume::VolumeMode;
use crate::volume::{CellPacket, CellSampler, Grid, LANES, PreintegratedTable, Volume, Voxel};
use crate::with_grid;

/// Per-channel transmittance along `ray` over `range`: zero when an opaque surface lies in the
/// range, otherwise the product of every volume's transmittance over its part of the range.
#[must_use]
pub fn transmittance(
    scene: &Scene,
    ray: &Ray,
    range: Interval,
    accel: Accel,
    stats: &mut RayStats,
) -> Rgb {
    if scene.occluded(ray, range) {
        return Rgb::ZERO;
    }
    let mut total = Rgb::ONE;
    for volume in &scene.volumes {
        let segment = volume.ray_interval(ray, range);
        if segment.is_empty() {
            continue;
        }
        total *= volume_transmittance(volume, ray, segment, accel, stats);
        if total.max_element() == 0.0 {
            break;
        }
    }
    total
}

/// Transmittance of one volume along `segment` (already clipped to its box and clip planes).
///
/// The product of `1 - alpha` over the samples is the grey transmittance `P`; per-channel
/// absorption `a_c` scales the attenuation, so channel `c` passes `P^a_c` (since
/// `1 - alpha = exp(-mu * dt)`, `exp(-a_c * mu * dt) = (1 - alpha)^a_c`). Computing the power
/// once at the end keeps the loop a single multiply per sample.
#[must_use]
pub fn volume_transmittance(
    volume: &Volume,
    ray: &Ray,
    segment: Interval,
    accel: Accel,
    stats: &mut RayStats,
) -> Rgb {
    // An opaque isosurface blocks the light where the segment crosses it; a translucent one
    // passes `1 - opacity` of it.
    let p = grey_volume_transmittance(volume, ray, (segment, false), accel, stats);
    light_passed(volume, p)
}

/// The grey transmittance `P = prod (1 - alpha_k)` of a composited volume along `segment`;
/// the march stops once `P` falls to the cutoff below which [`light_passed`] passes nothing,
/// so a stopped march's `P` may be larger than the product of all samples, but not above the
/// cutoff. The `P` of consecutive parts of a segment (the bricks of a split volume) multiply
/// to the whole segment's, and their product falls to the cutoff exactly when the whole
/// segment's march would stop. `continues`: the segment's first sample continues the one
/// before it ([`Walk::continues`]; a brick's part of the shadow ray). For an isosurface, the
/// product of `1 - opacity` over the crossings.
#[must_use]
pub(crate) fn grey_volume_transmittance(
    volume: &Volume,
    ray: &Ray,
    (segment, continues): (Interval, bool),
    accel: Accel,
    stats: &mut RayStats,
) -> f32 {
    if volume.material.mode() == VolumeMode::Isosurface {
        let mut passed = 1.0f32;
        let part = (segment, continues);
        for_each_crossing(volume, ray, part, accel, 0.0, stats, |_, iso, _| {
            passed *= 1.0 - iso.opacity;
            passed > 0.0
        });
        return passed;
    }
    let cutoff = grey_cutoff(volume);
    let part = (segment, continues);
    with_grid!(&volume.data, grid => grey_transmittance(volume, grid, ray, part, cutoff, accel, stats))
}

/// The grey transmittance at or below which every channel passes less than
/// `1 - termination`: `P^a_min` is the largest channel.
fn grey_cutoff(volume: &Volume) -> f32 {
    let a_min = volume.material.absorption().min_element();
    if a_min > 0.0 {
        (1.0 - volume.material.termination()).powf(1.0 / a_min)
    } else {
        0.0
    }
}

/// The light each channel passes through a volume of grey transmittance `p`: `p^a_c`, and
/// nothing at or below the cutoff (the shadow ray's early out); for isosurfaces, `p` in every
/// channel.
#[must_use]
pub(crate) fn light_passed(volume: &Volume, p: f32) -> Rgb {
    if volume.material.mode() == VolumeMode::Isosurface {
        return Rgb::splat(p);
    }
    if p <= grey_cutoff(volume) {
        return Rgb::ZERO;
    }
    let absorption = volume.material.absorption();
    if absorption == Rgb::ONE {
        Rgb::splat(p)
    } else {
        Rgb::new(
            p.powf(absorption.x),
            p.powf(absorption.y),
            p.powf(absorption.z),
        )
    }
}

/// `prod (1 - alpha_k)` over the samples in `segment`, stopping at or below `cutoff`.
fn grey_transmittance<T: Voxel>(
    volume: &Volume,
    grid: &Grid<T>,
    ray: &Ray,
    (segment, continues): (Interval, bool),
    cutoff: f32,
    accel: Accel,
    stats: &mut RayStats,
) -> f32 {
    let walk = Walk {
        volume,
        ray,
        segment,
        accel,
        avx: Avx2::detect(),
        // Shadow rays keep the fixed grid: their light is smooth enough not to ring.
        offset: 0.0,
        continues,
    };
    let mut sink = TransmittanceSink {
        volume,
        ray,
        cutoff,
        p: 1.0,
        stats,
        front: SampleFront::default(),
    };
    walk.run(grid, &mut sink);
    sink.p
}

/// The transmittance sink: multiplies `p` by `1 - alpha` of each sample (the exact transfer
/// function for reference samples, the table for packets) and stops the walk once `p` falls to
/// `cutoff`. `p` only falls, so checking the cutoff after each packet stops at the same answer
/// (zero) as checking after each sample. A pre-integrated volume's samples are segments, as
/// for camera rays (the segment from the sample before, on the shadow ray's grid).
struct TransmittanceSink<'a> {
    volume: &'a Volume,
    ray: &'a Ray,
    cutoff: f32,
    p: f32,
    stats: &'a mut RayStats,
    /// The front of the next reference sample's segment (pre-integrated volumes).
    front: SampleFront,
}

impl Sink for TransmittanceSink<'_> {
    type Run<'r>
        = TransmittanceRun<'r>
    where
        Self: 'r;

    /// Transparent samples leave the transmittance as it is.
    #[inline]
    fn skip(&self) -> Skip {
        transparent_skip(self.volume.material.preintegrated())
    }

    #[inline]
    fn cut(&mut self) {
        self.front.reset();
    }

    #[inline]
    fn continues(&mut self, before: f32) {
        self.front.continues(before);
    }

    #[inline]
    fn sample<T: Voxel>(&mut self, grid: &Grid<T>, _: f32, _: Vec3, l: Vec3, value: f32) -> bool {
        self.stats.shadow_samples += 1;
        let volume = self.volume;
        let alpha = self
            .front
            .classify(volume, volume.material.preintegrated(), value)
            .1;
        if alpha > 0.0 {
            self.p *= 1.0 - alpha * self.volume.gradient_factor(grid, l);
        }
        self.p <= self.cutoff
    }

    #[inline(always)]
    fn begin_run(&mut self, t0: f32) -> TransmittanceRun<'_> {
        let volume = self.volume;
        TransmittanceRun {
            volume,
            ray: self.ray,
            preintegrated: volume.material.preintegrated().then(|| {
                (
                    volume.preintegrated_table(),
                    PacketFronts::new(volume, t0, 0.0, self.front.take()),
                )
            }),
            cutoff: self.cutoff,
            p: self.p,
            shadow_samples: self.stats.shadow_samples,
            out: (&mut self.p, &mut *self.stats),
        }
    }
}

/// The transmittance sink over one run of packets: the product and the counter as values
/// (kept in registers by the loop), written back when the run ends.
struct TransmittanceRun<'r> {
    volume: &'r Volume,
    ray: &'r Ray,
    /// A pre-integrated volume's table and the fronts of the run's segments.
    preintegrated: Option<(&'r PreintegratedTable, PacketFronts)>,
    cutoff: f32,
    p: f32,
    shadow_samples: u64,
    out: (&'r mut f32, &'r mut RayStats),
}

impl PacketRun for TransmittanceRun<'_> {
    #[inline(always)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        isa: I,
        sampler: &CellSampler<'_, 'id, T>,
        _: &CellPacket<'id>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> bool {
        let volume = self.volume;
        let alpha = match &mut self.preintegrated {
            Some((table, fronts)) => {
                let front = fronts.packet(volume, self.ray, sampler, values, k, count);
                table.lookup_lanes(isa, &volume.table, &front, values).1
            }
            None => volume.table.lookup_lanes(isa, values).1,
        };
        let mut pass = 1.0f32;
        for (i, a) in alpha.iter().enumerate() {
            pass *= if i < count { 1.0 - a } else { 1.0 };
        }
        self.shadow_samples += count as u64;
        self.p *= pass;
        self.p <= self.cutoff
    }

    #[inline(always)]
    fn finish(self) {
        *self.out.0 = self.p;
        self.out.1.shadow_samples = self.shadow_samples;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shadow rays give the same bits and counts with the portable and the AVX2 kernels, and
    /// match the reference kernels within the table's rounding.
    #[test]
    fn portable_avx2_and_reference_shadow_rays_agree() {
        let Some(token) = Avx2::detect() else { return };
        let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        let scene = crate::io::load_scene(&examples.join("head.toml"))
            .unwrap()
            .scene;
        let volume = &scene.volumes[0];
        let b = volume.bounds();
        let mut compared = 0;
        for i in 0..200 {
            let f = i as f32;
            let from = b.min
                + (b.max - b.min)
                    * Vec3::new((f * 0.37).fract(), (f * 0.61).fract(), (f * 0.83).fract());
            let ray = Ray::new(from, Vec3::new(1.0, -0.3, 0.8).normalize());
            let segment = volume.ray_interval(&ray, Interval::POSITIVE);
            let grey = |accel: Accel, avx: Option<Avx2>| {
                let mut stats = RayStats::default();
                let walk = Walk {
                    volume,
                    ray: &ray,
                    segment,
                    accel,
                    avx,
                    offset: 0.0,
                    continues: false,
                };
                let mut sink = TransmittanceSink {
                    volume,
                    ray: &ray,
                    cutoff: 0.0,
                    p: 1.0,
                    stats: &mut stats,
                    front: SampleFront::default(),
                };
                with_grid!(&volume.data, grid => walk.run(grid, &mut sink));
                (sink.p, stats)
            };
            let portable = grey(Accel::ALL, None);
            assert_eq!(portable, grey(Accel::ALL, Some(token)), "ray {i}");
            let reference = grey(Accel::REFERENCE, None).0;
            assert!(
                (portable.0 - reference).abs() <= 2e-3,
                "ray {i}: {} {reference}",
                portable.0
            );
            compared += usize::from(portable.0 < 0.99);
        }
        assert!(compared > 50, "only {compared} rays were attenuated");
    }
}
