//! The interval iterator: a 3D DDA (Amanatides and Woo 1987) over the macrocells a ray segment
//! crosses, yielding one t range per macrocell. The ray marcher uses it to skip inactive
//! macrocells; shadow rays and trackers will walk the same iterator.

use super::macrocell::CLEARANCE_INACTIVE;
use crate::math::{Interval, Ray};
use crate::volume::{Lattice, MacrocellGrid};

/// The part of a ray segment inside one macrocell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MacrocellSpan {
    /// Ray parameters inside the macrocell, `[min, max)`.
    pub t: Interval,
    /// Linear index of the macrocell in its [`MacrocellGrid`].
    pub index: usize,
}

/// Iterates the macrocells along `segment` of a ray, front to back.
///
/// Invariants (tested): the first span starts at `segment.min`, each span starts where the one
/// before ended, the last ends at `segment.max`, and every point of a span lies in its macrocell
/// up to float rounding (which the macrocell ranges' one-voxel padding absorbs).
#[derive(Clone, Debug)]
pub struct MacrocellIter {
    cell: [i64; 3],
    /// The linear index of `cell`, kept with it step by step.
    index: i64,
    /// Macrocells per axis, and the index stride of each axis.
    dims: [i64; 3],
    stride: [i64; 3],
    step: [i64; 3],
    /// `step[axis] * stride[axis]`: how the linear index moves with a step along `axis`.
    index_step: [i64; 3],
    t_next: [f32; 3],
    t_delta: [f32; 3],
    t: f32,
    t_end: f32,
}

impl MacrocellIter {
    /// The iterator over `segment` (already clipped to the volume box) of `ray`.
    #[must_use]
    pub fn new(grid: &MacrocellGrid, lattice: &Lattice, ray: &Ray, segment: Interval) -> Self {
        // The walk is in the lattice's frame, where macrocells are axis-aligned boxes; `t` is
        // the same there.
        let ray = &lattice.local_ray(ray);
        let size = lattice.cellsize() * grid.cells() as f32;
        let origin = lattice.local_bounds().min;
        let dims = grid.dims();
        let start = (ray.at(segment.min) - origin) / size;
        let mut it = MacrocellIter {
            cell: [0; 3],
            index: 0,
            dims: dims.map(|d| d as i64),
            stride: [1, dims[0] as i64, (dims[0] * dims[1]) as i64],
            step: [0; 3],
            index_step: [0; 3],
            t_next: [f32::INFINITY; 3],
            t_delta: [f32::INFINITY; 3],
            t: segment.min,
            t_end: if segment.is_empty() {
                segment.min
            } else {
                segment.max
            },
        };
        for axis in 0..3 {
            // The floor of the start clamped to the grid: clamped first (NaN to 0), in floats,
            // then truncated, which is the floor at and above 0. (`floor` would be a libm call,
            // and a saturating `as i64` plus an integer clamp cost twice the instructions.)
            let top = (dims[axis] - 1) as f32;
            let s = start[axis];
            let s = if s > 0.0 { s } else { 0.0 };
            let s = if s < top { s } else { top };
            // SAFETY: s is finite and in [0, dims - 1], which an i64 holds.
            let cell = unsafe { s.to_int_unchecked::<i64>() };
            it.cell[axis] = cell;
            let d = ray.dir[axis];
            if d == 0.0 {
                continue;
            }
            let (step, boundary) = if d > 0.0 { (1, cell + 1) } else { (-1, cell) };
            it.step[axis] = step;
            it.index_step[axis] = step * it.stride[axis];
            let boundary_world = origin[axis] + boundary as f32 * size[axis];
            it.t_next[axis] = (boundary_world - ray.origin[axis]) / d;
            it.t_delta[axis] = size[axis] / d.abs();
        }
        it.index = (0..3).map(|a| it.cell[a] * it.stride[a]).sum();
        it
    }

