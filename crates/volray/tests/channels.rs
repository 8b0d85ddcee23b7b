//! The film's alpha and depth channels: closed forms on a constant slab and a sphere, the
//! alpha film composited over the background equal to the plain render, fast path against
//! reference path, thread-count determinism, path-traced coverage, and the OpenEXR, PNG and
//! PFM files that carry them.

mod common;
use common::{STEP, constant_volume, ortho_scene, repo, scratch, slab};
use volray::color::Rgb;
use volray::environment::Environment;
use volray::geometry::Shape;
use volray::image::{Channels, Image};
use volray::integrator::{Accel, DEPTH_OPACITY};
use volray::io::image_out::{read_exr, write_depth, write_image};
use volray::io::load_scene;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Integrator, Object, PathSettings, Scene};
use volray::volume::{
    Albedo, ControlPoint, Grid, Lattice, ScatterParams, StepSize, TransferFunction, Volume,
    VolumeMaterial, VolumeShading, VoxelData,
};

const BOTH: Channels = Channels {
    alpha: true,
    depth: true,
};

fn with_channels(mut scene: Scene, channels: Channels) -> Scene {
    scene.set_channels(channels);
    scene
}

fn render_with(scene: &Scene, threads: usize, accel: Accel) -> Image {
    render(scene, RenderOptions { threads, accel }, &|_, _| {})
        .unwrap()
        .0
}

#[test]
fn a_constant_slab_has_beer_lambert_alpha_and_the_half_opacity_depth() {
    // The camera looks down -z from its image plane at z = 10; the slab spans z in [1, 1 + L].
    for (mu, length) in [(0.5f32, 1.0f32), (2.0, 0.75), (4.0, 0.5)] {
        let v = constant_volume(slab(1.0, 1.0 + length), Rgb::new(0.2, 0.4, 0.8), mu);
        let scene = with_channels(
            ortho_scene(vec![v], vec![], vec![], Rgb::new(0.3, 0.6, 0.9), Rgb::ZERO),
            BOTH,
        );
        for accel in [Accel::REFERENCE, Accel::ALL] {
            let film = render_with(&scene, 1, accel);
            let alpha = film.alpha().unwrap();
            let depth = film.depth().unwrap();
            let want_alpha = 1.0 - (-mu * length).exp();
            let entry = 10.0 - (1.0 + length);
            // Transmittance exp(-mu * s) falls to 1 - 0.5 at s = ln 2 / mu past the entry.
            let half = -(1.0 - DEPTH_OPACITY).ln() / mu;
            let want_depth = if half < length {
                entry + half
            } else {
                f32::INFINITY
            };
            for i in 0..16 {
                assert!(
                    (alpha[i] - want_alpha).abs() < 2.0 * mu * STEP,
                    "mu {mu}, L {length}, {accel:?}: alpha {} vs {want_alpha}",
                    alpha[i]
                );
                // Premultiplied emission: colour c times the coverage, no background.
                let c = film.pixels()[i];
                let want = Rgb::new(0.2, 0.4, 0.8) * alpha[i];
                assert!((c - want).abs().max_element() < 1e-4, "{c} vs {want}");
                if want_depth.is_finite() {
                    assert!(
                        (depth[i] - want_depth).abs() <= 2.0 * STEP,
                        "mu {mu}, L {length}, {accel:?}: depth {} vs {want_depth}",
                        depth[i]
                    );
                } else {
                    assert_eq!(
                        depth[i],
                        f32::INFINITY,
                        "mu {mu}: the slab never reaches 0.5"
                    );
                }
            }
        }
    }
}

