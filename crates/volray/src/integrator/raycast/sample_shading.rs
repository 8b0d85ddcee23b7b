//! Lighting of one volume sample from its gradient.

use crate::color::Rgb;
use crate::light::{Light, LightSample};
use crate::math::Vec3;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx2;
use crate::volume::Volume;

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
    let k = &volume.phong;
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
    volume.shading.has_specular() && volume.phong.specular > 0.0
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
fn shade_packet_from_viewer<const L: usize>(
    volume: &Volume,
    c: [[f32; L]; 3],
    g: [[f32; L]; 3],
    v: Vec3,
    color: Rgb,
) -> [[f32; L]; 3] {
    let k = &volume.phong;
    let v_dot_v = v.dot(v);
    let mut n_dot_v = [0.0f32; L];
    for i in 0..L {
        let len2 = g[0][i] * g[0][i] + g[1][i] * g[1][i] + g[2][i] * g[2][i];
        let g_dot_v = g[0][i] * v.x + g[1][i] * v.y + g[2][i] * v.z;
        n_dot_v[i] = if len2 > 0.0 {
            (g_dot_v * g_dot_v / len2).sqrt()
        } else {
            v_dot_v
        };
    }
    let mut s = [0.0f32; L];
    if has_specular_term(volume) {
        let mut r_dot_v = [0.0f32; L];
        for i in 0..L {
            let rv = 2.0 * n_dot_v[i] * n_dot_v[i] - v_dot_v;
            r_dot_v[i] = if n_dot_v[i] > 0.0 && rv > 0.0 {
                rv
            } else {
                0.0
            };
        }
        s = power_lanes(r_dot_v, k.shininess);
    }
    let color = [color.x, color.y, color.z];
    let mut out = [[0.0f32; L]; 3];
    for a in 0..3 {
        for i in 0..L {
            out[a][i] = c[a][i] * (k.ambient + k.diffuse * (color[a] * n_dot_v[i]))
                + k.specular * (color[a] * s[i]);
        }
    }
    out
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
    if let [light] = lights
        && let Some(color) = light_along_view(light, ray_dir)
    {
        return shade_packet_from_viewer(volume, c, g, v, color);
    }
    // Normal: normalized gradient facing the viewer; zero gradient faces the viewer.
    let mut n = [[0.0f32; L]; 3];
    // |n . v| after the flip below: a light along the view direction needs nothing else.
    let mut n_dot_v = [0.0f32; L];
    for i in 0..L {
        let len2 = g[0][i] * g[0][i] + g[1][i] * g[1][i] + g[2][i] * g[2][i];
        let inv = if len2 > 0.0 { 1.0 / len2.sqrt() } else { 0.0 };
        let (mut nx, mut ny, mut nz) = if len2 > 0.0 {
            (g[0][i] * inv, g[1][i] * inv, g[2][i] * inv)
        } else {
            (v.x, v.y, v.z)
        };
        let d = nx * v.x + ny * v.y + nz * v.z;
        if d < 0.0 {
            (nx, ny, nz) = (-nx, -ny, -nz);
        }
        (n[0][i], n[1][i], n[2][i]) = (nx, ny, nz);
        n_dot_v[i] = d.abs();
    }
    let v_dot_v = v.dot(v);
    let mut diffuse = [[0.0f32; L]; 3];
    let mut specular = [[0.0f32; L]; 3];
    let phong = has_specular_term(volume);
    for light in lights {
        // n . l per lane, and (Phong) the mirror direction's r . v.
        let mut n_dot_l = [0.0f32; L];
        let mut r_dot_v = [0.0f32; L];
        let color = if let Some(color) = light_along_view(light, ray_dir) {
            // The light comes from the viewer (a headlight seen along its own rays): n . l is
            // n . v, and r . v is 2 (n . v)^2 - v . v.
            for i in 0..L {
                n_dot_l[i] = n_dot_v[i].max(0.0);
                r_dot_v[i] = 2.0 * n_dot_l[i] * n_dot_l[i] - v_dot_v;
            }
            color
        } else {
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
            for i in 0..L {
                n_dot_l[i] =
                    (n[0][i] * wi[0][i] + n[1][i] * wi[1][i] + n[2][i] * wi[2][i]).max(0.0);
            }
            if phong {
                for i in 0..L {
                    let r = [
                        2.0 * n_dot_l[i] * n[0][i] - wi[0][i],
                        2.0 * n_dot_l[i] * n[1][i] - wi[1][i],
                        2.0 * n_dot_l[i] * n[2][i] - wi[2][i],
                    ];
                    r_dot_v[i] = r[0] * v.x + r[1] * v.y + r[2] * v.z;
                }
            }
            color
        };
        for i in 0..L {
            diffuse[0][i] += color.x * n_dot_l[i];
            diffuse[1][i] += color.y * n_dot_l[i];
            diffuse[2][i] += color.z * n_dot_l[i];
        }
        if phong {
            for i in 0..L {
                let rv = r_dot_v[i];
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

/// [`shade_packet`] for 8 lanes in explicit AVX code, for whole Phong exponents up to 256 (the
/// caller falls back to [`shade_packet`] otherwise). The same operations in the same order, no
/// fused multiply-adds, so the same bits. (Not a `target_feature` function, so that it always
/// inlines into the AVX2 marcher, with the packets in registers rather than copied to a call.)
#[cfg(target_arch = "x86_64")]
#[must_use]
#[inline(always)]
pub(crate) fn shade_packet_avx(
    avx: Avx2,
    volume: &Volume,
    c: [[f32; 8]; 3],
    g: [[f32; 8]; 3],
    p: [[f32; 8]; 3],
    ray_dir: Vec3,
    lights: &[Light],
) -> [[f32; 8]; 3] {
    use std::arch::x86_64::*;
    let k = &volume.phong;
    let v = -ray_dir;
    let phong = has_specular_term(volume);
    let exponent = k.shininess as u32;
    if let [light] = lights
        && let Some(color) = light_along_view(light, ray_dir)
    {
        return shade_packet_from_viewer_avx(avx, volume, c, g, v, color);
    }
    // SAFETY: loads and stores of whole [f32; 8] arrays; the token proves AVX.
    unsafe {
        let load = |a: &[f32; 8]| _mm256_loadu_ps(a.as_ptr());
        let splat = _mm256_set1_ps;
        let zero = _mm256_setzero_ps();
        let dot = |a: [__m256; 3], b: [__m256; 3]| {
            _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
                _mm256_mul_ps(a[2], b[2]),
            )
        };
        let vv = [splat(v.x), splat(v.y), splat(v.z)];
        let gv = [load(&g[0]), load(&g[1]), load(&g[2])];
        let len2 = dot(gv, gv);
        let has = _mm256_cmp_ps::<_CMP_GT_OQ>(len2, zero);
        let inv = _mm256_and_ps(has, _mm256_div_ps(splat(1.0), _mm256_sqrt_ps(len2)));
        let mut n = [zero; 3];
        for a in 0..3 {
            n[a] = _mm256_blendv_ps(vv[a], _mm256_mul_ps(gv[a], inv), has);
        }
        let d = dot(n, vv);
        let back = _mm256_cmp_ps::<_CMP_LT_OQ>(d, zero);
        for a in 0..3 {
            n[a] = _mm256_blendv_ps(n[a], _mm256_sub_ps(zero, n[a]), back);
        }
        // |n . v| after the flip (clearing the sign bit), as in `shade_packet`.
        let n_dot_v = _mm256_andnot_ps(splat(-0.0), d);
        let v_dot_v = splat(v.dot(v));
        let mut diffuse = [zero; 3];
        let mut specular = [zero; 3];
        for light in lights {
            // n . l per lane, and the mirror direction's r . v, as in `shade_packet`.
            let (color, n_dot_l, rv) = if let Some(color) = light_along_view(light, ray_dir) {
                let n_dot_l = _mm256_max_ps(n_dot_v, zero);
                let two_ndl = _mm256_mul_ps(splat(2.0), n_dot_l);
                (
                    color,
                    n_dot_l,
                    _mm256_sub_ps(_mm256_mul_ps(two_ndl, n_dot_l), v_dot_v),
                )
            } else {
                let (wi, color) = match *light {
                    Light::Point { position, color } => {
                        let d = [
                            _mm256_sub_ps(splat(position.x), load(&p[0])),
                            _mm256_sub_ps(splat(position.y), load(&p[1])),
                            _mm256_sub_ps(splat(position.z), load(&p[2])),
                        ];
                        let len2 = dot(d, d);
                        let ok = _mm256_cmp_ps::<_CMP_GT_OQ>(len2, zero);
                        let inv =
                            _mm256_and_ps(ok, _mm256_div_ps(splat(1.0), _mm256_sqrt_ps(len2)));
                        (
                            [
                                _mm256_mul_ps(d[0], inv),
                                _mm256_mul_ps(d[1], inv),
                                _mm256_mul_ps(d[2], inv),
                            ],
                            color,
                        )
                    }
                    Light::Directional { direction, color } => (
                        [
                            splat(-direction.x),
                            splat(-direction.y),
                            splat(-direction.z),
                        ],
                        color,
                    ),
                };
                let n_dot_l = _mm256_max_ps(dot(n, wi), zero);
                if !phong {
                    (color, n_dot_l, zero)
                } else {
                    let two_ndl = _mm256_mul_ps(splat(2.0), n_dot_l);
                    let r = [
                        _mm256_sub_ps(_mm256_mul_ps(two_ndl, n[0]), wi[0]),
                        _mm256_sub_ps(_mm256_mul_ps(two_ndl, n[1]), wi[1]),
                        _mm256_sub_ps(_mm256_mul_ps(two_ndl, n[2]), wi[2]),
                    ];
                    (color, n_dot_l, dot(r, vv))
                }
            };
            let col = [splat(color.x), splat(color.y), splat(color.z)];
            for a in 0..3 {
                diffuse[a] = _mm256_add_ps(diffuse[a], _mm256_mul_ps(col[a], n_dot_l));
            }
            if phong {
                let lit = _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_GT_OQ>(n_dot_l, zero),
                    _mm256_cmp_ps::<_CMP_GT_OQ>(rv, zero),
                );
                let result = power_avx(avx, _mm256_and_ps(lit, rv), exponent);
                for a in 0..3 {
                    specular[a] = _mm256_add_ps(specular[a], _mm256_mul_ps(col[a], result));
                }
            }
        }
        let mut out = [[0.0f32; 8]; 3];
        for a in 0..3 {
            let lit = _mm256_add_ps(
                splat(k.ambient),
                _mm256_mul_ps(splat(k.diffuse), diffuse[a]),
            );
            let o = _mm256_add_ps(
                _mm256_mul_ps(load(&c[a]), lit),
                _mm256_mul_ps(splat(k.specular), specular[a]),
            );
            _mm256_storeu_ps(out[a].as_mut_ptr(), o);
        }
        out
    }
}

/// [`shade_packet_from_viewer`] in explicit AVX code: the same operations in the same order.
///
/// Inlined into AVX code; the Phong exponent must be whole and at most 256
/// (`packet_shading_has_avx_form`), or the result is not [`shade_packet_from_viewer`]'s.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn shade_packet_from_viewer_avx(
    avx: Avx2,
    volume: &Volume,
    c: [[f32; 8]; 3],
    g: [[f32; 8]; 3],
    v: Vec3,
    color: Rgb,
) -> [[f32; 8]; 3] {
    use std::arch::x86_64::*;
    let k = &volume.phong;
    // SAFETY: loads and stores of whole [f32; 8] arrays; the token proves AVX.
    unsafe {
        let load = |a: &[f32; 8]| _mm256_loadu_ps(a.as_ptr());
        let splat = _mm256_set1_ps;
        let zero = _mm256_setzero_ps();
        let gv = [load(&g[0]), load(&g[1]), load(&g[2])];
        let dot = |a: [__m256; 3], b: [__m256; 3]| {
            _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
                _mm256_mul_ps(a[2], b[2]),
            )
        };
        let v_dot_v = splat(v.dot(v));
        let len2 = dot(gv, gv);
        let g_dot_v = dot(gv, [splat(v.x), splat(v.y), splat(v.z)]);
        // Lanes with a zero gradient divide by zero here; the blend replaces them.
        let q = _mm256_div_ps(_mm256_mul_ps(g_dot_v, g_dot_v), len2);
        let has = _mm256_cmp_ps::<_CMP_GT_OQ>(len2, zero);
        let n_dot_v = _mm256_blendv_ps(v_dot_v, _mm256_sqrt_ps(q), has);
        let mut s = zero;
        if has_specular_term(volume) {
            let rv = _mm256_sub_ps(
                _mm256_mul_ps(_mm256_mul_ps(splat(2.0), n_dot_v), n_dot_v),
                v_dot_v,
            );
            let lit = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_GT_OQ>(n_dot_v, zero),
                _mm256_cmp_ps::<_CMP_GT_OQ>(rv, zero),
            );
            s = power_avx(avx, _mm256_and_ps(lit, rv), k.shininess as u32);
        }
        let color = [color.x, color.y, color.z];
        let mut out = [[0.0f32; 8]; 3];
        for a in 0..3 {
            let col = splat(color[a]);
            let lit = _mm256_add_ps(
                splat(k.ambient),
                _mm256_mul_ps(splat(k.diffuse), _mm256_mul_ps(col, n_dot_v)),
            );
            let o = _mm256_add_ps(
                _mm256_mul_ps(load(&c[a]), lit),
                _mm256_mul_ps(splat(k.specular), _mm256_mul_ps(col, s)),
            );
            _mm256_storeu_ps(out[a].as_mut_ptr(), o);
        }
        out
    }
}

