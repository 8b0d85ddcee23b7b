//! Oriented volumes: a lattice placed by an affine map (spacing, origin, rotation) renders as
//! the same lattice axis-aligned seen from the correspondingly turned camera and lights, and a
//! quarter turn equals the axis-aligned lattice with its data permuted.

mod common;
use common::{repo, scratch};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::image::Image;
use volray::integrator::{Accel, RayStats, ratio_track};
use volray::io::colormap::read_colormap;
use volray::light::Light;
use volray::math::{Aabb, Interval, Mat3, Ray, Rng, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{MajorantKind, Scene};
use volray::volume::procedural::marschner_lobb_u8;
use volray::volume::{
    Grid, Lattice, ShadowMethod, StepSize, Transform, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

const N: usize = 33;

/// A lopsided rotation (no axis of it is a world axis).
fn turn() -> Mat3 {
    Mat3::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.9)
}

/// The Marschner-Lobb field on `lattice`, lit with `shading`, sampled every 1/100.
fn volume(lattice: Lattice, data: VoxelData, shading: VolumeShading) -> Volume {
    let tf = read_colormap(&repo().join("bench/mlobb.colormap.txt")).unwrap();
    let mut material = VolumeMaterial::new(shading);
    material.set_shadows(ShadowMethod::Exact).unwrap();
    Volume::new(lattice, data, tf, StepSize::World(0.01), 1.0)
        .unwrap()
        .with_material(material)
}

/// `volume` seen from `eye` with a point and a directional light, everything mapped by `r`.
fn scene(volume: Volume, r: Mat3) -> Scene {
    let eye = r * Vec3::new(0.4, -3.0, 1.2);
    let camera = Camera::perspective(eye, Vec3::ZERO, r * Vec3::Z, 40.0, 1.0).unwrap();
    Scene::builder(camera, 48, 48)
        .light(Light::Point {
            position: r * Vec3::new(2.0, -2.0, 3.0),
            color: Rgb::splat(0.8),
        })
        .light(Light::Directional {
            direction: r * Vec3::new(-0.3, 1.0, -0.5).normalize(),
            color: Rgb::splat(0.5),
        })
        .volume(volume)
        .build()
        .unwrap()
}

fn render_with(scene: &Scene, accel: Accel) -> Image {
    render(scene, RenderOptions { threads: 2, accel }, &|_, _| {})
        .unwrap()
        .0
}

/// Largest per-channel difference of two images, and the brightest channel of the first.
fn compare(a: &Image, b: &Image) -> (f32, f32) {
    let diff = a
        .pixels()
        .iter()
        .zip(b.pixels())
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max);
    let brightest = a
        .pixels()
        .iter()
        .map(|p| p.max_element())
        .fold(0.0, f32::max);
    (diff, brightest)
}

fn cube() -> Lattice {
    Lattice::new(Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)), [N; 3]).unwrap()
}

/// [`cube`] turned by [`turn`] about the origin.
fn turned_cube() -> Lattice {
    let turned = cube().transformed(&Transform {
        rotate: turn(),
        ..Transform::default()
    });
    turned.unwrap()
}

#[test]
fn turning_the_volume_camera_and_lights_together_leaves_the_image_unchanged() {
    let (r, turned) = (turn(), turned_cube());
    assert!(!turned.is_axis_aligned());
    for shading in [
        VolumeShading::Emission,
        VolumeShading::Phong,
        VolumeShading::PhongShadowed,
    ] {
        let data = marschner_lobb_u8(N);
        let upright = scene(volume(cube(), data.clone(), shading), Mat3::IDENTITY);
        let oriented = scene(volume(turned, data, shading), r);
        for accel in [Accel::ALL, Accel::REFERENCE] {
            let (diff, brightest) = compare(
                &render_with(&upright, accel),
                &render_with(&oriented, accel),
            );
            assert!(brightest > 0.1, "{shading:?}: nearly black ({brightest})");
            // Positions along each ray agree to float rounding; a sample on the edge of a
            // transfer-function step may fall either side of it.
            assert!(
                diff <= 2.0 / 255.0,
                "{shading:?}, {accel:?}: differs by {diff}"
            );
        }
    }
}