#[test]
fn a_surface_is_opaque_at_its_distance_and_empty_space_is_transparent_at_infinity() {
    // A sphere of radius 0.1 at the view's centre; the 4x4 view spans [-0.25, 0.25]^2, so the
    // four central pixels hit it and the corner pixels miss it.
    let ball = Object {
        shape: Shape::Sphere {
            center: Vec3::new(0.0, 0.0, 2.0),
            radius: 0.1,
        },
        material: 0,
    };
    let scene = with_channels(
        ortho_scene(vec![], vec![ball], vec![], Rgb::splat(0.7), Rgb::ONE),
        BOTH,
    );
    let film = render_with(&scene, 1, Accel::ALL);
    let (alpha, depth) = (film.alpha().unwrap(), film.depth().unwrap());
    for (x, y) in [(1, 1), (2, 1), (1, 2), (2, 2)] {
        let i = y * 4 + x;
        assert_eq!(alpha[i], 1.0);
        // Pixel centres at (+-0.0625, +-0.0625): the sphere's surface is sqrt(r^2 - d^2)
        // above its centre.
        let d2 = 2.0 * 0.0625f32 * 0.0625;
        let want = 10.0 - 2.0 - (0.01f32 - d2).sqrt();
        assert!((depth[i] - want).abs() < 1e-4, "{} vs {want}", depth[i]);
        assert!(film.pixels()[i].min_element() > 0.0);
    }
    for i in [0, 3, 12, 15] {
        assert_eq!((alpha[i], depth[i]), (0.0, f32::INFINITY));
        assert_eq!(film.pixels()[i], Rgb::ZERO, "the background is left out");
    }
}

/// Each pixel of `film` (with alpha) composited over `background`.
fn over(film: &Image, background: Rgb) -> Vec<Rgb> {
    let alpha = film.alpha().unwrap();
    film.pixels()
        .iter()
        .zip(alpha)
        .map(|(&c, &a)| {
            if a == 1.0 {
                c
            } else {
                c + background * (1.0 - a)
            }
        })
        .collect()
}

#[test]
fn the_alpha_film_over_the_background_is_the_plain_render_on_the_examples() {
    for name in ["head", "hydrogen", "spheres-in-volume", "eroded-cube"] {
        let mut scene = load_scene(&repo().join(format!("examples/{name}.toml")))
            .unwrap()
            .scene;
        scene.set_size(48, 40).unwrap();
        let plain = render_with(&scene, 2, Accel::ALL);
        let film = render_with(&with_channels(scene.clone(), BOTH), 2, Accel::ALL);
        assert_eq!(over(&film, scene.background()), plain.pixels(), "{name}");
        let alpha = film.alpha().unwrap();
        assert!(alpha.iter().all(|a| (0.0..=1.0).contains(a)), "{name}");
        assert!(alpha.iter().any(|&a| a > 0.5), "{name}: nothing covered");
        // 1 and 2 threads give the same channels.
        let one = render_with(&with_channels(scene.clone(), BOTH), 1, Accel::ALL);
        assert_eq!(one, film, "{name}");
        // The reference path finds the same depth within a few samples.
        let reference = render_with(&with_channels(scene.clone(), BOTH), 2, Accel::REFERENCE);
        let step = scene
            .volumes()
            .iter()
            .map(Volume::world_step)
            .fold(0.0, f32::max);
        let mut finite = 0;
        for (a, b) in film.depth().unwrap().iter().zip(reference.depth().unwrap()) {
            if a.is_finite() || b.is_finite() {
                finite += 1;
                assert!((a - b).abs() <= 4.0 * step, "{name}: depth {a} vs {b}");
            }
        }
        assert!(finite > 100, "{name}: only {finite} pixels have a depth");
    }
}

#[test]
fn path_traced_alpha_is_the_fraction_of_paths_that_meet_the_medium() {
    // A scattering cube of sigma_t = 2 and side 1 seen straight on, in a bright environment:
    // a path crosses it without collision with probability exp(-2), and then leaves the
    // scene at once.
    let sigma = 2.0f32;
    let lattice = Lattice::new(Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5)), [4, 4, 4]).unwrap();
    let data = VoxelData::F32(Grid::new([4, 4, 4], vec![1.0; 64]).unwrap());
    let tf = TransferFunction::new(vec![ControlPoint {
        value: 1.0,
        color: Rgb::ONE,
        attenuation: sigma,
    }])
    .unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Scatter);
    material
        .set_scatter(ScatterParams {
            albedo: Albedo::Constant(0.8),
            ..ScatterParams::default()
        })
        .unwrap();
    let cube = Volume::new(lattice, data, tf, StepSize::World(STEP), 1.0)
        .unwrap()
        .with_material(material);
    let camera = volray::camera::Camera::orthographic(
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::ZERO,
        Vec3::Y,
        2.0,
        1.0,
    )
    .unwrap();
    let settings = PathSettings {
        spp: 256,
        ..PathSettings::default()
    };
    let scene = Scene::builder(camera, 8, 8)
        .environment(Environment::Constant(Rgb::splat(2.0)))
        .volume(cube)
        .integrator(Integrator::PathTrace(settings))
        .channels(BOTH)
        .build()
        .unwrap();
    let film = render_with(&scene, 2, Accel::ALL);
    let alpha = film.alpha().unwrap();
    let depth = film.depth().unwrap();
    let want = 1.0 - (-sigma).exp();
    // The 8x8 view spans [-1, 1]^2: the central 4x4 pixels see the cube, the others miss it.
    let mut inside = Vec::new();
    for y in 0..8 {
        for x in 0..8 {
            let i = y * 8 + x;
            if (2..6).contains(&x) && (2..6).contains(&y) {
                inside.push(alpha[i]);
                let half = (2.0f32).ln() / sigma;
                assert!((depth[i] - (4.5 + half)).abs() < 2.0 * STEP, "{}", depth[i]);
            } else {
                assert_eq!((alpha[i], film.pixels()[i]), (0.0, Rgb::ZERO));
                assert_eq!(depth[i], f32::INFINITY);
            }
        }
    }
    // 16 pixels x 256 paths: a binomial mean with sd sqrt(p(1-p)/4096) ~ 0.005.
    let mean = inside.iter().sum::<f32>() / inside.len() as f32;
    assert!((mean - want).abs() < 0.025, "alpha {mean} vs {want}");
    assert_eq!(
        render_with(&scene, 1, Accel::ALL),
        film,
        "thread counts differ"
    );
}

