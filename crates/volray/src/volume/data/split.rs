//! A lattice split into bricks for sort-last rendering over several processes: a k-d tree of
//! axis-aligned cuts between cells, each brick owning a box of cells, the lattice points
//! (with ghost layers) its reconstruction reads, and the bricks' front-to-back order from any
//! eye. The tree is what makes the order exact: at each cut, the side of the eye comes first,
//! so partial images composited in this order equal one front-to-back march.

use crate::error::{Error, Result};
use crate::math::Vec3;

/// Cells `lo[a] .. hi[a]` on each axis `a` (half-open, in cell indices: cell `i` spans lattice
/// points `i` and `i + 1`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellBox {
    /// First cell on each axis.
    pub lo: [usize; 3],
    /// One past the last cell on each axis.
    pub hi: [usize; 3],
}

impl CellBox {
    /// Cells in the box.
    #[must_use]
    pub fn cells(&self) -> usize {
        (0..3).map(|a| self.hi[a] - self.lo[a]).product()
    }

    /// The lattice points a brick of these cells reads, `[lo, hi)` per axis: the cells' corners
    /// and `ghost` more layers on each side (1 for gradients by central differences at the
    /// corners), clamped to the lattice's `dims` points.
    #[must_use]
    pub fn points(&self, dims: [usize; 3], ghost: usize) -> ([usize; 3], [usize; 3]) {
        let lo = std::array::from_fn(|a| self.lo[a].saturating_sub(ghost));
        let hi = std::array::from_fn(|a| (self.hi[a] + 1 + ghost).min(dims[a]));
        (lo, hi)
    }
}

/// One node of the tree: a cut of a box of cells at `at` on `axis`, or a brick.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Node {
    /// Cells below `at` on `axis` go to `below`, the rest to `above` (node indices).
    Cut {
        axis: usize,
        at: usize,
        below: usize,
        above: usize,
    },
    /// Brick number `brick`.
    Brick(usize),
}

/// The cells of a lattice split into bricks of nearly equal cell counts.
///
/// ```
/// use volray::math::Vec3;
/// use volray::volume::KdSplit;
///
/// let split = KdSplit::new([65, 33, 17], 3)?; // 64 x 32 x 16 cells
/// assert_eq!(split.bricks().len(), 3);
/// let owned: usize = split.bricks().iter().map(|b| b.cells()).sum();
/// assert_eq!(owned, 64 * 32 * 16);
/// // Seen from far along -x, the brick holding the lowest x cells comes first.
/// let order = split.front_to_back(Vec3::new(-100.0, 16.0, 8.0));
/// assert_eq!(split.bricks()[order[0]].lo[0], 0);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KdSplit {
    bricks: Vec<CellBox>,
    nodes: Vec<Node>,
}

impl KdSplit {
    /// Splits the cells of a lattice of `dims` points into `n` bricks: each cut halves a box's
    /// brick count (the larger half below for odd counts) across its longest axis (the
    /// slowest-varying of equal ones), at the cell that divides its cells in the same
    /// proportion. Errors when `n` is 0 or exceeds the cells along the axes the cuts could use.
    pub fn new(dims: [usize; 3], n: usize) -> Result<Self> {
        if dims.iter().any(|&d| d < 2) {
            return Err(Error::Invalid(format!(
                "a lattice of {}x{}x{} points has no cells to split",
                dims[0], dims[1], dims[2]
            )));
        }
        let cells = CellBox {
            lo: [0; 3],
            hi: std::array::from_fn(|a| dims[a] - 1),
        };
        if n == 0 || n > cells.cells() {
            return Err(Error::Invalid(format!(
                "{n} bricks of a lattice of {} cells: between 1 and the cell count",
                cells.cells()
            )));
        }
        let mut split = KdSplit {
            bricks: Vec::with_capacity(n),
            nodes: Vec::with_capacity(2 * n),
        };
        split.build(cells, n)?;
        Ok(split)
    }

    /// Adds the subtree of `n` bricks over `cells`; returns its node.
    fn build(&mut self, cells: CellBox, n: usize) -> Result<usize> {
        let node = self.nodes.len();
        if n == 1 {
            self.nodes.push(Node::Brick(self.bricks.len()));
            self.bricks.push(cells);
            return Ok(node);
        }
        let extent = |a: usize| cells.hi[a] - cells.lo[a];
        // Of equal extents the slowest-varying axis (z before y before x): the bricks of a
        // file are then runs of whole rows, read without seeking between them.
        let axis = (0..3).max_by_key(|&a| (extent(a), a)).unwrap_or(0);
        let below_n = n.div_ceil(2);
        // The cut that gives the lower part its share of the cells, rounded, with at least one
        // layer of cells on each side.
        let len = extent(axis);
        let too_thin = || {
            Error::Invalid(format!(
                "{n} bricks of {}x{}x{} cells: too thin to split",
                extent(0),
                extent(1),
                extent(2)
            ))
        };
        if len < 2 {
            return Err(too_thin());
        }
        let share = ((len * below_n + n / 2) / n).clamp(1, len - 1);
        let at = cells.lo[axis] + share;
        let (mut below, mut above) = (cells, cells);
        below.hi[axis] = at;
        above.lo[axis] = at;
        if below.cells() < below_n || above.cells() < n - below_n {
            return Err(too_thin());
        }
        self.nodes.push(Node::Brick(usize::MAX)); // replaced below, once the children exist
        let b = self.build(below, below_n)?;
        let a = self.build(above, n - below_n)?;
        self.nodes[node] = Node::Cut {
            axis,
            at,
            below: b,
            above: a,
        };
        Ok(node)
    }

