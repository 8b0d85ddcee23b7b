//! Transfer functions: data value -> colour and attenuation, and their per-step rescaling.

use crate::color::Rgb;

/// One control point of a transfer function.
///
/// ```
/// use volray::color::Rgb;
/// use volray::volume::{ControlPoint, TransferFunction};
///
/// // Bone: white, absorbing 40 per world unit from value 300 on.
/// let air = ControlPoint { value: 0.0, color: Rgb::ZERO, attenuation: 0.0 };
/// let bone = ControlPoint { value: 300.0, color: Rgb::ONE, attenuation: 40.0 };
/// let tf = TransferFunction::new(vec![air, bone]).unwrap();
/// assert_eq!(tf.lookup(1000.0), (Rgb::ONE, 40.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlPoint {
    /// Data value, in the data's own units.
    pub value: f32,
    /// Linear RGB colour.
    pub color: Rgb,
    /// Attenuation coefficient per world unit (>= 0, may exceed 1).
    pub attenuation: f32,
}

/// A white transfer function through `(value, attenuation)` points (tests of skipping and
/// occupancy, where only the opacity matters).
#[cfg(test)]
pub(crate) fn white_transfer(points: &[(f32, f32)]) -> TransferFunction {
    let points = points
        .iter()
        .map(|&(value, attenuation)| ControlPoint {
            value,
            color: Rgb::ONE,
            attenuation,
        })
        .collect();
    TransferFunction::new(points).unwrap()
}

/// A piecewise-linear transfer function over strictly increasing control points, clamped to the
/// first and last point outside their range.
///
/// ```
/// use volray::color::Rgb;
/// use volray::volume::{ControlPoint, TransferFunction};
///
/// let point = |value, attenuation| ControlPoint { value, color: Rgb::ONE, attenuation };
/// let tf = TransferFunction::new(vec![point(0.0, 0.0), point(100.0, 2.0)]).unwrap();
/// assert_eq!(tf.lookup(50.0).1, 1.0, "attenuation halfway");
/// assert!(TransferFunction::new(vec![point(1.0, 0.0), point(1.0, 1.0)]).is_err());
/// ```
///
/// ```
/// use volray::color::Rgb;
/// use volray::volume::{ControlPoint, TransferFunction};
///
/// let black = ControlPoint { value: 0.0, color: Rgb::ZERO, attenuation: 0.0 };
/// let white = ControlPoint { value: 100.0, color: Rgb::ONE, attenuation: 2.0 };
/// let tf = TransferFunction::new(vec![black, white]).unwrap();
/// let (color, attenuation) = tf.lookup(25.0);
/// assert_eq!((color, attenuation), (Rgb::splat(0.25), 0.5));
/// assert_eq!(tf.lookup(500.0).1, 2.0); // clamped past the last point
/// assert!(TransferFunction::new(vec![white, black]).is_err()); // values must increase
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TransferFunction {
    points: Vec<ControlPoint>,
}

/// Why a list of control points is not a transfer function; `index` is 0-based.
///
/// ```
/// use volray::color::Rgb;
/// use volray::volume::{ControlPoint, TransferError, TransferFunction};
///
/// let point = |value| ControlPoint { value, color: Rgb::ONE, attenuation: 1.0 };
/// let err = TransferFunction::new(vec![point(0.0), point(5.0), point(5.0)]).unwrap_err();
/// assert_eq!(err, TransferError::NotIncreasing { index: 2, value: 5.0, previous: 5.0 });
/// assert_eq!(TransferFunction::new(vec![]).unwrap_err(), TransferError::Empty);
/// ```
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransferError {
    /// No control points.
    #[error("a transfer function needs at least one control point")]
    Empty,
    /// A value is not larger than the one before.
    #[error("values must increase strictly: {value} after {previous}")]
    NotIncreasing {
        /// Offending point.
        index: usize,
        /// Its value.
        value: f32,
        /// The value before it.
        previous: f32,
    },
    /// A number is NaN/infinite, or an attenuation or colour is negative.
    #[error("{0}")]
    BadNumber(String, usize),
}

impl TransferError {
    /// The index of the offending control point, when there is one.
    #[must_use]
    pub fn index(&self) -> Option<usize> {
        match self {
            TransferError::Empty => None,
            TransferError::NotIncreasing { index, .. } | TransferError::BadNumber(_, index) => {
                Some(*index)
            }
        }
    }
}

