//! `volray bench --noise`: the cost of hypertexture building blocks per sample, one thread.

use std::hint::black_box;
use std::time::Instant;
use volray::math::{Aabb, Rng, Vec3};
use volray::volume::hypertexture::{Hypertexture, Noise};

/// The eroded cube of examples/eroded-cube.toml.
const ERODED_CUBE: &str = "smoothstep(0, 0.02, box(0.7)) * smoothstep(0.35, 0.39, 0.5 + fbm(1.6, 3)) * (0.55 + 0.45 * fbm(8, 5))";

pub fn noise() {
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
    println!(
        "volray bench --noise: one thread, {} points, best of 5 runs",
        points.len()
    );
    println!("{:<34} {:>10} {:>14}", "sample", "ns/sample", "Msamples/s");
    let cases: [(&str, &dyn Fn(Vec3) -> f32); 4] = [
        ("noise (1 octave)", &|p| n.at(p)),
        ("turbulence (5 octaves)", &|p| n.turbulence(p, 5)),
        ("fbm (5 octaves)", &|p| n.fbm(p, 5)),
        ("eroded-cube expression (8 oct.)", &|p| cube.density(p)),
    ];
    for (label, f) in cases {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let start = Instant::now();
            let mut sum = 0.0f32;
            for p in &points {
                sum += f(black_box(*p));
            }
            black_box(sum);
            best = best.min(start.elapsed().as_secs_f64());
        }
        let ns = best * 1e9 / points.len() as f64;
        println!("{label:<34} {ns:>10.1} {:>14.2}", 1e3 / ns);
    }
}
