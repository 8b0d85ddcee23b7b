//! The fast reconstruction path: the same trilinear value and blended lattice gradient as
//! [`sampler`](super::sampler), with strides and reciprocals computed once per ray segment, the
//! cell located once per sample and shared by the value and the gradient, and the gradient's
//! 32 distinct voxels fetched once instead of 48 times. Tested equal to the reference.

#[cfg(target_arch = "x86_64")]
use super::narrow_fetch;
use crate::math::Vec3;
#[cfg(target_arch = "x86_64")]
use crate::simd::Avx2;
use crate::simd::{F32x8, Isa, Portable};
use crate::volume::{Grid, Narrow, Voxel};
use std::marker::PhantomData;

/// A brand: an invariant lifetime that [`CellSampler::with`] makes fresh for each sampler, and
/// that the packets and cells it locates carry. A packet located on one grid then cannot be
/// handed to another grid's sampler (the types differ), which matters because the samplers
/// read a packet's voxel offsets unchecked.
type Brand<'id> = PhantomData<fn(&'id ()) -> &'id ()>;

/// A sampler bound to one grid (and to the packets it locates, by its brand `'id`).
#[derive(Clone, Copy, Debug)]
pub struct CellSampler<'a, 'id, T> {
    brand: Brand<'id>,
    data: &'a [T],
    n: [usize; 3],
    max: Vec3,
    stride_y: usize,
    stride_z: usize,
    inv_cellsize: Vec3,
    /// [`CellSampler::line_offsets`], computed once.
    lines: [[usize; 4]; 3],
}

/// Samples reconstructed together by [`CellSampler::values`]: 8 lanes, so the arithmetic maps
/// onto one AVX2 register per quantity.
pub const LANES: usize = 8;

/// The cells of a packet of samples, in structure-of-arrays form.
#[derive(Clone, Copy, Debug, Default)]
pub struct CellPacket<'id> {
    /// The sampler whose grid the offsets index.
    brand: Brand<'id>,
    /// Base lattice indices `[axis][lane]` (non-negative; kept as the i32 lanes they are
    /// computed in, so storing them is three vector stores).
    base: [[i32; LANES]; 3],
    offset: [u32; LANES],
    frac: [[f32; LANES]; 3],
    /// Corner values `[corner][lane]`, corners ordered `[z][y][x]`, kept for the gradients.
    corners: [[f32; LANES]; 8],
}

impl<'id> CellPacket<'id> {
    /// The voxel offset of each lane's cell (its lowest corner).
    #[must_use]
    #[inline(always)]
    pub fn offsets(&self) -> &[u32; LANES] {
        &self.offset
    }

    /// The base lattice indices (the lowest corner) of one lane's cell.
    #[must_use]
    #[inline(always)]
    pub fn base_of(&self, lane: usize) -> [i32; 3] {
        [self.base[0][lane], self.base[1][lane], self.base[2][lane]]
    }

    /// The cell of one lane, for the per-sample gradient (the packet gradient's reference).
    #[cfg(test)]
    #[must_use]
    pub fn lane(&self, i: usize) -> Cell<'id> {
        Cell {
            brand: self.brand,
            base: [0, 1, 2].map(|a| self.base[a][i] as usize),
            offset: self.offset[i] as usize,
            frac: Vec3::new(self.frac[0][i], self.frac[1][i], self.frac[2][i]),
        }
    }
}

/// What [`CellSampler::cell_offsets`] hands to [`CellSampler::fractions`]: the clamped
/// lattice coordinates and base indices, in registers.
#[derive(Clone, Copy)]
pub struct Located<I: Isa> {
    clamped: [F32x8<I>; 3],
    base: [I::Ints; 3],
}

/// The cell holding a sample: base lattice index and offsets inside the cell.
#[derive(Clone, Copy, Debug)]
pub struct Cell<'id> {
    /// The sampler whose grid the offset indexes.
    brand: Brand<'id>,
    /// Read by the scalar gradient, the reference of the packet gradient in tests.
    #[cfg_attr(not(test), allow(dead_code))]
    base: [usize; 3],
    offset: usize,
    frac: Vec3,
}

impl Cell<'_> {
    /// The voxel offset of the cell's first corner (what the occupancy bits index).
    #[must_use]
    #[inline(always)]
    pub fn offset(&self) -> usize {
        self.offset
    }
}

impl<'a, T: Voxel> CellSampler<'a, '_, T> {
    /// Calls `f` with a sampler for `grid` whose cells are `cellsize` world units, under a
    /// brand of its own.
    #[inline(always)]
    pub fn with<R>(
        grid: &'a Grid<T>,
        cellsize: Vec3,
        f: impl for<'id> FnOnce(CellSampler<'a, 'id, T>) -> R,
    ) -> R {
        f(CellSampler::branded(grid, cellsize))
    }
}

impl<'a, 'id, T: Voxel> CellSampler<'a, 'id, T> {
    /// The sampler under any brand: only [`CellSampler::with`] calls it, with a fresh one.
    #[inline(always)]
    fn branded(grid: &'a Grid<T>, cellsize: Vec3) -> Self {
        let n = grid.dims();
        CellSampler {
            brand: PhantomData,
            data: grid.data(),
            n,
            max: Vec3::new(n[0] as f32 - 1.0, n[1] as f32 - 1.0, n[2] as f32 - 1.0),
            stride_y: n[0],
            stride_z: n[0] * n[1],
            inv_cellsize: cellsize.recip(),
            lines: Self::line_offsets(n[0], n[0] * n[1]),
        }
    }

