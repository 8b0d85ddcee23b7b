//! Sort-last rendering over ranks equals one process's render: the bricks of a k-d split,
//! each rendered on the global sample grid, composited by radix-k in visibility order, with
//! early termination kept exact, for 1, 2, 3, 4 and 8 ranks (threads of this process; the
//! same algorithm runs over MPI in the `volray` binary).

mod common;
use common::{max_difference, repo};
use volray::camera::Camera;
use volray::image::Image;
use volray::integrator::Accel;
use volray::io::colormap::read_colormap;
use volray::io::load_scene;
use volray::math::{Aabb, Vec3};
use volray::render::sort_last::{check_scene, render_local};
use volray::render::{RenderOptions, render};
use volray::scene::Scene;
use volray::volume::procedural::marschner_lobb_u8;
use volray::volume::{Lattice, StepSize, Volume, VolumeMaterial, VolumeShading};

const RANKS: [usize; 5] = [1, 2, 3, 4, 8];

fn options(accel: Accel) -> RenderOptions {
    RenderOptions { threads: 2, accel }
}

fn single(scene: &Scene, accel: Accel) -> Image {
    render(scene, options(accel), &|_, _| {}).unwrap().0
}

/// The sort-last image for each rank count is within `tolerance` of one process's, which is
/// not black.
/// Returns the pixels rendered again behind their front, over all rank counts.
fn assert_split_renders_match(name: &str, scene: &Scene, accel: Accel, tolerance: f32) -> u64 {
    let one = single(scene, accel);
    let brightest = one
        .pixels()
        .iter()
        .map(|p| p.max_element())
        .fold(0.0, f32::max);
    assert!(
        brightest > 0.1,
        "{name}: the image is nearly black ({brightest})"
    );
    let mut again = 0;
    for ranks in RANKS {
        let (split, reports) = render_local(scene, ranks, options(accel)).unwrap();
        assert_eq!(reports.len(), ranks);
        again += reports.iter().map(|r| r.pixels_again).sum::<u64>();
        let d = max_difference(&one, &split);
        assert!(d <= tolerance, "{name}, {ranks} ranks: differs by {d}");
        if ranks > 1 {
            assert!(
                reports.iter().all(|r| r.traffic.bytes_sent > 0),
                "{name}, {ranks} ranks: every rank sends its pieces"
            );
        }
    }
    again
}

/// The Marschner-Lobb volume (64^3 over the bench box) with the bench colormap and `shading`.
fn marschner_lobb(shading: VolumeShading, termination: f32, camera: Camera) -> Scene {
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::splat(255.0)), [64, 64, 64]).unwrap();
    let tf = read_colormap(&repo().join("bench/mlobb.colormap.txt")).unwrap();
    let mut material = VolumeMaterial::new(shading);
    material.set_termination(termination).unwrap();
    let volume = Volume::new(
        lattice,
        marschner_lobb_u8(64),
        tf,
        StepSize::Cells(0.5),
        1.0,
    )
    .unwrap()
    .with_material(material);
    // A headlight: a point light at the eye.
    Scene::builder(camera, 96, 80)
        .light(volray::light::Light::Point {
            position: camera.eye(),
            color: volray::color::Rgb::ONE,
        })
        .volume(volume)
        .build()
        .unwrap()
}

fn perspective() -> Camera {
    let eye = Vec3::new(767.435, 496.9666, 554.1233);
    Camera::perspective(eye, Vec3::splat(127.5), Vec3::Z, 30.0, 1.0).unwrap()
}

#[test]
fn marschner_lobb_shaded_split_equals_one_process() {
    for termination in [0.9922, 0.999] {
        let scene = marschner_lobb(VolumeShading::Phong, termination, perspective());
        let name = format!("phong, termination {termination}");
        let again = assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        // Rays terminate in this view, so some bricks had to stop where one process stops
        // (without that step the split image differs by 0.0047).
        assert!(again > 0, "{name}: no ray terminated");
    }
}

#[test]
fn marschner_lobb_reference_path_split_equals_one_process() {
    let scene = marschner_lobb(VolumeShading::Phong, 0.9922, perspective());
    assert_split_renders_match("reference path", &scene, Accel::REFERENCE, 1e-5);
}

