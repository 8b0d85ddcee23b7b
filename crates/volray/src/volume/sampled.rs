//! A sampled volume: lattice data in a box, its transfer function and how it is marched.

use super::{
    CellBox, CellOccupancy, ClipPlane, CutSurface, Grid, KeptPieces, Lattice, MACROCELL_CELLS,
    MacrocellGrid, PreintegratedTable, RangeBricks, RescaledTransfer, ShadowMethod, TrackingGrid,
    TrackingScale, TransferFunction, TransferTable, VolumeMaterial, Voxel, VoxelData, sampler,
};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::math::{Aabb, Interval, Ray, Vec3};
use std::sync::OnceLock;

/// How the marching step is chosen.
///
/// ```
/// use volray::volume::StepSize;
///
/// // Half a cell (the default of scene files), or a distance in world units.
/// let (cells, world) = (StepSize::Cells(0.5), StepSize::World(0.01));
/// assert_ne!(cells, world);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepSize {
    /// A fraction of a cell: `world_step = cell_step * |cellsize| / sqrt(3)`, which for cubic
    /// cells is `cell_step` times the cell side.
    Cells(f32),
    /// A step in world units.
    World(f32),
}

/// A box-bounded sampled volume ready to be marched.
///
/// The data, its placement and its classification (transfer function, step, density scale)
/// are fixed by [`Volume::new`] and changed only through setters, because the derived tables
/// (per-step opacities, the macrocell grid, the cell occupancy) must follow them. How the
/// samples are lit is a [`VolumeMaterial`], valid by construction.
///
/// ```
/// use volray::color::Rgb;
/// use volray::math::{Aabb, Vec3};
/// use volray::volume::{
///     ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
///     VoxelData,
/// };
///
/// let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [3, 3, 3]).unwrap();
/// let data = VoxelData::U8(Grid::new([3, 3, 3], (0u8..27).collect())?);
/// let point = |value, attenuation| ControlPoint { value, color: Rgb::ONE, attenuation };
/// let tf = TransferFunction::new(vec![point(0.0, 0.0), point(26.0, 4.0)]).unwrap();
/// let mut volume = Volume::new(lattice, data.clone(), tf.clone(), StepSize::Cells(0.5), 1.0)?
///     .with_material(VolumeMaterial::new(VolumeShading::Emission));
/// assert!((volume.world_step() - 0.25).abs() < 1e-6); // half a cell of side 0.5
/// volume.set_density_scale(2.0)?;
/// volume.material_mut().set_termination(0.99)?;
/// // A step that would never advance is refused, not rendered forever.
/// assert!(Volume::new(lattice, data, tf, StepSize::World(0.0), 1.0).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Volume {
    /// Where the lattice sits.
    pub(crate) lattice: Lattice,
    /// The voxels.
    pub(crate) data: VoxelData,
    /// The transfer function in data units.
    pub(crate) transfer: TransferFunction,
    /// The transfer function rescaled to per-step opacity for `world_step`.
    pub(crate) rescaled: RescaledTransfer,
    /// Distance between samples along a ray, in world units.
    pub(crate) world_step: f32,
    /// Multiplies every attenuation.
    pub(crate) density_scale: f32,
    /// How the samples are lit.
    pub(crate) material: VolumeMaterial,
    /// `rescaled` as a dense table, for the fast path.
    pub(crate) table: TransferTable,
    /// Value ranges of blocks of cells and which of them the transfer function can see.
    pub(crate) macrocells: MacrocellGrid,
    /// Which single cells the table can see (the fast path's finest skipping).
    pub(crate) occupancy: CellOccupancy,
    /// The majorants delta and ratio tracking walk under `MajorantKind::Auto` (chosen from
    /// the macrocells' majorants, renewed with them).
    pub(crate) tracking: TrackingGrid,
    /// Value ranges of small blocks of cells, for the modes that skip by value range; built
    /// on first use (a composited volume never needs them).
    pub(crate) bricks: OnceLock<RangeBricks>,
    /// The pre-integrated segment table for this step, built on first use (only volumes
    /// whose material asks for pre-integration need it) and dropped when the transfer
    /// function or the density changes.
    pub(crate) preintegrated: OnceLock<PreintegratedTable>,
    /// The one value every voxel holds, if they all hold the same
    /// ([`VoxelData::constant_value`]): found once (the voxels never change after
    /// construction), for the choice of `tracking`.
    pub(crate) constant: OnceLock<Option<f32>>,
    /// Where this volume sits in the volume it is a brick of ([`Volume::brick`]); `None` for
    /// a whole volume.
    pub(crate) brick: Option<BrickFrame>,
}

