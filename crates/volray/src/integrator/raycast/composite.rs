//! The composite sink and the march that uses it: emission-absorption front to back (the
//! "under" operator), with Phong or Lambert shading from gradients and optional
//! self-shadowing. Reference samples composite one by one with the exact transfer function;
//! packets take the table, packet shading and the branch-free packet compositing of
//! [`packet_composite`](super::packet_composite), which stops at the same sample.

use super::march::{Composite, MarchInput};
use super::packet_composite::{LaneSums, composite_packet, mask_visible};
use super::ray_lights::RayLights;
use crate::integrator::segments::{PacketFronts, SampleFront, transparent_skip};
#[cfg(target_arch = "x86_64")]
use crate::integrator::shade_packet_avx2;
use crate::integrator::walk::{PacketRun, Sink, Skip, Walk, sample_offset, sample_t};
use crate::integrator::{RayStats, shade_packet};
use crate::light::Light;
use crate::math::{Ray, Vec3};
use crate::simd::Isa;
use crate::volume::{
    CellPacket, CellSampler, Grid, LANES, PreintegratedTable, Volume, VolumeShading, Voxel, sampler,
};
use crate::with_grid;

/// Marches `input.segment`, compositing into `acc`. Returns true when the opacity passed the
/// volume's termination.
///
/// Samples sit on a global grid `t = k * world_step` with `t` in `[segment.min, segment.max)`,
/// so the pieces of one ray (split at surfaces or at other volumes) sample consistently and
/// never twice. The walk and the skipping are [`Walk`]'s; what a sample does is this
/// sink's.
///
/// Kept out of line (one call per volume segment): inlined into the tracer, its walk's loop
/// keeps less in registers, about 1% more instructions per sample.
#[inline(never)]
pub fn march(input: &MarchInput, acc: &mut Composite, stats: &mut RayStats) -> bool {
    let walk = Walk {
        volume: input.volume,
        ray: input.ray,
        segment: input.segment,
        accel: input.ctx.accel,
        avx: input.ctx.avx,
        offset: sample_offset(input.volume, input.ctx.jitter),
        continues: input.continues,
    };
    composite_walk(&walk, input, acc, stats)
}

/// `walk` into the composite sink of the volume's kind (lit or unlit).
fn composite_walk(
    walk: &Walk,
    input: &MarchInput,
    acc: &mut Composite,
    stats: &mut RayStats,
) -> bool {
    let material = &input.volume.material;
    with_grid!(&input.volume.data, grid => {
        match (material.shading().is_lit(), material.preintegrated()) {
            (true, false) => walk.run(grid, &mut CompositeSink::<true, false>::new(input, acc, stats)),
            (false, false) => walk.run(grid, &mut CompositeSink::<false, false>::new(input, acc, stats)),
            (true, true) => walk.run(grid, &mut CompositeSink::<true, true>::new(input, acc, stats)),
            (false, true) => walk.run(grid, &mut CompositeSink::<false, true>::new(input, acc, stats)),
        }
    })
}

/// Composites the samples of one march into `acc`. `LIT`: the volume is lit, so samples get
/// gradients and shading (lit and unlit volumes get walks of their own: the unlit one then
/// carries none of the shading's values and keeps no corners for gradients). `PRE`:
/// pre-integrated classification, each sample the segment from the sample before it (the
/// first sample of a run, with no sample before it, the segment of its own value).
pub(super) struct CompositeSink<'a, const LIT: bool, const PRE: bool> {
    input: &'a MarchInput<'a>,
    acc: &'a mut Composite,
    stats: &'a mut RayStats,
    /// A run's colour sums per lane (see [`CompositeRun`]), empty between runs.
    sums: LaneSums,
    /// The lights as the current run's samples see them, when they differ from the scene's
    /// (a headlight becomes a light along the ray).
    along: Option<RayLights>,
    /// `PRE`: the front of the next reference sample's segment.
    front: SampleFront,
}

impl<'a, const LIT: bool, const PRE: bool> CompositeSink<'a, LIT, PRE> {
    /// The sink of `input`'s march, compositing into `acc` and counting into `stats`.
    pub(super) fn new(
        input: &'a MarchInput<'a>,
        acc: &'a mut Composite,
        stats: &'a mut RayStats,
    ) -> Self {
        debug_assert_eq!(LIT, input.volume.material.shading().is_lit());
        CompositeSink {
            input,
            acc,
            stats,
            sums: LaneSums::default(),
            along: None,
            front: SampleFront::default(),
        }
    }
}

