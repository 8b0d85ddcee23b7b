//! The workloads of `volray bench` and `volray generate`: timing the workloads of bench/ with every optimization
//! on and with the reference path, in one run, so ratios compare like with like.

use crate::{BenchArgs, GenerateArgs, Generator};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use volray::integrator::Accel;
use volray::io::atomic::check_writable;
use volray::io::load_scene;
use volray::io::memory::checked_volume_bytes;
use volray::io::nrrd::write_nrrd;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, RenderStats, render};
use volray::scene::Scene;
use volray::volume::procedural::marschner_lobb_u8;
use volray::volume::{Lattice, StepSize, Volume, VoxelData, VoxelType};

const WORKLOADS: [&str; 10] = [
    "mlobb",
    "mlobb-unshaded",
    "mlobb-iso",
    "cthead",
    "cthead-mip",
    "cthead-iso",
    "cthead-tricubic",
    "cthead-preintegrated",
    "mr-mip",
    "heptane",
];

/// Writes the analytic volume `args` names (the benchmark data that is generated, not shipped).
pub fn generate(args: GenerateArgs) -> Result<()> {
    let n = args.size;
    if n < 2 {
        bail!("--size must be at least 2 points per axis, got {n}");
    }
    // The whole volume is held before it is written: refuse what cannot be held, first.
    let voxel = match args.what {
        Generator::MarschnerLobb => VoxelType::U8,
        Generator::DenseField => VoxelType::F32,
    };
    checked_volume_bytes(&args.output, [n as u64; 3], voxel)?;
    check_writable(&args.output)?;
    match args.what {
        Generator::MarschnerLobb => {
            write_nrrd(&args.output, &marschner_lobb_u8(args.size), Vec3::ONE)?
        }
        Generator::DenseField => write_nrrd(
            &args.output,
            &VoxelData::F32(crate::scatter::dense_field(n)?),
            Vec3::ONE,
        )?,
    }
    Ok(())
}

/// Figures of one workload.
struct Row {
    name: String,
    frames: usize,
    median_ms: f64,
    min_ms: f64,
    reference_ms: f64,
    stats: RenderStats,
    pixels: u64,
    data_mib: f64,
    peak_mib: f64,
}

/// Runs the timing `args` asks for and prints its figures.
pub fn run(args: BenchArgs) -> Result<()> {
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    if args.scaling {
        return scaling(&args);
    }
    if args.shadows {
        return crate::shadows::shadows(&args);
    }
    if args.meshes {
        return crate::meshes::meshes(&args);
    }
    if args.scatter {
        return crate::scatter::scatter(&args);
    }
    if args.noise {
        return crate::noise::noise();
    }
    if args.scalar {
        return crate::scalar::run(&args.bench_dir, args.frames);
    }
    let names: Vec<String> = if args.workloads.is_empty() {
        WORKLOADS.iter().map(|s| s.to_string()).collect()
    } else {
        args.workloads.clone()
    };
    for n in &names {
        if !WORKLOADS.contains(&n.as_str()) {
            bail!("unknown workload `{n}` (known: {})", WORKLOADS.join(", "));
        }
    }
    outln!(
        "volray bench: {} threads, {} frames after a warm-up, reference path {} frame(s)",
        threads_used(args.threads),
        args.frames,
        args.reference_frames
    )?;
    outln!("cpu: {}", crate::cpu_model())?;
    outln!(
        "{:<15} {:>9} {:>9} {:>13} {:>10} {:>9} {:>9} {:>8} {:>9} {:>9}",
        "workload",
        "median ms",
        "min ms",
        "samples/frame",
        "Msamples/s",
        "Mrays/s",
        "ref ms",
        "speedup",
        "data MiB",
        "peak MiB"
    )?;
    let mut rows = Vec::new();
    for name in &names {
        let Some(mut scene) = load_workload(&args.bench_dir, name)? else {
            continue;
        };
        if let Some(cells) = args.macrocell {
            scene
                .volumes_mut()
                .iter_mut()
                .for_each(|v| v.set_macrocell_size(cells));
        }
        let row = measure(name, &scene, &args)?;
        print_row(&row)?;
        rows.push(row);
        if args.ablation {
            ablation(&scene, &args)?;
        }
    }
    if let Some(path) = &args.json {
        volray::io::write_atomically(path, |w| {
            std::io::Write::write_all(w, json(&rows).as_bytes())
        })?;
    }
    Ok(())
}

