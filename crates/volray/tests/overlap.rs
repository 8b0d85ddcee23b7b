//! Overlapping volumes: where boxes overlap, extinctions add and colours mix weighted by
//! extinction, for camera rays, shadows, the depth channel and the path tracer.

mod common;

use common::{constant_volume, max_difference, ortho_scene, render_image, slab};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::geometry::Shape;
use volray::image::Image;
use volray::integrator::Accel;
use volray::light::Light;
use volray::material::Material;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Integrator, Object, PathSettings, Scene};
use volray::volume::{
    ControlPoint, Crop, CropRegions, Grid, Lattice, ScatterParams, StepSize, TransferFunction,
    Volume, VolumeMaterial, VolumeMode, VolumeShading, VoxelData,
};

const N: usize = 24;

/// A soft ball (value 1 at the centre falling to 0 at radius 0.9) in `[-1, 1]^3`, through a
/// ramp of rising attenuation and changing colour, with `shading` and `density`.
fn ball(shading: VolumeShading, density: f32) -> Volume {
    let mut data = Vec::with_capacity(N * N * N);
    for z in 0..N {
        for y in 0..N {
            for x in 0..N {
                let c = |i: usize| 2.0 * i as f32 / (N - 1) as f32 - 1.0;
                let r = Vec3::new(c(x), c(y), c(z)).length();
                data.push((1.0 - r / 0.9).max(0.0));
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::splat(-1.0), Vec3::ONE), [N, N, N]).unwrap();
    let point = |value, color, attenuation| ControlPoint {
        value,
        color,
        attenuation,
    };
    let tf = TransferFunction::new(vec![
        point(0.0, Rgb::new(0.2, 0.3, 1.0), 0.0),
        point(0.3, Rgb::new(1.0, 0.5, 0.2), 1.0),
        point(0.6, Rgb::new(1.0, 1.0, 0.8), 4.0),
        point(1.0, Rgb::ONE, 8.0),
    ])
    .unwrap();
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N, N, N], data).unwrap()),
        tf,
        StepSize::Cells(0.5),
        density,
    )
    .unwrap()
    .with_material(VolumeMaterial::new(shading))
}

/// The balls under a light from above-left, over a floor, seen by a 24x24 perspective camera.
fn lit_scene(volumes: Vec<Volume>) -> Scene {
    let camera =
        Camera::perspective(Vec3::new(0.5, 1.0, 4.0), Vec3::ZERO, Vec3::Y, 40.0, 1.0).unwrap();
    Scene::builder(camera, 24, 24)
        .background(Rgb::new(0.1, 0.1, 0.2))
        .light(Light::Directional {
            direction: Vec3::new(-0.4, -1.0, -0.3).normalize(),
            color: Rgb::ONE,
        })
        .material(Material::lambert(Rgb::new(0.6, 0.6, 0.6)))
        .object(Object {
            shape: Shape::Plane {
                point: Vec3::new(0.0, -1.0, 0.0),
                normal: Vec3::Y,
            },
            material: 0,
        })
        .volumes(volumes)
        .build()
        .unwrap()
}

fn mean(image: &Image) -> Rgb {
    let mut sum = Rgb::ZERO;
    for y in 0..image.height() {
        for x in 0..image.width() {
            sum += image.get(x, y);
        }
    }
    sum / (image.width() * image.height()) as f32
}

/// Two copies of a lit, self-shadowed volume at half the density render as one copy at full
/// density: camera rays, shadows on the volume itself and on the floor. The full copy is
/// rendered by the reference path, the pair blends with the reference kernels.
#[test]
fn two_half_density_copies_equal_one_full_copy() {
    for shading in [VolumeShading::Emission, VolumeShading::PhongShadowed] {
        let one = lit_scene(vec![ball(shading, 1.0)]);
        let two = lit_scene(vec![ball(shading, 0.5), ball(shading, 0.5)]);
        let want = render_image(&one, 2, Accel::REFERENCE);
        let got = render_image(&two, 2, Accel::ALL);
        let d = max_difference(&want, &got);
        assert!(d < 1.0 / 255.0, "{shading:?}: differs by {d}");
        // Not a blank picture: the ball covers the middle.
        let centre = got.get(12, 12);
        assert!(
            (centre - Rgb::new(0.1, 0.1, 0.2)).abs().max_element() > 0.1,
            "{shading:?}: centre {centre}"
        );
    }
}

/// Along the axis, slabs overlapping in the middle third composite as the closed form: each
/// slab alone, then the mixture with `sigma = mu1 + mu2` and colour `(mu1 c1 + mu2 c2) / sigma`.
#[test]
fn overlapping_slabs_match_the_closed_form() {
    let (c1, mu1) = (Rgb::new(1.0, 0.2, 0.1), 1.0);
    let (c2, mu2) = (Rgb::new(0.1, 0.4, 1.0), 2.0);
    // The camera looks down -z: it meets the upper slab (2) first.
    let a = constant_volume(slab(0.0, 1.0), c1, mu1);
    let b = constant_volume(slab(0.5, 1.5), c2, mu2);
    let scene = ortho_scene(vec![a, b], vec![], vec![], Rgb::ZERO, Rgb::ONE);
    let half = 0.5f32;
    let mut want = c2 * (1.0 - (-mu2 * half).exp());
    let mut t = (-mu2 * half).exp();
    let sigma = mu1 + mu2;
    let mix = (c1 * mu1 + c2 * mu2) / sigma;
    want += mix * (t * (1.0 - (-sigma * half).exp()));
    t *= (-sigma * half).exp();
    want += c1 * (t * (1.0 - (-mu1 * half).exp()));
    for accel in [Accel::ALL, Accel::REFERENCE] {
        let got = render_image(&scene, 1, accel).get(2, 2);
        assert!(
            (got - want).abs().max_element() < 2e-3,
            "{accel:?}: {got} vs {want}"
        );
    }
}

