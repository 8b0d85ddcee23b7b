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
        let ((range, histogram), non_finite) = match data {
            // 8- and 16-bit voxels: a count per value, then a bin per value present, so the
            // cost per voxel is one increment.
            VoxelData::U8(g) => (small_integer(g.data(), bins), 0),
            VoxelData::I8(g) => (small_integer(g.data(), bins), 0),
            VoxelData::U16(g) => (small_integer(g.data(), bins), 0),
            VoxelData::I16(g) => (small_integer(g.data(), bins), 0),
            _ => {
                let range = data.value_range();
                let bin_of = BinOf::new(range, bins);
                let mut histogram = vec![0u64; bins];
                let mut non_finite = 0;
                with_grid!(data, g => {
                    use crate::volume::Voxel;
                    for v in g.data().iter().map(|v| v.to_f32()) {
                        if v.is_finite() {
                            histogram[bin_of.bin(v)] += 1;
                        } else {
                            non_finite += 1;
                        }
                    }
                });
                ((range, histogram), non_finite)
            }
        };
        VolumeStats {
            dims: data.dims(),
            voxel_type: data.voxel_type(),
            range,
            histogram,
            non_finite,
        }
    }
}

/// The bin of a finite value among `bins` equal-width bins over a range (the last bin holding
/// the maximum).
struct BinOf {
    lo: f64,
    width: f64,
    bins: usize,
}

impl BinOf {
    fn new(range: Option<(f32, f32)>, bins: usize) -> Self {
        // In f64: a range spanning most of f32 (-3.4e38 .. 3.4e38) overflows f32.
        let (lo, hi) = range.map_or((0.0, 1.0), |(lo, hi)| (f64::from(lo), f64::from(hi)));
        let width = if hi > lo {
            (hi - lo) / bins as f64
        } else {
            1.0
        };
        BinOf { lo, width, bins }
    }

    fn bin(&self, v: f32) -> usize {
        (((f64::from(v) - self.lo) / self.width) as usize).min(self.bins - 1)
    }
}

/// An integer voxel type of at most 16 bits, whose values index a table of counts.
trait SmallInteger: Copy {
    /// Distinct values of the type.
    const VALUES: usize;
    /// The voxel's place in value order, below [`Self::VALUES`].
    fn index(self) -> usize;
    /// The value at place `i` in value order.
    fn value(i: usize) -> f32;
}

impl SmallInteger for u8 {
    const VALUES: usize = 1 << 8;
    fn index(self) -> usize {
        usize::from(self)
    }
    fn value(i: usize) -> f32 {
        i as f32
    }
}

impl SmallInteger for i8 {
    const VALUES: usize = 1 << 8;
    fn index(self) -> usize {
        usize::from(self as u8 ^ 0x80)
    }
    fn value(i: usize) -> f32 {
        i as f32 - 128.0
    }
}

impl SmallInteger for u16 {
    const VALUES: usize = 1 << 16;
    fn index(self) -> usize {
        usize::from(self)
    }
    fn value(i: usize) -> f32 {
        i as f32
    }
}

impl SmallInteger for i16 {
    const VALUES: usize = 1 << 16;
    fn index(self) -> usize {
        usize::from(self as u16 ^ 0x8000)
    }
    fn value(i: usize) -> f32 {
        i as f32 - 32768.0
    }
}

/// Range and histogram of small integer voxels (which are all finite).
fn small_integer<V: SmallInteger>(voxels: &[V], bins: usize) -> (Option<(f32, f32)>, Vec<u64>) {
    // Four tables, so that runs of equal voxels do not wait on one counter.
    let mut counts = vec![[0u64; 4]; V::VALUES];
    let mut quads = voxels.chunks_exact(4);
    for q in &mut quads {
        for (lane, &v) in q.iter().enumerate() {
            counts[v.index()][lane] += 1;
        }
    }
    for &v in quads.remainder() {
        counts[v.index()][0] += 1;
    }
    let present = |i: &usize| counts[*i].iter().any(|&c| c > 0);
    let first = (0..V::VALUES).find(present);
    let last = (0..V::VALUES).rev().find(present);
    let range = first.zip(last).map(|(a, b)| (V::value(a), V::value(b)));
    let bin_of = BinOf::new(range, bins);
    let mut histogram = vec![0u64; bins];
    if let Some((a, b)) = first.zip(last) {
        for (i, c) in counts.iter().enumerate().take(b + 1).skip(a) {
            let total: u64 = c.iter().sum();
            if total > 0 {
                histogram[bin_of.bin(V::value(i))] += total;
            }
        }
    }
    (range, histogram)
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
    fn small_integers_bin_as_their_values() {
        // The count-per-value path against the value-by-value one, for each 8- and 16-bit
        // type, with negative values and a count of voxels that is not a multiple of four.
        let values: Vec<i32> = vec![
            -7, 3, 3, 100, -128, 127, 0, 0, 0, 55, 12, 12, 9, -1, 4, 4, 80, -90,
        ];
        let dims = [3, 3, 2];
        let f32s =
            VoxelData::F32(Grid::new(dims, values.iter().map(|&v| v as f32).collect()).unwrap());
        let expected = VolumeStats::of(&f32s, 7);
        let i8s =
            VoxelData::I8(Grid::new(dims, values.iter().map(|&v| v as i8).collect()).unwrap());
        let i16s = VoxelData::I16(
            Grid::new(dims, values.iter().map(|&v| v as i16 * 100).collect()).unwrap(),
        );
        let shifted: Vec<i32> = values.iter().map(|v| v + 128).collect();
        let u8s =
            VoxelData::U8(Grid::new(dims, shifted.iter().map(|&v| v as u8).collect()).unwrap());
        let u16s = VoxelData::U16(
            Grid::new(dims, shifted.iter().map(|&v| v as u16 * 200).collect()).unwrap(),
        );
        for (data, range) in [
            (&i8s, (-128.0, 127.0)),
            (&i16s, (-12800.0, 12700.0)),
            (&u8s, (0.0, 255.0)),
            (&u16s, (0.0, 51000.0)),
        ] {
            let s = VolumeStats::of(data, 7);
            assert_eq!(s.range, Some(range), "{:?}", data.voxel_type());
            assert_eq!(s.histogram, expected.histogram, "{:?}", data.voxel_type());
            assert_eq!(s.non_finite, 0);
        }
    }

    #[test]
    fn histogram_counts_every_voxel() {
        let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0, 1, 2, 3, 4, 5, 6, 255]).unwrap());
        let s = VolumeStats::of(&data, 4);
        assert_eq!(s.range, Some((0.0, 255.0)));
        assert_eq!(s.histogram, vec![7, 0, 0, 1]);
    }
}
