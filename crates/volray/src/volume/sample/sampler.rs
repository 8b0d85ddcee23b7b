//! Reconstruction: trilinear interpolation of values and of lattice-point gradients, and the
//! other filters a volume may choose ([`Filter`]: nearest point, cubic B-spline).
//!
//! Coordinates are continuous lattice coordinates (see [`Lattice`](crate::volume::Lattice)). Points
//! outside `[0, n - 1]` are clamped to the boundary, so a sample a rounding error outside the
//! box reads the boundary value instead of panicking.

use crate::math::Vec3;
use crate::volume::{Grid, Voxel};

/// The cell base index along one axis and the offset inside the cell, for `n >= 2` points.
#[inline]
fn cell(l: f32, n: usize) -> (usize, f32) {
    let l = l.clamp(0.0, (n - 1) as f32);
    let i = (l as usize).min(n - 2);
    (i, l - i as f32)
}

/// Blend of the 8 corner values `c[dz][dy][dx]` with offsets `f`.
#[inline]
fn blend<V>(c: [[[V; 2]; 2]; 2], f: Vec3) -> V
where
    V: Copy + std::ops::Mul<f32, Output = V> + std::ops::Add<Output = V>,
{
    let lerp = |a: V, b: V, t: f32| a * (1.0 - t) + b * t;
    let y0 = lerp(
        lerp(c[0][0][0], c[0][0][1], f.x),
        lerp(c[0][1][0], c[0][1][1], f.x),
        f.y,
    );
    let y1 = lerp(
        lerp(c[1][0][0], c[1][0][1], f.x),
        lerp(c[1][1][0], c[1][1][1], f.x),
        f.y,
    );
    lerp(y0, y1, f.z)
}

/// Trilinearly interpolated value at lattice coordinates `l`.
#[must_use]
#[inline]
pub fn trilinear<T: Voxel>(grid: &Grid<T>, l: Vec3) -> f32 {
    let [nx, ny, nz] = grid.dims();
    let (x, fx) = cell(l.x, nx);
    let (y, fy) = cell(l.y, ny);
    let (z, fz) = cell(l.z, nz);
    let c = [0, 1].map(|dz| [0, 1].map(|dy| [0, 1].map(|dx| grid.at(x + dx, y + dy, z + dz))));
    blend(c, Vec3::new(fx, fy, fz))
}

/// Derivative along one axis at lattice index `i` of `n`: central difference inside, one-sided
/// on the two boundary faces, divided by the world distance between the samples used.
#[inline]
fn axis_difference(value_at: impl Fn(usize) -> f32, i: usize, n: usize, h: f32) -> f32 {
    if i == 0 {
        (value_at(1) - value_at(0)) / h
    } else if i == n - 1 {
        (value_at(n - 1) - value_at(n - 2)) / h
    } else {
        (value_at(i + 1) - value_at(i - 1)) / (2.0 * h)
    }
}

/// The data gradient (value per world unit) at lattice point `(x, y, z)`.
#[must_use]
pub fn lattice_gradient<T: Voxel>(
    grid: &Grid<T>,
    x: usize,
    y: usize,
    z: usize,
    cellsize: Vec3,
) -> Vec3 {
    let [nx, ny, nz] = grid.dims();
    Vec3::new(
        axis_difference(|i| grid.at(i, y, z), x, nx, cellsize.x),
        axis_difference(|j| grid.at(x, j, z), y, ny, cellsize.y),
        axis_difference(|k| grid.at(x, y, k), z, nz, cellsize.z),
    )
}

/// The gradient at lattice coordinates `l`: the lattice-point gradients of the enclosing cell,
/// trilinearly blended. Not normalized; may be zero.
#[must_use]
pub fn gradient<T: Voxel>(grid: &Grid<T>, l: Vec3, cellsize: Vec3) -> Vec3 {
    let [nx, ny, nz] = grid.dims();
    let (x, fx) = cell(l.x, nx);
    let (y, fy) = cell(l.y, ny);
    let (z, fz) = cell(l.z, nz);
    let c = [0, 1].map(|dz| {
        [0, 1].map(|dy| [0, 1].map(|dx| lattice_gradient(grid, x + dx, y + dy, z + dz, cellsize)))
    });
    blend(c, Vec3::new(fx, fy, fz))
}

