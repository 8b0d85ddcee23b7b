//! The fast path of the marcher: empty-space skipping over runs of active macrocells, and
//! packets of [`LANES`] samples (vector code, AVX2 + FMA when the CPU has them) with packet
//! shading and branch-free compositing. Tested against the reference path in
//! `tests/fast_path.rs`.

use super::march::{Composite, MarchInput, first_sample, reference_run};
use super::packet_composite::{LaneSums, composite_packet, mask_visible};
use super::ray_lights::RayLights;
use super::{RayStats, packet_shading_has_avx_form, shade_packet};
#[cfg(target_arch = "x86_64")]
use super::{shade_packet_avx, shade_packet_avx_call};
use crate::light::Light;
use crate::math::Vec3;
use crate::simd::{Avx2, Isa, Portable};
use crate::volume::{
    CellOccupancy, CellPacket, CellSampler, Grid, LANES, VolumeShading, Voxel, for_each_active_run,
};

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
/// the CPU has (AVX2 where available, checked at run time; portable code otherwise).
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
    if let Some(avx) = Avx2::detect() {
        // SAFETY: the token proves the CPU has the features the function is compiled for.
        return unsafe { fast_run_avx2(avx, input, sampler, t0, t1, acc, stats) };
    }
    if input.volume.shading.is_lit() {
        fast_run_packets::<T, Portable, true>(Portable, input, sampler, t0, t1, acc, stats)
    } else {
        fast_run_packets::<T, Portable, false>(Portable, input, sampler, t0, t1, acc, stats)
    }
}

/// The AVX2 instantiation of the sample loop.
///
/// # Safety
/// Compiled with [`AVX2_FEATURES`](crate::simd::AVX2_FEATURES); `avx` proves the CPU has them, so a caller holding the
/// token may call it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,bmi2,popcnt")]
unsafe fn fast_run_avx2<T: Voxel>(
    avx: Avx2,
    input: &MarchInput,
    sampler: &CellSampler<T>,
    t0: f32,
    t1: f32,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    // Lit and unlit volumes get loops of their own: the unlit loop then carries none of the
    // shading's values (fewer spills) and keeps no corners for gradients.
    if input.volume.shading.is_lit() {
        fast_run_packets::<T, Avx2, true>(avx, input, sampler, t0, t1, acc, stats)
    } else {
        fast_run_packets::<T, Avx2, false>(avx, input, sampler, t0, t1, acc, stats)
    }
}

/// The fast sample loop, [`LANES`] samples at a time (`isa`: the portable lane loops or the
/// explicit AVX2 kernels; `LIT`: the volume is lit, so packets get gradients and shading): positions
/// `l_origin + k * dl`, cells, trilinear values and table lookups for the whole packet as
/// vector code; a packet with no visible sample costs nothing more. Otherwise the packet is
/// shaded at once (when the volume is lit) and composited by [`composite_packet`], which stops
/// at the same sample as the scalar loop.
#[inline(always)]
fn fast_run_packets<T: Voxel, I: Isa, const LIT: bool>(
    isa: I,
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
    debug_assert_eq!(LIT, volume.shading.is_lit());
    let along = if LIT {
        RayLights::new(lights, ray, t0)
    } else {
        None
    };
    let lights: &[Light] = along.as_ref().map_or(lights, RayLights::as_slice);
    // Sample positions are needed by point lights and shadow queries only.
    let needs_positions = volume.shading == VolumeShading::PhongShadowed
        || lights.iter().any(|l| matches!(l, Light::Point { .. }));
    // Cell occupancy is tested when skipping is on and the bits cover this grid (they are
    // built for it, so they do; the check is what makes the unchecked test below sound).
    let skip_cells =
        input.ctx.accel.empty_space_skipping && volume.occupancy.covers(sampler.voxel_count());
    let occupancy = skip_cells.then_some(&volume.occupancy);
    // One packet for the whole run: each iteration replaces its cells and then its corners.
    let mut cells = CellPacket::default();
    // Colour sums per lane, added into `acc` when the run ends (or before a packet is
    // composited lane by lane at termination).
    let mut sums_in_memory = LaneSums::default();
    // Kept in memory (loaded and stored by visible packets only): held in registers through
    // the loop, they made the compiler spill the packet's other values (+27 instructions per
    // tested packet).
    let sums = std::hint::black_box(&mut sums_in_memory);
    let terminated = loop {
        // Lanes whose t is still before t1 (t grows with k, so they are a prefix), and their
        // cells. Cells the table cannot see hold only transparent samples: when no lane's
        // cell is occupied, the packet is skipped before any voxel is read (exact, see
        // `occupancy`). Like samples in skipped macrocells, these are not counted as taken.
        // SAFETY: the occupancy bits, when given, cover the sampler's voxels (`skip_cells`);
        // the offsets fit an i32 (`fast_run` is called only then).
        let (count, visible) = unsafe {
            locate(
                isa, sampler, occupancy, l_origin, dl, k, step, t1, &mut cells,
            )
        };
        if count == 0 {
            break false;
        }
        if !visible {
            if count < LANES {
                break false;
            }
            k += LANES as i64;
            continue;
        }
        let values = sampler.values_of(isa, &mut cells);
        let (mut color, mut alpha) = volume.table.lookup_lanes(isa, &values);
        if !mask_visible(isa, &mut alpha, count) {
            stats.volume_samples += count as u64;
            if count < LANES {
                break false;
            }
            k += LANES as i64;
            continue;
        }
        if LIT {
            // Shade the whole packet at once (vector code); transparent lanes are ignored below.
            let g = sampler.gradients(isa, &cells);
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
                    if let Some(avx) = isa.avx2()
                        && avx_shading
                    {
                        // SAFETY: the token proves the CPU has the function's features.
                        return unsafe {
                            shade_packet_avx_call(avx, volume, color, g, p, ray.dir, lights)
                        };
                    }
                    shade_packet(volume, color, g, p, ray.dir, lights)
                };
                shade_shadowed(input, lights, &shade, &p, &alpha, count, stats)
            } else {
                match isa.avx2() {
                    #[cfg(target_arch = "x86_64")]
                    Some(avx) if avx_shading => {
                        shade_packet_avx(avx, volume, color, g, p, ray.dir, lights)
                    }
                    _ => shade_packet(volume, color, g, p, ray.dir, lights),
                }
            };
        }
        if composite_packet(isa, volume, &color, &alpha, count, acc, sums, stats) {
            break true;
        }
        stats.volume_samples += count as u64;
        if count < LANES {
            break false;
        }
        k += LANES as i64;
    };
    sums.flush(acc);
    terminated
}

