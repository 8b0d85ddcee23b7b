//! The one walk of a ray segment through a volume, shared by every use of volume samples (the
//! composite marcher, shadow rays, and the modes to come): the global sample grid
//! (`t = k * world_step`), the runs of macrocells that skipping leaves, and the samples
//! themselves, either one at a time with the reference kernels (world position, plain
//! trilinear sampler) or in packets of [`LANES`] with the fast ones (cell sampler, portable or
//! AVX2). What a sample does is the [`Sink`]'s: the walk knows no colours, opacities or lights.
//!
//! This follows pbrt-v4's single tracking loop with a callback and Open VKL's interval
//! iterators: a new way of using samples is a new sink, not a new loop.

use super::Accel;
use crate::math::{Interval, Ray, Vec3};
use crate::simd::{Avx2, F32x8, Isa, Portable};
use crate::volume::{
    CellOccupancy, CellPacket, CellSampler, Grid, LANES, MacrocellIter, Volume, Voxel,
    for_each_active_run, sampler,
};

/// What a sink lets the walk leave out without sampling it; a closed set that grows with the
/// modes (a maximum-intensity projection skips what lies below its running maximum, an
/// isosurface what cannot cross its iso-value).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Skip {
    /// Space the volume's transfer function makes transparent: macrocells whose value range
    /// it maps to zero opacity, and packets whose cells its table cannot see. Exact for a sink
    /// that ignores zero-opacity samples (compositing, absorption).
    Transparent,
    /// The same space, for a sink whose samples stand for the segment from the sample before
    /// (pre-integrated classification): each run of macrocells is widened by one sample at
    /// each end, so that its first sample gives the front value of the next and its last one
    /// closes the segment that leaves the run, and runs that then touch are merged; no packet
    /// is left out inside a run. Exact: the values at both ends of a segment outside the
    /// widened runs lie in the padded ranges of transparent macrocells that meet, whose union
    /// is a transparent interval, so the segment's values are transparent too.
    TransparentSegments,
    /// Macrocells whose value range cannot change the sink's answer ([`Sink::may_change`],
    /// asked as the walk reaches each macrocell, since the answer changes along the ray: a
    /// running maximum only grows).
    Range,
    /// Nothing: every sample of the segment reaches the sink.
    Nothing,
}

/// What a walk feeds: each sample (reference kernels) or each packet (fast kernels). Every
/// method returns true to stop the walk (the ray terminated, the light is blocked, ...).
pub(super) trait Sink {
    /// What the walk may skip for this sink (when the walk skips at all,
    /// [`Accel::empty_space_skipping`]).
    fn skip(&self) -> Skip;

    /// The state a sink keeps over one run of consecutive samples of the fast path (a run ends
    /// where skipped space begins).
    type Run<'r>: PacketRun
    where
        Self: 'r;

    /// One sample of the reference path: grid sample `t` along the ray ([`sample_t`], the
    /// distance the packets give their lanes), at world position `p`, lattice coordinates
    /// `l`, with the reconstructed `value` (`grid` for what else the sink needs, such as a
    /// gradient).
    fn sample<T: Voxel>(&mut self, grid: &Grid<T>, t: f32, p: Vec3, l: Vec3, value: f32) -> bool;

    /// Starts a run of fast samples at `t0`.
    fn begin_run(&mut self, t0: f32) -> Self::Run<'_>;

    /// For [`Skip::Range`]: whether samples with values in `[lo, hi]` could change what the
    /// sink has found so far.
    #[inline]
    fn may_change(&self, _lo: f32, _hi: f32) -> bool {
        true
    }

    /// For [`Skip::Range`]: the walk passed over the macrocell spanning `t` (value range
    /// `[lo, hi]`) without sampling it. Returns true to stop the walk.
    #[inline]
    fn skipped(&mut self, _lo: f32, _hi: f32, _t: Interval) -> bool {
        false
    }

    /// The next sample does not continue the last one: the walk jumps over cut-away space (a
    /// crop region or the clip sphere) to the next kept piece, or over skipped space to the
    /// next run of [`Skip::TransparentSegments`].
    #[inline]
    fn cut(&mut self) {}