/// How values between lattice points are reconstructed; a closed set.
///
/// ```
/// use volray::volume::Filter;
///
/// assert_eq!(Filter::default(), Filter::Trilinear);
/// assert_eq!(Filter::parse("tricubic"), Some(Filter::Tricubic));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Filter {
    /// The value of the nearest lattice point (blocky, as the voxels are); the gradient for
    /// shading stays the trilinear one, so lighting does not turn into facets.
    Nearest,
    /// Trilinear interpolation of the cell's 8 corners (the fast path's kernels).
    #[default]
    Trilinear,
    /// The uniform cubic B-spline over the 4^3 lattice points around the cell, with its
    /// analytic gradient. Its weights are non-negative and sum to 1, so a value stays within
    /// the range of those points (the macrocells' ranges, and with them skipping, stay
    /// exact), and it is C2-smooth, so the gradient has no jumps at cell faces. It does not
    /// interpolate (it smooths the data by about a voxel) and reproduces linear fields
    /// exactly (away from the boundary, where the lattice is clamped); a Catmull-Rom kernel
    /// would interpolate but overshoots, which would break range skipping.
    Tricubic,
}

impl Filter {
    /// Every filter, with its name in scene files.
    pub const NAMES: [(&'static str, Filter); 3] = [
        ("nearest", Filter::Nearest),
        ("trilinear", Filter::Trilinear),
        ("tricubic", Filter::Tricubic),
    ];

    /// The filter of a scene-file name.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        crate::volume::names::parse(&Self::NAMES, name)
    }

    /// The filter's name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        crate::volume::names::name_of(&Self::NAMES, self, "trilinear")
    }
}

/// The value at lattice coordinates `l` reconstructed with `filter`.
#[must_use]
#[inline]
pub fn reconstruct<T: Voxel>(grid: &Grid<T>, l: Vec3, filter: Filter) -> f32 {
    match filter {
        Filter::Trilinear => trilinear(grid, l),
        Filter::Nearest => nearest(grid, l),
        Filter::Tricubic => tricubic(grid, l),
    }
}

/// The gradient (value per world unit) at lattice coordinates `l` with `filter`: the B-spline's
/// analytic gradient for [`Filter::Tricubic`], the blended central differences of [`gradient`]
/// otherwise.
#[must_use]
#[inline]
pub fn reconstruct_gradient<T: Voxel>(
    grid: &Grid<T>,
    l: Vec3,
    cellsize: Vec3,
    filter: Filter,
) -> Vec3 {
    match filter {
        Filter::Tricubic => tricubic_gradient(grid, l, cellsize),
        Filter::Trilinear | Filter::Nearest => gradient(grid, l, cellsize),
    }
}

/// The analytic gradient (value per world unit) of the trilinear interpolant at lattice
/// coordinates `l`: the derivative of [`trilinear`] inside the cell holding `l` (exact, and
/// discontinuous across cell faces, where [`gradient`] blends).
#[must_use]
pub fn trilinear_gradient<T: Voxel>(grid: &Grid<T>, l: Vec3, cellsize: Vec3) -> Vec3 {
    let [nx, ny, nz] = grid.dims();
    let (x, fx) = cell(l.x, nx);
    let (y, fy) = cell(l.y, ny);
    let (z, fz) = cell(l.z, nz);
    let c = [0, 1].map(|dz| [0, 1].map(|dy| [0, 1].map(|dx| grid.at(x + dx, y + dy, z + dz))));
    let lerp = |a: f32, b: f32, t: f32| a * (1.0 - t) + b * t;
    // Each derivative is the difference across its axis, blended over the other two.
    let dx = lerp(
        lerp(c[0][0][1] - c[0][0][0], c[0][1][1] - c[0][1][0], fy),
        lerp(c[1][0][1] - c[1][0][0], c[1][1][1] - c[1][1][0], fy),
        fz,
    );
    let dy = lerp(
        lerp(c[0][1][0] - c[0][0][0], c[0][1][1] - c[0][0][1], fx),
        lerp(c[1][1][0] - c[1][0][0], c[1][1][1] - c[1][0][1], fx),
        fz,
    );
    let dz = lerp(
        lerp(c[1][0][0] - c[0][0][0], c[1][0][1] - c[0][0][1], fx),
        lerp(c[1][1][0] - c[0][1][0], c[1][1][1] - c[0][1][1], fx),
        fy,
    );
    Vec3::new(dx, dy, dz) / cellsize
}