#[test]
fn a_quarter_turn_is_the_axis_aligned_lattice_with_permuted_data() {
    // Turned a quarter about z: index i runs along world +y, index j along world -x.
    let s = 2.0 / (N - 1) as f32;
    let origin = Vec3::new(1.0, -1.0, -1.0);
    let axes = [Vec3::Y * s, -Vec3::X * s, Vec3::Z * s];
    let turned = Lattice::from_axes([N; 3], origin, axes).unwrap();
    let VoxelData::U8(grid) = marschner_lobb_u8(N) else {
        unreachable!("the Marschner-Lobb field is u8")
    };
    // The axis-aligned point (a, b, k) is the turned point (i, j) = (b, N - 1 - a).
    let mut permuted = vec![0u8; N * N * N];
    for k in 0..N {
        for b in 0..N {
            for a in 0..N {
                permuted[a + N * (b + N * k)] = grid.data()[b + N * (N - 1 - a + N * k)];
            }
        }
    }
    let permuted = VoxelData::U8(Grid::new([N; 3], permuted).unwrap());
    let data = VoxelData::U8(grid);
    for shading in [VolumeShading::Emission, VolumeShading::Phong] {
        let upright = scene(volume(cube(), permuted.clone(), shading), Mat3::IDENTITY);
        let oriented = scene(volume(turned, data.clone(), shading), Mat3::IDENTITY);
        let (diff, brightest) = compare(
            &render_with(&upright, Accel::ALL),
            &render_with(&oriented, Accel::ALL),
        );
        assert!(brightest > 0.1, "{shading:?}: nearly black ({brightest})");
        assert!(diff <= 2.0 / 255.0, "{shading:?}: differs by {diff}");
    }
}

#[test]
fn ratio_tracking_through_a_turned_medium_matches_the_upright_one() {
    let (r, turned) = (turn(), turned_cube());
    let data = marschner_lobb_u8(N);
    let upright = volume(cube(), data.clone(), VolumeShading::Scatter);
    let oriented = volume(turned, data, VolumeShading::Scatter);
    let mut attenuated = 0;
    for i in 0..64 {
        let f = i as f32;
        let origin = Vec3::new((f * 0.37).fract(), (f * 0.61).fract(), -3.0);
        let ray = Ray::new(origin, Vec3::new(0.1, -0.2, 1.0));
        let turned_ray = Ray::new(r * ray.origin, r * ray.dir);
        let estimate = |v: &Volume, ray: &Ray| {
            let segment = v.ray_interval(ray, Interval::POSITIVE);
            let mut rng = Rng::new(i as u64, 7);
            let mut stats = RayStats::default();
            (0..16)
                .map(|_| ratio_track(v, ray, segment, MajorantKind::Local, &mut rng, &mut stats))
                .sum::<f32>()
                / 16.0
        };
        let (a, b) = (estimate(&upright, &ray), estimate(&oriented, &turned_ray));
        assert!((a - b).abs() <= 1e-3, "ray {i}: {a} upright, {b} turned");
        attenuated += usize::from(a < 0.95);
    }
    assert!(attenuated > 16, "only {attenuated} rays were attenuated");
}

/// A scene file in a fresh folder with `files` beside it, loaded.
fn load(name: &str, scene: &str, files: &[(&str, &[u8])]) -> volray::Result<Scene> {
    let dir = scratch(name);
    for (file, bytes) in files {
        std::fs::write(dir.join(file), bytes).unwrap();
    }
    std::fs::write(dir.join("scene.toml"), scene).unwrap();
    volray::io::load_scene(&dir.join("scene.toml")).map(|l| l.scene)
}

const VIEW: &str = "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"perspective\"\neye = [0.0, -40.0, 0.0]\nlookat = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\n";