    /// The cell at lattice coordinates `l`, clamped to the lattice like the reference sampler.
    #[must_use]
    #[inline(always)]
    pub fn cell(&self, l: Vec3) -> Cell<'id> {
        // glam's clamp maps NaN to the lower bound, so `l` is finite and in [0, n - 1] here.
        let l = l.clamp(Vec3::ZERO, self.max);
        // SAFETY: each coordinate is finite and in [0, n - 1], so it fits a usize.
        let index = |x: f32| unsafe { x.to_int_unchecked::<usize>() };
        let base = [
            index(l.x).min(self.n[0] - 2),
            index(l.y).min(self.n[1] - 2),
            index(l.z).min(self.n[2] - 2),
        ];
        let frac = l - Vec3::new(base[0] as f32, base[1] as f32, base[2] as f32);
        Cell {
            brand: self.brand,
            base,
            offset: base[0] + base[1] * self.stride_y + base[2] * self.stride_z,
            frac,
        }
    }

    /// Trilinear values of a packet of samples at lattice coordinates `(lx, ly, lz)` (lane by
    /// lane the same operations as [`CellSampler::cell`] and [`CellSampler::value`]), and their
    /// cells. Written as loops over lanes so the compiler turns them into vector instructions.
    #[cfg(test)]
    #[must_use]
    #[inline(always)]
    pub fn values<I: Isa>(&self, isa: I, l: [[f32; LANES]; 3]) -> ([f32; LANES], CellPacket<'id>) {
        let mut packet = self.cells(l);
        (self.values_of(isa, &mut packet), packet)
    }

    /// The trilinear values of a packet whose cells [`CellSampler::cells`] found: fetches the
    /// corners into the packet (for the gradients) and blends them; with the AVX2 token, by
    /// [`CellSampler::values_of_avx`] (the same bits).
    #[must_use]
    #[inline(always)]
    pub fn values_of<I: Isa>(&self, isa: I, packet: &mut CellPacket<'id>) -> [f32; LANES] {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            return self.values_of_avx(avx, packet);
        }
        packet.corners = self.corners_of(packet);
        blend_lanes(isa, &packet.corners, &packet.frac)
    }

    /// [`CellSampler::values_of`] with the blend in explicit AVX code and, for u8, u16, i16 and
    /// f32 voxels, the corners fetched 8 lanes at a time (`narrow_fetch`); the same results.
    /// (Not a `target_feature` function, so that it always inlines into the AVX2 marchers with
    /// the fetches it calls.)
    #[cfg(target_arch = "x86_64")]
    #[must_use]
    #[inline(always)]
    fn values_of_avx(&self, avx: Avx2, packet: &mut CellPacket<'id>) -> [f32; LANES] {
        let (o, rows) = (&packet.offset, self.rows());
        // SAFETY (each arm): the offsets are cell corners, as for `corners_of`, so every pair
        // is in bounds.
        packet.corners = match T::narrow(self.data) {
            Narrow::U8(v) => unsafe { narrow_fetch::corners(avx, v.as_ptr(), o, rows) },
            Narrow::U16(v) => unsafe { narrow_fetch::corners(avx, v.as_ptr(), o, rows) },
            Narrow::I16(v) => unsafe { narrow_fetch::corners(avx, v.as_ptr(), o, rows) },
            Narrow::F32(v) => unsafe { narrow_fetch::corners(avx, v.as_ptr(), o, rows) },
            Narrow::Other => self.corners_of(packet),
        };
        // SAFETY: the token proves AVX, the function's feature.
        unsafe { blend_lanes_avx(avx, &packet.corners, &packet.frac) }
    }

    /// One axis of [`CellSampler::gradients`] for an interior packet.
    ///
    /// # Safety
    /// The packet must be interior along `AXIS`.
    #[inline(always)]
    unsafe fn interior_axis<const AXIS: usize, I: Isa>(
        &self,
        isa: I,
        packet: &CellPacket<'id>,
    ) -> [f32; LANES] {
        let (below, above) = self.interior_neighbours::<AXIS, I>(isa, packet);
        // Central differences on every lane: the halving moves into the one scale after the
        // blend (exact, as halving is).
        let scale = 0.5 * self.inv_cellsize[AXIS];
        axis_gradient(isa, packet, AXIS, &below, &above, None, scale)
    }

    /// The neighbours of an interior packet's cells along `AXIS`, one step below and two
    /// above the base on each line: with the AVX2 token 8 lanes at a time for the narrow
    /// types (rows of x neighbours by one wide read), lane by lane otherwise.
    #[inline(always)]
    fn interior_neighbours<const AXIS: usize, I: Isa>(
        &self,
        isa: I,
        packet: &CellPacket<'id>,
    ) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            let (o, lines) = (&packet.offset, self.lines[AXIS]);
            let stride = [1, self.stride_y, self.stride_z][AXIS];
            // SAFETY (each arm): interior cells have both neighbours inside the lattice on
            // every line.
            return match T::narrow(self.data) {
                Narrow::U8(v) if AXIS == 0 => unsafe {
                    narrow_fetch::x_neighbours_interior(avx, v.as_ptr(), o, lines)
                },
                Narrow::U16(v) if AXIS == 0 => unsafe {
                    narrow_fetch::x_neighbours_interior(avx, v.as_ptr(), o, lines)
                },
                Narrow::I16(v) if AXIS == 0 => unsafe {
                    narrow_fetch::x_neighbours_interior(avx, v.as_ptr(), o, lines)
                },
                Narrow::F32(v) if AXIS == 0 => unsafe {
                    narrow_fetch::x_neighbours_interior(avx, v.as_ptr(), o, lines)
                },
                Narrow::U8(v) => unsafe {
                    narrow_fetch::pair_neighbours_interior(avx, v.as_ptr(), o, lines, stride)
                },
                Narrow::U16(v) => unsafe {
                    narrow_fetch::pair_neighbours_interior(avx, v.as_ptr(), o, lines, stride)
                },
                Narrow::I16(v) => unsafe {
                    narrow_fetch::pair_neighbours_interior(avx, v.as_ptr(), o, lines, stride)
                },
                Narrow::F32(v) => unsafe {
                    narrow_fetch::pair_neighbours_interior(avx, v.as_ptr(), o, lines, stride)
                },
                Narrow::Other => self.neighbours(packet, AXIS, &[(1, 2); LANES]),
            };
        }
        let _ = isa;
        self.neighbours(packet, AXIS, &[(1, 2); LANES])
    }

    /// True when every lane's cell is at least one voxel inside the lattice on every axis (base
    /// index in `[1, n - 3]`): the gradient's neighbours one step outside the cell then exist
    /// on every lane. With the AVX2 token by two compares of each axis' i32 lanes.
    #[inline(always)]
    fn is_interior<I: Isa>(&self, isa: I, packet: &CellPacket<'id>) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            return self.is_interior_avx(avx, packet);
        }
        let _ = isa;
        self.interior_axes(Portable, packet) == [true; 3]
    }

    /// Whether every lane's base index along each axis is in `[1, n - 3]`; with the AVX2 token
    /// by [`CellSampler::interior_axes_avx`].
    #[inline(always)]
    fn interior_axes<I: Isa>(&self, isa: I, packet: &CellPacket<'id>) -> [bool; 3] {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            return self.interior_axes_avx(avx, packet);
        }
        let _ = isa;
        let mut out = [false; 3];
        for (axis, inside) in out.iter_mut().enumerate() {
            let top = self.n[axis] as i32 - 2;
            *inside = packet.base[axis].iter().all(|&b| (1..top).contains(&b));
        }
        out
    }

    /// [`CellSampler::is_interior`] in AVX2: two compares of each axis' i32 lanes. A lattice
    /// too small for an interior never passes.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn is_interior_avx(&self, _: Avx2, packet: &CellPacket<'id>) -> bool {
        use std::arch::x86_64::*;
        // SAFETY: the token proves AVX2; each load covers one [i32; 8] array.
        unsafe {
            let mut face = _mm256_setzero_si256();
            for axis in 0..3 {
                let b = _mm256_loadu_si256(packet.base[axis].as_ptr().cast());
                let top = self.n[axis] as i32 - 2;
                let below = _mm256_cmpgt_epi32(_mm256_set1_epi32(1), b);
                let above = _mm256_cmpgt_epi32(b, _mm256_set1_epi32(top - 1));
                face = _mm256_or_si256(face, _mm256_or_si256(below, above));
            }
            _mm256_testz_si256(face, face) == 1
        }
    }

    /// [`CellSampler::is_interior_avx`] axis by axis. (A near-copy on purpose: both built from
    /// one per-axis helper, or the whole test derived from this one, cost 0.5-1.4% more
    /// instructions on the shaded workloads, measured; the compiler's inlining of this loop is
    /// that sensitive.)
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn interior_axes_avx(&self, _: Avx2, packet: &CellPacket<'id>) -> [bool; 3] {
        use std::arch::x86_64::*;
        let mut out = [false; 3];
        // SAFETY: the token proves AVX2; each load covers one [i32; 8] array.
        unsafe {
            for (axis, inside) in out.iter_mut().enumerate() {
                let b = _mm256_loadu_si256(packet.base[axis].as_ptr().cast());
                let top = self.n[axis] as i32 - 2;
                let below = _mm256_cmpgt_epi32(_mm256_set1_epi32(1), b);
                let above = _mm256_cmpgt_epi32(b, _mm256_set1_epi32(top - 1));
                let face = _mm256_or_si256(below, above);
                *inside = _mm256_testz_si256(face, face) == 1;
            }
        }
        out
    }

    /// The cells of a packet of samples at lattice coordinates `l` (x, y, z lanes): base
    /// indices, voxel offsets and fractions, lane by lane the same operations as
    /// [`CellSampler::cell`]. No voxel is read yet, so a caller can skip empty cells first.
    #[cfg(test)]
    #[must_use]
    #[inline(always)]
    pub fn cells(&self, l: [[f32; LANES]; 3]) -> CellPacket<'id> {
        let mut packet = CellPacket::default();
        self.cells_into(l, &mut packet);
        packet
    }

    /// [`CellSampler::cells`] into an existing packet: its cells are replaced, its corner
    /// values are left for the next value fetch to overwrite (a loop over packets then keeps
    /// one packet instead of clearing a new one each time).
    #[cfg(test)]
    #[inline(always)]
    pub fn cells_into(&self, l: [[f32; LANES]; 3], packet: &mut CellPacket<'id>) {
        let isa = Portable;
        let located = self.cell_offsets(isa, F32x8::load3(isa, &l), packet);
        self.fractions(located, packet);
    }

    /// The cells of samples at lattice coordinates `l`, first half: their base indices and
    /// voxel offsets go into `packet`; the clamped coordinates and the base indices come back
    /// for [`CellSampler::fractions`], which completes the packet. Split so that a packet the
    /// occupancy test rejects (which needs only the offsets) costs no fractions. Index
    /// arithmetic in i32 lanes, what vector units convert and multiply natively; lane by lane
    /// the same clamps and truncations as [`CellSampler::cell`].
    ///
    /// The caller guarantees that every offset fits an i32 ([`CellSampler::packets_fit_i32`]);
    /// otherwise the offsets wrap (and the unchecked reads that use them would be unsound).
    #[inline(always)]
    pub fn cell_offsets<I: Isa>(
        &self,
        isa: I,
        l: [F32x8<I>; 3],
        packet: &mut CellPacket<'id>,
    ) -> Located<I> {
        let (x0, b0) = self.clamp_axis(isa, l[0], 0);
        let (x1, b1) = self.clamp_axis(isa, l[1], 1);
        let (x2, b2) = self.clamp_axis(isa, l[2], 2);
        packet.base = [isa.store_i32(b0), isa.store_i32(b1), isa.store_i32(b2)];
        let (sy, sz) = (self.stride_y as i32, self.stride_z as i32);
        let offset = isa.add_i32(
            isa.add_i32(b0, isa.mul_i32(b1, isa.splat_i32(sy))),
            isa.mul_i32(b2, isa.splat_i32(sz)),
        );
        // Non-negative, so kept as unsigned: a lane then becomes an address by a plain 32-bit
        // load, with no sign extension where it is used.
        let offset = isa.store_i32(offset);
        for i in 0..LANES {
            packet.offset[i] = offset[i] as u32;
        }
        Located {
            clamped: [x0, x1, x2],
            base: [b0, b1, b2],
        }
    }

    /// Coordinates along `axis` clamped to the lattice and their cells' base indices.
    #[inline(always)]
    fn clamp_axis<I: Isa>(&self, isa: I, l: F32x8<I>, axis: usize) -> (F32x8<I>, I::Ints) {
        // max(x, 0) returns 0 for NaN (its second operand), as glam's clamp does; the
        // truncation is then of a number in [0, n - 1], which an i32 holds.
        let x = l.max(isa.lanes(0.0)).min(isa.lanes(self.max[axis]));
        let b = isa.min_i32(x.trunc_i32(), isa.splat_i32(self.n[axis] as i32 - 2));
        (x, b)
    }

    /// The cells' second half: the fractions `x - base` of what [`CellSampler::cell_offsets`]
    /// returned (`packet` must hold the cells it located).
    #[inline(always)]
    pub fn fractions<I: Isa>(&self, located: Located<I>, packet: &mut CellPacket<'id>) {
        let Located { clamped, base } = located;
        for axis in 0..3 {
            let isa = clamped[axis].isa();
            packet.frac[axis] = (clamped[axis] - F32x8::from_i32(isa, base[axis])).to_array();
        }
    }

    /// The number of voxels of the grid: every cell offset of a packet is below it.
    #[must_use]
    #[inline]
    pub fn voxel_count(&self) -> usize {
        self.data.len()
    }

    /// True when packets may be used: every voxel offset fits an i32.
    #[must_use]
    pub fn packets_fit_i32(&self) -> bool {
        self.data.len() < i32::MAX as usize
    }

    /// The corner values of a packet's cells: each x-row's two neighbours `v[o]`, `v[o + 1]`
    /// come from one unaligned two-voxel load (half the loads of fetching them one by one).
    #[inline(always)]
    fn corners_of(&self, packet: &CellPacket<'id>) -> [[f32; LANES]; 8] {
        let rows = self.rows();
        let mut c = [[0.0f32; LANES]; 8];
        for (r, &row) in rows.iter().enumerate() {
            for i in 0..LANES {
                let o = packet.offset[i] as usize + row;
                debug_assert!(o + 1 < self.data.len());
                // SAFETY: `o` is a cell corner with x below n - 1, so `o + 1` is in the slice too;
                // `[T; 2]` has no alignment requirement beyond T's, met by read_unaligned.
                let pair =
                    unsafe { std::ptr::read_unaligned(self.data.as_ptr().add(o).cast::<[T; 2]>()) };
                c[2 * r][i] = pair[0].to_f32();
                c[2 * r + 1][i] = pair[1].to_f32();
            }
        }
        c
    }

    /// Offsets of a cell's four x-rows of corners from its lowest corner: `(y, z)`, `(y + 1, z)`,
    /// `(y, z + 1)`, `(y + 1, z + 1)`.
    #[inline(always)]
    fn rows(&self) -> [usize; 4] {
        let (sy, sz) = (self.stride_y, self.stride_z);
        [0, sy, sz, sz + sy]
    }

    /// The voxel at a linear offset. Every offset used here is a cell corner (base index at most
    /// `n - 2` per axis, plus 0 or 1) or a gradient neighbour clamped to `[0, n - 1]`, so it is
    /// below `data.len()`; skipping the bounds checks halves the instructions of a sample.
    #[inline(always)]
    fn at(&self, offset: usize) -> f32 {
        debug_assert!(offset < self.data.len());
        // SAFETY: see above; `cell` establishes the index bounds for every caller.
        unsafe { self.data.get_unchecked(offset).to_f32() }
    }

    /// The 8 corner values `[z][y][x]` of a cell.
    #[inline(always)]
    fn corners(&self, c: &Cell<'id>) -> [f32; 8] {
        let (o, sy, sz) = (c.offset, self.stride_y, self.stride_z);
        [
            self.at(o),
            self.at(o + 1),
            self.at(o + sy),
            self.at(o + sy + 1),
            self.at(o + sz),
            self.at(o + sz + 1),
            self.at(o + sz + sy),
            self.at(o + sz + sy + 1),
        ]
    }

    /// The trilinear value in the cell.
    #[must_use]
    #[inline(always)]
    pub fn value(&self, c: &Cell<'id>) -> f32 {
        blend8(self.corners(c), c.frac)
    }

    /// The gradients of a packet, lane by lane as [`CellSampler::gradient`] computes them, in
    /// structure-of-arrays form (x, y, z components), written once for both instruction sets:
    /// the 24 neighbours outside each cell fetched (u8, u16, i16 and f32 8 lanes at a time by
    /// `narrow_fetch` with the AVX2 token, lane by lane otherwise; the corners come from the
    /// packet), then the differences and the blend over [`F32x8`]. The same formula as the
    /// scalar gradient (weights `1/h` or `1/(2h)`, exact halving), so the same bits.
    #[must_use]
    #[inline(always)]
    pub fn gradients<I: Isa>(&self, isa: I, packet: &CellPacket<'id>) -> [[f32; LANES]; 3] {
        if self.is_interior(isa, packet) {
            // Central differences on every lane (one step below, two above the base): no face
            // logic, the neighbours at fixed offsets, one weight for all lanes. One call per
            // axis (a const parameter), so each axis' corner indices are constants.
            // SAFETY: the packet is interior.
            return unsafe {
                [
                    self.interior_axis::<0, I>(isa, packet),
                    self.interior_axis::<1, I>(isa, packet),
                    self.interior_axis::<2, I>(isa, packet),
                ]
            };
        }
        // A packet at a face is usually inside along the other two axes: those take the
        // interior path (the same bits, tested), the face axis the per-lane steps below.
        let interior = self.interior_axes(isa, packet);
        let mut out = [[0.0f32; LANES]; 3];
        for axis in 0..3 {
            if interior[axis] {
                // SAFETY: the packet is interior along this axis, which is all it reads.
                out[axis] = unsafe {
                    match axis {
                        0 => self.interior_axis::<0, I>(isa, packet),
                        1 => self.interior_axis::<1, I>(isa, packet),
                        _ => self.interior_axis::<2, I>(isa, packet),
                    }
                };
                continue;
            }
            let mut w_below = [0.0f32; LANES];
            let mut w_above = [0.0f32; LANES];
            let mut steps = [(0usize, 0usize); LANES];
            for i in 0..LANES {
                let b = packet.base[axis][i] as usize;
                // One step outside the cell, clamped at the lattice faces (one-sided there).
                let (dm, dp) = (usize::from(b > 0), if b + 2 < self.n[axis] { 2 } else { 1 });
                w_below[i] = if dm == 1 { 0.5 } else { 1.0 };
                w_above[i] = if dp == 2 { 0.5 } else { 1.0 };
                steps[i] = (dm, dp);
            }
            let (below, above) = self.face_neighbours(isa, packet, axis, &steps);
            let halves = (F32x8::load(isa, &w_below), F32x8::load(isa, &w_above));
            let inv_h = self.inv_cellsize[axis];
            out[axis] = axis_gradient(isa, packet, axis, &below, &above, Some(halves), inv_h);
        }
        out
    }

    /// The voxels one step below and above the cell along `axis` on each of its 4 lines
    /// (`steps[i]`: how far, clamped at the faces): with the AVX2 token 8 lanes at a time for
    /// the narrow types, lane by lane otherwise.
    #[inline(always)]
    fn face_neighbours<I: Isa>(
        &self,
        isa: I,
        packet: &CellPacket<'id>,
        axis: usize,
        steps: &[(usize, usize); LANES],
    ) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = isa.avx2() {
            let (o, lines) = (&packet.offset, self.lines[axis]);
            let stride = [1, self.stride_y, self.stride_z][axis];
            // SAFETY (each arm): the neighbours are inside the lattice (clamped at the
            // faces), as for the generic fetch.
            return match T::narrow(self.data) {
                Narrow::U8(v) => unsafe {
                    narrow_fetch::neighbours(avx, v.as_ptr(), o, lines, axis, stride, steps)
                },
                Narrow::U16(v) => unsafe {
                    narrow_fetch::neighbours(avx, v.as_ptr(), o, lines, axis, stride, steps)
                },
                Narrow::I16(v) => unsafe {
                    narrow_fetch::neighbours(avx, v.as_ptr(), o, lines, axis, stride, steps)
                },
                Narrow::F32(v) => unsafe {
                    narrow_fetch::neighbours(avx, v.as_ptr(), o, lines, axis, stride, steps)
                },
                Narrow::Other => self.neighbours(packet, axis, steps),
            };
        }
        let _ = isa;
        self.neighbours(packet, axis, steps)
    }

    /// Offsets from a cell's lowest corner of the 4 lines of the cell along each axis, in the
    /// order of [`LINE_CORNERS`].
    fn line_offsets(sy: usize, sz: usize) -> [[usize; 4]; 3] {
        [[0, sy, sz, sy + sz], [0, 1, sz, 1 + sz], [0, 1, sy, 1 + sy]]
    }

    /// The voxels one step below and above the cell along `axis` on each of its 4 lines, lane
    /// by lane (`steps[i]`: how far below and above, 1 or 0 and 2 or 1 at the faces).
    #[inline(always)]
    fn neighbours(
        &self,
        packet: &CellPacket<'id>,
        axis: usize,
        steps: &[(usize, usize); LANES],
    ) -> ([[f32; LANES]; 4], [[f32; LANES]; 4]) {
        let s = [1, self.stride_y, self.stride_z][axis];
        let mut below = [[0.0f32; LANES]; 4];
        let mut above = [[0.0f32; LANES]; 4];
        for i in 0..LANES {
            let (dm, dp) = steps[i];
            for (line, &off) in self.lines[axis].iter().enumerate() {
                let o = packet.offset[i] as usize + off;
                below[line][i] = self.at(o - dm * s);
                above[line][i] = self.at(o + dp * s);
            }
        }
        (below, above)
    }

    /// The blended lattice gradient in the cell (value per world unit), as
    /// [`sampler::gradient`](super::sampler::gradient) computes it: the reference of
    /// [`CellSampler::gradients`] in tests.
    #[cfg(test)]
    #[must_use]
    pub fn gradient(&self, c: &Cell<'id>) -> Vec3 {
        let v = self.corners(c);
        let (o, sy, sz) = (c.offset, self.stride_y, self.stride_z);
        let [x0, y0, z0] = c.base;
        // Neighbours one step outside the cell along each axis, clamped at the lattice faces;
        // the divisor is the index distance, so faces get one-sided differences.
        let (xm, xp) = (x0.saturating_sub(1), (x0 + 2).min(self.n[0] - 1));
        let (ym, yp) = (y0.saturating_sub(1), (y0 + 2).min(self.n[1] - 1));
        let (zm, zp) = (z0.saturating_sub(1), (z0 + 2).min(self.n[2] - 1));
        let (dxm, dxp) = (x0 - xm, xp - x0);
        let (dym, dyp) = (y0 - ym, yp - y0);
        let (dzm, dzp) = (z0 - zm, zp - z0);
        let inv_h = self.inv_cellsize;
        let mut g = [Vec3::ZERO; 8];
        for dz in 0..2 {
            for dy in 0..2 {
                // x: corner x0 differences (x0 + 1) - xm, corner x0 + 1 differences xp - x0.
                let row = o + dy * sy + dz * sz;
                let i = dz * 4 + dy * 2;
                let below = self.at(row - dxm);
                let above = self.at(row + dxp);
                g[i].x = (v[i + 1] - below) / (1 + dxm) as f32;
                g[i + 1].x = (above - v[i]) / dxp as f32;
            }
        }
        for dz in 0..2 {
            for dx in 0..2 {
                let col = o + dx + dz * sz;
                let i = dz * 4 + dx;
                let below = self.at(col - dym * sy);
                let above = self.at(col + dyp * sy);
                g[i].y = (v[i + 2] - below) / (1 + dym) as f32;
                g[i + 2].y = (above - v[i]) / dyp as f32;
            }
        }
        for dy in 0..2 {
            for dx in 0..2 {
                let pillar = o + dx + dy * sy;
                let i = dy * 2 + dx;
                let below = self.at(pillar - dzm * sz);
                let above = self.at(pillar + dzp * sz);
                g[i].z = (v[i + 4] - below) / (1 + dzm) as f32;
                g[i + 4].z = (above - v[i]) / dzp as f32;
            }
        }
        // The cell size scales the blend, not each difference: one multiply per axis instead
        // of eight, the same up to rounding (the divisions by 1 or 2 above are exact).
        blend8(g, c.frac) * inv_h
    }
}

