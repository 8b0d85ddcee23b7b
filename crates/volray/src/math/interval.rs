/// A closed range `[min, max]` of ray parameters. Empty when `min > max`.
///
/// ```
/// use volray::math::Interval;
///
/// let inside = Interval::new(1.0, 3.0);
/// assert!(inside.contains(1.0) && !inside.surrounds(1.0)); // ends are in, not strictly
/// assert_eq!(inside.intersect(Interval::new(2.0, 9.0)), Interval::new(2.0, 3.0));
/// assert!(inside.intersect(Interval::new(4.0, 5.0)).is_empty());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower end.
    pub min: f32,
    /// Upper end.
    pub max: f32,
}

impl Interval {
    /// The interval that contains nothing.
    pub const EMPTY: Interval = Interval {
        min: f32::INFINITY,
        max: f32::NEG_INFINITY,
    };
    /// The interval of all non-negative parameters.
    pub const POSITIVE: Interval = Interval {
        min: 0.0,
        max: f32::INFINITY,
    };

    /// `[min, max]`.
    #[must_use]
    pub const fn new(min: f32, max: f32) -> Self {
        Interval { min, max }
    }

    /// True when no parameter lies in the interval.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        // NaN ends make the interval empty too.
        self.min.is_nan() || self.max.is_nan() || self.min > self.max
    }

    /// `max - min`, or 0 for an empty interval.
    #[must_use]
    pub fn length(&self) -> f32 {
        if self.is_empty() {
            0.0
        } else {
            self.max - self.min
        }
    }

    /// `min <= t <= max`.
    #[must_use]
    pub fn contains(&self, t: f32) -> bool {
        self.min <= t && t <= self.max
    }

    /// `min < t < max`: used for hit tests so a hit exactly at an end is not counted twice.
    #[must_use]
    pub fn surrounds(&self, t: f32) -> bool {
        self.min < t && t < self.max
    }

    /// The common part of two intervals (possibly empty).
    #[must_use]
    pub fn intersect(&self, other: Interval) -> Interval {
        Interval {
            min: self.min.max(other.min),
            max: self.max.min(other.max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_and_intersection() {
        assert!(Interval::EMPTY.is_empty());
        let a = Interval::new(0.0, 2.0);
        let b = Interval::new(1.0, 3.0);
        assert_eq!(a.intersect(b), Interval::new(1.0, 2.0));
        assert!(a.intersect(Interval::new(2.5, 3.0)).is_empty());
        assert!(a.contains(2.0) && !a.surrounds(2.0));
        assert_eq!(Interval::new(3.0, 1.0).length(), 0.0);
    }
}