/// One packet's lanes before `t_end` (their count) and cells, and whether any of those cells
/// is occupied (always true without `occupancy`). The cells' fractions are filled only when
/// it is. With the AVX2 token, in explicit AVX2 code (positions kept in registers, the
/// fractions computed after the test), with the same bits as the portable steps.
///
/// # Safety
/// `occupancy`, when given, must cover the sampler's voxels; the sampler's offsets must fit an
/// i32.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) unsafe fn locate<T: Voxel, I: Isa>(
    isa: I,
    sampler: &CellSampler<T>,
    occupancy: Option<&CellOccupancy>,
    l_origin: Vec3,
    dl: Vec3,
    k: i64,
    step: f32,
    t_end: f32,
    cells: &mut CellPacket,
) -> (usize, bool) {
    #[cfg(target_arch = "x86_64")]
    if let Some(avx) = isa.avx2() {
        let (count, l) = packet_positions_avx(avx, l_origin, dl, k, step, t_end);
        if count == 0 {
            return (0, false);
        }
        // SAFETY: the offsets fit an i32 and the bits cover the voxels, as the caller
        // guarantees.
        unsafe {
            let located = sampler.cell_offsets_avx(avx, l, cells);
            let visible = occupancy.is_none_or(|o| o.any_occupied(cells.offsets(), count));
            if visible {
                sampler.fractions_avx(avx, located, cells);
            }
            return (count, visible);
        }
    }
    let (count, l) = packet_positions(l_origin, dl, k, step, t_end);
    if count == 0 {
        return (0, false);
    }
    sampler.cells_into(l, cells);
    // SAFETY: the offsets are cells of `sampler`, below its voxel count, which the bits cover.
    let visible = occupancy.is_none_or(|o| unsafe { o.any_occupied(cells.offsets(), count) });
    (count, visible)
}

/// The lattice positions `l_origin + (k + i) * dl` of a packet's lanes and how many of them
/// lie before `t_end` (`t = (k + i) * step` grows with `i`, so those are a prefix).
#[inline(always)]
fn packet_positions(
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

/// [`packet_positions`] in AVX, the positions left in registers: the lane indices as one
/// broadcast and add, the count as a compare, a mask and a population count (the compiler had
/// built the indices with a dozen lane inserts and blends). The same bits. Inlined into the
/// AVX2 kernels.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn packet_positions_avx(
    _: Avx2,
    l_origin: Vec3,
    dl: Vec3,
    k: i64,
    step: f32,
    t_end: f32,
) -> (usize, [std::arch::x86_64::__m256; 3]) {
    use std::arch::x86_64::*;
    // SAFETY: the token proves AVX2 and POPCNT; the load covers a whole [f32; 8] array.
    unsafe {
        let kf = if lane_indices_exact(k) {
            _mm256_add_ps(
                _mm256_set1_ps(k as f32),
                _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0),
            )
        } else {
            _mm256_loadu_ps(lane_indices(k).as_ptr())
        };
        let before = _mm256_cmp_ps::<_CMP_LT_OQ>(
            _mm256_mul_ps(kf, _mm256_set1_ps(step)),
            _mm256_set1_ps(t_end),
        );
        let count = _mm256_movemask_ps(before).count_ones() as usize;
        let p = |axis: usize| {
            _mm256_add_ps(
                _mm256_set1_ps(l_origin[axis]),
                _mm256_mul_ps(_mm256_set1_ps(dl[axis]), kf),
            )
        };
        (count, [p(0), p(1), p(2)])
    }
}

/// Below this magnitude a sample index and its lane offsets convert to f32 exactly.
const LANE_INDEX_EXACT: i64 = 1 << 24;