    /// The bricks, in tree order.
    #[must_use]
    pub fn bricks(&self) -> &[CellBox] {
        &self.bricks
    }

    /// The bricks' indices from the nearest to `eye` (in lattice coordinates: point `i` of an
    /// axis at `i`) to the farthest: at every cut, the side holding the eye first (below for an
    /// eye on the cut plane, where neither hides the other). Any ray from the eye meets the
    /// bricks in this order.
    #[must_use]
    pub fn front_to_back(&self, eye: Vec3) -> Vec<usize> {
        let mut order = Vec::with_capacity(self.bricks.len());
        let mut stack = vec![0usize];
        while let Some(node) = stack.pop() {
            match self.nodes[node] {
                Node::Brick(b) => order.push(b),
                Node::Cut {
                    axis,
                    at,
                    below,
                    above,
                } => {
                    let (near, far) = if eye[axis] <= at as f32 {
                        (below, above)
                    } else {
                        (above, below)
                    };
                    stack.push(far);
                    stack.push(near);
                }
            }
        }
        order
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bricks_tile_the_cells_once_and_evenly() {
        for dims in [[65, 33, 17], [2, 2, 9], [257, 257, 114], [10, 10, 10]] {
            let cells: usize = dims.iter().map(|d| d - 1).product();
            for n in [1, 2, 3, 4, 5, 6, 7, 8, 12, 16] {
                let Ok(split) = KdSplit::new(dims, n) else {
                    assert!(dims == [2, 2, 9] && n > 8, "{dims:?} {n}");
                    continue;
                };
                let bricks = split.bricks();
                assert_eq!(bricks.len(), n);
                let mut owner = vec![usize::MAX; cells];
                for (i, b) in bricks.iter().enumerate() {
                    for z in b.lo[2]..b.hi[2] {
                        for y in b.lo[1]..b.hi[1] {
                            for x in b.lo[0]..b.hi[0] {
                                let c = x + (dims[0] - 1) * (y + (dims[1] - 1) * z);
                                assert_eq!(owner[c], usize::MAX, "{dims:?} {n}: cell {c} twice");
                                owner[c] = i;
                            }
                        }
                    }
                }
                assert!(
                    owner.iter().all(|&o| o != usize::MAX),
                    "{dims:?} {n}: a cell unowned"
                );
                let (lo, hi) = bricks.iter().fold((usize::MAX, 0), |(lo, hi), b| {
                    (lo.min(b.cells()), hi.max(b.cells()))
                });
                if cells >= 1000 {
                    assert!(hi as f64 <= 1.35 * lo as f64, "{dims:?} {n}: {lo} .. {hi}");
                }
            }
        }
    }

    #[test]
    fn the_order_puts_every_brick_before_those_it_can_hide() {
        let split = KdSplit::new([65, 49, 33], 7).unwrap();
        let bricks = split.bricks();
        let mut x = 0x2545_f491u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as f32 / u32::MAX as f32 * 200.0 - 68.0
        };
        for _ in 0..500 {
            let eye = Vec3::new(next(), next(), next());
            let order = split.front_to_back(eye);
            let mut sorted = order.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..7).collect::<Vec<_>>());
            // Two bricks that share a face: the one on the eye's side of it comes first.
            for (i, a) in bricks.iter().enumerate() {
                for (j, b) in bricks.iter().enumerate() {
                    for axis in 0..3 {
                        let touching = a.hi[axis] == b.lo[axis]
                            && (0..3)
                                .filter(|&o| o != axis)
                                .all(|o| a.lo[o] < b.hi[o] && b.lo[o] < a.hi[o]);
                        if touching && eye[axis] < a.hi[axis] as f32 {
                            let pos = |k| order.iter().position(|&o| o == k).unwrap();
                            assert!(pos(i) < pos(j), "eye {eye:?}: {a:?} before {b:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn ghost_points_are_the_corners_and_layers_within_the_lattice() {
        let split = KdSplit::new([17, 9, 5], 2).unwrap();
        let [a, b] = [split.bricks()[0], split.bricks()[1]];
        assert_eq!(
            (a.lo, a.hi, b.lo, b.hi),
            ([0; 3], [8, 8, 4], [8, 0, 0], [16, 8, 4])
        );
        assert_eq!(a.points([17, 9, 5], 0), ([0; 3], [9, 9, 5]));
        assert_eq!(a.points([17, 9, 5], 1), ([0; 3], [10, 9, 5]));
        assert_eq!(b.points([17, 9, 5], 1), ([7, 0, 0], [17, 9, 5]));
    }

    #[test]
    fn impossible_splits_are_errors() {
        assert!(KdSplit::new([4, 4, 4], 0).is_err());
        assert!(KdSplit::new([2, 2, 3], 3).is_err());
        assert!(KdSplit::new([1, 4, 4], 1).is_err());
        assert_eq!(KdSplit::new([2, 2, 3], 2).unwrap().bricks().len(), 2);
    }
}
