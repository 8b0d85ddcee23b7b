//! Layer 2: light arriving from infinitely far away in every direction, seen by path-traced
//! rays that leave the scene.

use crate::color::Rgb;
use crate::math::Vec3;

/// The radiance arriving from each direction; a closed set.
///
/// ```
/// use volray::color::Rgb;
/// use volray::environment::Environment;
/// use volray::math::Vec3;
///
/// let sky = Environment::Sky {
///     zenith: Rgb::new(0.2, 0.4, 1.0),
///     horizon: Rgb::ONE,
///     ground: Rgb::splat(0.1),
///     up: Vec3::Z,
/// };
/// assert_eq!(sky.radiance(Vec3::Z), Rgb::new(0.2, 0.4, 1.0));
/// assert_eq!(sky.radiance(Vec3::X), Rgb::ONE);
/// assert_eq!(Environment::Constant(Rgb::ONE).radiance(-Vec3::Y), Rgb::ONE);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Environment {
    /// The same radiance from every direction (a "furnace" when white).
    Constant(Rgb),
    /// A simple sky: `horizon` blended linearly to `zenith` above the horizon and to `ground`
    /// below it, by the cosine of the direction with `up`.
    Sky {
        /// Radiance straight up.
        zenith: Rgb,
        /// Radiance along the horizon.
        horizon: Rgb,
        /// Radiance straight down.
        ground: Rgb,
        /// Unit up direction.
        up: Vec3,
    },
}

impl Environment {
    /// Radiance arriving along `-dir`, i.e. seen by a ray travelling in unit direction `dir`.
    #[must_use]
    pub fn radiance(&self, dir: Vec3) -> Rgb {
        match *self {
            Environment::Constant(c) => c,
            Environment::Sky {
                zenith,
                horizon,
                ground,
                up,
            } => {
                let c = dir.dot(up).clamp(-1.0, 1.0);
                if c >= 0.0 {
                    horizon.lerp(zenith, c)
                } else {
                    horizon.lerp(ground, -c)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sky_blends_from_horizon() {
        let sky = Environment::Sky {
            zenith: Rgb::new(0.2, 0.4, 1.0),
            horizon: Rgb::ONE,
            ground: Rgb::ZERO,
            up: Vec3::Z,
        };
        assert_eq!(sky.radiance(Vec3::Z), Rgb::new(0.2, 0.4, 1.0));
        assert_eq!(sky.radiance(Vec3::X), Rgb::ONE);
        assert_eq!(sky.radiance(-Vec3::Z), Rgb::ZERO);
        assert_eq!(Environment::Constant(Rgb::ONE).radiance(Vec3::Y), Rgb::ONE);
    }
}
