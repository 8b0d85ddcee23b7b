//! Overlapping volumes. A ray's stretch inside the boxes of several volumes is a span of its
//! own, sampled on one grid (the finest step of the volumes there) with every volume
//! reconstructed at the same `t`. Extinctions add, `sigma_t = sum_i sigma_i`, and the
//! emitted colour is the extinction-weighted mean of the volumes' (shaded) colours,
//! `c = sum_i sigma_i c_i / sigma_t`: the rule of a mixture of media, where a collision at
//! `t` happens in volume `i` with probability `sigma_i / sigma_t`. A span's sample then has
//! opacity `1 - exp(-sigma_t * dt)`, so two copies of a volume at half the density give the
//! copy at full density. Stretches inside one volume keep that volume's own walk, with its
//! skipping and fast kernels; the spans cost one small allocation per ray, in scenes whose
//! boxes overlap only.
//!
//! A volume's `sigma_i` at a sample is the one its own march uses, `-ln(1 - alpha_i) / dt_i`
//! from its rescaled transfer function (with its gradient opacity factor): where the other
//! volumes are transparent, a span renders as the volume alone.

use super::walk::{first_sample, sample_offset, sample_t};
use crate::color::Rgb;
use crate::math::{Interval, Ray, Vec3};
use crate::scene::Scene;
use crate::volume::{KeptPieces, Volume, sampler};
use crate::with_grid;

/// A stretch of a ray inside the same set of volume boxes.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Span {
    /// The stretch of the ray.
    pub range: Interval,
    /// The indices of the volumes whose segments cover it, in entry order.
    pub members: Vec<usize>,
}

/// The spans of `ray` within `range`, front to back: the segments of
/// [`Scene::volumes_along`] split wherever one begins or ends. Gaps between boxes are left
/// out.
pub(crate) fn spans(scene: &Scene, ray: &Ray, range: Interval) -> Vec<Span> {
    let segments: Vec<(usize, Interval)> = scene
        .volumes_along(*ray, range)
        .map(|(i, _, segment)| (i, segment))
        .collect();
    let mut ends: Vec<f32> = segments.iter().flat_map(|(_, s)| [s.min, s.max]).collect();
    ends.sort_by(f32::total_cmp);
    ends.dedup();
    ends.windows(2)
        .filter_map(|w| {
            let range = Interval::new(w[0], w[1]);
            let members: Vec<usize> = segments
                .iter()
                .filter(|(_, s)| s.min <= range.min && s.max >= range.max)
                .map(|&(i, _)| i)
                .collect();
            (!members.is_empty()).then_some(Span { range, members })
        })
        .collect()
}

/// One volume's part in a span of several: which stretches of it the volume's crop and clip
/// sphere keep, followed as the samples advance.
pub(crate) struct Member<'a> {
    /// The volume's index in the scene.
    pub index: usize,
    /// The volume.
    pub volume: &'a Volume,
    pieces: KeptPieces,
    next: usize,
}

impl<'a> Member<'a> {
    /// Volume `index` of `scene` over `span` of `ray`.
    fn new(scene: &'a Scene, index: usize, ray: &Ray, span: Interval) -> Self {
        let volume = &scene.volumes()[index];
        Member {
            index,
            volume,
            pieces: volume.kept_pieces(ray, span),
            next: 0,
        }
    }

    /// The members of `span` of `ray`, in entry order.
    pub(crate) fn of_span(scene: &'a Scene, ray: &Ray, span: &Span) -> Vec<Self> {
        span.members
            .iter()
            .map(|&i| Member::new(scene, i, ray, span.range))
            .collect()
    }

    /// True when the volume's cuts keep the sample at `t`; samples come in increasing `t`.
    pub(crate) fn keeps(&mut self, t: f32) -> bool {
        let pieces = self.pieces.as_slice();
        while pieces.get(self.next).is_some_and(|p| p.max <= t) {
            self.next += 1;
        }
        pieces.get(self.next).is_some_and(|p| p.min <= t)
    }

    /// The volume's sample at world position `p`: its lattice coordinates, value, colour and
    /// extinction (see the module notes), or `None` where it is transparent.
    pub(crate) fn sample(&self, p: Vec3) -> Option<MemberSample> {
        let volume = self.volume;
        let l = volume.lattice_coords(p);
        let filter = volume.material.filter();
        let (value, factor) = with_grid!(&volume.data, grid => {
            let value = sampler::reconstruct(grid, l, filter);
            let visible = volume.rescaled.lookup(value).1 > 0.0;
            (value, if visible { volume.gradient_factor(grid, l) } else { 0.0 })
        });
        let (color, alpha) = volume.rescaled.lookup(value);
        let alpha = (alpha * factor).min(MAX_ALPHA);
        (alpha > 0.0).then(|| MemberSample {
            l,
            color,
            sigma: -(1.0 - alpha).ln() / volume.world_step,
        })
    }