impl<const LIT: bool, const PRE: bool> Sink for CompositeSink<'_, LIT, PRE> {
    type Run<'r>
        = CompositeRun<'r, LIT, PRE>
    where
        Self: 'r;

    /// Transparent samples add nothing "under" the composite; pre-integrated samples need
    /// their neighbours at the ends of each run.
    #[inline]
    fn skip(&self) -> Skip {
        transparent_skip(PRE)
    }

    #[inline]
    fn cut(&mut self) {
        self.front.reset();
    }

    #[inline]
    fn continues(&mut self, before: f32) {
        self.front.continues(before);
    }

    #[inline]
    fn sample<T: Voxel>(&mut self, grid: &Grid<T>, _: f32, p: Vec3, l: Vec3, value: f32) -> bool {
        let volume = self.input.volume;
        self.stats.volume_samples += 1;
        let (color, alpha) = self.front.classify(volume, PRE, value);
        if alpha == 0.0 {
            return false;
        }
        let needs_gradient = LIT || volume.material.gradient_opacity().is_some();
        let g = needs_gradient.then(|| {
            let lattice = &volume.lattice;
            let filter = volume.material.filter();
            let g = sampler::reconstruct_gradient(grid, l, lattice.cellsize(), filter);
            lattice.world_from_local(g)
        });
        // The gradient opacity curve scales the sample's opacity by its gradient magnitude.
        let alpha = match (volume.material.gradient_opacity(), g) {
            (Some(curve), Some(g)) => alpha * curve.at(g.length()),
            _ => alpha,
        };
        let shaded = match g {
            Some(g) if LIT => self.input.shade(color, g, p, self.stats),
            _ => color,
        };
        self.acc.add(shaded, alpha);
        self.acc.opacity > volume.material.termination()
    }

    #[inline(always)]
    fn begin_run(&mut self, t0: f32) -> CompositeRun<'_, LIT, PRE> {
        let input = self.input;
        let volume = input.volume;
        let scene_lights = &input.ctx.scene.lights;
        if LIT {
            self.along = RayLights::new(scene_lights, input.ray, t0);
        }
        let lights: &[Light] = self
            .along
            .as_ref()
            .map_or(scene_lights, RayLights::as_slice);
        // Sample positions are needed by point lights and shadow queries only.
        let needs_positions = volume.material.shading() == VolumeShading::PhongShadowed
            || lights.iter().any(|l| matches!(l, Light::Point { .. }));
        CompositeRun {
            input,
            volume,
            ray: input.ray,
            lights,
            acc: *self.acc,
            stats: *self.stats,
            out: (&mut *self.acc, &mut *self.stats),
            needs_positions,
            preintegrated: PRE.then(|| volume.preintegrated_table()),
            fronts: PacketFronts::new(
                volume,
                t0,
                sample_offset(volume, input.ctx.jitter),
                self.front.take(),
            ),
            // Kept in memory (loaded and stored by visible packets only): held in registers
            // through the loop, the sums made the compiler spill the packet's other values.
            sums: std::hint::black_box(&mut self.sums),
        }
    }
}

/// The composite sink over one run of packets. `volume`, `ray` and `lights` repeat what
/// `input` leads to, taken once per run so that the packet loop does not follow the pointers
/// for each packet.
pub(super) struct CompositeRun<'r, const LIT: bool, const PRE: bool> {
    input: &'r MarchInput<'r>,
    /// The compositing state and the counters over the run, as values: the loop then keeps them
    /// in registers, and no store to them can alias what the loop reads through pointers (the
    /// volume, the lights, the lane sums). Written back to `out` when the run ends.
    acc: Composite,
    stats: RayStats,
    out: (&'r mut Composite, &'r mut RayStats),
    volume: &'r Volume,
    ray: &'r Ray,
    /// The lights as this run's samples see them.
    lights: &'r [Light],
    needs_positions: bool,
    /// `PRE`: the volume's pre-integrated table.
    preintegrated: Option<&'r PreintegratedTable>,
    /// `PRE`: the fronts of the packets' segments.
    fronts: PacketFronts,
    /// Colour sums per lane, added into `acc` when the run ends (or before a packet is
    /// composited lane by lane at termination).
    sums: &'r mut LaneSums,
}