/// A brick's place in the whole volume it was cut from, for sort-last rendering: the walk
/// computes sample positions in the whole lattice's coordinates and then subtracts `offset`,
/// the brick's first lattice point. A coordinate `x >= 0` minus an integer `n <= x` below
/// 2^24 is exact in floating point (the difference is a multiple of `x`'s unit in the last
/// place and no larger than `x`), so the brick reads the very cells, fractions and values the
/// whole volume does, and the ray's part in the brick is clipped to the box of cells it owns,
/// whose inner faces bricks that meet share bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BrickFrame {
    /// The whole volume's lattice.
    whole: Lattice,
    /// The brick's first lattice point in the whole lattice.
    offset: Vec3,
    /// The box of the cells the brick owns, in the lattice's frame.
    owned: Aabb,
}

impl BrickFrame {
    /// True when `local` (a ray in the lattice's frame) runs inside the far face of the owned
    /// box on an axis it is parallel to, where that face is shared with the next brick: slab
    /// clipping keeps such a ray in both bricks, and the brick beyond owns it (the box is
    /// half-open at inner far faces, as the march is in `t`).
    fn on_inner_far_face(&self, local: &Ray) -> bool {
        let whole = self.whole.local_bounds();
        (0..3).any(|a| {
            local.dir[a].abs() < f32::MIN_POSITIVE
                && local.origin[a] == self.owned.max[a]
                && self.owned.max[a] != whole.max[a]
        })
    }
}

impl Volume {
    /// The volume of `data` on `lattice` with `transfer`; the per-step opacities are computed
    /// here (the "rescale" step). Errors when the data's dims are not the lattice's, when the
    /// step is not a positive finite length, or when `density_scale` is negative or not finite.
    pub fn new(
        lattice: Lattice,
        data: VoxelData,
        transfer: TransferFunction,
        step: StepSize,
        density_scale: f32,
    ) -> Result<Self> {
        if data.dims() != lattice.dims() {
            let (d, l) = (data.dims(), lattice.dims());
            return Err(Error::Invalid(format!(
                "the data is {}x{}x{} voxels but the lattice has {}x{}x{} points",
                d[0], d[1], d[2], l[0], l[1], l[2]
            )));
        }
        let world_step = match step {
            StepSize::Cells(c) => c * lattice.cellsize().length() / 3f32.sqrt(),
            StepSize::World(w) => w,
        };
        check_step(world_step, lattice.bounds().extent().length())?;
        check_density_scale(density_scale)?;
        check_extinction(&transfer, density_scale)?;
        let rescaled = transfer.rescale(density_scale * world_step);
        let table = TransferTable::new(&rescaled);
        let mut macrocells = MacrocellGrid::build(&data, MACROCELL_CELLS);
        macrocells.update_active(&rescaled, &table);
        macrocells.update_majorants(&transfer, density_scale);
        let occupancy = CellOccupancy::build(&data, &table);
        let mut volume = Volume {
            lattice,
            data,
            transfer,
            rescaled,
            world_step,
            density_scale,
            material: VolumeMaterial::default(),
            table,
            macrocells,
            occupancy,
            tracking: TrackingGrid::Global,
            bricks: OnceLock::new(),
            preintegrated: OnceLock::new(),
            constant: OnceLock::new(),
            brick: None,
        };
        volume.choose_tracking();
        Ok(volume)
    }

