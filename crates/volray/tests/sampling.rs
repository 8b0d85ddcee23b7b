//! Camera samples per pixel and jittered sample grids: anti-aliased coverage against the
//! analytic area of a disc, the bands of a coarse fixed grid through a thin slab gone with
//! jitter (the exact image is even), the mean kept, thread counts, and scene-file errors.

mod common;
use common::{render_image, repo};
use volray::camera::Camera;
use volray::color::Rgb;
use volray::geometry::Shape;
use volray::image::Image;
use volray::integrator::Accel;
use volray::material::Material;
use volray::math::{Aabb, Vec3};
use volray::scene::{Object, Scene};
use volray::volume::{
    ControlPoint, Grid, Lattice, StepSize, TransferFunction, Volume, VolumeMaterial, VolumeShading,
    VoxelData,
};

fn render_with(scene: &Scene, threads: usize) -> Image {
    render_image(scene, threads, Accel::ALL)
}

/// The mean of every channel of every pixel.
fn mean(image: &Image) -> f32 {
    let sum: f32 = image.pixels().iter().map(|p| p.element_sum()).sum();
    sum / (3 * image.pixels().len()) as f32
}

/// An unlit sphere (ambient light only, so every pixel it covers has one colour) of radius
/// 0.7 seen by an orthographic camera 2 units high, in `n x n` pixels, at `spp`.
fn disc(n: u32, spp: u32) -> Scene {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 2.0, 2.0).unwrap();
    let white = Material::lambert(Rgb::ONE);
    Scene::builder(camera, n, n)
        .ambient(Rgb::ONE)
        .material(white)
        .object(Object {
            shape: Shape::Sphere {
                center: Vec3::ZERO,
                radius: 0.7,
            },
            material: 0,
        })
        .spp(spp)
        .build()
        .unwrap()
}

#[test]
fn samples_per_pixel_measure_a_discs_area() {
    let exact = std::f32::consts::PI * 0.7 * 0.7 / 4.0;
    let one = mean(&render_with(&disc(24, 1), 2));
    let many = render_with(&disc(24, 64), 2);
    // One ray per pixel measures the area to within the pixels the edge crosses; 64
    // stratified rays to well under a tenth of that.
    let (e1, e64) = ((one - exact).abs(), (mean(&many) - exact).abs());
    assert!(e64 < 1e-3 && e64 < e1 / 4.0, "1 spp: {e1}, 64 spp: {e64}");
    // Edge pixels are partly covered: values strictly between the background and the disc.
    let partial = many
        .pixels()
        .iter()
        .filter(|p| p.x > 0.05 && p.x < 0.95)
        .count();
    assert!(partial > 40, "{partial} partly covered pixels");
    assert_eq!(render_with(&disc(24, 64), 1), many, "thread counts differ");
}

/// A thin absorbing slab across the unit cube: the linear field `v = n . p` (which trilinear
/// reconstruction holds exactly) with a transfer function that absorbs only for `v` in
/// `[0.55, 0.6]`, tilted (`n` is not the view direction), emission-shaded, seen straight down
/// by an orthographic camera over the cube's middle. Every ray crosses the same slab over the
/// same length, so the exact image is uniform; a fixed sample grid lands a different number
/// of samples in the slab from ray to ray and draws bands instead.
fn slab(cell_step: f32, jitter: bool, spp: u32) -> Scene {
    const N: usize = 33;
    let n = Vec3::new(0.35, 0.25, 1.0).normalize();
    let mut data = Vec::with_capacity(N * N * N);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let p = Vec3::new(i as f32, j as f32, k as f32) / (N - 1) as f32;
                data.push(n.dot(p));
            }
        }
    }
    let lattice = Lattice::new(Aabb::new(Vec3::ZERO, Vec3::ONE), [N; 3]).unwrap();
    let point = |value: f32, attenuation: f32| ControlPoint {
        value,
        color: Rgb::ONE,
        attenuation,
    };
    let tf = TransferFunction::new(vec![
        point(0.0, 0.0),
        point(0.55, 0.0),
        point(0.575, 40.0),
        point(0.6, 0.0),
        point(2.0, 0.0),
    ])
    .unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Emission);
    material.set_jitter(jitter);
    let volume = Volume::new(
        lattice,
        VoxelData::F32(Grid::new([N; 3], data).unwrap()),
        tf,
        StepSize::Cells(cell_step),
        1.0,
    )
    .unwrap()
    .with_material(material);
    let camera = Camera::orthographic(
        Vec3::new(0.5, 0.5, 3.0),
        Vec3::new(0.5, 0.5, 0.0),
        Vec3::Y,
        0.5,
        0.5,
    )
    .unwrap();
    Scene::builder(camera, 32, 32)
        .volume(volume)
        .spp(spp)
        .build()
        .unwrap()
}

