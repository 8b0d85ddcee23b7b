//! Reconstruction: trilinear interpolation of values and of lattice-point gradients.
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

#[cfg(test)]
mod tests {
    use super::*;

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
