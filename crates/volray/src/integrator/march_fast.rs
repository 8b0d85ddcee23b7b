//! The fast path of the marcher: empty-space skipping over runs of active macrocells, and
//! packets of [`LANES`] samples (vector code, AVX2 + FMA when the CPU has them) with packet
//! shading and branch-free compositing. Tested against the reference path in
//! `tests/fast_path.rs`.

use super::march::{Composite, MarchInput, first_sample, reference_run};
use super::{RayStats, packet_shading_has_avx_form, shade_packet};
#[cfg(target_arch = "x86_64")]
use super::{shade_packet_avx, shade_packet_avx_call};
use crate::color::Rgb;
use crate::light::Light;
use crate::math::{Ray, Vec3};
use crate::volume::{CellSampler, Grid, LANES, Volume, VolumeShading, Voxel, for_each_active_run};

/// The optimized path: skips runs of inactive macrocells (empty-space skipping) and/or samples
/// with the cell sampler and the table lookup (fast sampling), as `input.accel` says.
pub(super) fn march_fast<T: Voxel>(
    input: &MarchInput,
    grid: &Grid<T>,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let volume = input.volume;
    let sampler = CellSampler::new(grid, volume.lattice.cellsize());
    let run = |t0: f32, t1: f32, acc: &mut Composite, stats: &mut RayStats| {
        // Packets index voxels with i32 lanes; larger lattices (over 2^31 voxels) take the
        // reference sampler.
        if input.ctx.accel.fast_sampling && sampler.packets_fit_i32() {
            fast_run(input, &sampler, t0, t1, acc, stats)
        } else {
            reference_run(input, grid, t0, t1, acc, stats)
        }
    };
    if !input.ctx.accel.empty_space_skipping {
        return run(input.segment.min, input.segment.max, acc, stats);
    }
    for_each_active_run(
        &volume.macrocells,
        &volume.lattice,
        input.ray,
        input.segment,
        |o| run(o.min, o.max, acc, stats),
    )
}

/// Fast samples `k * world_step` in `[t0, t1)`, dispatched once to the widest instruction set
/// the CPU has (AVX2 + FMA where available, checked at run time; portable code otherwise).
#[inline]
fn fast_run<T: Voxel>(
    input: &MarchInput,
    sampler: &CellSampler<T>,
    t0: f32,
    t1: f32,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports the features the function is compiled for.
        return unsafe { fast_run_avx2(input, sampler, t0, t1, acc, stats) };
    }
    fast_run_packets::<T, false>(input, sampler, t0, t1, acc, stats)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn fast_run_avx2<T: Voxel>(
    input: &MarchInput,
    sampler: &CellSampler<T>,
    t0: f32,
    t1: f32,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    fast_run_packets::<T, true>(input, sampler, t0, t1, acc, stats)
}

