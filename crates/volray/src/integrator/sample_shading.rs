//! Lighting of one volume sample from its gradient.

use crate::color::Rgb;
use crate::light::Light;
use crate::math::Vec3;
use crate::volume::{Volume, VolumeShading};

/// The lit colour of a sample of transfer-function colour `c` and data gradient `gradient` at
/// `p`, seen along `ray_dir`. Two-sided: the normal is the normalized gradient turned towards the
/// viewer; a zero gradient falls back to facing the viewer. No shadows.
#[must_use]
pub fn shade_sample(
    volume: &Volume,
    c: Rgb,
    gradient: Vec3,
    p: Vec3,
    ray_dir: Vec3,
    lights: &[Light],
) -> Rgb {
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
                specular += ls.color * shininess_power(r_dot_v, k.shininess);
            }
        }
    }
    c * (k.ambient + k.diffuse * diffuse) + k.specular * specular
}

/// `x^exponent` for `x` in `(0, 1]`: repeated multiplication for whole exponents up to 256
/// (the usual case, several times cheaper than `powf`), `powf` otherwise.
#[must_use]
#[inline]
pub fn shininess_power(x: f32, exponent: f32) -> f32 {
    if exponent.fract() == 0.0 && (0.0..=256.0).contains(&exponent) { x.powi(exponent as i32) } else { x.powf(exponent) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Aabb;
    use crate::volume::{
        ControlPoint, Grid, Lattice, PhongParams, StepSize, TransferFunction, VoxelData,
    };

    fn volume(shading: VolumeShading) -> Volume {
        let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
        let data = VoxelData::U8(Grid::new([2, 2, 2], vec![0; 8]).unwrap());
        let tf = TransferFunction::new(vec![ControlPoint {
            value: 0.0,
            color: Rgb::ONE,
            attenuation: 1.0,
        }])
        .unwrap();
        let mut v = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0);
        v.shading = shading;
        v.phong = PhongParams {
            ambient: 0.1,
            diffuse: 0.6,
            specular: 0.3,
            shininess: 10.0,
        };
        v
    }

    #[test]
    fn phong_terms_for_a_light_behind_the_viewer() {
        let light = [Light::Directional {
            direction: -Vec3::Z,
            color: Rgb::ONE,
        }];
        let c = Rgb::new(0.5, 0.25, 1.0);
        // Viewer looks down -z at a gradient along -z: two-sided lighting flips it to +z.
        let phong = shade_sample(
            &volume(VolumeShading::Phong),
            c,
            -Vec3::Z,
            Vec3::ZERO,
            -Vec3::Z,
            &light,
        );
        assert!(
            (phong - (c * 0.7 + Rgb::splat(0.3))).length() < 1e-6,
            "{phong}"
        );
        let lambert = shade_sample(
            &volume(VolumeShading::Lambert),
            c,
            Vec3::Z,
            Vec3::ZERO,
            -Vec3::Z,
            &light,
        );
        assert!((lambert - c * 0.7).length() < 1e-6);
        // A light at 60 degrees: diffuse cos = 0.5.
        let oblique = [Light::Directional {
            direction: -Vec3::new(3f32.sqrt() / 2.0, 0.0, 0.5),
            color: Rgb::ONE,
        }];
        let lambert = shade_sample(
            &volume(VolumeShading::Lambert),
            c,
            Vec3::Z,
            Vec3::ZERO,
            -Vec3::Z,
            &oblique,
        );
        assert!((lambert - c * (0.1 + 0.6 * 0.5)).length() < 1e-5);
    }

    #[test]
    fn zero_gradient_faces_the_viewer() {
        let light = [Light::Directional {
            direction: -Vec3::Z,
            color: Rgb::ONE,
        }];
        let s = shade_sample(
            &volume(VolumeShading::Lambert),
            Rgb::ONE,
            Vec3::ZERO,
            Vec3::ZERO,
            -Vec3::Z,
            &light,
        );
        assert!((s - Rgb::splat(0.7)).length() < 1e-6);
    }
}
