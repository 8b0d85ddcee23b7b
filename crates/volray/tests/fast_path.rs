//! Every optimization against the reference path: the same image within 1/255 per
//! channel, and empty-space skipping exact up to float rounding.

mod common;
use common::{max_difference, repo, scratch, shared_data};
use volray::image::Image;
use volray::integrator::Accel;
use volray::io::colormap::read_colormap;
use volray::io::load_scene;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::Scene;
use volray::volume::procedural::marschner_lobb_u8;
use volray::volume::{Lattice, StepSize, Volume};

fn render_with(scene: &Scene, accel: Accel) -> Image {
    render(scene, RenderOptions { threads: 2, accel }, &|_, _| {})
        .unwrap()
        .0
}

fn assert_fast_paths_match(name: &str, scene: &Scene) {
    let reference = render_with(scene, Accel::REFERENCE);
    let brightest = reference
        .pixels()
        .iter()
        .map(|p| p.max_element())
        .fold(0.0f32, f32::max);
    assert!(
        brightest > 0.1,
        "{name}: the reference image is nearly black ({brightest})"
    );
    let variants = [
        ("all", Accel::ALL),
        (
            "empty-space skipping only",
            Accel {
                empty_space_skipping: true,
                fast_sampling: false,
            },
        ),
        (
            "fast sampling only",
            Accel {
                empty_space_skipping: false,
                fast_sampling: true,
            },
        ),
    ];
    for (label, accel) in variants {
        let d = max_difference(&reference, &render_with(scene, accel));
        assert!(
            d <= 1.0 / 255.0,
            "{name}, {label}: differs from the reference by {d}"
        );
    }
    // Skipping only leaves out samples of zero opacity: on or off, the same image up to rounding.
    let skip_reference = max_difference(
        &reference,
        &render_with(
            scene,
            Accel {
                empty_space_skipping: true,
                fast_sampling: false,
            },
        ),
    );
    assert!(
        skip_reference <= 1e-5,
        "{name}: skipping changed the reference path by {skip_reference}"
    );
    let skip_fast = max_difference(
        &render_with(
            scene,
            Accel {
                empty_space_skipping: false,
                fast_sampling: true,
            },
        ),
        &render_with(scene, Accel::ALL),
    );
    assert!(
        skip_fast <= 1e-5,
        "{name}: skipping changed the fast path by {skip_fast}"
    );
}

fn small(mut scene: Scene, width: u32, height: u32) -> Scene {
    scene.set_size(width, height).unwrap();
    scene
}

#[test]
fn marschner_lobb_shaded_and_unshaded() {
    for file in ["mlobb.toml", "mlobb-unshaded.toml"] {
        // The bench scene's camera and transfer function on a 64^3 lattice in the same box.
        let text = std::fs::read_to_string(repo().join("bench").join(file)).unwrap();
        let text = text.replace("data/mlobb_256.nrrd", "unused.nrrd");
        let dir = scratch(file);
        volray::io::nrrd::write_nrrd(&dir.join("unused.nrrd"), &marschner_lobb_u8(8), Vec3::ONE)
            .unwrap();
        std::fs::copy(
            repo().join("bench/mlobb.colormap.txt"),
            dir.join("mlobb.colormap.txt"),
        )
        .unwrap();
        std::fs::write(dir.join("scene.toml"), text).unwrap();
        let mut scene = small(load_scene(&dir.join("scene.toml")).unwrap().scene, 96, 96);
        let template = scene.volumes().last().unwrap().clone();
        let lattice =
            Lattice::new(Aabb::new(Vec3::ZERO, Vec3::splat(255.0)), [64, 64, 64]).unwrap();
        let tf = read_colormap(&repo().join("bench/mlobb.colormap.txt")).unwrap();
        let v = Volume::new(
            lattice,
            marschner_lobb_u8(64),
            tf,
            StepSize::Cells(0.5),
            1.0,
        )
        .unwrap();
        *scene.volumes_mut().last_mut().unwrap() = v.with_material(template.material().clone());
        assert_fast_paths_match(file, &scene);
    }
}

#[test]
fn shipped_examples() {
    for name in [
        "head",
        "hydrogen",
        "spheres-in-volume",
        "eroded-cube",
        "fireball",
    ] {
        let scene = load_scene(&repo().join("examples").join(format!("{name}.toml")))
            .unwrap()
            .scene;
        assert_fast_paths_match(name, &small(scene, 80, 64));
    }
}

#[test]
#[ignore = "needs ../shared"]
fn full_ct_head() {
    shared_data();
    let scene = load_scene(&repo().join("examples/cthead.toml"))
        .unwrap()
        .scene;
    assert_fast_paths_match("cthead", &small(scene, 96, 96));
}

#[test]
fn changing_the_transfer_function_rebuilds_the_skip_mask() {
    let scene = load_scene(&repo().join("examples/head.toml"))
        .unwrap()
        .scene;
    let mut scene = small(scene, 64, 64);
    let bone = volray::volume::preset("ct-bone", (0.0, 4000.0)).unwrap();
    let before = scene.volumes()[0].active_fraction();
    scene.volumes_mut()[0].set_transfer(bone).unwrap();
    let after = scene.volumes()[0].active_fraction();
    assert!(
        after < before,
        "bone only should leave fewer active macrocells: {before} -> {after}"
    );
    assert_fast_paths_match("head with ct-bone", &scene);
}
