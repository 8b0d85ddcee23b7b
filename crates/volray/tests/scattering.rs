//! The path tracer for scattering volumes: delta and ratio tracking against the
//! closed-form transmittance of a heterogeneous medium, the furnace test, local against global
//! majorants, and determinism across thread counts.

use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::{RayStats, delta_track, ratio_track};
use volray::light::Light;
use volray::math::{Aabb, Ray, Rng, Vec3};
use volray::render::{RenderOptions, RenderStats, render};
use volray::scene::{Integrator, MajorantKind, PathSettings, Scene};
use volray::volume::{
    Albedo, ControlPoint, Grid, Lattice, ScatterParams, StepSize, TransferFunction, Volume,
    VolumeMaterial, VolumeShading, VoxelData,
};

const N: usize = 33;
/// Attenuation at value 0 and at value 1 (the ramp's two ends).
const A0: f32 = 0.5;
const A1: f32 = 3.5;

/// The unit cube with value = x on a 33^3 lattice and attenuation linear in the value, so
/// `sigma_t(p) = A0 + (A1 - A0) * p.x` exactly (trilinear interpolation of a linear field is
/// exact).
fn ramp(scatter: ScatterParams) -> Volume {
    let mut data = Vec::with_capacity(N * N * N);
    for _z in 0..N {
        for _y in 0..N {
            for x in 0..N {
                data.push(x as f32 / (N - 1) as f32);
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N, N, N]).unwrap();
    let point = |value, attenuation| ControlPoint {
        value,
        color: Rgb::new(0.9, 0.7, 0.5),
        attenuation,
    };
    let tf = TransferFunction::new(vec![point(0.0, A0), point(1.0, A1)]).unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Scatter);
    material.set_scatter(scatter).unwrap();
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N, N, N], data).unwrap()),
        tf,
        StepSize::Cells(0.5),
        1.0,
    )
    .unwrap()
    .with_material(material)
}

/// Optical depth of the ramp between two points inside the cube: length times the mean of the
/// linear `sigma_t` at the ends.
fn optical_depth(a: Vec3, b: Vec3) -> f32 {
    let sigma = |p: Vec3| A0 + (A1 - A0) * p.x;
    (b - a).length() * 0.5 * (sigma(a) + sigma(b))
}

#[test]
fn delta_and_ratio_tracking_are_unbiased() {
    let v = ramp(ScatterParams::default());
    let cases = [
        (Vec3::new(0.0, 0.5, 0.5), Vec3::new(1.0, 0.5, 0.5)),
        (Vec3::new(0.9, 0.1, 0.2), Vec3::new(0.05, 0.8, 0.95)),
        (Vec3::new(0.3, 0.0, 0.6), Vec3::new(0.6, 1.0, 0.4)),
    ];
    let n = 40_000;
    for (a, b) in cases {
        let ray = Ray::new(a, b - a);
        let segment = volray::math::Interval::new(0.0, (b - a).length());
        let want = (-optical_depth(a, b)).exp();
        let mut nulls = Vec::new();
        for kind in [
            MajorantKind::Local,
            MajorantKind::Global,
            MajorantKind::Auto,
        ] {
            let mut rng = Rng::new(11, 3);
            let mut stats = RayStats::default();
            // Delta tracking: the fraction of walks that leave without a real collision.
            let escaped = (0..n)
                .filter(|_| delta_track(&v, &ray, segment, kind, &mut rng, &mut stats).is_none())
                .count();
            let p = escaped as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!(
                (p - want as f64).abs() < 3.0 * se,
                "{kind:?} delta tracking: {p} vs {want} (se {se})"
            );
            // Ratio tracking: the mean of the weights.
            let estimates: Vec<f64> = (0..n)
                .map(|_| ratio_track(&v, &ray, segment, kind, &mut rng, &mut stats) as f64)
                .collect();
            let mean = estimates.iter().sum::<f64>() / n as f64;
            let var = estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            let se = (var / n as f64).sqrt();
            assert!(
                (mean - want as f64).abs() < 3.0 * se && se < 0.01,
                "{kind:?} ratio tracking: {mean} vs {want} (se {se})"
            );
            nulls.push(stats.null_collisions);
        }
        eprintln!(
            "tracking {a} -> {b}: T = {want:.4}; tentative collisions local {} vs global {}",
            nulls[0], nulls[1]
        );
        assert!(
            nulls[0] < nulls[1],
            "local majorants should need fewer: {nulls:?}"
        );
        // The cost model's choice is one of the two (here the global majorant: the ramp's
        // macrocells span most of its range, so walking them costs more than it saves).
        assert!(nulls[2] == nulls[0] || nulls[2] == nulls[1], "{nulls:?}");
    }
}

