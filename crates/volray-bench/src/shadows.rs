//! `volray bench --shadows`: what self-shadowing costs, with the light grid (built every frame,
//! as a changed light would need) and with exact per-sample shadow rays, on the CT head.

use crate::BenchArgs;
use crate::workloads::{load_workload, median, threads_used, time_frames};
use anyhow::{Context, Result};
use volray::integrator::Accel;
use volray::volume::{ShadowMethod, VolumeShading};

pub fn shadows(args: &BenchArgs) -> Result<()> {
    let Some(mut scene) = load_workload(&args.bench_dir, "cthead")? else {
        return Ok(());
    };
    let threads = args.threads.unwrap_or(0);
    outln!(
        "volray bench --shadows: cthead {}x{}, {} threads, median of {} frames",
        scene.width(),
        scene.height(),
        threads_used(args.threads),
        args.frames
    )?;
    let volume = scene.volumes().first().context("cthead has no volume")?;
    let grid_dims = match volume.shadow_method() {
        ShadowMethod::Grid { dims } => dims,
        _ => [128, 128, 57],
    };
    let variants = [
        (
            "phong (no self-shadowing)",
            VolumeShading::Phong,
            volume.shadow_method(),
        ),
        (
            "phong-shadowed, light grid",
            VolumeShading::PhongShadowed,
            ShadowMethod::Grid { dims: grid_dims },
        ),
        (
            "phong-shadowed, exact rays",
            VolumeShading::PhongShadowed,
            ShadowMethod::Exact,
        ),
    ];
    outln!(
        "{:<28} {:>10} {:>16} {:>10}",
        "variant",
        "median ms",
        "shadow samples",
        "vs grid"
    )?;
    let mut grid_ms = f64::NAN;
    for (label, shading, method) in variants {
        let material = scene.volumes_mut()[0].material_mut();
        material.set_shading(shading);
        material.set_shadows(method)?;
        // The exact variant is slow: fewer frames, no warm-up.
        let frames = if method == ShadowMethod::Exact {
            args.frames.min(3)
        } else {
            time_frames(&scene, threads, Accel::ALL, 1)?;
            args.frames
        };
        let (times, stats) = time_frames(&scene, threads, Accel::ALL, frames)?;
        let ms = median(times);
        if matches!(method, ShadowMethod::Grid { .. }) && shading == VolumeShading::PhongShadowed {
            grid_ms = ms;
        }
        // The variants before the light grid's have nothing to compare with yet.
        let ratio = if grid_ms.is_nan() {
            "-".to_string()
        } else {
            format!("{:.2}x", ms / grid_ms)
        };
        outln!(
            "{label:<28} {ms:>10.1} {:>16} {ratio:>10}",
            stats.rays.shadow_samples
        )?;
    }
    outln!(
        "light grid: {}x{}x{} points",
        grid_dims[0],
        grid_dims[1],
        grid_dims[2]
    )?;
    Ok(())
}