/// The narrowest value range control points may span: the lookup table divides it into 4095
/// steps, each of which must be a normal single-precision number.
const MIN_SPAN: f64 = f32::MIN_POSITIVE as f64 * 4096.0;

impl TransferFunction {
    /// A transfer function over `points`, validated.
    pub fn new(points: Vec<ControlPoint>) -> Result<Self, TransferError> {
        if points.is_empty() {
            return Err(TransferError::Empty);
        }
        for (index, p) in points.iter().enumerate() {
            if !p.value.is_finite() || !p.color.is_finite() || !p.attenuation.is_finite() {
                return Err(TransferError::BadNumber(
                    "numbers must be finite".into(),
                    index,
                ));
            }
            if p.attenuation < 0.0 || p.color.min_element() < 0.0 {
                return Err(TransferError::BadNumber(
                    "colour and attenuation must not be negative".into(),
                    index,
                ));
            }
            if index > 0 && p.value <= points[index - 1].value {
                return Err(TransferError::NotIncreasing {
                    index,
                    value: p.value,
                    previous: points[index - 1].value,
                });
            }
        }
        let span = f64::from(points[points.len() - 1].value) - f64::from(points[0].value);
        if points.len() > 1 && span < MIN_SPAN {
            return Err(TransferError::BadNumber(
                format!(
                    "the values span {span:e}, too narrow for single precision \
                     (at least {MIN_SPAN:e}; rescale the data)"
                ),
                points.len() - 1,
            ));
        }
        Ok(TransferFunction { points })
    }

    /// The control points.
    #[must_use]
    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }

    /// Colour and attenuation at `value`.
    #[must_use]
    pub fn lookup(&self, value: f32) -> (Rgb, f32) {
        let (i, f) = segment(self.points.len(), |k| self.points[k].value, value);
        let (a, b) = (
            &self.points[i],
            &self.points[(i + 1).min(self.points.len() - 1)],
        );
        (
            a.color.lerp(b.color, f),
            a.attenuation + (b.attenuation - a.attenuation) * f,
        )
    }

    /// The open range of values outside which the attenuation is zero: from the last
    /// transparent point before the first absorbing one to the first transparent point after
    /// the last absorbing one (infinite where an end point absorbs, the function being
    /// clamped). `None` when no point absorbs: the function is transparent everywhere.
    ///
    /// ```
    /// use volray::color::Rgb;
    /// use volray::volume::{ControlPoint, TransferFunction};
    ///
    /// let point = |value, attenuation| ControlPoint { value, color: Rgb::ONE, attenuation };
    /// let bone = TransferFunction::new(vec![point(0.0, 0.0), point(300.0, 0.0), point(900.0, 8.0)]).unwrap();
    /// assert_eq!(bone.visible_range(), Some((300.0, f32::INFINITY)));
    /// assert_eq!(TransferFunction::new(vec![point(0.0, 0.0)]).unwrap().visible_range(), None);
    /// ```
    #[must_use]
    pub fn visible_range(&self) -> Option<(f32, f32)> {
        let points = &self.points;
        let first = points.iter().position(|p| p.attenuation > 0.0)?;
        let last = points.iter().rposition(|p| p.attenuation > 0.0)?;
        let lo = first
            .checked_sub(1)
            .map_or(f32::NEG_INFINITY, |i| points[i].value);
        let hi = points.get(last + 1).map_or(f32::INFINITY, |p| p.value);
        Some((lo, hi))
    }

    /// The largest attenuation for any value in `[lo, hi]`: attenuation is piecewise linear, so
    /// it is at an end or at a control point inside. Scaled by `density_scale` this is the
    /// local majorant of `sigma_t` that delta and ratio tracking need.
    #[must_use]
    pub fn max_attenuation(&self, lo: f32, hi: f32) -> f32 {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return 0.0; // an empty range (or NaN ends) holds no value
        }
        let ends = self.lookup(lo).1.max(self.lookup(hi).1);
        self.points
            .iter()
            .filter(|p| lo < p.value && p.value < hi)
            .map(|p| p.attenuation)
            .fold(ends, f32::max)
    }

    /// The per-step form for a march with opacity `alpha = 1 - exp(-attenuation * scale)`, where
    /// `scale = density_scale * world_step`.
    #[must_use]
    pub(crate) fn rescale(&self, scale: f32) -> RescaledTransfer {
        RescaledTransfer {
            values: self.points.iter().map(|p| p.value).collect(),
            colors: self.points.iter().map(|p| p.color).collect(),
            alphas: self
                .points
                .iter()
                .map(|p| 1.0 - (-p.attenuation * scale).exp())
                .collect(),
        }
    }
}

