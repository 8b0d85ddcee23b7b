//! Lighting of one volume sample from its gradient.

use crate::color::Rgb;
use crate::light::{Light, LightSample};
use crate::math::Vec3;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx2;
use crate::simd::{F32x8, Isa, dot};
use crate::volume::{LANES, Volume};

/// The lit colour of a sample of transfer-function colour `c` and data gradient `gradient` at
/// `p`, seen along `ray_dir`. Two-sided: the normal is the normalized gradient turned towards the
/// viewer; a zero gradient falls back to facing the viewer. No shadows.
#[cfg(test)]
#[must_use]
pub fn shade_sample(
    volume: &Volume,
    c: Rgb,
    gradient: Vec3,
    p: Vec3,
    ray_dir: Vec3,
    lights: &[Light],
) -> Rgb {
    shade_sample_lit(volume, c, gradient, p, ray_dir, lights, &mut |_, _| {
        Rgb::ONE
    })
}

/// [`shade_sample`] with each light's colour scaled by `visibility(light_index, sample)`, the
/// light that reaches `p` (shadows); the ambient term is not shadowed.
#[must_use]
pub fn shade_sample_lit(
    volume: &Volume,
    c: Rgb,
    gradient: Vec3,
    p: Vec3,
    ray_dir: Vec3,
    lights: &[Light],
    visibility: &mut dyn FnMut(usize, &LightSample) -> Rgb,
) -> Rgb {
    let to_viewer = -ray_dir;
    let n = gradient.try_normalize().unwrap_or(to_viewer);
    let n = if n.dot(to_viewer) < 0.0 { -n } else { n };
    let k = volume.material.phong();
    let mut diffuse = Rgb::ZERO;
    let mut specular = Rgb::ZERO;
    for (index, light) in lights.iter().enumerate() {
        let Some(mut ls) = light.sample(p) else {
            continue;
        };
        let n_dot_l = n.dot(ls.wi);
        if n_dot_l <= 0.0 {
            continue;
        }
        ls.color *= visibility(index, &ls);
        diffuse += ls.color * n_dot_l;
        if has_specular_term(volume) {
            let r = 2.0 * n_dot_l * n - ls.wi;
            let r_dot_v = r.dot(to_viewer);
            if r_dot_v > 0.0 {
                specular += ls.color * shininess_power(r_dot_v, k.shininess);
            }
        }
    }
    c * (k.ambient + k.diffuse * diffuse) + k.specular * specular
}

/// True when the volume's shading adds a specular term (a Phong model with a non-zero weight).
#[inline(always)]
fn has_specular_term(volume: &Volume) -> bool {
    volume.material.shading().has_specular() && volume.material.phong().specular > 0.0
}

/// The colour of `light` when it shines along the view rays `ray_dir` (a directional light
/// travelling the rays' way: a headlight, as [`RayLights`](super::ray_lights) turns it for the
/// ray that starts at it), so that its direction towards each sample is the viewer's.
#[inline(always)]
fn light_along_view(light: &Light, ray_dir: Vec3) -> Option<Rgb> {
    match *light {
        Light::Directional { direction, color } if direction == ray_dir => Some(color),
        _ => None,
    }
}

/// [`shade_packet`] when its one light travels along the view rays (a headlight): the shading
/// then depends on the normal only through `n . v`, which is `|g . v| / |g|` (`v . v` for a
/// zero gradient, which faces the viewer), so no normal is formed; `r . v` is
/// `2 (n . v)^2 - v . v`.
#[inline(always)]
fn shade_packet_from_viewer<I: Isa>(
    isa: I,
    volume: &Volume,
    c: [[f32; LANES]; 3],
    g: [[f32; LANES]; 3],
    v: Vec3,
    color: Rgb,
) -> [[f32; LANES]; 3] {
    let k = volume.material.phong();
    let zero = isa.lanes(0.0);
    let g = F32x8::load3(isa, &g);
    let v_dot_v = isa.lanes(v.dot(v));
    let len2 = dot(g, g);
    let g_dot_v = dot(g, [isa.lanes(v.x), isa.lanes(v.y), isa.lanes(v.z)]);
    // Lanes with a zero gradient divide by zero here; the blend replaces them.
    let q = g_dot_v * g_dot_v / len2;
    let n_dot_v = v_dot_v.blend(q.sqrt(), len2.gt(zero));
    let mut s = zero;
    if has_specular_term(volume) {
        let rv = isa.lanes(2.0) * n_dot_v * n_dot_v - v_dot_v;
        let lit = n_dot_v.gt(zero).and(rv.gt(zero));
        s = power(rv.and(lit), k.shininess);
    }
    let c = F32x8::load3(isa, &c);
    let (ambient, diffuse, specular) = (
        isa.lanes(k.ambient),
        isa.lanes(k.diffuse),
        isa.lanes(k.specular),
    );
    let col = [isa.lanes(color.x), isa.lanes(color.y), isa.lanes(color.z)];
    F32x8::store3([
        c[0] * (ambient + diffuse * (col[0] * n_dot_v)) + specular * (col[0] * s),
        c[1] * (ambient + diffuse * (col[1] * n_dot_v)) + specular * (col[1] * s),
        c[2] * (ambient + diffuse * (col[2] * n_dot_v)) + specular * (col[2] * s),
    ])
}