    /// The brick of this volume that owns `cells` (of the whole lattice), for sort-last
    /// rendering: a copy of the lattice points its cells and `ghost` more layers around them
    /// read ([`GHOST_LAYERS`](crate::render::sort_last::GHOST_LAYERS) for gradients and
    /// rounding at the faces), with the same classification, step and material. Its samples
    /// are the whole volume's samples in those cells, value for value, and a ray's march
    /// through it covers exactly the part of the ray in the owned cells (half-open at the far
    /// face), so the bricks of a [`KdSplit`](super::KdSplit) composited in visibility order
    /// give the whole volume's march. Errors when `cells` leaves the lattice.
    pub fn brick(&self, cells: &CellBox, ghost: usize) -> Result<Volume> {
        if self.brick.is_some() {
            return Err(Error::Invalid("a brick cannot be split again".into()));
        }
        let dims = self.lattice.dims();
        if (0..3).any(|a| cells.lo[a] >= cells.hi[a] || cells.hi[a] + 1 > dims[a]) {
            return Err(Error::Invalid(format!(
                "cells {:?} .. {:?} are not a box of the {}x{}x{} lattice's cells",
                cells.lo, cells.hi, dims[0], dims[1], dims[2]
            )));
        }
        let (lo, hi) = cells.points(dims, ghost);
        let window_dims = std::array::from_fn(|a| hi[a] - lo[a]);
        let data = self.data.window(lo, window_dims)?;
        let mut volume = Volume::brick_of(
            self.lattice,
            cells,
            lo,
            data,
            self.transfer.clone(),
            StepSize::World(self.world_step),
            self.density_scale,
        )?
        .with_material(self.material.clone());
        if self.macrocells.cells() != MACROCELL_CELLS {
            volume.set_macrocell_size(self.macrocells.cells());
        }
        Ok(volume)
    }

    /// The brick that owns `cells` of a volume on the lattice `whole`, built from the lattice
    /// points it reads (`data`, the window at `lo` of the whole volume's points, as a reader
    /// returns it for [`BrickOf`](crate::io::window::BrickOf)): the same as [`Volume::new`]
    /// of the whole volume, then [`Volume::brick`], without the whole volume in memory. The
    /// step is measured on the whole lattice, so every brick samples at the whole volume's
    /// positions. Errors as [`Volume::new`] does, and when the window does not hold the cells
    /// and their corners.
    pub fn brick_of(
        whole: Lattice,
        cells: &CellBox,
        lo: [usize; 3],
        data: VoxelData,
        transfer: TransferFunction,
        step: StepSize,
        density_scale: f32,
    ) -> Result<Volume> {
        let window_dims = data.dims();
        let holds = (0..3).all(|a| {
            lo[a] <= cells.lo[a]
                && cells.lo[a] < cells.hi[a]
                && cells.hi[a] < lo[a] + window_dims[a]
                && lo[a] + window_dims[a] <= whole.dims()[a]
        });
        if !holds {
            return Err(Error::Invalid(format!(
                "a window of {window_dims:?} points at {lo:?} does not hold cells {:?} .. {:?} \
                 of the {:?} lattice",
                cells.lo,
                cells.hi,
                whole.dims()
            )));
        }
        let lattice = whole
            .window(lo, window_dims)
            .ok_or_else(|| Error::Invalid(format!("no lattice window at {lo:?}")))?;
        let world_step = match step {
            StepSize::Cells(c) => c * whole.cellsize().length() / 3f32.sqrt(),
            StepSize::World(w) => w,
        };
        let mut volume = Volume::new(
            lattice,
            data,
            transfer,
            StepSize::World(world_step),
            density_scale,
        )?;
        volume.brick = Some(BrickFrame {
            whole,
            offset: Vec3::new(lo[0] as f32, lo[1] as f32, lo[2] as f32),
            owned: whole.local_box_of_points(cells.lo, cells.hi),
        });
        Ok(volume)
    }

