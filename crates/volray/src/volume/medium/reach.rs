//! How far back along a ray a sample's value reaches: the one fact the sort-last split needs
//! about a material to give each brick the ghost layers its first samples read, and to know
//! when a brick's walk must continue the sample before it.

use super::mode::VolumeMode;
use crate::math::Vec3;

/// What a sample depends on besides its own point; a closed set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SampleReach {
    /// Only its own point (plain classification and the projections).
    Point,
    /// The sample a step before it: a pre-integrated sample stands for the segment from it.
    Step,
    /// The sample a step before it and the cell around the point between them: an isosurface
    /// crossing is bracketed by the two samples and its normal is the gradient there.
    StepAndCell,
}

impl SampleReach {
    /// The reach of samples of a volume in `mode`, pre-integrated or not.
    #[must_use]
    pub(crate) fn of(mode: VolumeMode, preintegrated: bool) -> Self {
        match (mode, preintegrated) {
            (VolumeMode::Isosurface, _) => SampleReach::StepAndCell,
            (_, true) => SampleReach::Step,
            _ => SampleReach::Point,
        }
    }

    /// Whether a sample depends on the one a step before it.
    #[must_use]
    pub(crate) fn depends_on_previous(self) -> bool {
        self != SampleReach::Point
    }

    /// How far before a sample the values it reads lie, in cells per axis, for a step of
    /// `step` cells per axis.
    #[must_use]
    pub(crate) fn cells(self, step: Vec3) -> Vec3 {
        match self {
            SampleReach::Point => Vec3::ZERO,
            SampleReach::Step => step,
            SampleReach::StepAndCell => step + Vec3::ONE,
        }
    }
}
