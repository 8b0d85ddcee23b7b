//! Pre-integrated classification: at a coarse step a sharp transfer function's thin shells
//! band or vanish with plain sampling, and stay with pre-integration; its fast path equals its
//! reference path, and it renders the same with any thread count.

mod common;

use common::{max_difference, render_image};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::image::Image;
use volray::integrator::Accel;
use volray::light::Light;
use volray::math::{Aabb, Vec3};
use volray::scene::Scene;
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

const N: usize = 48;

/// The distance from the centre of `[-1, 1]^3` on an `N^3` lattice, classified by two thin
/// shells (value width 0.04, a third of a cell's change of value), at `cell_step`.
fn shells(cell_step: f32, preintegrated: bool, shading: VolumeShading) -> Volume {
    let c = |i: usize| 2.0 * i as f32 / (N - 1) as f32 - 1.0;
    let mut data = Vec::with_capacity(N * N * N);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                data.push(Vec3::new(c(x), c(y), c(z)).length());
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::splat(-1.0), Vec3::ONE), [N, N, N]).unwrap();
    let point = |value, color, attenuation| ControlPoint {
        value,
        color,
        attenuation,
    };
    let (orange, blue) = (Rgb::new(1.0, 0.6, 0.2), Rgb::new(0.3, 0.6, 1.0));
    let tf = TransferFunction::new(vec![
        point(0.0, orange, 0.0),
        point(0.38, orange, 0.0),
        point(0.4, orange, 60.0),
        point(0.42, orange, 0.0),
        point(0.78, blue, 0.0),
        point(0.8, blue, 25.0),
        point(0.82, blue, 0.0),
        point(1.8, blue, 0.0),
    ])
    .unwrap();
    let mut material = VolumeMaterial::new(shading);
    material.set_preintegrated(preintegrated);
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N, N, N], data).unwrap()),
        tf,
        StepSize::Cells(cell_step),
        1.0,
    )
    .unwrap()
    .with_material(material)
}

fn scene(volume: Volume) -> Scene {
    let camera =
        Camera::perspective(Vec3::new(0.4, 0.9, 3.2), Vec3::ZERO, Vec3::Y, 36.0, 1.0).unwrap();
    Scene::builder(camera, 48, 48)
        .light(Light::Directional {
            direction: Vec3::new(-0.3, -0.5, -1.0).normalize(),
            color: Rgb::ONE,
        })
        .volume(volume)
        .build()
        .unwrap()
}

fn rmse(a: &Image, b: &Image) -> f32 {
    let mut sum = 0.0f64;
    for y in 0..a.height() {
        for x in 0..a.width() {
            let d = a.get(x, y) - b.get(x, y);
            sum += f64::from(d.dot(d));
        }
    }
    (sum / (3 * a.width() * a.height()) as f64).sqrt() as f32
}

/// At two cells per step, pre-integration is at least 3x closer (RMSE) to the picture at an
/// eighth of a cell than plain sampling at two cells, emission-only and Phong-lit.
#[test]
fn preintegration_keeps_thin_shells_at_coarse_steps() {
    for shading in [VolumeShading::Emission, VolumeShading::Phong] {
        let reference = render_image(&scene(shells(0.125, false, shading)), 2, Accel::ALL);
        let plain = render_image(&scene(shells(2.0, false, shading)), 2, Accel::ALL);
        let pre = render_image(&scene(shells(2.0, true, shading)), 2, Accel::ALL);
        let (e_plain, e_pre) = (rmse(&plain, &reference), rmse(&pre, &reference));
        eprintln!("{shading:?}: RMSE plain {e_plain:.4}, pre-integrated {e_pre:.4}");
        assert!(
            3.0 * e_pre <= e_plain,
            "{shading:?}: plain {e_plain}, pre-integrated {e_pre}"
        );
        // The reference shows the shells: not a blank picture.
        let centre = reference.get(24, 24);
        assert!(centre.max_element() > 0.2, "{shading:?}: centre {centre}");
    }
}

