//! Layer 0: vectors (glam re-exports), rays, t intervals, boxes, the secondary-ray offset rule
//! and the random number generator.

mod aabb;
mod interval;
mod offset;
mod ray;
mod rng;

pub use aabb::Aabb;
pub use glam::{Mat3, Quat, UVec3, Vec3};
pub use interval::Interval;
pub use offset::{offset_origin, spawn_ray};
pub use ray::Ray;
pub use rng::Rng;
