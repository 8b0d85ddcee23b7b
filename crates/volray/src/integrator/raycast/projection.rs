//! The projection sink: the maximum, minimum or mean of a volume's reconstructed values along a
//! ray segment, mapped through the transfer function and composited as one layer (see
//! [`VolumeMode`] for the rule). Maximum and minimum projections skip macrocells and bricks
//! whose value range cannot beat the running maximum (or minimum), or cannot reach the values
//! the transfer function sees: exact, since the range bounds every sample inside.

use super::march::{Composite, MarchInput};
use crate::integrator::walk::{PacketRun, Sink, Skip, Walk, sample_offset};
use crate::integrator::{RayStats, TraceContext};
use crate::math::Vec3;
use crate::math::{Interval, Ray};
use crate::simd::Isa;
use crate::volume::{CellPacket, CellSampler, Grid, LANES, VolumeMode, Voxel};
use crate::with_grid;

/// Projects `input.segment` of a volume in a projection mode and composites the result into
/// `acc`. Returns true when the opacity passed the volume's termination.
pub fn project(input: &MarchInput, acc: &mut Composite, stats: &mut RayStats) -> bool {
    let Some(partial) = project_partial(input, stats) else {
        return false;
    };
    if let Some((color, alpha)) = partial.layer(input.volume) {
        acc.add(color, alpha);
    }
    acc.opacity > input.volume.material.termination()
}

/// The projection of `ray` within `range` through a scene of one volume (a sort-last brick's
/// scene), before the transfer function; `None` when the ray misses it or it does not
/// project. (The segments of several volumes would be merged here, where one process
/// composites each as a layer.)
pub(crate) fn project_ray(
    ctx: &TraceContext,
    ray: &Ray,
    range: Interval,
    stats: &mut RayStats,
) -> Option<Partial> {
    let mut merged: Option<Partial> = None;
    for (volume_index, volume, segment) in ctx.scene.volumes_along(*ray, range) {
        let input = MarchInput {
            volume,
            volume_index,
            ray,
            segment,
            ctx,
            continues: false,
        };
        if let Some(partial) = project_partial(&input, stats) {
            match merged.as_mut() {
                Some(m) => m.merge(&partial),
                None => merged = Some(partial),
            }
        }
    }
    merged
}

/// What a projection keeps of `input.segment` before the transfer function; `None` for a
/// volume that does not project.
pub(crate) fn project_partial(input: &MarchInput, stats: &mut RayStats) -> Option<Partial> {
    let volume = input.volume;
    let walk = Walk {
        volume,
        ray: input.ray,
        segment: input.segment,
        accel: input.ctx.accel,
        avx: input.ctx.avx,
        offset: sample_offset(volume, input.ctx.jitter),
        continues: false,
    };
    let projection = Projection::of(volume.material.mode())?;
    let mut sink = ProjectionSink::new(projection, volume.transfer.visible_range());
    with_grid!(&volume.data, grid => walk.run(grid, &mut sink));
    stats.volume_samples += sink.count;
    let mut partial = Partial::empty(projection);
    partial.value = match projection {
        Projection::Max | Projection::Min => f64::from(sink.acc),
        Projection::Mean => sink.sum,
    };
    partial.summed = sink.summed;
    // The chord is what the crop box and the clip sphere keep of the segment.
    partial.chord = f64::from(volume.kept_pieces(input.ray, input.segment).length());
    Some(partial)
}

/// A projection of some segments of a ray, before the transfer function: the maximum,
/// minimum or sum of their values, how many values the sum holds, and the length of ray they
/// keep. Partials of disjoint segments merge into the partial of their union, in any order
/// (sort-last rendering projects each brick's segment and merges them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Partial {
    pub(crate) projection: Projection,
    /// The maximum or minimum (infinite when no value was seen), or the sum.
    pub(crate) value: f64,
    /// Finite values in the sum.
    pub(crate) summed: u64,
    /// The kept length of the segments.
    pub(crate) chord: f64,
}

impl Partial {
    /// The projection of no segment.
    pub(crate) fn empty(projection: Projection) -> Self {
        let value = match projection {
            Projection::Max => f64::NEG_INFINITY,
            Projection::Min => f64::INFINITY,
            Projection::Mean => 0.0,
        };
        Partial {
            projection,
            value,
            summed: 0,
            chord: 0.0,
        }
    }

    /// Takes in the partial of another, disjoint set of segments.
    pub(crate) fn merge(&mut self, other: &Partial) {
        self.value = match self.projection {
            Projection::Max => self.value.max(other.value),
            Projection::Min => self.value.min(other.value),
            Projection::Mean => self.value + other.value,
        };
        self.summed += other.summed;
        self.chord += other.chord;
    }

