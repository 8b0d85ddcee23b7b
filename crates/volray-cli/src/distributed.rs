//! `mpirun -np N volray render SCENE` (built with `--features mpi`): sort-last rendering over
//! MPI ranks. Every rank reads the scene and keeps only its brick of the volume; the library
//! renders and composites (`volray::render::sort_last`) over [`MpiComm`]; rank 0 writes the
//! image and the report with every rank's figures.

use crate::AlreadyReported;
use crate::args::RenderArgs;
use crate::render::write_outputs;
use anyhow::{Result, bail};
use mpi::traits::*;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use volray::io::image_out::{ImageFormat, write_image_with};
use volray::io::scene_build::{BrickPart, BuildOptions, check_iso_values, load_scene_with};
use volray::render::RenderOptions;
use volray::render::image_parallel::render_share;
use volray::render::sort_last::{
    Comm, GHOST_LAYERS, RankReport, radices, render_brick, split_refusal,
};
use volray::volume::KdSplit;

/// The MPI world as a [`Comm`].
pub struct MpiComm {
    world: mpi::topology::SimpleCommunicator,
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    fn size(&self) -> usize {
        self.world.size() as usize
    }

    fn exchange(&self, sends: &[(usize, &[u8])], from: &[usize]) -> volray::Result<Vec<Vec<u8>>> {
        if let Some((_, b)) = sends.iter().find(|(_, b)| b.len() > i32::MAX as usize) {
            return Err(volray::Error::Invalid(format!(
                "a message of {} bytes is beyond MPI's count of 2^31 - 1",
                b.len()
            )));
        }
        let received = mpi::request::scope(|scope| {
            let requests: Vec<_> = sends
                .iter()
                .map(|&(to, bytes)| {
                    self.world
                        .process_at_rank(to as i32)
                        .immediate_send(scope, bytes)
                })
                .collect();
            let received: Vec<Vec<u8>> = from
                .iter()
                .map(|&r| self.world.process_at_rank(r as i32).receive_vec::<u8>().0)
                .collect();
            for request in requests {
                request.wait();
            }
            received
        });
        Ok(received)
    }
}

/// Starts MPI when the process runs under a launcher with more than one rank; `None` when
/// alone (then `volray render` renders as one process).
pub fn start() -> Option<(mpi::environment::Universe, MpiComm)> {
    let universe = mpi::initialize()?;
    let world = universe.world();
    (world.size() > 1).then_some((universe, MpiComm { world }))
}

/// `volray render` as one rank of a render over MPI: sort-last when the scene can be split,
/// image-parallel (every rank holding the whole scene) when it cannot. Errors every rank meets
/// before rendering (the scene, the split) are printed once, by the lowest rank that met one,
/// and every rank exits with 2; an error while the ranks exchange aborts them all with code 2.
pub fn run(args: RenderArgs, comm: &MpiComm) -> Result<()> {
    if let Some(frames) = args.orbit {
        return run_orbit(&args, comm, frames);
    }
    let start = Instant::now();
    let (mut prepared, output) = match prepare_agreed(&args, comm)? {
        Plan::Bricks(prepared, output) => (prepared, output),
        Plan::Bands(refusal) => return run_bands(&args, comm, &refusal, start),
    };
    let load_time = start.elapsed();
    let options = RenderOptions {
        threads: args.threads.unwrap_or(0),
        ..RenderOptions::default()
    };
    let render_start = Instant::now();
    let scene = &mut prepared.loaded.scene;
    let rendered = render_brick(comm, scene, &prepared.split, &prepared.whole, options);
    let (image, report) = or_abort(comm, rendered);
    let frame_time = render_start.elapsed();
    let all = gather_figures(comm, report, load_time);
    let Some(image) = image else { return Ok(()) };
    let post_start = Instant::now();
    write_outputs(&args.layers, (&output, None), &image, prepared.loaded.srgb)?;
    let post = post_start.elapsed();
    if !args.quiet {
        let d = prepared.whole.dims();
        let rounds: Vec<String> = radices(all.len()).iter().map(|k| k.to_string()).collect();
        let projects = prepared.loaded.scene.volumes()[0]
            .material()
            .mode()
            .is_projection();
        let compositing = if projects {
            "projections merged by a direct reduce-scatter".to_string()
        } else if rounds.is_empty() {
            "radix-k rounds none".into()
        } else {
            format!("radix-k rounds {}", rounds.join(" x "))
        };
        let how = Split {
            title: "sort-last over MPI",
            exchange: "composite",
            ranks: format!(
                "k-d bricks of a {}x{}x{} lattice; {compositing}",
                d[0], d[1], d[2]
            ),
        };
        let timing = (frame_time, post);
        let text = report_text(&args, &output, &prepared.loaded.scene, &how, &all, timing);
        write!(std::io::stdout().lock(), "{text}")?;
    }
    Ok(())
}