/// The segment `[i, i + 1]` holding `value` and the offset in it, by binary search over `n`
/// increasing values; clamps to the ends (offset 0 at the first point, 1 past the last).
#[inline]
fn segment(n: usize, value_at: impl Fn(usize) -> f32, value: f32) -> (usize, f32) {
    if n == 1 || value <= value_at(0) {
        return (0, 0.0);
    }
    if value >= value_at(n - 1) {
        return (n - 1, 0.0);
    }
    // Largest i with value_at(i) <= value; value_at(0) <= value < value_at(n - 1).
    let (mut lo, mut hi) = (0, n - 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if value_at(mid) <= value {
            lo = mid
        } else {
            hi = mid
        }
    }
    let (a, b) = (value_at(lo), value_at(lo + 1));
    if (b - a).is_finite() {
        return (lo, (value - a) / (b - a));
    }
    // Neighbours at -2e38 and 2e38 are 4e38 apart, beyond f32: divide in f64.
    let f = (f64::from(value) - f64::from(a)) / (f64::from(b) - f64::from(a));
    (lo, f as f32)
}

/// A transfer function rescaled for one marching step: per-control-point opacity
/// `alpha_i = 1 - exp(-attenuation_i * density_scale * world_step)`, computed once per volume.
///
/// Between control points colour and alpha are interpolated linearly. For small `alpha` this is
/// the same as interpolating attenuation; for large steps it is the classic rescaled colormap.
#[derive(Clone, Debug, PartialEq)]
pub struct RescaledTransfer {
    values: Vec<f32>,
    colors: Vec<Rgb>,
    alphas: Vec<f32>,
}

impl RescaledTransfer {
    /// Colour and per-step opacity at `value`; none (transparent) at a NaN or infinite value,
    /// as the fast path's table gives.
    #[must_use]
    #[inline]
    pub fn lookup(&self, value: f32) -> (Rgb, f32) {
        if !value.is_finite() {
            return (Rgb::ZERO, 0.0);
        }
        let n = self.values.len();
        let (i, f) = segment(n, |k| self.values[k], value);
        let j = (i + 1).min(n - 1);
        (
            self.colors[i].lerp(self.colors[j], f),
            self.alphas[i] + (self.alphas[j] - self.alphas[i]) * f,
        )
    }
}

impl RescaledTransfer {
    /// The first and last control point values.
    #[must_use]
    pub fn value_range(&self) -> (f32, f32) {
        (self.values[0], self.values[self.values.len() - 1])
    }

