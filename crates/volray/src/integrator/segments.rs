//! The front values of pre-integrated segments: a pre-integrated sample stands for the segment
//! from the sample before it, so each sink that classifies segments needs that sample's value
//! (see [`Skip::TransparentSegments`](super::walk::Skip)). Within a run it is the value of the
//! last sample taken; a run's first sample, with nothing before it in the run, takes its own
//! value (its segment lies in transparent space, or starts the kept piece), unless the walk
//! says it continues a sample outside (a brick's first, [`Sink::continues`](super::walk::Sink));
//! after packets the walk left out, the sample before is reconstructed.

use super::walk::{Skip, first_sample, sample_t};
use crate::color::Rgb;
use crate::math::Ray;
use crate::volume::{CellSampler, LANES, Volume, Voxel};

/// What a sink that absorbs (compositing, transmittance) may skip: transparent space, as
/// segments when its samples are pre-integrated.
#[inline]
pub(super) fn transparent_skip(preintegrated: bool) -> Skip {
    if preintegrated {
        Skip::TransparentSegments
    } else {
        Skip::Transparent
    }
}

/// The fronts of one run of packets.
#[derive(Clone, Copy, Debug)]
pub(super) struct PacketFronts {
    /// The last sample of the packet before and its value.
    last: Option<(i64, f32)>,
    /// The run's first sample.
    first: i64,
    /// The run's sample-grid offset.
    offset: f32,
}

impl PacketFronts {
    /// The fronts of a run of `volume`'s samples from `t0`, on the grid of `offset`; the
    /// run's first sample continues one of value `before`, when given.
    #[inline]
    pub(super) fn new(volume: &Volume, t0: f32, offset: f32, before: Option<f32>) -> Self {
        let first = first_sample(t0, volume.world_step, offset);
        PacketFronts {
            last: before.map(|v| (first - 1, v)),
            first,
            offset,
        }
    }

    /// The front values of the packet of samples `k .. k + count` with `values`: lane `i`'s
    /// is sample `k + i - 1`'s.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn packet<'id, T: Voxel>(
        &mut self,
        volume: &Volume,
        ray: &Ray,
        sampler: &CellSampler<'_, 'id, T>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> [f32; LANES] {
        let mut front = [0.0f32; LANES];
        front[0] = match self.last {
            Some((last, v)) if last == k - 1 => v,
            _ if k == self.first => values[0],
            _ => {
                let p = ray.at(sample_t(k - 1, self.offset, volume.world_step));
                sampler.value(&sampler.cell(volume.lattice_coords(p)))
            }
        };
        front[1..].copy_from_slice(&values[..LANES - 1]);
        self.last = Some((k + count as i64 - 1, values[count - 1]));
        front
    }
}

/// The front of the reference path's next sample: the last value taken, until the walk
/// says the next sample does not continue it.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SampleFront(Option<f32>);

impl SampleFront {
    /// The front of a sample of `value` (its own value after a break), which becomes the
    /// next one's.
    #[inline]
    pub(super) fn next(&mut self, value: f32) -> f32 {
        self.0.replace(value).unwrap_or(value)
    }

    /// The next sample does not continue the last one.
    #[inline]
    pub(super) fn reset(&mut self) {
        self.0 = None;
    }

    /// The next sample continues one of value `before` that was not taken here.
    #[inline]
    pub(super) fn continues(&mut self, before: f32) {
        self.0 = Some(before);
    }

    /// The value the next sample continues, if any, handed on to a run of packets (which
    /// keeps its own fronts): the next reference sample then continues nothing.
    #[inline]
    pub(super) fn take(&mut self) -> Option<f32> {
        self.0.take()
    }

    /// Colour and per-step opacity of `volume`'s reference sample of `value`: the segment
    /// from the sample before when `preintegrated`, else the sample alone (the exact
    /// rescaled transfer function).
    #[inline]
    pub(super) fn classify(
        &mut self,
        volume: &Volume,
        preintegrated: bool,
        value: f32,
    ) -> (Rgb, f32) {
        if preintegrated {
            let front = self.next(value);
            volume
                .preintegrated_table()
                .lookup_visible(&volume.table, front, value)
        } else {
            volume.rescaled.lookup(value)
        }
    }
}
