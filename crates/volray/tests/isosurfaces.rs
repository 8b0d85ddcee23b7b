//! Isosurface volumes: the refined root of a linear field, the shading of a sphere's distance
//! field against the analytic sphere, shadows on a floor like an opaque sphere's, the fast path
//! against the reference path, thread counts, and scene-file errors.

mod common;
use common::render_image;
use volray::camera::Camera;
use volray::color::Rgb;
use volray::geometry::Shape;
use volray::image::Channels;
use volray::integrator::Accel;
use volray::light::Light;
use volray::material::Material;
use volray::math::{Aabb, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Object, Scene};
use volray::volume::{
    ControlPoint, Grid, IsoNormal, IsoSurface, Lattice, StepSize, TransferFunction, Volume,
    VolumeMaterial, VolumeMode, VolumeShading, VoxelData,
};

/// A volume of `f` sampled on an `n`^3 lattice over `bounds`, showing the isosurface `iso` with
/// material 0.
fn iso_volume(bounds: Aabb, n: usize, iso: f32, f: impl Fn(Vec3) -> f32) -> Volume {
    let mut data = Vec::with_capacity(n * n * n);
    let e = bounds.max - bounds.min;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let u = Vec3::new(i as f32, j as f32, k as f32) / (n - 1) as f32;
                data.push(f(bounds.min + u * e));
            }
        }
    }
    let lattice = Lattice::new(bounds, [n, n, n]).unwrap();
    let tf = TransferFunction::new(vec![ControlPoint {
        value: 0.0,
        color: Rgb::ONE,
        attenuation: 0.0,
    }])
    .unwrap();
    let mut material = VolumeMaterial::new(VolumeShading::Emission);
    material.set_mode(VolumeMode::Isosurface);
    material
        .set_isosurfaces(vec![IsoSurface {
            value: iso,
            material: 0,
            opacity: 1.0,
        }])
        .unwrap();
    Volume::new(
        lattice,
        VoxelData::F32(Grid::new([n, n, n], data).unwrap()),
        tf,
        StepSize::Cells(0.5),
        1.0,
    )
    .unwrap()
    .with_material(material)
}

#[test]
fn the_surface_of_a_linear_field_is_at_its_exact_root() {
    // value = x over [0, 1]^3 on 17 points (cells of 1/16), iso 0.3, seen along +x from
    // x = -5: every pixel's depth is 5.3.
    let volume = iso_volume(Aabb::new(Vec3::ZERO, Vec3::ONE), 17, 0.3, |p| p.x);
    let camera = Camera::orthographic(
        Vec3::new(-5.0, 0.5, 0.5),
        Vec3::new(0.0, 0.5, 0.5),
        Vec3::Z,
        0.8,
        1.0,
    )
    .unwrap();
    let scene = Scene::builder(camera, 8, 8)
        .material(Material::lambert(Rgb::ONE))
        .volume(volume)
        .channels(Channels {
            alpha: true,
            depth: true,
        })
        .build()
        .unwrap();
    for accel in [Accel::REFERENCE, Accel::ALL] {
        let film = render_image(&scene, 1, accel);
        for (d, a) in film.depth().unwrap().iter().zip(film.alpha().unwrap()) {
            assert_eq!(*a, 1.0);
            assert!((d - 5.3).abs() < 1e-4 / 16.0 + 1e-6, "{accel:?}: depth {d}");
        }
    }
}

