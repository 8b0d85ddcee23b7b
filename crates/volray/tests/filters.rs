//! Reconstruction filters in renders: maximum projections of known fields along
//! axis-aligned rays equal the filter's closed form (the nearest point's column; the cubic
//! B-spline's `x^2 + 1/3` for samples of `x^2`), skipping changes nothing, thread counts, and
//! scene-file errors.

mod common;
use common::{render_image, repo};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::environment::Environment;
use volray::integrator::Accel;
use volray::math::{Aabb, Vec3};
use volray::scene::Scene;
use volray::volume::{
    ControlPoint, Filter, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial,
    VolumeMode, VolumeShading, VoxelData,
};

/// Lattice points per axis; the lattice spans `[0, N - 1]^3` in world units, so world and
/// lattice coordinates agree.
const N: usize = 12;

/// The maximum projection of `f` (at lattice points) with `filter`, through a colormap that is
/// opaque everywhere and grey from 0 at `0` to 1 at `top`, seen straight down by a 22x22
/// orthographic camera over `[0.5, 10.5]^2`.
fn mip(filter: Filter, top: f32, f: impl Fn(f32, f32, f32) -> f32) -> Scene {
    let mut data = Vec::with_capacity(N * N * N);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                data.push(f(i as f32, j as f32, k as f32));
            }
        }
    }
    let extent = (N - 1) as f32;
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::splat(extent)), [N; 3]).unwrap();
    let point = |value: f32, grey: f32| ControlPoint {
        value,
        color: Rgb::splat(grey),
        attenuation: 1e4,
    };
    let tf = TransferFunction::new(vec![point(0.0, 0.0), point(top, 1.0)]).unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Emission);
    material.set_mode(VolumeMode::Mip);
    material.set_filter(filter);
    let volume = Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N; 3], data).unwrap()),
        tf,
        StepSize::Cells(0.125),
        1.0,
    )
    .unwrap()
    .with_material(material);
    let camera = Camera::orthographic(
        Vec3::new(5.5, 5.5, 30.0),
        Vec3::new(5.5, 5.5, 0.0),
        Vec3::Y,
        10.0,
        10.0,
    )
    .unwrap();
    Scene::builder(camera, 22, 22)
        .environment(Environment::Constant(Rgb::ZERO))
        .volume(volume)
        .build()
        .unwrap()
}

/// The world point under pixel `(x, y)` of [`mip`]'s camera.
fn under(x: usize, y: usize) -> (f32, f32) {
    (
        0.5 + (x as f32 + 0.5) * 10.0 / 22.0,
        10.5 - (y as f32 + 0.5) * 10.0 / 22.0,
    )
}

#[test]
fn nearest_projects_the_nearest_points_column() {
    // A field whose column maxima differ from point to point: the pixel shows its nearest
    // column's maximum.
    let f = |x: f32, y: f32, z: f32| ((x * 3.0 + y * 7.0) % 11.0) + 0.3 * (z - 5.0).abs();
    let scene = mip(Filter::Nearest, 20.0, f);
    let image = render_image(&scene, 2, Accel::ALL);
    for y in 0..22 {
        for x in 0..22 {
            let (wx, wy) = under(x, y);
            let column = (0..N)
                .map(|k| f(wx.round(), wy.round(), k as f32))
                .fold(f32::MIN, f32::max);
            let got = image.pixels()[y * 22 + x].x * 20.0;
            assert!((got - column).abs() < 1e-3, "({x}, {y}): {got} vs {column}");
        }
    }
    assert_eq!(render_image(&scene, 1, Accel::ALL), image);
    assert_eq!(render_image(&scene, 2, Accel::REFERENCE), image);
}

#[test]
fn the_tricubic_bspline_projects_samples_of_x_squared_to_x_squared_plus_a_third() {
    // Samples of x^2 (constant along z, so every sample of a ray has the value): the cubic
    // B-spline gives x^2 + 1/3 between the points, trilinear interpolation
    // x^2 + t (1 - t) with t the offset in the cell.
    let scene = mip(Filter::Tricubic, 121.0, |x, _, _| x * x);
    let image = render_image(&scene, 2, Accel::ALL);
    let linear = render_image(
        &mip(Filter::Trilinear, 121.0, |x, _, _| x * x),
        2,
        Accel::ALL,
    );
    for y in 0..22 {
        for x in 0..22 {
            let (wx, _) = under(x, y);
            let (cubic, tri) = (image.pixels()[y * 22 + x].x, linear.pixels()[y * 22 + x].x);
            let t = wx.fract();
            let expect = |v: f32| v / 121.0;
            // Where the B-spline's four points lie inside the lattice (cells 1 to 9).
            if (1.0..10.0).contains(&wx) {
                assert!(
                    (cubic - expect(wx * wx + 1.0 / 3.0)).abs() < 2e-4,
                    "x {wx}: {cubic}"
                );
            }
            assert!(
                (tri - expect(wx * wx + t * (1.0 - t))).abs() < 2e-4,
                "x {wx}: {tri}"
            );
        }
    }
    assert_eq!(render_image(&scene, 1, Accel::ALL), image);
    // Range skipping stays exact: the B-spline's values lie within its points' range.
    let unskipped = Accel {
        empty_space_skipping: false,
        ..Accel::ALL
    };
    assert_eq!(render_image(&scene, 2, unskipped), image);
}

#[test]
fn an_unknown_filter_names_its_key() {
    let path = repo().join("examples/head.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("shininess = 24", "shininess = 24\nfilter = \"cubic\"");
    let err = volray::io::scene_from_text(&path, &text)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("volume[0].filter") && err.contains("unknown filter `cubic`"),
        "{err}"
    );
    let good = text.replace("\"cubic\"", "\"tricubic\"");
    let scene = volray::io::scene_from_text(&path, &good).unwrap().scene;
    assert_eq!(scene.volumes()[0].material().filter(), Filter::Tricubic);
}