    /// The box a ray marches in, in the lattice's frame: the lattice's, or the cells a brick
    /// owns.
    #[inline]
    fn owned_bounds(&self) -> Aabb {
        self.brick
            .as_ref()
            .map_or(self.lattice.local_bounds(), |b| b.owned)
    }

    /// Whether this volume is a brick of a larger one ([`Volume::brick`]).
    #[must_use]
    pub fn is_brick(&self) -> bool {
        self.brick.is_some()
    }

    /// The lattice of the whole volume: of which a brick holds a window, or this volume's own.
    #[must_use]
    pub fn whole_lattice(&self) -> &Lattice {
        self.brick.as_ref().map_or(&self.lattice, |b| &b.whole)
    }

    /// The lattice sample positions are computed in and what is then subtracted from them:
    /// the volume's own lattice and zero, or for a brick the whole lattice and the brick's
    /// first point ([`BrickFrame`]).
    #[inline]
    pub(crate) fn sample_frame(&self) -> (&Lattice, Vec3) {
        match &self.brick {
            None => (&self.lattice, Vec3::ZERO),
            Some(b) => (&b.whole, b.offset),
        }
    }

    /// Continuous coordinates of the world point `p` in this volume's data (of a brick, in
    /// its own voxels, equal bit for bit to the whole volume's minus the brick's offset).
    #[must_use]
    #[inline]
    pub(crate) fn lattice_coords(&self, p: Vec3) -> Vec3 {
        let (lattice, offset) = self.sample_frame();
        lattice.lattice_from_world(p) - offset
    }

    /// This volume lit by `material`.
    #[must_use]
    pub fn with_material(mut self, material: VolumeMaterial) -> Self {
        self.material = material;
        self
    }

    /// How the samples are lit.
    #[must_use]
    pub fn material(&self) -> &VolumeMaterial {
        &self.material
    }

    /// How the samples are lit, to change through its checked setters.
    pub fn material_mut(&mut self) -> &mut VolumeMaterial {
        &mut self.material
    }

    /// How `PhongShadowed` samples find their light: the material's method, or a light grid of
    /// [`default_light_grid`] points when it names none.
    #[must_use]
    pub fn shadow_method(&self) -> ShadowMethod {
        // A brick's grid is the whole volume's, so its points are those of one process.
        self.material.shadows().unwrap_or(ShadowMethod::Grid {
            dims: default_light_grid(self.whole_lattice().dims()),
        })
    }