/// Trilinear blend of 8 lanes of corners `c[corner][lane]` (corners ordered `[z][y][x]`) with
/// offsets `frac[axis][lane]`, written once over [`F32x8`]: the same formula and order of
/// operations as the scalar blend.
#[inline(always)]
fn blend_lanes<I: Isa>(isa: I, c: &[[f32; LANES]; 8], frac: &[[f32; LANES]; 3]) -> [f32; LANES] {
    let one = isa.lanes(1.0);
    let load = F32x8::<I>::load;
    let (fx, fy, fz) = (
        load(isa, &frac[0]),
        load(isa, &frac[1]),
        load(isa, &frac[2]),
    );
    let x0 = lerp(one, load(isa, &c[0]), load(isa, &c[1]), fx);
    let x1 = lerp(one, load(isa, &c[2]), load(isa, &c[3]), fx);
    let x2 = lerp(one, load(isa, &c[4]), load(isa, &c[5]), fx);
    let x3 = lerp(one, load(isa, &c[6]), load(isa, &c[7]), fx);
    let (y0, y1) = (lerp(one, x0, x1, fy), lerp(one, x2, x3, fy));
    lerp(one, y0, y1, fz).to_array()
}

/// `a * (1 - t) + b * t`, as the scalar blend computes it.
#[inline(always)]
fn lerp<I: Isa>(one: F32x8<I>, a: F32x8<I>, b: F32x8<I>, t: F32x8<I>) -> F32x8<I> {
    a * (one - t) + b * t
}

