//! `volray bench --scatter`: path-traced media with the majorants the cost model chooses (the
//! default), with local majorants per macrocell and with one global majorant, in one run: the
//! teapot cloud (sparse), a dense 64^3 field and a homogeneous box (where one majorant is
//! exact).

use crate::BenchArgs;
use crate::workloads::{median, threads_used, time_frames};
use anyhow::{Context, Result};
use std::path::Path;
use volray::integrator::Accel;
use volray::io::load_scene;
use volray::io::nrrd::write_nrrd;
use volray::math::Vec3;
use volray::scene::MajorantKind;
use volray::volume::{Grid, VoxelData};

/// The path-traced workloads, in `bench/`.
const SCENES: [&str; 3] = ["cloud", "dense", "box"];

pub fn scatter(args: &BenchArgs) -> Result<()> {
    write_media(&args.bench_dir)?;
    let threads = args.threads.unwrap_or(0);
    let frames = args.frames.min(5);
    outln!(
        "volray bench --scatter: {} threads, median of {frames} frames",
        threads_used(args.threads)
    )?;
    outln!(
        "{:<7} {:<8} {:>10} {:>12} {:>14} {:>14} {:>15}",
        "scene",
        "majorant",
        "median ms",
        "Mpaths/s",
        "real/path",
        "null/path",
        "Mcollisions/s"
    )?;
    for name in SCENES {
        let path = args.bench_dir.join(format!("{name}.toml"));
        let mut scene = load_scene(&path)?.scene;
        let spp = scene
            .path_settings()
            .with_context(|| format!("{} is not path traced", path.display()))?
            .spp;
        // What "auto" tracks through: the closed form of a homogeneous medium, else the
        // cost model's choice, for the first volume.
        let first = scene.volumes().first();
        let chosen = match (
            first.and_then(|v| v.homogeneous_medium()),
            first.and_then(|v| v.tracking_macrocell_cells()),
        ) {
            (Some(_), _) => "samples a homogeneous medium in closed form".to_string(),
            (None, Some(cells)) => format!("tracks through {cells}^3-cell macrocells"),
            (None, None) => "tracks through one global majorant".to_string(),
        };
        outln!("{name}: auto {chosen}")?;
        for kind in [
            MajorantKind::Auto,
            MajorantKind::Local,
            MajorantKind::Global,
        ] {
            if let Some(path) = scene.path_settings_mut() {
                path.majorant = kind;
            }
            time_frames(&scene, threads, Accel::ALL, 1)?;
            let (times, stats) = time_frames(&scene, threads, Accel::ALL, frames)?;
            let ms = median(times);
            let paths = f64::from(scene.width()) * f64::from(scene.height()) * f64::from(spp);
            let (real, null) = (
                stats.rays.real_collisions as f64,
                stats.rays.null_collisions as f64,
            );
            outln!(
                "{name:<7} {:<8} {ms:>10.1} {:>12.3} {:>14.2} {:>14.2} {:>15.2}",
                format!("{kind:?}").to_lowercase(),
                paths / ms / 1e3,
                real / paths,
                null / paths,
                (real + null) / ms / 1e3
            )?;
        }
    }
    Ok(())
}

/// Writes the generated media of `dense.toml` and `box.toml` into `dir/data/` when missing.
pub(crate) fn write_media(dir: &Path) -> Result<()> {
    let data = dir.join("data");
    std::fs::create_dir_all(&data).with_context(|| format!("creating {}", data.display()))?;
    let dense = data.join("dense_64.nrrd");
    if !dense.exists() {
        write_nrrd(&dense, &VoxelData::F32(dense_field(64)?), Vec3::ONE)?;
    }
    let homogeneous = data.join("box_2.nrrd");
    if !homogeneous.exists() {
        let ones = Grid::new([2, 2, 2], vec![1.0f32; 8])?;
        write_nrrd(&homogeneous, &VoxelData::F32(ones), Vec3::ONE)?;
    }
    Ok(())
}

/// A smooth dense field on `n^3` points of `[-1, 1]^3`, values in `[0, 1]`: a product of
/// sines of a few periods across the box, so every 16^3 macrocell spans most of the range.
pub(crate) fn dense_field(n: usize) -> Result<Grid<f32>> {
    use std::f64::consts::PI;
    let coord = |i: usize| -1.0 + 2.0 * i as f64 / (n - 1) as f64;
    let mut values = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let (x, y, z) = (coord(i), coord(j), coord(k));
                let wave = (2.0 * PI * x).sin() * (3.0 * PI * y).cos() * (1.5 * PI * z + 0.3).sin();
                values.push((0.5 + 0.5 * wave) as f32);
            }
        }
    }
    Ok(Grid::new([n, n, n], values)?)
}
