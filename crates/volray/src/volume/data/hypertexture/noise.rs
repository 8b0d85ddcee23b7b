//! Perlin's improved gradient noise (Perlin 2002, "Improving Noise"): a smooth, band-limited
//! pseudo-random function of 3D position, zero at the integer lattice, in about [-1, 1], and
//! its fractal sums (Perlin and Hoffert 1989, "Hypertexture"): `fbm` (sum of octaves) and
//! `turbulence` (sum of their absolute values).

use crate::math::{Rng, Vec3};

/// Gradient noise with a permutation chosen by a seed.
///
/// ```
/// use volray::math::Vec3;
/// use volray::volume::hypertexture::Noise;
///
/// let noise = Noise::new(1);
/// assert_eq!(noise.at(Vec3::new(3.0, -2.0, 5.0)), 0.0); // zero on the integer lattice
/// let v = noise.at(Vec3::new(0.3, 0.6, 0.2));
/// assert!(v.abs() <= 1.1 && v == Noise::new(1).at(Vec3::new(0.3, 0.6, 0.2)));
/// ```
#[derive(Clone, Debug)]
pub struct Noise {
    /// The permutation of 0..256, twice, so `perm[perm[i] + j]` needs no wrap.
    perm: [u8; 512],
}

impl Noise {
    /// The noise of `seed` (a shuffle of 0..256 by the seeded generator; seed 0 is as good as
    /// any other).
    #[must_use]
    pub fn new(seed: u64) -> Self {
        let mut p: [u8; 256] = std::array::from_fn(|i| i as u8);
        let mut rng = Rng::new(seed, 0x006e_6f69_7365);
        for i in (1..256).rev() {
            let j = (rng.next_u32() as usize) % (i + 1);
            p.swap(i, j);
        }
        Noise {
            perm: std::array::from_fn(|i| p[i & 255]),
        }
    }

    /// The noise at `p`.
    #[must_use]
    #[inline]
    pub fn at(&self, p: Vec3) -> f32 {
        let (xc, yc, zc) = (fast_floor(p.x), fast_floor(p.y), fast_floor(p.z));
        let (x, y, z) = (p.x - xc as f32, p.y - yc as f32, p.z - zc as f32);
        // Wrapping to 0..256 makes the noise periodic with period 256, far beyond any use here.
        let (xi, yi, zi) = (
            (xc & 255) as usize,
            (yc & 255) as usize,
            (zc & 255) as usize,
        );
        let (u, v, w) = (fade(x), fade(y), fade(z));
        let perm = &self.perm;
        // Indices stay below 512: perm values are < 256 and the offsets < 256.
        let a = perm[xi] as usize + yi;
        let (aa, ab) = (perm[a] as usize + zi, perm[a + 1] as usize + zi);
        let b = perm[xi + 1] as usize + yi;
        let (ba, bb) = (perm[b] as usize + zi, perm[b + 1] as usize + zi);
        let x0 = lerp(
            v,
            lerp(u, grad(perm[aa], x, y, z), grad(perm[ba], x - 1.0, y, z)),
            lerp(
                u,
                grad(perm[ab], x, y - 1.0, z),
                grad(perm[bb], x - 1.0, y - 1.0, z),
            ),
        );
        let x1 = lerp(
            v,
            lerp(
                u,
                grad(perm[aa + 1], x, y, z - 1.0),
                grad(perm[ba + 1], x - 1.0, y, z - 1.0),
            ),
            lerp(
                u,
                grad(perm[ab + 1], x, y - 1.0, z - 1.0),
                grad(perm[bb + 1], x - 1.0, y - 1.0, z - 1.0),
            ),
        );
        lerp(w, x0, x1)
    }

