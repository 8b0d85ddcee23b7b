//! volray: a CPU volume renderer built into a ray tracer.
//!
//! The crate is layered (see `ARCHITECTURE.md` at the repository root): `math` and `color` at the
//! bottom, then `image`, then the scene parts (`camera`, `geometry`, `material`, `light`,
//! `volume`), the runtime `scene`, the `integrator` and `render` loop, and `io`, the only module
//! that touches files. The library never prints, exits or panics on user input: every failure is
//! an [`Error`].
#![warn(missing_docs)]

pub mod camera;
pub mod color;
pub mod error;
pub mod geometry;
pub mod image;
pub mod integrator;
pub mod io;
pub mod light;
pub mod material;
pub mod math;
pub mod render;
pub mod scene;
pub mod volume;

pub use error::{Error, Result};
