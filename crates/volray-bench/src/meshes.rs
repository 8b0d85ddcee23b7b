//! `volray bench --meshes`: the cost of a ray against triangle meshes of a thousand to a million
//! triangles, through the scene's bounding volume hierarchy. A hierarchy built by the surface
//! area heuristic makes the cost per ray grow with the logarithm of the triangle count; testing
//! every triangle would make it grow in proportion.

use crate::BenchArgs;
use crate::workloads::{median, threads_used, time_frames};
use anyhow::{Context, Result};
use std::sync::Arc;
use std::time::Instant;
use volray::camera::Camera;
use volray::color::Rgb;
use volray::geometry::{Shape, TriangleMesh};
use volray::integrator::Accel;
use volray::material::Material;
use volray::math::Vec3;
use volray::scene::{Object, Scene};

/// Image side: every ray is a primary ray, about half of them hit the sphere.
const SIDE: u32 = 384;

/// A latitude-longitude sphere of radius 1 with about `triangles` triangles, a little bumpy so
/// that neighbouring triangles are not coplanar.
fn sphere(triangles: usize) -> TriangleMesh {
    let rings = ((triangles as f64 / 4.0).sqrt().round() as usize).max(2);
    let segments = 2 * rings;
    let mut positions = Vec::with_capacity((rings + 1) * segments);
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let r = 1.0 + 0.02 * (7.0 * theta).sin() * (5.0 * phi).cos();
            positions.push(
                r * Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ),
            );
        }
    }
    let mut tris = Vec::with_capacity(2 * rings * segments);
    let at = |i: usize, j: usize| (i * segments + j % segments) as u32;
    for i in 0..rings {
        for j in 0..segments {
            tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    TriangleMesh::new(positions, tris, None).expect("the sphere's indices are in range")
}

pub fn meshes(args: &BenchArgs) -> Result<()> {
    let threads = args.threads.unwrap_or(0);
    let frames = args.frames.max(3);
    outln!(
        "volray bench --meshes: a bumpy sphere mesh, {SIDE}x{SIDE} primary rays, {} threads, \
         median of {frames} frames",
        threads_used(args.threads)
    )?;
    outln!(
        "{:>10} {:>10} {:>10} {:>10} {:>12} {:>14}",
        "triangles",
        "build ms",
        "median ms",
        "ns/ray",
        "Mrays/s",
        "ns/ray vs 1k"
    )?;
    let camera = Camera::perspective(Vec3::new(0.0, -3.2, 0.8), Vec3::ZERO, Vec3::Z, 40.0, 1.0)
        .context("the bench camera")?;
    let mut first = None;
    for target in [1_000, 10_000, 100_000, 1_000_000] {
        let mesh = Arc::new(sphere(target));
        let count = mesh.triangles().len();
        let start = Instant::now();
        let scene = Scene::builder(camera, SIDE, SIDE)
            .material(Material::lambert(Rgb::splat(0.8)))
            .object(Object {
                shape: Shape::Mesh(mesh),
                material: 0,
            })
            .build()?;
        let build_ms = start.elapsed().as_secs_f64() * 1e3;
        time_frames(&scene, threads, Accel::ALL, 1)?;
        let (times, stats) = time_frames(&scene, threads, Accel::ALL, frames)?;
        let ms = median(times);
        let rays = stats.rays.rays as f64;
        // Wall time over all threads: nanoseconds of one thread per ray.
        let ns = ms * 1e6 * threads_used(args.threads) as f64 / rays;
        let base = *first.get_or_insert(ns);
        outln!(
            "{count:>10} {build_ms:>10.1} {ms:>10.2} {ns:>10.1} {:>12.2} {:>14.2}",
            rays / ms / 1e3,
            ns / base
        )?;
    }
    Ok(())
}