/// The fast sample loop, [`LANES`] samples at a time (`AVX`: use the explicit AVX blend): positions `l_origin + k * dl`, cells,
/// trilinear values and table lookups for the whole packet as vector code; a packet with no
/// visible sample costs nothing more. Otherwise the packet is shaded at once (when the volume
/// is lit) and composited by [`composite_packet`], which stops at the same sample as the
/// scalar loop.
#[inline(always)]
fn fast_run_packets<T: Voxel, const AVX: bool>(
    input: &MarchInput,
    sampler: &CellSampler<T>,
    t0: f32,
    t1: f32,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let MarchInput { volume, ray, .. } = *input;
    let lights = &input.ctx.scene.lights;
    let step = volume.world_step;
    let lattice = &volume.lattice;
    let l_origin = lattice.lattice_from_world(ray.origin);
    let dl = ray.dir * step / lattice.cellsize();
    let mut k = first_sample(t0, step);
    let avx_shading = packet_shading_has_avx_form(volume);
    let along = if volume.shading.is_lit() {
        RayLights::new(lights, ray, t0)
    } else {
        None
    };
    let lights: &[Light] = along.as_ref().map_or(lights, RayLights::as_slice);
    // Sample positions are needed by point lights and shadow queries only.
    let needs_positions = volume.shading == VolumeShading::PhongShadowed
        || lights.iter().any(|l| matches!(l, Light::Point { .. }));
    loop {
        // Lanes whose t is still before t1; t grows with k, so they are a prefix.
        let (count, l) = packet_positions(l_origin, dl, k, step, t1);
        if count == 0 {
            return false;
        }
        let mut cells = sampler.cells(l);
        // Cells the table cannot see hold only transparent samples: when no lane's cell is
        // occupied, the packet is skipped before any voxel is read (exact, see `occupancy`).
        // Like samples in skipped macrocells, these are not counted as taken.
        if input.ctx.accel.empty_space_skipping
            && !volume.occupancy.any_occupied(cells.offsets(), count)
        {
            if count < LANES {
                return false;
            }
            k += LANES as i64;
            continue;
        }
        #[cfg(target_arch = "x86_64")]
        let values = if AVX {
            // SAFETY: `AVX` is true only in the instantiation called from `fast_run_avx2`,
            // which runs on CPUs with AVX2 (and so AVX).
            unsafe { sampler.values_of_avx(&mut cells) }
        } else {
            sampler.values_of(&mut cells)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let values = sampler.values_of(&mut cells);
        #[cfg(target_arch = "x86_64")]
        let (mut color, mut alpha) = if AVX {
            // SAFETY: as for `values_avx` above.
            unsafe { volume.table.lookup_lanes_avx2(&values) }
        } else {
            volume.table.lookup_lanes(&values)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let (mut color, mut alpha) = volume.table.lookup_lanes(&values);
        if !mask_visible::<AVX>(&mut alpha, count) {
            stats.volume_samples += count as u64;
            if count < LANES {
                return false;
            }
            k += LANES as i64;
            continue;
        }
        if volume.shading.is_lit() {
            // Shade the whole packet at once (vector code); transparent lanes are ignored below.
            #[cfg(target_arch = "x86_64")]
            let g = if AVX {
                // SAFETY: as for `values_avx` above.
                unsafe { sampler.gradients_avx(&cells) }
            } else {
                sampler.gradients(&cells)
            };
            #[cfg(not(target_arch = "x86_64"))]
            let g = sampler.gradients(&cells);
            let mut p = [[0.0f32; LANES]; 3];
            if needs_positions {
                for i in 0..LANES {
                    let t = (k + i as i64) as f32 * step;
                    for axis in 0..3 {
                        p[axis][i] = ray.origin[axis] + t * ray.dir[axis];
                    }
                }
            }
            color = if volume.shading == VolumeShading::PhongShadowed {
                // Shaded once per light through a closure (an out-of-line AVX call).
                let shade = |lights: &[Light]| {
                    #[cfg(target_arch = "x86_64")]
                    if AVX && avx_shading {
                        // SAFETY: as for `values_avx` above.
                        return unsafe {
                            shade_packet_avx_call(volume, color, g, p, ray.dir, lights)
                        };
                    }
                    shade_packet(volume, color, g, p, ray.dir, lights)
                };
                shade_shadowed(input, lights, &shade, &p, &alpha, count, stats)
            } else {
                #[cfg(target_arch = "x86_64")]
                let lit = if AVX && avx_shading {
                    // SAFETY: as for `values_avx` above; inlined into this AVX2 code.
                    unsafe { shade_packet_avx(volume, color, g, p, ray.dir, lights) }
                } else {
                    shade_packet(volume, color, g, p, ray.dir, lights)
                };
                #[cfg(not(target_arch = "x86_64"))]
                let lit = shade_packet(volume, color, g, p, ray.dir, lights);
                lit
            };
        }
        if composite_packet::<AVX>(volume, &color, &mut alpha, count, acc, stats) {
            return true;
        }
        stats.volume_samples += count as u64;
        if count < LANES {
            return false;
        }
        k += LANES as i64;
    }
}

/// The lattice positions `l_origin + (k + i) * dl` of a packet's lanes and how many of them
/// lie before `t_end` (`t = (k + i) * step` grows with `i`, so those are a prefix).
#[inline(always)]
pub(super) fn packet_positions(
    l_origin: Vec3,
    dl: Vec3,
    k: i64,
    step: f32,
    t_end: f32,
) -> (usize, [[f32; LANES]; 3]) {
    let kf = lane_indices(k);
    let mut count = 0;
    let mut l = [[0.0f32; LANES]; 3];
    for i in 0..LANES {
        count += usize::from(kf[i] * step < t_end);
        for axis in 0..3 {
            l[axis][i] = l_origin[axis] + dl[axis] * kf[i];
        }
    }
    (count, l)
}

/// Makes the lanes at and past `count` (beyond the run's end) transparent and tells whether any
/// lane is left visible. `AVX`: one vector select and compare (the CPU must have AVX2); the
/// lane-by-lane form otherwise, with the same result.
#[inline(always)]
fn mask_visible<const AVX: bool>(alpha: &mut [f32; LANES], count: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    if AVX {
        use std::arch::x86_64::*;
        // SAFETY: `AVX` is true only when called from AVX2 code (`fast_run_avx2`); the load and
        // store cover the whole array, so later vector loads of it are forwarded whole.
        unsafe {
            let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
            let keep = _mm256_cmpgt_epi32(_mm256_set1_epi32(count as i32), lane);
            let a = _mm256_and_ps(_mm256_loadu_ps(alpha.as_ptr()), _mm256_castsi256_ps(keep));
            _mm256_storeu_ps(alpha.as_mut_ptr(), a);
            let zero = _mm256_cmp_ps::<_CMP_EQ_OQ>(a, _mm256_setzero_ps());
            return _mm256_movemask_ps(zero) != 0xff;
        }
    }
    let mut any = false;
    for (i, a) in alpha.iter_mut().enumerate() {
        *a = if i < count { *a } else { 0.0 };
        any |= *a != 0.0;
    }
    any
}

/// The sample indices `(k + i) as f32` of a packet's lanes. That is a scalar i64 conversion
/// per lane; below 2^24 in magnitude it equals `k as f32 + i as f32` exactly (both operands
/// and the sum are integers a float holds), which is one conversion and a vector add.
#[inline(always)]
fn lane_indices(k: i64) -> [f32; LANES] {
    const EXACT: i64 = 1 << 24;
    let mut kf = [0.0f32; LANES];
    if (-EXACT..=EXACT - LANES as i64).contains(&k) {
        let k0 = k as f32;
        for (i, x) in kf.iter_mut().enumerate() {
            *x = k0 + i as f32;
        }
    } else {
        for (i, x) in kf.iter_mut().enumerate() {
            *x = (k + i as i64) as f32;
        }
    }
    kf
}

/// Composites the first `count` lanes of a packet front to back, without a branch per sample:
/// with `T_i = prod_{j < i} (1 - alpha_j)`, lane `i` adds `c_i * alpha_i * T_i * (1 - opacity)`
/// and the opacity becomes `1 - (1 - opacity) * T_count`, the closed form of the "under"
/// recurrence. When the packet would pass the termination opacity, the lanes are composited one
/// by one instead, so the ray stops at exactly the sample the scalar loop stops at. Returns true
/// when the ray terminated (then `stats` already counts the samples up to that one). `AVX`:
/// the products and sums in explicit AVX code (the CPU must have AVX2), with the same bits.
/// Lanes at or past `count` must be transparent ([`mask_visible`] makes them so).
#[inline(always)]
fn composite_packet<const AVX: bool>(
    volume: &Volume,
    color: &[[f32; LANES]; 3],
    alpha: &mut [f32; LANES],
    count: usize,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    #[cfg(target_arch = "x86_64")]
    let (trans, t) = if AVX {
        // SAFETY: `AVX` is true only when called from AVX2 code (`fast_run_avx2`).
        unsafe { transmittance_scan_avx(alpha) }
    } else {
        transmittance_scan(alpha)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let (trans, t) = transmittance_scan(alpha);
    let remaining = 1.0 - acc.opacity;
    if 1.0 - remaining * t > volume.termination {
        for i in 0..count {
            if alpha[i] == 0.0 {
                continue;
            }
            acc.add(Rgb::new(color[0][i], color[1][i], color[2][i]), alpha[i]);
            if acc.opacity > volume.termination {
                stats.volume_samples += i as u64 + 1;
                return true;
            }
        }
        return false;
    }
    #[cfg(target_arch = "x86_64")]
    let sum = if AVX {
        // SAFETY: as for the scan above.
        unsafe { weighted_sums_avx(color, alpha, &trans) }
    } else {
        weighted_sums(color, alpha, &trans)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let sum = weighted_sums(color, alpha, &trans);
    acc.color += remaining * Rgb::from_array(sum);
    acc.opacity = 1.0 - remaining * t;
    false
}

/// The scene's lights as the samples of one ray see them. A point light at the ray's origin
/// (a headlight, for camera rays) lights every sample at `t > 0` from straight back along the
/// ray: `normalize(o - (o + t d)) = -d`, which is what a directional light travelling along
/// `d` gives, without a normalization per sample (and, when no point light is left and nothing
/// is shadowed, without the sample positions). Order and count stay the scene's.
struct RayLights {
    lights: [Light; RayLights::MAX],
    len: usize,
}

impl RayLights {
    /// Scenes with more lights keep theirs as they are.
    const MAX: usize = 8;

    /// The rewritten lights for `ray`'s samples from `t0` on, or `None` when no light changes
    /// (or there are too many to copy).
    fn new(lights: &[Light], ray: &Ray, t0: f32) -> Option<Self> {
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

    fn as_slice(&self) -> &[Light] {
        &self.lights[..self.len]
    }
}

/// Lane shifts of the transmittance scan: lane `i` multiplies in lane `i - d`.
const SCAN_SHIFTS: [usize; 3] = [1, 2, 4];

/// The exclusive prefix products `T_i = prod_{j < i} (1 - alpha_j)` of a packet and the whole
/// product `T_8`, as a log-step scan (three rounds of `x_i *= x_{i - d}`, d = 1, 2, 4), so a
/// vector unit takes three multiplies instead of a chain of eight. Mirrored bit for bit by
/// [`transmittance_scan_avx`].
#[inline(always)]
fn transmittance_scan(alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    let mut x = [0.0f32; LANES];
    for i in 0..LANES {
        x[i] = 1.0 - alpha[i];
    }
    for d in SCAN_SHIFTS {
        let prev = x;
        for i in d..LANES {
            x[i] = prev[i] * prev[i - d];
        }
    }
    let mut trans = [1.0f32; LANES];
    trans[1..].copy_from_slice(&x[..LANES - 1]);
    (trans, x[LANES - 1])
}

/// [`transmittance_scan`] in AVX2: lane shifts by a permute, the lanes below the shift kept
/// by a blend with 1.
///
/// # Safety
/// The CPU must support AVX2 (inlined into AVX2 code).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn transmittance_scan_avx(alpha: &[f32; LANES]) -> ([f32; LANES], f32) {
    use std::arch::x86_64::*;
    // SAFETY: AVX2 is present; loads and stores cover whole [f32; 8] arrays.
    unsafe {
        let one = _mm256_set1_ps(1.0);
        let shifted = |x: __m256, idx: __m256i, keep: i32| {
            // Lanes below the shift take 1 (the product's identity): the blend mask `keep`
            // has a bit set per lane that takes the shifted value.
            let moved = _mm256_permutevar8x32_ps(x, idx);
            match keep {
                0xfe => _mm256_blend_ps::<0xfe>(one, moved),
                0xfc => _mm256_blend_ps::<0xfc>(one, moved),
                _ => _mm256_blend_ps::<0xf0>(one, moved),
            }
        };
        let by1 = _mm256_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6);
        let by2 = _mm256_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5);
        let by4 = _mm256_setr_epi32(0, 0, 0, 0, 0, 1, 2, 3);
        let mut x = _mm256_sub_ps(one, _mm256_loadu_ps(alpha.as_ptr()));
        x = _mm256_mul_ps(x, shifted(x, by1, 0xfe));
        x = _mm256_mul_ps(x, shifted(x, by2, 0xfc));
        x = _mm256_mul_ps(x, shifted(x, by4, 0xf0));
        let mut trans = [0.0f32; LANES];
        _mm256_storeu_ps(trans.as_mut_ptr(), shifted(x, by1, 0xfe));
        let total = _mm_cvtss_f32(_mm256_extractf128_ps::<1>(_mm256_permute_ps::<0xff>(x)));
        (trans, total)
    }
}

/// The packet's sums `sum_i c_i * (alpha_i * T_i)` per channel, each lane sum as a pairwise
/// tree `((p0 + p4) + (p2 + p6)) + ((p1 + p5) + (p3 + p7))`, the order a vector unit reduces
/// in; mirrored bit for bit by [`weighted_sums_avx`].
#[inline(always)]
fn weighted_sums(
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    trans: &[f32; LANES],
) -> [f32; 3] {
    let sum = |c: &[f32; LANES]| {
        let mut p = [0.0f32; LANES];
        for i in 0..LANES {
            p[i] = c[i] * (alpha[i] * trans[i]);
        }
        let h = [p[0] + p[4], p[1] + p[5], p[2] + p[6], p[3] + p[7]];
        (h[0] + h[2]) + (h[1] + h[3])
    };
    [sum(&color[0]), sum(&color[1]), sum(&color[2])]
}

/// [`weighted_sums`] in AVX.
///
/// # Safety
/// The CPU must support AVX (inlined into AVX2 code).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn weighted_sums_avx(
    color: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    trans: &[f32; LANES],
) -> [f32; 3] {
    use std::arch::x86_64::*;
    // SAFETY: AVX is present; loads cover whole [f32; 8] arrays.
    unsafe {
        let w = _mm256_mul_ps(
            _mm256_loadu_ps(alpha.as_ptr()),
            _mm256_loadu_ps(trans.as_ptr()),
        );
        // (Written out, not `[0, 1, 2].map`: array maps are not reliably inlined.)
        let sum = |c: &[f32; LANES]| {
            let p = _mm256_mul_ps(_mm256_loadu_ps(c.as_ptr()), w);
            // (p0 + p4, p1 + p5, p2 + p6, p3 + p7), then (h0 + h2, h1 + h3), then their sum.
            let h = _mm_add_ps(_mm256_castps256_ps128(p), _mm256_extractf128_ps::<1>(p));
            let q = _mm_add_ps(h, _mm_movehl_ps(h, h));
            _mm_cvtss_f32(_mm_add_ss(q, _mm_movehdup_ps(q)))
        };
        [sum(&color[0]), sum(&color[1]), sum(&color[2])]
    }
}

/// Self-shadowed packet shading. The lit colour is linear in each light's colour, so with
/// `A = c * ambient` (the packet shaded with no light) and `S_j` (shaded with light `j` alone),
/// the shadowed colour is `A + sum_j V_j * (S_j - A)`, where `V_j` is the light reaching each
/// visible lane (the light grid's value or an exact shadow ray): the vector shading stays, and
/// only the visibility is per lane.
/// `lights` are the scene's lights in their order (as [`RayLights`] gives them), so light `j`
/// is the scene's light `j` for the visibility query.
#[inline(always)]
fn shade_shadowed(
    input: &MarchInput,
    lights: &[Light],
    shade: &dyn Fn(&[Light]) -> [[f32; LANES]; 3],
    p: &[[f32; LANES]; 3],
    alpha: &[f32; LANES],
    count: usize,
    stats: &mut RayStats,
) -> [[f32; LANES]; 3] {
    let ambient = shade(&[]);
    let mut out = ambient;
    for (j, light) in lights.iter().enumerate() {
        let lit = shade(std::slice::from_ref(light));
        for i in 0..count {
            // Transparent lanes do not count, and a lane the light does not reach (facing
            // away, or at the light) needs no shadow query.
            if alpha[i] == 0.0 || (0..3).all(|a| lit[a][i] == ambient[a][i]) {
                continue;
            }
            let v = input.visibility(j, Vec3::new(p[0][i], p[1][i], p[2][i]), stats);
            for a in 0..3 {
                out[a][i] += v[a] * (lit[a][i] - ambient[a][i]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packets of opacities: zeros, ones, tiny and near-one values, and a ramp.
    fn alpha_packets() -> Vec<[f32; LANES]> {
        let mut packets = vec![
            [0.0; LANES],
            [1.0; LANES],
            [0.3, 0.0, 0.9999, 1e-7, 0.5, 0.25, 0.0, 0.75],
        ];
        for k in 0..50 {
            packets.push(std::array::from_fn(|i| {
                ((k * LANES + i) as f32 * 0.618_034).fract()
            }));
        }
        packets
    }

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

    #[test]
    fn transmittance_scan_is_the_prefix_product() {
        for alpha in alpha_packets() {
            let (trans, total) = transmittance_scan(&alpha);
            let mut t = 1.0f32;
            for i in 0..LANES {
                assert!((trans[i] - t).abs() <= 1e-6, "{alpha:?} lane {i}");
                t *= 1.0 - alpha[i];
            }
            assert!((total - t).abs() <= 1e-6, "{alpha:?}");
        }
    }

    #[test]
    fn avx_scan_and_sums_equal_the_portable_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for (k, alpha) in alpha_packets().into_iter().enumerate() {
                let color: [[f32; LANES]; 3] = std::array::from_fn(|a| {
                    std::array::from_fn(|i| ((k * 24 + a * 8 + i) as f32 * 0.377).fract())
                });
                // SAFETY: AVX2 is present.
                let (trans, total) = unsafe { transmittance_scan_avx(&alpha) };
                assert_eq!((trans, total), transmittance_scan(&alpha), "{alpha:?}");
                // SAFETY: AVX2 is present.
                let sums = unsafe { weighted_sums_avx(&color, &alpha, &trans) };
                assert_eq!(sums, weighted_sums(&color, &alpha, &trans));
            }
        }
    }
}