/// A path-traced scene: the ramp medium in front of an 8x8 orthographic camera.
fn scene(
    volume: Volume,
    environment: Environment,
    lights: Vec<Light>,
    path: PathSettings,
) -> Scene {
    let camera = Camera::orthographic(
        Vec3::new(0.5, -3.0, 0.5),
        Vec3::new(0.5, 0.5, 0.5),
        Vec3::Z,
        1.2,
        1.0,
    )
    .unwrap();
    Scene::builder(camera, 8, 8)
        .ambient(Rgb::ZERO)
        .lights(lights)
        .volume(volume)
        .max_depth(0)
        .environment(environment)
        .integrator(Integrator::PathTrace(path))
        .build()
        .unwrap()
}

fn render_threads(s: &Scene, threads: usize) -> (Image, RenderStats) {
    render(
        s,
        RenderOptions {
            threads,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap()
}

#[test]
fn furnace_white_medium_in_a_white_environment_gives_one() {
    for g in [-0.5, 0.0, 0.8] {
        let mut v = ramp(ScatterParams {
            albedo: Albedo::Constant(1.0),
            g,
            emission: 0.0,
        });
        // Dense enough that most paths scatter many times.
        v.set_density_scale(4.0).unwrap();
        let path = PathSettings {
            spp: 8,
            max_depth: 100_000,
            ..PathSettings::default()
        };
        let s = scene(v, Environment::Constant(Rgb::ONE), vec![], path);
        let (image, stats) = render_threads(&s, 2);
        assert!(
            stats.rays.real_collisions > 2 * 64 * 8,
            "g {g}: too few scattering events ({}) to test anything",
            stats.rays.real_collisions
        );
        for p in image.pixels() {
            assert!((*p - Rgb::ONE).abs().max_element() < 1e-3, "g {g}: {p}");
        }
    }
}

/// Per-pixel differences of two renders: their mean and its standard error.
fn mean_difference(a: &Image, b: &Image) -> (f64, f64) {
    let d: Vec<f64> = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| (p.element_sum() - q.element_sum()) as f64)
        .collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

fn lit_scene(majorant: MajorantKind, seed: u64) -> Scene {
    let v = ramp(ScatterParams {
        albedo: Albedo::FromColor,
        g: 0.4,
        emission: 0.0,
    });
    let sky = Environment::Sky {
        zenith: Rgb::new(0.2, 0.3, 0.8),
        horizon: Rgb::splat(0.6),
        ground: Rgb::splat(0.1),
        up: Vec3::Z,
    };
    let sun = Light::Directional {
        direction: Vec3::new(-0.3, 0.5, -1.0).normalize(),
        color: Rgb::splat(3.0),
    };
    scene(
        v,
        sky,
        vec![sun],
        PathSettings {
            spp: 256,
            max_depth: 32,
            seed,
            majorant,
        },
    )
}

#[test]
fn local_majorants_give_the_same_image_with_fewer_null_collisions() {
    let (local, local_stats) = render_threads(&lit_scene(MajorantKind::Local, 1), 2);
    let (global, global_stats) = render_threads(&lit_scene(MajorantKind::Global, 2), 2);
    let brightest = local
        .pixels()
        .iter()
        .map(|p| p.max_element())
        .fold(0.0, f32::max);
    assert!(
        brightest > 0.1,
        "the lit medium renders nearly black: {brightest}"
    );
    let (mean, se) = mean_difference(&local, &global);
    eprintln!(
        "majorants: local {} / global {} null collisions; mean difference {mean:.5} (se {se:.5})",
        local_stats.rays.null_collisions, global_stats.rays.null_collisions
    );
    assert!(
        mean.abs() < 3.0 * se + 1e-6,
        "local vs global: {mean} (se {se})"
    );
    assert!(local_stats.rays.null_collisions < global_stats.rays.null_collisions);
}

#[test]
fn path_traced_images_do_not_depend_on_the_thread_count() {
    let s = lit_scene(MajorantKind::Local, 5);
    let (one, _) = render_threads(&s, 1);
    let (two, _) = render_threads(&s, 2);
    assert_eq!(one.pixels(), two.pixels());
}

#[test]
fn scene_files_name_the_majorant_and_auto_is_the_default() {
    let path = std::path::Path::new("majorant.toml");
    let majorant = |line: &str| {
        let text = format!(
            "[image]\nwidth = 8\nheight = 8\n\n\
             [camera]\nkind = \"perspective\"\neye = [0.0, 0.0, 3.0]\nlookat = [0.0, 0.0, 0.0]\n\
             up = [0.0, 1.0, 0.0]\n\n\
             [path]\nspp = 1\n{line}\n\n\
             [[volume]]\ndensity = \"1\"\nresolution = [4, 4, 4]\nshading = \"scatter\"\n\
             colormap = [[0.0, 1.0, 1.0, 1.0, 0.0], [1.0, 1.0, 1.0, 1.0, 1.0]]\n"
        );
        volray::io::scene_from_text(path, &text).map(|s| s.scene.path_settings().unwrap().majorant)
    };
    assert_eq!(majorant("").unwrap(), MajorantKind::Auto);
    assert_eq!(majorant("majorant = \"auto\"").unwrap(), MajorantKind::Auto);
    assert_eq!(
        majorant("majorant = \"local\"").unwrap(),
        MajorantKind::Local
    );
    assert_eq!(
        majorant("majorant = \"global\"").unwrap(),
        MajorantKind::Global
    );
    // Refused with the line and the choices.
    let err = majorant("majorant = \"nearest\"")
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("majorant.toml:13") && err.contains("`auto`"),
        "{err}"
    );
}

/// The unit cube filled with one medium (every voxel 1, attenuation `SIGMA`), with a sphere of
/// radius 0.2 about the centre cut away, so a ray through the middle crosses two kept pieces.
const SIGMA: f32 = 3.0;

fn homogeneous(scatter: ScatterParams) -> Volume {
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [4, 4, 4]).unwrap();
    let point = ControlPoint {
        value: 1.0,
        color: Rgb::new(0.9, 0.7, 0.5),
        attenuation: SIGMA,
    };
    let tf = TransferFunction::new(vec![point]).unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Scatter);
    material.set_scatter(scatter).unwrap();
    let sphere = volray::volume::ClipSphere::new(Vec3::splat(0.5), 0.2).unwrap();
    material.set_clip_sphere(Some(sphere));
    let data = VoxelData::F32(Grid::new([4, 4, 4], vec![1.0; 64]).unwrap());
    Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0)
        .unwrap()
        .with_material(material)
}