    /// [`Noise::at`] for `L` points at once (`p[axis][lane]`): the same operations lane by
    /// lane, written as loops over lanes so the arithmetic becomes vector code (the table
    /// lookups stay per lane). The same bits as `at`.
    #[must_use]
    #[inline(always)]
    pub fn at_lanes<const L: usize>(&self, p: &[[f32; L]; 3]) -> [f32; L] {
        let mut cell = [[0usize; L]; 3];
        let mut f = [[0.0f32; L]; 3];
        let mut w = [[0.0f32; L]; 3];
        for a in 0..3 {
            for i in 0..L {
                let c = fast_floor(p[a][i]);
                f[a][i] = p[a][i] - c as f32;
                cell[a][i] = (c & 255) as usize;
                w[a][i] = fade(f[a][i]);
            }
        }
        let perm = &self.perm;
        // The eight corner hashes per lane (the same chain as `at`).
        let mut h = [[0u8; L]; 8];
        for i in 0..L {
            let (xi, yi, zi) = (cell[0][i], cell[1][i], cell[2][i]);
            let a = perm[xi] as usize + yi;
            let (aa, ab) = (perm[a] as usize + zi, perm[a + 1] as usize + zi);
            let b = perm[xi + 1] as usize + yi;
            let (ba, bb) = (perm[b] as usize + zi, perm[b + 1] as usize + zi);
            h[0][i] = perm[aa];
            h[1][i] = perm[ba];
            h[2][i] = perm[ab];
            h[3][i] = perm[bb];
            h[4][i] = perm[aa + 1];
            h[5][i] = perm[ba + 1];
            h[6][i] = perm[ab + 1];
            h[7][i] = perm[bb + 1];
        }
        let mut out = [0.0f32; L];
        for i in 0..L {
            let (x, y, z) = (f[0][i], f[1][i], f[2][i]);
            let (u, v, ww) = (w[0][i], w[1][i], w[2][i]);
            let x0 = lerp(
                v,
                lerp(u, grad(h[0][i], x, y, z), grad(h[1][i], x - 1.0, y, z)),
                lerp(
                    u,
                    grad(h[2][i], x, y - 1.0, z),
                    grad(h[3][i], x - 1.0, y - 1.0, z),
                ),
            );
            let x1 = lerp(
                v,
                lerp(
                    u,
                    grad(h[4][i], x, y, z - 1.0),
                    grad(h[5][i], x - 1.0, y, z - 1.0),
                ),
                lerp(
                    u,
                    grad(h[6][i], x, y - 1.0, z - 1.0),
                    grad(h[7][i], x - 1.0, y - 1.0, z - 1.0),
                ),
            );
            out[i] = lerp(ww, x0, x1);
        }
        out
    }

    /// [`Noise::fbm`] for `L` points at once; the same bits.
    #[must_use]
    #[inline(always)]
    pub fn fbm_lanes<const L: usize>(&self, p: &[[f32; L]; 3], octaves: u32) -> [f32; L] {
        self.octaves_lanes(p, octaves, false)
    }

    /// [`Noise::turbulence`] for `L` points at once; the same bits.
    #[must_use]
    #[inline(always)]
    pub fn turbulence_lanes<const L: usize>(&self, p: &[[f32; L]; 3], octaves: u32) -> [f32; L] {
        self.octaves_lanes(p, octaves, true)
    }

    #[inline(always)]
    fn octaves_lanes<const L: usize>(
        &self,
        p: &[[f32; L]; 3],
        octaves: u32,
        absolute: bool,
    ) -> [f32; L] {
        let mut sum = [0.0f32; L];
        let mut scale = 1.0f32;
        for _ in 0..octaves {
            let q = p.map(|axis| axis.map(|v| v * scale));
            let n = self.at_lanes(&q);
            for i in 0..L {
                let v = if absolute { n[i].abs() } else { n[i] };
                sum[i] += v / scale;
            }
            scale *= 2.0;
        }
        sum
    }

    /// Fractal sum: `sum_i noise(2^i p) / 2^i` over `octaves` octaves.
    #[must_use]
    pub fn fbm(&self, p: Vec3, octaves: u32) -> f32 {
        let (mut sum, mut scale) = (0.0, 1.0);
        for _ in 0..octaves {
            sum += self.at(p * scale) / scale;
            scale *= 2.0;
        }
        sum
    }