/// How a render is split, for the report.
struct Split {
    title: &'static str,
    ranks: String,
    /// What the ranks exchange the pixels for: "composite" or "gather".
    exchange: &'static str,
}

/// `volray render` as one rank of an image-parallel render of a scene sort-last rendering does
/// not split (`refusal` says why): every rank reads the whole scene (within its memory
/// budget) and renders its share of the bands of rows, which rank 0 gathers and writes.
fn run_bands(args: &RenderArgs, comm: &MpiComm, refusal: &str, start: Instant) -> Result<()> {
    let loaded = load(args, comm, false, &BuildOptions::default()).map_err(|e| {
        anyhow::anyhow!(
            "not split into bricks ({refusal}), so every rank reads the whole scene to render \
             a share of the image: {e:#}"
        )
    });
    let (loaded, output) = agree(comm, loaded)?;
    warn(comm, &loaded.warnings);
    let load_time = start.elapsed();
    let options = RenderOptions {
        threads: args.threads.unwrap_or(0),
        ..RenderOptions::default()
    };
    let render_start = Instant::now();
    let mut cache = volray::integrator::LightGridCache::new();
    // With --progressive, rank 0 writes each pass's gathered image, as one process does.
    let srgb = loaded.srgb;
    let mut write_preview = |image: &volray::image::Image, _spp: u32| {
        write_image_with(&output, image, srgb, args.layers.png_compression)
    };
    let previews = args
        .progressive
        .then_some(&mut write_preview as &mut dyn FnMut(&volray::image::Image, u32) -> _);
    let rendered = render_share(comm, &loaded.scene, options, &mut cache, previews);
    let (image, report) = or_abort(comm, rendered);
    let frame_time = render_start.elapsed();
    let all = gather_figures(comm, report, load_time);
    let Some(image) = image else { return Ok(()) };
    let post_start = Instant::now();
    write_outputs(&args.layers, (&output, None), &image, loaded.srgb)?;
    let post = post_start.elapsed();
    if !args.quiet {
        let how = Split {
            title: "image-parallel over MPI",
            exchange: "gather",
            ranks: format!(
                "bands of 16 rows dealt round-robin, every rank holding the whole scene: \
                 not split into bricks ({refusal})"
            ),
        };
        let timing = (frame_time, post);
        let text = report_text(args, &output, &loaded.scene, &how, &all, timing);
        write!(std::io::stdout().lock(), "{text}")?;
    }
    Ok(())
}

/// A rank's scene with its brick in place of the volume.
struct Prepared {
    loaded: volray::io::scene_build::LoadedScene,
    split: KdSplit,
    whole: volray::volume::Lattice,
}

/// How the ranks render: sort-last, each with its brick (and the output's path), or
/// image-parallel, for the reason the scene is not split.
enum Plan {
    Bricks(Box<Prepared>, PathBuf),
    Bands(String),
}

/// Reads the scene with this rank's brick of its volume and applies the command line; the
/// scene is dropped when sort-last rendering does not split it (what it asks for beyond the
/// split returned). `--progressive` changes nothing in a split render: a ray-cast image takes
/// one pass, as in one process.
fn prepare(
    args: &RenderArgs,
    comm: &MpiComm,
) -> Result<Result<(volray::io::scene_build::LoadedScene, PathBuf), String>> {
    let (loaded, output) = load(args, comm, false, &brick_options(comm))?;
    Ok(match split_refusal(&loaded.scene) {
        None => Ok((loaded, output)),
        Some(refusal) => Err(refusal),
    })
}

/// What this rank builds: its brick of each volume.
fn brick_options(comm: &MpiComm) -> BuildOptions {
    BuildOptions {
        brick: Some(BrickPart {
            rank: comm.rank(),
            ranks: comm.size(),
            ghost: GHOST_LAYERS,
        }),
    }
}

