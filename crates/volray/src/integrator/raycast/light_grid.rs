//! Light-transmittance grids ("shadow volumes"): for one volume and one light, the light that
//! reaches each point of a regular grid over the volume box, computed once with exact shadow
//! rays and then interpolated trilinearly at every shaded sample. The cache keeps the grids of
//! the last render and rebuilds one only when what it depends on (the light, the transfer
//! functions, the volume placement and the surfaces) changed.

use crate::color::Rgb;
use crate::integrator::transmittance::transmittance;
use crate::integrator::{Accel, RayStats};
use crate::light::Light;
use crate::math::{Aabb, Interval, Mat3, Ray, Vec3};
use crate::scene::Scene;
use crate::volume::{ShadowMethod, Volume, VolumeShading};
use std::hash::{DefaultHasher, Hash, Hasher};

/// The light reaching `q` from `light` through the scene: the exact shadow-ray query shared by
/// per-sample shadows and the grid build. The ray starts `start` from `q` (half a step for a
/// volume sample, so the sample does not shadow itself: its own opacity is already composited).
#[must_use]
pub fn light_visibility(
    scene: &Scene,
    light: &Light,
    q: Vec3,
    start: f32,
    accel: Accel,
    stats: &mut RayStats,
) -> Rgb {
    light_visibility_with(light, q, start, |ray, range| {
        transmittance(scene, ray, range, accel, stats)
    })
}

/// [`light_visibility`] with the transmittance along the shadow ray and its range given by
/// `passed` (sort-last rendering: one brick's part of it, or the product over the ranks).
pub(crate) fn light_visibility_with(
    light: &Light,
    q: Vec3,
    start: f32,
    passed: impl FnOnce(&Ray, Interval) -> Rgb,
) -> Rgb {
    let Some(ls) = light.sample(q) else {
        return Rgb::ZERO;
    };
    if start >= ls.distance {
        return Rgb::ONE;
    }
    passed(&Ray::new(q, ls.wi), Interval::new(start, ls.distance))
}

/// The transmittance towards one light at the points of a grid spanning a volume's box.
#[derive(Clone, Debug, PartialEq)]
pub struct LightGrid {
    bounds: Aabb,
    dims: [usize; 3],
    values: Vec<Rgb>,
}

impl LightGrid {
    /// An all-dark grid of `dims` points (each at least 2) over `bounds`, to be filled by
    /// [`LightGrid::slices_mut`].
    #[must_use]
    pub fn new(bounds: Aabb, dims: [usize; 3]) -> Self {
        let dims = dims.map(|n| n.max(2));
        LightGrid {
            bounds,
            dims,
            values: vec![Rgb::ZERO; dims.iter().product()],
        }
    }

    /// Grid points per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The values as z-slices (each `dims[0] * dims[1]` points, x fastest), to fill in parallel.
    pub fn slices_mut(&mut self) -> std::slice::ChunksMut<'_, Rgb> {
        let n = self.dims[0] * self.dims[1];
        self.values.chunks_mut(n)
    }

    /// The trilinearly interpolated transmittance at `p` (clamped to the box).
    #[must_use]
    pub fn lookup(&self, p: Vec3) -> Rgb {
        let n = Vec3::new(
            (self.dims[0] - 1) as f32,
            (self.dims[1] - 1) as f32,
            (self.dims[2] - 1) as f32,
        );
        let g =
            ((p - self.bounds.min) / (self.bounds.max - self.bounds.min) * n).clamp(Vec3::ZERO, n);
        let base = [0, 1, 2].map(|a| (g[a] as usize).min(self.dims[a] - 2));
        let f = g - Vec3::new(base[0] as f32, base[1] as f32, base[2] as f32);
        let at = |dx: usize, dy: usize, dz: usize| {
            self.values
                [base[0] + dx + self.dims[0] * (base[1] + dy + self.dims[1] * (base[2] + dz))]
        };
        let x00 = at(0, 0, 0).lerp(at(1, 0, 0), f.x);
        let x10 = at(0, 1, 0).lerp(at(1, 1, 0), f.x);
        let x01 = at(0, 0, 1).lerp(at(1, 0, 1), f.x);
        let x11 = at(0, 1, 1).lerp(at(1, 1, 1), f.x);
        x00.lerp(x10, f.y).lerp(x01.lerp(x11, f.y), f.z)
    }
}