/// The packets and skipping of the fast path give the reference path's picture within 1/255,
/// and the same bytes with one thread or two.
#[test]
fn preintegrated_fast_path_matches_the_reference_path() {
    for shading in [VolumeShading::Emission, VolumeShading::PhongShadowed] {
        for step in [0.5, 2.0] {
            let s = scene(shells(step, true, shading));
            let fast = render_image(&s, 2, Accel::ALL);
            let reference = render_image(&s, 2, Accel::REFERENCE);
            let d = max_difference(&fast, &reference);
            assert!(d <= 1.0 / 255.0, "{shading:?} step {step}: {d}");
            assert_eq!(render_image(&s, 1, Accel::ALL), fast);
        }
    }
}

/// With equal values at both ends a segment is the plain sample: on a constant field the two
/// classifications give the same picture.
#[test]
fn a_constant_field_looks_the_same_preintegrated() {
    let constant = |preintegrated: bool| {
        let lattice = Lattice::new(Aabb::new(Vec3::splat(-1.0), Vec3::ONE), [4, 4, 4]).unwrap();
        let tf = TransferFunction::new(vec![ControlPoint {
            value: 0.5,
            color: Rgb::new(0.2, 0.8, 0.4),
            attenuation: 1.5,
        }])
        .unwrap();
        let mut material = VolumeMaterial::new(VolumeShading::Emission);
        material.set_preintegrated(preintegrated);
        let data = VoxelData::F32(Grid::new([4, 4, 4], vec![0.5; 64]).unwrap());
        Volume::new(lattice, data, tf, StepSize::Cells(0.5), 1.0)
            .unwrap()
            .with_material(material)
    };
    let plain = render_image(&scene(constant(false)), 1, Accel::ALL);
    let pre = render_image(&scene(constant(true)), 1, Accel::ALL);
    let d = max_difference(&plain, &pre);
    assert!(d < 1e-5, "{d}");
    assert!(pre.get(24, 24).max_element() > 0.3);
}

/// Shadow rays classify segments too: through the shells at two cells per step, the
/// pre-integrated transmittance is closer to the transmittance at an eighth of a cell than
/// plain sampling's, over a fan of rays, and the fast path agrees with the reference path.
#[test]
fn preintegrated_shadow_rays_keep_thin_shells() {
    let transmittances = |volume: Volume, accel: Accel| {
        let scene = scene(volume);
        (0..64)
            .map(|i| {
                let a = i as f32 / 64.0 * std::f32::consts::TAU;
                let origin = Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.0);
                let dir = Vec3::new(a.cos(), 0.3 * (3.0 * a).sin(), a.sin()).normalize();
                let ray = volray::math::Ray::new(origin, dir);
                let mut stats = volray::integrator::RayStats::default();
                let range = volray::math::Interval::new(0.0, 3.0);
                volray::integrator::transmittance(&scene, &ray, range, accel, &mut stats).x
            })
            .collect::<Vec<f32>>()
    };
    let shading = VolumeShading::Emission;
    let fine = transmittances(shells(0.125, false, shading), Accel::ALL);
    let plain = transmittances(shells(2.0, false, shading), Accel::ALL);
    let pre = transmittances(shells(2.0, true, shading), Accel::ALL);
    let pre_reference = transmittances(shells(2.0, true, shading), Accel::REFERENCE);
    let error = |t: &[f32]| {
        let sum: f32 = t.iter().zip(&fine).map(|(a, b)| (a - b) * (a - b)).sum();
        (sum / t.len() as f32).sqrt()
    };
    let (e_plain, e_pre) = (error(&plain), error(&pre));
    assert!(
        3.0 * e_pre <= e_plain,
        "plain {e_plain}, pre-integrated {e_pre}"
    );
    // The shells do block light: the fine transmittance is well below 1.
    assert!(fine.iter().all(|t| *t < 0.7), "{fine:?}");
    for (a, b) in pre.iter().zip(&pre_reference) {
        assert!((a - b).abs() <= 2e-3, "{a} vs {b}");
    }
}