/// Every rank's scene with its brick, classified as the whole volume is: after the build, the
/// ranks agree on each volume's value range (the lowest low and the highest high of their
/// bricks'), and where a classification spans the range and a rank's brick range differs, that
/// rank spreads it over the whole range.
fn prepare_agreed(args: &RenderArgs, comm: &MpiComm) -> Result<Plan> {
    // Every rank reads the same scene description, so all make the same plan.
    let (mut loaded, output) = match agree(comm, prepare(args, comm))? {
        Ok(brick) => brick,
        Err(refusal) => return Ok(Plan::Bands(refusal)),
    };
    // The data's warnings as rank 0's brick gives them.
    warn(comm, &loaded.warnings);
    let ranges = &loaded.value_ranges;
    let lows: Vec<f32> = ranges
        .iter()
        .map(|r| r.values.map_or(f32::INFINITY, |v| v.0))
        .collect();
    let highs: Vec<f32> = ranges
        .iter()
        .map(|r| r.values.map_or(f32::NEG_INFINITY, |v| v.1))
        .collect();
    let (mut low, mut high) = (lows.clone(), highs.clone());
    comm.world.all_reduce_into(
        &lows[..],
        &mut low[..],
        mpi::collective::SystemOperation::min(),
    );
    comm.world.all_reduce_into(
        &highs[..],
        &mut high[..],
        mpi::collective::SystemOperation::max(),
    );
    let agreed: Vec<Option<(f32, f32)>> = low
        .iter()
        .zip(&high)
        .map(|(&l, &h)| (l <= h).then_some((l, h)))
        .collect();
    // An iso-value outside the whole data's range, which no brick's build can tell.
    let checked = check_iso_values(&args.scene, &loaded.scene, &agreed).map_err(Into::into);
    agree(comm, checked)?;
    let classified = loaded
        .classify_over(&args.scene, &agreed)
        .map_err(Into::into);
    agree(comm, classified)?;
    let whole = *loaded.scene.volumes()[0].whole_lattice();
    let split = KdSplit::new(whole.dims(), comm.size())?;
    let prepared = Prepared {
        loaded,
        split,
        whole,
    };
    Ok(Plan::Bricks(Box::new(prepared), output))
}

/// Reads the scene and applies the command line (size, samples, channels); rank 0 first checks
/// that the outputs can be written (with the turntable's GIF for `orbit`).
fn load(
    args: &RenderArgs,
    comm: &MpiComm,
    orbit: bool,
    build: &BuildOptions,
) -> Result<(volray::io::scene_build::LoadedScene, PathBuf)> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| crate::render::default_output(&args.scene));
    if comm.rank() == 0 {
        crate::render::check_outputs(&output, &args.layers)?;
        if orbit {
            volray::io::atomic::check_writable(&output.with_extension("gif"))?;
        }
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if args.orbit == Some(0) {
        bail!("--orbit must be at least 1 frame");
    }
    if args.width == Some(0) || args.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    let mut loaded = load_scene_with(&args.scene, build)?;
    let format = ImageFormat::from_path(&output)?;
    let scene = &mut loaded.scene;
    let channels = volray::image::Channels {
        alpha: scene.channels().alpha || args.layers.alpha,
        depth: scene.channels().depth || args.layers.depth.is_some(),
    };
    format.check_channels(&output, channels)?;
    scene.set_channels(channels);
    scene.set_size(
        args.width.unwrap_or(scene.width()),
        args.height.unwrap_or(scene.height()),
    )?;
    if let Some(spp) = args.spp {
        match scene.path_settings_mut() {
            Some(path) => path.spp = spp,
            None => scene.set_spp(spp)?,
        }
    }
    volray::io::memory::check_image_size(scene.width(), scene.height())?;
    Ok((loaded, output))
}

/// Prints the scene's `warnings` once, at rank 0.
fn warn(comm: &MpiComm, warnings: &[String]) {
    if comm.rank() == 0 {
        for warning in warnings {
            eprintln!("volray: warning: {warning}");
        }
    }
}

/// Every rank's `result` of a step before any exchange: when some rank failed, the lowest
/// such rank returns its error (printed once) and the others [`AlreadyReported`], so every
/// rank exits with 2 and none waits for a failed one.
fn agree<T>(comm: &MpiComm, result: Result<T>) -> Result<T> {
    let rank = comm.rank() as i32;
    let failed = if result.is_err() { rank } else { i32::MAX };
    let mut lowest = i32::MAX;
    comm.world.all_reduce_into(
        &failed,
        &mut lowest,
        mpi::collective::SystemOperation::min(),
    );
    match result {
        Err(e) if lowest == rank => Err(e),
        Err(_) => Err(AlreadyReported.into()),
        Ok(_) if lowest != i32::MAX => Err(AlreadyReported.into()),
        Ok(v) => Ok(v),
    }
}

