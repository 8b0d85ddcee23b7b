//! Hypertextures (Perlin and Hoffert 1989): procedural densities from an expression of noise,
//! fractal sums and shapes, baked into a float grid so they go through the same machinery as
//! sampled data (macrocells, empty-space skipping, shadows, tracking).

mod expr;
mod noise;

pub(crate) use expr::Expr;
pub use expr::{EXPR_LANES, ExprError, MAX_OCTAVES};
pub use noise::Noise;

use crate::math::{Aabb, Vec3};
use crate::volume::{Grid, VoxelData};

/// A density expression bound to a box and a noise seed.
///
/// ```
/// use volray::math::{Aabb, Vec3};
/// use volray::volume::hypertexture::Hypertexture;
///
/// let cube = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
/// let ball = Hypertexture::new("smoothstep(0, 0.1, sphere(0.7))", cube, 0)?;
/// assert_eq!(ball.density(Vec3::ZERO), 1.0); // deep inside
/// assert_eq!(ball.density(Vec3::splat(0.9)), 0.0); // outside the sphere
/// // Baked into a float grid, it renders like sampled data.
/// assert_eq!(ball.bake(cube, [16, 16, 16])?.dims(), [16, 16, 16]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct Hypertexture {
    expr: Expr,
    noise: Noise,
    center: Vec3,
    inv_half: f32,
}

impl Hypertexture {
    /// The hypertexture of `expression` over `bounds`, with noise `seed`.
    pub fn new(expression: &str, bounds: Aabb, seed: u64) -> Result<Self, ExprError> {
        let extent = bounds.max - bounds.min;
        Ok(Hypertexture {
            expr: Expr::parse(expression)?,
            noise: Noise::new(seed),
            center: 0.5 * (bounds.min + bounds.max),
            inv_half: 2.0 / extent.max_element(),
        })
    }

    /// Box coordinates of world point `p`: the centre at 0, the longest side spanning [-1, 1]
    /// (the other axes in proportion, so shapes keep their aspect).
    #[must_use]
    pub fn local(&self, p: Vec3) -> Vec3 {
        (p - self.center) * self.inv_half
    }

    /// The density at world point `p`, evaluated directly.
    #[must_use]
    pub fn density(&self, p: Vec3) -> f32 {
        self.expr.eval(self.local(p), &self.noise)
    }

    /// The densities at [`EXPR_LANES`] world points at once (`p[axis][lane]`); the same bits
    /// as [`Hypertexture::density`] per point.
    #[must_use]
    #[inline]
    pub fn density_lanes(&self, p: &[[f32; EXPR_LANES]; 3]) -> [f32; EXPR_LANES] {
        let mut local = *p;
        for (axis, values) in local.iter_mut().enumerate() {
            for v in values.iter_mut() {
                *v = (*v - self.center[axis]) * self.inv_half;
            }
        }
        self.expr.eval_lanes(&local, &self.noise)
    }

    /// The densities at the points of a lattice of `dims` spanning `bounds` (corners
    /// included), as float voxels: rows of x evaluated 8 points at a time, with AVX2 where
    /// the CPU has it (checked at run time; the same values either way).
    pub fn bake(&self, bounds: Aabb, dims: [usize; 3]) -> crate::Result<VoxelData> {
        let mut values = vec![0.0f32; dims.iter().product()];
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = crate::simd::Avx2::detect() {
            // SAFETY: the token proves the CPU has the function's feature.
            unsafe { self.bake_avx2(avx, bounds, dims, &mut values) };
            return Ok(VoxelData::F32(Grid::new(dims, values)?));
        }
        self.bake_into(bounds, dims, &mut values);
        Ok(VoxelData::F32(Grid::new(dims, values)?))
    }