    /// The gradient (world frame) of the volume at lattice coordinates `l`.
    pub(crate) fn gradient(&self, l: Vec3) -> Vec3 {
        let volume = self.volume;
        let lattice = &volume.lattice;
        let g = with_grid!(&volume.data, grid => {
            sampler::reconstruct_gradient(grid, l, lattice.cellsize(), volume.material.filter())
        });
        lattice.world_from_local(g)
    }
}

/// The largest per-step opacity turned into an extinction: a sample of opacity 1 has an
/// infinite one, which would leave the weighted colour undefined.
const MAX_ALPHA: f32 = 1.0 - 1.0 / 16_777_216.0;

/// One volume's visible sample in a span.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MemberSample {
    /// Lattice coordinates (for the gradient).
    pub l: Vec3,
    /// The transfer function's colour.
    pub color: Rgb,
    /// The extinction there, per unit length.
    pub sigma: f32,
}

/// The sample grid of a span: the finest step of its members, with the jitter offset of the
/// member that has it (`jitter` is the camera sample's).
pub(crate) fn span_grid(members: &[Member], jitter: f32) -> (f32, f32) {
    let finest = members
        .iter()
        .min_by(|a, b| a.volume.world_step.total_cmp(&b.volume.world_step))
        .expect("a span has members");
    (
        finest.volume.world_step,
        sample_offset(finest.volume, jitter),
    )
}

/// Calls `f` with each sample distance `t = (k + offset) * step` in `[range.min, range.max)`,
/// in order, until it returns true; returns whether it did.
pub(crate) fn for_each_sample(
    range: Interval,
    step: f32,
    offset: f32,
    mut f: impl FnMut(f32) -> bool,
) -> bool {
    let mut k = first_sample(range.min, step, offset);
    loop {
        let t = sample_t(k, offset, step);
        if t >= range.max {
            return false;
        }
        if f(t) {
            return true;
        }
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::math::Aabb;
    use crate::volume::{
        ControlPoint, Grid, Lattice, StepSize, TransferFunction, VolumeMaterial, VolumeShading,
        VoxelData,
    };

    fn box_volume(min: Vec3, max: Vec3) -> Volume {
        let transfer = TransferFunction::new(vec![ControlPoint {
            value: 0.0,
            color: Rgb::ONE,
            attenuation: 1.0,
        }])
        .unwrap();
        let lattice = Lattice::new(Aabb::new(min, max), [2, 2, 2]).unwrap();
        let data = VoxelData::F32(Grid::new([2, 2, 2], vec![0.0; 8]).unwrap());
        Volume::new(lattice, data, transfer, StepSize::World(0.1), 1.0)
            .unwrap()
            .with_material(VolumeMaterial::new(VolumeShading::Emission))
    }

    /// Two boxes overlapping in `[1, 2]` along x give three spans: each alone, then both.
    #[test]
    fn spans_split_where_segments_begin_and_end() {
        let eye = Vec3::new(-5.0, 0.5, 0.5);
        let camera =
            Camera::perspective(eye, Vec3::new(0.0, 0.5, 0.5), Vec3::Y, 30.0, 1.0).unwrap();
        let scene = Scene::builder(camera, 1, 1)
            .volume(box_volume(Vec3::ZERO, Vec3::new(2.0, 1.0, 1.0)))
            .volume(box_volume(
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(3.0, 1.0, 1.0),
            ))
            .build()
            .unwrap();
        let ray = Ray::new(eye, Vec3::X);
        let got: Vec<(f32, f32, Vec<usize>)> = spans(&scene, &ray, Interval::POSITIVE)
            .into_iter()
            .map(|s| (s.range.min, s.range.max, s.members))
            .collect();
        assert_eq!(
            got,
            vec![
                (5.0, 6.0, vec![0]),
                (6.0, 7.0, vec![0, 1]),
                (7.0, 8.0, vec![1])
            ]
        );
    }

    /// Identical boxes give one span holding both volumes, in scene order.
    #[test]
    fn identical_boxes_share_one_span() {
        let eye = Vec3::new(-5.0, 0.5, 0.5);
        let camera =
            Camera::perspective(eye, Vec3::new(0.0, 0.5, 0.5), Vec3::Y, 30.0, 1.0).unwrap();
        let scene = Scene::builder(camera, 1, 1)
            .volume(box_volume(Vec3::ZERO, Vec3::ONE))
            .volume(box_volume(Vec3::ZERO, Vec3::ONE))
            .build()
            .unwrap();
        let ray = Ray::new(eye, Vec3::X);
        let got = spans(&scene, &ray, Interval::POSITIVE);
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].members, vec![0, 1]);
    }

    /// Samples cover `[min, max)` on the global grid: never the end, never twice.
    #[test]
    fn samples_cover_the_half_open_range() {
        let mut ts = Vec::new();
        for_each_sample(Interval::new(0.25, 1.0), 0.25, 0.0, |t| {
            ts.push(t);
            false
        });
        assert_eq!(ts, vec![0.25, 0.5, 0.75]);
    }
}