#[test]
fn orthographic_views_along_the_cuts_split_exactly() {
    // Views along an axis put whole rows of rays parallel to the cut planes, and a view from
    // below reverses every cut's order.
    for eye in [
        Vec3::new(127.5, 127.5, -600.0),
        Vec3::new(900.0, 127.5, 127.5),
        Vec3::new(-500.0, -400.0, 700.0),
    ] {
        let up = if eye.x == 127.5 { Vec3::Y } else { Vec3::Z };
        let camera = Camera::orthographic(eye, Vec3::splat(127.5), up, 200.0, 1.0).unwrap();
        let scene = marschner_lobb(VolumeShading::Emission, 0.999, camera);
        assert_split_renders_match(
            &format!("orthographic from {eye}"),
            &scene,
            Accel::ALL,
            1e-5,
        );
    }
}

#[test]
fn shipped_emission_examples_split_equal_one_process() {
    for name in ["hydrogen.toml", "fireball.toml"] {
        let mut scene = load_scene(&repo().join("examples").join(name))
            .unwrap()
            .scene;
        // At this size a ray of the hydrogen view meets a cut where `t / step` and
        // `k * step` round apart, which once counted a sample in two bricks.
        scene.set_size(160, 160).unwrap();
        assert_split_renders_match(name, &scene, Accel::ALL, 1e-5);
    }
}

#[test]
fn scenes_beyond_one_composited_volume_are_refused_by_name() {
    let mut scene = load_scene(&repo().join("examples/head.toml"))
        .unwrap()
        .scene;
    let err = check_scene(&scene).unwrap_err().to_string();
    assert!(err.contains("surfaces"), "{err}");
    scene.set_spp(4).unwrap();
    let err = render_local(&scene, 2, options(Accel::ALL))
        .unwrap_err()
        .to_string();
    assert!(err.contains("not yet rendered split over ranks"), "{err}");
}

#[test]
fn cut_away_volumes_split_equal_one_process() {
    use volray::volume::{ClipPlane, ClipSphere, Crop, CropRegions};
    // A clip plane through the middle, a corner cropped away and a sphere carved out: their
    // faces cross the bricks' faces, and the cut surfaces are capped.
    let mut scene = marschner_lobb(VolumeShading::Phong, 0.9922, perspective());
    let material = scene.volumes_mut()[0].material_mut();
    let n = Vec3::new(1.0, 1.0, 0.3).normalize();
    material.set_clip(vec![ClipPlane::new(n, n.dot(Vec3::splat(140.0))).unwrap()]);
    let crop = Crop::new(
        Vec3::splat(-1.0),
        Vec3::new(180.0, 170.0, 200.0),
        CropRegions::Subvolume,
    );
    material.set_crop(Some(crop.unwrap()));
    material.set_clip_sphere(Some(
        ClipSphere::new(Vec3::new(90.0, 120.0, 200.0), 60.0).unwrap(),
    ));
    assert_split_renders_match("cut away", &scene, Accel::ALL, 1e-5);
}

#[test]
fn rays_lying_in_a_cut_plane_are_marched_once() {
    // An orthographic view along z whose middle column of rays lies exactly in the x cut of
    // two bricks: slab clipping alone keeps those rays in both.
    let probe = marschner_lobb(VolumeShading::Emission, 0.999, perspective());
    let lattice = *probe.volumes()[0].lattice();
    let split = volray::volume::KdSplit::new(lattice.dims(), 2).unwrap();
    let cut = split.bricks()[0].hi[0];
    assert_eq!(split.bricks()[1].lo[0], cut);
    let x = cut as f32 * lattice.cellsize().x;
    let eye = Vec3::new(x, 127.5, 700.0);
    let camera = Camera::orthographic(eye, Vec3::new(x, 127.5, 0.0), Vec3::Y, 150.0, 1.0).unwrap();
    let mut scene = marschner_lobb(VolumeShading::Emission, 0.999, camera);
    // An odd width puts the middle column's ray through the eye exactly; a thin medium keeps
    // the rays from terminating, which would hide a second march.
    scene.set_size(97, 41).unwrap();
    scene.volumes_mut()[0].set_density_scale(0.02).unwrap();
    assert_split_renders_match("rays in the cut plane", &scene, Accel::ALL, 1e-5);
}
