//! Layer 4: what a ray sees. A Whitted-style surface tracer whose rays composite every volume
//! they cross front to back, and continue behind them (the see-through volume material).

mod march;
mod sample_shading;
mod surface;
mod trace;

pub use march::{Composite, march};
pub use sample_shading::shade_sample;
pub use trace::trace;

/// Counters gathered while tracing; summed per tile, so totals are deterministic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Rays traced (primary, reflection; shadow rays not counted).
    pub rays: u64,
    /// Volume samples taken (every reconstruction, including transparent ones).
    pub volume_samples: u64,
}

impl std::ops::AddAssign for RayStats {
    fn add_assign(&mut self, other: RayStats) {
        self.rays += other.rays;
        self.volume_samples += other.volume_samples;
    }
}
