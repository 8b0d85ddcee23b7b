//! Triangle meshes in scenes: the hierarchy finds the same nearest hit as testing every
//! surface, a fine mesh of a sphere sees the sphere, transforms move vertices and normals
//! (a mirror keeps the triangles facing out), shadows through the hierarchy, and mesh objects
//! in scene files with their errors.

mod common;
use common::{repo, scratch};
use std::sync::Arc;
use volray::camera::Camera;
use volray::color::Rgb;
use volray::geometry::{Shape, TriangleMesh};
use volray::image::Channels;
use volray::material::Material;
use volray::math::{Aabb, Interval, Ray, Vec3};
use volray::render::{RenderOptions, render};
use volray::scene::{Object, Scene};

/// A latitude-longitude sphere mesh of `rings` rings about `center`, with exact unit normals.
fn sphere_mesh(center: Vec3, radius: f32, rings: usize) -> TriangleMesh {
    let segments = 2 * rings;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            positions.push(center + radius * n);
            normals.push(n);
        }
    }
    let at = |i: usize, j: usize| (i * segments + j % segments) as u32;
    let mut tris = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            tris.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    TriangleMesh::new(positions, tris, Some(normals)).unwrap()
}

fn camera() -> Camera {
    Camera::perspective(Vec3::new(0.3, -6.0, 1.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0).unwrap()
}

/// Pseudo-random numbers in [0, 1) from a counter.
fn hash(i: u64) -> f32 {
    let h = i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (i >> 7).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    ((h >> 40) as f32) / (1u64 << 24) as f32
}

#[test]
fn the_hierarchy_finds_the_nearest_hit_of_testing_every_surface() {
    let mut objects = Vec::new();
    for k in 0..40u64 {
        let c = Vec3::new(
            hash(3 * k) - 0.5,
            hash(3 * k + 1) - 0.5,
            hash(3 * k + 2) - 0.5,
        ) * 4.0;
        let shape = match k % 4 {
            0 => Shape::Sphere {
                center: c,
                radius: 0.1 + 0.3 * hash(k + 500),
            },
            1 => Shape::Box(Aabb::new(c, c + Vec3::splat(0.4))),
            2 => Shape::Triangle {
                a: c,
                b: c + Vec3::X,
                c: c + Vec3::new(0.2, 0.3, 0.8),
            },
            _ => Shape::Mesh(Arc::new(sphere_mesh(c, 0.35, 6))),
        };
        objects.push(Object {
            shape,
            material: (k % 2) as usize,
        });
    }
    objects.push(Object {
        shape: Shape::Plane {
            point: Vec3::new(0.0, 0.0, -2.5),
            normal: Vec3::Z,
        },
        material: 0,
    });
    let scene = Scene::builder(camera(), 8, 8)
        .material(Material::lambert(Rgb::splat(0.5)))
        .material(Material::lambert(Rgb::splat(0.9)))
        .objects(objects.clone())
        .build()
        .unwrap();
    let mut hits = 0;
    for r in 0..3000u64 {
        let origin =
            Vec3::new(hash(r) - 0.5, -6.0, hash(r + 9000) - 0.5) * Vec3::new(6.0, 1.0, 6.0);
        let target = Vec3::new(hash(r + 1) - 0.5, hash(r + 2) - 0.5, hash(r + 3) - 0.5) * 5.0;
        let ray = Ray::new(origin, target - origin);
        let brute = objects
            .iter()
            .filter_map(|o| {
                o.shape
                    .intersect(&ray, Interval::POSITIVE)
                    .map(|h| (h.t, o.material))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let got = scene.intersect_surfaces(&ray, Interval::POSITIVE);
        assert_eq!(got.map(|(h, _)| h.t), brute.map(|b| b.0), "ray {r}");
        if let (Some((_, m)), Some((_, want))) = (got, brute) {
            assert_eq!(
                m.diffuse,
                [Rgb::splat(0.5), Rgb::splat(0.9)][want],
                "ray {r}"
            );
            hits += 1;
        }
        assert_eq!(
            scene.occluded(&ray, Interval::new(0.0, 20.0)),
            brute.is_some_and(|b| b.0 < 20.0),
            "ray {r}"
        );
    }
    assert!(hits > 500, "only {hits} rays hit something");
}

#[test]
fn a_fine_sphere_mesh_renders_the_depth_and_coverage_of_the_sphere() {
    let render_depth = |shape: Shape| {
        let scene = Scene::builder(camera(), 48, 48)
            .material(Material::lambert(Rgb::splat(0.8)))
            .object(Object { shape, material: 0 })
            .channels(Channels {
                alpha: true,
                depth: true,
            })
            .build()
            .unwrap();
        render(&scene, RenderOptions::default(), &|_, _| {})
            .unwrap()
            .0
    };
    let exact = render_depth(Shape::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    });
    let mesh = render_depth(Shape::Mesh(Arc::new(sphere_mesh(Vec3::ZERO, 1.0, 96))));
    let (a, b) = (exact.alpha().unwrap(), mesh.alpha().unwrap());
    let differ = a.iter().zip(b).filter(|(x, y)| x != y).count();
    // Only pixels at the silhouette may differ (the mesh's chords lie inside the sphere).
    assert!(differ <= 12, "{differ} pixels differ in coverage");
    let mut compared = 0;
    for ((da, db), (aa, ab)) in exact
        .depth()
        .unwrap()
        .iter()
        .zip(mesh.depth().unwrap())
        .zip(a.iter().zip(b))
    {
        if *aa == 1.0 && *ab == 1.0 {
            // The chord sag of a 96-ring sphere is 1 - cos(pi / 192) < 1.4e-4 of the radius;
            // near the silhouette the ray meets the surface at a grazing angle.
            assert!((da - db).abs() < 0.02, "{da} vs {db}");
            compared += 1;
        }
    }
    assert!(compared > 300, "{compared}");
    // Interpolated normals shade like the sphere's.
    let centre = 24 * 48 + 24;
    let (ca, cb) = (exact.pixels()[centre], mesh.pixels()[centre]);
    assert!((ca - cb).abs().max_element() < 0.01, "{ca} vs {cb}");
}

#[test]
fn transforms_move_vertices_and_normals_and_a_mirror_keeps_triangles_facing_out() {
    let mesh = sphere_mesh(Vec3::ZERO, 1.0, 8);
    let m = glam::Affine3A::from_scale_rotation_translation(
        Vec3::new(2.0, 1.0, 1.0),
        glam::Quat::from_rotation_z(0.5),
        Vec3::new(1.0, 2.0, 3.0),
    );
    let moved = mesh.transformed(m).unwrap();
    for (p, q) in mesh.positions().iter().zip(moved.positions()) {
        assert!((m.transform_point3(*p) - *q).length() < 1e-5);
    }
    let mirror = glam::Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    for m in [m, mirror] {
        let t = mesh.transformed(m).unwrap();
        let centre = m.transform_point3(Vec3::ZERO);
        // Every triangle's right-hand normal points away from the centre.
        for tri in t.triangles() {
            let [a, b, c] = tri.map(|v| t.positions()[v as usize]);
            let n = (b - a).cross(c - a);
            if n.length() > 1e-6 {
                assert!(n.dot((a + b + c) / 3.0 - centre) > 0.0);
            }
        }
        for (p, n) in t.positions().iter().zip(t.normals().unwrap()) {
            assert!(n.dot(*p - centre) > 0.0 && (n.length() - 1.0).abs() < 1e-5);
        }
    }
    assert!(
        mesh.transformed(glam::Affine3A::from_scale(Vec3::new(0.0, 1.0, 1.0)))
            .is_err()
    );
}

#[test]
fn scene_files_place_mesh_objects_and_name_their_errors() {
    let dir = scratch("meshes");
    std::fs::write(
        dir.join("tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1 2 3\n",
    )
    .unwrap();
    let scene_text = |object: &str| {
        format!(
            "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"orthographic\"\n\
             eye = [0.0, 0.0, 5.0]\nlookat = [0.0, 0.0, 0.0]\nheight = 4.0\n\
             [[material]]\nname = \"m\"\nkind = \"lambert\"\n[[object]]\n{object}\n"
        )
    };
    let path = dir.join("s.toml");
    let good = scene_text(
        "kind = \"mesh\"\nmaterial = \"m\"\nfile = \"tri.obj\"\n\
         transform = { scale = 2.0, translate = [-1.0, -1.0, 0.0] }",
    );
    let loaded = volray::io::scene_from_text(&path, &good).unwrap();
    let Shape::Mesh(mesh) = &loaded.scene.objects()[0].shape else {
        panic!("not a mesh");
    };
    assert_eq!(
        mesh.positions(),
        [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(-1.0, 1.0, 0.0)
        ]
    );
    assert_eq!(loaded.data_files, [dir.join("tri.obj")]);
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.contains("texture coordinates"))
    );
    let hit = loaded.scene.intersect_surfaces(
        &Ray::new(Vec3::new(-0.5, -0.5, 5.0), -Vec3::Z),
        Interval::POSITIVE,
    );
    assert_eq!(hit.map(|(h, _)| h.t), Some(5.0));

    // A mesh in LPS coordinates (as 3D Slicer exports them) turns into RAS+: x and y negated,
    // the triangles still facing out.
    let lps = scene_text("kind = \"mesh\"\nfile = \"tri.obj\"\ncoordinates = \"lps\"");
    let loaded = volray::io::scene_from_text(&path, &lps).unwrap();
    let Shape::Mesh(mesh) = &loaded.scene.objects()[0].shape else {
        panic!("not a mesh");
    };
    assert_eq!(
        mesh.positions(),
        [
            Vec3::ZERO,
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0)
        ]
    );
    assert_eq!(
        mesh.triangles(),
        [[0, 1, 2]],
        "a rotation by 180 degrees keeps the winding"
    );

    for (object, expect) in [
        ("kind = \"mesh\"", "object[0].file"),
        (
            "kind = \"mesh\"\nfile = \"tri.obj\"\ncoordinates = \"xyz\"",
            "s.toml:15: unknown variant `xyz`",
        ),
        ("kind = \"mesh\"\nfile = \"missing.obj\"", "missing.obj"),
        (
            "kind = \"mesh\"\nfile = \"tri.obj\"\nradius = 1.0",
            "object[0].radius",
        ),
        (
            "kind = \"sphere\"\nradius = 1.0\ncenter = [0.0, 0.0, 0.0]\nfile = \"tri.obj\"",
            "object[0].file",
        ),
        (
            "kind = \"mesh\"\nfile = \"tri.obj\"\ntransform = { scale = 0.0 }",
            "object[0].transform.scale",
        ),
    ] {
        let err = volray::io::scene_from_text(&path, &scene_text(object))
            .unwrap_err()
            .to_string();
        assert!(err.contains(expect), "{object}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "needs NumPy (examples/isosurface.py makes the mesh)"]
fn the_ct_head_bone_mesh_renders_inside_its_volume() {
    let status = std::process::Command::new("python3")
        .arg(repo().join("examples/isosurface.py"))
        .status()
        .expect("python3 runs");
    assert!(status.success(), "examples/isosurface.py failed");
    let mut loaded = volray::io::load_scene(&repo().join("examples/mesh-in-volume.toml")).unwrap();
    let Shape::Mesh(mesh) = &loaded.scene.objects()[1].shape else {
        panic!("object 1 is not the mesh");
    };
    assert!(
        mesh.triangles().len() > 100_000,
        "{} triangles",
        mesh.triangles().len()
    );
    // The bone mesh lies inside the volume's box.
    let volume = loaded.scene.volumes()[0].bounds();
    for p in mesh.positions() {
        assert!(
            p.cmpge(volume.min - 0.02).all() && p.cmple(volume.max + 0.02).all(),
            "{p}"
        );
    }
    loaded.scene.set_size(96, 96).unwrap();
    loaded.scene.set_channels(Channels {
        alpha: false,
        depth: true,
    });
    let (film, _) = render(&loaded.scene, RenderOptions::default(), &|_, _| {}).unwrap();
    // Bone-white pixels (the mesh) and the floor in front of it are both there.
    let bone = film
        .pixels()
        .iter()
        .filter(|c| c.min_element() > 0.45 && c.x - c.z < 0.2)
        .count();
    assert!(bone > 300, "only {bone} bone-white pixels");
    // The centre of the picture shows the skull (close), not the floor behind.
    let centre = film.depth().unwrap()[48 * 96 + 48];
    assert!(centre < 4.5, "depth at the centre {centre}");
}

#[test]
fn a_coarse_smooth_mesh_has_no_shadow_streaks_where_its_shading_sees_the_light() {
    // A 10-ring sphere lit from the side: its shading normals see the light past the flat
    // facets' own terminator, where shadow rays from the facets would meet the neighbouring
    // facets; started from the lifted point they do not.
    let light = volray::light::Light::Directional {
        direction: Vec3::new(-1.0, 0.3, -0.2).normalize(),
        color: Rgb::ONE,
    };
    let scene = Scene::builder(camera(), 64, 64)
        .ambient(Rgb::ZERO)
        .material(Material::lambert(Rgb::ONE))
        .light(light)
        .object(Object {
            shape: Shape::Mesh(Arc::new(sphere_mesh(Vec3::ZERO, 1.0, 10))),
            material: 0,
        })
        .channels(Channels {
            alpha: true,
            depth: false,
        })
        .build()
        .unwrap();
    let film = render(&scene, RenderOptions::default(), &|_, _| {})
        .unwrap()
        .0;
    let to_light = Vec3::new(1.0, -0.3, 0.2).normalize();
    let cam = camera();
    let (mut lit, mut dark) = (0, 0);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let i = (y * 64 + x) as usize;
            if film.alpha().unwrap()[i] < 1.0 {
                continue;
            }
            // The exact sphere's cosine at this pixel.
            let ray = cam.ray(
                2.0 * (x as f32 + 0.5) / 64.0 - 1.0,
                1.0 - 2.0 * (y as f32 + 0.5) / 64.0,
            );
            let Some(hit) = (Shape::Sphere {
                center: Vec3::ZERO,
                radius: 1.0,
            })
            .intersect(&ray, Interval::POSITIVE) else {
                continue;
            };
            let cos = hit.normal.dot(to_light);
            if cos > 0.02 {
                lit += 1;
                // Lit pixels shade within the facets' error of the sphere; a shadowed one is
                // black (no ambient light).
                if film.pixels()[i].x < 0.3 * cos {
                    dark += 1;
                }
            }
        }
    }
    assert!(lit > 300, "only {lit} lit pixels");
    assert_eq!(
        dark, 0,
        "{dark} of {lit} pixels facing the light are in shadow"
    );
}