    /// The walk's first sample continues one it does not take, of value `before`, one step
    /// earlier ([`Walk::continues`]): a sink whose samples stand for the segment from the
    /// sample before takes it as the first one's front. Called before any sample.
    #[inline]
    fn continues(&mut self, _before: f32) {}
}

/// A sink's state over one run of packets.
pub(super) trait PacketRun {
    /// A packet whose cells the walk located (at least one of them occupied) and whose
    /// trilinear `values` it reconstructed: lanes `k .. k + count` of the sample grid (`count`
    /// is less than [`LANES`] only for the run's last packet; the lanes past it are garbage).
    /// Returns true to stop the walk.
    #[allow(clippy::too_many_arguments)]
    fn packet<'id, T: Voxel, I: Isa>(
        &mut self,
        isa: I,
        sampler: &CellSampler<'_, 'id, T>,
        cells: &CellPacket<'id>,
        values: &[f32; LANES],
        k: i64,
        count: usize,
    ) -> bool;

    /// Ends the run (flushes what the run kept per lane).
    fn finish(self);

    /// For [`Skip::Range`]: whether samples with values in `[lo, hi]` could change what the
    /// sink has found so far (asked once per packet, from the bricks its cells lie in).
    #[inline(always)]
    fn may_change(&self, _lo: f32, _hi: f32) -> bool {
        true
    }

    /// For [`Skip::Range`]: the walk passed over the packet of samples `t` (first and last
    /// lane's), all with values in `[lo, hi]`, without reconstructing them. Returns true to
    /// stop the walk.
    #[inline(always)]
    fn skipped(&mut self, _lo: f32, _hi: f32, _t: Interval) -> bool {
        false
    }
}

/// One walk: the volume, the ray, the part of it to sample (clipped to the box and the clip
/// planes), the optimizations in use, and the vector kernels (`None`: the portable ones).
#[derive(Clone, Copy, Debug)]
pub(super) struct Walk<'a> {
    /// The volume.
    pub volume: &'a Volume,
    /// The ray (unit direction).
    pub ray: &'a Ray,
    /// The segment `[min, max)` to sample.
    pub segment: Interval,
    /// Optimizations.
    pub accel: Accel,
    /// The AVX2 kernels, when the CPU has them.
    pub avx: Option<Avx2>,
    /// Where the sample grid sits, as a fraction of a step in `[0, 1)`: samples at
    /// `t = (k + offset) * world_step`. 0 but for a jittered volume ([`sample_offset`]).
    pub offset: f32,
    /// The first sample of `segment` continues the sample one step before it, which lies
    /// outside (a brick's segment inside the whole volume's walk,
    /// [`continues_before`](super::continuation::continues_before)): the sink hears that
    /// sample's value ([`Sink::continues`]).
    pub continues: bool,
}