    /// Where the lattice sits.
    #[must_use]
    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }

    /// The voxels.
    #[must_use]
    pub fn data(&self) -> &VoxelData {
        &self.data
    }

    /// The transfer function in data units.
    #[must_use]
    pub fn transfer(&self) -> &TransferFunction {
        &self.transfer
    }

    /// Distance between samples along a ray, in world units.
    #[must_use]
    pub fn world_step(&self) -> f32 {
        self.world_step
    }

    /// The multiplier of every attenuation.
    #[must_use]
    pub fn density_scale(&self) -> f32 {
        self.density_scale
    }

    /// The fraction of the volume's macrocells (blocks of 16^3 cells unless
    /// [`Volume::set_macrocell_size`] says otherwise) that the transfer function can see: the
    /// rest is skipped by every ray. 1 when nothing can be skipped.
    #[must_use]
    pub fn active_fraction(&self) -> f32 {
        self.macrocells.active_fraction()
    }

    /// Sets the attenuation multiplier and rebuilds what depends on it; errors (leaving the
    /// volume unchanged) unless it is finite and non-negative.
    pub fn set_density_scale(&mut self, density_scale: f32) -> Result<()> {
        check_density_scale(density_scale)?;
        check_extinction(&self.transfer, density_scale)?;
        self.density_scale = density_scale;
        self.set_transfer(self.transfer.clone())
    }

    /// Replaces the transfer function: rescales it and rebuilds only what depends on it (the
    /// macrocells' activity mask and majorants, the cell occupancy), not the value ranges.
    /// Errors (leaving the volume unchanged) when its attenuations times the density scale
    /// overflow to infinity.
    pub fn set_transfer(&mut self, transfer: TransferFunction) -> Result<()> {
        check_extinction(&transfer, self.density_scale)?;
        self.rescaled = transfer.rescale(self.density_scale * self.world_step);
        self.transfer = transfer;
        self.table = TransferTable::new(&self.rescaled);
        self.macrocells.update_active(&self.rescaled, &self.table);
        self.macrocells
            .update_majorants(&self.transfer, self.density_scale);
        // The old bits go before the new are built: a bit a voxel, they are tens of MiB for
        // a brick of a large volume, and no step below can fail.
        self.occupancy = CellOccupancy::default();
        self.occupancy = CellOccupancy::build(&self.data, &self.table);
        self.preintegrated = OnceLock::new();
        self.choose_tracking();
        Ok(())
    }

    /// Renews the tracking majorants' choice after the macrocells' majorants changed: the
    /// closed form where every voxel holds the same value, else the cost model's choice.
    fn choose_tracking(&mut self) {
        let constant = *self.constant.get_or_init(|| self.data.constant_value());
        self.tracking = match constant {
            Some(value) => {
                let (color, attenuation) = self.transfer.lookup(value);
                TrackingGrid::Homogeneous {
                    sigma_t: attenuation * self.density_scale,
                    color,
                }
            }
            None => {
                let scale = tracking_scale(&self.lattice);
                TrackingGrid::choose(&self.macrocells, &self.transfer, self.density_scale, scale)
            }
        };
    }

    /// The macrocell edge, in lattice cells, of the local majorants that delta and ratio
    /// tracking walk under `[path] majorant = "auto"` (the default), or `None` when one
    /// global majorant is expected to cost less (a dense medium, where walking the
    /// macrocells costs more than the null collisions it saves) and for a homogeneous
    /// medium, which is not tracked ([`Volume::homogeneous_medium`]).
    #[must_use]
    pub fn tracking_macrocell_cells(&self) -> Option<usize> {
        self.tracking_grid().map(MacrocellGrid::cells)
    }

    /// The extinction `sigma_t` and the transfer-function colour of a homogeneous medium:
    /// when every voxel holds the same finite value, every point of the box has the same
    /// medium, so delta and ratio tracking under `[path] majorant = "auto"` sample it in
    /// closed form (free flights `-ln(1 - u) / sigma_t`, transmittance `exp(-sigma_t d)`).
    /// `None` for any other volume.
    ///
    /// ```
    /// use volray::color::Rgb;
    /// use volray::math::{Aabb, Vec3};
    /// use volray::volume::*;
    ///
    /// let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [2, 2, 2]).unwrap();
    /// let point = ControlPoint { value: 1.0, color: Rgb::ONE, attenuation: 3.0 };
    /// let tf = TransferFunction::new(vec![point]).unwrap();
    /// let fog = VoxelData::F32(Grid::new([2, 2, 2], vec![1.0; 8])?);
    /// let fog = Volume::new(lattice, fog, tf, StepSize::Cells(0.5), 2.0)?;
    /// assert_eq!(fog.homogeneous_medium(), Some((6.0, Rgb::ONE)));
    /// # Ok::<(), volray::Error>(())
    /// ```
    #[must_use]
    #[inline]
    pub fn homogeneous_medium(&self) -> Option<(f32, Rgb)> {
        match self.tracking {
            TrackingGrid::Homogeneous { sigma_t, color } => Some((sigma_t, color)),
            TrackingGrid::Macrocells | TrackingGrid::Coarse(_) | TrackingGrid::Global => None,
        }
    }

    /// The grid of local majorants tracking walks, `None` for one global majorant.
    pub(crate) fn tracking_grid(&self) -> Option<&MacrocellGrid> {
        match &self.tracking {
            TrackingGrid::Macrocells => Some(&self.macrocells),
            TrackingGrid::Coarse(grid) => Some(grid),
            TrackingGrid::Global | TrackingGrid::Homogeneous { .. } => None,
        }
    }

    /// Rebuilds the macrocell grid with `cells` lattice cells per macrocell edge.
    pub fn set_macrocell_size(&mut self, cells: usize) {
        self.macrocells = MacrocellGrid::build(&self.data, cells);
        self.macrocells.update_active(&self.rescaled, &self.table);
        self.macrocells
            .update_majorants(&self.transfer, self.density_scale);
        self.choose_tracking();
    }

    /// The parts of `segment` (from [`Volume::ray_interval`]) that the crop box and the clip
    /// sphere keep: the whole segment when neither is set.
    #[must_use]
    pub fn kept_pieces(&self, ray: &Ray, segment: Interval) -> KeptPieces {
        let m = &self.material;
        if !m.has_cuts() {
            return KeptPieces::whole(segment);
        }
        let local = self.lattice.local_ray(ray);
        KeptPieces::cut(ray, &local, segment, m.crop(), m.clip_sphere())
    }

    /// The normal (world frame, either orientation) of the cut surface where a kept piece of
    /// `ray` begins at `t`: the clip plane it entered through (`surface` `None`), a crop
    /// plane's axis, or the clip sphere. `None` when the piece begins at the box or at the
    /// ray's start, where there is no cut face.
    #[must_use]
    pub(crate) fn cut_normal(
        &self,
        ray: &Ray,
        range: Interval,
        t: f32,
        surface: Option<CutSurface>,
    ) -> Option<Vec3> {
        let m = &self.material;
        match surface {
            Some(CutSurface::CropPlane(axis)) => {
                let mut n = Vec3::ZERO;
                n[axis] = 1.0;
                Some(self.lattice.world_from_local(n))
            }
            Some(CutSurface::Sphere) => m.clip_sphere().map(|s| ray.at(t) - s.center()),
            None => {
                // A clip plane cut the segment's start when the box alone starts it earlier.
                let lattice = &self.lattice;
                let box_entry = self.owned_bounds().clip(&lattice.local_ray(ray), range).min;
                if t <= box_entry.max(range.min) {
                    return None;
                }
                let crossing =
                    |c: &ClipPlane| (c.d() - c.normal().dot(ray.origin)) / c.normal().dot(ray.dir);
                m.clip()
                    .iter()
                    .filter(|c| c.normal().dot(ray.dir) < 0.0)
                    .min_by(|a, b| (crossing(a) - t).abs().total_cmp(&(crossing(b) - t).abs()))
                    .map(ClipPlane::normal)
            }
        }
    }

    /// The factor of the gradient opacity curve for a reference sample at lattice coordinates
    /// `l` of `grid` (this volume's data): 1 without a curve.
    #[must_use]
    #[inline]
    pub(crate) fn gradient_factor<T: Voxel>(&self, grid: &Grid<T>, l: Vec3) -> f32 {
        let Some(curve) = self.material.gradient_opacity() else {
            return 1.0;
        };
        let lattice = &self.lattice;
        let g = sampler::reconstruct_gradient(grid, l, lattice.cellsize(), self.material.filter());
        curve.at(lattice.world_from_local(g).length())
    }

    /// The pre-integrated segment table of the transfer function for this volume's step and
    /// density, built by the first caller.
    #[must_use]
    pub fn preintegrated_table(&self) -> &PreintegratedTable {
        self.preintegrated.get_or_init(|| {
            let scale = self.density_scale * self.world_step;
            PreintegratedTable::new(&self.transfer, scale, &self.table)
        })
    }

    /// The value ranges of the volume's bricks, built by the first caller (the data never
    /// changes after construction, so they stay valid).
    pub(crate) fn range_bricks(&self) -> &RangeBricks {
        self.bricks.get_or_init(|| RangeBricks::build(&self.data))
    }

    /// The world box around the volume (the volume's own box when it is axis-aligned).
    #[must_use]
    pub fn bounds(&self) -> Aabb {
        self.lattice.bounds()
    }

    /// The box its light grids span: the whole volume's, for a brick too, so that a brick's
    /// grid points are the whole volume's.
    #[must_use]
    pub fn light_grid_bounds(&self) -> Aabb {
        self.whole_lattice().bounds()
    }

    /// The part of `range` where the ray is inside the box and on the kept side of every clip
    /// plane. The kept set is convex (a box cut by half-spaces), so this is one interval.
    #[must_use]
    pub fn ray_interval(&self, ray: &Ray, range: Interval) -> Interval {
        let local = self.lattice.local_ray(ray);
        if let Some(brick) = &self.brick
            && brick.on_inner_far_face(&local)
        {
            return Interval::EMPTY;
        }
        self.clip_to_planes(ray, self.owned_bounds().clip(&local, range))
    }

    /// [`Volume::ray_interval`] of the whole volume a brick was cut from (of this volume
    /// when it is whole): where one process's march of the whole volume samples.
    #[must_use]
    pub(crate) fn whole_ray_interval(&self, ray: &Ray, range: Interval) -> Interval {
        let local = self.lattice.local_ray(ray);
        let bounds = self.whole_lattice().local_bounds();
        self.clip_to_planes(ray, bounds.clip(&local, range))
    }

    /// How far, in cells along each lattice axis, a brick's samples reach beyond the cells it
    /// owns for values alone: a pre-integrated sample stands for the segment from the sample
    /// one step before it, which may lie in the brick in front (`world_step / cellsize`); an
    /// isosurface crossing between that sample and the brick's first is refined there and
    /// takes its normal from the gradient, whose central differences reach a cell further;
    /// nothing otherwise.
    #[must_use]
    pub(crate) fn sample_reach(&self) -> Vec3 {
        let step = Vec3::splat(self.world_step) / self.whole_lattice().cellsize();
        self.material.sample_reach().cells(step)
    }

    /// The ghost layers of lattice points a brick of this volume needs around its cells:
    /// `base` (what trilinear values and gradients at the cells need), or more for a
    /// pre-integrated volume (a step beyond the brick's cells) or an isosurface (a step and a
    /// cell), to hold the cell of every point its samples reach with a layer to spare for
    /// rounding.
    #[must_use]
    pub fn brick_ghost(&self, base: usize) -> usize {
        base.max(ghost_layers_for(self.sample_reach().max_element()))
    }

    /// For a brick, the fewest ghost cells its window holds beyond the cells it owns, per
    /// axis, over its faces where the window stops inside the whole lattice (infinite on an
    /// axis where it reaches the lattice's faces: nothing lies beyond them to read); `None`
    /// for a whole volume.
    #[must_use]
    pub(crate) fn ghost_margin(&self) -> Option<Vec3> {
        let brick = self.brick.as_ref()?;
        let (window, whole) = (self.lattice.local_bounds(), brick.whole.local_bounds());
        let cell = self.lattice.cellsize();
        Some(Vec3::from_array(std::array::from_fn(|a| {
            let low = (window.min[a] > whole.min[a])
                .then(|| (brick.owned.min[a] - window.min[a]) / cell[a]);
            let high = (window.max[a] < whole.max[a])
                .then(|| (window.max[a] - brick.owned.max[a]) / cell[a]);
            low.into_iter().chain(high).fold(f32::INFINITY, f32::min)
        })))
    }

    /// Whether this brick's ghost layers fall short, on some axis, of the cells its samples
    /// reach beyond the cells it owns ([`Volume::sample_reach`]); false for a whole volume.
    #[must_use]
    pub(crate) fn ghost_falls_short(&self) -> bool {
        let Some(margin) = self.ghost_margin() else {
            return false;
        };
        let reach = self.sample_reach();
        (0..3).any(|a| margin[a] + 1e-3 < ghost_layers_for(reach[a]) as f32)
    }

    /// The part of `out` on the kept side of every clip plane.
    fn clip_to_planes(&self, ray: &Ray, mut out: Interval) -> Interval {
        for plane in self.material.clip() {
            if out.is_empty() {
                break;
            }
            let along = plane.normal().dot(ray.dir);
            let at_origin = plane.normal().dot(ray.origin);
            if along == 0.0 {
                if at_origin > plane.d() {
                    return Interval::EMPTY;
                }
                continue;
            }
            let t_cross = (plane.d() - at_origin) / along;
            if along > 0.0 {
                out.max = out.max.min(t_cross)
            } else {
                out.min = out.min.max(t_cross)
            }
        }
        out
    }
}

