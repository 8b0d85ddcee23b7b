//! Attenuated shadows and self-shadowing: Beer-Lambert along shadow rays, coloured
//! absorption, floor shadows in a render, the light grid against exact shadow rays, and the
//! light-grid cache.

mod common;
use common::{constant_volume, ortho_scene, repo, shared_data, slab};
use volray::color::Rgb;
use volray::geometry::Shape;
use volray::image::Image;
use volray::integrator::{Accel, LightGridCache, RayStats, transmittance};
use volray::io::load_scene;
use volray::light::Light;
use volray::math::{Interval, Ray, Vec3};
use volray::render::{RenderOptions, RenderStats, render, render_cached};
use volray::scene::{Object, Scene};
use volray::volume::{ShadowMethod, Volume, VolumeMaterial, VolumeShading};

/// A 4x4 orthographic view straight down -z from z = 10, no ambient light.
fn scene(volumes: Vec<Volume>, objects: Vec<Object>, lights: Vec<Light>) -> Scene {
    ortho_scene(volumes, objects, lights, Rgb::ZERO, Rgb::ZERO)
}

#[test]
fn shadow_ray_through_a_constant_slab_is_beer_lambert() {
    for (mu, length) in [(0.5f32, 1.0f32), (2.0, 0.75), (4.0, 0.5)] {
        for absorption in [Rgb::ONE, Rgb::new(1.0, 0.5, 2.0)] {
            let mut v = constant_volume(slab(1.0, 1.0 + length), Rgb::ONE, mu);
            v.material_mut().set_absorption(absorption).unwrap();
            let s = scene(vec![v], vec![], vec![]);
            // From below the slab straight up through it, and at 30 degrees off the axis.
            for dir in [Vec3::Z, Vec3::new(0.5, 0.0, 0.75f32.sqrt())] {
                let ray = Ray::new(Vec3::new(-0.2, 0.1, 0.0), dir);
                let path = length / dir.z;
                for accel in [Accel::REFERENCE, Accel::ALL] {
                    let got = transmittance(
                        &s,
                        &ray,
                        Interval::POSITIVE,
                        accel,
                        &mut RayStats::default(),
                    );
                    let want = (-absorption * mu * path).exp();
                    assert!(
                        (got - want).abs().max_element() < 1e-3,
                        "mu {mu}, L {path}, absorption {absorption}, {accel:?}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

#[test]
fn an_opaque_surface_blocks_all_light() {
    let v = constant_volume(slab(1.0, 2.0), Rgb::ONE, 0.1);
    let plane = Object {
        shape: Shape::Plane {
            point: Vec3::new(0.0, 0.0, 3.0),
            normal: Vec3::Z,
        },
        material: 0,
    };
    let s = scene(vec![v], vec![plane], vec![]);
    let ray = Ray::new(Vec3::ZERO, Vec3::Z);
    let mut stats = RayStats::default();
    assert_eq!(
        transmittance(&s, &ray, Interval::POSITIVE, Accel::ALL, &mut stats),
        Rgb::ZERO
    );
    // Short of the plane, only the slab attenuates.
    let t = transmittance(&s, &ray, Interval::new(0.0, 2.5), Accel::ALL, &mut stats);
    assert!((t - Rgb::splat((-0.1f32).exp())).abs().max_element() < 1e-3);
}

#[test]
fn a_slab_casts_a_tinted_shadow_on_the_floor() {
    // A black absorbing slab over a lambert floor at z = 0, lit straight down by a directional
    // light: the floor receives E * T with T = exp(-a * mu * L) per channel, and the camera sees
    // it through the slab once more with the grey T_view = exp(-mu * L) of the compositing.
    let (mu, length) = (1.5f32, 0.5f32);
    let absorption = Rgb::new(0.25, 1.0, 2.0);
    let mut v = constant_volume(slab(1.0, 1.0 + length), Rgb::ZERO, mu);
    v.material_mut().set_absorption(absorption).unwrap();
    let floor = Object {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
        },
        material: 0,
    };
    let light = Light::Directional {
        direction: -Vec3::Z,
        color: Rgb::ONE,
    };
    let s = scene(vec![v], vec![floor], vec![light]);
    let (image, _) = render(&s, RenderOptions::default(), &|_, _| {}).unwrap();
    let shadow = (-absorption * mu * length).exp();
    let view = (-mu * length).exp();
    let want = Rgb::new(0.5, 0.6, 0.7) * shadow * view;
    let got = image.get(2, 2);
    assert!((got - want).abs().max_element() < 1e-3, "{got} vs {want}");
}

fn render_with(scene: &Scene, accel: Accel) -> (Image, RenderStats) {
    render(scene, RenderOptions { threads: 2, accel }, &|_, _| {}).unwrap()
}

fn mean_abs_diff(a: &Image, b: &Image) -> f32 {
    let sum: f32 = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| (*p - *q).abs().element_sum())
        .sum();
    sum / (3 * a.pixels().len()) as f32
}

/// Documented in docs/scene-format.md (`shadows`): the light grid at its default resolution
/// stays within this mean absolute difference (linear RGB) of exact shadow rays.
const GRID_TOLERANCE: f32 = 2.0 / 255.0;

/// Renders `scene` self-shadowed with exact shadow rays and with the light grid; checks the
/// two agree within the tolerance while shadows change the picture by much more. (The grid's
/// cost does not grow with the image; the speed-up at full size is measured by
/// `volray bench --shadows`.)
fn check_grid_against_exact(name: &str, mut scene: Scene) {
    scene.set_size(96, 96).unwrap();
    fn material(scene: &mut Scene) -> &mut VolumeMaterial {
        scene.volumes_mut()[0].material_mut()
    }
    material(&mut scene).set_shading(VolumeShading::Phong);
    let (unshadowed, _) = render_with(&scene, Accel::ALL);
    material(&mut scene).set_shading(VolumeShading::PhongShadowed);
    let (grid, grid_stats) = render_with(&scene, Accel::ALL);
    material(&mut scene)
        .set_shadows(ShadowMethod::Exact)
        .unwrap();
    let (exact, exact_stats) = render_with(&scene, Accel::ALL);
    let grid_error = mean_abs_diff(&grid, &exact);
    let shadow_effect = mean_abs_diff(&unshadowed, &exact);
    let (g, e) = (
        grid_stats.rays.shadow_samples,
        exact_stats.rays.shadow_samples,
    );
    eprintln!(
        "{name}: grid vs exact {:.2}/255, shadows change {:.2}/255; shadow samples at 96x96: grid {g}, exact {e}",
        grid_error * 255.0,
        shadow_effect * 255.0
    );
    assert!(
        grid_error < GRID_TOLERANCE,
        "{name}: grid error {grid_error}"
    );
    assert!(
        shadow_effect > 4.0 * grid_error,
        "{name}: self-shadowing changes too little ({shadow_effect}) to judge the grid"
    );
}

#[test]
fn light_grid_matches_exact_shadow_rays_on_the_shipped_head() {
    let scene = load_scene(&repo().join("examples/head.toml"))
        .unwrap()
        .scene;
    check_grid_against_exact("headsq", scene);
}

#[test]
#[ignore = "needs ../shared"]
fn light_grid_matches_exact_shadow_rays_on_the_ct_head() {
    shared_data();
    let scene = load_scene(&repo().join("examples/cthead.toml"))
        .unwrap()
        .scene;
    check_grid_against_exact("cthead", scene);
}

#[test]
fn light_grids_are_rebuilt_only_when_their_inputs_change() {
    let mut scene = load_scene(&repo().join("examples/head.toml"))
        .unwrap()
        .scene;
    scene.set_size(16, 16).unwrap();
    let options = RenderOptions::default();
    let mut cache = LightGridCache::new();
    let (first, _) = render_cached(&scene, options, &mut cache, &|_, _| {}).unwrap();
    assert_eq!(cache.builds(), 1);
    let (again, _) = render_cached(&scene, options, &mut cache, &|_, _| {}).unwrap();
    assert_eq!(cache.builds(), 1, "an unchanged scene reuses its grid");
    assert_eq!(first.pixels(), again.pixels());
    // Moving the light rebuilds it.
    if let Light::Point { position, .. } = &mut scene.lights_mut()[0] {
        *position += Vec3::new(0.0, 0.0, 1.0);
    }
    render_cached(&scene, options, &mut cache, &|_, _| {}).unwrap();
    assert_eq!(cache.builds(), 2);
    // So does a new transfer function.
    let bone = volray::volume::preset("ct-bone", (0.0, 4000.0)).unwrap();
    scene.volumes_mut()[0].set_transfer(bone).unwrap();
    render_cached(&scene, options, &mut cache, &|_, _| {}).unwrap();
    assert_eq!(cache.builds(), 3);
}