#[test]
fn scene_files_place_volumes_where_the_file_says_then_transform_them() {
    // An LPS header: origin (10, -20, 5), index i along -y (LPS) by 0.5, j along +x by 2.
    let mut nrrd = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 3 3 3\nencoding: raw\nspace: left-posterior-superior\nspace origin: (10,-20,5)\nspace directions: (0,-0.5,0) (2,0,0) (0,0,3)\n\n".to_vec();
    nrrd.extend(0u8..27);
    let volume = "[[volume]]\ndata = \"v.nrrd\"\ncolormap = \"grey\"\nplacement = \"file\"\n";
    let scene = load("file", &format!("{VIEW}{volume}"), &[("v.nrrd", &nrrd)]).unwrap();
    let lattice = scene.volumes()[0].lattice();
    // In RAS: x and y negated.
    assert!((lattice.origin() - Vec3::new(-10.0, 20.0, 5.0)).length() < 1e-5);
    let axes = lattice.axes();
    for (a, e) in axes.iter().zip([
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::new(-2.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 3.0),
    ]) {
        assert!((*a - e).length() < 1e-5, "{a} != {e}");
    }
    // Then moved: turned a quarter about z and lifted.
    let moved = format!(
        "{VIEW}{volume}transform = {{ rotate = {{ axis = [0.0, 0.0, 1.0], degrees = 90 }}, translate = [0.0, 0.0, 1.0] }}\n"
    );
    let scene = load("moved", &moved, &[("v.nrrd", &nrrd)]).unwrap();
    let lattice = scene.volumes()[0].lattice();
    assert!((lattice.origin() - Vec3::new(-20.0, -10.0, 6.0)).length() < 1e-4);
    assert!((lattice.axes()[1] - Vec3::new(0.0, -2.0, 0.0)).length() < 1e-5);
}

/// A MetaImage file of the Marschner-Lobb field whose lattice axes point along `r`'s columns
/// (in volray's RAS+ frame; the file holds them in ITK's LPS) about a centred origin.
fn metaimage_of_turned_cube(name: &str, r: Mat3) -> std::path::PathBuf {
    let lps = |v: Vec3| Vec3::new(-v.x, -v.y, v.z);
    let spacing = 2.0 / (N - 1) as f32;
    let origin = lps(r * Vec3::splat(-1.0));
    let rows: Vec<String> = (0..3)
        .map(|a| {
            let d = lps(r.col(a));
            format!("{} {} {}", d.x, d.y, d.z)
        })
        .collect();
    let mut bytes = format!(
        "ObjectType = Image\nNDims = 3\nDimSize = {N} {N} {N}\nElementType = MET_UCHAR\n\
         ElementSpacing = {spacing} {spacing} {spacing}\nOffset = {} {} {}\n\
         TransformMatrix = {}\nElementDataFile = LOCAL\n",
        origin.x,
        origin.y,
        origin.z,
        rows.join(" ")
    )
    .into_bytes();
    let VoxelData::U8(grid) = marschner_lobb_u8(N) else {
        unreachable!("marschner_lobb_u8 is u8")
    };
    bytes.extend_from_slice(grid.data());
    let path = scratch(name).join("cube.mha");
    std::fs::write(&path, bytes).unwrap();
    path
}

#[test]
fn a_metaimage_turned_by_its_transform_matrix_renders_as_the_upright_one_seen_turned() {
    let r = turn();
    let read = |name: &str, r: Mat3| {
        let path = metaimage_of_turned_cube(name, r);
        let loaded = volray::io::load_volume(&path, None).unwrap();
        (loaded.file_lattice().unwrap(), loaded.data)
    };
    let (upright_lattice, upright_data) = read("upright", Mat3::IDENTITY);
    let (turned_lattice, turned_data) = read("turned", r);
    assert!(upright_lattice.is_axis_aligned() && !turned_lattice.is_axis_aligned());
    let b = upright_lattice.bounds();
    assert!((b.min - Vec3::splat(-1.0)).length() < 1e-5 && (b.max - Vec3::ONE).length() < 1e-5);
    let upright = scene(
        volume(upright_lattice, upright_data, VolumeShading::Phong),
        Mat3::IDENTITY,
    );
    let turned = scene(volume(turned_lattice, turned_data, VolumeShading::Phong), r);
    let (diff, brightest) = compare(
        &render_with(&upright, Accel::ALL),
        &render_with(&turned, Accel::ALL),
    );
    assert!(brightest > 0.1, "nearly black ({brightest})");
    assert!(diff <= 2.0 / 255.0, "differs by {diff}");
}