/// On a linear field the analytic normal is the field's direction exactly, whatever the
/// cell; the smooth one too away from the boundary (central differences of a linear field).
#[test]
fn the_analytic_normal_of_a_linear_field_is_its_direction() {
    let a = Vec3::new(0.8, 0.5, 0.33);
    let volume = iso_volume(Aabb::new(Vec3::ZERO, Vec3::ONE), 9, 0.8, |p| a.dot(p));
    let camera = Camera::orthographic(
        Vec3::new(-4.0, 0.5, 0.5),
        Vec3::new(0.0, 0.5, 0.5),
        Vec3::Z,
        0.6,
        1.0,
    )
    .unwrap();
    // A light along the normal (from the camera's side): every hit shows n . l = 1 with a
    // white Lambert material.
    let mut scene = Scene::builder(camera, 8, 8)
        .ambient(Rgb::ZERO)
        .material(Material::lambert(Rgb::ONE))
        .light(Light::Directional {
            direction: a.normalize(),
            color: Rgb::ONE,
        })
        .volume(volume)
        .build()
        .unwrap();
    scene.volumes_mut()[0]
        .material_mut()
        .set_iso_normal(IsoNormal::Analytic);
    let film = render_image(&scene, 1, Accel::ALL);
    let mut hits = 0;
    for y in 0..8 {
        for x in 0..8 {
            let v = film.get(x, y).x;
            if v > 0.0 {
                assert!((v - 1.0).abs() < 1e-5, "({x}, {y}): {v}");
                hits += 1;
            }
        }
    }
    assert!(hits > 40, "{hits}");
}

/// A sphere of radius 0.6 as the isosurface of its distance field on a 64^3 lattice, seen
/// straight down -z, lit by a directional light along the view.
fn sphere_scene(iso: bool, floor: bool, light_dir: Vec3) -> Scene {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 2.4, 1.0).unwrap();
    let mut builder = Scene::builder(camera, 48, 48)
        .ambient(Rgb::ZERO)
        .material(Material::lambert(Rgb::ONE))
        .light(Light::Directional {
            direction: light_dir.normalize(),
            color: Rgb::ONE,
        });
    if iso {
        let bounds = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        builder = builder.volume(iso_volume(bounds, 64, 0.6, |p| p.length()));
    } else {
        builder = builder.object(Object {
            shape: Shape::Sphere {
                center: Vec3::ZERO,
                radius: 0.6,
            },
            material: 0,
        });
    }
    if floor {
        builder = builder.object(Object {
            shape: Shape::Plane {
                point: Vec3::new(0.0, 0.0, -1.1),
                normal: Vec3::Z,
            },
            material: 0,
        });
    }
    builder.build().unwrap()
}

/// With either normal: the smooth blend of central differences, or the analytic gradient of
/// the trilinear field in the hit's cell (exact for the trilinear field, less close to the
/// sphere the samples come from).
#[test]
fn a_distance_field_sphere_shades_like_the_analytic_sphere() {
    for normal in [IsoNormal::Smooth, IsoNormal::Analytic] {
        let mut scene = sphere_scene(true, false, -Vec3::Z);
        scene.volumes_mut()[0].material_mut().set_iso_normal(normal);
        sphere_shading_matches(&scene, normal);
    }
}

fn sphere_shading_matches(scene: &Scene, normal: IsoNormal) {
    let film = render_image(scene, 2, Accel::ALL);
    // The smooth normal is within 1e-2 of the sphere's (largest error 0.0016); the analytic
    // gradient of the trilinear field is the exact normal of that field, whose facets tilt
    // from the sphere's by up to 0.02 at 64^3.
    let tolerance = match normal {
        IsoNormal::Smooth => 1e-2,
        IsoNormal::Analytic => 3e-2,
    };
    let mut worst = 0.0f32;
    let mut compared = 0;
    for y in 0..48u32 {
        for x in 0..48u32 {
            let px = ((x as f32 + 0.5) / 48.0 - 0.5) * 2.4;
            let py = (0.5 - (y as f32 + 0.5) / 48.0) * 2.4;
            let r2 = (px * px + py * py) / 0.36;
            let got = film.get(x, y).x;
            if r2 < 0.9 {
                // n . l of the sphere at this pixel.
                let want = (1.0 - r2).sqrt();
                worst = worst.max((got - want).abs());
                assert!(
                    (got - want).abs() < tolerance,
                    "{normal:?}: pixel ({x}, {y}): {got} vs {want}"
                );
                compared += 1;
            } else if r2 > 1.1 {
                assert_eq!(got, 0.0, "pixel ({x}, {y}) is off the sphere");
            }
        }
    }
    assert!(compared > 300, "{compared}");
}