/// [`shade_sample`] for a packet of samples in structure-of-arrays form: colours `c`, gradients
/// `g` and positions `p` (x, y, z rows), written once over [`F32x8`] for both instruction sets;
/// the Phong power uses repeated squaring for whole exponents.
#[must_use]
#[inline(always)]
pub(crate) fn shade_packet<I: Isa>(
    isa: I,
    volume: &Volume,
    c: [[f32; LANES]; 3],
    g: [[f32; LANES]; 3],
    p: [[f32; LANES]; 3],
    ray_dir: Vec3,
    lights: &[Light],
) -> [[f32; LANES]; 3] {
    let k = volume.material.phong();
    let v = -ray_dir;
    if let [light] = lights
        && let Some(color) = light_along_view(light, ray_dir)
    {
        return shade_packet_from_viewer(isa, volume, c, g, v, color);
    }
    let zero = isa.lanes(0.0);
    let phong = has_specular_term(volume);
    // Normal: normalized gradient facing the viewer; zero gradient faces the viewer.
    let vv = [isa.lanes(v.x), isa.lanes(v.y), isa.lanes(v.z)];
    let g = F32x8::load3(isa, &g);
    let len2 = dot(g, g);
    let has = len2.gt(zero);
    let inv = (isa.lanes(1.0) / len2.sqrt()).and(has);
    let n = [
        vv[0].blend(g[0] * inv, has),
        vv[1].blend(g[1] * inv, has),
        vv[2].blend(g[2] * inv, has),
    ];
    let d = dot(n, vv);
    let back = d.lt(zero);
    let n = [
        n[0].blend(n[0].zero_minus(), back),
        n[1].blend(n[1].zero_minus(), back),
        n[2].blend(n[2].zero_minus(), back),
    ];
    // |n . v| after the flip: a light along the view direction needs nothing else.
    let n_dot_v = d.abs();
    let v_dot_v = isa.lanes(v.dot(v));
    let mut diffuse = [zero; 3];
    let mut specular = [zero; 3];
    for light in lights {
        // n . l per lane, and (Phong) the mirror direction's r . v.
        let (color, n_dot_l, rv) = if let Some(color) = light_along_view(light, ray_dir) {
            // The light comes from the viewer (a headlight seen along its own rays): n . l is
            // n . v, and r . v is 2 (n . v)^2 - v . v.
            let n_dot_l = n_dot_v.max(zero);
            (color, n_dot_l, isa.lanes(2.0) * n_dot_l * n_dot_l - v_dot_v)
        } else {
            let (wi, color) = match *light {
                Light::Point { position, color } => {
                    let p = F32x8::load3(isa, &p);
                    let d = [
                        isa.lanes(position.x) - p[0],
                        isa.lanes(position.y) - p[1],
                        isa.lanes(position.z) - p[2],
                    ];
                    let len2 = dot(d, d);
                    // A sample at the light itself gets no light, as in `Light::sample`.
                    let inv = (isa.lanes(1.0) / len2.sqrt()).and(len2.gt(zero));
                    ([d[0] * inv, d[1] * inv, d[2] * inv], color)
                }
                Light::Directional { direction, color } => (
                    [
                        isa.lanes(-direction.x),
                        isa.lanes(-direction.y),
                        isa.lanes(-direction.z),
                    ],
                    color,
                ),
            };
            let n_dot_l = dot(n, wi).max(zero);
            if phong {
                let two_ndl = isa.lanes(2.0) * n_dot_l;
                let r = [
                    two_ndl * n[0] - wi[0],
                    two_ndl * n[1] - wi[1],
                    two_ndl * n[2] - wi[2],
                ];
                (color, n_dot_l, dot(r, vv))
            } else {
                (color, n_dot_l, zero)
            }
        };
        let col = [isa.lanes(color.x), isa.lanes(color.y), isa.lanes(color.z)];
        for a in 0..3 {
            diffuse[a] = diffuse[a] + col[a] * n_dot_l;
        }
        if phong {
            let lit = n_dot_l.gt(zero).and(rv.gt(zero));
            let s = power(rv.and(lit), k.shininess);
            for a in 0..3 {
                specular[a] = specular[a] + col[a] * s;
            }
        }
    }
    let c = F32x8::load3(isa, &c);
    let (ka, kd, ks) = (
        isa.lanes(k.ambient),
        isa.lanes(k.diffuse),
        isa.lanes(k.specular),
    );
    F32x8::store3([
        c[0] * (ka + kd * diffuse[0]) + ks * specular[0],
        c[1] * (ka + kd * diffuse[1]) + ks * specular[1],
        c[2] * (ka + kd * diffuse[2]) + ks * specular[2],
    ])
}