#[test]
fn a_homogeneous_medium_is_tracked_in_closed_form_with_the_distribution_tracking_gives() {
    let v = homogeneous(ScatterParams::default());
    assert_eq!(
        v.homogeneous_medium(),
        Some((SIGMA, Rgb::new(0.9, 0.7, 0.5)))
    );
    // Through the middle along x: 0.6 of medium in two pieces around the hole.
    let ray = Ray::new(Vec3::new(0.0, 0.5, 0.5), Vec3::X);
    let segment = volray::math::Interval::new(0.0, 1.0);
    let kept = 0.6f32;
    let want = (-SIGMA * kept).exp();
    let hole = |t: f32| (0.3..=0.7).contains(&t);

    // Ratio tracking: exact under auto (no random numbers drawn, no tentative collisions),
    // an estimate of the same value when a majorant is forced.
    let (mut rng, mut stats) = (Rng::new(3, 1), RayStats::default());
    let mut before = rng.clone();
    let exact = ratio_track(&v, &ray, segment, MajorantKind::Auto, &mut rng, &mut stats);
    assert!((exact - want).abs() < 1e-6 * want, "{exact} vs {want}");
    assert_eq!(
        rng.uniform(),
        before.uniform(),
        "the closed form draws no random number"
    );
    assert_eq!(stats.null_collisions, 0);
    let n = 40_000;
    let tracked: f64 = (0..n)
        .map(|_| {
            ratio_track(
                &v,
                &ray,
                segment,
                MajorantKind::Global,
                &mut rng,
                &mut stats,
            ) as f64
        })
        .sum::<f64>()
        / n as f64;
    let se = (want as f64 * (1.0 - want as f64) / n as f64).sqrt();
    assert!(
        (tracked - want as f64).abs() < 4.0 * se,
        "{tracked} vs {want}"
    );

    // Delta tracking: the same escape probability and the same distribution of collision
    // distances (their mean), never a collision in the cut-away hole.
    let flights = |kind: MajorantKind, rng: &mut Rng| {
        let mut stats = RayStats::default();
        let ts: Vec<f32> = (0..n)
            .filter_map(|_| delta_track(&v, &ray, segment, kind, rng, &mut stats))
            .map(|c| {
                assert!((c.sigma_t - SIGMA).abs() < 1e-5, "{kind:?}: {}", c.sigma_t);
                c.t
            })
            .collect();
        (ts, stats)
    };
    let (closed, closed_stats) = flights(MajorantKind::Auto, &mut rng);
    let (global, _) = flights(MajorantKind::Global, &mut rng);
    assert_eq!(closed_stats.null_collisions, 0);
    assert_eq!(closed_stats.real_collisions, closed.len() as u64);
    let escaped = 1.0 - closed.len() as f64 / n as f64;
    assert!(
        (escaped - want as f64).abs() < 4.0 * se,
        "{escaped} vs {want}"
    );
    assert!(closed.iter().all(|&t| segment.contains(t) && !hole(t)));
    let mean = |ts: &[f32]| ts.iter().map(|&t| t as f64).sum::<f64>() / ts.len() as f64;
    let spread = |ts: &[f32]| {
        let m = mean(ts);
        (ts.iter().map(|&t| (t as f64 - m).powi(2)).sum::<f64>() / ts.len() as f64).sqrt()
    };
    let se_t = (spread(&closed).powi(2) / closed.len() as f64
        + spread(&global).powi(2) / global.len() as f64)
        .sqrt();
    assert!(
        (mean(&closed) - mean(&global)).abs() < 4.0 * se_t,
        "mean collision distance {} (closed form) vs {} (tracked), se {se_t}",
        mean(&closed),
        mean(&global)
    );
    // Behind the hole as often as Beer-Lambert says: P(t > 0.7) = exp(-0.3 sigma) - exp(-0.6 sigma).
    let behind = closed.iter().filter(|&&t| t > 0.7).count() as f64 / n as f64;
    let p = ((-0.3 * SIGMA).exp() - (-0.6 * SIGMA).exp()) as f64;
    assert!(
        (behind - p).abs() < 4.0 * (p * (1.0 - p) / n as f64).sqrt(),
        "{behind} vs {p}"
    );
}

