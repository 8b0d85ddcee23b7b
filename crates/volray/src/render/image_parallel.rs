//! Image-parallel rendering over ranks ("replicated data"): every rank holds the whole scene
//! and renders its [`BandShare`] of the image, and rank 0 gathers the shares. For what
//! sort-last rendering cannot split (several volumes, path tracing, the other volume modes,
//! pre-integration, more samples per pixel, a depth channel) when the scene fits each rank.
//!
//! The image is the bytes one process renders: every pixel's rays and random numbers depend on
//! the pixel alone, not on which rank or thread traces them.

use super::sort_last::comm::{on_local_ranks, options_per_rank};
use super::sort_last::wire::{from_bytes, to_bytes};
use super::sort_last::{Comm, RankReport, Traffic};
use super::{BandShare, Cancel, PixelSamples, RenderOptions, render_into_with};
use crate::error::{Error, Result};
use crate::image::Image;
use crate::integrator::{LightGridCache, SurfaceEnd};
use crate::scene::Scene;
use std::ops::Range;
use std::time::{Duration, Instant};

/// What is shown an image after a pass: the image so far and its samples per pixel.
pub type ShowPass<'a> = dyn FnMut(&Image, u32) -> Result<()> + 'a;

/// Renders this rank's share of `scene` (bands `rank, rank + size, ...`), with the light grids
/// kept in `cache`, and gathers the shares to rank 0. Every rank calls it with the same scene;
/// rank 0 returns the image, the others `None`. A path-traced scene's passes are gathered too
/// when `previews` is given: rank 0 calls it with the whole image after each pass but the last,
/// as [`render_progressive`](super::render_progressive) calls `on_pass`. In the report,
/// `position` is the rank and `composite` the time in the gathers.
pub fn render_share(
    comm: &dyn Comm,
    scene: &Scene,
    options: RenderOptions,
    cache: &mut LightGridCache,
    mut previews: Option<&mut ShowPass<'_>>,
) -> Result<(Option<Image>, RankReport)> {
    let (rank, n) = (comm.rank(), comm.size());
    let share = BandShare::new(rank, n)?;
    let mut report = RankReport {
        rank,
        position: rank,
        ..RankReport::default()
    };
    let started = Instant::now();
    let mut image = Image::with_channels(scene.width(), scene.height(), scene.channels());
    let mut gathering = Duration::ZERO;
    let mut preview_traffic = Traffic::default();
    let mut on_pass = |pass: &Image, spp: u32| -> Result<()> {
        let Some(show) = previews.as_deref_mut() else {
            return Ok(());
        };
        let gather_start = Instant::now();
        let mut preview = pass.clone();
        preview_traffic += gather_shares(comm, &mut preview, share)?;
        gathering += gather_start.elapsed();
        if rank == 0 {
            show(&preview, spp)?;
        }
        Ok(())
    };
    report.stats = render_into_with(
        scene,
        options,
        cache,
        &mut image,
        &|_, _| {},
        &mut on_pass,
        &Cancel::new(),
        (SurfaceEnd::Shade, share, PixelSamples::All),
    )?;
    report.render = started.elapsed().saturating_sub(gathering);

    let started = Instant::now();
    report.traffic = preview_traffic;
    report.traffic += gather_shares(comm, &mut image, share)?;
    report.composite = gathering + started.elapsed();
    Ok(((rank == 0).then_some(image), report))
}

/// Sends this rank's `share` of `image` to rank 0, or at rank 0 lays every other rank's share
/// into `image`.
fn gather_shares(comm: &dyn Comm, image: &mut Image, share: BandShare) -> Result<Traffic> {
    let (rank, n) = (comm.rank(), comm.size());
    let mut traffic = Traffic::default();
    if rank != 0 {
        let bytes = to_bytes(&share_values(image, share));
        comm.exchange(&[(0, &bytes)], &[])?;
        traffic.bytes_sent = bytes.len() as u64;
        traffic.messages = 1;
        return Ok(traffic);
    }
    let from: Vec<usize> = (1..n).collect();
    let received = comm.exchange(&[], &from)?;
    for (&r, bytes) in from.iter().zip(&received) {
        let share = BandShare::new(r, n)?;
        let expected = share_len(image, share);
        let values = from_bytes(bytes, expected, &format!("rank {r}'s rows"))?;
        lay_share(image, share, &values);
        traffic.bytes_received += bytes.len() as u64;
    }
    Ok(traffic)
}

/// Renders `scene` image-parallel over `ranks` threads of this process
/// ([`LocalComm`](super::sort_last::LocalComm)), the render threads shared among them:
/// [`render_share`] without MPI, to test it. Returns the image and each rank's report.
pub fn render_shared_local(
    scene: &Scene,
    ranks: usize,
    options: RenderOptions,
) -> Result<(Image, Vec<RankReport>)> {
    if ranks == 0 {
        return Err(Error::Invalid("no ranks to render over".into()));
    }
    let per_rank = options_per_rank(options, ranks);
    on_local_ranks(vec![(); ranks], |comm, ()| {
        render_share(comm, scene, per_rank, &mut LightGridCache::new(), None)
    })
}

/// The values per pixel on the wire: red, green, blue, then the alpha and the depth when the
/// image keeps them.
fn values_per_pixel(image: &Image) -> usize {
    let channels = image.channels();
    3 + usize::from(channels.alpha) + usize::from(channels.depth)
}

/// The pixel index ranges of `share`'s rows.
fn share_spans(image: &Image, share: BandShare) -> impl Iterator<Item = Range<usize>> + use<> {
    let width = image.width() as usize;
    share
        .rows(image.height())
        .map(move |rows| rows.start as usize * width..rows.end as usize * width)
}

/// How many values `share`'s rows of `image` are on the wire.
fn share_len(image: &Image, share: BandShare) -> usize {
    let pixels: usize = share_spans(image, share).map(|s| s.len()).sum();
    pixels * values_per_pixel(image)
}

/// `share`'s rows of `image`, pixel after pixel.
fn share_values(image: &Image, share: BandShare) -> Vec<f32> {
    let mut out = Vec::with_capacity(share_len(image, share));
    for span in share_spans(image, share) {
        for i in span {
            let c = image.pixels()[i];
            out.extend_from_slice(&[c.x, c.y, c.z]);
            if let Some(alpha) = image.alpha() {
                out.push(alpha[i]);
            }
            if let Some(depth) = image.depth() {
                out.push(depth[i]);
            }
        }
    }
    out
}

/// Writes `values` ([`share_values`] of another rank's image) into `share`'s rows of `image`.
fn lay_share(image: &mut Image, share: BandShare, values: &[f32]) {
    let per = values_per_pixel(image);
    let spans: Vec<Range<usize>> = share_spans(image, share).collect();
    let mut pixel_values = values.chunks_exact(per);
    for span in spans {
        for i in span {
            let Some(v) = pixel_values.next() else { return };
            image.pixels_mut()[i] = crate::color::Rgb::new(v[0], v[1], v[2]);
            let mut k = 3;
            if let Some(alpha) = image.alpha_mut() {
                alpha[i] = v[k];
                k += 1;
            }
            if let Some(depth) = image.depth_mut() {
                depth[i] = v[k];
            }
        }
    }
}
