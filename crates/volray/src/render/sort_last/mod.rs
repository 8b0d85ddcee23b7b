//! Sort-last rendering: a volume split into bricks over several ranks (processes under MPI,
//! or threads), each rendering its brick's partial image on the same global sample grid as
//! one process, composited in visibility order (radix-k) and gathered to rank 0.
//!
//! The result equals one process's image: each brick samples exactly the whole volume's
//! samples in the cells it owns ([`Volume::brick`](crate::volume::Volume::brick)), the bricks
//! of a [`KdSplit`] composited front to back from the eye are one march, and early termination
//! is kept exact in two steps: every rank first renders its brick as if nothing lay in front,
//! the ranks then learn per pixel the transmittance of the bricks in front of theirs (an
//! exclusive product scan), and the rank in whose brick a pixel's ray terminates renders that
//! pixel again behind its true front, so it stops at the very sample one process stops at
//! (unless, with two bricks or more in front, the opacity reaches the termination within a
//! float's rounding of a sample: their front is a product of their totals, one process's a
//! product of samples), and the bricks behind count for nothing there.
//!
//! Opaque surfaces are held by every rank: they end each brick's march, and once the bricks
//! are composited each rank shades the surfaces of the pixels it finished, with the light
//! that crosses every brick to reach them (the bricks' shadow-ray transmittances multiplied
//! over the ranks).
//!
//! What can be split today: one volume, ray cast at any number of samples per pixel (each
//! sample's rays composited on their own, then averaged as one process averages them):
//! - composited (emission, Lambert or Phong shading, self-shadowed through light grids, with
//!   cut-aways, crops and clip planes, pre-integrated where the bricks' ghost layers reach the
//!   sample a step before each brick's first,
//!   [`Volume::brick_ghost`](crate::volume::Volume::brick_ghost)) with opaque and mirror
//!   surfaces;
//! - projected (maximum, minimum or mean intensity, `projections`) with opaque and mirror
//!   surfaces;
//! - as isosurfaces (`isosurfaces`, opaque or translucent) with opaque surfaces but no
//!   mirrors, where the ghost layers reach a step and a cell beyond each brick;
//!
//! each with or without a depth channel (`depth`).
//! [`split_refusal`] names what a scene asks for beyond that; such a scene renders over ranks
//! image-parallel instead ([`image_parallel`](super::image_parallel)).

pub(crate) mod comm;
mod depth;
mod isosurfaces;
mod light_grids;
mod mirrors;
mod partial;
mod projections;
mod radix_k;
mod surfaces;
pub(crate) mod wire;

pub use comm::{Comm, LocalComm};
pub use partial::PartialImage;
pub use radix_k::{Traffic, composite, final_range, front_transmittance, gather, radices};

use super::{
    BandShare, PixelSamples, RenderOptions, RenderStats, render_into_with, render_pixels_behind,
};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::image::{Channels, Image};
use crate::integrator::{LightGridCache, SurfaceEnd};
use crate::render::Cancel;
use crate::scene::Scene;
use crate::volume::{KdSplit, Lattice, ShadowMethod, Volume, VolumeMode, VolumeShading};
use std::time::{Duration, Instant};

/// Ghost layers of lattice points around a brick's cells: one for the central differences of
/// gradients at the cells' corners, one more for samples that rounding puts just outside the
/// owned box.
pub const GHOST_LAYERS: usize = 2;

/// What one rank of a sort-last render did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RankReport {
    /// The rank.
    pub rank: usize,
    /// Its brick's place in the front-to-back order.
    pub position: usize,
    /// Time rendering its brick (both steps).
    pub render: Duration,
    /// Time in the transmittance scan, compositing and the gather.
    pub composite: Duration,
    /// Pixels rendered again behind their front (where the ray terminates in this brick).
    pub pixels_again: u64,
    /// Bytes and messages exchanged.
    pub traffic: Traffic,
    /// The brick's render counters.
    pub stats: RenderStats,
}