#[test]
fn a_volume_is_homogeneous_only_while_every_voxel_and_its_medium_agree() {
    let mut v = homogeneous(ScatterParams::default());
    assert_eq!(v.homogeneous_medium().map(|m| m.0), Some(SIGMA));
    // A new density or transfer function renews the medium.
    v.set_density_scale(2.0).unwrap();
    assert_eq!(v.homogeneous_medium().map(|m| m.0), Some(2.0 * SIGMA));
    // One voxel apart, and it is tracked.
    let mut values = vec![1.0f32; 64];
    values[21] = 0.5;
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [4, 4, 4]).unwrap();
    let data = VoxelData::F32(Grid::new([4, 4, 4], values).unwrap());
    let point = ControlPoint {
        value: 1.0,
        color: Rgb::ONE,
        attenuation: SIGMA,
    };
    let tf = TransferFunction::new(vec![point]).unwrap();
    let uneven = Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0).unwrap();
    assert_eq!(uneven.homogeneous_medium(), None);
}

#[test]
fn a_homogeneous_medium_renders_the_image_tracking_renders() {
    let path = |majorant, seed| PathSettings {
        spp: 64,
        max_depth: 64,
        seed,
        majorant,
    };
    let sky = Environment::Constant(Rgb::new(1.0, 0.9, 0.8));
    let sun = Light::Directional {
        direction: Vec3::new(-0.3, 0.5, -1.0).normalize(),
        color: Rgb::splat(2.0),
    };
    let scatter = ScatterParams {
        albedo: Albedo::Constant(0.8),
        g: 0.3,
        emission: 0.0,
    };
    let render_with = |majorant, seed| {
        let s = scene(homogeneous(scatter), sky, vec![sun], path(majorant, seed));
        render_threads(&s, 2)
    };
    let (closed, closed_stats) = render_with(MajorantKind::Auto, 1);
    let (tracked, tracked_stats) = render_with(MajorantKind::Global, 2);
    assert_eq!(closed_stats.rays.null_collisions, 0);
    assert!(
        tracked_stats.rays.null_collisions > 0,
        "the forced majorant tracks"
    );
    assert!(
        closed_stats.rays.real_collisions > 64 * 64,
        "too few scattering events"
    );
    let (mean, se) = mean_difference(&closed, &tracked);
    eprintln!("homogeneous medium: closed form - tracked {mean:.5} (se {se:.5})");
    assert!(
        mean.abs() < 4.0 * se + 1e-6,
        "closed form vs tracked: {mean} (se {se})"
    );
    // Deterministic across thread counts, as every path-traced image.
    let s = scene(
        homogeneous(scatter),
        sky,
        vec![sun],
        path(MajorantKind::Auto, 1),
    );
    assert_eq!(render_threads(&s, 1).0.pixels(), closed.pixels());
}
