//! The scene's lights as the samples of one camera ray see them (a headlight becomes a light
//! along the ray), for the packet marcher.

use crate::color::Rgb;
use crate::light::Light;
use crate::math::Ray;

/// The scene's lights as the samples of one ray see them. A point light at the ray's origin
/// (a headlight, for camera rays) lights every sample at `t > 0` from straight back along the
/// ray: `normalize(o - (o + t d)) = -d`, which is what a directional light travelling along
/// `d` gives, without a normalization per sample (and, when no point light is left and nothing
/// is shadowed, without the sample positions). Order and count stay the scene's.
pub(super) struct RayLights {
    lights: [Light; RayLights::MAX],
    len: usize,
}

impl RayLights {
    /// Scenes with more lights keep theirs as they are.
    const MAX: usize = 8;

    /// The rewritten lights for `ray`'s samples from `t0` on, or `None` when no light changes
    /// (or there are too many to copy).
    pub(super) fn new(lights: &[Light], ray: &Ray, t0: f32) -> Option<Self> {
        let at_origin =
            |l: &Light| matches!(*l, Light::Point { position, .. } if position == ray.origin);
        if t0 <= 0.0 || lights.len() > Self::MAX || !lights.iter().any(at_origin) {
            return None;
        }
        let mut out = RayLights {
            lights: [Light::Directional {
                direction: ray.dir,
                color: Rgb::ZERO,
            }; Self::MAX],
            len: lights.len(),
        };
        for (o, l) in out.lights.iter_mut().zip(lights) {
            *o = match *l {
                Light::Point { color, .. } if at_origin(l) => Light::Directional {
                    direction: ray.dir,
                    color,
                },
                other => other,
            };
        }
        Some(out)
    }

    pub(super) fn as_slice(&self) -> &[Light] {
        &self.lights[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn a_light_at_the_ray_origin_lights_the_ray_from_behind() {
        let ray = Ray::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.3, -0.4, 1.0));
        let color = Rgb::new(0.9, 0.8, 0.7);
        let head = Light::Point {
            position: ray.origin,
            color,
        };
        let other = Light::Point {
            position: Vec3::new(5.0, 0.0, 0.0),
            color,
        };
        let sun = Light::Directional {
            direction: Vec3::NEG_Z,
            color,
        };
        let along = RayLights::new(&[sun, head, other], &ray, 0.5).unwrap();
        let lights = along.as_slice();
        // Same order and count; only the light at the origin changes.
        assert_eq!(lights.len(), 3);
        assert_eq!((lights[0], lights[2]), (sun, other));
        assert_eq!(
            lights[1],
            Light::Directional {
                direction: ray.dir,
                color
            }
        );
        // What each sample sees is the same direction and colour.
        for t in [0.5f32, 3.0, 40.0] {
            let (a, b) = (
                head.sample(ray.at(t)).unwrap(),
                lights[1].sample(ray.at(t)).unwrap(),
            );
            assert!((a.wi - b.wi).length() < 1e-5, "t = {t}");
            assert_eq!(a.color, b.color);
        }
        // Nothing to rewrite, or samples that may sit at the light itself: the lights as given.
        assert!(RayLights::new(&[sun, other], &ray, 0.5).is_none());
        assert!(RayLights::new(&[head], &ray, 0.0).is_none());
    }
}