impl Walk<'_> {
    /// Samples `[segment.min, segment.max)` into `sink`, skipping what the optimizations allow;
    /// true when the sink stopped the walk.
    ///
    /// Samples sit on a global grid `t = k * world_step`, so the pieces of one ray (split at
    /// surfaces, other volumes or skipped space) sample consistently and never twice.
    pub(super) fn run<T: Voxel, S: Sink>(&self, grid: &Grid<T>, sink: &mut S) -> bool {
        if !self.volume.material.has_cuts() {
            return self.run_piece(grid, sink);
        }
        let kept = self.volume.kept_pieces(self.ray, self.segment);
        for (i, &segment) in kept.as_slice().iter().enumerate() {
            if i > 0 {
                sink.cut();
            }
            // Only a piece that begins where the segment does continues what lies before.
            let continues = self.continues && segment.min == self.segment.min;
            if (Walk {
                segment,
                continues,
                ..*self
            })
            .run_piece(grid, sink)
            {
                return true;
            }
        }
        false
    }

    /// [`Walk::run`] over one kept piece, `self.segment`.
    fn run_piece<T: Voxel, S: Sink>(&self, grid: &Grid<T>, sink: &mut S) -> bool {
        let volume = self.volume;
        if !(self.accel.fast_sampling || self.accel.empty_space_skipping) {
            if self.continues {
                sink.continues(self.reference_before(grid));
            }
            return self.samples(grid, self.segment.min, self.segment.max, sink);
        }
        CellSampler::with(grid, volume.lattice.cellsize(), |sampler| {
            self.fast_runs(grid, &sampler, sink)
        })
    }

    /// [`Walk::run`] with the optimizations: the runs skipping leaves, each in packets or
    /// with the reference kernels.
    #[inline(always)]
    fn fast_runs<T: Voxel, S: Sink>(
        &self,
        grid: &Grid<T>,
        sampler: &CellSampler<'_, '_, T>,
        sink: &mut S,
    ) -> bool {
        let volume = self.volume;
        // Packets index voxels with i32 lanes and reconstruct trilinear values only; larger
        // lattices (over 2^31 voxels), the other filters and gradient opacity take the
        // reference kernels.
        let packets = self.accel.fast_sampling
            && sampler.packets_fit_i32()
            && !volume.material.needs_reference_kernels();
        let skip = self.skip(sink);
        if self.continues {
            // The value the whole volume's walk gave the sample before, by the same kernel.
            let before = if packets {
                let k = first_sample(self.segment.min, volume.world_step, self.offset) - 1;
                sampler.value(&sampler.cell(self.lattice_line().at(k, self.offset)))
            } else {
                self.reference_before(grid)
            };
            sink.continues(before);
        }
        let run = |t0: f32, t1: f32, sink: &mut S| {
            if packets {
                self.packets(sampler, t0, t1, sink)
            } else {
                self.samples(grid, t0, t1, sink)
            }
        };
        match skip {
            Skip::Nothing => run(self.segment.min, self.segment.max, sink),
            Skip::Transparent => for_each_active_run(
                &volume.macrocells,
                &volume.lattice,
                self.ray,
                self.segment,
                |o| run(o.min, o.max, sink),
            ),
            Skip::TransparentSegments => self.widened_runs(sink, run),
            Skip::Range => self.range_runs(sink, run),
        }
    }

    /// [`Skip::TransparentSegments`]: the active runs, each widened by one step at both ends
    /// (within the segment) and merged where they then touch; the sink hears
    /// [`Sink::cut`] before each, as its first sample does not continue the last one taken.
    #[inline(always)]
    fn widened_runs<S: Sink>(
        &self,
        sink: &mut S,
        mut run: impl FnMut(f32, f32, &mut S) -> bool,
    ) -> bool {
        let volume = self.volume;
        let step = volume.world_step;
        let segment = self.segment;
        let mut pending: Option<Interval> = None;
        // A run that begins the segment follows nothing skipped: what the sink was told
        // of the sample before (`Sink::continues`), if anything, stays.
        let mut flush = |p: Interval, sink: &mut S| {
            if p.min > segment.min {
                sink.cut();
            }
            run(p.min, p.max, sink)
        };
        let stopped = for_each_active_run(
            &volume.macrocells,
            &volume.lattice,
            self.ray,
            segment,
            |o| {
                let wide = Interval::new(
                    (o.min - step).max(segment.min),
                    (o.max + step).min(segment.max),
                );
                match pending {
                    Some(p) if wide.min <= p.max => {
                        pending = Some(Interval::new(p.min, wide.max));
                        false
                    }
                    Some(p) => {
                        pending = Some(wide);
                        flush(p, sink)
                    }
                    None => {
                        pending = Some(wide);
                        false
                    }
                }
            },
        );
        stopped || pending.is_some_and(|p| flush(p, sink))
    }

    /// [`Skip::Range`]: the macrocells along the segment, each skipped when the sink says
    /// its value range cannot change its answer (exact: the padded range bounds every sample
    /// inside). Consecutive macrocells that may change it form one run, sampled when the next
    /// skip begins or the segment ends: their question was asked before the samples of the
    /// run ahead of them were taken, which only makes it ask for more (the answer counts fewer
    /// samples), so a skip is decided on every sample before it. Inside a run the fast path
    /// asks finer bricks per packet ([`PacketRun::may_change`]).
    #[inline(always)]
    fn range_runs<S: Sink>(
        &self,
        sink: &mut S,
        mut run: impl FnMut(f32, f32, &mut S) -> bool,
    ) -> bool {
        let volume = self.volume;
        let mut pending: Option<Interval> = None;
        for span in MacrocellIter::new(&volume.macrocells, &volume.lattice, self.ray, self.segment)
        {
            let (lo, hi) = volume.macrocells.range(span.index);
            if sink.may_change(lo, hi) {
                pending = Some(pending.map_or(span.t, |p| Interval::new(p.min, span.t.max)));
                continue;
            }
            if let Some(p) = pending.take() {
                if run(p.min, p.max, sink) {
                    return true;
                }
                // The run's samples may have made this macrocell worth sampling after all.
                if sink.may_change(lo, hi) {
                    pending = Some(span.t);
                    continue;
                }
            }
            if sink.skipped(lo, hi, span.t) {
                return true;
            }
        }
        pending.is_some_and(|p| run(p.min, p.max, sink))
    }

    /// What this walk skips for `sink`: the sink's query when skipping is on, else nothing.
    #[inline(always)]
    fn skip<S: Sink>(&self, sink: &S) -> Skip {
        if self.accel.empty_space_skipping {
            sink.skip()
        } else {
            Skip::Nothing
        }
    }

    /// The line of the fast path's sample positions, in the volume's grid.
    fn lattice_line(&self) -> LatticeLine {
        let volume = self.volume;
        // Positions in the whole lattice's coordinates, then moved into a brick's own
        // (`BrickFrame`: exact, so a brick samples what the whole volume does).
        let (frame, shift) = volume.sample_frame();
        LatticeLine {
            origin: frame.lattice_from_world(self.ray.origin),
            step: volume
                .lattice
                .lattice_step(self.ray.dir * volume.world_step),
            shift,
        }
    }

    /// The reference sample one step before the segment's first: what the reference kernels
    /// give it.
    fn reference_before<T: Voxel>(&self, grid: &Grid<T>) -> f32 {
        let step = self.volume.world_step;
        let k = first_sample(self.segment.min, step, self.offset) - 1;
        let l = self
            .volume
            .lattice_coords(self.ray.at(sample_t(k, self.offset, step)));
        sampler::reconstruct(grid, l, self.volume.material.filter())
    }

    /// The reference samples `k * world_step` in `[t0, t1)`: each from its world position,
    /// with the plain trilinear sampler.
    fn samples<T: Voxel, S: Sink>(&self, grid: &Grid<T>, t0: f32, t1: f32, sink: &mut S) -> bool {
        let step = self.volume.world_step;
        let filter = self.volume.material.filter();
        let mut k = first_sample(t0, step, self.offset);
        loop {
            let t = sample_t(k, self.offset, step);
            if t >= t1 {
                return false;
            }
            k += 1;
            let p = self.ray.at(t);
            let l = self.volume.lattice_coords(p);
            if sink.sample(grid, t, p, l, sampler::reconstruct(grid, l, filter)) {
                return true;
            }
        }
    }

    /// The fast samples in `[t0, t1)`, with the AVX2 kernels when the walk has them.
    #[inline]
    fn packets<T: Voxel, S: Sink>(
        &self,
        sampler: &CellSampler<'_, '_, T>,
        t0: f32,
        t1: f32,
        sink: &mut S,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = self.avx {
            // SAFETY: the token proves the CPU has the features the function is compiled for.
            return unsafe { self.packets_avx2(avx, sampler, t0, t1, sink) };
        }
        self.packets_with(Portable, sampler, t0, t1, sink)
    }

    /// The AVX2 instantiation of the packet loop, with the sink's packet code inlined.
    ///
    /// # Safety
    /// Compiled with [`AVX2_FEATURES`](crate::simd::AVX2_FEATURES); `avx` proves the CPU has
    /// them, so a caller holding the token may call it.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi2,popcnt")]
    unsafe fn packets_avx2<T: Voxel, S: Sink>(
        &self,
        avx: Avx2,
        sampler: &CellSampler<'_, '_, T>,
        t0: f32,
        t1: f32,
        sink: &mut S,
    ) -> bool {
        self.packets_with(avx, sampler, t0, t1, sink)
    }

    /// The packet loop of one run: positions along the [`LatticeLine`], cells, the occupancy test
    /// (a packet whose cells the table cannot see holds only transparent samples and is
    /// skipped before any voxel is read: exact, see `occupancy`), then values, handed to the
    /// sink's run.
    #[inline(always)]
    fn packets_with<T: Voxel, I: Isa, S: Sink>(
        &self,
        isa: I,
        sampler: &CellSampler<'_, '_, T>,
        t0: f32,
        t1: f32,
        sink: &mut S,
    ) -> bool {
        let volume = self.volume;
        let step = volume.world_step;
        let line = self.lattice_line();
        let offset = self.offset;
        let mut k = first_sample(t0, step, offset);
        // Cell occupancy is tested when skipping is on and the bits cover this grid (they are
        // built for it, so they do; the check is what makes the unchecked test below sound).
        let skip = self.skip(sink);
        // Segments (pre-integration) skip a packet of unoccupied cells when the sample before
        // it lies in an unoccupied cell too, and only at steps of at most one cell per axis:
        // consecutive samples then lie in cells that share a corner, so the values of each
        // segment lie in the union of two transparent cell ranges that meet, a transparent
        // interval. Longer steps can leap over an occupied cell between two samples.
        let segments = skip == Skip::TransparentSegments;
        let skip_cells = (skip == Skip::Transparent
            || (segments && line.step.abs().max_element() <= 1.0))
            && volume.occupancy.covers(sampler.voxel_count());
        let occupancy = skip_cells.then_some(&volume.occupancy);
        let bricks = (skip == Skip::Range).then(|| volume.range_bricks());
        let mut run = sink.begin_run(t0);
        // One packet for the whole run: each iteration replaces its cells and then its corners.
        let mut cells = CellPacket::default();
        let stopped = loop {
            // Lanes whose t is still before t1 (t grows with k, so they are a prefix), and
            // their cells. Like samples in skipped macrocells, the lanes of a skipped packet are
            // not counted as taken.
            // SAFETY: the occupancy bits, when given, cover the sampler's voxels
            // (`skip_cells`); the offsets fit an i32 (`run` takes packets only then).
            let before = segments.then(|| line.at(k - 1, offset));
            let (count, visible) = unsafe {
                locate(
                    isa, sampler, occupancy, before, line, k, offset, step, t1, &mut cells,
                )
            };
            if count == 0 {
                break false;
            }
            let mut wanted = visible;
            // Range skipping: the bricks between the first and the last lane's cells bound
            // every value of the packet (its samples lie on a segment between the two).
            if let Some(bricks) = bricks.filter(|_| visible) {
                let (lo, hi) = bricks.range_between(cells.base_of(0), cells.base_of(count - 1));
                if !run.may_change(lo, hi) {
                    wanted = false;
                    let last = k + count as i64 - 1;
                    let t = Interval::new(sample_t(k, offset, step), sample_t(last, offset, step));
                    if run.skipped(lo, hi, t) {
                        break true;
                    }
                }
            }
            if wanted {
                let values = sampler.values_of(isa, &mut cells);
                if run.packet(isa, sampler, &cells, &values, k, count) {
                    break true;
                }
            }
            if count < LANES {
                break false;
            }
            k += LANES as i64;
        };
        run.finish();
        stopped
    }
}