/// Point `index` of a grid of `dims` points spanning `bounds` (corners included).
pub(crate) fn grid_point(bounds: Aabb, dims: [usize; 3], index: [usize; 3]) -> Vec3 {
    let f = Vec3::new(
        index[0] as f32 / (dims[0] - 1) as f32,
        index[1] as f32 / (dims[1] - 1) as f32,
        index[2] as f32 / (dims[2] - 1) as f32,
    );
    bounds.min + f * (bounds.max - bounds.min)
}

/// The light grids of a scene, `[volume][light]`, kept between renders.
///
/// ```
/// use volray::integrator::LightGridCache;
/// use volray::io::load_scene;
/// use volray::render::{render_cached, RenderOptions};
///
/// // The CT head is self-shadowed through a light grid per light.
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/head.toml");
/// let mut scene = load_scene(std::path::Path::new(path))?.scene;
/// scene.set_size(8, 8)?;
/// let mut cache = LightGridCache::new();
/// render_cached(&scene, RenderOptions::default(), &mut cache, &|_, _| {})?;
/// render_cached(&scene, RenderOptions::default(), &mut cache, &|_, _| {})?;
/// assert_eq!(cache.builds(), 1); // the second render reused the grid
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct LightGridCache {
    grids: Vec<Vec<Option<(u64, LightGrid)>>>,
    builds: usize,
}

/// One grid the cache must (re)build: which volume and light, its resolution and fingerprint.
#[derive(Clone, Copy, Debug)]
pub struct GridJob {
    /// Volume index.
    pub volume: usize,
    /// Light index.
    pub light: usize,
    /// Grid points per axis (at least 2).
    pub dims: [usize; 3],
    fingerprint: u64,
}

impl LightGridCache {
    /// An empty cache.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// How many grids were built over the cache's life (a grid reused costs nothing).
    #[must_use]
    pub fn builds(&self) -> usize {
        self.builds
    }

    /// The grid of `volume` and `light`, when that volume uses grid shadows.
    #[must_use]
    pub fn get(&self, volume: usize, light: usize) -> Option<&LightGrid> {
        self.grids.get(volume)?.get(light)?.as_ref().map(|(_, g)| g)
    }

    /// Drops grids the scene no longer needs and lists those to (re)build, whose inputs changed.
    pub(crate) fn stale(&mut self, scene: &Scene, accel: Accel) -> Vec<GridJob> {
        self.grids.resize_with(scene.volumes.len(), Vec::new);
        let mut jobs = Vec::new();
        for (v, volume) in scene.volumes.iter().enumerate() {
            let row = &mut self.grids[v];
            row.resize_with(scene.lights.len(), || None);
            let dims = match volume.shadow_method() {
                ShadowMethod::Grid { dims }
                    if volume.material.shading() == VolumeShading::PhongShadowed =>
                {
                    dims.map(|n| n.max(2))
                }
                _ => {
                    row.iter_mut().for_each(|g| *g = None);
                    continue;
                }
            };
            for (l, slot) in row.iter_mut().enumerate() {
                let fingerprint = fingerprint(scene, v, l, dims, accel);
                if slot.as_ref().is_none_or(|(f, _)| *f != fingerprint) {
                    *slot = None;
                    jobs.push(GridJob {
                        volume: v,
                        light: l,
                        dims,
                        fingerprint,
                    });
                }
            }
        }
        jobs
    }

    /// Stores a grid built for `job`.
    pub(crate) fn insert(&mut self, job: GridJob, grid: LightGrid) {
        self.grids[job.volume][job.light] = Some((job.fingerprint, grid));
        self.builds += 1;
    }
}

