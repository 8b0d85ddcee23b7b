//! The gradient opacity curve (what VTK and 3D Slicer call the gradient opacity function): a
//! factor in `[0, 1]` of the gradient magnitude that multiplies each sample's opacity, so flat
//! regions fade and boundaries stay.

use crate::error::{Error, Result};

/// A piecewise-linear factor of the gradient magnitude `|g|` (data units per world unit),
/// clamped beyond its first and last points. A sample's per-step opacity is multiplied by it
/// (VTK's rule: the scalar opacity times the gradient opacity).
///
/// ```
/// use volray::volume::GradientOpacity;
///
/// let curve = GradientOpacity::new(vec![(0.0, 0.0), (10.0, 1.0)])?;
/// assert_eq!(curve.at(5.0), 0.5);
/// assert_eq!(curve.at(50.0), 1.0);
/// assert!(GradientOpacity::new(vec![(1.0, 0.5), (1.0, 0.6)]).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GradientOpacity {
    points: Vec<(f32, f32)>,
}

impl GradientOpacity {
    /// The curve through `points` (`[g, f]`); errors unless there is at least one, each `g`
    /// is finite and `>= 0` and above the one before, and each `f` is in `[0, 1]` (a factor
    /// above 1 would make transparent-looking space visible and break empty-space skipping).
    pub fn new(points: Vec<(f32, f32)>) -> Result<Self> {
        if points.is_empty() {
            return Err(Error::Invalid(
                "a gradient opacity curve needs at least one [gradient, factor] point".into(),
            ));
        }
        for (i, &(g, f)) in points.iter().enumerate() {
            if !(g.is_finite() && g >= 0.0) {
                return Err(Error::Invalid(format!(
                    "point {i}: the gradient magnitude must be a number >= 0, got {g}"
                )));
            }
            if !(0.0..=1.0).contains(&f) {
                return Err(Error::Invalid(format!(
                    "point {i}: the factor must be in [0, 1], got {f}"
                )));
            }
            if i > 0 && g <= points[i - 1].0 {
                return Err(Error::Invalid(format!(
                    "point {i}: gradient magnitudes must increase, got {g} after {}",
                    points[i - 1].0
                )));
            }
        }
        Ok(GradientOpacity { points })
    }

    /// The points.
    #[must_use]
    pub fn points(&self) -> &[(f32, f32)] {
        &self.points
    }

    /// The factor at gradient magnitude `g` (the first point's below it, the last's above,
    /// linear between; 0 at a NaN magnitude).
    #[must_use]
    pub fn at(&self, g: f32) -> f32 {
        if g.is_nan() {
            return 0.0;
        }
        let p = &self.points;
        let i = p.partition_point(|&(x, _)| x <= g);
        if i == 0 {
            return p[0].1;
        }
        if i == p.len() {
            return p[p.len() - 1].1;
        }
        let ((g0, f0), (g1, f1)) = (p[i - 1], p[i]);
        f0 + (f1 - f0) * (g - g0) / (g1 - g0)
    }
}