/// Why `scene` cannot be rendered sort-last yet, naming what it asks for; `Ok` when it can.
pub fn check_scene(scene: &Scene) -> Result<()> {
    match split_refusal(scene) {
        None => Ok(()),
        Some(what) => Err(Error::Invalid(format!(
            "{what}: not yet rendered split over ranks (one volume, ray cast: composited with \
             light-grid shadows or projected, with opaque and mirror surfaces, or as \
             isosurfaces with opaque surfaces, can be)"
        ))),
    }
}

/// What `scene` asks for that sort-last rendering does not split (`a scene of 2 volumes`,
/// `path tracing`, ...); `None` when it can be split.
#[must_use]
pub fn split_refusal(scene: &Scene) -> Option<String> {
    match scene.volumes().len() {
        1 => {}
        0 => return Some("a scene without volumes".into()),
        n => return Some(format!("a scene of {n} volumes")),
    }
    if scene.is_path_traced() {
        return Some("path tracing".into());
    }
    let volume = &scene.volumes()[0];
    let material = volume.material();
    match material.mode() {
        VolumeMode::Composite => {}
        // A projection is neither shaded nor pre-integrated; its depth is the opacity's,
        // walked as a composited volume's is (`depth`); a mirror's ray is projected through
        // the bricks as a camera ray is (`mirrors`).
        VolumeMode::Mip | VolumeMode::Minip | VolumeMode::Average => return None,
        // An isosurface is shaded with its surface material, not the volume's shading.
        VolumeMode::Isosurface => {
            return isosurface_refusal(scene).or_else(|| reach_refusal(volume));
        }
    }
    shading_refusal(volume).or_else(|| reach_refusal(volume))
}

/// What a composited volume's shading asks for that the split does not give.
fn shading_refusal(volume: &Volume) -> Option<String> {
    match volume.material().shading() {
        VolumeShading::Emission | VolumeShading::Lambert | VolumeShading::Phong => None,
        VolumeShading::PhongShadowed => matches!(volume.shadow_method(), ShadowMethod::Exact)
            .then(|| "self-shadowing by exact shadow rays (light grids can be)".into()),
        VolumeShading::Scatter => Some(format!("shading {:?}", VolumeShading::Scatter)),
    }
}

/// Whether a brick's ghost layers fall short of what its first samples read: a pre-integrated
/// sample needs the value one step before it, as does an isosurface crossing (with a cell
/// more for its normal).
fn reach_refusal(volume: &Volume) -> Option<String> {
    if !volume.ghost_falls_short() {
        return None;
    }
    let step = volume.world_step() / volume.whole_lattice().cellsize();
    let what = match volume.material().mode() {
        VolumeMode::Isosurface => "isosurfaces",
        _ => "pre-integration",
    };
    Some(format!(
        "{what} at a step of {:.3} cells, beyond the bricks' ghost layers",
        step.max_element()
    ))
}

/// What an isosurface scene asks for beyond the split: the crossings' shading is split (the
/// light through every brick, `isosurfaces`), but a mirror's ray would need its own
/// crossings through the bricks.
fn isosurface_refusal(scene: &Scene) -> Option<String> {
    let material = scene.volumes()[0].material();
    let reflects = material.isosurfaces().iter().any(|iso| {
        scene
            .materials()
            .get(iso.material)
            .is_some_and(|m| m.reflect > 0.0)
    });
    (scene.has_mirrors() || (reflects && scene.max_depth() > 0))
        .then(|| "isosurfaces with mirrors".into())
}

/// The bricks' front-to-back order for `camera` (brick indices of `split`, a split of
/// `lattice`'s cells): from the eye, or for an orthographic camera from a point far behind it
/// along its rays, where every cut's near side is the side the rays come from.
#[must_use]
pub fn visibility_order(split: &KdSplit, lattice: &Lattice, camera: &Camera) -> Vec<usize> {
    let eye = lattice.lattice_from_world(camera.eye());
    let point = if camera.is_orthographic() {
        let away = lattice.lattice_from_world(camera.eye() - camera.forward())
            - lattice.lattice_from_world(camera.eye());
        let size: usize = lattice.dims().iter().sum();
        eye + away.normalize_or_zero() * (16.0 * size as f32 + 1.0)
    } else {
        eye
    };
    split.front_to_back(point)
}