/// `base^exponent` lane by lane by repeated squaring, as [`power_lanes`] does for whole
/// exponents (the same multiplications in the same order). Inlined into AVX code.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn power_avx(_: Avx2, base: std::arch::x86_64::__m256, exponent: u32) -> std::arch::x86_64::__m256 {
    use std::arch::x86_64::*;
    // SAFETY: the token proves AVX.
    unsafe {
        let (mut result, mut base, mut e) = (_mm256_set1_ps(1.0), base, exponent);
        while e > 0 {
            if e & 1 == 1 {
                result = _mm256_mul_ps(result, base);
            }
            base = _mm256_mul_ps(base, base);
            e >>= 1;
        }
        result
    }
}

/// [`shade_packet_avx`] as a function of its own with the AVX target feature, for callers that
/// are not AVX code themselves (closures). Callers hold the token, so calling it is sound.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[must_use]
pub(crate) fn shade_packet_avx_call(
    avx: Avx2,
    volume: &Volume,
    c: [[f32; 8]; 3],
    g: [[f32; 8]; 3],
    p: [[f32; 8]; 3],
    ray_dir: Vec3,
    lights: &[Light],
) -> [[f32; 8]; 3] {
    shade_packet_avx(avx, volume, c, g, p, ray_dir, lights)
}

/// True when [`shade_packet_avx`] computes what [`shade_packet`] does (a whole Phong exponent).
#[must_use]
pub fn packet_shading_has_avx_form(volume: &Volume) -> bool {
    let e = volume.phong.shininess;
    e.fract() == 0.0 && (0.0..=256.0).contains(&e)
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
            let out = shade_packet(&v, c, g, p, dir, lights);
            #[cfg(target_arch = "x86_64")]
            if let Some(token) = crate::simd::Avx2::detect()
                && packet_shading_has_avx_form(&v)
            {
                let avx = shade_packet_avx(token, &v, c, g, p, dir, lights);
                assert_eq!(
                    avx, out,
                    "{shading:?}: AVX and portable packet shading differ"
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
