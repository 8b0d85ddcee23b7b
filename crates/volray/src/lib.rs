//! volray: a CPU volume renderer built into a ray tracer.
//!
//! The crate is layered (see `ARCHITECTURE.md` at the repository root): `math` and `color` at the
//! bottom, then `image`, then the scene parts (`camera`, `geometry`, `material`, `light`,
//! `volume`), the runtime `scene`, the `integrator` and `render` loop, and `io`, the only module
//! that touches files. The library never prints, exits or panics on user input: every failure is
//! an [`Error`].
//!
//! A scene can come from a TOML file ([`io::load_scene`]) or be built in code. Here, a glowing
//! constant box seen head-on, checked against Beer-Lambert:
//!
//! ```
//! use volray::camera::Camera;
//! use volray::color::Rgb;
//! use volray::math::{Aabb, Vec3};
//! use volray::render::{render, RenderOptions};
//! use volray::scene::Scene;
//! use volray::volume::*;
//!
//! let bounds = Aabb::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 1.0));
//! let lattice = Lattice::new(bounds, [2, 2, 2]).unwrap();
//! let data = VoxelData::U8(Grid::new([2, 2, 2], vec![200; 8])?);
//! let color = Rgb::new(1.0, 0.5, 0.0);
//! let tf = TransferFunction::new(vec![ControlPoint { value: 0.0, color, attenuation: 2.0 }]).unwrap();
//! let volume = Volume::new(lattice, data, tf, StepSize::World(1.0 / 512.0), 1.0)?
//!     .with_material(VolumeMaterial::new(VolumeShading::Emission));
//! let camera = Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 1.0, 1.0).unwrap();
//! let scene = Scene::builder(camera, 8, 8).volume(volume).build()?;
//! let (image, stats) = render(&scene, RenderOptions::default(), &|_, _| {})?;
//! let expected = color * (1.0 - (-2.0f32).exp());
//! assert!((image.get(4, 4) - expected).abs().max_element() < 1e-3);
//! assert!(stats.rays.volume_samples > 0);
//! # Ok::<(), volray::Error>(())
//! ```
#![warn(missing_docs)]
// The packet (SIMD-friendly) code loops over lanes indexing several parallel arrays at once;
// the index form states that intent more plainly than zipped iterators.
#![allow(clippy::needless_range_loop)]

pub mod camera;
pub mod color;
pub mod environment;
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
mod simd;
#[cfg(test)]
mod test_files;
pub mod volume;

pub use error::{Error, Result};