/// [`blend_lanes`]' AVX2 instantiation as a function of its own: shared by the values and the
/// three gradient axes of a packet rather than inlined into each.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
fn blend_lanes_avx(avx: Avx2, c: &[[f32; LANES]; 8], frac: &[[f32; LANES]; 3]) -> [f32; LANES] {
    blend_lanes(avx, c, frac)
}

/// One axis of the packet gradient: the corner differences along `axis` (`(c1 - below) * wm`
/// at the low corner of each line, `(above - c0) * wp` at the high one, with `wm`, `wp` 1 or
/// 1/2 per lane; both 1 when `halves` is `None`) blended trilinearly, then times `scale`. Like
/// the scalar gradient: halving is exact, so it commutes with the blend.
#[inline(always)]
fn axis_gradient<'id, I: Isa>(
    isa: I,
    packet: &CellPacket<'id>,
    axis: usize,
    below: &[[f32; LANES]; 4],
    above: &[[f32; LANES]; 4],
    halves: Option<(F32x8<I>, F32x8<I>)>,
    scale: f32,
) -> [f32; LANES] {
    let c = &packet.corners;
    let bit = [1, 2, 4][axis];
    let mut g = [[0.0f32; LANES]; 8];
    for (line, &k0) in LINE_CORNERS[axis].iter().enumerate() {
        let k1 = k0 + bit;
        let (c0, c1) = (F32x8::load(isa, &c[k0]), F32x8::load(isa, &c[k1]));
        let (mut low, mut high) = (
            c1 - F32x8::load(isa, &below[line]),
            F32x8::load(isa, &above[line]) - c0,
        );
        if let Some((wm, wp)) = halves {
            (low, high) = (low * wm, high * wp);
        }
        g[k0] = low.to_array();
        g[k1] = high.to_array();
    }
    let blended = match isa.avx2() {
        // SAFETY: the token proves AVX, the function's feature.
        #[cfg(target_arch = "x86_64")]
        Some(avx) => unsafe { blend_lanes_avx(avx, &g, &packet.frac) },
        _ => blend_lanes(isa, &g, &packet.frac),
    };
    (F32x8::load(isa, &blended) * isa.lanes(scale)).to_array()
}

