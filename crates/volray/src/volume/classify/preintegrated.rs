//! Pre-integrated classification (Engel, Kraus and Ertl 2001): the colour and opacity of a whole
//! ray segment between two samples, tabulated over (front value, back value) for one step
//! length, assuming the value varies linearly along the segment. A thin feature of a sharp
//! transfer function that the samples step over still shows, since the segment's values pass
//! through it.
//!
//! With the value linear from `s_f` to `s_b` over a step `d`, the segment's optical depth is
//! `tau = d * density * mean(mu)` over `[s_f, s_b]`, so its opacity is `1 - exp(-tau)`, and its
//! colour is the mean of the colour weighted by the attenuation, `mean(c * mu) / mean(mu)`
//! (the emission of the segment, neglecting the attenuation within it, as the integral-function
//! method does). Both means come from running integrals of `mu` and `c * mu` over the value,
//! integrated exactly over the piecewise-linear transfer function (Simpson's rule on each
//! linear piece is exact for the product of two linear functions), so a table of `N^2` entries
//! costs `O(N^2)` to build. For `s_f = s_b` an entry is the plain sample at that value.

use crate::color::Rgb;
use crate::simd::Isa;
use crate::volume::{TransferFunction, TransferTable};
use glam::Vec4;

/// Entries per axis of the table (16 bytes each: 1 MiB per volume).
pub const PREINTEGRATED_SIZE: usize = 256;

/// Segment colour and opacity over (front value, back value) for one step.
#[derive(Clone, Debug, PartialEq)]
pub struct PreintegratedTable {
    /// Entry `front * N + back`: colour and opacity; one more, transparent, for non-finite
    /// values.
    entries: Vec<Vec4>,
    first: f32,
    scale: f32,
}

/// The index of the transparent entry after the table.
const TRANSPARENT: usize = PREINTEGRATED_SIZE * PREINTEGRATED_SIZE;

impl PreintegratedTable {
    /// The table of `transfer` over its control points' value range for segments of optical
    /// length `extinction_scale` per unit attenuation (`density_scale * world_step`);
    /// `plain` is the volume's table of the same function, whose transparency the lookups
    /// keep (see [`PreintegratedTable::lookup_visible`]).
    #[must_use]
    pub(crate) fn new(
        transfer: &TransferFunction,
        extinction_scale: f32,
        plain: &TransferTable,
    ) -> Self {
        let n = PREINTEGRATED_SIZE;
        let points = transfer.points();
        let first = points[0].value;
        let last = points[points.len() - 1].value;
        let span = f64::from(last) - f64::from(first);
        let span = if span > 0.0 && span.is_finite() {
            span
        } else {
            1.0
        };
        let value_at = |i: usize| f64::from(first) + span * i as f64 / (n - 1) as f64;
        let (mu_integral, cmu_integral) = running_integrals(transfer, n, value_at);
        let mut entries = Vec::with_capacity(n * n + 1);
        for front in 0..n {
            for back in 0..n {
                entries.push(if front == back {
                    let (c, mu) = transfer.lookup(value_at(front) as f32);
                    segment_entry(c, f64::from(mu), extinction_scale)
                } else {
                    // The means over the values between the two (either order).
                    let dv = value_at(back) - value_at(front);
                    let mean_mu = (mu_integral[back] - mu_integral[front]) / dv;
                    let c = [0, 1, 2].map(|k| {
                        let mean_cmu = (cmu_integral[back][k] - cmu_integral[front][k]) / dv;
                        if mean_mu > 0.0 {
                            mean_cmu / mean_mu
                        } else {
                            0.0
                        }
                    });
                    segment_entry(
                        Rgb::new(c[0] as f32, c[1] as f32, c[2] as f32),
                        mean_mu,
                        extinction_scale,
                    )
                });
            }
        }
        entries.push(Vec4::ZERO);
        // Mark (by a negative opacity) the visible entries that some pair of values rounding
        // to them would see as transparent in `plain`: those whose smallest range of values,
        // from the upper edge of the lower entry's bin to the lower edge of the upper one's
        // (a whole bin when both are one), is not certainly visible.
        let half = 0.5 * span / (n - 1) as f64;
        for front in 0..n {
            for back in 0..n {
                let (i, j) = (front.min(back), front.max(back));
                let (lo, hi) = ((value_at(i) + half) as f32, (value_at(j) - half) as f32);
                let certain = if i == j {
                    let (lo, hi) = ((value_at(i) - half) as f32, (value_at(i) + half) as f32);
                    plain.all_visible(lo, hi)
                } else {
                    !plain.is_transparent(lo.min(hi), hi.max(lo))
                };
                let e = &mut entries[front * n + back];
                if e.w > 0.0 && !certain {
                    e.w = -e.w;
                }
            }
        }
        PreintegratedTable {
            entries,
            first,
            scale: ((n - 1) as f64 / span) as f32,
        }
    }