#[test]
fn openexr_keeps_colour_alpha_and_depth_and_png_stores_straight_alpha() {
    let dir = scratch("channels");
    let mut scene = load_scene(&repo().join("examples/hydrogen.toml"))
        .unwrap()
        .scene;
    scene.set_size(24, 16).unwrap();
    let film = render_with(&with_channels(scene, BOTH), 2, Accel::ALL);

    let exr = dir.join("h.exr");
    write_image(&exr, &film, true).unwrap();
    assert_eq!(
        read_exr(&exr).unwrap(),
        film,
        "R, G, B, A and Z read back bit for bit"
    );
    let z = dir.join("h-depth.exr");
    write_depth(&z, &film).unwrap();
    let back = read_exr(&z).unwrap();
    assert_eq!(back.depth(), film.depth());
    assert!(back.alpha().is_none());

    let png_path = dir.join("h.png");
    write_image(&png_path, &film, false).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png_path).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut bytes = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut bytes).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    assert_eq!(bytes[..info.buffer_size()], film.to_rgba8(false)[..]);
    // Straight alpha: a covered pixel's colour is its premultiplied colour over its alpha.
    let alpha = film.alpha().unwrap();
    let i = (0..alpha.len())
        .max_by(|&a, &b| alpha[a].total_cmp(&alpha[b]))
        .unwrap();
    assert!(alpha[i] > 0.2, "hydrogen covers no pixel");
    let straight = film.pixels()[i] / alpha[i];
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    assert_eq!(
        bytes[4 * i..4 * i + 4],
        [q(straight.x), q(straight.y), q(straight.z), q(alpha[i])]
    );

    // PFM: a grey depth image, bottom row first; no alpha.
    let pfm = dir.join("h-depth.pfm");
    write_depth(&pfm, &film).unwrap();
    let text = std::fs::read(&pfm).unwrap();
    let header = b"Pf\n24 16\n-1.0\n";
    assert_eq!(&text[..header.len()], header);
    let first = f32::from_le_bytes(text[header.len()..header.len() + 4].try_into().unwrap());
    assert_eq!(first.to_bits(), film.depth().unwrap()[15 * 24].to_bits());
    let refused = write_image(&dir.join("h.pfm"), &film, false).unwrap_err();
    assert!(
        refused.to_string().contains("PFM stores no alpha"),
        "{refused}"
    );
    assert!(!dir.join("h.pfm").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_image_without_the_scenes_channels_is_refused() {
    let v = constant_volume(slab(1.0, 2.0), Rgb::ONE, 1.0);
    let scene = with_channels(
        ortho_scene(vec![v], vec![], vec![], Rgb::ZERO, Rgb::ZERO),
        BOTH,
    );
    let mut image = Image::new(4, 4);
    let err = volray::render::render_into(
        &scene,
        RenderOptions::default(),
        &mut volray::integrator::LightGridCache::new(),
        &mut image,
        &|_, _| {},
        &mut |_, _| Ok(()),
        &volray::render::Cancel::new(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("the image keeps"), "{err}");
}