pub(crate) fn threads_used(threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The scene of a workload, generating the Marschner-Lobb data on first use; `None` (with a
/// message) when its data lives in ../shared/data and that is missing.
pub(crate) fn load_workload(dir: &Path, name: &str) -> Result<Option<Scene>> {
    let scene_path = dir.join(format!("{name}.toml"));
    if name.starts_with("mlobb") {
        let data = dir.join("data/mlobb_256.nrrd");
        if !data.exists() {
            std::fs::create_dir_all(dir.join("data"))
                .with_context(|| format!("creating {}", dir.join("data").display()))?;
            eprintln!("generating {} (Marschner-Lobb, 256^3)", data.display());
            write_nrrd(&data, &marschner_lobb_u8(256), Vec3::ONE)?;
        }
    } else if !dir.join("../../shared/data").is_dir() {
        outln!(
            "{name:<15} skipped: {} is missing",
            dir.join("../../shared/data").display()
        )?;
        return Ok(None);
    }
    Ok(Some(load_scene(&scene_path)?.scene))
}

pub(crate) fn time_frames(
    scene: &Scene,
    threads: usize,
    accel: Accel,
    frames: usize,
) -> Result<(Vec<f64>, RenderStats)> {
    let options = RenderOptions { threads, accel };
    let mut times = Vec::with_capacity(frames);
    let mut stats = RenderStats::default();
    for _ in 0..frames {
        let start = Instant::now();
        let (_, s) = render(scene, options, &|_, _| {})?;
        times.push(start.elapsed().as_secs_f64() * 1e3);
        stats = s;
    }
    Ok((times, stats))
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn measure(name: &str, scene: &Scene, args: &BenchArgs) -> Result<Row> {
    let threads = args.threads.unwrap_or(0);
    time_frames(scene, threads, Accel::ALL, 1)?;
    let (times, stats) = time_frames(scene, threads, Accel::ALL, args.frames)?;
    let reference_ms = if args.reference_frames > 0 {
        median(time_frames(scene, threads, Accel::REFERENCE, args.reference_frames)?.0)
    } else {
        f64::NAN
    };
    let data_bytes: usize = scene
        .volumes()
        .iter()
        .map(|v| v.data().dims().iter().product::<usize>() * v.data().voxel_type().size())
        .sum();
    Ok(Row {
        name: name.to_string(),
        frames: args.frames,
        min_ms: times.iter().cloned().fold(f64::INFINITY, f64::min),
        median_ms: median(times),
        reference_ms,
        stats,
        pixels: u64::from(scene.width()) * u64::from(scene.height()),
        data_mib: data_bytes as f64 / (1 << 20) as f64,
        peak_mib: volray::io::memory::peak_resident_bytes()
            .map_or(f64::NAN, |b| b as f64 / (1 << 20) as f64),
    })
}

/// Median frame time with each optimization turned off alone, against all on.
fn ablation(scene: &Scene, args: &BenchArgs) -> Result<()> {
    let threads = args.threads.unwrap_or(0);
    let all = median(time_frames(scene, threads, Accel::ALL, args.frames)?.0);
    let variants = [
        (
            "  no empty-space skipping",
            Accel {
                empty_space_skipping: false,
                ..Accel::ALL
            },
        ),
        (
            "  no fast sampling",
            Accel {
                fast_sampling: false,
                ..Accel::ALL
            },
        ),
    ];
    for (label, accel) in variants {
        let (times, stats) = time_frames(scene, threads, accel, args.frames)?;
        let ms = median(times);
        outln!(
            "{label:<30} {ms:>9.1} ms ({:.2}x the time of all on, {} samples/frame)",
            ms / all,
            stats.rays.volume_samples
        )?;
    }
    if threads != 1 {
        let one = median(time_frames(scene, 1, Accel::ALL, args.frames)?.0);
        outln!(
            "{:<30} {one:>9.1} ms (all threads are {:.2}x faster)",
            "  1 thread",
            one / all
        )?;
    }
    Ok(())
}

fn print_row(r: &Row) -> Result<()> {
    let secs = r.median_ms / 1e3;
    // Without reference frames (`--reference-frames 0`) there is no reference time to show.
    let (reference, speedup) = if r.reference_ms.is_nan() {
        ("-".to_string(), "-".to_string())
    } else {
        (
            format!("{:.1}", r.reference_ms),
            format!("{:.2}x", r.reference_ms / r.median_ms),
        )
    };
    outln!(
        "{:<15} {:>9.1} {:>9.1} {:>13} {:>10.1} {:>9.2} {reference:>9} {speedup:>8} {:>9.1} {:>9.1}",
        r.name,
        r.median_ms,
        r.min_ms,
        r.stats.rays.volume_samples,
        r.stats.rays.volume_samples as f64 / secs / 1e6,
        r.stats.rays.rays as f64 / secs / 1e6,
        r.data_mib,
        r.peak_mib
    )?;
    Ok(())
}

fn json(rows: &[Row]) -> String {
    let mut s = String::from("[\n");
    for (i, r) in rows.iter().enumerate() {
        let secs = r.median_ms / 1e3;
        let num = |x: f64| {
            if x.is_finite() {
                format!("{x:.4}")
            } else {
                "null".into()
            }
        };
        let _ = write!(
            s,
            "  {{\"workload\": \"{}\", \"frames\": {}, \"median_ms\": {}, \"min_ms\": {}, \"volume_samples\": {}, \"rays\": {}, \"pixels\": {}, \"samples_per_s\": {}, \"rays_per_s\": {}, \"reference_ms\": {}, \"speedup\": {}, \"threads\": {}, \"data_mib\": {}, \"peak_mib\": {}}}{}",
            r.name,
            r.frames,
            num(r.median_ms),
            num(r.min_ms),
            r.stats.rays.volume_samples,
            r.stats.rays.rays,
            r.pixels,
            num(r.stats.rays.volume_samples as f64 / secs),
            num(r.stats.rays.rays as f64 / secs),
            num(r.reference_ms),
            num(r.reference_ms / r.median_ms),
            r.stats.threads,
            num(r.data_mib),
            num(r.peak_mib),
            if i + 1 < rows.len() { "," } else { "" }
        );
    }
    s.push_str("]\n");
    s
}

/// Time per volume sample for the Marschner-Lobb volume at growing resolutions, same box,
/// camera and transfer function, step half a voxel.
fn scaling(args: &BenchArgs) -> Result<()> {
    let Some(mut scene) = load_workload(&args.bench_dir, "mlobb")? else {
        return Ok(());
    };
    let template = scene
        .volumes()
        .first()
        .context("the mlobb scene has no volume")?
        .clone();
    outln!(
        "volray bench --scaling: Marschner-Lobb, {} threads, median of {} frames",
        threads_used(args.threads),
        args.frames
    )?;
    outln!(
        "{:>6} {:>10} {:>14} {:>11} {:>10}",
        "n",
        "median ms",
        "samples/frame",
        "ns/sample",
        "vs 64^3"
    )?;
    let mut base = None;
    for n in [64usize, 128, 256, 512] {
        let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::splat(255.0)), [n, n, n])
            .context("lattice")?;
        let v = Volume::new(
            lattice,
            marschner_lobb_u8(n),
            template.transfer().clone(),
            StepSize::Cells(0.5),
            template.density_scale(),
        )?;
        scene.volumes_mut()[0] = v.with_material(template.material().clone());
        time_frames(&scene, args.threads.unwrap_or(0), Accel::ALL, 1)?;
        let (times, stats) =
            time_frames(&scene, args.threads.unwrap_or(0), Accel::ALL, args.frames)?;
        let ms = median(times);
        // Per sample per thread: wall time times threads over samples.
        let ns = ms * 1e6 * stats.threads as f64 / stats.rays.volume_samples.max(1) as f64;
        let rel = ns / *base.get_or_insert(ns);
        outln!(
            "{n:>6} {ms:>10.1} {:>14} {ns:>11.2} {rel:>9.2}x",
            stats.rays.volume_samples
        )?;
    }
    // Time against pixel count, with the 256^3 volume.
    let Some(mut scene) = load_workload(&args.bench_dir, "mlobb")? else {
        return Ok(());
    };
    outln!(
        "{:>10} {:>10} {:>12} {:>11}",
        "image",
        "median ms",
        "ns/pixel",
        "vs 128^2"
    )?;
    let mut base = None;
    for side in [128u32, 256, 512, 1024] {
        scene.set_size(side, side)?;
        time_frames(&scene, args.threads.unwrap_or(0), Accel::ALL, 1)?;
        let ms = median(time_frames(&scene, args.threads.unwrap_or(0), Accel::ALL, args.frames)?.0);
        let ns = ms * 1e6 / (side as f64 * side as f64);
        let rel = ns / *base.get_or_insert(ns);
        outln!(
            "{:>10} {ms:>10.1} {ns:>12.1} {rel:>10.2}x",
            format!("{side}^2")
        )?;
    }
    Ok(())
}