/// The fast path's sample positions along a ray: sample `k` of the grid (offset by `offset`
/// of a step) lies at `origin + step * (k + offset) - shift` in the volume's grid, where
/// `origin` and `step` are in the whole lattice's coordinates and `shift` moves them into a
/// brick's own.
#[derive(Clone, Copy, Debug)]
struct LatticeLine {
    origin: Vec3,
    step: Vec3,
    shift: Vec3,
}

impl LatticeLine {
    /// Sample `k`'s position, by the same sum the packet lanes make.
    #[inline(always)]
    fn at(&self, k: i64, offset: f32) -> Vec3 {
        self.origin + self.step * (k as f32 + offset) - self.shift
    }
}

/// Index of the first grid sample at or after `t`: the first `k` whose [`sample_t`] is not
/// below `t`. The quotient `t / step` rounds either way, so the index is settled against the
/// product that ends a piece (`sample_t(k) < t_end`): pieces of a ray that meet at `t` (runs,
/// or the bricks of a split volume) then share no sample and miss none.
#[inline]
pub(super) fn first_sample(t: f32, step: f32, offset: f32) -> i64 {
    let mut k = (t / step - offset).ceil() as i64;
    // Past 2^40 the index saturates or the grid's spacing is below a float's: no settling.
    if !t.is_finite() || k.unsigned_abs() > 1 << 40 {
        return k;
    }
    // A step or two at most: the quotient is within an ulp or so of the index.
    for _ in 0..4 {
        if sample_t(k, offset, step) < t {
            k += 1;
        } else if sample_t(k - 1, offset, step) >= t {
            k -= 1;
        } else {
            break;
        }
    }
    k
}