    /// Moves on by one macrocell (the walk must not have ended: `t < t_end`); returns where the
    /// macrocell left behind starts and its linear index (it ends at the new `t`).
    #[inline(always)]
    fn advance(&mut self) -> (f32, usize) {
        let axis = next_axis(&self.t_next);
        let (t0, index) = (self.t, self.index as usize);
        // min(t_next, t_end), then max with t: a NaN t_next gives t_end, as `f32::min` would,
        // without min's and max's NaN handling for the other operands, which are numbers.
        let t = self.t_next[axis];
        let t = if t < self.t_end { t } else { self.t_end };
        self.t = if t > self.t { t } else { self.t };
        self.t_next[axis] += self.t_delta[axis];
        let cell = self.cell[axis] + self.step[axis];
        // One unsigned compare for 0 <= cell < dims (a negative cell wraps to a huge value).
        if (cell as u64) < self.dims[axis] as u64 {
            self.cell[axis] = cell;
            self.index += self.index_step[axis];
        } else if self.t < self.t_end {
            // Left the grid: a rounding step short of t_end. The rest belongs to this cell's
            // neighbourhood, which the padding of the ranges covers; end the walk there.
            self.t_next[axis] = f32::INFINITY;
        }
        (t0, index)
    }

    /// Leaps past the cube of macrocells within Chebyshev distance `r - 1` of the current one
    /// (all of its activity when its clearance is `r`): to where the ray leaves the cube, the
    /// `r`-th boundary crossing along some axis, or to the end of the walk. The crossings on the
    /// other axes before that point are made at once, so the walk goes on from the macrocell
    /// the ray enters there (up to float rounding, which the ranges' padding absorbs, as for
    /// the step by step walk).
    #[inline]
    fn leap(&mut self, r: u8) {
        let inside = f32::from(r - 1);
        let exit = |a: usize| self.t_next[a] + inside * self.t_delta[a];
        let t_exit = exit(0).min(exit(1)).min(exit(2));
        // (t_next and t_delta are numbers or +inf, never NaN, so neither is t_exit.)
        if t_exit >= self.t_end {
            self.t = self.t_end;
            return;
        }
        for a in 0..3 {
            if self.t_next[a] >= t_exit {
                continue;
            }
            // Crossings at t_next + m t_delta (m = 0, 1, ...) before t_exit; at most r.
            let n = (((t_exit - self.t_next[a]) / self.t_delta[a]) as i64 + 1).min(i64::from(r));
            let cell = self.cell[a] + n * self.step[a];
            if (cell as u64) >= self.dims[a] as u64 {
                // Out of the grid a rounding step short of t_end, as in `advance`.
                self.t = self.t_end;
                return;
            }
            self.cell[a] = cell;
            self.index += n * self.index_step[a];
            self.t_next[a] += n as f32 * self.t_delta[a];
        }
        self.t = if t_exit > self.t { t_exit } else { self.t };
    }
}

/// The clearance from which the run walker leaps ([`MacrocellGrid::clearance`]), through
/// active or inactive space: a leap costs about as much as a few steps, so cubes of 5^3
/// macrocells and more are crossed in one.
const LEAP_CLEARANCE: u8 = 3;

impl Iterator for MacrocellIter {
    type Item = MacrocellSpan;

    #[inline]
    fn next(&mut self) -> Option<MacrocellSpan> {
        if self.t >= self.t_end {
            return None;
        }
        let (t0, index) = self.advance();
        Some(MacrocellSpan {
            t: Interval::new(t0, self.t),
            index,
        })
    }
}

/// Calls `f` on the runs of consecutive active macrocells along `segment`, front to back
/// (merged, so a march restarts only where empty space was actually skipped), until `f`
/// returns true; returns whether it did. Shared by the ray marcher and shadow rays.
pub fn for_each_active_run(
    grid: &MacrocellGrid,
    lattice: &Lattice,
    ray: &Ray,
    segment: Interval,
    mut f: impl FnMut(Interval) -> bool,
) -> bool {
    // The iterator's walk without building a span per macrocell: this loop runs for every
    // macrocell every ray crosses.
    let mut it = MacrocellIter::new(grid, lattice, ray, segment);
    let mut open: Option<f32> = None;
    while it.t < it.t_end {
        // The current macrocell's activity and clearance, from one byte.
        let code = grid.clearance_code(it.index as usize);
        let active = code & CLEARANCE_INACTIVE == 0;
        let r = code & !CLEARANCE_INACTIVE;
        if r >= LEAP_CLEARANCE {
            // Deep in active space the run goes on at least to the far side of the cube;
            // deep in inactive space a run open so far ends here, and nothing starts until
            // the far side.
            if active {
                open.get_or_insert(it.t);
            } else if let Some(start) = open.take()
                && f(Interval::new(start, it.t))
            {
                return true;
            }
            it.leap(r);
            continue;
        }
        let (t0, _) = it.advance();
        if active {
            open.get_or_insert(t0);
        } else if let Some(start) = open.take()
            && f(Interval::new(start, t0))
        {
            return true;
        }
    }
    open.is_some_and(|start| f(Interval::new(start, it.t)))
}