/// A member's crop removes its samples inside an overlap: cropping the upper slab to its part
/// above the lower one gives the two slabs side by side.
#[test]
fn a_crop_removes_a_member_from_the_overlap() {
    let a = || constant_volume(slab(0.0, 1.0), Rgb::new(1.0, 0.2, 0.1), 1.0);
    let mut b = constant_volume(slab(0.5, 1.5), Rgb::new(0.1, 0.4, 1.0), 2.0);
    let crop = Crop::new(
        Vec3::new(-2.0, -2.0, 1.0),
        Vec3::new(2.0, 2.0, 2.0),
        CropRegions::Subvolume,
    )
    .unwrap();
    b.material_mut().set_crop(Some(crop));
    let side_by_side = constant_volume(slab(1.0, 1.5), Rgb::new(0.1, 0.4, 1.0), 2.0);
    let cropped = ortho_scene(vec![a(), b], vec![], vec![], Rgb::ZERO, Rgb::ONE);
    let apart = ortho_scene(vec![a(), side_by_side], vec![], vec![], Rgb::ZERO, Rgb::ONE);
    let got = render_image(&cropped, 1, Accel::ALL).get(2, 2);
    let want = render_image(&apart, 1, Accel::ALL).get(2, 2);
    assert!((got - want).abs().max_element() < 2e-3, "{got} vs {want}");
    assert!(want.max_element() > 0.3, "{want}");
}

/// The same bytes with one thread and two, ray cast and path traced.
#[test]
fn overlaps_render_the_same_with_any_thread_count() {
    let cast = lit_scene(vec![
        ball(VolumeShading::PhongShadowed, 0.5),
        ball(VolumeShading::Phong, 0.5),
    ]);
    let traced = traced_scene(vec![scattering_ball(0.5), scattering_ball(0.5)], 4);
    for scene in [cast, traced] {
        let one = render_image(&scene, 1, Accel::ALL);
        let two = render_image(&scene, 2, Accel::ALL);
        assert_eq!(one, two);
    }
}

/// The depth channel sees the summed extinction: the pair reaches half opacity where the full
/// copy does.
#[test]
fn depth_of_an_overlap_is_the_full_copy_depth() {
    let depth = |volumes: Vec<Volume>| {
        let scene = lit_scene(volumes);
        let ray = scene.camera().with_aspect(1.0).ray(0.0, 0.0);
        let mut stats = volray::integrator::RayStats::default();
        volray::integrator::first_depth(
            &scene,
            &ray,
            volray::math::Interval::POSITIVE,
            Accel::REFERENCE,
            &mut stats,
        )
    };
    let one = depth(vec![ball(VolumeShading::Emission, 1.0)]);
    let two = depth(vec![
        ball(VolumeShading::Emission, 0.5),
        ball(VolumeShading::Emission, 0.5),
    ]);
    assert!(one.is_finite(), "{one}");
    // Within one sample (half a cell).
    assert!(
        (one - two).abs() <= 2.0 / (N - 1) as f32 * 0.5 + 1e-4,
        "{one} vs {two}"
    );
}

fn scattering_ball(density: f32) -> Volume {
    let mut v = ball(VolumeShading::Scatter, density);
    v.material_mut()
        .set_scatter(ScatterParams {
            albedo: volray::volume::Albedo::Constant(0.8),
            ..ScatterParams::default()
        })
        .unwrap();
    v
}

fn traced_scene(volumes: Vec<Volume>, spp: u32) -> Scene {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 4.0), Vec3::ZERO, Vec3::Y, 2.0, 1.0).unwrap();
    Scene::builder(camera, 8, 8)
        .ambient(Rgb::ZERO)
        .light(Light::Directional {
            direction: Vec3::new(-0.3, -1.0, -0.5).normalize(),
            color: Rgb::ONE,
        })
        .environment(Environment::Constant(Rgb::ZERO))
        .volumes(volumes)
        .max_depth(0)
        .integrator(Integrator::PathTrace(PathSettings {
            spp,
            seed: 5,
            ..PathSettings::default()
        }))
        .build()
        .unwrap()
}

/// The path tracer sees the mixture: two half-density scattering copies give the radiance of
/// one full copy (the means of 8x8 pixels at 512 paths each agree within the noise), and
/// both differ clearly from one half-density copy.
#[test]
fn path_traced_overlap_equals_the_full_density_medium() {
    let image = |volumes| {
        let scene = traced_scene(volumes, 512);
        render(&scene, RenderOptions::default(), &|_, _| {})
            .unwrap()
            .0
    };
    let one = mean(&image(vec![scattering_ball(1.0)]));
    let two = mean(&image(vec![scattering_ball(0.5), scattering_ball(0.5)]));
    let half = mean(&image(vec![scattering_ball(0.5)]));
    let rel = ((one - two).abs() / one).max_element();
    assert!(rel < 0.02, "{one} vs {two}");
    let apart = ((one - half).abs() / one).max_element();
    assert!(apart > 0.1, "{one} vs half {half}");
}

/// Only composite volumes blend: an overlapping MIP volume is refused, naming both volumes.
#[test]
fn overlapping_projections_are_refused() {
    let a = ball(VolumeShading::Emission, 1.0);
    let mut b = ball(VolumeShading::Emission, 1.0);
    b.material_mut().set_mode(VolumeMode::Mip);
    let camera = *lit_scene(vec![]).camera();
    let err = Scene::builder(camera, 4, 4)
        .volumes([a, b])
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("volume 1 overlaps volume 0") && err.contains("mip"),
        "{err}"
    );
}