/// The ray distance of grid sample `k`: `(k + offset) * step` (with offset 0 exactly
/// `k * step`).
#[inline(always)]
pub(super) fn sample_t(k: i64, offset: f32, step: f32) -> f32 {
    (k as f32 + offset) * step
}

/// The sample-grid offset of a walk through `volume` for a camera sample whose jitter is
/// `jitter` (in `[0, 1)`): the jitter for a volume that asks for it, else 0.
#[inline]
pub(crate) fn sample_offset(volume: &Volume, jitter: f32) -> f32 {
    if volume.material.jitter() {
        jitter
    } else {
        0.0
    }
}

/// One packet's lanes before `t_end` (their count) and cells, and whether any of those cells
/// is occupied (always true without `occupancy`), or the cell of the sample before them, at
/// lattice position `before`, when given. The positions are `line`'s samples `k + i`
/// ([`LatticeLine::at`]; a brick's shift is zero for a whole volume: subtracting zero changes
/// no bit).
/// The cells' fractions are filled only when it is (the positions stay in registers between
/// the steps).
///
/// # Safety
/// `occupancy`, when given, must cover the sampler's voxels; the sampler's offsets must fit an
/// i32.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
unsafe fn locate<'id, T: Voxel, I: Isa>(
    isa: I,
    sampler: &CellSampler<'_, 'id, T>,
    occupancy: Option<&CellOccupancy>,
    before: Option<Vec3>,
    line: LatticeLine,
    k: i64,
    offset: f32,
    step: f32,
    t_end: f32,
    cells: &mut CellPacket<'id>,
) -> (usize, bool) {
    let (count, l) = packet_positions(isa, line.origin, line.step, k, offset, step, t_end);
    let shift = line.shift;
    let l = [
        l[0] - isa.lanes(shift.x),
        l[1] - isa.lanes(shift.y),
        l[2] - isa.lanes(shift.z),
    ];
    if count == 0 {
        return (0, false);
    }
    let located = sampler.cell_offsets(isa, l, cells);
    // SAFETY: the offsets are cells of `sampler`, below its voxel count, which the bits cover
    // (and fit an i32, as the caller guarantees).
    let visible = occupancy.is_none_or(|o| {
        let any = unsafe { o.any_occupied(cells.offsets(), count) };
        any || before.is_some_and(|l| o.is_occupied(sampler.cell(l).offset()))
    });
    if visible {
        sampler.fractions(located, cells);
    }
    (count, visible)
}