/// The value of the lattice point nearest to `l` (clamped to the lattice).
#[must_use]
pub fn nearest<T: Voxel>(grid: &Grid<T>, l: Vec3) -> f32 {
    let [nx, ny, nz] = grid.dims();
    let at = |l: f32, n: usize| (l.clamp(0.0, (n - 1) as f32) + 0.5) as usize;
    grid.at(
        at(l.x, nx).min(nx - 1),
        at(l.y, ny).min(ny - 1),
        at(l.z, nz).min(nz - 1),
    )
}

/// The cubic B-spline weights of the points `i - 1 ..= i + 2` at offset `t` in cell `i`.
#[inline]
fn bspline_weights(t: f32) -> [f32; 4] {
    let s = 1.0 - t;
    let t2 = t * t;
    let t3 = t2 * t;
    [
        s * s * s / 6.0,
        (3.0 * t3 - 6.0 * t2 + 4.0) / 6.0,
        (-3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0) / 6.0,
        t3 / 6.0,
    ]
}

/// The derivatives (per lattice unit) of [`bspline_weights`].
#[inline]
fn bspline_derivatives(t: f32) -> [f32; 4] {
    let s = 1.0 - t;
    [
        -0.5 * s * s,
        (3.0 * t * t - 4.0 * t) * 0.5,
        (-3.0 * t * t + 2.0 * t + 1.0) * 0.5,
        0.5 * t * t,
    ]
}

/// The B-spline's 4 point indices along an axis (clamped to the lattice) and the offset.
#[inline]
fn bspline_axis(l: f32, n: usize) -> ([usize; 4], f32) {
    let (i, t) = cell(l, n);
    let at = |d: isize| (i as isize + d).clamp(0, n as isize - 1) as usize;
    ([at(-1), at(0), at(1), at(2)], t)
}

/// `sum w_x[a] w_y[b] w_z[c] v(a, b, c)` over the 4^3 points of the B-spline around `l`.
fn bspline_sum<T: Voxel>(grid: &Grid<T>, l: Vec3, w: [[f32; 4]; 3]) -> f32 {
    let [nx, ny, nz] = grid.dims();
    let (xs, _) = bspline_axis(l.x, nx);
    let (ys, _) = bspline_axis(l.y, ny);
    let (zs, _) = bspline_axis(l.z, nz);
    let mut sum = 0.0;
    for (c, &z) in zs.iter().enumerate() {
        for (b, &y) in ys.iter().enumerate() {
            let row: f32 = xs
                .iter()
                .zip(w[0])
                .map(|(&x, wx)| wx * grid.at(x, y, z))
                .sum();
            sum += w[2][c] * w[1][b] * row;
        }
    }
    sum
}

/// The tricubic B-spline value at lattice coordinates `l`.
#[must_use]
pub fn tricubic<T: Voxel>(grid: &Grid<T>, l: Vec3) -> f32 {
    let [nx, ny, nz] = grid.dims();
    let w = [
        bspline_weights(bspline_axis(l.x, nx).1),
        bspline_weights(bspline_axis(l.y, ny).1),
        bspline_weights(bspline_axis(l.z, nz).1),
    ];
    bspline_sum(grid, l, w)
}

