//! Front-to-back compositing of a packet of samples without a branch per sample: the closed
//! form of the "under" recurrence over a packet (prefix transmittances by a log-step scan, lane
//! sums as a tree), in portable code and in AVX code with the same bits (tested).

use super::march::Composite;
use crate::color::Rgb;
use crate::integrator::RayStats;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx2;
use crate::simd::Isa;
use crate::volume::{LANES, Volume};

/// Makes the lanes at and past `count` (beyond the run's end) transparent and tells whether any
/// lane is left visible. With the AVX2 token, one vector select and compare; the lane-by-lane
/// form otherwise, with the same result.
#[inline(always)]
pub(super) fn mask_visible<I: Isa>(isa: I, alpha: &mut [f32; LANES], count: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    if let Some(_avx) = isa.avx2() {
        use std::arch::x86_64::*;
        // SAFETY: the token proves AVX2; the load and store cover the whole array, so later
        // vector loads of it are forwarded whole.
        unsafe {
            let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let keep = _mm256_cmpgt_epi32(_mm256_set1_epi32(count as i32), lane);
            let a = _mm256_and_ps(_mm256_loadu_ps(alpha.as_ptr()), _mm256_castsi256_ps(keep));
            _mm256_storeu_ps(alpha.as_mut_ptr(), a);
            let zero = _mm256_cmp_ps::<_CMP_EQ_OQ>(a, _mm256_setzero_ps());
            return _mm256_movemask_ps(zero) != 0xff;
        }
    }
    let _ = isa;
    let mut any = false;
    for (i, a) in alpha.iter_mut().enumerate() {
        *a = if i < count { *a } else { 0.0 };
        any |= *a != 0.0;
    }
    any
}

/// A run's colour contributions summed per lane (lane `i` holds the samples composited at lane
/// `i` of its packets), so that a packet adds its colours with three vector multiplies and
/// adds, and the lanes are summed once per run by [`LaneSums::flush`], not once per packet.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct LaneSums {
    color: [[f32; LANES]; 3],
}

impl LaneSums {
    /// Adds the lane sums into `acc.color` (each channel's lanes summed as the pairwise tree
    /// `((l0 + l4) + (l2 + l6)) + ((l1 + l5) + (l3 + l7))`) and clears them.
    #[inline(always)]
    pub(super) fn flush(&mut self, acc: &mut Composite) {
        let sum = |l: &[f32; LANES]| {
            let h = [l[0] + l[4], l[1] + l[5], l[2] + l[6], l[3] + l[7]];
            (h[0] + h[2]) + (h[1] + h[3])
        };
        let c = &self.color;
        acc.color += Rgb::new(sum(&c[0]), sum(&c[1]), sum(&c[2]));
        *self = LaneSums::default();
    }

    /// Adds lane `i`'s `c_i * ((alpha_i * T_i) * remaining)` to lane `i`'s sums. Mirrored bit for
    /// bit by [`LaneSums::add_avx`].
    #[inline(always)]
    fn add(
        &mut self,
        color: &[[f32; LANES]; 3],
        alpha: &[f32; LANES],
        trans: &[f32; LANES],
        remaining: f32,
    ) {
        for i in 0..LANES {
            let w = (alpha[i] * trans[i]) * remaining;
            for (sum, c) in self.color.iter_mut().zip(color) {
                sum[i] += c[i] * w;
            }
        }
    }

    /// [`LaneSums::add`] in AVX (separate multiplies and adds, no fused operations: the same
    /// bits). Inlined into AVX2 code.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn add_avx(
        &mut self,
        _: Avx2,
        color: &[[f32; LANES]; 3],
        alpha: &[f32; LANES],
        trans: &[f32; LANES],
        remaining: f32,
    ) {
        use std::arch::x86_64::*;
        // SAFETY: the token proves AVX; loads and stores cover whole [f32; 8] arrays.
        unsafe {
            let w = _mm256_mul_ps(
                _mm256_mul_ps(
                    _mm256_loadu_ps(alpha.as_ptr()),
                    _mm256_loadu_ps(trans.as_ptr()),
                ),
                _mm256_set1_ps(remaining),
            );
            // (Written out, not a loop or a map over the channels: array maps in the hot code
            // are not reliably inlined.)
            let add = |sum: &mut [f32; LANES], c: &[f32; LANES]| {
                let p = _mm256_mul_ps(_mm256_loadu_ps(c.as_ptr()), w);
                _mm256_storeu_ps(
                    sum.as_mut_ptr(),
                    _mm256_add_ps(_mm256_loadu_ps(sum.as_ptr()), p),
                );
            };
            let [s0, s1, s2] = &mut self.color;
            add(s0, &color[0]);
            add(s1, &color[1]);
            add(s2, &color[2]);
        }
    }
}

