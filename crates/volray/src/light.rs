//! Layer 2: light sources.

use crate::color::Rgb;
use crate::math::Vec3;

/// A light source of the runtime scene; a closed set. A scene file's `headlight` becomes a
/// [`Light::Point`] at the camera eye when the scene is built.
///
/// Lights have no distance falloff: `color` is the irradiance a surface facing the light
/// receives, as in the classic ray-casting renderers this one follows.
///
/// ```
/// use volray::color::Rgb;
/// use volray::light::Light;
/// use volray::math::Vec3;
///
/// let lamp = Light::Point { position: Vec3::new(0.0, 0.0, 2.0), color: Rgb::ONE };
/// let seen = lamp.sample(Vec3::ZERO).unwrap();
/// assert_eq!((seen.wi, seen.distance), (Vec3::Z, 2.0));
/// let sun = Light::Directional { direction: -Vec3::Z, color: Rgb::ONE };
/// assert_eq!(sun.sample(Vec3::ZERO).unwrap().wi, Vec3::Z);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Light {
    /// A point light.
    Point {
        /// World position.
        position: Vec3,
        /// Colour and intensity.
        color: Rgb,
    },
    /// A light at infinity.
    Directional {
        /// Unit direction the light travels in (from the light towards the scene).
        direction: Vec3,
        /// Colour and intensity.
        color: Rgb,
    },
}

/// What a point in the scene sees of a light.
///
/// ```
/// use volray::color::Rgb;
/// use volray::light::Light;
/// use volray::math::Vec3;
///
/// let sun = Light::Directional { direction: -Vec3::Z, color: Rgb::splat(3.0) };
/// let seen = sun.sample(Vec3::ONE).unwrap();
/// assert_eq!((seen.wi, seen.color), (Vec3::Z, Rgb::splat(3.0)));
/// assert!(seen.distance.is_infinite());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// Unit direction from the point towards the light.
    pub wi: Vec3,
    /// Distance to the light (infinite for a directional light).
    pub distance: f32,
    /// Incident colour.
    pub color: Rgb,
}

impl Light {
    /// The light as seen from `p`; `None` when `p` is at the light's position.
    #[must_use]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        match *self {
            Light::Point { position, color } => {
                let to_light = position - p;
                let distance = to_light.length();
                let wi = to_light.try_normalize()?;
                Some(LightSample {
                    wi,
                    distance,
                    color,
                })
            }
            Light::Directional { direction, color } => Some(LightSample {
                wi: -direction,
                distance: f32::INFINITY,
                color,
            }),
        }
    }
}
