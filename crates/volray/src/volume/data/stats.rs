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
    /// The figures of `data` with a histogram of `bins` bins (at least 1).
    #[must_use]
    pub fn of(data: &VoxelData, bins: usize) -> Self {
        let bins = bins.max(1);
        let range = data.value_range();
        let mut histogram = vec![0u64; bins];
        let mut non_finite = 0;
        with_grid!(data, g => {
            use crate::volume::Voxel;
            let (lo, hi) = range.unwrap_or((0.0, 1.0));
            let width = if hi > lo { (hi - lo) / bins as f32 } else { 1.0 };
            for v in g.data().iter().map(|v| v.to_f32()) {
                if !v.is_finite() {
                    non_finite += 1;
                    continue;
                }
                let bin = (((v - lo) / width) as usize).min(bins - 1);
                histogram[bin] += 1;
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
    fn histogram_counts_every_voxel() {
        let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0, 1, 2, 3, 4, 5, 6, 255]).unwrap());
        let s = VolumeStats::of(&data, 4);
        assert_eq!(s.range, Some((0.0, 255.0)));
        assert_eq!(s.histogram, vec![7, 0, 0, 1]);
    }
}