/// True when the lane indices of the packet at `k` are `k as f32 + i` exactly.
#[inline(always)]
fn lane_indices_exact(k: i64) -> bool {
    (-LANE_INDEX_EXACT..=LANE_INDEX_EXACT - LANES as i64).contains(&k)
}

/// The sample indices `(k + i) as f32` of a packet's lanes. That is a scalar i64 conversion
/// per lane; below 2^24 in magnitude it equals `k as f32 + i as f32` exactly (both operands
/// and the sum are integers a float holds), which is one conversion and a vector add.
#[inline(always)]
fn lane_indices(k: i64) -> [f32; LANES] {
    let mut kf = [0.0f32; LANES];
    if lane_indices_exact(k) {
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
    use crate::integrator::{Accel, LightGridCache, TraceContext};
    use crate::math::{Interval, Ray};
    use crate::with_grid;

    /// One segment marched run by run with the portable loop and with the AVX2 loop.
    fn march_both<T: Voxel>(
        token: Avx2,
        input: &MarchInput,
        grid: &Grid<T>,
    ) -> [(Composite, RayStats); 2] {
        let volume = input.volume;
        let sampler = CellSampler::new(grid, volume.lattice.cellsize());
        let lit = volume.shading.is_lit();
        let mut out = [(Composite::default(), RayStats::default()); 2];
        for (avx, (acc, stats)) in out.iter_mut().enumerate() {
            for_each_active_run(
                &volume.macrocells,
                &volume.lattice,
                input.ray,
                input.segment,
                |o| match (avx == 1, lit) {
                    // SAFETY: the token proves the CPU has the AVX2 kernels' features.
                    (true, _) => unsafe {
                        fast_run_avx2(token, input, &sampler, o.min, o.max, acc, stats)
                    },
                    (false, true) => fast_run_packets::<T, Portable, true>(
                        Portable, input, &sampler, o.min, o.max, acc, stats,
                    ),
                    (false, false) => fast_run_packets::<T, Portable, false>(
                        Portable, input, &sampler, o.min, o.max, acc, stats,
                    ),
                },
            );
        }
        out
    }

    /// The portable sample loop (what CPUs without AVX2 run, never reached by the renders on
    /// this machine) and the AVX2 loop give the same bits, counts included, ray by ray, on
    /// shipped scenes with u16, u8 and f32 voxels, lit and unlit.
    #[test]
    fn portable_and_avx2_marchers_agree_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = Avx2::detect() {
            let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
            let mut marched = 0;
            for name in ["head", "hydrogen", "eroded-cube", "fireball"] {
                let scene = crate::io::load_scene(&examples.join(format!("{name}.toml")))
                    .unwrap()
                    .scene;
                let camera = scene.camera.with_aspect(1.0);
                let cache = LightGridCache::new();
                let ctx = TraceContext {
                    scene: &scene,
                    accel: Accel::ALL,
                    light_grids: &cache,
                };
                for j in 0..24 {
                    for i in 0..24 {
                        let (u, v) = ((i as f32 + 0.5) / 12.0 - 1.0, 1.0 - (j as f32 + 0.5) / 12.0);
                        let ray: Ray = camera.ray(u, v);
                        for (volume_index, volume, segment) in
                            scene.volumes_along(ray, Interval::POSITIVE)
                        {
                            let input = MarchInput {
                                volume,
                                volume_index,
                                ray: &ray,
                                segment,
                                ctx: &ctx,
                            };
                            let [portable, avx] =
                                with_grid!(&volume.data, grid => march_both(token, &input, grid));
                            assert_eq!(portable, avx, "{name}: pixel ({i}, {j})");
                            marched += usize::from(portable.1.volume_samples > 0);
                        }
                    }
                }
            }
            assert!(marched > 500, "only {marched} segments took samples");
        }
    }

    #[test]
    fn avx_packet_positions_equal_the_portable_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = Avx2::detect() {
            let (origin, dl) = (Vec3::new(-3.25, 17.5, 0.125), Vec3::new(0.31, -0.07, 0.45));
            // Small and huge sample indices (past 2^24 the lanes convert one by one), and run
            // ends inside, before and after the packet.
            for k in [-40, 0, 7, 1000, (1 << 24) - 9, (1 << 24) - 3, 1 << 30] {
                let step = 0.37;
                let t0 = k as f32 * step;
                for t_end in [t0 - 1.0, t0 + 0.1, t0 + 1.2, t0 + 2.9, t0 + 100.0] {
                    let portable = packet_positions(origin, dl, k, step, t_end);
                    let mut l = [[0.0f32; LANES]; 3];
                    let (count, p) = packet_positions_avx(token, origin, dl, k, step, t_end);
                    // SAFETY: the token proves AVX; each store covers a row.
                    unsafe {
                        for (row, p) in l.iter_mut().zip(p) {
                            std::arch::x86_64::_mm256_storeu_ps(row.as_mut_ptr(), p);
                        }
                    }
                    assert_eq!((count, l), portable, "k {k}, t_end {t_end}");
                }
            }
        }
    }
}
