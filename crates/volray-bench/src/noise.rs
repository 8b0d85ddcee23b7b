//! `volray bench --noise`: the cost of hypertexture building blocks per sample, one thread.

use std::hint::black_box;
use std::time::Instant;
use volray::math::{Aabb, Rng, Vec3};
use volray::volume::hypertexture::{EXPR_LANES, Hypertexture, Noise};

/// Eight points, `[axis][lane]`.
type Packet = [[f32; EXPR_LANES]; 3];

/// A function of a packet of points.
type PacketFn<'a> = &'a dyn Fn(&Packet) -> [f32; EXPR_LANES];

/// The eroded cube of examples/eroded-cube.toml.
const ERODED_CUBE: &str = "smoothstep(0, 0.02, box(0.7)) * smoothstep(0.35, 0.39, 0.5 + fbm(1.6, 3)) * (0.55 + 0.45 * fbm(8, 5))";

pub fn noise() -> anyhow::Result<()> {
    let mut rng = Rng::new(1, 2);
    let points: Vec<Vec3> = (0..1 << 16)
        .map(|_| Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 8.0 - 4.0)
        .collect();
    let n = Noise::new(0);
    let cube = Hypertexture::new(
        ERODED_CUBE,
        Aabb::new(Vec3::splat(-4.0), Vec3::splat(4.0)),
        0,
    )
    .expect("the built-in expression parses");
    outln!(
        "volray bench --noise: one thread, {} points, best of 5 runs",
        points.len()
    )?;
    outln!("{:<34} {:>10} {:>14}", "sample", "ns/sample", "Msamples/s")?;
    let cases: [(&str, &dyn Fn(Vec3) -> f32); 4] = [
        ("noise (1 octave)", &|p| n.at(p)),
        ("turbulence (5 octaves)", &|p| n.turbulence(p, 5)),
        ("fbm (5 octaves)", &|p| n.fbm(p, 5)),
        ("eroded-cube expression (8 oct.)", &|p| cube.density(p)),
    ];
    for (label, f) in cases {
        let ns = best_ns(points.len(), || {
            let mut sum = 0.0f32;
            for p in &points {
                sum += f(black_box(*p));
            }
            sum
        });
        outln!("{label:<34} {ns:>10.1} {:>14.2}", 1e3 / ns)?;
    }
    // The same, 8 points at a time (the form baking uses).
    let packets: Vec<Packet> = points
        .chunks(EXPR_LANES)
        .map(|c| {
            let mut p = [[0.0f32; EXPR_LANES]; 3];
            for (i, q) in c.iter().enumerate() {
                (p[0][i], p[1][i], p[2][i]) = (q.x, q.y, q.z);
            }
            p
        })
        .collect();
    let lane_cases: [(&str, PacketFn); 3] = [
        ("turbulence (5 octaves), 8 lanes", &|p| {
            n.turbulence_lanes(p, 5)
        }),
        ("fbm (5 octaves), 8 lanes", &|p| n.fbm_lanes(p, 5)),
        ("eroded-cube expression, 8 lanes", &|p| {
            cube.density_lanes(p)
        }),
    ];
    for (label, f) in lane_cases {
        let ns = best_ns(points.len(), || lanes_sum(&packets, f));
        outln!("{label:<34} {ns:>10.1} {:>14.2}", 1e3 / ns)?;
    }
    // Baking, the path procedural volumes take: 8 lanes, AVX2 chosen at run time.
    let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    let n = 64;
    for (label, text) in [
        ("bake: turbulence (5 octaves)", "turbulence(4, 5)"),
        ("bake: eroded-cube expression", ERODED_CUBE),
    ] {
        let h = Hypertexture::new(text, bounds, 0).expect("the built-in expression parses");
        let ns = best_ns(n * n * n, || {
            let data = h.bake(bounds, [n, n, n]).expect("a small bake fits");
            data.value_range().map_or(0.0, |r| r.1)
        });
        outln!("{label:<34} {ns:>10.1} {:>14.2}", 1e3 / ns)?;
    }
    Ok(())
}

/// Nanoseconds per point of `run` over `count` points, best of 5 runs.
fn best_ns(count: usize, mut run: impl FnMut() -> f32) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        black_box(run());
        best = best.min(start.elapsed().as_secs_f64());
    }
    best * 1e9 / count as f64
}

/// Sums `f` over the packets (compiled for the baseline target, so SSE2 vectors).
fn lanes_sum(packets: &[Packet], f: PacketFn) -> f32 {
    let mut sum = 0.0f32;
    for p in packets {
        sum += f(black_box(p)).iter().sum::<f32>();
    }
    sum
}
