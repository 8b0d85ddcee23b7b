//! The depth channel of a sort-last render: the distance to where the opacity accumulated
//! along a pixel's centre ray reaches [`DEPTH_OPACITY`], or to the first opaque surface.
//!
//! The threshold is crossed in one brick: the one whose front (the bricks before it, by the
//! transmittance scan of the colour) still lets more than `1 - DEPTH_OPACITY` through, and
//! whose own samples take it past. Each rank walks its candidates' rays through its brick
//! with the depth sink of one process, starting from the front's transmittance, and sends the
//! distances it finds to rank 0; rank 0 lays them over the surfaces' distances, which it
//! finds itself (every rank holds the surfaces). The march ends at the nearest surface, so a
//! crossing lies in front of it.
//!
//! The front's transmittance is a product of the bricks' totals, where one process multiplies
//! sample by sample: the two differ in the last bits, so a pixel whose transmittance passes
//! the threshold within that rounding of a brick's boundary may be given to the brick on the
//! other side of it (a sample apart).

use super::comm::Comm;
use super::radix_k::Traffic;
use crate::error::{Error, Result};
use crate::integrator::{DEPTH_OPACITY, RayStats, depth_behind};
use crate::math::Interval;
use crate::render::{RenderOptions, map_centre_rays};
use crate::scene::Scene;

/// A crossing found by a rank: the pixel's row-major index and the distance, as 8 bytes.
const CROSSING_BYTES: usize = 8;

/// The crossings a rank found: `(pixel, t)`, the pixel's row-major index and the distance.
pub(super) type Crossings = Vec<(u32, f32)>;

/// The crossings of the threshold in this rank's brick: `(pixel, t)` for the pixels whose
/// front lets more than `1 - DEPTH_OPACITY` through (`front`, from the transmittance scan) and
/// whose brick is not clear (`brick`, its transmittance as if nothing lay in front), found by
/// walking each pixel's centre ray through the brick from the front's transmittance.
pub(super) fn brick_crossings(
    scene: &Scene,
    options: RenderOptions,
    brick: &[f32],
    front: &[f32],
) -> Result<(Crossings, RayStats)> {
    let threshold = 1.0 - DEPTH_OPACITY;
    let candidates: Vec<(u32, f32)> = front
        .iter()
        .zip(brick)
        .enumerate()
        .filter(|&(_, (&f, &b))| f > threshold && b < 1.0)
        .map(|(i, (&f, _))| (i as u32, f))
        .collect();
    let accel = options.accel;
    let (found, stats) = map_centre_rays(scene, options, &candidates, |ray, f, stats| {
        depth_behind(scene, ray, Interval::POSITIVE, accel, f, stats)
    })?;
    let crossings = candidates
        .iter()
        .zip(found)
        .filter_map(|(&(i, _), t)| t.map(|t| (i, t)))
        .collect();
    Ok((crossings, stats))
}

/// The depth image at rank 0 (`None` elsewhere): each rank's crossings sent to rank 0, laid
/// over the distances to the surfaces (`+inf` where a ray meets none); the nearest wins where
/// ranks disagree at a boundary.
pub(super) fn gather_depths(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    crossings: &[(u32, f32)],
) -> Result<(Option<Vec<f32>>, Traffic, RayStats)> {
    let mut traffic = Traffic::default();
    let bytes: Vec<u8> = crossings
        .iter()
        .flat_map(|&(i, t)| i.to_le_bytes().into_iter().chain(t.to_le_bytes()))
        .collect();
    if comm.rank() != 0 {
        comm.exchange(&[(0, &bytes)], &[])?;
        traffic.bytes_sent = bytes.len() as u64;
        traffic.messages = 1;
        return Ok((None, traffic, RayStats::default()));
    }
    let pixels = (scene.width() * scene.height()) as usize;
    let every: Vec<(u32, f32)> = (0..pixels as u32).map(|i| (i, 0.0)).collect();
    let (mut depth, stats) = map_centre_rays(scene, options, &every, |ray, _, _| {
        scene
            .intersect_surfaces(ray, Interval::POSITIVE)
            .map_or(f32::INFINITY, |(hit, _)| hit.t)
    })?;
    let from: Vec<usize> = (1..comm.size()).collect();
    let received = comm.exchange(&[], &from)?;
    for (r, message) in std::iter::once((0, bytes)).chain(from.iter().copied().zip(received)) {
        if message.len() % CROSSING_BYTES != 0 {
            return Err(Error::Invalid(format!(
                "{} bytes of depths received from rank {r}; a multiple of {CROSSING_BYTES} was \
                 expected",
                message.len()
            )));
        }
        if r != 0 {
            traffic.bytes_received += message.len() as u64;
        }
        for c in message.chunks_exact(CROSSING_BYTES) {
            let i = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize;
            let t = f32::from_le_bytes([c[4], c[5], c[6], c[7]]);
            let Some(d) = depth.get_mut(i) else {
                return Err(Error::Invalid(format!(
                    "rank {r} sent a depth for pixel {i} of {pixels}"
                )));
            };
            *d = d.min(t);
        }
    }
    Ok((Some(depth), traffic, stats))
}
