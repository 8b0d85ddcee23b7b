//! Lighting of one volume sample from its gradient.

use crate::color::Rgb;
use crate::light::Light;
use crate::math::Vec3;
use crate::volume::{Volume, VolumeShading};

/// The lit colour of a sample of transfer-function colour `c` and data gradient `gradient` at
/// `p`, seen along `ray_dir`. Two-sided: the normal is the normalized gradient turned towards the
/// viewer; a zero gradient falls back to facing the viewer. No shadows.
#[must_use]
pub fn shade_sample(volume: &Volume, c: Rgb, gradient: Vec3, p: Vec3, ray_dir: Vec3, lights: &[Light]) -> Rgb {
    let to_viewer = -ray_dir;
    let n = gradient.try_normalize().unwrap_or(to_viewer);
    let n = if n.dot(to_viewer) < 0.0 { -n } else { n };
    let k = &volume.phong;
    let mut diffuse = Rgb::ZERO;
    let mut specular = Rgb::ZERO;
    for light in lights {
        let Some(ls) = light.sample(p) else { continue };
        let n_dot_l = n.dot(ls.wi);
        if n_dot_l <= 0.0 {
            continue;
        }
        diffuse += ls.color * n_dot_l;
        if volume.shading == VolumeShading::Phong && k.specular > 0.0 {
            let r = 2.0 * n_dot_l * n - ls.wi;
            let r_dot_v = r.dot(to_viewer);
            if r_dot_v > 0.0 {
                specular += ls.color * r_dot_v.powf(k.shininess);
            }
        }
    }
    c * (k.ambient + k.diffuse * diffuse) + k.specular * specular
}
