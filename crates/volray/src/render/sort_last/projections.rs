//! Projections split over ranks (maximum, minimum and mean intensity): each brick projects
//! its segment of every pixel's ray before the transfer function. The partials of disjoint
//! segments merge in any order (the maximum, minimum or sum with its count, and the kept
//! length of ray), so no visibility order is needed: the ranks reduce-scatter them, each
//! rank merging every rank's partials of its own range of pixels ([`final_range`]) and
//! mapping them through the transfer function, and rank 0 gathers the ranges.
//!
//! Opaque surfaces end each brick's segment, as they end one process's projection, and are
//! laid behind the merged layer as for composited volumes ([`surfaces`](super::surfaces)):
//! the shadow rays' transmittances through the bricks multiplied over the ranks, each rank
//! shading the surfaces of its own range of pixels, with what their mirrors see
//! ([`mirrors`](super::mirrors): each mirror ray's projection merged over the bricks too).

use super::partial::PartialImage;
use super::radix_k::{final_range, gather};
use super::{Comm, RankReport, mirrors, surfaces};
use crate::error::{Error, Result};
use crate::integrator::{LightGridCache, Projection, ProjectionPartial};
use crate::render::{RenderOptions, render_projections};
use crate::scene::Scene;
use crate::volume::{KdSplit, Lattice};
use std::time::{Duration, Instant};

/// Bytes per pixel on the wire: the value, the count and the kept length, as `f64`s.
const PIXEL_BYTES: usize = 24;

/// Renders sample `s` of each pixel's through this rank's brick of a projecting volume and
/// composites over the ranks: the whole image's colour and transmittance at rank 0, `None`
/// elsewhere. `split` and `whole` are the k-d split and the whole volume's lattice. Adds the
/// times, the traffic and the rays to `report`.
pub(super) fn render_projection(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    (split, whole, s): (&KdSplit, &Lattice, u32),
    report: &mut RankReport,
) -> Result<Option<PartialImage>> {
    let volume = &scene.volumes()[0];
    let Some(projection) = Projection::of(volume.material().mode()) else {
        return Err(Error::Invalid("the volume does not project".into()));
    };
    let started = Instant::now();
    let (partials, rays) = render_projections(scene, options, s)?;
    report.stats.rays += rays;
    // The light reaching each surface hit through this brick.
    let shadows = if scene.objects().is_empty() {
        None
    } else {
        let (factors, rays) = surfaces::brick_transmittances(scene, options, s)?;
        report.stats.rays += rays;
        Some(factors)
    };
    report.render += started.elapsed();

    let started = Instant::now();
    let (rank, n, pixels) = (comm.rank(), comm.size(), partials.len());
    let empty = ProjectionPartial::empty(projection);
    let others: Vec<usize> = (0..n).filter(|&r| r != rank).collect();
    let messages: Vec<Vec<u8>> = others
        .iter()
        .map(|&r| encode(&partials[final_range(r, n, pixels)], &empty))
        .collect();
    let sends: Vec<(usize, &[u8])> = others
        .iter()
        .zip(&messages)
        .map(|(&r, m)| (r, &m[..]))
        .collect();
    let received = comm.exchange(&sends, &others)?;
    let mine = final_range(rank, n, pixels);
    let mut merged: Vec<ProjectionPartial> = partials[mine.clone()]
        .iter()
        .map(|p| p.unwrap_or(empty))
        .collect();
    for (&r, bytes) in others.iter().zip(&received) {
        decode_merge(bytes, &mut merged, r)?;
        report.traffic.bytes_received += bytes.len() as u64;
    }
    report.traffic.bytes_sent += messages.iter().map(|m| m.len() as u64).sum::<u64>();
    report.traffic.messages += messages.len() as u64;

    // The pixels of this rank's range as one process composites them: the projected layer,
    // opaque once past the termination.
    let mut image = PartialImage::empty(pixels);
    let termination = volume.material().termination();
    for (i, partial) in mine.clone().zip(&merged) {
        if let Some((color, alpha)) = partial.layer(volume) {
            image.color[i] = color * alpha;
            image.transmittance[i] = if alpha > termination {
                0.0
            } else {
                1.0 - alpha
            };
        }
    }
    // Every rank finishes the pixels of its own range: rank r's position is r.
    let identity: Vec<usize> = (0..n).collect();
    let mut shading = Duration::ZERO;
    if let Some(factors) = shadows {
        let lights = scene.lights().len();
        let (products, traffic) = surfaces::product_scatter(comm, &factors, lights, &identity)?;
        report.traffic += traffic;
        let seen = if scene.has_mirrors() {
            let grids = LightGridCache::new();
            let (seen, traffic, rays) = mirrors::mirror_colors(
                comm,
                scene,
                options,
                (&grids, s),
                (split, whole),
                &identity,
                mine.clone(),
            )?;
            report.traffic += traffic;
            report.stats.rays += rays;
            seen
        } else {
            vec![None; mine.len()]
        };
        let shading_started = Instant::now();
        let pixels = (mine, s);
        let rays = surfaces::lay_surfaces(scene, options, pixels, &products, &seen, &mut image)?;
        report.stats.rays += rays;
        shading = shading_started.elapsed();
        report.render += shading;
    }
    let (whole, traffic) = gather(comm, image, &identity)?;
    report.traffic += traffic;
    report.composite += started.elapsed().saturating_sub(shading);
    Ok(whole)
}

/// `partials` as bytes, an absent one as `empty`.
fn encode(partials: &[Option<ProjectionPartial>], empty: &ProjectionPartial) -> Vec<u8> {
    let mut out = Vec::with_capacity(partials.len() * PIXEL_BYTES);
    for p in partials {
        let p = p.as_ref().unwrap_or(empty);
        for v in [p.value, p.summed as f64, p.chord] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// Merges the partials rank `from` sent as bytes into `merged`, pixel by pixel.
fn decode_merge(bytes: &[u8], merged: &mut [ProjectionPartial], from: usize) -> Result<()> {
    if bytes.len() != merged.len() * PIXEL_BYTES {
        return Err(Error::Invalid(format!(
            "rank {from} sent {} bytes of projections for {} pixels ({} expected)",
            bytes.len(),
            merged.len(),
            merged.len() * PIXEL_BYTES
        )));
    }
    for (m, px) in merged.iter_mut().zip(bytes.chunks_exact(PIXEL_BYTES)) {
        let f = |k: usize| {
            let b: [u8; 8] = px[8 * k..8 * k + 8].try_into().unwrap_or([0; 8]);
            f64::from_le_bytes(b)
        };
        let other = ProjectionPartial {
            value: f(0),
            summed: f(1) as u64,
            chord: f(2),
            ..*m
        };
        m.merge(&other);
    }
    Ok(())
}