/// The tricubic B-spline's analytic gradient (value per world unit) at lattice coordinates `l`.
#[must_use]
pub fn tricubic_gradient<T: Voxel>(grid: &Grid<T>, l: Vec3, cellsize: Vec3) -> Vec3 {
    let [nx, ny, nz] = grid.dims();
    let t = [
        bspline_axis(l.x, nx).1,
        bspline_axis(l.y, ny).1,
        bspline_axis(l.z, nz).1,
    ];
    let (w, d) = (t.map(bspline_weights), t.map(bspline_derivatives));
    Vec3::new(
        bspline_sum(grid, l, [d[0], w[1], w[2]]) / cellsize.x,
        bspline_sum(grid, l, [w[0], d[1], w[2]]) / cellsize.y,
        bspline_sum(grid, l, [w[0], w[1], d[2]]) / cellsize.z,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bspline_reproduces_linear_fields_and_its_gradient_is_the_derivative() {
        let (a, b) = (Vec3::new(0.7, -1.3, 2.1), 5.0);
        let g = grid_of([9, 8, 10], |x, y, z| a.dot(Vec3::new(x, y, z)) + b);
        let cellsize = Vec3::new(0.5, 2.0, 1.0);
        let mut seed = 1u32;
        let mut next = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32
        };
        for _ in 0..500 {
            // Away from the clamped boundary: a cell with a point on either side.
            let l = Vec3::new(1.0 + 5.9 * next(), 1.0 + 4.9 * next(), 1.0 + 6.9 * next());
            let v = tricubic(&g, l);
            assert!((v - (a.dot(l) + b)).abs() < 1e-4, "{l}: {v}");
            let grad = tricubic_gradient(&g, l, cellsize);
            assert!((grad - a / cellsize).abs().max_element() < 1e-4, "{grad}");
        }
        // The trilinear interpolant's own derivative matches its finite differences inside a
        // cell (any field: it is the derivative of what `trilinear` computes).
        let curved = grid_of([9, 9, 9], |x, y, z| {
            (0.7 * x).sin() * (0.4 * y).cos() + 0.05 * z * z
        });
        for _ in 0..200 {
            let l = Vec3::new(1.2 + 5.0 * next(), 1.2 + 5.0 * next(), 1.2 + 5.0 * next());
            // Keep the differences inside one cell.
            let l = l.floor() + (l - l.floor()).clamp(Vec3::splat(0.1), Vec3::splat(0.9));
            let h = 1e-2;
            let fd = Vec3::new(
                trilinear(&curved, l + Vec3::X * h) - trilinear(&curved, l - Vec3::X * h),
                trilinear(&curved, l + Vec3::Y * h) - trilinear(&curved, l - Vec3::Y * h),
                trilinear(&curved, l + Vec3::Z * h) - trilinear(&curved, l - Vec3::Z * h),
            ) / (2.0 * h);
            let grad = trilinear_gradient(&curved, l, Vec3::splat(2.0));
            assert!(
                (grad * 2.0 - fd).abs().max_element() < 2e-3,
                "{grad} vs {fd}"
            );
        }
        // On a curved field the analytic gradient matches central differences of the value.
        let g = grid_of([9, 9, 9], |x, y, z| {
            (0.7 * x).sin() * (0.4 * y).cos() + 0.05 * z * z
        });
        for _ in 0..200 {
            let l = Vec3::new(1.5 + 5.0 * next(), 1.5 + 5.0 * next(), 1.5 + 5.0 * next());
            let h = 1e-2;
            let fd = Vec3::new(
                tricubic(&g, l + Vec3::X * h) - tricubic(&g, l - Vec3::X * h),
                tricubic(&g, l + Vec3::Y * h) - tricubic(&g, l - Vec3::Y * h),
                tricubic(&g, l + Vec3::Z * h) - tricubic(&g, l - Vec3::Z * h),
            ) / (2.0 * h);
            let grad = tricubic_gradient(&g, l, Vec3::ONE);
            assert!((grad - fd).abs().max_element() < 2e-3, "{grad} vs {fd}");
        }
        // Weights sum to one and are never negative.
        for k in 0..=16 {
            let w = bspline_weights(k as f32 / 16.0);
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6 && w.iter().all(|&x| x >= 0.0));
        }
    }

    #[test]
    fn nearest_takes_the_closest_point() {
        let g = grid_of([4, 3, 5], |x, y, z| x + 10.0 * y + 100.0 * z);
        assert_eq!(nearest(&g, Vec3::new(0.4, 1.6, 2.5)), 0.0 + 20.0 + 300.0);
        assert_eq!(nearest(&g, Vec3::new(9.0, -3.0, 4.49)), 3.0 + 400.0);
        assert_eq!(
            reconstruct(&g, Vec3::new(1.2, 0.0, 0.0), Filter::Trilinear),
            1.2
        );
    }

    /// A grid of `f(x, y, z)` at integer lattice points.
    fn grid_of(dims: [usize; 3], f: impl Fn(f32, f32, f32) -> f32) -> Grid<f32> {
        let mut data = Vec::new();
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    data.push(f(x as f32, y as f32, z as f32));
                }
            }
        }
        Grid::new(dims, data).unwrap()
    }

    #[test]
    fn exact_at_lattice_points() {
        let g = grid_of([4, 3, 5], |x, y, z| {
            (x * 7.0 + y * y * 3.0 - z * z * z).sin()
        });
        for (x, y, z) in [(0, 0, 0), (3, 2, 4), (1, 2, 3), (2, 0, 4)] {
            let l = Vec3::new(x as f32, y as f32, z as f32);
            assert_eq!(trilinear(&g, l), g.at(x, y, z));
        }
    }

    #[test]
    fn exact_for_linear_fields() {
        let f = |x: f32, y: f32, z: f32| 2.0 * x - 3.0 * y + 0.5 * z + 1.0;
        let g = grid_of([5, 4, 6], f);
        for l in [
            Vec3::new(0.3, 1.7, 4.2),
            Vec3::new(3.99, 0.01, 0.5),
            Vec3::new(4.0, 3.0, 5.0),
        ] {
            assert!((trilinear(&g, l) - f(l.x, l.y, l.z)).abs() < 1e-4, "{l}");
        }
    }

    #[test]
    fn interpolates_between_points() {
        let g = Grid::new([2, 2, 2], vec![0.0f32, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0]).unwrap();
        assert!((trilinear(&g, Vec3::new(0.25, 0.5, 0.5)) - 0.25).abs() < 1e-6);
        // Outside the lattice reads the clamped boundary.
        assert_eq!(trilinear(&g, Vec3::new(-1.0, 0.0, 0.0)), 0.0);
        assert_eq!(trilinear(&g, Vec3::new(9.0, 0.0, 0.0)), 1.0);
    }

    #[test]
    fn gradient_of_linear_field_is_its_slope_everywhere() {
        let slope = Vec3::new(2.0, -3.0, 0.5);
        let cellsize = Vec3::new(0.5, 2.0, 0.25);
        // Value as a function of world position: slope . (l * cellsize).
        let g = grid_of([5, 4, 6], |x, y, z| {
            slope.dot(Vec3::new(x, y, z) * cellsize)
        });
        let [nx, ny, nz] = g.dims();
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let d = lattice_gradient(&g, x, y, z, cellsize) - slope;
                    assert!(d.abs().max_element() < 1e-4, "({x},{y},{z}): {d}");
                }
            }
        }
        for l in [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(3.5, 2.9, 5.0),
            Vec3::new(0.1, 1.5, 2.5),
        ] {
            assert!((gradient(&g, l, cellsize) - slope).abs().max_element() < 1e-4);
        }
    }
}
