//! Caps on cut faces: over a clip plane, a crop face and the clip sphere each pixel is the cap
//! (opacity `mu(v) / mu_max` of the value at the cut, lit with the cut's normal) over what the
//! uncapped volume shows behind it; scene-file errors.

mod common;
use common::{render_image, repo};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::image::Image;
use volray::integrator::Accel;
use volray::light::Light;
use volray::math::{Aabb, Vec3};
use volray::scene::Scene;
use volray::volume::{
    ClipPlane, ClipSphere, ControlPoint, Crop, CropRegions, Grid, Lattice, PhongParams, StepSize,
    TransferFunction, Volume, VolumeMaterial, VolumeShading, VoxelData,
};

const N: usize = 17;

/// The unit cube holding `v = z`, white, attenuation `10 v` (so `mu(v) / mu_max = v`),
/// with `shading` (Lambert: no ambient, full diffuse) and `cut` applied to its material, seen
/// straight down over `[0.2, 0.8]^2` with a light along the view.
fn cube(shading: VolumeShading, cap: bool, cut: impl Fn(&mut VolumeMaterial)) -> Scene {
    let mut data = Vec::with_capacity(N * N * N);
    for k in 0..N {
        for _ in 0..N * N {
            data.push(k as f32 / (N - 1) as f32);
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N; 3]).unwrap();
    let point = |value: f32| ControlPoint {
        value,
        color: Rgb::ONE,
        attenuation: 10.0 * value,
    };
    let tf = TransferFunction::new(vec![point(0.0), point(1.0)]).unwrap();
    let mut material = VolumeMaterial::new(shading);
    material
        .set_phong(PhongParams {
            ambient: 0.0,
            diffuse: 1.0,
            specular: 0.0,
            shininess: 1.0,
        })
        .unwrap();
    cut(&mut material);
    material.set_cap(cap);
    let volume = Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N; 3], data).unwrap()),
        tf,
        StepSize::Cells(0.25),
        1.0,
    )
    .unwrap()
    .with_material(material);
    let camera = Camera::orthographic(
        Vec3::new(0.5, 0.5, 5.0),
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::Y,
        0.6,
        0.6,
    )
    .unwrap();
    Scene::builder(camera, 8, 8)
        .environment(Environment::Constant(Rgb::ZERO))
        .light(Light::Directional {
            direction: -Vec3::Z,
            color: Rgb::ONE,
        })
        .volume(volume)
        .build()
        .unwrap()
}

fn render_with(scene: &Scene, threads: usize) -> Image {
    render_image(scene, threads, Accel::ALL)
}

/// Checks every pixel: `capped = alpha * lit + (1 - alpha) * uncapped`.
fn assert_capped(what: &str, cut: impl Fn(&mut VolumeMaterial) + Copy, alpha: f32, lit: f32) {
    for shading in [VolumeShading::Emission, VolumeShading::Lambert] {
        let capped = render_with(&cube(shading, true, cut), 2);
        let plain = render_with(&cube(shading, false, cut), 2);
        let lit = if shading == VolumeShading::Emission {
            1.0
        } else {
            lit
        };
        for (c, p) in capped.pixels().iter().zip(plain.pixels()) {
            let expect = alpha * lit + (1.0 - alpha) * p.x;
            assert!(
                (c.x - expect).abs() < 1e-4,
                "{what} {shading:?}: {} vs {expect}",
                c.x
            );
        }
        assert_eq!(
            render_with(&cube(shading, true, cut), 1),
            capped,
            "{what}: threads"
        );
    }
}

#[test]
fn a_cap_lies_over_what_the_cut_volume_shows() {
    // A clip plane removing z > 0.5: the cap at v = 0.5, facing the light.
    let plane = |m: &mut VolumeMaterial| {
        m.set_clip(vec![ClipPlane::new(Vec3::Z, 0.5).unwrap()]);
    };
    assert_capped("clip plane", plane, 0.5, 1.0);
    // A crop box whose top face at z = 0.75 cuts: the cap at v = 0.75.
    let crop = |m: &mut VolumeMaterial| {
        let c = Crop::new(
            Vec3::splat(0.0),
            Vec3::new(1.0, 1.0, 0.75),
            CropRegions::Subvolume,
        );
        m.set_crop(Some(c.unwrap()));
    };
    assert_capped("crop face", crop, 0.75, 1.0);
    // A sphere whose bottom reaches down to z = 0.25 under the centre only: there the cap
    // is at v = 0.25, and its normal is the sphere's (vertical at the centre).
    let sphere = |m: &mut VolumeMaterial| {
        m.set_clip_sphere(Some(
            ClipSphere::new(Vec3::new(0.5, 0.5, 1.0), 0.75).unwrap(),
        ));
    };
    let capped = render_with(&cube(VolumeShading::Emission, true, sphere), 2);
    let plain = render_with(&cube(VolumeShading::Emission, false, sphere), 2);
    // Pixel (3, 3) is 0.0375 from the centre: the cut lies at z = 1 - sqrt(0.75^2 - r^2).
    let r = (2.0f32 * 0.0375 * 0.0375).sqrt();
    let v = 1.0 - (0.75f32 * 0.75 - r * r).sqrt();
    let (c, p) = (capped.pixels()[3 * 8 + 3].x, plain.pixels()[3 * 8 + 3].x);
    assert!(
        (c - (v + (1.0 - v) * p)).abs() < 1e-3,
        "sphere: {c} vs {}",
        v + (1.0 - v) * p
    );
}

#[test]
fn a_tilted_cut_is_lit_by_its_own_normal() {
    // The plane 0.6 x + 0.8 z = 0.7 removes the top right: under the centre it cuts at
    // z = (0.7 - 0.3) / 0.8 = 0.5, and a Lambert cap there gets n . l = 0.8.
    let tilted = |m: &mut VolumeMaterial| {
        m.set_clip(vec![ClipPlane::new(Vec3::new(0.6, 0.0, 0.8), 0.7).unwrap()]);
    };
    let capped = render_with(&cube(VolumeShading::Lambert, true, tilted), 2);
    let plain = render_with(&cube(VolumeShading::Lambert, false, tilted), 2);
    // The pixel whose ray runs down x = 0.5375 (column 4): z = (0.7 - 0.6 x) / 0.8.
    let x = 0.2 + 4.5 * 0.6 / 8.0;
    let v = (0.7 - 0.6 * x) / 0.8;
    let (c, p) = (capped.pixels()[3 * 8 + 4].x, plain.pixels()[3 * 8 + 4].x);
    let expect = v * 0.8 + (1.0 - v) * p;
    assert!((c - expect).abs() < 1e-3, "{c} vs {expect}");
}

#[test]
fn bad_caps_name_their_key() {
    let path = repo().join("examples/head.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    let no_clip = base.replace("clip = [[1.0, -1.0, 0.0, 0.0]]", "");
    for (text, message) in [
        (
            no_clip.replace("shininess = 24", "shininess = 24\ncap = true"),
            "nothing is cut away",
        ),
        (
            base.replace(
                "shininess = 24",
                "shininess = 24\ncap = true\nmode = \"mip\"",
            ),
            "ray-cast `composite`",
        ),
    ] {
        let err = volray::io::scene_from_text(&path, &text)
            .map(|_| ())
            .expect_err("accepted")
            .to_string();
        assert!(
            err.contains("volume[0].cap") && err.contains(message),
            "{err}"
        );
    }
    let good = base.replace("shininess = 24", "shininess = 24\ncap = true");
    let scene = volray::io::scene_from_text(&path, &good).unwrap().scene;
    assert!(scene.volumes()[0].material().cap());
}
