//! The Henyey-Greenstein phase function (Henyey and Greenstein 1941; pbrt-v4 section 11.3.1):
//! the angular distribution of light scattered in a medium, one parameter `g` (the mean cosine).

use crate::math::Vec3;
use std::f32::consts::PI;

/// Henyey-Greenstein with asymmetry `g` in (-1, 1): `g > 0` scatters forward, `g = 0`
/// isotropically.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HenyeyGreenstein {
    /// Mean cosine of the scattering angle.
    pub g: f32,
}

impl HenyeyGreenstein {
    /// The phase function value (a density over the sphere of directions) for the cosine of the
    /// angle between the propagation direction before and after scattering.
    #[must_use]
    pub fn eval(&self, cos_theta: f32) -> f32 {
        let g = self.g;
        let denom = 1.0 + g * g - 2.0 * g * cos_theta;
        (1.0 - g * g) / (4.0 * PI * denom * denom.max(0.0).sqrt())
    }

    /// A new propagation direction for a ray travelling along unit `dir`, distributed as the
    /// phase function, from two uniform numbers in `[0, 1)`. The pdf equals [`Self::eval`], so
    /// the path weight `eval / pdf` is 1. The direction is a unit vector (to rounding), so a
    /// scattered ray takes it as it is.
    #[must_use]
    pub fn sample(&self, dir: Vec3, u1: f32, u2: f32) -> Vec3 {
        let g = self.g;
        if g.abs() < 1e-3 {
            // Isotropic: the new direction does not depend on `dir`, so it is drawn on the
            // sphere itself, with no frame about `dir` to build and nothing to renormalize
            // (`sin^2 + cos^2 = 1` to rounding). Scattering is a path's longest chain of
            // dependent arithmetic, and isotropic media are the common case.
            return sphere_point(1.0 - 2.0 * u1, u2);
        }
        // Inverse of the cumulative distribution of cos(theta).
        let s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u1);
        let cos_theta = ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0);
        let local = sphere_point(cos_theta, u2);
        let (t, b) = dir.any_orthonormal_pair();
        (t * local.x + b * local.y + dir * local.z).normalize()
    }
}

/// The unit vector at polar cosine `cos_theta` about +z and azimuth `2 pi u`.
#[inline]
fn sphere_point(cos_theta: f32, u: f32) -> Vec3 {
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (sin_phi, cos_phi) = (2.0 * PI * u).sin_cos();
    Vec3::new(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;

    const GS: [f32; 5] = [-0.7, -0.2, 0.0, 0.3, 0.9];

    /// `int f(cos) dOmega = 2 pi int_{-1}^{1} f(mu) dmu` by the midpoint rule.
    fn integrate(f: impl Fn(f32) -> f32) -> f64 {
        let n = 200_000;
        (0..n)
            .map(|i| {
                let mu = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                f(mu as f32) as f64 * 2.0 / n as f64
            })
            .sum::<f64>()
            * 2.0
            * std::f64::consts::PI
    }

    #[test]
    fn integrates_to_one_with_mean_cosine_g() {
        for g in GS {
            let p = HenyeyGreenstein { g };
            let total = integrate(|mu| p.eval(mu));
            assert!((total - 1.0).abs() < 1e-3, "g {g}: integral {total}");
            let mean = integrate(|mu| mu * p.eval(mu));
            assert!((mean - g as f64).abs() < 1e-3, "g {g}: mean cosine {mean}");
        }
    }

    #[test]
    fn sampling_passes_a_chi_square_test() {
        // 20 equal-width bins of cos(theta); expected counts from the exact integral of the
        // pdf over each bin. 19 degrees of freedom: the 99.9% quantile is 43.8.
        let bins = 20;
        let n = 200_000;
        let dir = Vec3::new(0.3, -0.5, 0.81).normalize();
        for g in GS {
            let p = HenyeyGreenstein { g };
            let mut rng = Rng::new(7, (g * 100.0) as i64 as u64);
            let mut counts = vec![0u32; bins];
            let mut mean = 0.0f64;
            for _ in 0..n {
                let d = p.sample(dir, rng.uniform(), rng.uniform());
                assert!((d.length() - 1.0).abs() < 1e-4);
                let mu = d.dot(dir).clamp(-1.0, 1.0);
                mean += mu as f64 / n as f64;
                counts[(((mu + 1.0) * 0.5 * bins as f32) as usize).min(bins - 1)] += 1;
            }
            let chi2: f64 = (0..bins)
                .map(|b| {
                    let (lo, hi) = (
                        -1.0 + 2.0 * b as f64 / bins as f64,
                        -1.0 + 2.0 * (b + 1) as f64 / bins as f64,
                    );
                    let m = 400;
                    let prob: f64 = (0..m)
                        .map(|i| {
                            let mu = lo + (i as f64 + 0.5) * (hi - lo) / m as f64;
                            p.eval(mu as f32) as f64 * (hi - lo) / m as f64
                        })
                        .sum::<f64>()
                        * 2.0
                        * std::f64::consts::PI;
                    let expected = prob * n as f64;
                    (counts[b] as f64 - expected).powi(2) / expected
                })
                .sum();
            assert!(chi2 < 43.8, "g {g}: chi-square {chi2}");
            assert!(
                (mean - g as f64).abs() < 0.01,
                "g {g}: sampled mean cosine {mean}"
            );
        }
    }
}