/// A hash of everything the transmittance towards light `l` depends on: the light, the surfaces,
/// and every volume's placement, transfer function and sampling (voxel data is identified by
/// its dimensions and type; replacing the data of a volume in place needs a new cache).
/// `Debug` prints floats exactly (shortest round trip), so equal inputs give equal text.
fn fingerprint(scene: &Scene, v: usize, l: usize, dims: [usize; 3], accel: Accel) -> u64 {
    let mut h = DefaultHasher::new();
    format!(
        "{:?}{:?}{:?}{v}{dims:?}",
        scene.lights[l], scene.objects, accel
    )
    .hash(&mut h);
    for volume in &scene.volumes {
        format!(
            "{:?}{:?}{}{}{}{}{:?}{:?}{:?}{:?}",
            volume.lattice,
            volume.transfer,
            volume.density_scale,
            volume.world_step,
            volume.material.preintegrated(),
            volume.material.termination(),
            volume.material.clip(),
            volume.material.absorption(),
            volume.data.dims(),
            volume.data.voxel_type(),
        )
        .hash(&mut h);
    }
    h.finish()
}

/// Fills one z-slice `k` of the grid for `job` with exact shadow queries, at the points a
/// lookup can read: the corners of a grid cell holding a visible sample. Those samples lie in
/// active macrocells and on the kept side of the clip planes, so a point whose neighbourhood
/// (one grid cell each way) has neither is never read and is left dark, for free.
pub fn fill_slice(
    scene: &Scene,
    job: GridJob,
    k: usize,
    slice: &mut [Rgb],
    accel: Accel,
) -> RayStats {
    let mut stats = RayStats::default();
    let volume = &scene.volumes[job.volume];
    let light = &scene.lights[job.light];
    let start = 0.5 * volume.world_step;
    let (bounds, dims) = (volume.light_grid_bounds(), job.dims);
    let cell = (bounds.max - bounds.min)
        / Vec3::new(
            (dims[0] - 1) as f32,
            (dims[1] - 1) as f32,
            (dims[2] - 1) as f32,
        );
    for (index, out) in slice.iter_mut().enumerate() {
        let q = grid_point(bounds, dims, [index % dims[0], index / dims[0], k]);
        *out = if can_be_read(volume, q, cell) {
            light_visibility(scene, light, q, start, accel, &mut stats)
        } else {
            Rgb::ZERO
        };
    }
    stats
}

/// True when a visible sample can lie within one grid cell (`cell`, per axis) of `q`: the box
/// `q +- cell` (widened by a thousandth for rounding) reaches the kept side of every clip plane
/// and touches an active macrocell.
fn can_be_read(volume: &Volume, q: Vec3, cell: Vec3) -> bool {
    let half = cell * 1.001;
    for plane in volume.material.clip() {
        // The smallest `normal . p` over the box is at its corner against the normal.
        if plane.normal().dot(q) - plane.normal().abs().dot(half) > plane.d() {
            return false;
        }
    }
    let m = &volume.macrocells;
    // In the lattice's frame, where macrocells are boxes: the world box `q +- half` there lies
    // within `q' +- |R^T| half`.
    let lattice = &volume.lattice;
    let size = lattice.cellsize() * m.cells() as f32;
    let origin = lattice.local_bounds().min;
    let (q, half) = match lattice.rotation() {
        None => (q, half),
        Some(r) => {
            let t = r.transpose();
            let abs = Mat3::from_cols(t.x_axis.abs(), t.y_axis.abs(), t.z_axis.abs());
            (t * q, abs * half)
        }
    };
    let lo = ((q - half - origin) / size).floor();
    let hi = ((q + half - origin) / size).floor();
    let range = |axis: usize| {
        let last = m.dims()[axis] as f32 - 1.0;
        (lo[axis].clamp(0.0, last) as usize)..=(hi[axis].clamp(0.0, last) as usize)
    };
    for z in range(2) {
        for y in range(1) {
            for x in range(0) {
                if m.is_active(m.index(x, y, z)) {
                    return true;
                }
            }
        }
    }
    false
}