/// `--orbit N` over ranks, image-parallel: every rank holds the whole scene and renders the
/// frames `rank, rank + size, ...`, writing each frame's files; rank 0 gathers the 8-bit
/// frames and writes the GIF. The frames are the bytes one process writes (renders are
/// deterministic).
fn run_orbit(args: &RenderArgs, comm: &MpiComm, frames: u32) -> Result<()> {
    let (rank, size) = (comm.rank(), comm.size());
    let start = Instant::now();
    let (mut loaded, output) = agree(comm, load(args, comm, true, &BuildOptions::default()))?;
    warn(comm, &loaded.warnings);
    let gif_path = output.with_extension("gif");
    let srgb = loaded.srgb;
    let scene = &mut loaded.scene;
    let base = *scene.camera();
    let (width, height) = (scene.width(), scene.height());
    let options = RenderOptions {
        threads: args.threads.unwrap_or(0),
        ..RenderOptions::default()
    };
    let mut cache = volray::integrator::LightGridCache::new();
    let mut mine = Vec::new();
    for i in (rank as u32..frames).step_by(size) {
        scene.set_camera(base.orbited(360.0 * i as f32 / frames as f32));
        let frame = render_frame(scene, options, &mut cache, args, (&output, i), srgb);
        match frame {
            Ok(rgb) => mine.extend_from_slice(&rgb),
            Err(e) => {
                eprintln!("volray: error (rank {rank}, frame {i}): {e}");
                comm.world.abort(2);
            }
        }
    }
    // Rank r's message holds its frames in order: frame i is number i / size of rank i % size.
    let received = if rank == 0 {
        let from: Vec<usize> = (1..size).collect();
        comm.exchange(&[], &from)
    } else {
        comm.exchange(&[(0, &mine)], &[])
    };
    let Ok(received) = received else {
        comm.world.abort(2);
    };
    if rank != 0 {
        return Ok(());
    }
    let messages: Vec<&[u8]> = std::iter::once(&mine[..])
        .chain(received.iter().map(Vec::as_slice))
        .collect();
    let frame_bytes = width as usize * height as usize * 3;
    let mut gif_frames = Vec::with_capacity(frames as usize);
    for i in 0..frames as usize {
        let at = (i / size) * frame_bytes;
        let Some(rgb) = messages[i % size].get(at..at + frame_bytes) else {
            bail!("rank {} sent no frame {i}", i % size);
        };
        gif_frames.push(rgb.to_vec());
    }
    crate::render::write_gif(&gif_path, width, height, &gif_frames)?;
    if !args.quiet {
        let seconds = start.elapsed().as_secs_f64();
        writeln!(
            std::io::stdout().lock(),
            "volray orbit: {frames} frames of {width}x{height} over {size} ranks in {seconds:.2} s \
             ({:.2} s a frame): {} .. {}, {}",
            seconds / f64::from(frames),
            crate::render::frame_path(&output, 0).display(),
            crate::render::frame_path(&output, frames - 1).display(),
            gif_path.display()
        )?;
    }
    Ok(())
}

/// Renders frame `i` of a turntable and writes its files beside `output`; returns its 8-bit
/// pixels for the GIF.
fn render_frame(
    scene: &volray::scene::Scene,
    options: RenderOptions,
    cache: &mut volray::integrator::LightGridCache,
    args: &RenderArgs,
    (output, i): (&std::path::Path, u32),
    srgb: bool,
) -> Result<Vec<u8>> {
    let (image, _) =
        volray::render::render_progressive(scene, options, cache, &|_, _| {}, &mut |_, _| Ok(()))?;
    write_outputs(&args.layers, (output, Some(i)), &image, srgb)?;
    Ok(image.to_rgb8(srgb))
}

/// What rank 0 reports of each rank.
#[derive(Clone, Copy, Debug, Default)]
struct RankFigures {
    report: RankReport,
    load: Duration,
    peak_rss: u64,
}

impl RankFigures {
    fn to_bytes(self) -> Vec<u8> {
        let r = &self.report;
        [
            r.rank as u64,
            r.position as u64,
            r.render.as_nanos() as u64,
            r.composite.as_nanos() as u64,
            r.pixels_again,
            r.traffic.bytes_sent,
            r.traffic.bytes_received,
            r.traffic.messages,
            r.stats.rays.volume_samples,
            self.load.as_nanos() as u64,
            self.peak_rss,
        ]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
    }

