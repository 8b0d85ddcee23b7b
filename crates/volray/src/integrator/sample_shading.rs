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

/// [`shade_sample`] for a packet of samples in structure-of-arrays form: colours `c`, gradients
/// `g` and positions `p` (x, y, z arrays). The same formulas lane by lane, written as loops over
/// lanes so they become vector code; the Phong power uses repeated squaring for whole exponents.
#[must_use]
#[inline(always)]
pub fn shade_packet<const L: usize>(
    volume: &Volume,
    c: [[f32; L]; 3],
    g: [[f32; L]; 3],
    p: [[f32; L]; 3],
    ray_dir: Vec3,
    lights: &[Light],
) -> [[f32; L]; 3] {
    let k = &volume.phong;
    let v = -ray_dir;
    // Normal: normalized gradient facing the viewer; zero gradient faces the viewer.
    let mut n = [[0.0f32; L]; 3];
    for i in 0..L {
        let len2 = g[0][i] * g[0][i] + g[1][i] * g[1][i] + g[2][i] * g[2][i];
        let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 0.0 };
        let (mut nx, mut ny, mut nz) = if len2 > 0.0 {
            (g[0][i] * inv, g[1][i] * inv, g[2][i] * inv)
        } else {
            (v.x, v.y, v.z)
        };
        if nx * v.x + ny * v.y + nz * v.z < 0.0 {
            (nx, ny, nz) = (-nx, -ny, -nz);
        }
        (n[0][i], n[1][i], n[2][i]) = (nx, ny, nz);
    }
    let mut diffuse = [[0.0f32; L]; 3];
    let mut specular = [[0.0f32; L]; 3];
    let phong = volume.shading == VolumeShading::Phong && k.specular > 0.0;
    for light in lights {
        let mut wi = [[0.0f32; L]; 3];
        let color = match *light {
            Light::Point { position, color } => {
                for i in 0..L {
                    let d = [
                        position.x - p[0][i],
                        position.y - p[1][i],
                        position.z - p[2][i],
                    ];
                    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    // A sample at the light itself gets no light, as in `Light::sample`.
                    let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 0.0 };
                    for a in 0..3 {
                        wi[a][i] = d[a] * inv;
                    }
                }
                color
            }
            Light::Directional { direction, color } => {
                for i in 0..L {
                    (wi[0][i], wi[1][i], wi[2][i]) = (-direction.x, -direction.y, -direction.z);
                }
                color
            }
        };
        let mut n_dot_l = [0.0f32; L];
        for i in 0..L {
            n_dot_l[i] = (n[0][i] * wi[0][i] + n[1][i] * wi[1][i] + n[2][i] * wi[2][i]).max(0.0);
        }
        for i in 0..L {
            diffuse[0][i] += color.x * n_dot_l[i];
            diffuse[1][i] += color.y * n_dot_l[i];
            diffuse[2][i] += color.z * n_dot_l[i];
        }
        if phong {
            let mut r_dot_v = [0.0f32; L];
            for i in 0..L {
                let r = [
                    2.0 * n_dot_l[i] * n[0][i] - wi[0][i],
                    2.0 * n_dot_l[i] * n[1][i] - wi[1][i],
                    2.0 * n_dot_l[i] * n[2][i] - wi[2][i],
                ];
                let rv = r[0] * v.x + r[1] * v.y + r[2] * v.z;
                r_dot_v[i] = if n_dot_l[i] > 0.0 && rv > 0.0 {
                    rv
                } else {
                    0.0
                };
            }
            let s = power_lanes(r_dot_v, k.shininess);
            for i in 0..L {
                specular[0][i] += color.x * s[i];
                specular[1][i] += color.y * s[i];
                specular[2][i] += color.z * s[i];
            }
        }
    }
    let mut out = [[0.0f32; L]; 3];
    for a in 0..3 {
        for i in 0..L {
            out[a][i] =
                c[a][i] * (k.ambient + k.diffuse * diffuse[a][i]) + k.specular * specular[a][i];
        }
    }
    out
}

/// `x^exponent` per lane; repeated squaring (the same steps for every lane) for whole exponents
/// up to 256, `powf` otherwise. `0^e` is 0 for `e > 0`.
#[inline(always)]
fn power_lanes<const L: usize>(x: [f32; L], exponent: f32) -> [f32; L] {
    if !(exponent.fract() == 0.0 && (0.0..=256.0).contains(&exponent)) {
        return x.map(|v| if v > 0.0 { v.powf(exponent) } else { 0.0 });
    }
    let mut e = exponent as u32;
    let mut result = [1.0f32; L];
    let mut base = x;
    while e > 0 {
        if e & 1 == 1 {
            for i in 0..L {
                result[i] *= base[i];
            }
        }
        for i in 0..L {
            base[i] *= base[i];
        }
        e >>= 1;
    }
    result
}

/// `x^exponent` for `x` in `(0, 1]`: repeated multiplication for whole exponents up to 256
/// (the usual case, several times cheaper than `powf`), `powf` otherwise.
#[must_use]
#[inline]
pub fn shininess_power(x: f32, exponent: f32) -> f32 {
    if exponent.fract() == 0.0 && (0.0..=256.0).contains(&exponent) {
        x.powi(exponent as i32)
    } else {
        x.powf(exponent)
    }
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
    fn packet_shading_matches_single_samples() {
        let lights = [
            Light::Directional {
                direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
                color: Rgb::new(1.0, 0.9, 0.8),
            },
            Light::Point {
                position: Vec3::new(2.0, 3.0, -1.0),
                color: Rgb::splat(0.5),
            },
        ];
        let dir = Vec3::new(0.2, -0.4, -1.0).normalize();
        for shading in [VolumeShading::Lambert, VolumeShading::Phong] {
            let v = volume(shading);
            let mut c = [[0.0f32; 8]; 3];
            let mut g = [[0.0f32; 8]; 3];
            let mut p = [[0.0f32; 8]; 3];
            for i in 0..8 {
                let f = i as f32;
                for a in 0..3 {
                    c[a][i] = 0.2 + 0.1 * a as f32 + 0.05 * f;
                    g[a][i] = if i == 5 {
                        0.0
                    } else {
                        ((f + 1.0) * (a as f32 + 0.7)).sin() * 3.0
                    };
                    p[a][i] = (f * 0.3 + a as f32).cos();
                }
            }
            let out = shade_packet(&v, c, g, p, dir, &lights);
            for i in 0..8 {
                let single = shade_sample(
                    &v,
                    Rgb::new(c[0][i], c[1][i], c[2][i]),
                    Vec3::new(g[0][i], g[1][i], g[2][i]),
                    Vec3::new(p[0][i], p[1][i], p[2][i]),
                    dir,
                    &lights,
                );
                let packet = Rgb::new(out[0][i], out[1][i], out[2][i]);
                assert!(
                    (single - packet).abs().max_element() < 1e-5,
                    "{shading:?} lane {i}: {single} {packet}"
                );
            }
        }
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
