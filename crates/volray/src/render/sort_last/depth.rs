//! The depth channel of a sort-last render: the distance to where the opacity accumulated
//! along a pixel's centre ray reaches [`DEPTH_OPACITY`], or to the first opaque surface.
//!
//! The depth walk samples the centre ray on the unjittered grid, whatever the picture's rays
//! do (jittered volumes, several samples per pixel), so it has a transmittance scan of its
//! own: each rank walks every pixel's centre ray through its brick with the depth sink of one
//! process, from a transmittance of 1, and the ranks learn the product of the bricks in front
//! of theirs ([`front_transmittance`]). The threshold is crossed in the brick whose front still
//! lets more than `1 - DEPTH_OPACITY` through and whose own samples take it past: that rank
//! walks the ray again from the front's transmittance (where the front is not clear) and sends
//! the distance to rank 0, which lays the crossings over the surfaces' distances, which it
//! finds itself (every rank holds the surfaces). The march ends at the nearest surface, so a
//! crossing lies in front of it.
//!
//! The front's transmittance is a product of the bricks' totals, where one process multiplies
//! sample by sample: the two differ in the last bits, so a pixel whose transmittance passes
//! the threshold within that rounding of a brick's boundary may be given to the brick on the
//! other side of it (a sample apart).

use super::comm::Comm;
use super::radix_k::{Traffic, front_transmittance};
use crate::error::{Error, Result};
use crate::integrator::{DEPTH_OPACITY, RayStats, depth_behind};
use crate::math::Interval;
use crate::render::{RenderOptions, map_centre_rays};
use crate::scene::Scene;

/// A crossing found by a rank: the pixel's row-major index and the distance, as 8 bytes.
const CROSSING_BYTES: usize = 8;

/// The depth image at rank 0 (`None` elsewhere) of the scene whose volume is this rank's
/// brick, at `position` of the front-to-back order `order` (brick indices). Every rank calls
/// it.
pub(super) fn split_depths(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    (position, order): (usize, &[usize]),
) -> Result<(Option<Vec<f32>>, Traffic, RayStats)> {
    let accel = options.accel;
    let pixels = (scene.width() * scene.height()) as usize;
    let every: Vec<(u32, f32)> = (0..pixels as u32).map(|i| (i, 1.0)).collect();
    let (alone, mut stats) = map_centre_rays(scene, options, &every, |ray, _, stats| {
        depth_behind(scene, ray, Interval::POSITIVE, accel, 1.0, stats)
    })?;
    let brick: Vec<f32> = alone.iter().map(|&(_, t)| t).collect();
    let (front, mut traffic) = front_transmittance(comm, &brick, position, order)?;
    let threshold = 1.0 - DEPTH_OPACITY;
    // Where nothing lies in front the walk from 1 found the crossing already.
    let mut crossings: Vec<(u32, f32)> = Vec::new();
    let mut behind: Vec<(u32, f32)> = Vec::new();
    for (i, (&f, &(found, b))) in front.iter().zip(&alone).enumerate() {
        if f == 1.0 {
            crossings.extend(found.map(|t| (i as u32, t)));
        } else if f > threshold && b < 1.0 {
            behind.push((i as u32, f));
        }
    }
    let (found, rays) = map_centre_rays(scene, options, &behind, |ray, f, stats| {
        depth_behind(scene, ray, Interval::POSITIVE, accel, f, stats).0
    })?;
    stats += rays;
    crossings.extend(
        behind
            .iter()
            .zip(found)
            .filter_map(|(&(i, _), t)| t.map(|t| (i, t))),
    );
    let (depths, sent, rays) = gather_depths(comm, scene, options, &crossings)?;
    traffic += sent;
    stats += rays;
    Ok((depths, traffic, stats))
}

/// The depth image at rank 0 (`None` elsewhere): each rank's crossings sent to rank 0, laid
/// over the distances to the surfaces (`+inf` where a ray meets none); the nearest wins where
/// ranks disagree at a boundary.
fn gather_depths(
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