/// Renders this rank's part of a sort-last image: `scene` holds this rank's brick of the
/// volume (brick `comm.rank()` of `split`, made by
/// [`Volume::brick`](crate::volume::Volume::brick) with [`GHOST_LAYERS`]), `whole` is the whole
/// volume's lattice. Every rank calls it; rank 0
/// returns the image (with the scene's channels), the others `None`.
pub fn render_brick(
    comm: &dyn Comm,
    scene: &mut Scene,
    split: &KdSplit,
    whole: &Lattice,
    options: RenderOptions,
) -> Result<(Option<Image>, RankReport)> {
    check_scene(scene)?;
    let (rank, n) = (comm.rank(), comm.size());
    if split.bricks().len() != n {
        return Err(Error::Invalid(format!(
            "{} bricks for {n} ranks",
            split.bricks().len()
        )));
    }
    let order = visibility_order(split, whole, scene.camera());
    let mut position_of = vec![0; n];
    for (p, &b) in order.iter().enumerate() {
        position_of[b] = p;
    }
    let position = position_of[rank];
    let mut report = RankReport {
        rank,
        position,
        ..RankReport::default()
    };
    // Each of a pixel's samples is one march through the bricks: composited on its own,
    // then averaged as one process averages them.
    let projecting = scene.volumes()[0].material().mode().is_projection();
    let bricks = Bricks {
        split,
        whole,
        order: &order,
        position_of: &position_of,
    };
    let started = Instant::now();
    let grids = if projecting {
        LightGridCache::new()
    } else {
        // Self-shadowing: the light grids, whose shadow rays cross every brick.
        let (grids, traffic, rays) = light_grids::share_light_grids(comm, scene, options)?;
        report.traffic += traffic;
        report.stats.rays += rays;
        grids
    };
    report.composite += started.elapsed();
    let spp = scene.spp();
    let mut mean: Option<PartialImage> = None;
    for s in 0..spp {
        let whole = if projecting {
            let at = (split, bricks.whole, s);
            projections::render_projection(comm, scene, options, at, &mut report)?
        } else {
            render_sample(comm, scene, options, (&bricks, &grids), s, &mut report)?
        };
        match (&mut mean, whole) {
            (Some(sum), Some(p)) => sum.add(&p),
            (None, p) => mean = p,
            (Some(_), None) => {}
        }
    }
    if spp > 1
        && let Some(sum) = &mut mean
    {
        sum.scale(1.0 / spp as f32);
    }
    let depths = if scene.channels().depth {
        let started = Instant::now();
        let (depths, traffic, rays) =
            depth::split_depths(comm, scene, options, (position, &order))?;
        report.traffic += traffic;
        report.stats.rays += rays;
        report.composite += started.elapsed();
        depths
    } else {
        None
    };
    let image = mean.map(|p| {
        let mut image = finish(scene, &p);
        if let (Some(d), Some(depths)) = (image.depth_mut(), &depths) {
            d.copy_from_slice(depths);
        }
        image
    });
    Ok((image, report))
}

/// The split and the order of the bricks in a sort-last render.
struct Bricks<'a> {
    /// The k-d split of the volume, a brick a rank.
    split: &'a KdSplit,
    /// The whole volume's lattice.
    whole: &'a Lattice,
    /// The bricks front to back.
    order: &'a [usize],
    /// Each brick's place in `order`.
    position_of: &'a [usize],
}

