//! Layer 3: the runtime world. Built by `io` from a scene file, or directly in code; no parsing.

use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::geometry::{Hit, Shape};
use crate::light::Light;
use crate::material::Material;
use crate::math::{Interval, Ray};
use crate::volume::Volume;

/// An opaque surface: a shape and the index of its material in [`Scene::materials`].
#[derive(Clone, Copy, Debug)]
pub struct Object {
    /// Geometry.
    pub shape: Shape,
    /// Index into the scene's materials.
    pub material: usize,
}

/// Everything a render needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The camera (its aspect ratio is reset to the image's when rendering).
    pub camera: Camera,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Colour of rays that hit nothing.
    pub background: Rgb,
    /// Ambient light on surfaces (times their diffuse colour).
    pub ambient: Rgb,
    /// Light sources.
    pub lights: Vec<Light>,
    /// Surface materials.
    pub materials: Vec<Material>,
    /// Opaque surfaces.
    pub objects: Vec<Object>,
    /// Sampled volumes; their boxes do not overlap.
    pub volumes: Vec<Volume>,
    /// Maximum number of mirror bounces.
    pub max_depth: u32,
}

impl Scene {
    /// Checks the invariants the integrator relies on: material indices in range and volume
    /// boxes that do not overlap (touching faces are fine). Errors name the offending items.
    pub fn validate(&self) -> Result<()> {
        for (i, o) in self.objects.iter().enumerate() {
            if o.material >= self.materials.len() {
                return Err(Error::Invalid(format!(
                    "object {i} uses material {} of {}",
                    o.material,
                    self.materials.len()
                )));
            }
        }
        for (i, a) in self.volumes.iter().enumerate() {
            for (j, b) in self.volumes.iter().enumerate().skip(i + 1) {
                if a.bounds().overlaps(&b.bounds()) {
                    return Err(Error::Invalid(format!(
                        "volume {i} and volume {j} overlap; overlapping volume boxes are not supported yet"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The nearest surface hit in `range` and the material there.
    #[must_use]
    pub fn intersect_surfaces(&self, ray: &Ray, range: Interval) -> Option<(Hit, &Material)> {
        let mut nearest: Option<(Hit, usize)> = None;
        let mut range = range;
        for o in &self.objects {
            if let Some(hit) = o.shape.intersect(ray, range) {
                range.max = hit.t;
                nearest = Some((hit, o.material));
            }
        }
        nearest.map(|(hit, m)| (hit, &self.materials[m]))
    }
}