/// The lattice positions `l_origin + (k + i + offset) * dl` of a packet's lanes and how many
/// of them lie before `t_end` (`t = (k + i + offset) * step` grows with `i`, so those are a
/// prefix): the lane indices as one broadcast and add, the count as a compare and the
/// population count of its sign bits, written once over [`F32x8`]. Adding an offset of 0
/// changes no bit.
#[inline(always)]
fn packet_positions<I: Isa>(
    isa: I,
    l_origin: Vec3,
    dl: Vec3,
    k: i64,
    offset: f32,
    step: f32,
    t_end: f32,
) -> (usize, [F32x8<I>; 3]) {
    const OFFSETS: [f32; LANES] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
    let kf = if lane_indices_exact(k) {
        isa.lanes(k as f32) + F32x8::load(isa, &OFFSETS)
    } else {
        F32x8::load(isa, &lane_indices(k))
    } + isa.lanes(offset);
    let before = (kf * isa.lanes(step)).lt(isa.lanes(t_end));
    let count = before.sign_bits().count_ones() as usize;
    let l = [
        isa.lanes(l_origin.x) + isa.lanes(dl.x) * kf,
        isa.lanes(l_origin.y) + isa.lanes(dl.y) * kf,
        isa.lanes(l_origin.z) + isa.lanes(dl.z) * kf,
    ];
    (count, l)
}