/// The ghost layers that hold the cell of a point `reach` cells beyond a brick's cells, with
/// one to spare for rounding (which also absorbs a reach a few ulps over a whole number, as
/// `cell_step` cells come out of the step's computation); 0 for no reach.
#[must_use]
pub(crate) fn ghost_layers_for(reach: f32) -> usize {
    if reach > 0.0 && reach.is_finite() {
        (reach - 1e-3).ceil().max(0.0) as usize + 1
    } else {
        0
    }
}

/// Errors unless `density_scale` is a finite number >= 0.
fn check_density_scale(density_scale: f32) -> Result<()> {
    if density_scale.is_finite() && density_scale >= 0.0 {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "density_scale must be a number >= 0, got {density_scale}"
        )))
    }
}

/// Errors when the largest extinction, `density_scale` times the largest attenuation, is not
/// finite: tracking steps by `1 / sigma_t`, which would then be zero.
fn check_extinction(transfer: &TransferFunction, density_scale: f32) -> Result<()> {
    let sigma_max = density_scale * transfer.max_attenuation(f32::MIN, f32::MAX);
    if sigma_max.is_finite() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "density_scale {density_scale} times the largest attenuation overflows; \
             scale the transfer function's attenuations down"
        )))
    }
}

/// Errors unless `world_step` is a positive finite distance.
/// The most samples one ray takes through a volume: its box's diagonal over the step. At the
/// default half-cell step a 2048^3 volume needs about 7,100; a step so small that a ray would
/// take more (`cell_step = 1e-6`) would run for hours, or (`world_step = 1e-8`) add steps too
/// small for single precision to the ray distance, and is refused.
pub const MAX_SAMPLES_PER_RAY: f32 = 1_048_576.0;