#[test]
fn an_isosurface_casts_the_shadow_of_an_opaque_sphere_and_matches_the_reference_path() {
    let light = Vec3::new(0.4, 0.2, -1.0);
    let iso = render_image(&sphere_scene(true, true, light), 2, Accel::ALL);
    let sphere = render_image(&sphere_scene(false, true, light), 2, Accel::ALL);
    // Floor pixels (the sphere's silhouette aside) are lit or shadowed alike.
    let differ = iso
        .pixels()
        .iter()
        .zip(sphere.pixels())
        .filter(|(a, b)| (**a - **b).abs().max_element() > 0.05)
        .count();
    assert!(differ < 30, "{differ} of {} pixels differ", 48 * 48);
    let shadowed = sphere.pixels().iter().filter(|c| c.x == 0.0).count();
    assert!(
        shadowed > 50,
        "the sphere casts no shadow ({shadowed} pixels)"
    );
    let reference = render_image(&sphere_scene(true, true, light), 1, Accel::REFERENCE);
    let worst = iso
        .pixels()
        .iter()
        .zip(reference.pixels())
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f32::max);
    assert!(worst <= 1.0 / 255.0, "fast and reference differ by {worst}");
    assert_eq!(
        render_image(&sphere_scene(true, true, light), 1, Accel::ALL),
        iso
    );
}

#[test]
fn bad_isosurface_keys_name_their_key() {
    let scene = |volume: &str| {
        format!(
            "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"perspective\"\n\
             eye = [0.0, 0.0, 4.0]\nlookat = [0.0, 0.0, 0.0]\n[[material]]\nname = \"bone\"\n\
             kind = \"phong\"\n[[volume]]\ndensity = \"sphere(0.5)\"\nresolution = [8, 8, 8]\n\
             colormap = \"grey\"\n{volume}\n"
        )
    };
    let path = std::path::Path::new("iso.toml");
    let good = scene("mode = \"isosurface\"\niso = [0.0]\niso_material = [\"bone\"]");
    let loaded = volray::io::scene_from_text(path, &good).unwrap();
    assert_eq!(
        loaded.scene.volumes()[0].material().isosurfaces(),
        [IsoSurface {
            value: 0.0,
            material: 1,
            opacity: 1.0,
        }]
    );
    for (volume, expect) in [
        (
            "mode = \"isosurface\"",
            "volume[0].iso: an isosurface volume needs at least one",
        ),
        (
            "mode = \"isosurface\"\niso = []",
            "volume[0].iso: an isosurface volume needs at least one",
        ),
        (
            "mode = \"isosurface\"\niso = [7.0]",
            "volume[0].iso[0]: 7 is outside the data's range",
        ),
        ("iso = [0.0]", "volume[0].iso: does not apply"),
        (
            "mode = \"isosurface\"\niso = [0.0]\niso_material = [\"skin\"]",
            "volume[0].iso_material[0]: no material named `skin`",
        ),
        (
            "mode = \"isosurface\"\niso = [0.0, 0.1]\niso_material = [\"bone\"]",
            "volume[0].iso_material: 1 materials for 2",
        ),
        (
            "mode = \"isosurface\"\niso = [0.0, 0.1]\niso_opacity = [0.5]",
            "volume[0].iso_opacity: 1 opacities for 2",
        ),
        (
            "mode = \"isosurface\"\niso = [0.0]\niso_opacity = [1.5]",
            "volume[0].iso_opacity[0]: must be in (0, 1]",
        ),
        (
            "iso_opacity = [0.5]",
            "volume[0].iso_opacity: does not apply",
        ),
    ] {
        let err = volray::io::scene_from_text(path, &scene(volume))
            .unwrap_err()
            .to_string();
        assert!(err.contains(expect), "{volume}: {err}");
    }
}