/// Composites the first `count` lanes of a packet front to back, without a branch per sample:
/// with `T_i = prod_{j < i} (1 - alpha_j)`, lane `i` adds `c_i * alpha_i * T_i * (1 - opacity)`
/// (into `sums`, which the caller flushes into `acc` when its run ends) and the opacity becomes
/// `1 - (1 - opacity) * T_count`, the closed form of the "under" recurrence. When the packet
/// would pass the termination opacity, `sums` is flushed and the lanes are composited one by
/// one instead, so the ray stops at exactly the sample the scalar loop stops at. Returns true
/// when the ray terminated (then `stats` already counts the samples up to that one). With the
/// AVX2 token, the products and sums in explicit AVX code, with the same bits.
/// Lanes at or past `count` must be transparent ([`mask_visible`] makes them so).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn composite_packet<I: Isa>(
    isa: I,
    volume: &Volume,
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    count: usize,
    acc: &mut Composite,
    sums: &mut LaneSums,
    stats: &mut RayStats,
) -> bool {
    let (trans, t) = match isa.avx2() {
        #[cfg(target_arch = "x86_64")]
        Some(avx) => transmittance_scan_avx(avx, alpha),
        _ => transmittance_scan(alpha),
    };
    let remaining = 1.0 - acc.opacity;
    if 1.0 - remaining * t > volume.termination {
        sums.flush(acc);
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
    match isa.avx2() {
        #[cfg(target_arch = "x86_64")]
        Some(avx) => sums.add_avx(avx, color, alpha, &trans, remaining),
        _ => sums.add(color, alpha, &trans, remaining),
    }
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
/// by a blend with 1. Inlined into AVX2 code.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn transmittance_scan_avx(_: Avx2, alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    use std::arch::x86_64::*;
    // SAFETY: the token proves AVX2; loads and stores cover whole [f32; 8] arrays.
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

    /// Colours of packet `k`.
    fn colors(k: usize) -> [[f32; LANES]; 3] {
        std::array::from_fn(|a| {
            std::array::from_fn(|i| ((k * 24 + a * 8 + i) as f32 * 0.377).fract())
        })
    }

    #[test]
    fn lane_sums_composite_like_the_scalar_under_operator() {
        // Packets composited by the closed form (lane sums, flushed at the end) against the
        // scalar "under" recurrence sample by sample.
        let (mut acc, mut sums, mut scalar) = (
            Composite::default(),
            LaneSums::default(),
            Composite::default(),
        );
        for (k, alpha) in alpha_packets().into_iter().skip(3).take(6).enumerate() {
            let alpha = alpha.map(|a| a * 0.2);
            let color = colors(k);
            let (trans, t) = transmittance_scan(&alpha);
            let remaining = 1.0 - acc.opacity;
            sums.add(&color, &alpha, &trans, remaining);
            acc.opacity = 1.0 - remaining * t;
            for i in 0..LANES {
                scalar.add(Rgb::new(color[0][i], color[1][i], color[2][i]), alpha[i]);
            }
        }
        sums.flush(&mut acc);
        assert_eq!(sums, LaneSums::default(), "flush clears the sums");
        assert!(acc.opacity > 0.5, "{acc:?}");
        assert!(
            (acc.opacity - scalar.opacity).abs() <= 1e-5,
            "{acc:?} {scalar:?}"
        );
        for (a, b) in acc.color.to_array().iter().zip(scalar.color.to_array()) {
            assert!((a - b).abs() <= 1e-5, "{acc:?} {scalar:?}");
        }
    }

    #[test]
    fn avx_scan_and_sums_equal_the_portable_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = Avx2::detect() {
            let (mut portable, mut avx) = (LaneSums::default(), LaneSums::default());
            for (k, alpha) in alpha_packets().into_iter().enumerate() {
                let color = colors(k);
                let (trans, total) = transmittance_scan_avx(token, &alpha);
                assert_eq!((trans, total), transmittance_scan(&alpha), "{alpha:?}");
                let remaining = 0.9 - 0.01 * k as f32;
                portable.add(&color, &alpha, &trans, remaining);
                avx.add_avx(token, &color, &alpha, &trans, remaining);
                assert_eq!(avx, portable, "packet {k}");
            }
        }
    }
}
