//! Front-to-back compositing of a packet of samples without a branch per sample: the closed
//! form of the "under" recurrence over a packet (prefix transmittances by a log-step scan, lane
//! sums as a tree), in portable code and in AVX code with the same bits (tested).

use super::RayStats;
use super::march::Composite;
use crate::color::Rgb;
use crate::volume::{LANES, Volume};

/// Makes the lanes at and past `count` (beyond the run's end) transparent and tells whether any
/// lane is left visible. `AVX`: one vector select and compare (the CPU must have AVX2); the
/// lane-by-lane form otherwise, with the same result.
#[inline(always)]
pub(super) fn mask_visible<const AVX: bool>(alpha: &mut [f32; LANES], count: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use std::arch::x86_64::*;
        // SAFETY: `AVX` is true only when called from AVX2 code (`fast_run_avx2`); the load and
        // store cover the whole array, so later vector loads of it are forwarded whole.
        unsafe {
            let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let keep = _mm256_cmpgt_epi32(_mm256_set1_epi32(count as i32), lane);
            let a = _mm256_and_ps(_mm256_loadu_ps(alpha.as_ptr()), _mm256_castsi256_ps(keep));
            _mm256_storeu_ps(alpha.as_mut_ptr(), a);
            let zero = _mm256_cmp_ps::<_CMP_EQ_OQ>(a, _mm256_setzero_ps());
            return _mm256_movemask_ps(zero) != 0xff;
        }
    }
    let mut any = false;
    for (i, a) in alpha.iter_mut().enumerate() {
        *a = if i < count { *a } else { 0.0 };
        any |= *a != 0.0;
    }
    any
}

/// Composites the first `count` lanes of a packet front to back, without a branch per sample:
/// with `T_i = prod_{j < i} (1 - alpha_j)`, lane `i` adds `c_i * alpha_i * T_i * (1 - opacity)`
/// and the opacity becomes `1 - (1 - opacity) * T_count`, the closed form of the "under"
/// recurrence. When the packet would pass the termination opacity, the lanes are composited one
/// by one instead, so the ray stops at exactly the sample the scalar loop stops at. Returns true
/// when the ray terminated (then `stats` already counts the samples up to that one). `AVX`:
/// the products and sums in explicit AVX code (the CPU must have AVX2), with the same bits.
/// Lanes at or past `count` must be transparent ([`mask_visible`] makes them so).
#[inline(always)]
pub(super) fn composite_packet<const AVX: bool>(
    volume: &Volume,
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    count: usize,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    let (trans, t) = if AVX {
        // SAFETY: `AVX` is true only when called from AVX2 code (`fast_run_avx2`).
        unsafe { transmittance_scan_avx(alpha) }
    } else {
        transmittance_scan(alpha)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (trans, t) = transmittance_scan(alpha);
    let remaining = 1.0 - acc.opacity;
    if 1.0 - remaining * t > volume.termination {
        for i in 0..count {
            if alpha[i] == 0.0 {
                continue;
            }
            acc.add(Rgb::new(color[0][i], color[1][i], color[2][i]), alpha[i]);
            if acc.opacity > volume.termination {
                stats.volume_samples += i as u64 + 1;
                return true;
            }
        }
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    let sum = if AVX {
        // SAFETY: as for the scan above.
        unsafe { weighted_sums_avx(color, alpha, &trans) }
    } else {
        weighted_sums(color, alpha, &trans)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let sum = weighted_sums(color, alpha, &trans);
    acc.color += remaining * Rgb::from_array(sum);
    acc.opacity = 1.0 - remaining * t;
    false
}

/// Lane shifts of the transmittance scan: lane `i` multiplies in lane `i - d`.
const SCAN_SHIFTS: [usize; 3] = [1, 2, 4];

/// The exclusive prefix products `T_i = prod_{j < i} (1 - alpha_j)` of a packet and the whole
/// product `T_8`, as a log-step scan (three rounds of `x_i *= x_{i - d}`, d = 1, 2, 4), so a
/// vector unit takes three multiplies instead of a chain of eight. Mirrored bit for bit by
/// [`transmittance_scan_avx`].
#[inline(always)]
fn transmittance_scan(alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    let mut x = [0.0f32; LANES];
    for i in 0..LANES {
        x[i] = 1.0 - alpha[i];
    }
    for d in SCAN_SHIFTS {
        let prev = x;
        for i in d..LANES {
            x[i] = prev[i] * prev[i - d];
        }
    }
    let mut trans = [1.0f32; LANES];
    trans[1..].copy_from_slice(&x[..LANES - 1]);
    (trans, x[LANES - 1])
}

/// [`transmittance_scan`] in AVX2: lane shifts by a permute, the lanes below the shift kept
/// by a blend with 1.
///
/// # Safety
/// The CPU must support AVX2 (inlined into AVX2 code).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn transmittance_scan_avx(alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    use std::arch::x86_64::*;
    // SAFETY: AVX2 is present; loads and stores cover whole [f32; 8] arrays.
    unsafe {
        let one = _mm256_set1_ps(1.0);
        let shifted = |x: __m256, idx: __m256i, keep: i32| {
            // Lanes below the shift take 1 (the product's identity): the blend mask `keep`
            // has a bit set per lane that takes the shifted value.
            let moved = _mm256_permutevar8x32_ps(x, idx);
            match keep {
                0xfe => _mm256_blend_ps::<0xfe>(one, moved),
                0xfc => _mm256_blend_ps::<0xfc>(one, moved),
                _ => _mm256_blend_ps::<0xf0>(one, moved),
            }
        };
        let by1 = _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6);
        let by2 = _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5);
        let by4 = _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3);
        let mut x = _mm256_sub_ps(one, _mm256_loadu_ps(alpha.as_ptr()));
        x = _mm256_mul_ps(x, shifted(x, by1, 0xfe));
        x = _mm256_mul_ps(x, shifted(x, by2, 0xfc));
        x = _mm256_mul_ps(x, shifted(x, by4, 0xf0));
        let mut trans = [0.0f32; LANES];
        _mm256_storeu_ps(trans.as_mut_ptr(), shifted(x, by1, 0xfe));
        let total = _mm_cvtss_f32(_mm256_extractf128_ps::<1>(_mm256_permute_ps::<0xff>(x)));
        (trans, total)
    }
}