/// Renders sample `s` of every pixel's on this rank's brick and composites it over the ranks:
/// the whole partial image at rank 0, `None` elsewhere. Adds the times, the traffic and the
/// rays to `report`.
fn render_sample(
    comm: &dyn Comm,
    scene: &mut Scene,
    options: RenderOptions,
    (bricks, grids): (&Bricks, &LightGridCache),
    s: u32,
    report: &mut RankReport,
) -> Result<Option<PartialImage>> {
    let samples = PixelSamples::Only(s);
    let started = Instant::now();
    let (mut partial, stats) = render_partial(scene, options, grids, samples)?;
    report.stats.rays += stats.rays;
    report.stats.threads = stats.threads;
    report.stats.non_finite_pixels += stats.non_finite_pixels;
    // The light reaching each surface hit through this brick, before the brick is needed
    // by nobody else.
    let has_surfaces = !scene.objects().is_empty();
    let shadows = if has_surfaces {
        let (factors, rays) = surfaces::brick_transmittances(scene, options, s)?;
        report.stats.rays += rays;
        Some(factors)
    } else {
        None
    };
    report.render += started.elapsed();

    let started = Instant::now();
    let position = bricks.position_of[comm.rank()];
    let (front, traffic) =
        front_transmittance(comm, &partial.transmittance, position, bricks.order)?;
    report.traffic += traffic;
    report.composite += started.elapsed();

    let started = Instant::now();
    if scene.volumes()[0].material().mode() == VolumeMode::Isosurface {
        // Crossings are opaque: a ray that ends in this brick ends at its crossing, which is
        // shaded here with the light from every brick.
        let (traffic, stats) =
            isosurfaces::shade_visible_crossings(comm, scene, options, (&front, s), &mut partial)?;
        report.traffic += traffic;
        report.stats.rays += stats;
    } else {
        let again = render_again(scene, options, (grids, samples), &mut partial, &front)?;
        report.pixels_again += again;
    }
    report.render += started.elapsed();

    let started = Instant::now();
    let (finished, traffic) = composite(comm, &mut partial, position, bricks.order)?;
    report.traffic += traffic;
    if let Some(factors) = shadows {
        // The surfaces of this rank's finished pixels, behind the composited volume.
        let lights = scene.lights().len();
        let (products, traffic) =
            surfaces::product_scatter(comm, &factors, lights, bricks.position_of)?;
        report.traffic += traffic;
        let seen = if scene.has_mirrors() {
            let (seen, traffic, rays) = mirrors::mirror_colors(
                comm,
                scene,
                options,
                (grids, s),
                (bricks.split, bricks.whole),
                bricks.position_of,
                finished.clone(),
            )?;
            report.traffic += traffic;
            report.stats.rays += rays;
            seen
        } else {
            vec![None; finished.len()]
        };
        report.composite += started.elapsed();
        let shading = Instant::now();
        let rays = surfaces::lay_surfaces(
            scene,
            options,
            (finished, s),
            &products,
            &seen,
            &mut partial,
        )?;
        report.stats.rays += rays;
        report.render += shading.elapsed();
    } else {
        report.composite += started.elapsed();
    }
    let started = Instant::now();
    let (whole, traffic) = gather(comm, partial, bricks.position_of)?;
    report.traffic += traffic;
    report.composite += started.elapsed();
    Ok(whole)
}

/// The brick's partial image of `samples` as if nothing lay in front: the film's colour and
/// coverage.
fn render_partial(
    scene: &mut Scene,
    options: RenderOptions,
    grids: &LightGridCache,
    samples: PixelSamples,
) -> Result<(PartialImage, RenderStats)> {
    let channels = scene.channels();
    scene.set_channels(Channels {
        alpha: true,
        depth: false,
    });
    let mut image = Image::with_channels(scene.width(), scene.height(), scene.channels());
    let rendered = render_into_with(
        scene,
        options,
        &mut grids.clone(),
        &mut image,
        &|_, _| {},
        &mut |_, _| Ok(()),
        &Cancel::new(),
        (SurfaceEnd::Defer, BandShare::WHOLE, samples),
    );
    scene.set_channels(channels);
    let stats = rendered?;
    let alpha = image.alpha().unwrap_or(&[]);
    let partial = PartialImage {
        color: image.pixels().to_vec(),
        transmittance: alpha.iter().map(|a| 1.0 - a).collect(),
    };
    Ok((partial, stats))
}