/// The standard deviation of the pixels' first channel.
fn spread(image: &Image) -> f32 {
    let m = image.pixels().iter().map(|p| p.x).sum::<f32>() / image.pixels().len() as f32;
    let var = image
        .pixels()
        .iter()
        .map(|p| (p.x - m).powi(2))
        .sum::<f32>();
    (var / image.pixels().len() as f32).sqrt()
}

#[test]
fn jitter_turns_the_bands_of_a_fixed_grid_into_an_even_image() {
    let truth = render_with(&slab(0.0625, false, 1), 2);
    let fine = spread(&truth);
    let plain = render_with(&slab(1.0, false, 1), 2);
    let antialiased = render_with(&slab(1.0, false, 16), 2);
    let jittered = render_with(&slab(1.0, true, 16), 2);
    let [s_plain, s_aa, s_jitter] = [&plain, &antialiased, &jittered].map(spread);
    // The fine step is nearly even; the coarse fixed grid bands, and more rays per pixel on
    // the same grid do not help (the bands are wider than a pixel); jittered, they are gone.
    assert!(fine < 0.01, "cell_step 1/16 spreads by {fine}");
    assert!(s_plain > 0.05 && s_aa > 0.5 * s_plain, "{s_plain} {s_aa}");
    assert!(
        s_jitter < 0.15 * s_plain,
        "{s_jitter} jittered, {s_plain} fixed"
    );
    // One jittered sample per pixel trades the bands for noise of the same mean (both average
    // the opacity over the grid's offsets; that mean stays below the fine step's, since the
    // opacity `1 - exp(-sum mu dt)` is concave in the sampled optical depth).
    let noisy = render_with(&slab(1.0, true, 1), 2);
    assert!(
        (mean(&noisy) - mean(&jittered)).abs() < 0.02,
        "{} {}",
        mean(&noisy),
        mean(&jittered)
    );
    assert!(spread(&noisy) > s_jitter);
    assert_ne!(noisy, plain);
    assert_eq!(
        render_with(&slab(1.0, true, 4), 1),
        render_with(&slab(1.0, true, 4), 2)
    );
}

#[test]
fn bad_sample_counts_name_their_key() {
    let path = repo().join("examples/eroded-cube.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    for (spp, message) in [("-3", "got -3"), ("0", "got 0"), ("100000", "got 100000")] {
        let text = base.replace("height = 480", &format!("height = 480\nspp = {spp}"));
        let err = volray::io::scene_from_text(&path, &text)
            .err()
            .unwrap_or_else(|| panic!("spp = {spp} was accepted"))
            .to_string();
        assert!(err.contains("image.spp") && err.contains(message), "{err}");
    }
    let cloud = repo().join("examples/cloud-puff.toml");
    let text = std::fs::read_to_string(&cloud).unwrap();
    assert!(
        text.contains("[path]") && text.contains("spp"),
        "the example changed"
    );
    let both = text.replace("[image]", "[image]\nspp = 4");
    let err = volray::io::scene_from_text(&cloud, &both)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("image.spp") && err.contains("not both"),
        "{err}"
    );
}
