//! Summary figures of voxel data, for `volray info`.

use crate::volume::{VoxelData, VoxelType};
use crate::with_grid;

/// Dimensions, type, value range and a coarse histogram of a voxel array.
///
/// ```
/// use volray::volume::{Grid, VolumeStats, VoxelData};
///
/// let data = VoxelData::F32(Grid::new([2, 2, 2], vec![0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 4.0, f32::NAN])?);
/// let stats = VolumeStats::of(&data, 2);
/// assert_eq!(stats.range, Some((0.0, 4.0)));
/// assert_eq!((stats.histogram, stats.non_finite), (vec![3, 4], 1)); // [0, 2) and [2, 4]
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeStats {
    /// Voxels per axis.
    pub dims: [usize; 3],
    /// Voxel type.
    pub voxel_type: VoxelType,
    /// Smallest and largest finite value, if any.
    pub range: Option<(f32, f32)>,
    /// Voxel counts in equal-width bins over `range` (the last bin includes the maximum).
    pub histogram: Vec<u64>,
    /// Voxels that are NaN or infinite.
    pub non_finite: u64,
}

impl VolumeStats {
    /// The lower edge of histogram bin `i` (`None` without a finite range or past the last
    /// bin), in f64 so that the edges of a range spanning most of f32 stay finite.
    #[must_use]
    pub fn bin_start(&self, i: usize) -> Option<f64> {
        let (lo, hi) = self.range?;
        let (lo, hi) = (f64::from(lo), f64::from(hi));
        (i < self.histogram.len()).then(|| lo + i as f64 * (hi - lo) / self.histogram.len() as f64)
    }

    /// The figures of `data` with a histogram of `bins` bins (at least 1).
    #[must_use]
    pub fn of(data: &VoxelData, bins: usize) -> Self {
        let bins = bins.max(1);
        let range = data.value_range();
        let mut histogram = vec![0u64; bins];
        let mut non_finite = 0;
        with_grid!(data, g => {
            use crate::volume::Voxel;
            // In f64: a range spanning most of f32 (-3.4e38 .. 3.4e38) overflows f32.
            let (lo, hi) = range.map_or((0.0, 1.0), |(lo, hi)| (f64::from(lo), f64::from(hi)));
            let width = if hi > lo { (hi - lo) / bins as f64 } else { 1.0 };
            for v in g.data().iter().map(|v| v.to_f32()) {
                if !v.is_finite() {
                    non_finite += 1;
                    continue;
                }
                let bin = ((f64::from(v) - lo) / width) as usize;
                histogram[bin.min(bins - 1)] += 1;
            }
        });
        VolumeStats {
            dims: data.dims(),
            voxel_type: data.voxel_type(),
            range,
            histogram,
            non_finite,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::Grid;

    #[test]
    fn a_range_spanning_most_of_f32_keeps_finite_bins() {
        let data = VoxelData::F32(
            Grid::new(
                [2, 2, 2],
                vec![-3.4e38, 3.4e38, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0],
            )
            .unwrap(),
        );
        let s = VolumeStats::of(&data, 4);
        assert_eq!(s.histogram, vec![1, 0, 6, 1]);
        let edges: Vec<f64> = (0..4).map(|i| s.bin_start(i).unwrap()).collect();
        assert!(edges.iter().all(|e| e.is_finite()), "{edges:?}");
        assert_eq!(edges[2], 0.0);
        assert_eq!(s.bin_start(4), None);
    }

    #[test]
    fn histogram_counts_every_voxel() {
        let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0, 1, 2, 3, 4, 5, 6, 255]).unwrap());
        let s = VolumeStats::of(&data, 4);
        assert_eq!(s.range, Some((0.0, 255.0)));
        assert_eq!(s.histogram, vec![7, 0, 0, 1]);
    }
}