/// The corner (index `[z][y][x]` in 0..8) at the low end of each of a cell's 4 lines along
/// x, y and z, in the order of `CellSampler::line_offsets`.
const LINE_CORNERS: [[usize; 4]; 3] = [[0, 2, 4, 6], [0, 1, 4, 5], [0, 1, 2, 3]];

/// Trilinear blend of corners ordered `[z][y][x]`, in the same order of operations as the
/// reference sampler so both give the same bits for the same inputs.
#[inline(always)]
fn blend8<V>(c: [V; 8], f: Vec3) -> V
where
    V: Copy + std::ops::Mul<f32, Output = V> + std::ops::Add<Output = V>,
{
    let lerp = |a: V, b: V, t: f32| a * (1.0 - t) + b * t;
    let y0 = lerp(lerp(c[0], c[1], f.x), lerp(c[2], c[3], f.x), f.y);
    let y1 = lerp(lerp(c[4], c[5], f.x), lerp(c[6], c[7], f.x), f.y);
    lerp(y0, y1, f.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[cfg(target_arch = "x86_64")]
    use crate::simd::Avx2;
    use crate::simd::Portable;
    use crate::volume::sampler;

    /// Packets (portable and AVX2) equal single samples, value and gradient, for every voxel
    /// type.
    #[test]
    fn packets_equal_single_samples() {
        let dims = [7, 5, 6];
        let count: usize = dims.iter().product();
        let wide: Vec<u16> = (0..count).map(|i| (i * 7919 % 1000) as u16).collect();
        packets_equal_single_samples_for(Grid::new(dims, wide).unwrap());
        // u8, u16, i16 and f32 voxels take their own AVX2 fetches.
        let bytes: Vec<u8> = (0..count).map(|i| (i * 7919 % 251) as u8).collect();
        packets_equal_single_samples_for(Grid::new(dims, bytes).unwrap());
        let signed: Vec<i16> = (0..count)
            .map(|i| ((i * 7919 % 60001) as i32 - 30000) as i16)
            .collect();
        packets_equal_single_samples_for(Grid::new(dims, signed).unwrap());
        let big: Vec<u16> = (0..count).map(|i| (i * 7919 % 65521) as u16).collect();
        packets_equal_single_samples_for(Grid::new(dims, big).unwrap());
        let floats: Vec<f32> = (0..count).map(|i| (i as f32 * 0.37).sin()).collect();
        packets_equal_single_samples_for(Grid::new(dims, floats).unwrap());
        // The other voxel types take the generic fetch, in packets all the same.
        let signed_bytes: Vec<i8> = (0..count).map(|i| (i * 7919 % 251) as i8).collect();
        packets_equal_single_samples_for(Grid::new(dims, signed_bytes).unwrap());
        let words: Vec<u32> = (0..count)
            .map(|i| (i * 2_654_435_761 % 100_003) as u32)
            .collect();
        packets_equal_single_samples_for(Grid::new(dims, words).unwrap());
        let signed_words: Vec<i32> = (0..count).map(|i| (i as i32 - 100) * 977).collect();
        packets_equal_single_samples_for(Grid::new(dims, signed_words).unwrap());
        let doubles: Vec<f64> = (0..count).map(|i| (i as f64 * 0.61).cos() * 1e3).collect();
        packets_equal_single_samples_for(Grid::new(dims, doubles).unwrap());
    }

    /// The AVX2 fetches read four bytes a lane for u8 pairs, placed by the row (from the pair
    /// for the lowest corner, up to it for the others): at the lattice's first and last cells,
    /// on the smallest lattices, they must still bring in exactly the portable fetch's voxels.
    #[test]
    fn wide_reads_at_the_lattice_ends_match_the_portable_fetch() {
        for dims in [[2, 2, 2], [2, 3, 2], [3, 2, 4], [4, 4, 4], [5, 4, 3]] {
            let count: usize = dims.iter().product();
            let max = dims.map(|n| n as f32 - 1.0);
            // Lanes at the first cell, the last cell (on and just inside the far corner), the
            // other extreme corners, and inside the last interior cell (the interior paths'
            // reads below and above the cell).
            let corners = [
                [0.0, 0.0, 0.0],
                max,
                max.map(|m| m - 0.25),
                [max[0], 0.0, 0.0],
                [0.0, max[1], 0.0],
                [0.0, 0.0, max[2]],
                [max[0], max[1], 0.0],
                max.map(|m| (m - 1.5).max(0.0)),
            ];
            let mut l = [[0.0f32; LANES]; 3];
            for (i, c) in corners.iter().enumerate() {
                for axis in 0..3 {
                    l[axis][i] = c[axis];
                }
            }
            let interior_only = [
                [max[0] - 1.5; LANES],
                [max[1] - 1.5; LANES],
                [max[2] - 1.5; LANES],
            ];
            let bytes: Vec<u8> = (0..count).map(|i| (i * 37 % 251 + 1) as u8).collect();
            let grid = Grid::new(dims, bytes).unwrap();
            packet_equals_single_samples(&grid, l, false);
            let words: Vec<u16> = (0..count).map(|i| (i * 7919 % 65521) as u16).collect();
            let grid16 = Grid::new(dims, words).unwrap();
            packet_equals_single_samples(&grid16, l, false);
            let floats: Vec<f32> = (0..count).map(|i| (i as f32 * 0.37).sin()).collect();
            let grid32 = Grid::new(dims, floats).unwrap();
            packet_equals_single_samples(&grid32, l, false);
            if dims.iter().all(|&n| n >= 4) {
                packet_equals_single_samples(&grid, interior_only, true);
                packet_equals_single_samples(&grid16, interior_only, true);
                packet_equals_single_samples(&grid32, interior_only, true);
            }
        }
    }

    fn packets_equal_single_samples_for<T: Voxel>(grid: Grid<T>) {
        // Lanes on and beyond the faces (and a NaN), then lanes all inside, which take the
        // interior gradient path (`is_interior_avx`).
        let mut faces = [[0.0f32; LANES]; 3];
        let mut inside = [[0.0f32; LANES]; 3];
        for i in 0..LANES {
            faces[0][i] = i as f32 * 0.9 - 0.5;
            faces[1][i] = (i as f32 * 0.57).fract() * 4.2;
            faces[2][i] = if i == 3 { f32::NAN } else { i as f32 * 0.77 };
            inside[0][i] = 1.0 + (i as f32 * 0.37).fract() * 2.9;
            inside[1][i] = 1.2 + (i as f32 * 0.61).fract() * 0.7;
            inside[2][i] = 1.0 + (i as f32 * 0.83).fract() * 1.9;
        }
        packet_equals_single_samples(&grid, faces, false);
        packet_equals_single_samples(&grid, inside, true);
        // At a face along one axis only: the other two take the interior path on their own
        // (`interior_axes_avx`).
        for axis in 0..3 {
            let mut one_face = inside;
            one_face[axis] = faces[0];
            packet_equals_single_samples(&grid, one_face, false);
        }
    }

    fn packet_equals_single_samples<T: Voxel>(
        grid: &Grid<T>,
        l: [[f32; LANES]; 3],
        interior: bool,
    ) {
        let fast = CellSampler::branded(grid, Vec3::ONE);
        let (values, packet) = fast.values(Portable, l);
        #[cfg(target_arch = "x86_64")]
        if let Some(avx) = Avx2::detect() {
            let (avx_values, avx_packet) = fast.values(avx, l);
            assert_eq!(avx_values, values);
            assert_eq!(fast.is_interior_avx(avx, &avx_packet), interior);
            let g_avx = fast.gradients(avx, &avx_packet);
            for i in 0..LANES {
                let g = fast.gradient(&packet.lane(i));
                assert_eq!(
                    (g_avx[0][i], g_avx[1][i], g_avx[2][i]),
                    (g.x, g.y, g.z),
                    "lane {i}"
                );
            }
        }
        assert_eq!(fast.is_interior(Portable, &packet), interior);
        let g_portable = fast.gradients(Portable, &packet);
        for i in 0..LANES {
            let cell = fast.cell(Vec3::new(l[0][i], l[1][i], l[2][i]));
            assert_eq!(values[i], fast.value(&cell), "lane {i}");
            let g = fast.gradient(&cell);
            assert_eq!(fast.gradient(&packet.lane(i)), g);
            assert_eq!(
                (g_portable[0][i], g_portable[1][i], g_portable[2][i]),
                (g.x, g.y, g.z),
                "portable packet gradient, lane {i}"
            );
        }
    }

    #[test]
    fn equals_the_reference_sampler_everywhere() {
        // Small axes (2 and 3 points) exercise the one-sided faces from both sides at once.
        for dims in [[2, 2, 2], [3, 2, 5], [6, 7, 4], [9, 3, 2]] {
            let count: usize = dims.iter().product();
            let data: Vec<f32> = (0..count)
                .map(|i| ((i * 37 % 11) as f32 * 0.7).sin() * 10.0)
                .collect();
            let grid = Grid::new(dims, data).unwrap();
            let cellsize = Vec3::new(0.5, 2.0, 0.3);
            let fast = CellSampler::branded(&grid, cellsize);
            let max = Vec3::new(
                dims[0] as f32 - 1.0,
                dims[1] as f32 - 1.0,
                dims[2] as f32 - 1.0,
            );
            for i in 0..400 {
                let f = i as f32;
                // Points inside, on faces and corners, and slightly outside.
                let l = Vec3::new(
                    (f * 0.137).fract(),
                    (f * 0.291).fract(),
                    (f * 0.533).fract(),
                ) * (max + 0.2)
                    - 0.1;
                let l = if i % 50 == 0 { max } else { l };
                let cell = fast.cell(l);
                let (v_ref, v_fast) = (sampler::trilinear(&grid, l), fast.value(&cell));
                assert!(
                    (v_ref - v_fast).abs() <= 1e-5 * v_ref.abs().max(1.0),
                    "{dims:?} {l}: {v_ref} {v_fast}"
                );
                let (g_ref, g_fast) = (sampler::gradient(&grid, l, cellsize), fast.gradient(&cell));
                assert!(
                    (g_ref - g_fast).abs().max_element()
                        <= 1e-4 * g_ref.abs().max_element().max(1.0),
                    "{dims:?} {l}: {g_ref} {g_fast}"
                );
            }
        }
    }
}