/// The axis whose next macrocell boundary the ray reaches first (ties to the higher axis, as
/// the comparisons fall).
#[inline(always)]
fn next_axis(t_next: &[f32; 3]) -> usize {
    if t_next[0] < t_next[1] {
        if t_next[0] < t_next[2] { 0 } else { 2 }
    } else if t_next[1] < t_next[2] {
        1
    } else {
        2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Aabb, Vec3};
    use crate::volume::{Grid, VoxelData, sampler};

    fn field() -> (Lattice, VoxelData) {
        let n = 21;
        let mut data = Vec::new();
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    data.push(((x * 7 + y * 13 + z * 29) % 17) as f32 + (x as f32 * 0.3).sin());
                }
            }
        }
        let bounds = Aabb::new(Vec3::new(-1.0, -2.0, 0.5), Vec3::new(1.0, 1.0, 1.5));
        (
            Lattice::new(bounds, [n, n, n]).unwrap(),
            VoxelData::F32(Grid::new([n, n, n], data).unwrap()),
        )
    }

    /// A deterministic spread of rays through and inside the box.
    fn rays() -> Vec<Ray> {
        let mut out = Vec::new();
        for i in 0..60 {
            let a = i as f32 * 0.61;
            let origin = Vec3::new(
                3.0 * a.cos(),
                3.0 * (1.3 * a).sin() - 0.5,
                1.0 + 2.0 * (0.7 * a).cos(),
            );
            let target = Vec3::new(
                0.4 * (2.1 * a).sin(),
                -0.5 + 0.8 * a.cos(),
                1.0 + 0.3 * (a * 3.0).sin(),
            );
            out.push(Ray::new(origin, target - origin));
        }
        out.push(Ray::new(Vec3::new(0.0, -0.5, 1.0), Vec3::X)); // from inside, along an axis
        out.push(Ray::new(Vec3::new(-5.0, -0.5, 1.0), Vec3::X));
        out
    }

    #[test]
    fn spans_tile_the_segment_and_bound_their_samples() {
        let (lattice, data) = field();
        let VoxelData::F32(grid) = &data else {
            unreachable!()
        };
        for cells in [2, 4, 8, 16] {
            let m = MacrocellGrid::build(&data, cells);
            for ray in rays() {
                let segment = lattice.bounds().clip(&ray, Interval::POSITIVE);
                if segment.is_empty() {
                    continue;
                }
                let spans: Vec<_> = MacrocellIter::new(&m, &lattice, &ray, segment).collect();
                assert!(!spans.is_empty());
                assert_eq!(spans[0].t.min, segment.min);
                assert_eq!(spans.last().unwrap().t.max, segment.max);
                for pair in spans.windows(2) {
                    assert_eq!(pair[0].t.max, pair[1].t.min);
                }
                for s in &spans {
                    let (lo, hi) = m.range(s.index);
                    for f in [0.0, 0.25, 0.5, 0.75, 0.999] {
                        let t = s.t.min + f * (s.t.max - s.t.min);
                        let v = sampler::trilinear(grid, lattice.lattice_from_world(ray.at(t)));
                        assert!(lo <= v && v <= hi, "cells {cells}: {v} outside {lo}..{hi}");
                    }
                }
            }
        }
    }

    /// Activity masks over `m`: runs of both kinds with the grid's first and last cells off;
    /// a small inactive block in active space (deep clearances, so the walker leaps); all
    /// active (the cap clearance).
    fn masks(m: &MacrocellGrid) -> Vec<Vec<bool>> {
        let [nx, ny, nz] = m.dims();
        let n = nx * ny * nz;
        let mixed = (0..n)
            .map(|i| (i * 7 + i / 3) % 5 < 3 && i != 0 && i + 1 != n)
            .collect();
        let block: Vec<bool> = (0..n)
            .map(|i| {
                let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
                !(x == nx / 3 && y <= ny / 2 && z >= nz / 2)
            })
            .collect();
        // And its complement: deep inactive space around a small active block.
        let hole = block.iter().map(|a| !a).collect();
        vec![mixed, block, hole, vec![true; n], vec![false; n]]
    }

    #[test]
    fn clearance_is_the_chebyshev_distance_to_inactive_space() {
        let (_, data) = field();
        let mut m = MacrocellGrid::build(&data, 2);
        let [nx, ny, nz] = m.dims();
        // All active: the cap.
        assert!((0..nx * ny * nz).all(|i| m.clearance(i) == 127 && m.is_active(i)));
        let at = |i: usize| [i % nx, (i / nx) % ny, i / (nx * ny)];
        for mask in &masks(&m)[1..3] {
            for (i, &a) in mask.iter().enumerate() {
                m.set_active(i, a);
            }
            for i in 0..nx * ny * nz {
                // Brute force: the distance to the nearest macrocell of the other kind.
                let p = at(i);
                let d = (0..nx * ny * nz)
                    .filter(|&j| mask[j] != mask[i])
                    .map(|j| (0..3).map(|a| p[a].abs_diff(at(j)[a])).max().unwrap())
                    .min()
                    .unwrap();
                assert_eq!(m.is_active(i), mask[i]);
                assert_eq!(usize::from(m.clearance(i)), d, "macrocell {p:?}");
            }
        }
    }

    #[test]
    fn active_runs_are_the_merged_active_spans() {
        let (lattice, data) = field();
        for cells in [2, 4, 8] {
            let mut m = MacrocellGrid::build(&data, cells);
            for mask in masks(&m) {
                for (i, &a) in mask.iter().enumerate() {
                    m.set_active(i, a);
                }
                for ray in rays() {
                    let segment = lattice.bounds().clip(&ray, Interval::POSITIVE);
                    // The runs as the span iterator gives them, merged by hand.
                    let mut expected: Vec<Interval> = Vec::new();
                    let mut open = false;
                    for s in MacrocellIter::new(&m, &lattice, &ray, segment) {
                        match (m.is_active(s.index), open) {
                            (true, true) => expected.last_mut().unwrap().max = s.t.max,
                            (true, false) => expected.push(s.t),
                            _ => {}
                        }
                        open = m.is_active(s.index);
                    }
                    let mut runs = Vec::new();
                    assert!(!for_each_active_run(&m, &lattice, &ray, segment, |r| {
                        runs.push(r);
                        false
                    }));
                    // The same runs; where the walker leapt, its later boundary crossings are
                    // computed at once rather than step by step, so equal up to float rounding.
                    assert_eq!(runs.len(), expected.len(), "cells {cells}, {ray:?}");
                    let tol = 1e-5 * (1.0 + segment.max.abs());
                    for (r, e) in runs.iter().zip(&expected) {
                        let close = (r.min - e.min).abs() <= tol && (r.max - e.max).abs() <= tol;
                        assert!(close, "cells {cells}, {ray:?}: {r:?} against {e:?}");
                    }
                    // Stopping at the first run stops the walk.
                    if !expected.is_empty() {
                        let mut calls = 0;
                        assert!(for_each_active_run(&m, &lattice, &ray, segment, |_| {
                            calls += 1;
                            true
                        }));
                        assert_eq!(calls, 1);
                    }
                }
            }
        }
    }

    #[test]
    fn empty_segment_yields_nothing() {
        let (lattice, data) = field();
        let m = MacrocellGrid::build(&data, 8);
        let ray = Ray::new(Vec3::new(0.0, -0.5, 1.0), Vec3::X);
        assert_eq!(
            MacrocellIter::new(&m, &lattice, &ray, Interval::EMPTY).count(),
            0
        );
    }
}