    /// The projected value, if any sample had a finite one.
    fn projected(&self) -> Option<f32> {
        match self.projection {
            Projection::Mean => (self.summed > 0).then(|| (self.value / self.summed as f64) as f32),
            Projection::Max | Projection::Min => {
                self.value.is_finite().then_some(self.value as f32)
            }
        }
    }

    /// The colour and opacity `volume`'s transfer function gives the projected value over the
    /// chord; `None` where nothing shows.
    pub(crate) fn layer(&self, volume: &crate::volume::Volume) -> Option<(crate::color::Rgb, f32)> {
        let value = self.projected()?;
        let (color, attenuation) = volume.transfer.lookup(value);
        let mu = attenuation * volume.density_scale;
        let alpha = 1.0 - (-mu * self.chord as f32).exp();
        (alpha > 0.0).then_some((color, alpha))
    }
}

/// What a projection keeps of the values along a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Projection {
    Max,
    Min,
    Mean,
}

impl Projection {
    /// The projection of a volume mode, if it is one.
    pub(crate) fn of(mode: VolumeMode) -> Option<Self> {
        match mode {
            VolumeMode::Mip => Some(Projection::Max),
            VolumeMode::Minip => Some(Projection::Min),
            VolumeMode::Average => Some(Projection::Mean),
            VolumeMode::Composite | VolumeMode::Isosurface => None,
        }
    }
}

/// The running maximum, minimum or sum of the samples' values, and their count (NaN values
/// are left out of the maximum and minimum, as `f32::max` and `min` do, and of the mean).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ProjectionSink {
    mode: Projection,
    /// The maximum or minimum so far.
    acc: f32,
    /// The sum so far, in double precision: a sum of many samples, or of the sums of a ray's
    /// pieces (sort-last), rounds the same either way to single precision.
    sum: f64,
    /// Samples taken.
    count: u64,
    /// Samples in the sum (finite values).
    summed: u64,
    /// The values the transfer function can see: a maximum that ends at or below the low end
    /// (a minimum at or above the high end) is transparent, whatever it is.
    visible: (f32, f32),
}

impl ProjectionSink {
    /// A projection whose transfer function sees the open range `visible` (none: it sees no
    /// value, see [`TransferFunction::visible_range`](crate::volume::TransferFunction::visible_range)).
    pub(crate) fn new(mode: Projection, visible: Option<(f32, f32)>) -> Self {
        let acc = match mode {
            Projection::Max => f32::NEG_INFINITY,
            Projection::Min => f32::INFINITY,
            Projection::Mean => 0.0,
        };
        ProjectionSink {
            mode,
            acc,
            sum: 0.0,
            count: 0,
            summed: 0,
            visible: visible.unwrap_or((f32::INFINITY, f32::NEG_INFINITY)),
        }
    }

    #[inline(always)]
    fn add(&mut self, value: f32) {
        match self.mode {
            Projection::Max => self.acc = self.acc.max(value),
            Projection::Min => self.acc = self.acc.min(value),
            Projection::Mean => {
                if value.is_finite() {
                    self.sum += f64::from(value);
                    self.summed += 1;
                }
            }
        }
    }
}

impl Sink for ProjectionSink {
    type Run<'r>
        = &'r mut ProjectionSink
    where
        Self: 'r;

    /// The maximum and minimum skip by the macrocells' value ranges; the mean needs every sample.
    #[inline]
    fn skip(&self) -> Skip {
        match self.mode {
            Projection::Max | Projection::Min => Skip::Range,
            Projection::Mean => Skip::Nothing,
        }
    }

    /// Values at or below the running maximum cannot raise it, and values at or below the
    /// visible range's low end cannot make it visible: if every sample is there, the maximum
    /// is transparent (or absent) either way. The minimum mirrors this.
    #[inline]
    fn may_change(&self, lo: f32, hi: f32) -> bool {
        match self.mode {
            Projection::Max => hi > self.acc.max(self.visible.0),
            Projection::Min => lo < self.acc.min(self.visible.1),
            Projection::Mean => true,
        }
    }

    #[inline]
    fn sample<T: Voxel>(&mut self, _: &Grid<T>, _: f32, _: Vec3, _: Vec3, value: f32) -> bool {
        self.count += 1;
        self.add(value);
        false
    }

    #[inline(always)]
    fn begin_run(&mut self, _: f32) -> &mut ProjectionSink {
        self
    }
}

impl PacketRun for &mut ProjectionSink {
    #[inline(always)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        _: I,
        _: &CellSampler<'_, 'id, T>,
        _: &CellPacket<'id>,
        values: &[f32; LANES],
        _: i64,
        count: usize,
    ) -> bool {
        self.count += count as u64;
        for &v in &values[..count] {
            self.add(v);
        }
        false
    }

    #[inline(always)]
    fn finish(self) {}

    #[inline(always)]
    fn may_change(&self, lo: f32, hi: f32) -> bool {
        Sink::may_change(&**self, lo, hi)
    }
}
