//! The see-through volume material in code-built scenes: clip planes, opaque surfaces inside a
//! volume box, and two volumes composited in order, against closed forms.

mod common;
use common::{constant_volume, ortho_scene, slab};
use volray::color::Rgb;
use volray::geometry::Shape;
use volray::math::Vec3;
use volray::render::{RenderOptions, render};
use volray::scene::{Object, Scene};
use volray::volume::{ClipPlane, Volume};

const BACKGROUND: Rgb = Rgb::new(0.1, 0.2, 0.9);

/// A 4x4 orthographic view straight down -z from z = 10, lit by ambient light 1 only.
fn scene(volumes: Vec<Volume>, objects: Vec<Object>) -> Scene {
    ortho_scene(volumes, objects, vec![], BACKGROUND, Rgb::ONE)
}

fn centre_pixel(s: &Scene) -> Rgb {
    let (image, _) = render(
        s,
        RenderOptions {
            threads: 1,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap();
    image.get(2, 2)
}

fn close(a: Rgb, b: Rgb) -> bool {
    (a - b).abs().max_element() < 1e-3
}

#[test]
fn clip_plane_cuts_the_path() {
    let c = Rgb::new(1.0, 0.5, 0.25);
    let mut v = constant_volume(slab(0.0, 1.0), c, 2.0);
    // Keep z <= 0.25: the path shrinks from 1 to 0.25.
    v.material_mut()
        .set_clip(vec![ClipPlane::new(Vec3::Z, 0.25).unwrap()]);
    let t = (-2.0f32 * 0.25).exp();
    let got = centre_pixel(&scene(vec![v], vec![]));
    assert!(close(got, c * (1.0 - t) + BACKGROUND * t), "{got}");
    // A plane that keeps nothing leaves only the background.
    let mut v = constant_volume(slab(0.0, 1.0), c, 2.0);
    v.material_mut()
        .set_clip(vec![ClipPlane::new(-Vec3::Z, -2.0).unwrap()]);
    assert!(close(centre_pixel(&scene(vec![v], vec![])), BACKGROUND));
}

#[test]
fn opaque_surface_inside_the_box_ends_the_march() {
    let c = Rgb::new(0.9, 0.1, 0.1);
    let v = constant_volume(slab(0.0, 1.0), c, 1.5);
    // A plane at z = 0.6 inside the box: 0.4 units of volume in front of it. Lit by ambient 1
    // only, it shows its diffuse colour.
    let floor = Object {
        shape: Shape::Plane {
            point: Vec3::new(0.0, 0.0, 0.6),
            normal: Vec3::Z,
        },
        material: 0,
    };
    let t = (-1.5f32 * 0.4).exp();
    let expected = c * (1.0 - t) + Rgb::new(0.5, 0.6, 0.7) * t;
    let got = centre_pixel(&scene(vec![v], vec![floor]));
    assert!(close(got, expected), "{got} vs {expected}");
}

#[test]
fn two_volumes_composite_front_to_back() {
    let (c1, c2) = (Rgb::new(1.0, 0.0, 0.0), Rgb::new(0.0, 1.0, 0.0));
    let front = constant_volume(slab(2.0, 3.0), c1, 1.0);
    let back = constant_volume(slab(0.0, 1.0), c2, 2.0);
    let (t1, t2) = ((-1.0f32).exp(), (-2.0f32).exp());
    let expected = c1 * (1.0 - t1) + t1 * (c2 * (1.0 - t2) + t2 * BACKGROUND);
    // Scene order must not matter: the ray sorts volumes by entry.
    for volumes in [vec![front.clone(), back.clone()], vec![back, front]] {
        let got = centre_pixel(&scene(volumes, vec![]));
        assert!(close(got, expected), "{got} vs {expected}");
    }
}

#[test]
fn early_termination_stops_at_the_threshold() {
    let v = constant_volume(slab(0.0, 1.0), Rgb::ONE, 50.0);
    let (_, stats) = render(
        &scene(vec![v.clone()], vec![]),
        RenderOptions {
            threads: 1,
            ..RenderOptions::default()
        },
        &|_, _| {},
    )
    .unwrap();
    // Opacity 0.999 is reached after -ln(0.001)/50 = 0.138 units, about 142 of 1024 samples.
    let per_pixel = stats.rays.volume_samples as f32 / 16.0;
    assert!(
        (140.0..=146.0).contains(&per_pixel),
        "{per_pixel} samples per pixel"
    );
    let got = centre_pixel(&scene(vec![v], vec![]));
    assert!((got - Rgb::ONE).abs().max_element() < 2e-3, "{got}");
}