    /// The table index of `value`: the nearest entry, clamped to the table; `None` for a
    /// non-finite value.
    #[inline(always)]
    fn index(&self, value: f32) -> Option<usize> {
        if !value.is_finite() {
            return None;
        }
        let x =
            ((value - self.first) * self.scale + 0.5).clamp(0.0, (PREINTEGRATED_SIZE - 1) as f32);
        Some(x as usize)
    }

    /// The entry of the segment from `front` to `back`.
    #[inline(always)]
    fn entry(&self, front: f32, back: f32) -> Vec4 {
        let i = match (self.index(front), self.index(back)) {
            (Some(f), Some(b)) => f * PREINTEGRATED_SIZE + b,
            _ => TRANSPARENT,
        };
        self.entries[i]
    }

    /// Colour and opacity of the segment from a sample of value `front` to the next, `back`.
    #[must_use]
    #[inline]
    pub fn lookup(&self, front: f32, back: f32) -> (Rgb, f32) {
        let e = self.entry(front, back);
        (Rgb::new(e.x, e.y, e.z), e.w.abs())
    }

    /// [`PreintegratedTable::lookup`], transparent where `plain` (the volume's table of
    /// the same transfer function) is transparent over the segment's values: the table's
    /// entries stand for values rounded to the nearest entry, which can carry a value just
    /// outside a visible range into it; this keeps the segments of transparent space
    /// transparent, as the skipping of empty space assumes.
    #[must_use]
    #[inline]
    pub(crate) fn lookup_visible(
        &self,
        plain: &TransferTable,
        front: f32,
        back: f32,
    ) -> (Rgb, f32) {
        let e = self.entry(front, back);
        if e.w < 0.0 && plain.is_transparent(front.min(back), front.max(back)) {
            return (Rgb::ZERO, 0.0);
        }
        (Rgb::new(e.x, e.y, e.z), e.w.abs())
    }

    /// [`PreintegratedTable::lookup_visible`] for 8 segments at once, as
    /// `(colour[channel][lane], alpha[lane])`.
    #[must_use]
    #[inline(always)]
    pub(crate) fn lookup_lanes<I: Isa>(
        &self,
        _isa: I,
        plain: &TransferTable,
        front: &[f32; 8],
        back: &[f32; 8],
    ) -> ([[f32; 8]; 3], [f32; 8]) {
        // The positions as lane loops (they vectorize), then the loads; only the entries
        // marked as near a transparent range ask `plain` (rarely taken).
        let last = (PREINTEGRATED_SIZE - 1) as f32;
        let mut index = [0usize; 8];
        for i in 0..8 {
            let position = |v: f32| ((v - self.first) * self.scale + 0.5).clamp(0.0, last) as usize;
            let finite = front[i].is_finite() && back[i].is_finite();
            index[i] = if finite {
                position(front[i]) * PREINTEGRATED_SIZE + position(back[i])
            } else {
                TRANSPARENT
            };
        }
        let mut color = [[0.0f32; 8]; 3];
        let mut alpha = [0.0f32; 8];
        for i in 0..8 {
            let mut e = self.entries[index[i]];
            if e.w < 0.0 {
                let (f, b) = (front[i], back[i]);
                e = if plain.is_transparent(f.min(b), f.max(b)) {
                    Vec4::ZERO
                } else {
                    Vec4::new(e.x, e.y, e.z, -e.w)
                };
            }
            (color[0][i], color[1][i], color[2][i], alpha[i]) = (e.x, e.y, e.z, e.w);
        }
        (color, alpha)
    }
}

