//! The gradient opacity curve: on a field of two known slopes each pixel's opacity is the
//! closed form `1 - (1 - f(|g|) alpha)^n`, shadow rays see the same factor, and bad curves
//! name their key.

mod common;
use common::repo;
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::integrator::{Accel, RayStats, transmittance};
use volray::math::{Aabb, Interval, Ray, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::Scene;
use volray::volume::{
    ControlPoint, GradientOpacity, Grid, Lattice, StepSize, TransferFunction, Volume,
    VolumeMaterial, VolumeShading, VoxelData,
};

const N: usize = 33;
const MU: f32 = 2.0;

/// The unit cube holding `v = x` for `x < 1/2` and `v = 1/2 + 3 (x - 1/2)` beyond (gradient
/// magnitudes 1 and 3 per world unit), white with attenuation `MU` for every value, emission
/// shaded, with `curve`.
fn two_slopes(curve: Option<GradientOpacity>) -> Scene {
    let mut data = Vec::with_capacity(N * N * N);
    for _k in 0..N {
        for _j in 0..N {
            for i in 0..N {
                let x = i as f32 / (N - 1) as f32;
                data.push(if x < 0.5 { x } else { 0.5 + 3.0 * (x - 0.5) });
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N; 3]).unwrap();
    let point = |value| ControlPoint {
        value,
        color: Rgb::ONE,
        attenuation: MU,
    };
    let tf = TransferFunction::new(vec![point(0.0), point(2.0)]).unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Emission);
    material.set_gradient_opacity(curve);
    let volume = Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N; 3], data).unwrap()),
        tf,
        StepSize::Cells(0.5),
        1.0,
    )
    .unwrap()
    .with_material(material);
    let camera = Camera::orthographic(
        Vec3::new(0.5, 0.5, 5.0),
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::Y,
        1.0,
        1.0,
    )
    .unwrap();
    Scene::builder(camera, 20, 20)
        .environment(Environment::Constant(Rgb::ZERO))
        .volume(volume)
        .build()
        .unwrap()
}

#[test]
fn each_sample_keeps_its_gradient_factor_of_the_opacity() {
    let curve = GradientOpacity::new(vec![(0.0, 0.0), (4.0, 1.0)]).unwrap();
    let scene = two_slopes(Some(curve));
    let options = |accel| RenderOptions { threads: 2, accel };
    let (image, stats) = render(&scene, options(Accel::ALL), &|_, _| {}).unwrap();
    // Every ray crosses the cube's full height: the same number of samples.
    let n = stats.rays.volume_samples / 400;
    assert_eq!(stats.rays.volume_samples, n * 400);
    let step = scene.volumes()[0].world_step();
    let alpha = 1.0 - (-MU * step).exp();
    let opacity = |f: f32| 1.0 - (1.0 - f * alpha).powi(n as i32);
    for y in 0..20 {
        for x in 0..20 {
            let wx = (x as f32 + 0.5) / 20.0;
            // Away from the kink, whose cells blend the two gradients.
            let f = if wx < 0.4 {
                0.25
            } else if wx > 0.6 {
                0.75
            } else {
                continue;
            };
            let got = image.pixels()[y * 20 + x].x;
            assert!(
                (got - opacity(f)).abs() < 1e-4,
                "x {wx}: {got} vs {}",
                opacity(f)
            );
        }
    }
    // Without the curve, the plain opacity.
    let plain = render(&two_slopes(None), options(Accel::ALL), &|_, _| {})
        .unwrap()
        .0;
    assert!((plain.pixels()[0].x - opacity(1.0)).abs() < 1e-4);
    assert_eq!(
        render(&scene, options(Accel::REFERENCE), &|_, _| {})
            .unwrap()
            .0,
        image
    );
    // Light through the first half keeps (1 - alpha / 4) per sample.
    let mut stats = RayStats::default();
    let up = Ray::new(Vec3::new(0.2, 0.5, -3.0), Vec3::Z);
    let t = transmittance(
        &scene,
        &up,
        Interval::new(0.0, 10.0),
        Accel::ALL,
        &mut stats,
    );
    let k = stats.shadow_samples as i32;
    assert!(k > 0);
    let expect = (1.0 - 0.25 * alpha).powi(k);
    assert!((t.x - expect).abs() < 1e-4, "{} vs {expect}", t.x);
}

#[test]
fn bad_gradient_opacity_curves_name_their_key() {
    let path = repo().join("examples/head.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    for (line, message) in [
        ("gradient_opacity = []", "at least one"),
        (
            "gradient_opacity = [[0.0, 0.5], [0.0, 1.0]]",
            "must increase",
        ),
        ("gradient_opacity = [[0.0, 1.5]]", "in [0, 1]"),
        ("gradient_opacity = [[-1.0, 0.5]]", ">= 0"),
        (
            "gradient_opacity = [[0.0, 1.0]]\nmode = \"mip\"",
            "ray-cast `composite` volume",
        ),
    ] {
        let text = base.replace("shininess = 24", &format!("shininess = 24\n{line}"));
        let err = volray::io::scene_from_text(&path, &text)
            .err()
            .unwrap_or_else(|| panic!("`{line}` was accepted"))
            .to_string();
        assert!(
            err.contains("volume[0].gradient_opacity") && err.contains(message),
            "`{line}`: {err}"
        );
    }
}