    fn from_bytes(bytes: &[u8]) -> Option<Self> {
        let v: Vec<u64> = bytes
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect();
        let &[
            rank,
            position,
            render,
            composite,
            again,
            sent,
            received,
            messages,
            samples,
            load,
            rss,
        ] = &v[..]
        else {
            return None;
        };
        let mut report = RankReport {
            rank: rank as usize,
            position: position as usize,
            render: Duration::from_nanos(render),
            composite: Duration::from_nanos(composite),
            pixels_again: again,
            ..RankReport::default()
        };
        report.traffic.bytes_sent = sent;
        report.traffic.bytes_received = received;
        report.traffic.messages = messages;
        report.stats.rays.volume_samples = samples;
        Some(RankFigures {
            report,
            load: Duration::from_nanos(load),
            peak_rss: rss,
        })
    }
}

/// What a render over the ranks returned, or, on an error (which may have come while the ranks
/// exchange, so the others may wait forever), the error printed and every rank aborted with
/// code 2.
fn or_abort<T>(comm: &MpiComm, result: volray::Result<T>) -> T {
    match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("volray: error (rank {}): {e}", comm.rank());
            comm.world.abort(2);
        }
    }
}

/// Every rank's figures at rank 0 (in rank order), this rank's from its `report`, its load
/// time and its peak memory; empty elsewhere.
fn gather_figures(comm: &MpiComm, mut report: RankReport, load: Duration) -> Vec<RankFigures> {
    report.stats.threads = report.stats.threads.max(1);
    let mine = &RankFigures {
        report,
        load,
        peak_rss: volray::io::memory::peak_resident_bytes().unwrap_or(0),
    };
    let bytes = mine.to_bytes();
    if comm.rank() != 0 {
        if comm.exchange(&[(0, &bytes)], &[]).is_err() {
            comm.world.abort(2);
        }
        return Vec::new();
    }
    let from: Vec<usize> = (1..comm.size()).collect();
    let Ok(received) = comm.exchange(&[], &from) else {
        comm.world.abort(2);
    };
    std::iter::once(*mine)
        .chain(received.iter().filter_map(|b| RankFigures::from_bytes(b)))
        .collect()
}

/// The report rank 0 prints: the image, how it was split, and a line per rank.
fn report_text(
    args: &RenderArgs,
    output: &std::path::Path,
    s: &volray::scene::Scene,
    how: &Split,
    all: &[RankFigures],
    (frame, post): (Duration, Duration),
) -> String {
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    let samples: u64 = all.iter().map(|f| f.report.stats.rays.volume_samples).sum();
    let mut t = String::new();
    let mut line = |l: String| {
        t.push_str(&l);
        t.push('\n');
    };
    line(format!("volray render report ({})", how.title));
    line(format!("  scene           {}", args.scene.display()));
    line(format!(
        "  output          {} ({}x{})",
        output.display(),
        s.width(),
        s.height()
    ));
    line(format!("  ranks           {} ({})", all.len(), how.ranks));
    line(format!(
        "  frame           {:.3} s (render, {})",
        frame.as_secs_f64(),
        if how.exchange == "gather" {
            "gather"
        } else {
            "composite and gather"
        }
    ));
    line(format!(
        "  post-process    {:.3} s (encode and write)",
        post.as_secs_f64()
    ));
    line(format!(
        "  volume samples  {samples} ({:.2} M/s over all ranks)",
        samples as f64 / frame.as_secs_f64().max(1e-9) / 1e6
    ));
    line(format!(
        "  rank position  load s  render s  {:>11}  again px  sent MiB  recv MiB  peak RSS MiB",
        format!("{} s", how.exchange)
    ));
    for f in all {
        let r = &f.report;
        line(format!(
            "  {:>4} {:>8} {:>7.3} {:>9.3} {:>12.3} {:>9} {:>9.2} {:>9.2} {:>13.1}",
            r.rank,
            r.position,
            f.load.as_secs_f64(),
            r.render.as_secs_f64(),
            r.composite.as_secs_f64(),
            r.pixels_again,
            mib(r.traffic.bytes_sent),
            mib(r.traffic.bytes_received),
            mib(f.peak_rss)
        ));
    }
    t
}