    /// [`Hypertexture::bake`]'s loop compiled for AVX2 (the same source, so the same values).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn bake_avx2(&self, _: crate::simd::Avx2, bounds: Aabb, dims: [usize; 3], values: &mut [f32]) {
        self.bake_into(bounds, dims, values);
    }

    #[inline(always)]
    fn bake_into(&self, bounds: Aabb, dims: [usize; 3], values: &mut [f32]) {
        let cell = (bounds.max - bounds.min)
            / Vec3::new(
                dims[0].saturating_sub(1).max(1) as f32,
                dims[1].saturating_sub(1).max(1) as f32,
                dims[2].saturating_sub(1).max(1) as f32,
            );
        let nx = dims[0];
        for (row_index, row) in values.chunks_mut(nx).enumerate() {
            let (j, k) = (row_index % dims[1], row_index / dims[1]);
            for (chunk_index, out) in row.chunks_mut(EXPR_LANES).enumerate() {
                let mut p = [[0.0f32; EXPR_LANES]; 3];
                for lane in 0..EXPR_LANES {
                    // Lanes past the row's end repeat its last point (and are not stored).
                    let i = (chunk_index * EXPR_LANES + lane).min(nx - 1);
                    let q = bounds.min + Vec3::new(i as f32, j as f32, k as f32) * cell;
                    (p[0][lane], p[1][lane], p[2][lane]) = (q.x, q.y, q.z);
                }
                let d = self.density_lanes(&p);
                out.copy_from_slice(&d[..out.len()]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;
    use crate::volume::{Lattice, sampler};

    #[test]
    fn bake_equals_pointwise_evaluation() {
        let bounds = Aabb::new(Vec3::new(-1.0, -0.5, 0.0), Vec3::new(1.0, 0.5, 0.8));
        let h = Hypertexture::new("turbulence(2, 4) * sphere(0.6) + fbm(5, 3)", bounds, 4).unwrap();
        let dims = [13, 7, 5];
        let VoxelData::F32(grid) = h.bake(bounds, dims).unwrap() else {
            unreachable!()
        };
        let lattice = Lattice::new(bounds, dims).unwrap();
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let p =
                        bounds.min + Vec3::new(i as f32, j as f32, k as f32) * lattice.cellsize();
                    assert_eq!(grid.at(i, j, k), h.density(p), "({i}, {j}, {k})");
                }
            }
        }
    }

    #[test]
    fn baked_grid_matches_direct_evaluation() {
        // The eroded cube of docs/hypertextures.md, baked at 96^3 and 192^3: the trilinear
        // reconstruction stays within a tolerance of the direct evaluation, and the error
        // falls as the grid is refined (measured: mean 0.0051 -> 0.0021, max 0.12 -> 0.048 on
        // densities of 0..1; less than the 4x of smooth data, as the smoothstep edge is sharp).
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let text = "smoothstep(-0.05, 0.05, box(0.7) - 0.3 * turbulence(1.5, 3)) * (0.6 + 0.4 * fbm(6, 5))";
        let h = Hypertexture::new(text, bounds, 1).unwrap();
        let mut errors = Vec::new();
        for n in [96usize, 192] {
            let data = h.bake(bounds, [n, n, n]).unwrap();
            let lattice = Lattice::new(bounds, [n, n, n]).unwrap();
            let VoxelData::F32(grid) = &data else {
                unreachable!()
            };
            let mut rng = Rng::new(5, 6);
            let (mut sum, mut max) = (0.0f64, 0.0f32);
            let count = 20_000;
            for _ in 0..count {
                let p = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 1.9 - 0.95;
                let baked = sampler::trilinear(grid, lattice.lattice_from_world(p));
                let e = (baked - h.density(p)).abs();
                sum += e as f64;
                max = max.max(e);
            }
            errors.push((sum / count as f64, max));
        }
        eprintln!(
            "baked vs direct (mean, max): 96^3 {:?}, 192^3 {:?}",
            errors[0], errors[1]
        );
        let (mean96, _) = errors[0];
        let (mean192, max192) = errors[1];
        assert!(mean96 < 0.01, "mean error at 96^3: {mean96}");
        assert!(
            mean192 < 0.004 && max192 < 0.2,
            "192^3: mean {mean192}, max {max192}"
        );
        assert!(mean192 < 0.5 * mean96, "refining does not help: {errors:?}");
    }
}
