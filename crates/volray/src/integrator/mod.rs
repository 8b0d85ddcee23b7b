//! Layer 4: what a ray sees. Two integrators, `raycast` (a Whitted-style surface tracer whose
//! rays composite every volume they cross front to back and continue behind them: the
//! see-through volume material) and `pathtrace` (scattering media), over shared parts: the one
//! walk of a volume segment (`walk`) and its transmittance sink (`transmittance`), and surface
//! shading with shadow rays (`surface`).

mod continuation;
mod depth;
mod overlap;
mod pathtrace;
mod raycast;
mod segments;
mod surface;
mod transmittance;
mod walk;

pub use raycast::light_grid::LightGridCache;
// Physics queries along a ray: the transmittance through the scene, and delta and ratio
// tracking through one scattering volume.
pub use pathtrace::tracking::{Collision, delta_track, ratio_track};
pub use transmittance::transmittance;
// The depth a pixel shows (the film's depth channel).
pub use depth::{DEPTH_OPACITY, depth_behind, first_depth};

// The tracer's parts, for the render loop; the public interface of rendering is `render`
// (the accelerations in `Accel`, the counters in `RayStats`).
pub(crate) use continuation::continues_before;
pub(crate) use pathtrace::radiance::path_radiance;
pub(crate) use raycast::composite::march;
pub(crate) use raycast::light_grid::{
    GridJob, LightGrid, fill_slice, grid_point, light_visibility, light_visibility_with,
};
pub(crate) use raycast::march::{Composite, MarchInput};
pub(crate) use raycast::projection::{Partial as ProjectionPartial, Projection, project_ray};
#[cfg(target_arch = "x86_64")]
pub(crate) use raycast::sample_shading::shade_packet_avx2;
pub(crate) use raycast::sample_shading::{shade_packet, shade_sample_lit};
pub(crate) use raycast::trace::{Layer, isosurface_crossings, trace_layer_from};
pub(crate) use surface::{reflect, shade_local_with};
pub(crate) use transmittance::{grey_volume_transmittance, light_passed};

use crate::scene::Scene;
use crate::simd::Avx2;

/// What every ray of a render shares: the scene, the optimizations in use and the light grids
/// built for it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TraceContext<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// Optimizations.
    pub accel: Accel,
    /// Light grids of the volumes that use grid shadows (built before the render).
    pub light_grids: &'a LightGridCache,
    /// The AVX2 kernels, when the CPU has them (detected once per render).
    pub(crate) avx: Option<Avx2>,
    /// The camera sample's jitter in `[0, 1)`: the fraction of a step by which jittered
    /// volumes offset their sample grid along this ray (and its mirror rays).
    pub(crate) jitter: f32,
    /// What a ray does at the nearest opaque surface.
    pub(crate) surfaces: SurfaceEnd,
}

/// What the ray caster does at the nearest opaque surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SurfaceEnd {
    /// Shades it (with what its mirror sees) as the colour behind the volumes in front.
    Shade,
    /// Only ends the volumes' march there: the layer is what lies in front of the surface (or
    /// of an opaque isosurface crossing, with coverage 1), and the caller adds the surface
    /// behind it (sort-last rendering, where the light reaching a surface crosses the bricks
    /// of every rank).
    Defer,
}

impl<'a> TraceContext<'a> {
    /// The context of a render of `scene` with `accel` and `light_grids`, using the widest
    /// kernels the CPU runs.
    #[must_use]
    pub(crate) fn new(scene: &'a Scene, accel: Accel, light_grids: &'a LightGridCache) -> Self {
        TraceContext {
            scene,
            accel,
            light_grids,
            avx: Avx2::detect(),
            jitter: 0.0,
            surfaces: SurfaceEnd::Shade,
        }
    }
}

/// Which optimizations the integrator uses. Every one of them is tested against the reference
/// path (all off): same image within float rounding.
///
/// ```
/// use volray::integrator::Accel;
/// use volray::render::RenderOptions;
///
/// // The plain algorithm, to check a result or time what the optimizations buy.
/// let reference = RenderOptions { accel: Accel::REFERENCE, ..RenderOptions::default() };
/// assert_eq!(RenderOptions::default().accel, Accel::ALL);
/// assert!(!reference.accel.empty_space_skipping);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Accel {
    /// Skip runs of macrocells whose value range maps to zero opacity.
    pub empty_space_skipping: bool,
    /// Incremental lattice coordinates and the cell sampler (value and gradient from one cell
    /// lookup, 32 voxel fetches for the gradient instead of 48).
    pub fast_sampling: bool,
}

impl Accel {
    /// Every optimization off: the plain algorithm, the reference for tests and benchmarks.
    pub const REFERENCE: Accel = Accel {
        empty_space_skipping: false,
        fast_sampling: false,
    };
    /// Every optimization on (the default).
    pub const ALL: Accel = Accel {
        empty_space_skipping: true,
        fast_sampling: true,
    };
}

impl Default for Accel {
    fn default() -> Self {
        Accel::ALL
    }
}

/// Counters gathered while tracing; summed per tile, so totals are deterministic.
///
/// ```
/// use volray::integrator::RayStats;
///
/// let mut total = RayStats { rays: 2, volume_samples: 10, ..RayStats::default() };
/// total += RayStats { rays: 1, volume_samples: 5, ..RayStats::default() };
/// assert_eq!((total.rays, total.volume_samples), (3, 15));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Rays traced (primary, reflection; shadow rays not counted).
    pub rays: u64,
    /// Volume samples taken (every reconstruction, including transparent ones).
    pub volume_samples: u64,
    /// Volume samples taken by shadow rays (transmittance towards lights).
    pub shadow_samples: u64,
    /// Real collisions found by delta tracking (path tracer).
    pub real_collisions: u64,
    /// Tentative collisions that were null (delta tracking) or weighted (ratio tracking).
    pub null_collisions: u64,
}

impl std::ops::AddAssign for RayStats {
    fn add_assign(&mut self, other: RayStats) {
        self.rays += other.rays;
        self.volume_samples += other.volume_samples;
        self.shadow_samples += other.shadow_samples;
        self.real_collisions += other.real_collisions;
        self.null_collisions += other.null_collisions;
    }
}