impl<const LIT: bool, const PRE: bool> PacketRun for CompositeRun<'_, LIT, PRE> {
    /// Table lookups for the whole packet as vector code; a packet with no visible sample
    /// costs nothing more. Otherwise the packet is shaded at once (when the volume is lit) and
    /// composited by [`composite_packet`], which stops at the same sample as the scalar loop.
    #[inline(always)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        isa: I,
        sampler: &CellSampler<'_, 'id, T>,
        cells: &CellPacket<'id>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> bool {
        let (input, volume, ray) = (self.input, self.volume, self.ray);
        let (mut color, mut alpha) = match self.preintegrated {
            Some(table) if PRE => {
                let front = self.fronts.packet(volume, ray, sampler, values, k, count);
                table.lookup_lanes(isa, &volume.table, &front, values)
            }
            _ => volume.table.lookup_lanes(isa, values),
        };
        if !mask_visible(isa, &mut alpha, count) {
            self.stats.volume_samples += count as u64;
            return false;
        }
        if LIT {
            let lights = self.lights;
            // Shade the whole packet at once (vector code); transparent lanes are ignored below.
            let g = volume
                .lattice
                .world_from_local_lanes(sampler.gradients(isa, cells));
            let mut p = [[0.0f32; LANES]; 3];
            if self.needs_positions {
                let step = volume.world_step;
                let offset = sample_offset(volume, input.ctx.jitter);
                for i in 0..LANES {
                    let t = sample_t(k + i as i64, offset, step);
                    for axis in 0..3 {
                        p[axis][i] = ray.origin[axis] + t * ray.dir[axis];
                    }
                }
            }
            color = if volume.material.shading() == VolumeShading::PhongShadowed {
                // Shaded once per light through a closure (an out-of-line AVX2 call).
                let shade = |lights: &[Light]| {
                    #[cfg(target_arch = "x86_64")]
                    if let Some(avx) = isa.avx2() {
                        // SAFETY: the token proves the CPU has the function's features.
                        return unsafe {
                            shade_packet_avx2(avx, volume, color, g, p, ray.dir, lights)
                        };
                    }
                    shade_packet(isa, volume, color, g, p, ray.dir, lights)
                };
                shade_shadowed(input, lights, &shade, &p, &alpha, count, &mut self.stats)
            } else {
                shade_packet(isa, volume, color, g, p, ray.dir, lights)
            };
        }
        let (acc, stats) = (&mut self.acc, &mut self.stats);
        if composite_packet(isa, volume, &color, &alpha, count, acc, self.sums, stats) {
            return true;
        }
        self.stats.volume_samples += count as u64;
        false
    }

    #[inline(always)]
    fn finish(mut self) {
        self.sums.flush(&mut self.acc);
        *self.out.0 = self.acc;
        *self.out.1 = self.stats;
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
    use crate::integrator::{Accel, LightGridCache, TraceContext};
    use crate::math::Interval;
    use crate::simd::Avx2;

    /// One segment marched with the portable kernels and with the AVX2 kernels.
    fn march_both(token: Avx2, input: &MarchInput) -> [(Composite, RayStats); 2] {
        let mut out = [(Composite::default(), RayStats::default()); 2];
        for (avx, (acc, stats)) in [None, Some(token)].into_iter().zip(out.iter_mut()) {
            let walk = Walk {
                volume: input.volume,
                ray: input.ray,
                segment: input.segment,
                accel: Accel::ALL,
                avx,
                offset: 0.0,
                continues: false,
            };
            composite_walk(&walk, input, acc, stats);
        }
        out
    }

    /// The portable sample loop (what CPUs without AVX2 run, which renders on an AVX2 CPU never
    /// reach) and the AVX2 loop give the same bits, counts included, ray by ray, on shipped
    /// scenes with u16, u8 and f32 voxels, lit and unlit, plain and pre-integrated.
    #[test]
    fn portable_and_avx2_marchers_agree_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if let Some(token) = Avx2::detect() {
            let examples = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
            let mut marched = 0;
            for name in [
                "head",
                "hydrogen",
                "eroded-cube",
                "fireball",
                "shells-preintegrated",
            ] {
                let scene = crate::io::load_scene(&examples.join(format!("{name}.toml")))
                    .unwrap()
                    .scene;
                let camera = scene.camera.with_aspect(1.0);
                let cache = LightGridCache::new();
                let ctx = TraceContext::new(&scene, Accel::ALL, &cache);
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
                                continues: false,
                            };
                            let [portable, avx] = march_both(token, &input);
                            assert_eq!(portable, avx, "{name}: pixel ({i}, {j})");
                            marched += usize::from(portable.1.volume_samples > 0);
                        }
                    }
                }
            }
            assert!(marched > 500, "only {marched} segments took samples");
        }
    }
}