/// One entry: colour `c` and the opacity of mean attenuation `mu` over the segment.
fn segment_entry(c: Rgb, mu: f64, extinction_scale: f32) -> Vec4 {
    let alpha = 1.0 - (-mu * f64::from(extinction_scale)).exp();
    Vec4::new(c.x, c.y, c.z, alpha as f32)
}

/// The integrals of `mu` and `c * mu` from the first table value to each of the `n` table
/// values, exact for the piecewise-linear transfer function: each interval between table
/// values is split at the control points inside it and integrated by Simpson's rule.
fn running_integrals(
    transfer: &TransferFunction,
    n: usize,
    value_at: impl Fn(usize) -> f64,
) -> (Vec<f64>, Vec<[f64; 3]>) {
    let at = |v: f64| {
        let (c, mu) = transfer.lookup(v as f32);
        let mu = f64::from(mu);
        (
            mu,
            [
                f64::from(c.x) * mu,
                f64::from(c.y) * mu,
                f64::from(c.z) * mu,
            ],
        )
    };
    let simpson = |a: f64, b: f64| {
        let (ma, ca) = at(a);
        let (mm, cm) = at(0.5 * (a + b));
        let (mb, cb) = at(b);
        let w = (b - a) / 6.0;
        (
            w * (ma + 4.0 * mm + mb),
            [0, 1, 2].map(|k| w * (ca[k] + 4.0 * cm[k] + cb[k])),
        )
    };
    let knots: Vec<f64> = transfer
        .points()
        .iter()
        .map(|p| f64::from(p.value))
        .collect();
    let mut mu_integral = vec![0.0; n];
    let mut cmu_integral = vec![[0.0; 3]; n];
    for i in 1..n {
        let (a, b) = (value_at(i - 1), value_at(i));
        let mut cuts: Vec<f64> = knots.iter().copied().filter(|&k| k > a && k < b).collect();
        cuts.insert(0, a);
        cuts.push(b);
        let (mut m, mut c) = (mu_integral[i - 1], cmu_integral[i - 1]);
        for w in cuts.windows(2) {
            let (dm, dc) = simpson(w[0], w[1]);
            m += dm;
            for k in 0..3 {
                c[k] += dc[k];
            }
        }
        mu_integral[i] = m;
        cmu_integral[i] = c;
    }
    (mu_integral, cmu_integral)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::ControlPoint;

    fn point(value: f32, color: Rgb, attenuation: f32) -> ControlPoint {
        ControlPoint {
            value,
            color,
            attenuation,
        }
    }

    /// A segment between equal values is the plain sample: `1 - exp(-mu * s)`.
    #[test]
    fn equal_ends_are_the_plain_sample() {
        let tf = TransferFunction::new(vec![
            point(0.0, Rgb::ONE, 0.0),
            point(1.0, Rgb::new(1.0, 0.5, 0.0), 4.0),
        ])
        .unwrap();
        let table = PreintegratedTable::new(&tf, 0.25, &TransferTable::new(&tf.rescale(0.25)));
        let v = 255.0 / 255.0;
        let (c, a) = table.lookup(v, v);
        assert!((a - (1.0 - (-4.0f32 * 0.25).exp())).abs() < 1e-6, "{a}");
        assert!(
            (c - Rgb::new(1.0, 0.5, 0.0)).abs().max_element() < 1e-6,
            "{c}"
        );
    }

    /// A spike between two samples' values: the plain samples at both ends see nothing, the
    /// segment sees the spike's integral, `tau = s * area / (s_b - s_f)`, from either side.
    #[test]
    fn a_spike_between_the_ends_shows() {
        let red = Rgb::new(1.0, 0.0, 0.0);
        let tf = TransferFunction::new(vec![
            point(0.0, red, 0.0),
            point(0.49, red, 0.0),
            point(0.5, red, 100.0),
            point(0.51, red, 0.0),
            point(1.0, red, 0.0),
        ])
        .unwrap();
        let table = PreintegratedTable::new(&tf, 0.1, &TransferTable::new(&tf.rescale(0.1)));
        // Area 100 * 0.01 = 1 over a value span of 0.8 (table values 0.1 and 0.9 are exact
        // entries: 0.1 * 255 is not, so take the nearest ones).
        let (f, b) = (51.0 / 255.0, 204.0 / 255.0);
        let want = 1.0 - (-0.1f64 * 1.0 / (b - f) as f64).exp();
        for (front, back) in [(f, b), (b, f)] {
            let (c, a) = table.lookup(front, back);
            assert!((f64::from(a) - want).abs() < 1e-4, "{a} vs {want}");
            assert!((c - red).abs().max_element() < 1e-5, "{c}");
        }
        assert_eq!(table.lookup(f, f).1, 0.0);
        assert_eq!(table.lookup(b, b).1, 0.0);
    }

    /// Segments whose values the plain table sees as transparent are transparent, in both
    /// lookups, and the packet lookup gives the single lookup's bits: the rule the skipping
    /// of empty space relies on, over many pairs of values near a sharp ramp.
    #[test]
    fn transparent_segments_stay_transparent() {
        let tf = TransferFunction::new(vec![
            point(0.0, Rgb::ONE, 0.0),
            point(0.281, Rgb::ONE, 0.0),
            point(0.3, Rgb::ONE, 40.0),
            point(0.32, Rgb::ONE, 0.0),
            point(1.0, Rgb::ONE, 0.0),
        ])
        .unwrap();
        let plain = TransferTable::new(&tf.rescale(0.5));
        let table = PreintegratedTable::new(&tf, 0.5, &plain);
        let mut rng = crate::math::Rng::new(3, 1);
        let (mut transparent, mut visible) = (0, 0);
        for _ in 0..2000 {
            let mut front = [0.0f32; 8];
            let mut back = [0.0f32; 8];
            for i in 0..8 {
                front[i] = 0.26 + 0.08 * rng.uniform();
                back[i] = 0.26 + 0.08 * rng.uniform();
            }
            let (c, a) = table.lookup_lanes(crate::simd::Portable, &plain, &front, &back);
            for i in 0..8 {
                let (f, b) = (front[i], back[i]);
                let (one_c, one_a) = table.lookup_visible(&plain, f, b);
                assert_eq!((one_a, one_c.x), (a[i], c[0][i]));
                if plain.is_transparent(f.min(b), f.max(b)) {
                    assert_eq!(a[i], 0.0, "{f} {b}");
                    transparent += 1;
                } else {
                    visible += usize::from(a[i] > 0.0);
                }
            }
        }
        assert!(
            transparent > 1000 && visible > 1000,
            "{transparent} {visible}"
        );
    }

    /// Non-finite values are no material, as in the plain table.
    #[test]
    fn non_finite_values_are_transparent() {
        let tf = TransferFunction::new(vec![point(0.0, Rgb::ONE, 1.0)]).unwrap();
        let table = PreintegratedTable::new(&tf, 1.0, &TransferTable::new(&tf.rescale(1.0)));
        assert_eq!(table.lookup(f32::NAN, 0.0).1, 0.0);
        assert_eq!(table.lookup(0.0, f32::INFINITY).1, 0.0);
        assert!(table.lookup(0.0, 0.0).1 > 0.0);
    }
}