    /// Turbulence: `sum_i |noise(2^i p)| / 2^i` over `octaves` octaves.
    #[must_use]
    pub fn turbulence(&self, p: Vec3, octaves: u32) -> f32 {
        let (mut sum, mut scale) = (0.0, 1.0);
        for _ in 0..octaves {
            sum += self.at(p * scale).abs() / scale;
            scale *= 2.0;
        }
        sum
    }
}

/// `6t^5 - 15t^4 + 10t^3`: zero first and second derivatives at 0 and 1.
#[inline]
fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
fn lerp(t: f32, a: f32, b: f32) -> f32 {
    a + t * (b - a)
}

/// The 12 edge directions of a cube, plus 4 repeats so 4 hash bits pick one (Perlin 2002).
const GRADIENTS: [[f32; 3]; 16] = [
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, -1.0, 0.0],
    [-1.0, -1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [1.0, 0.0, -1.0],
    [-1.0, 0.0, -1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
    [0.0, 1.0, -1.0],
    [0.0, -1.0, -1.0],
    [1.0, 1.0, 0.0],
    [0.0, -1.0, 1.0],
    [-1.0, 1.0, 0.0],
    [0.0, -1.0, -1.0],
];

/// The dot product of `(x, y, z)` with the gradient the low 4 bits of `hash` pick.
#[inline]
fn grad(hash: u8, x: f32, y: f32, z: f32) -> f32 {
    let g = GRADIENTS[(hash & 15) as usize];
    g[0] * x + g[1] * y + g[2] * z
}

/// `floor(x)` as an integer without a libm call (the baseline x86-64 target has no rounding
/// instruction); exact for |x| < 2^31.
#[inline]
fn fast_floor(x: f32) -> i32 {
    let i = x as i32;
    if x < i as f32 { i - 1 } else { i }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(n: usize) -> Vec<Vec3> {
        let mut rng = Rng::new(99, 1);
        (0..n)
            .map(|_| Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 40.0 - 20.0)
            .collect()
    }

    #[test]
    fn deterministic_zero_mean_and_bounded() {
        let a = Noise::new(3);
        let b = Noise::new(3);
        let c = Noise::new(4);
        let pts = points(200_000);
        let mut sum = 0.0f64;
        let mut max = 0.0f32;
        let mut differs = 0;
        for p in &pts {
            let v = a.at(*p);
            assert_eq!(v, b.at(*p));
            differs += usize::from(v != c.at(*p));
            sum += v as f64;
            max = max.max(v.abs());
        }
        let mean = sum / pts.len() as f64;
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!(max <= 1.05 && max > 0.5, "max |noise| {max}");
        assert!(differs > pts.len() / 2, "seeds 3 and 4 give the same noise");
        // Zero at lattice points, continuous across cell faces.
        assert_eq!(a.at(Vec3::new(3.0, -7.0, 11.0)), 0.0);
        let e = 1e-4;
        let q = Vec3::new(2.0, 0.3, -0.6);
        assert!((a.at(q - Vec3::X * e) - a.at(q + Vec3::X * e)).abs() < 1e-3);
    }

    #[test]
    fn lanes_equal_single_points() {
        let n = Noise::new(5);
        let pts = points(8 * 500);
        for chunk in pts.chunks(8) {
            let mut p = [[0.0f32; 8]; 3];
            for (i, q) in chunk.iter().enumerate() {
                (p[0][i], p[1][i], p[2][i]) = (q.x, q.y, q.z);
            }
            let (a, f, t) = (
                n.at_lanes(&p),
                n.fbm_lanes(&p, 5),
                n.turbulence_lanes(&p, 4),
            );
            for (i, q) in chunk.iter().enumerate() {
                assert_eq!(a[i], n.at(*q));
                assert_eq!(f[i], n.fbm(*q, 5));
                assert_eq!(t[i], n.turbulence(*q, 4));
            }
        }
    }

    #[test]
    fn fractal_sums_are_bounded_by_their_octaves() {
        let n = Noise::new(0);
        for p in points(20_000) {
            let t = n.turbulence(p, 5);
            assert!((0.0..=2.0 * 1.05).contains(&t), "{t}");
            assert!(n.fbm(p, 5).abs() <= 2.0 * 1.05);
        }
    }
}
