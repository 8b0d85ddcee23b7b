//! Analytic test volumes.

use crate::volume::{Grid, VoxelData};

/// The Marschner-Lobb test signal (Marschner and Lobb 1994) with frequency `f_m` and `alpha`,
/// on `[-1, 1]^3`: `(1 - sin(pi z / 2) + alpha (1 + rho_r(r))) / (2 (1 + alpha))` with
/// `rho_r(r) = cos(2 pi f_m cos(pi r / 2))`, `r = sqrt(x^2 + y^2)`. Values lie in `[0, 1]`.
#[must_use]
pub fn marschner_lobb(x: f64, y: f64, z: f64, f_m: f64, alpha: f64) -> f64 {
    use std::f64::consts::PI;
    let r = (x * x + y * y).sqrt();
    let rho_r = (2.0 * PI * f_m * (PI * r / 2.0).cos()).cos();
    (1.0 - (PI * z / 2.0).sin() + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha))
}

/// The standard Marschner-Lobb volume (`f_m = 6`, `alpha = 0.25`) sampled at `n^3` points
/// spanning `[-1, 1]^3`, quantized to u8 as `round(255 v)`.
#[must_use]
pub fn marschner_lobb_u8(n: usize) -> VoxelData {
    let n = n.max(2);
    let coord = |i: usize| -1.0 + 2.0 * i as f64 / (n - 1) as f64;
    let mut data = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let v = marschner_lobb(coord(i), coord(j), coord(k), 6.0, 0.25);
                data.push((255.0 * v).round().clamp(0.0, 255.0) as u8);
            }
        }
    }
    VoxelData::U8(Grid::new([n, n, n], data).expect("n^3 values"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marschner_lobb_known_values() {
        // At the origin: r = 0, rho_r = cos(2 pi 6) = 1, so (1 + 0.25 * 2) / 2.5 = 0.6.
        assert!((marschner_lobb(0.0, 0.0, 0.0, 6.0, 0.25) - 0.6).abs() < 1e-12);
        // At z = 1 the sine term is 1: value = alpha (1 + rho_r) / (2 (1 + alpha)).
        assert!((marschner_lobb(0.0, 0.0, 1.0, 6.0, 0.25) - 0.2).abs() < 1e-12);
        let v = marschner_lobb_u8(9);
        let (lo, hi) = v.value_range().unwrap();
        assert!(lo >= 0.0 && hi <= 255.0 && hi > lo);
    }
}
