//! Layer 2: surface materials.

use crate::color::Rgb;

/// The reflection model of a surface; a closed set.
///
/// ```
/// use volray::color::Rgb;
/// use volray::material::{Material, SurfaceModel};
///
/// let glossy = Material {
///     model: SurfaceModel::Phong { specular: Rgb::splat(0.5), shininess: 40.0 },
///     ..Material::lambert(Rgb::new(0.8, 0.1, 0.1))
/// };
/// assert_ne!(glossy.model, SurfaceModel::Lambert);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SurfaceModel {
    /// Ideal diffuse reflection.
    Lambert,
    /// Diffuse plus a Phong specular lobe `specular * max(0, r . v)^shininess`.
    Phong {
        /// Specular colour.
        specular: Rgb,
        /// Phong exponent (> 0).
        shininess: f32,
    },
}

/// An opaque surface material.
///
/// ```
/// use volray::color::Rgb;
/// use volray::material::{Material, SurfaceModel};
///
/// let floor = Material::lambert(Rgb::new(0.5, 0.5, 0.45));
/// assert_eq!((floor.model, floor.reflect), (SurfaceModel::Lambert, 0.0));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Diffuse colour (linear RGB); also scales the scene's ambient light.
    pub diffuse: Rgb,
    /// Local reflection model.
    pub model: SurfaceModel,
    /// Mirror reflection weight in `[0, 1]`: the result is `(1 - reflect) * local + reflect * mirror`.
    pub reflect: f32,
}

impl Material {
    /// A grey Lambert material without reflection.
    #[must_use]
    pub fn lambert(diffuse: Rgb) -> Self {
        Material {
            diffuse,
            model: SurfaceModel::Lambert,
            reflect: 0.0,
        }
    }
}
