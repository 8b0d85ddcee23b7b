//! `mpirun -np N volray render SCENE` (built with `--features mpi`): sort-last rendering over
//! MPI ranks. Every rank reads the scene and keeps only its brick of the volume; the library
//! renders and composites (`volray::render::sort_last`) over [`MpiComm`]; rank 0 writes the
//! image and the report with every rank's figures.

use crate::AlreadyReported;
use crate::args::RenderArgs;
use anyhow::{Result, bail};
use mpi::traits::*;
use std::io::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use volray::io::image_out::{ImageFormat, write_image_with};
use volray::io::load_scene;
use volray::render::RenderOptions;
use volray::render::sort_last::{
    Comm, GHOST_LAYERS, RankReport, check_scene, radices, render_brick,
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

/// `volray render` as one rank of a sort-last render. Errors every rank meets before
/// rendering (the scene, the split) are printed once, by the lowest rank that met one, and
/// every rank exits with 2; an error while the ranks exchange aborts them all with code 2.
pub fn run(args: RenderArgs, comm: &MpiComm) -> Result<()> {
    let rank = comm.rank();
    let start = Instant::now();
    let prepared = prepare(&args, comm);
    // Every rank learns whether some rank failed, and which is the lowest.
    let failed_rank = if prepared.is_err() {
        rank as i32
    } else {
        i32::MAX
    };
    let mut lowest = i32::MAX;
    comm.world.all_reduce_into(
        &failed_rank,
        &mut lowest,
        mpi::collective::SystemOperation::min(),
    );
    let (mut prepared, output) = match prepared {
        Ok(p) => p,
        Err(e) if lowest == rank as i32 => return Err(e),
        Err(_) => return Err(AlreadyReported.into()),
    };
    if lowest != i32::MAX {
        return Err(AlreadyReported.into());
    }
    let load_time = start.elapsed();
    let options = RenderOptions {
        threads: args.threads.unwrap_or(0),
        ..RenderOptions::default()
    };
    let render_start = Instant::now();
    let (image, mut report) = match render_brick(
        comm,
        &mut prepared.loaded.scene,
        &prepared.split,
        &prepared.whole,
        options,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("volray: error (rank {rank}): {e}");
            comm.world.abort(2);
        }
    };
    let frame_time = render_start.elapsed();
    report.stats.threads = report.stats.threads.max(1);
    let figures = RankFigures {
        report,
        load: load_time,
        peak_rss: volray::io::memory::peak_resident_bytes().unwrap_or(0),
    };
    let all = gather_figures(comm, &figures);
    let Some(image) = image else { return Ok(()) };
    let post_start = Instant::now();
    write_image_with(
        &output,
        &image,
        prepared.loaded.srgb,
        args.layers.png_compression,
    )?;
    let post = post_start.elapsed();
    if !args.quiet {
        let text = report_text(&args, &output, &prepared, &all, frame_time, post);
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

/// Reads the scene, applies the command line, splits the volume and keeps this rank's brick.
fn prepare(args: &RenderArgs, comm: &MpiComm) -> Result<(Prepared, PathBuf)> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| crate::render::default_output(&args.scene));
    if comm.rank() == 0 {
        crate::render::check_outputs(&output, &args.layers)?;
    }
    for (given, what) in [
        (args.orbit.is_some(), "--orbit"),
        (args.progressive, "--progressive"),
        (args.layers.depth.is_some(), "--depth"),
    ] {
        if given {
            bail!("{what} is not yet rendered split over MPI ranks");
        }
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    let mut loaded = load_scene(&args.scene)?;
    if comm.rank() == 0 {
        for warning in &loaded.warnings {
            eprintln!("volray: warning: {warning}");
        }
    }
    let format = ImageFormat::from_path(&output)?;
    let scene = &mut loaded.scene;
    let channels = volray::image::Channels {
        alpha: scene.channels().alpha || args.layers.alpha,
        depth: scene.channels().depth,
    };
    format.check_channels(&output, channels)?;
    scene.set_channels(channels);
    scene.set_size(
        args.width.unwrap_or(scene.width()),
        args.height.unwrap_or(scene.height()),
    )?;
    if let Some(spp) = args.spp {
        scene.set_spp(spp)?;
    }
    volray::io::memory::check_image_size(scene.width(), scene.height())?;
    check_scene(scene)?;
    let whole = *scene.volumes()[0].lattice();
    let split = KdSplit::new(whole.dims(), comm.size())?;
    let brick = scene.volumes()[0].brick(&split.bricks()[comm.rank()], GHOST_LAYERS)?;
    // The whole volume goes here: the rank keeps only its brick.
    scene.volumes_mut()[0] = brick;
    Ok((
        Prepared {
            loaded,
            split,
            whole,
        },
        output,
    ))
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

/// Every rank's figures at rank 0 (in rank order); empty elsewhere.
fn gather_figures(comm: &MpiComm, mine: &RankFigures) -> Vec<RankFigures> {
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

/// The report rank 0 prints: the image, the split, and a line per rank.
fn report_text(
    args: &RenderArgs,
    output: &std::path::Path,
    prepared: &Prepared,
    all: &[RankFigures],
    frame: Duration,
    post: Duration,
) -> String {
    let s = &prepared.loaded.scene;
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    let samples: u64 = all.iter().map(|f| f.report.stats.rays.volume_samples).sum();
    let rounds: Vec<String> = radices(all.len()).iter().map(|k| k.to_string()).collect();
    let mut t = String::new();
    let mut line = |l: String| {
        t.push_str(&l);
        t.push('\n');
    };
    line("volray render report (sort-last over MPI)".into());
    line(format!("  scene           {}", args.scene.display()));
    line(format!(
        "  output          {} ({}x{})",
        output.display(),
        s.width(),
        s.height()
    ));
    let d = prepared.whole.dims();
    line(format!(
        "  ranks           {} (k-d bricks of a {}x{}x{} lattice; radix-k rounds {})",
        all.len(),
        d[0],
        d[1],
        d[2],
        if rounds.is_empty() {
            "none".into()
        } else {
            rounds.join(" x ")
        }
    ));
    line(format!(
        "  frame           {:.3} s (render, composite and gather)",
        frame.as_secs_f64()
    ));
    line(format!(
        "  post-process    {:.3} s (encode and write)",
        post.as_secs_f64()
    ));
    line(format!(
        "  volume samples  {samples} ({:.2} M/s over all ranks)",
        samples as f64 / frame.as_secs_f64().max(1e-9) / 1e6
    ));
    line(
        "  rank position  load s  render s  composite s  again px  sent MiB  recv MiB  peak RSS MiB"
            .into(),
    );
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
