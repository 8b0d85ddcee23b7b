//! `volray bench --scatter`: the path-traced teapot cloud, with local majorants
//! (the default) and with one global majorant, in one run.

use crate::BenchArgs;
use crate::workloads::{median, threads_used, time_frames};
use anyhow::{Context, Result};
use volray::integrator::Accel;
use volray::io::load_scene;
use volray::scene::MajorantKind;

pub fn scatter(args: &BenchArgs) -> Result<()> {
    let mut scene = load_scene(&args.bench_dir.join("cloud.toml"))?.scene;
    let spp = scene
        .path_settings()
        .context("bench/cloud.toml is not path traced")?
        .spp;
    let threads = args.threads.unwrap_or(0);
    let frames = args.frames.min(5);
    outln!(
        "volray bench --scatter: cloud {}x{}, {} spp, {} threads, median of {frames} frames",
        scene.width(),
        scene.height(),
        spp,
        threads_used(args.threads)
    )?;
    outln!(
        "{:<10} {:>10} {:>12} {:>14} {:>14} {:>15}",
        "majorant",
        "median ms",
        "Mpaths/s",
        "real/path",
        "null/path",
        "Mcollisions/s"
    )?;
    for kind in [MajorantKind::Local, MajorantKind::Global] {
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
            "{:<10} {ms:>10.1} {:>12.3} {:>14.2} {:>14.2} {:>15.2}",
            format!("{kind:?}").to_lowercase(),
            paths / ms / 1e3,
            real / paths,
            null / paths,
            (real + null) / ms / 1e3
        )?;
    }
    Ok(())
}