/// The packet's sums `sum_i c_i * (alpha_i * T_i)` per channel, each lane sum as a pairwise
/// tree `((p0 + p4) + (p2 + p6)) + ((p1 + p5) + (p3 + p7))`, the order a vector unit reduces
/// in; mirrored bit for bit by [`weighted_sums_avx`].
#[inline(always)]
fn weighted_sums(
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    trans: &[f32; LANES],
) -> [f32; 3] {
    let sum = |c: &[f32; LANES]| {
        let mut p = [0.0f32; LANES];
        for i in 0..LANES {
            p[i] = c[i] * (alpha[i] * trans[i]);
        }
        let h = [p[0] + p[4], p[1] + p[5], p[2] + p[6], p[3] + p[7]];
        (h[0] + h[2]) + (h[1] + h[3])
    };
    [sum(&color[0]), sum(&color[1]), sum(&color[2])]
}

/// [`weighted_sums`] in AVX.
///
/// # Safety
/// The CPU must support AVX (inlined into AVX2 code).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn weighted_sums_avx(
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    trans: &[f32; LANES],
) -> [f32; 3] {
    use std::arch::x86_64::*;
    // SAFETY: AVX is present; loads cover whole [f32; 8] arrays.
    unsafe {
        let w = _mm256_mul_ps(
            _mm256_loadu_ps(alpha.as_ptr()),
            _mm256_loadu_ps(trans.as_ptr()),
        );
        // (Written out, not `[0, 1, 2].map`: array maps are not reliably inlined.)
        let sum = |c: &[f32; LANES]| {
            let p = _mm256_mul_ps(_mm256_loadu_ps(c.as_ptr()), w);
            // (p0 + p4, p1 + p5, p2 + p6, p3 + p7), then (h0 + h2, h1 + h3), then their sum.
            let h = _mm_add_ps(_mm256_castps256_ps128(p), _mm256_extractf128_ps::<1>(p));
            let q = _mm_add_ps(h, _mm_movehl_ps(h, h));
            _mm_cvtss_f32(_mm_add_ss(q, _mm_movehdup_ps(q)))
        };
        [sum(&color[0]), sum(&color[1]), sum(&color[2])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packets of opacities: zeros, ones, tiny and near-one values, and a ramp.
    fn alpha_packets() -> Vec<[f32; LANES]> {
        let mut packets = vec![
            [0.0; LANES],
            [1.0; LANES],
            [0.3, 0.0, 0.9999, 1e-7, 0.5, 0.25, 0.0, 0.75],
        ];
        for k in 0..50 {
            packets.push(std::array::from_fn(|i| {
                ((k * LANES + i) as f32 * 0.618_034).fract()
            }));
        }
        packets
    }

    #[test]
    fn transmittance_scan_is_the_prefix_product() {
        for alpha in alpha_packets() {
            let (trans, total) = transmittance_scan(&alpha);
            let mut t = 1.0f32;
            for i in 0..LANES {
                assert!((trans[i] - t).abs() <= 1e-6, "{alpha:?} lane {i}");
                t *= 1.0 - alpha[i];
            }
            assert!((total - t).abs() <= 1e-6, "{alpha:?}");
        }
    }

    #[test]
    fn avx_scan_and_sums_equal_the_portable_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for (k, alpha) in alpha_packets().into_iter().enumerate() {
                let color: [[f32; LANES]; 3] = std::array::from_fn(|a| {
                    std::array::from_fn(|i| ((k * 24 + a * 8 + i) as f32 * 0.377).fract())
                });
                // SAFETY: AVX2 is present.
                let (trans, total) = unsafe { transmittance_scan_avx(&alpha) };
                assert_eq!((trans, total), transmittance_scan(&alpha), "{alpha:?}");
                // SAFETY: AVX2 is present.
                let sums = unsafe { weighted_sums_avx(&color, &alpha, &trans) };
                assert_eq!(sums, weighted_sums(&color, &alpha, &trans));
            }
        }
    }
}
