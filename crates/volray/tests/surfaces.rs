//! The ray tracer around the volumes: hard shadows, Lambert and Phong terms, mirror
//! reflection, cameras, against values worked out by hand.

use volray::camera::Camera;
use volray::color::Rgb;
use volray::geometry::Shape;
use volray::light::Light;
use volray::material::{Material, SurfaceModel};
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Object, Scene, SceneBuilder};

/// A floor z = 0 (material 0) seen straight down by a 9x9 orthographic camera covering
/// [-2, 2]^2, lit from above by `lights`, with extra `objects`.
fn floor_scene(lights: Vec<Light>, objects: Vec<Object>, materials: Vec<Material>) -> Scene {
    let mut all = vec![Object {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Z,
        },
        material: 0,
    }];
    all.extend(objects);
    floor_scene_builder(lights, materials)
        .objects(all)
        .build()
        .unwrap()
}

/// [`floor_scene`] without its objects (no floor either).
fn floor_scene_builder(lights: Vec<Light>, materials: Vec<Material>) -> SceneBuilder {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y, 4.0, 1.0).unwrap();
    Scene::builder(camera, 9, 9)
        .background(Rgb::new(0.0, 0.0, 1.0))
        .environment(volray::environment::Environment::Constant(Rgb::ZERO))
        .ambient(Rgb::splat(0.1))
        .lights(lights)
        .materials(materials)
        .max_depth(3)
}

fn pixels(scene: &Scene) -> volray::image::Image {
    render(
        scene,
        RenderOptions {
            threads: 1,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap()
    .0
}

#[test]
fn lambert_floor_and_hard_shadow_of_a_box() {
    let grey = Material::lambert(Rgb::splat(0.5));
    let sun = Light::Directional {
        direction: -Vec3::Z,
        color: Rgb::ONE,
    };
    // A small box hovering over the floor's centre, and a red material for it.
    let red = Material::lambert(Rgb::new(1.0, 0.0, 0.0));
    let blocker = Object {
        shape: Shape::Box(Aabb::new(
            Vec3::new(-0.3, -0.3, 1.0),
            Vec3::new(0.3, 0.3, 1.2),
        )),
        material: 1,
    };
    let image = pixels(&floor_scene(
        vec![sun],
        vec![blocker.clone()],
        vec![grey, red],
    ));
    // Lit floor: ambient 0.1 * 0.5 + 1 * 0.5 * cos 0.
    assert!(
        (image.get(0, 0) - Rgb::splat(0.55)).abs().max_element() < 1e-5,
        "{}",
        image.get(0, 0)
    );
    // The camera sees the box's top face in the centre (red, lit).
    assert!(
        (image.get(4, 4) - Rgb::new(1.1, 0.0, 0.0))
            .abs()
            .max_element()
            < 1e-5,
        "{}",
        image.get(4, 4)
    );
    // A tilted light moves the shadow off-centre: light travelling along (1, 0, -1), a floor
    // point x sees the light through the box (x - z in [-0.3, 0.3] for z in [1, 1.2]) when x is
    // in [0.7, 1.5].
    let tilted = Light::Directional {
        direction: Vec3::new(1.0, 0.0, -1.0).normalize(),
        color: Rgb::ONE,
    };
    let grey = Material::lambert(Rgb::splat(0.5));
    let red = Material::lambert(Rgb::new(1.0, 0.0, 0.0));
    let image = pixels(&floor_scene(vec![tilted], vec![blocker], vec![grey, red]));
    let shadow = image.get(6, 4); // pixel centre x = -2 + 6.5 * 4/9 = 0.89
    let lit = image.get(0, 4);
    assert!(
        (shadow - Rgb::splat(0.05)).abs().max_element() < 1e-5,
        "shadow {shadow}"
    );
    assert!(
        (lit - Rgb::splat(0.05 + 0.5 * std::f32::consts::FRAC_1_SQRT_2))
            .abs()
            .max_element()
            < 1e-5,
        "lit {lit}"
    );
}

#[test]
fn phong_highlight_and_mirror() {
    // A headlight-like point light at the eye above a Phong floor: at the centre the mirror
    // direction points at the viewer, so the highlight is the full specular colour.
    let phong = Material {
        diffuse: Rgb::splat(0.2),
        model: SurfaceModel::Phong {
            specular: Rgb::splat(0.5),
            shininess: 20.0,
        },
        reflect: 0.0,
    };
    let light = Light::Point {
        position: Vec3::new(0.0, 0.0, 10.0),
        color: Rgb::ONE,
    };
    let image = pixels(&floor_scene(vec![light], vec![], vec![phong]));
    let centre = image.get(4, 4);
    assert!(
        (centre - Rgb::splat(0.02 + 0.2 + 0.5)).abs().max_element() < 1e-4,
        "{centre}"
    );
    assert!(image.get(0, 0).x < centre.x);
    // A perfect mirror floor, no lights: it shows what is above it, the background.
    let mirror = Material {
        diffuse: Rgb::ZERO,
        model: SurfaceModel::Lambert,
        reflect: 1.0,
    };
    let image = pixels(&floor_scene(vec![], vec![], vec![mirror]));
    assert!(
        (image.get(4, 4) - Rgb::new(0.0, 0.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
}

#[test]
fn triangle_and_sphere_are_hit_where_expected() {
    let white = Material::lambert(Rgb::ONE);
    let tri = Object {
        shape: Shape::Triangle {
            a: Vec3::new(-2.0, -2.0, 1.0),
            b: Vec3::new(2.0, -2.0, 1.0),
            c: Vec3::new(-2.0, 2.0, 1.0),
        },
        material: 0,
    };
    let unlit = |object| {
        floor_scene_builder(vec![], vec![white])
            .ambient(Rgb::ONE)
            .object(object)
            .build()
            .unwrap()
    };
    let image = pixels(&unlit(tri));
    // Lower-left half (below the diagonal y = -x) is the triangle, upper-right the background.
    assert_eq!(image.get(1, 7), Rgb::ONE);
    assert_eq!(image.get(7, 1), Rgb::new(0.0, 0.0, 1.0));
    let sphere = Object {
        shape: Shape::Sphere {
            center: Vec3::new(0.0, 0.0, 1.0),
            radius: 0.5,
        },
        material: 0,
    };
    let image = pixels(&unlit(sphere));
    assert_eq!(image.get(4, 4), Rgb::ONE);
    assert_eq!(image.get(0, 4), Rgb::new(0.0, 0.0, 1.0));
}