#[test]
fn skipping_macrocells_without_an_iso_value_changes_nothing_but_the_sample_count() {
    // The distance-field sphere on a 64^3 lattice: most macrocells lie wholly inside or
    // outside the radius, and a ray crossing several of them must still find its surface.
    for light in [-Vec3::Z, Vec3::new(0.4, 0.2, -1.0)] {
        let scene = sphere_scene(true, true, light);
        let options = |accel| RenderOptions { threads: 2, accel };
        let (skipped, fast) = render(&scene, options(Accel::ALL), &|_, _| {}).unwrap();
        let unskipped = Accel {
            empty_space_skipping: false,
            ..Accel::ALL
        };
        let (all, slow) = render(&scene, options(unskipped), &|_, _| {}).unwrap();
        let worst = skipped
            .pixels()
            .iter()
            .zip(all.pixels())
            .map(|(a, b)| (*a - *b).abs().max_element())
            .fold(0.0, f32::max);
        assert!(worst <= 1.0 / 255.0, "skipping moved a pixel by {worst}");
        assert!(
            fast.rays.volume_samples * 2 < slow.rays.volume_samples,
            "{} samples with skipping, {} without",
            fast.rays.volume_samples,
            slow.rays.volume_samples
        );
    }
}

/// Two nested spheres of the distance field `|p|`: a translucent shell at 0.6 (opacity 0.4,
/// material 1) around an opaque core at 0.3 (material 2), unlit but for the ambient light, so
/// each surface shows its diffuse colour flat.
fn nested_spheres(camera: Camera, size: u32) -> Scene {
    let mut volume = iso_volume(Aabb::new(Vec3::splat(-1.0), Vec3::ONE), 65, 0.6, |p| {
        p.length()
    });
    let surfaces = [(0.6, 1, 0.4), (0.3, 2, 1.0)].map(|(value, material, opacity)| IsoSurface {
        value,
        material,
        opacity,
    });
    volume
        .material_mut()
        .set_isosurfaces(surfaces.to_vec())
        .unwrap();
    Scene::builder(camera, size, size)
        .ambient(Rgb::ONE)
        .material(Material::lambert(Rgb::new(0.5, 0.5, 0.5)))
        .material(Material::lambert(Rgb::new(1.0, 0.0, 0.0)))
        .material(Material::lambert(Rgb::new(0.0, 0.0, 1.0)))
        .volume(volume)
        .build()
        .unwrap()
}

#[test]
fn translucent_isosurfaces_composite_front_to_back_and_pass_light() {
    let camera =
        Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 2.0, 2.0).unwrap();
    let scene = nested_spheres(camera, 33);
    let image = render_image(&scene, 2, Accel::ALL);
    let at = |x: usize, y: usize| image.pixels()[y * 33 + x];
    // Through the centre: the shell's front (0.4 red), then the opaque blue core behind it.
    let centre = at(16, 16);
    assert!(
        (centre - Vec3::new(0.4, 0.0, 0.6)).abs().max_element() < 1e-3,
        "{centre}"
    );
    // Through the shell only (0.45 from the axis): its front and its back, over black.
    let shell = at(16 + 7, 16);
    assert!(
        (shell - Vec3::new(0.64, 0.0, 0.0)).abs().max_element() < 1e-3,
        "{shell}"
    );
    // Outside the shell: the background.
    assert_eq!(at(1, 1), Vec3::ZERO);
    let reference = render_image(&scene, 1, Accel::REFERENCE);
    let worst = image
        .pixels()
        .iter()
        .zip(reference.pixels())
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f32::max);
    assert!(worst <= 1.0 / 255.0, "fast and reference differ by {worst}");
    assert_eq!(
        render_image(&scene, 1, Accel::ALL),
        image,
        "thread counts differ"
    );
    // Light through the shell alone keeps (1 - 0.4)^2; through the core, none.
    let mut stats = volray::integrator::RayStats::default();
    let range = volray::math::Interval::new(0.0, 10.0);
    let up = |x: f32| volray::math::Ray::new(Vec3::new(x, 0.0, -3.0), Vec3::Z);
    let through = |x: f32, stats: &mut _| {
        volray::integrator::transmittance(&scene, &up(x), range, Accel::ALL, stats)
    };
    let t_shell = through(0.45, &mut stats);
    assert!(
        (t_shell - Rgb::splat(0.36)).abs().max_element() < 1e-5,
        "{t_shell}"
    );
    assert_eq!(through(0.0, &mut stats), Rgb::ZERO);
    assert_eq!(through(0.9, &mut stats), Rgb::ONE);
}