/// Renders again, behind their front, the pixels whose ray (of `samples`) terminates in this
/// brick (the front's opacity at most the termination, front and brick together past it),
/// and empties those already terminated in front; returns how many were rendered again.
fn render_again(
    scene: &Scene,
    options: RenderOptions,
    (grids, samples): (&LightGridCache, PixelSamples),
    partial: &mut PartialImage,
    front: &[f32],
) -> Result<u64> {
    let termination = scene.volumes()[0].material().termination();
    let mut again = Vec::new();
    for (i, (&tf, t)) in front.iter().zip(&mut partial.transmittance).enumerate() {
        if 1.0 - tf > termination {
            (partial.color[i], *t) = (Rgb::ZERO, 1.0);
        } else if 1.0 - tf * *t > termination {
            again.push((i as u32, 1.0 - tf));
        }
    }
    let surfaces = (SurfaceEnd::Defer, samples);
    let (layers, _) = render_pixels_behind(scene, options, grids, &again, surfaces)?;
    for (&(i, _), layer) in again.iter().zip(&layers) {
        let (i, tf) = (i as usize, front[i as usize]);
        // The layer's colour is weighted by the front's transmittance; its alpha is the total
        // opacity, 1 where the ray terminated.
        partial.color[i] = layer.color * (1.0 / tf);
        partial.transmittance[i] = if layer.alpha >= 1.0 {
            0.0
        } else {
            ((1.0 - layer.alpha) / tf).clamp(0.0, 1.0)
        };
    }
    Ok(again.len() as u64)
}

/// The composited image as the film keeps it: over the background, or with its coverage.
fn finish(scene: &Scene, partial: &PartialImage) -> Image {
    let channels = scene.channels();
    let mut image = Image::with_channels(scene.width(), scene.height(), channels);
    let background = scene.background();
    for (i, px) in image.pixels_mut().iter_mut().enumerate() {
        let (c, t) = (partial.color[i], partial.transmittance[i]);
        *px = if channels.alpha || t == 0.0 {
            c
        } else {
            c + background * t
        };
    }
    if let Some(alpha) = image.alpha_mut() {
        for (a, t) in alpha.iter_mut().zip(&partial.transmittance) {
            *a = 1.0 - t;
        }
    }
    image.replace_non_finite();
    image
}

/// Renders `scene` sort-last over `ranks` threads of this process ([`LocalComm`]), each
/// holding one brick of its volume: the distributed algorithm without MPI, to test it and to
/// see what a split costs. Returns the image and each rank's report.
pub fn render_local(
    scene: &Scene,
    ranks: usize,
    options: RenderOptions,
) -> Result<(Image, Vec<RankReport>)> {
    check_scene(scene)?;
    let whole = &scene.volumes()[0];
    let lattice = *whole.lattice();
    let split = KdSplit::new(lattice.dims(), ranks)?;
    let per_rank = comm::options_per_rank(options, ranks);
    // One copy of the scene without its volume, then each rank's with its brick.
    let mut template = scene.clone();
    template.volumes.clear();
    let mut scenes = Vec::with_capacity(ranks);
    for cells in split.bricks() {
        let mut s = template.clone();
        s.volumes
            .push(whole.brick(cells, whole.brick_ghost(GHOST_LAYERS))?);
        scenes.push(s);
    }
    render_bricks_local(scenes, per_rank)
}

/// Renders sort-last over threads of this process, one a rank, from each rank's scene holding
/// its brick (`scenes[r]` with brick `r` of the k-d split of the volume's whole lattice into
/// `scenes.len()`, as [`Volume::brick`](crate::volume::Volume::brick) or a scene built with
/// [`BuildOptions::brick`](crate::io::scene_build::BuildOptions::brick) makes it); each rank
/// renders with `options`. Returns the image and each rank's report.
pub fn render_bricks_local(
    scenes: Vec<Scene>,
    options: RenderOptions,
) -> Result<(Image, Vec<RankReport>)> {
    let ranks = scenes.len();
    let Some(first) = scenes.first() else {
        return Err(Error::Invalid("no ranks to render over".into()));
    };
    check_scene(first)?;
    let lattice = *first.volumes()[0].whole_lattice();
    let split = KdSplit::new(lattice.dims(), ranks)?;
    let per_rank = options;
    let (split, lattice) = (&split, &lattice);
    comm::on_local_ranks(scenes, |comm, mut s| {
        render_brick(comm, &mut s, split, lattice, per_rank)
    })
}
