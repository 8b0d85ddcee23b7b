//! `volray bench --scalar`: the baseline a vectorized ray caster must beat. A naive scalar loop
//! over the Marschner-Lobb workloads, one ray and one sample at a time on one thread: the ray
//! clipped to the box, samples on the same global grid as volray's (`t = k * world_step`),
//! trilinear reconstruction from the u8 voxels, a table lookup of colour and per-step opacity,
//! front-to-back compositing with early termination, and no skipping; the shaded workload adds
//! the gradient (central differences at the cell's corners, interpolated trilinearly, as
//! volray's) and headlight Phong. It is timed against volray's own render of the same scene,
//! one thread, in one run: the ratio of samples per second is the vector loop's gain per core.

use crate::workloads::{load_workload, median, time_frames};
use anyhow::{Context, Result, bail};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;
use volray::color::Rgb;
use volray::integrator::Accel;
use volray::math::{Interval, Vec3};
use volray::scene::Scene;
use volray::volume::{Grid, Volume, VolumeShading, VoxelData};

/// Entries of the scalar loop's classification table over the colormap's value range.
const TABLE: usize = 4096;

/// The workloads compared, unshaded and shaded.
const WORKLOADS: [&str; 2] = ["mlobb-unshaded", "mlobb"];

/// A colormap baked for one step: colour and opacity at `TABLE` values over `lo..hi`.
struct StepTable {
    lo: f32,
    scale: f32,
    entries: Vec<(Rgb, f32)>,
}

impl StepTable {
    fn new(volume: &Volume, lo: f32, hi: f32) -> Self {
        let step = volume.world_step();
        let entries = (0..TABLE)
            .map(|i| {
                let v = lo + (hi - lo) * i as f32 / (TABLE - 1) as f32;
                let (color, attenuation) = volume.transfer().lookup(v);
                let mu = attenuation * volume.density_scale();
                (color, 1.0 - (-mu * step).exp())
            })
            .collect();
        StepTable {
            lo,
            scale: (TABLE - 1) as f32 / (hi - lo),
            entries,
        }
    }

    #[inline]
    fn lookup(&self, v: f32) -> (Rgb, f32) {
        let i = ((v - self.lo) * self.scale + 0.5).clamp(0.0, (TABLE - 1) as f32) as usize;
        self.entries[i]
    }
}

/// The voxel at `(x, y, z)`, clamped to the grid.
#[inline]
fn voxel(data: &[u8], n: [usize; 3], x: isize, y: isize, z: isize) -> f32 {
    let c = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
    f32::from(data[c(x, n[0]) + n[0] * (c(y, n[1]) + n[1] * c(z, n[2]))])
}

/// The cell of lattice point `l` and the fractions within it.
#[inline]
fn cell(l: Vec3, n: [usize; 3]) -> ([isize; 3], [f32; 3]) {
    let mut base = [0isize; 3];
    let mut frac = [0f32; 3];
    for a in 0..3 {
        let x = l[a].clamp(0.0, (n[a] - 1) as f32);
        // Truncation is the floor of a non-negative value (and no libm call without SSE4.1).
        let i = (x as isize).min(n[a] as isize - 2);
        base[a] = i;
        frac[a] = x - i as f32;
    }
    (base, frac)
}

/// The trilinear value in the cell at `base` (every corner inside the grid, as `cell` makes
/// sure): the eight voxels read by offset from the first, no clamping.
#[inline]
fn value(data: &[u8], n: [usize; 3], base: [isize; 3], frac: [f32; 3]) -> f32 {
    let (sy, sz) = (n[0], n[0] * n[1]);
    let i = base[0] as usize + sy * base[1] as usize + sz * base[2] as usize;
    let at = |o: usize| f32::from(data[i + o]);
    let [fx, fy, fz] = frac;
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let c00 = lerp(at(0), at(1), fx);
    let c10 = lerp(at(sy), at(sy + 1), fx);
    let c01 = lerp(at(sz), at(sz + 1), fx);
    let c11 = lerp(at(sz + sy), at(sz + sy + 1), fx);
    lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz)
}

/// Trilinear interpolation of `f` over the cell's 8 corners.
#[inline]
fn trilinear<T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>>(
    base: [isize; 3],
    frac: [f32; 3],
    f: impl Fn(isize, isize, isize) -> T,
) -> T {
    let [x, y, z] = base;
    let [fx, fy, fz] = frac;
    let lerp = |a: T, b: T, t: f32| a * (1.0 - t) + b * t;
    let row = |y, z| lerp(f(x, y, z), f(x + 1, y, z), fx);
    let plane = |z| lerp(row(y, z), row(y + 1, z), fy);
    lerp(plane(z), plane(z + 1), fz)
}