/// Below this magnitude a sample index and its lane offsets convert to f32 exactly.
const LANE_INDEX_EXACT: i64 = 1 << 24;

/// True when the lane indices of the packet at `k` are `k as f32 + i` exactly: below 2^24 in
/// magnitude both operands and the sum are integers a float holds, so one conversion and a
/// vector add give what a conversion per lane does.
#[inline(always)]
fn lane_indices_exact(k: i64) -> bool {
    (-LANE_INDEX_EXACT..=LANE_INDEX_EXACT - LANES as i64).contains(&k)
}

/// The sample indices `(k + i) as f32` of a packet's lanes, each converted on its own (past
/// 2^24, where `k as f32 + i` would round differently).
#[inline(always)]
fn lane_indices(k: i64) -> [f32; LANES] {
    let mut kf = [0.0f32; LANES];
    for (i, x) in kf.iter_mut().enumerate() {
        *x = (k + i as i64) as f32;
    }
    kf
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_sample_is_the_first_index_whose_product_is_not_below_t() {
        let mut rng = crate::math::Rng::for_sample(7, 0, 0);
        for _ in 0..200_000 {
            let step = 0.01 + rng.uniform() * 2.0;
            let t = (rng.uniform() - 0.2) * 4000.0;
            let offset = if rng.uniform() < 0.5 {
                0.0
            } else {
                rng.uniform()
            };
            // Some t exactly on the grid, where rounding decides.
            let t = if rng.uniform() < 0.3 {
                sample_t((t / step) as i64, offset, step)
            } else {
                t
            };
            let k = first_sample(t, step, offset);
            assert!(sample_t(k, offset, step) >= t, "t {t} step {step} k {k}");
            assert!(sample_t(k - 1, offset, step) < t, "t {t} step {step} k {k}");
        }
    }

    #[test]
    fn avx2_packet_positions_equal_the_portable_ones_bit_for_bit() {
        let Some(token) = Avx2::detect() else { return };
        let (origin, dl) = (Vec3::new(-3.25, 17.5, 0.125), Vec3::new(0.31, -0.07, 0.45));
        // Small and huge sample indices (past 2^24 the lanes convert one by one), and run
        // ends inside, before and after the packet.
        for k in [-40, 0, 7, 1000, (1 << 24) - 9, (1 << 24) - 3, 1 << 30] {
            let step = 0.37;
            let t0 = k as f32 * step;
            for t_end in [t0 - 1.0, t0 + 0.1, t0 + 1.2, t0 + 2.9, t0 + 100.0] {
                let (n, p) = packet_positions(Portable, origin, dl, k, 0.0, step, t_end);
                let (m, x) = packet_positions(token, origin, dl, k, 0.0, step, t_end);
                let p = p.map(|r| r.to_array());
                assert_eq!((n, p), (m, x.map(|r| r.to_array())), "k {k}, t_end {t_end}");
                // The positions are the lanes' `origin + (k + i) * dl`, and the count those
                // before t_end.
                let expected = (0..LANES).filter(|&i| ((k + i as i64) as f32) * step < t_end);
                assert_eq!(n, expected.count());
                for (i, kf) in lane_indices(k).into_iter().enumerate() {
                    assert_eq!(p[1][i], origin.y + dl.y * kf);
                }
            }
        }
    }
}