fn check_step(world_step: f32, diagonal: f32) -> Result<()> {
    if !(world_step.is_finite() && world_step > 0.0) {
        return Err(Error::Invalid(format!(
            "the step between samples must be a positive distance, got {world_step}"
        )));
    }
    let samples = diagonal / world_step;
    if samples > MAX_SAMPLES_PER_RAY {
        return Err(Error::Invalid(format!(
            "a step of {world_step:e} gives {samples:.3e} samples across the volume's box \
             (diagonal {diagonal}), more than the {MAX_SAMPLES_PER_RAY} volray takes per ray"
        )));
    }
    Ok(())
}

/// The default light-grid resolution: one point every `s` voxels per axis, with `s` two voxels
/// or a 64th of the longest axis, whichever is more (the light varies more smoothly than the
/// data, and the grid's cost is its number of points).
#[must_use]
pub fn default_light_grid(dims: [usize; 3]) -> [usize; 3] {
    let longest = dims.iter().copied().max().unwrap_or(2).saturating_sub(1);
    let s = (longest as f32 / 64.0).max(2.0);
    dims.map(|n| (((n.saturating_sub(1)) as f32 / s).ceil() as usize + 1).max(2))
}

/// The lattice's measures the tracking cost model needs, in world units.
fn tracking_scale(lattice: &Lattice) -> TrackingScale {
    let c = lattice.cellsize();
    let e = lattice.local_bounds().extent();
    let faces = e.x * e.y + e.y * e.z + e.z * e.x;
    TrackingScale {
        cells: lattice.dims().map(|n| n - 1),
        cellsize: (c.x + c.y + c.z) / 3.0,
        chord: if faces > 0.0 {
            2.0 * e.x * e.y * e.z / faces
        } else {
            0.0
        },
    }
}