/// One frame of the scalar loop; returns the samples taken and a checksum of the image.
fn scalar_frame(scene: &Scene, grid: &Grid<u8>, table: &StepTable, shaded: bool) -> (u64, f32) {
    let volume = &scene.volumes()[0];
    let lattice = volume.lattice();
    let (data, n) = (grid.data(), grid.dims());
    let cells = lattice.cellsize();
    let phong = volume.material().phong();
    let termination = volume.material().termination();
    let (w, h) = (scene.width(), scene.height());
    let camera = scene.camera().with_aspect(w as f32 / h as f32);
    let eye = camera.eye();
    let step = volume.world_step();
    let mut samples = 0u64;
    let mut checksum = 0.0f32;
    for py in 0..h {
        for px in 0..w {
            let u = 2.0 * (px as f32 + 0.5) / w as f32 - 1.0;
            let v = 1.0 - 2.0 * (py as f32 + 0.5) / h as f32;
            let ray = camera.ray(u, v);
            let segment = volume.ray_interval(&ray, Interval::POSITIVE);
            if segment.is_empty() {
                continue;
            }
            let mut color = Rgb::ZERO;
            let mut opacity = 0.0f32;
            let k0 = (segment.min / step).ceil();
            // Lattice coordinates are affine in t: one transform per ray, then a step.
            let l0 = lattice.lattice_from_world(ray.at(k0 * step));
            let dl = lattice.lattice_from_world(ray.at((k0 + 1.0) * step)) - l0;
            let mut k = k0;
            loop {
                let t = k * step;
                if t >= segment.max {
                    break;
                }
                let l = l0 + dl * (k - k0);
                k += 1.0;
                samples += 1;
                let (base, frac) = cell(l, n);
                let value = value(data, n, base, frac);
                let (c, alpha) = table.lookup(value);
                if alpha <= 0.0 {
                    continue;
                }
                let lit = if shaded {
                    let g = trilinear(base, frac, |x, y, z| {
                        let d = |dx, dy, dz| {
                            voxel(data, n, x + dx, y + dy, z + dz)
                                - voxel(data, n, x - dx, y - dy, z - dz)
                        };
                        Vec3::new(d(1, 0, 0), d(0, 1, 0), d(0, 0, 1)) * 0.5
                    }) / cells;
                    // The headlight: towards the eye, the normal turned to face it (a zero
                    // gradient faces it), Phong's reflected ray against the view.
                    let l = (eye - ray.at(t)).normalize_or_zero();
                    let ndl = g.try_normalize().map_or(1.0, |normal| normal.dot(l).abs());
                    let r_dot_v = 2.0 * ndl * ndl - 1.0;
                    let spec = if r_dot_v > 0.0 {
                        r_dot_v.powf(phong.shininess)
                    } else {
                        0.0
                    };
                    c * (phong.ambient + phong.diffuse * ndl) + Rgb::splat(phong.specular * spec)
                } else {
                    c
                };
                color += (1.0 - opacity) * alpha * lit;
                opacity += (1.0 - opacity) * alpha;
                if opacity >= termination {
                    break;
                }
            }
            checksum += color.x + color.y + color.z;
        }
    }
    (samples, checksum)
}

/// Times the scalar loop against volray's render of each Marschner-Lobb workload.
pub(crate) fn run(dir: &Path, frames: usize) -> Result<()> {
    outln!(
        "scalar baseline: one thread, {frames} frames each after a warm-up; CPU {}",
        crate::cpu_model()
    )?;
    outln!(
        "{:<15} {:>11} {:>12} {:>11} {:>12} {:>9} {:>9}",
        "workload",
        "volray ms",
        "Msamples/s",
        "scalar ms",
        "Msamples/s",
        "per samp.",
        "per frame"
    )?;
    for name in WORKLOADS {
        let scene = load_workload(dir, name)?.context("the Marschner-Lobb data")?;
        let volume = &scene.volumes()[0];
        let VoxelData::U8(grid) = volume.data() else {
            bail!("{name}: the scalar loop reads u8 voxels");
        };
        let shaded = volume.material().shading() != VolumeShading::Emission;
        let (lo, hi) = volume
            .data()
            .value_range()
            .context("the data has no finite value")?;
        let table = StepTable::new(volume, lo, hi);

        time_frames(&scene, 1, Accel::ALL, 1)?;
        let (times, stats) = time_frames(&scene, 1, Accel::ALL, frames)?;
        let fast_ms = median(times);
        let fast_rate = stats.rays.volume_samples as f64 / fast_ms * 1e-3;

        black_box(scalar_frame(&scene, grid, &table, shaded));
        let mut scalar_times = Vec::with_capacity(frames);
        let mut scalar_samples = 0;
        for _ in 0..frames {
            let start = Instant::now();
            let (samples, checksum) = scalar_frame(&scene, grid, &table, shaded);
            scalar_times.push(start.elapsed().as_secs_f64() * 1e3);
            black_box(checksum);
            scalar_samples = samples;
        }
        let scalar_ms = median(scalar_times);
        let (image, _) = volray::render::render(
            &scene,
            volray::render::RenderOptions {
                threads: 1,
                accel: Accel::ALL,
            },
            &|_, _| {},
        )?;
        let volray_sum: f32 = image.pixels().iter().map(|c| c.x + c.y + c.z).sum();
        let (_, scalar_sum) = scalar_frame(&scene, grid, &table, shaded);
        let scalar_rate = scalar_samples as f64 / scalar_ms * 1e-3;
        outln!(
            "{name:<15} {fast_ms:>11.1} {fast_rate:>12.1} {scalar_ms:>11.1} {scalar_rate:>12.1} \
             {:>8.2}x {:>8.2}x",
            fast_rate / scalar_rate,
            scalar_ms / fast_ms
        )?;
        outln!(
            "{:<15} mean pixel: volray {:.5}, scalar loop {:.5} (close: both do the same work)",
            "",
            volray_sum / (3 * image.pixels().len()) as f32,
            scalar_sum / (3 * image.pixels().len()) as f32
        )?;
    }
    outln!(
        "per samp.: volray's samples per second over the scalar loop's (volray skips, so it \
         takes fewer); per frame: the scalar frame time over volray's"
    )?;
    Ok(())
}
