//! Front-to-back compositing of a packet of samples without a branch per sample: the closed
//! form of the "under" recurrence over a packet (prefix transmittances by a log-step scan, lane
//! sums as a tree), written once over [`F32x8`] for both instruction sets.

use super::march::Composite;
use crate::color::Rgb;
use crate::integrator::RayStats;
use crate::simd::{F32x8, Isa};
use crate::volume::{LANES, Volume};

/// Makes the lanes at and past `count` (beyond the run's end) transparent and tells whether any
/// lane is left visible: a compare with the lane indices, a mask and a compare with zero.
#[inline(always)]
pub(super) fn mask_visible<I: Isa>(isa: I, alpha: &mut [f32; LANES], count: usize) -> bool {
    const LANE: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let keep = F32x8::load(isa, &LANE).lt(isa.lanes(count as f32));
    let a = F32x8::load(isa, alpha).and(keep);
    // Stored whole, so later vector loads of it are forwarded whole.
    *alpha = a.to_array();
    a.eq(isa.lanes(0.0)).sign_bits() != 0xff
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

    /// Adds lane `i`'s `c_i * ((alpha_i * T_i) * remaining)` to lane `i`'s sums.
    #[inline(always)]
    fn add<I: Isa>(
        &mut self,
        isa: I,
        color: &[[f32; LANES]; 3],
        alpha: &[f32; LANES],
        trans: &[f32; LANES],
        remaining: f32,
    ) {
        let w = F32x8::load(isa, alpha) * F32x8::load(isa, trans) * isa.lanes(remaining);
        for (sum, c) in self.color.iter_mut().zip(color) {
            *sum = (F32x8::load(isa, sum) + F32x8::load(isa, c) * w).to_array();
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
    let (trans, t) = transmittance_scan(isa, alpha);
    let remaining = 1.0 - acc.opacity;
    if 1.0 - remaining * t > volume.material.termination() {
        sums.flush(acc);
        for i in 0..count {
            if alpha[i] == 0.0 {
                continue;
            }
            acc.add(Rgb::new(color[0][i], color[1][i], color[2][i]), alpha[i]);
            if acc.opacity > volume.material.termination() {
                stats.volume_samples += i as u64 + 1;
                return true;
            }
        }
        return false;
    }
    sums.add(isa, color, alpha, &trans, remaining);
    acc.opacity = 1.0 - remaining * t;
    false
}

/// The exclusive prefix products `T_i = prod_{j < i} (1 - alpha_j)` of a packet and the whole
/// product `T_8`, as a log-step scan (three rounds of `x_i *= x_{i - d}`, d = 1, 2, 4, the
/// lanes below `d` multiplied by 1), so a vector unit takes three multiplies and lane shifts
/// instead of a chain of eight.
#[inline(always)]
fn transmittance_scan<I: Isa>(isa: I, alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    let mut x = isa.lanes(1.0) - F32x8::load(isa, alpha);
    for d in [1, 2, 4] {
        x = x * x.shift_up(d, 1.0);
    }
    (x.shift_up(1, 1.0).to_array(), x.to_array()[LANES - 1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Portable;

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
            let (trans, total) = transmittance_scan(Portable, &alpha);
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
            let (trans, t) = transmittance_scan(Portable, &alpha);
            let remaining = 1.0 - acc.opacity;
            sums.add(Portable, &color, &alpha, &trans, remaining);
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
    fn avx2_scan_sums_and_masks_equal_the_portable_ones_bit_for_bit() {
        let Some(token) = crate::simd::Avx2::detect() else {
            return;
        };
        let (mut portable, mut avx) = (LaneSums::default(), LaneSums::default());
        for (k, alpha) in alpha_packets().into_iter().enumerate() {
            let color = colors(k);
            let (trans, total) = transmittance_scan(token, &alpha);
            assert_eq!(
                (trans, total),
                transmittance_scan(Portable, &alpha),
                "{alpha:?}"
            );
            let remaining = 0.9 - 0.01 * k as f32;
            portable.add(Portable, &color, &alpha, &trans, remaining);
            avx.add(token, &color, &alpha, &trans, remaining);
            assert_eq!(avx, portable, "packet {k}");
            for count in 0..=LANES {
                let (mut a, mut b) = (alpha, alpha);
                let visible = mask_visible(Portable, &mut a, count);
                assert_eq!(visible, mask_visible(token, &mut b, count));
                assert_eq!(a, b);
                assert_eq!(visible, alpha[..count].iter().any(|&x| x != 0.0));
            }
        }
    }
}
