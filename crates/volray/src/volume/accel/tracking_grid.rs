//! Which majorants delta and ratio tracking walk: local majorants bound `sigma_t` tightly but
//! cost a walk through the macrocells (its set-up on every tracking call, a step at every
//! crossing), a global majorant costs neither but draws a null collision wherever the medium
//! is thinner than its densest point. On a sparse cloud the local ones win; on a dense or
//! homogeneous medium the walk costs more than the null collisions it saves. The choice is
//! made per volume from its majorants, by the expected work of one tracking call.

use super::macrocell::MacrocellGrid;
use crate::color::Rgb;
use crate::volume::TransferFunction;

/// The set-up of a walk through the macrocells, in tentative collisions (each a random number,
/// a logarithm and a medium lookup).
pub(crate) const WALK_COST: f32 = 0.5;
/// One macrocell crossing, in tentative collisions.
pub(crate) const CROSSING_COST: f32 = 0.2;

/// The majorants a volume's tracking uses.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum TrackingGrid {
    /// The volume's own macrocells' local majorants.
    Macrocells,
    /// Local majorants of macrocells merged by a factor per edge.
    Coarse(MacrocellGrid),
    /// One majorant for the whole volume.
    Global,
    /// No majorant: every point of the box holds the same medium, whose free flights and
    /// transmittance have closed forms.
    Homogeneous {
        /// The extinction everywhere in the box.
        sigma_t: f32,
        /// The transfer function's colour everywhere in the box.
        color: Rgb,
    },
}

/// What the cost model needs of a volume's lattice, in world units.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TrackingScale {
    /// Lattice cells per axis.
    pub cells: [usize; 3],
    /// The mean edge of a lattice cell.
    pub cellsize: f32,
    /// The mean chord of the volume's box, `4 V / S` (Cauchy): the mean length a random
    /// line crossing it spends inside.
    pub chord: f32,
}

impl TrackingGrid {
    /// The cheapest of the local majorants of `fine` (the volume's macrocells, majorants
    /// current), of its grids coarsened by 2, 4, ... (majorants from `transfer` and
    /// `density_scale`) and of one global majorant. Ties keep the finer grid.
    pub(crate) fn choose(
        fine: &MacrocellGrid,
        transfer: &TransferFunction,
        density_scale: f32,
        scale: TrackingScale,
    ) -> TrackingGrid {
        let global = fine.global_majorant();
        let mean = fine.mean_majorant(scale.cells);
        if !(global.is_finite() && global > 0.0 && scale.cellsize > 0.0 && scale.chord > 0.0) {
            // No medium (or no length): nothing to save, nothing to walk.
            return TrackingGrid::Global;
        }
        // The length one call tracks: through the box, or to the first collision when the
        // mean free path is shorter (a shadow ray's transmittance is small by then too).
        let length = scale.chord.min(1.0 / mean.max(f32::MIN_POSITIVE));
        let mut best = (
            local_cost(fine, mean, length, scale),
            TrackingGrid::Macrocells,
        );
        let mut factor = 2;
        while fine.dims().iter().any(|&d| d > factor / 2) {
            let mut coarse = fine.coarsened(factor);
            coarse.update_majorants(transfer, density_scale);
            let cost = local_cost(&coarse, coarse.mean_majorant(scale.cells), length, scale);
            if cost < best.0 {
                best = (cost, TrackingGrid::Coarse(coarse));
            }
            factor *= 2;
        }
        if global * length <= best.0 {
            return TrackingGrid::Global;
        }
        best.1
    }
}

/// Expected work of one tracking call over `length` with `grid`'s local majorants (mean
/// `mean`), in tentative collisions: the walk's set-up, the collisions, and the crossings,
/// one per `B h / (|d_x| + |d_y| + |d_z|)` of length, whose mean over directions is
/// `2 B h / 3`.
fn local_cost(grid: &MacrocellGrid, mean: f32, length: f32, scale: TrackingScale) -> f32 {
    let edge = grid.cells() as f32 * scale.cellsize;
    WALK_COST + mean * length + CROSSING_COST * 1.5 * length / edge
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Rgb;
    use crate::volume::{ControlPoint, Grid, VoxelData};

    fn choice(data: Vec<f32>, n: usize) -> TrackingGrid {
        let data = VoxelData::F32(Grid::new([n, n, n], data).unwrap());
        let point = |value, attenuation| ControlPoint {
            value,
            color: Rgb::ONE,
            attenuation,
        };
        let transfer = TransferFunction::new(vec![point(0.0, 0.0), point(1.0, 40.0)]).unwrap();
        let mut fine = MacrocellGrid::build(&data, 16);
        fine.update_majorants(&transfer, 1.0);
        let scale = TrackingScale {
            cells: [n - 1; 3],
            cellsize: 1.0 / (n - 1) as f32,
            chord: 2.0 / 3.0,
        };
        TrackingGrid::choose(&fine, &transfer, 1.0, scale)
    }

    #[test]
    fn homogeneous_and_dense_media_take_one_majorant_sparse_ones_local_majorants() {
        let n = 65;
        // Homogeneous: local majorants would save nothing.
        assert_eq!(choice(vec![1.0; n * n * n], n), TrackingGrid::Global);
        // Dense and rough: every macrocell spans nearly the whole range.
        let rough = (0..n * n * n).map(|i| 0.5 + 0.5 * ((i * 7) % 11) as f32 / 10.0);
        assert_eq!(choice(rough.collect(), n), TrackingGrid::Global);
        // Sparse: a dense blob in one corner of an empty box.
        let blob = (0..n * n * n).map(|i| {
            let (x, y, z) = (i % n, (i / n) % n, i / (n * n));
            if x < 12 && y < 12 && z < 12 { 1.0 } else { 0.0 }
        });
        assert_eq!(choice(blob.collect(), n), TrackingGrid::Macrocells);
    }
}