/// [`shade_packet`]'s AVX2 instantiation as a function of its own, for callers that are not
/// AVX2 code themselves (closures). Callers hold the token, so calling it is sound.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[must_use]
pub(crate) fn shade_packet_avx2(
    avx: Avx2,
    volume: &Volume,
    c: [[f32; LANES]; 3],
    g: [[f32; LANES]; 3],
    p: [[f32; LANES]; 3],
    ray_dir: Vec3,
    lights: &[Light],
) -> [[f32; LANES]; 3] {
    shade_packet(avx, volume, c, g, p, ray_dir, lights)
}

/// `x^exponent` per lane (`x` in `[0, 1]`, 0 where unlit): repeated squaring, the same steps
/// for every lane, for whole exponents up to 256; `powf` lane by lane otherwise (rare: scene
/// files and presets give whole exponents).
#[inline(always)]
fn power<I: Isa>(x: F32x8<I>, exponent: f32) -> F32x8<I> {
    if !(exponent.fract() == 0.0 && (0.0..=256.0).contains(&exponent)) {
        return x.map(|v| if v > 0.0 { v.powf(exponent) } else { 0.0 });
    }
    let (mut result, mut base, mut e) = (F32x8::splat(x.isa(), 1.0), x, exponent as u32);
    while e > 0 {
        if e & 1 == 1 {
            result = result * base;
        }
        base = base * base;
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
    use crate::volume::VolumeShading;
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
        let mut v = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0).unwrap();
        v.material.set_shading(shading);
        v.material
            .set_phong(PhongParams {
                ambient: 0.1,
                diffuse: 0.6,
                specular: 0.3,
                shininess: 10.0,
            })
            .unwrap();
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
        let dir = Vec3::new(0.2, -0.4, -1.0).normalize();
        // The last light travels along the view rays (a headlight as `RayLights` gives it),
        // which the packet shading takes a shortcut for; the single samples do not.
        let lights = [
            Light::Directional {
                direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
                color: Rgb::new(1.0, 0.9, 0.8),
            },
            Light::Point {
                position: Vec3::new(2.0, 3.0, -1.0),
                color: Rgb::splat(0.5),
            },
            Light::Directional {
                direction: dir,
                color: Rgb::new(0.6, 0.7, 0.4),
            },
        ];
        assert!(light_along_view(&lights[2], dir).is_some());
        // All three, and the headlight alone (which shades without forming normals).
        for (shading, lights) in [
            (VolumeShading::Lambert, &lights[..]),
            (VolumeShading::Phong, &lights[..]),
            (VolumeShading::Lambert, &lights[2..]),
            (VolumeShading::Phong, &lights[2..]),
        ] {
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
            let out = shade_packet(crate::simd::Portable, &v, c, g, p, dir, lights);
            if let Some(token) = crate::simd::Avx2::detect() {
                let avx = shade_packet(token, &v, c, g, p, dir, lights);
                assert_eq!(
                    avx.map(|r| r.map(f32::to_bits)),
                    out.map(|r| r.map(f32::to_bits)),
                    "{shading:?}: AVX2 and portable packet shading differ"
                );
            }
            for i in 0..8 {
                let single = shade_sample(
                    &v,
                    Rgb::new(c[0][i], c[1][i], c[2][i]),
                    Vec3::new(g[0][i], g[1][i], g[2][i]),
                    Vec3::new(p[0][i], p[1][i], p[2][i]),
                    dir,
                    lights,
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