    /// The largest per-step opacity for any value in `[lo, hi]`. Opacity is piecewise linear,
    /// so the maximum is at an end or at a control point inside: the query that turns a value
    /// range into "can this region be seen?" for empty-space skipping.
    #[must_use]
    pub fn max_alpha(&self, lo: f32, hi: f32) -> f32 {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return 0.0; // an empty range (or NaN ends) holds no value
        }
        let ends = self.lookup(lo).1.max(self.lookup(hi).1);
        self.values
            .iter()
            .zip(&self.alphas)
            .filter(|(v, _)| lo < **v && **v < hi)
            .map(|(_, a)| *a)
            .fold(ends, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf() -> TransferFunction {
        TransferFunction::new(vec![
            ControlPoint {
                value: 0.0,
                color: Rgb::new(0.0, 0.0, 0.0),
                attenuation: 0.0,
            },
            ControlPoint {
                value: 10.0,
                color: Rgb::new(1.0, 0.5, 0.0),
                attenuation: 4.0,
            },
            ControlPoint {
                value: 30.0,
                color: Rgb::new(1.0, 1.0, 1.0),
                attenuation: 2.0,
            },
        ])
        .unwrap()
    }

    #[test]
    fn spans_beyond_single_precision_still_interpolate_and_too_narrow_ones_are_refused() {
        let point = |value: f32, a: f32| ControlPoint {
            value,
            color: Rgb::ONE,
            attenuation: a,
        };
        let wide = TransferFunction::new(vec![point(-2e38, 0.0), point(2e38, 8.0)]).unwrap();
        assert_eq!(wide.lookup(0.0).1, 4.0);
        let rescaled = wide.rescale(1.0);
        let (_, alpha) = crate::volume::TransferTable::new(&rescaled).lookup(0.0);
        let expected = rescaled.lookup(0.0).1;
        assert!((expected - 0.5 * (1.0 - (-8.0f32).exp())).abs() < 1e-6);
        assert!((alpha - expected).abs() < 1e-3, "{alpha} vs {expected}");
        let e = TransferFunction::new(vec![point(0.0, 0.0), point(1e-45, 1.0)]).unwrap_err();
        assert!(
            e.to_string().contains("too narrow for single precision"),
            "{e}"
        );
        assert!(TransferFunction::new(vec![point(0.0, 0.0), point(1e-30, 1.0)]).is_ok());
    }

    #[test]
    fn lookup_at_between_and_outside_control_points() {
        let tf = tf();
        assert_eq!(tf.lookup(10.0), (Rgb::new(1.0, 0.5, 0.0), 4.0));
        assert_eq!(tf.lookup(30.0), (Rgb::ONE, 2.0));
        let (c, a) = tf.lookup(5.0);
        assert!((c - Rgb::new(0.5, 0.25, 0.0)).length() < 1e-6 && (a - 2.0).abs() < 1e-6);
        let (c, a) = tf.lookup(20.0);
        assert!((c - Rgb::new(1.0, 0.75, 0.5)).length() < 1e-6 && (a - 3.0).abs() < 1e-6);
        assert_eq!(tf.lookup(-5.0), (Rgb::ZERO, 0.0));
        assert_eq!(tf.lookup(100.0), (Rgb::ONE, 2.0));
    }

    #[test]
    fn rescale_gives_per_step_opacity() {
        let r = tf().rescale(0.1);
        let (_, a) = r.lookup(10.0);
        assert!((a - (1.0 - (-0.4f32).exp())).abs() < 1e-6);
        assert_eq!(r.lookup(-1.0).1, 0.0);
    }

    #[test]
    fn max_alpha_over_value_ranges() {
        let r = tf().rescale(0.1);
        let a10 = r.lookup(10.0).1;
        assert_eq!(r.max_alpha(-5.0, 0.0), 0.0);
        assert_eq!(r.max_alpha(2.0, 25.0), a10);
        assert_eq!(r.max_alpha(12.0, 40.0), r.lookup(12.0).1);
        let zero_gap = TransferFunction::new(vec![
            ControlPoint {
                value: 0.0,
                color: Rgb::ONE,
                attenuation: 1.0,
            },
            ControlPoint {
                value: 1.0,
                color: Rgb::ONE,
                attenuation: 0.0,
            },
            ControlPoint {
                value: 2.0,
                color: Rgb::ONE,
                attenuation: 0.0,
            },
            ControlPoint {
                value: 3.0,
                color: Rgb::ONE,
                attenuation: 1.0,
            },
        ])
        .unwrap()
        .rescale(1.0);
        assert_eq!(zero_gap.max_alpha(1.0, 2.0), 0.0);
        assert!(zero_gap.max_alpha(0.9, 2.0) > 0.0);
    }

    #[test]
    fn single_point_is_constant() {
        let tf = TransferFunction::new(vec![ControlPoint {
            value: 1.0,
            color: Rgb::ONE,
            attenuation: 3.0,
        }])
        .unwrap();
        assert_eq!(tf.lookup(-10.0), (Rgb::ONE, 3.0));
        assert_eq!(tf.lookup(10.0), (Rgb::ONE, 3.0));
    }

    #[test]
    fn unsorted_or_bad_points_are_refused() {
        let p = |value, attenuation| ControlPoint {
            value,
            color: Rgb::ONE,
            attenuation,
        };
        assert_eq!(TransferFunction::new(vec![]), Err(TransferError::Empty));
        let e = TransferFunction::new(vec![p(0.0, 1.0), p(2.0, 1.0), p(2.0, 1.0)]).unwrap_err();
        assert_eq!(e.index(), Some(2));
        assert_eq!(
            TransferFunction::new(vec![p(0.0, -1.0)])
                .unwrap_err()
                .index(),
            Some(0)
        );
        assert!(TransferFunction::new(vec![p(f32::NAN, 1.0)]).is_err());
    }
}
