//! Sort-last rendering over ranks equals one process's render: the bricks of a k-d split,
//! each rendered on the global sample grid, composited by radix-k in visibility order, with
//! early termination kept exact, for 1, 2, 3, 4 and 8 ranks (threads of this process; the
//! same algorithm runs over MPI in the `volray` binary).

mod common;
use common::{max_difference, repo, scratch, shared_data};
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
    for name in ["hydrogen.toml", "fireball.toml", "spheres-in-volume.toml"] {
        let mut scene = load_scene(&repo().join("examples").join(name))
            .unwrap()
            .scene;
        // At this size a ray of the hydrogen view meets a cut where `t / step` and
        // `k * step` round apart, which once counted a sample in two bricks.
        scene.set_size(160, 160).unwrap();
        assert_split_renders_match(name, &scene, Accel::ALL, 1e-5);
    }
}

/// The Marschner-Lobb volume with opaque surfaces: a sphere through a face of its box, a
/// smaller one inside it and a floor below, lit by a light above (whose shadows the volume
/// grades on the floor and spheres) and a second one at the eye.
fn marschner_lobb_with_surfaces() -> Scene {
    marschner_lobb_with_surfaces_reflecting(0.0)
}

/// [`marschner_lobb_with_surfaces`] with spheres that mirror `reflect` of what they see.
fn marschner_lobb_with_surfaces_reflecting(reflect: f32) -> Scene {
    use volray::color::Rgb;
    use volray::geometry::Shape;
    use volray::material::{Material, SurfaceModel};
    use volray::scene::Object;
    let camera = perspective();
    let scene = marschner_lobb(VolumeShading::Phong, 0.9922, camera);
    let blue = Material {
        diffuse: Rgb::new(0.15, 0.3, 0.8),
        model: SurfaceModel::Phong {
            specular: Rgb::splat(0.5),
            shininess: 40.0,
        },
        reflect,
    };
    let floor = Material::lambert(Rgb::splat(0.6));
    let objects = [
        (Vec3::new(250.0, 160.0, 110.0), 55.0, 0),
        (Vec3::new(127.5, 127.5, 127.5), 35.0, 0),
    ]
    .map(|(center, radius, material)| Object {
        shape: Shape::Sphere { center, radius },
        material,
    });
    let plane = Object {
        shape: Shape::Plane {
            point: Vec3::new(0.0, 0.0, -30.0),
            normal: Vec3::Z,
        },
        material: 1,
    };
    let volume = scene.volumes()[0].clone();
    Scene::builder(camera, 96, 80)
        .ambient(Rgb::splat(0.1))
        .light(volray::light::Light::Point {
            position: Vec3::new(60.0, 200.0, 900.0),
            color: Rgb::splat(0.9),
        })
        .light(volray::light::Light::Point {
            position: camera.eye(),
            color: Rgb::splat(0.3),
        })
        .materials([blue, floor])
        .objects(objects.into_iter().chain([plane]))
        .volume(volume)
        .build()
        .unwrap()
}

#[test]
fn opaque_surfaces_in_and_through_a_split_volume_equal_one_process() {
    let scene = marschner_lobb_with_surfaces();
    assert!(check_scene(&scene).is_ok());
    // The volume's shadows fall on the surfaces: they are part of what the split must match.
    let mut clear = scene.clone();
    clear.volumes_mut()[0].set_density_scale(1e-6).unwrap();
    let shadowed = max_difference(&single(&scene, Accel::ALL), &single(&clear, Accel::ALL));
    assert!(shadowed > 0.1, "the volume casts no shadow ({shadowed})");
    for accel in [Accel::ALL, Accel::REFERENCE] {
        assert_split_renders_match("surfaces", &scene, accel, 1e-5);
    }
}

/// The depth channel of every rank count equals one process's, bit for bit, where both
/// find the same sample, and the image shows volume, surfaces and empty space in it; also
/// where the picture's rays are jittered or several a pixel, as the depth's are not.
#[test]
fn depth_channels_of_split_volumes_equal_one_process() {
    use volray::image::Channels;
    let with_depth = |mut scene: Scene| {
        scene.set_channels(Channels {
            alpha: false,
            depth: true,
        });
        scene
    };
    let alone = with_depth(marschner_lobb(
        VolumeShading::Emission,
        0.9922,
        perspective(),
    ));
    let surfaces = with_depth(marschner_lobb_with_surfaces());
    // A projection's depth is where the opacity its samples would composite to reaches one
    // half, as a composited volume's.
    let mut mip = marschner_lobb_with_surfaces();
    mip.volumes_mut()[0]
        .material_mut()
        .set_mode(volray::volume::VolumeMode::Mip);
    let jittered = |spp: u32| {
        let path = repo().join("examples/eroded-cube-jitter.toml");
        let mut scene = load_scene(&path).unwrap().scene;
        scene.set_size(96, 96).unwrap();
        scene.set_spp(spp).unwrap();
        with_depth(scene)
    };
    let scenes = [
        ("volume", alone),
        ("surfaces", surfaces),
        ("jittered", jittered(1)),
        ("jittered, 4 samples", jittered(4)),
        ("isosurfaces", with_depth(isosurfaces_with_surfaces(1.0))),
        (
            "translucent isosurfaces",
            with_depth(as_isosurfaces(marschner_lobb_with_surfaces(), [0.4, 0.7])),
        ),
        ("MIP", with_depth(mip)),
    ];
    for (name, scene) in scenes {
        assert!(check_scene(&scene).is_ok(), "{name}");
        for accel in [Accel::ALL, Accel::REFERENCE] {
            let one = single(&scene, accel);
            let one_depth = one.depth().unwrap();
            let finite = one_depth.iter().filter(|d| d.is_finite()).count();
            assert!(
                // The floor behind the spheres or the cube fills their view.
                finite > one_depth.len() / 4 && (name != "volume" || finite < one_depth.len()),
                "{name}: {finite} of {} pixels have a depth",
                one_depth.len()
            );
            // The volume puts the depth in front of the surfaces in many pixels.
            let bare = single(&without_volume(&scene), accel);
            let nearer = (one_depth.iter().zip(bare.depth().unwrap()))
                .filter(|(d, bare)| d < bare)
                .count();
            assert!(
                nearer > one_depth.len() / 10,
                "{name}: the volume is nearer than the surfaces in {nearer} pixels"
            );
            for ranks in RANKS {
                let (split, _) = render_local(&scene, ranks, options(accel)).unwrap();
                let depth = split.depth().expect("the split image has a depth channel");
                let differing = one_depth
                    .iter()
                    .zip(depth)
                    .filter(|(a, b)| a.to_bits() != b.to_bits())
                    .count();
                assert_eq!(differing, 0, "{name}, {ranks} ranks, {accel:?}");
                let d = max_difference(&one, &split);
                assert!(d <= 1e-5, "{name}, {ranks} ranks: colour differs by {d}");
            }
        }
    }
}

/// `scene` with its volume invisible: composited without attenuation.
fn without_volume(scene: &Scene) -> Scene {
    let mut scene = scene.clone();
    let volume = &mut scene.volumes_mut()[0];
    volume
        .material_mut()
        .set_mode(volray::volume::VolumeMode::Composite);
    volume.set_density_scale(0.0).unwrap();
    scene
}

#[test]
fn mirrors_in_and_through_a_split_volume_equal_one_process() {
    // The spheres' mirror rays start inside the volume and meet the bricks in their own
    // order; many terminate in the dense signal, where a brick marches them again behind
    // their front.
    let scene = marschner_lobb_with_surfaces_reflecting(0.6);
    let matte = marschner_lobb_with_surfaces_reflecting(0.0);
    let mirrored = max_difference(&single(&scene, Accel::ALL), &single(&matte, Accel::ALL));
    assert!(mirrored > 0.1, "the mirrors show nothing ({mirrored})");
    for accel in [Accel::ALL, Accel::REFERENCE] {
        assert_split_renders_match("mirrors", &scene, accel, 1e-5);
    }
}

#[test]
#[ignore = "needs NumPy (examples/isosurface.py makes the mesh)"]
fn the_shipped_mesh_in_a_volume_splits_as_one_process() {
    // The bone mesh of the CT head inside the translucent skin, over a floor the head
    // shadows: 221k triangles replicated on every rank.
    let dir = scratch("mesh");
    let mesh = dir.join("head-bone.obj");
    let status = std::process::Command::new("python3")
        .arg(repo().join("examples/isosurface.py"))
        .arg("-o")
        .arg(&mesh)
        .status()
        .expect("python3 runs");
    assert!(status.success(), "examples/isosurface.py failed");
    let path = repo().join("examples/mesh-in-volume.toml");
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "file = \"data/head-bone.obj\"",
        &format!("file = {:?}", mesh.to_str().unwrap()),
    );
    let mut scene = volray::io::scene_from_text(&path, &text).unwrap().scene;
    scene.set_size(120, 120).unwrap();
    assert_split_renders_match("mesh-in-volume", &scene, Accel::ALL, 1e-5);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "needs ../shared/data (the full-resolution CT head)"]
fn the_full_ct_head_example_splits_as_one_process() {
    let mut scene = load_scene(&repo().join("examples/cthead.toml"))
        .unwrap()
        .scene;
    scene.set_size(160, 128).unwrap();
    assert_split_renders_match("cthead.toml", &scene, Accel::ALL, 1e-5);
}

#[test]
fn scenes_beyond_one_composited_volume_are_refused_by_name() {
    let load = |name: &str| {
        load_scene(&repo().join("examples").join(name))
            .unwrap()
            .scene
    };
    for (name, refused) in [
        ("head-overlay.toml", "a scene of 2 volumes"),
        ("cloud.toml", "path tracing"),
    ] {
        let err = check_scene(&load(name)).unwrap_err().to_string();
        assert!(err.starts_with(refused), "{name}: {err}");
    }
    let mut scene = load("head.toml");
    scene.volumes_mut()[0]
        .material_mut()
        .set_shadows(volray::volume::ShadowMethod::Exact)
        .unwrap();
    let err = check_scene(&scene).unwrap_err().to_string();
    assert!(
        err.starts_with("self-shadowing by exact shadow rays"),
        "{err}"
    );
    let scene = as_isosurfaces(marschner_lobb_with_surfaces_reflecting(0.5), [1.0, 0.5]);
    let err = render_local(&scene, 2, options(Accel::ALL))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("isosurfaces with mirrors") && err.contains("not yet rendered split"),
        "{err}"
    );
}

/// The Marschner-Lobb volume of [`marschner_lobb_with_surfaces`] as two isosurfaces of
/// `opacity` (the field's lower and upper shells, a Phong and a Lambert material) among the
/// spheres, over the floor, lit by two point lights whose shadow rays cross the bricks.
fn isosurfaces_with_surfaces(opacity: f32) -> Scene {
    as_isosurfaces(marschner_lobb_with_surfaces(), [opacity; 2])
}

/// `scene`'s Marschner-Lobb volume as the two isosurfaces of [`isosurfaces_with_surfaces`],
/// the lower shell of `opacity[0]`, the upper of `opacity[1]`.
fn as_isosurfaces(mut scene: Scene, opacity: [f32; 2]) -> Scene {
    use volray::volume::{IsoSurface, VolumeMode};
    let material = scene.volumes_mut()[0].material_mut();
    material.set_mode(VolumeMode::Isosurface);
    let shells =
        [(90.0, 0, opacity[0]), (170.0, 1, opacity[1])].map(|(value, material, opacity)| {
            IsoSurface {
                value,
                material,
                opacity,
            }
        });
    material.set_isosurfaces(shells.to_vec()).unwrap();
    scene
}

#[test]
fn translucent_isosurfaces_split_equal_one_process() {
    // Every crossing a ray shows, in any brick, is shaded with the light through every brick
    // (the shells shadow each other, the spheres and the floor) and weighted by the
    // transmittance in front of it, the bricks' in front included.
    let translucent = as_isosurfaces(marschner_lobb_with_surfaces(), [0.4, 0.7]);
    assert!(check_scene(&translucent).is_ok());
    let opaque = isosurfaces_with_surfaces(1.0);
    let seen_through = max_difference(
        &single(&translucent, Accel::ALL),
        &single(&opaque, Accel::ALL),
    );
    assert!(
        seen_through > 0.1,
        "the shells hide as much ({seen_through})"
    );
    for accel in [Accel::ALL, Accel::REFERENCE] {
        assert_split_renders_match("translucent isosurfaces", &translucent, accel, 1e-5);
    }
    // A translucent shell over an opaque one, which ends the ray in whichever brick it lies.
    let over_opaque = as_isosurfaces(marschner_lobb_with_surfaces(), [0.5, 1.0]);
    assert_split_renders_match("translucent over opaque", &over_opaque, Accel::ALL, 1e-5);
    // A ray stops at the crossing where its opacity passes the termination, in the brick
    // where that is; the bricks behind count for nothing there.
    let mut stopping = translucent.clone();
    stopping.volumes_mut()[0]
        .material_mut()
        .set_termination(0.5)
        .unwrap();
    let stopped = max_difference(
        &single(&stopping, Accel::ALL),
        &single(&translucent, Accel::ALL),
    );
    assert!(
        stopped > 0.01,
        "the termination changes nothing ({stopped})"
    );
    assert_split_renders_match("terminating", &stopping, Accel::ALL, 1e-5);
    // Several samples per pixel, each sample's crossings on their own grid offset.
    let mut jittered = translucent.clone();
    jittered.volumes_mut()[0].material_mut().set_jitter(true);
    jittered.set_spp(4).unwrap();
    assert_split_renders_match("jittered", &jittered, Accel::ALL, 1e-5);
}

#[test]
fn opaque_isosurfaces_split_equal_one_process() {
    // Each brick finds the crossings in its part of the ray, a crossing between two bricks
    // by the brick behind (seeded with the sample before), and shades those nothing hides
    // with the light every brick lets through; the spheres and the floor are shadowed by the
    // isosurfaces across the bricks.
    let scene = isosurfaces_with_surfaces(1.0);
    assert!(check_scene(&scene).is_ok());
    for accel in [Accel::ALL, Accel::REFERENCE] {
        assert_split_renders_match("isosurfaces", &scene, accel, 1e-5);
    }
    // Several samples per pixel, each sample's crossings on their own grid offset.
    let mut jittered = scene.clone();
    jittered.volumes_mut()[0].material_mut().set_jitter(true);
    jittered.set_spp(4).unwrap();
    assert_split_renders_match("jittered isosurfaces", &jittered, Accel::ALL, 1e-5);
}

#[test]
fn several_samples_per_pixel_split_equal_one_process() {
    use volray::volume::VolumeMode;
    // Each sample's rays are composited through the bricks on their own, then averaged: the
    // volume alone, with surfaces and mirrors (whose rays leave each sample's own hit), and
    // projected, at a power of two and at a count that is not.
    let mut mip = marschner_lobb(VolumeShading::Emission, 0.9922, perspective());
    mip.volumes_mut()[0]
        .material_mut()
        .set_mode(VolumeMode::Mip);
    let scenes = [
        (
            "phong",
            marschner_lobb(VolumeShading::Phong, 0.9922, perspective()),
        ),
        ("mirrors", marschner_lobb_with_surfaces_reflecting(0.6)),
        ("MIP", mip),
    ];
    for (name, scene) in scenes {
        let one_sample = single(&scene, Accel::ALL);
        for spp in [3, 4] {
            let mut scene = scene.clone();
            scene.set_spp(spp).unwrap();
            assert!(check_scene(&scene).is_ok(), "{name}, {spp} spp");
            // The samples leave the pixel centre: the image is not the one-sample image.
            let moved = max_difference(&one_sample, &single(&scene, Accel::ALL));
            assert!(
                moved > 0.01,
                "{name}, {spp} spp: as at one sample ({moved})"
            );
            let name = format!("{name}, {spp} samples per pixel");
            assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        }
    }
}

#[test]
fn the_shipped_self_shadowed_examples_split_as_one_process() {
    // Self-shadowed through a light grid over a floor they shadow: the CT head cut away by a
    // clip plane (head) or cropped (fence), and the procedural eroded cube, also at its
    // shipped 16 jittered samples per pixel.
    for (name, size) in [
        ("head.toml", (120, 100)),
        ("head-fence.toml", (120, 100)),
        ("eroded-cube.toml", (120, 100)),
        ("eroded-cube-jitter.toml", (64, 64)),
    ] {
        let mut scene = load_scene(&repo().join("examples").join(name))
            .unwrap()
            .scene;
        scene.set_size(size.0, size.1).unwrap();
        assert_split_renders_match(name, &scene, Accel::ALL, 1e-5);
    }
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
    // An orthographic view along the cut plane of two bricks whose middle row of rays lies
    // exactly in it: slab clipping alone keeps those rays in both.
    let probe = marschner_lobb(VolumeShading::Emission, 0.999, perspective());
    let lattice = *probe.volumes()[0].lattice();
    let split = volray::volume::KdSplit::new(lattice.dims(), 2).unwrap();
    let [below, above] = [split.bricks()[0], split.bricks()[1]];
    let axis = (0..3).find(|&a| above.lo[a] > 0).unwrap();
    assert_eq!(below.hi[axis], above.lo[axis]);
    let unit = |a: usize| Vec3::from_array(std::array::from_fn(|i| f32::from(i == a)));
    // The eye looks along the next axis and rows of the image run along the one after, so
    // the middle row lies in the plane.
    let (view, up) = (unit((axis + 1) % 3), unit(axis));
    let centre = Vec3::splat(127.5) * (Vec3::ONE - unit(axis))
        + unit(axis) * (above.lo[axis] as f32 * lattice.cellsize()[axis]);
    let eye = centre + view * 700.0;
    let camera = Camera::orthographic(eye, centre, up, 150.0, 1.0).unwrap();
    let mut scene = marschner_lobb(VolumeShading::Emission, 0.999, camera);
    // An odd height puts the middle row's rays through the eye exactly; a thin medium keeps
    // the rays from terminating, which would hide a second march.
    scene.set_size(41, 97).unwrap();
    scene.volumes_mut()[0].set_density_scale(0.02).unwrap();
    assert_split_renders_match("rays in the cut plane", &scene, Accel::ALL, 1e-5);
}

/// Each rank's scene built with only its brick of each volume read, the value range agreed
/// over the ranks as the MPI front end does: the smallest low and largest high of the bricks',
/// over which each brick spreads a classification that spans the range.
fn brick_scenes(path: &std::path::Path, ranks: usize) -> Vec<Scene> {
    use volray::io::scene_build::{BrickPart, BuildOptions, load_scene_with};
    use volray::render::sort_last::GHOST_LAYERS;
    let build = |rank| {
        let options = BuildOptions {
            brick: Some(BrickPart {
                rank,
                ranks,
                ghost: GHOST_LAYERS,
            }),
        };
        load_scene_with(path, &options).unwrap()
    };
    let first: Vec<_> = (0..ranks).map(build).collect();
    let volumes = first[0].value_ranges.len();
    let agreed: Vec<Option<(f32, f32)>> = (0..volumes)
        .map(|v| {
            first
                .iter()
                .filter_map(|l| l.value_ranges[v].values)
                .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
        })
        .collect();
    first
        .into_iter()
        .map(|mut l| {
            l.classify_over(path, &agreed).unwrap();
            l.scene
        })
        .collect()
}

#[test]
fn bricks_read_from_volume_files_render_as_the_whole_volume() {
    use volray::io::scene_build::load_scene_with;
    use volray::render::sort_last::{GHOST_LAYERS, render_bricks_local};
    use volray::volume::{Grid, KdSplit, VoxelData};
    let dir = scratch("bricks");
    // Marschner-Lobb as u16 (values 0 .. 63750, so a preset over the data's range differs
    // per brick unless the range is agreed), on a lattice of unequal sides.
    let ml = marschner_lobb_u8(41)
        .window([0, 2, 5], [41, 37, 33])
        .unwrap();
    let VoxelData::U8(grid) = &ml else {
        panic!("u8")
    };
    let values: Vec<u16> = grid.data().iter().map(|&v| u16::from(v) * 250).collect();
    let data = VoxelData::U16(Grid::new([41, 37, 33], values.clone()).unwrap());
    let be: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
    std::fs::write(dir.join("ml.raw"), &be).unwrap();
    volray::io::nrrd::write_nrrd(&dir.join("ml.nrrd"), &data, Vec3::new(1.0, 1.2, 0.9)).unwrap();
    let mut mha = b"ObjectType = Image\nNDims = 3\nDimSize = 41 37 33\nElementType = MET_USHORT\n\
                    BinaryDataByteOrderMSB = True\nElementSpacing = 1.1 1 0.8\n\
                    Offset = 3 -2 1\nElementDataFile = LOCAL\n"
        .to_vec();
    mha.extend(&be);
    std::fs::write(dir.join("ml.mha"), &mha).unwrap();
    volray::io::npy::write_npy(&dir.join("ml.npy"), &data).unwrap();
    let mut vtk = b"# vtk DataFile Version 3.0\nml\nBINARY\nDATASET STRUCTURED_POINTS\n\
                    DIMENSIONS 41 37 33\nSPACING 1 0.9 1.2\nORIGIN 0 0 0\nPOINT_DATA 50061\n\
                    SCALARS ml unsigned_short\nLOOKUP_TABLE default\n"
        .to_vec();
    vtk.extend(&be);
    std::fs::write(dir.join("ml.vtk"), &vtk).unwrap();
    let le: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    let mut vti = b"<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\">\n\
                    <ImageData WholeExtent=\"0 40 0 36 0 32\" Origin=\"0 0 0\" Spacing=\"0.9 1 1.2\">\n\
                    <Piece Extent=\"0 40 0 36 0 32\">\n<PointData>\n\
                    <DataArray type=\"UInt16\" Name=\"ml\" format=\"appended\" offset=\"0\"/>\n\
                    </PointData>\n</Piece>\n</ImageData>\n<AppendedData encoding=\"raw\">\n_"
        .to_vec();
    vti.extend((le.len() as u32).to_le_bytes());
    vti.extend(&le);
    vti.extend(b"\n</AppendedData>\n</VTKFile>\n");
    std::fs::write(dir.join("ml.vti"), &vti).unwrap();
    // The same values as ascii numbers, a few a line.
    let numbers: String = values
        .iter()
        .enumerate()
        .map(|(i, v)| format!("{v}{}", if i % 7 == 6 { '\n' } else { ' ' }))
        .collect();
    let nrrd = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 41 37 33\nencoding: ascii\n\n";
    std::fs::write(dir.join("ascii.nrrd"), format!("{nrrd}{numbers}")).unwrap();
    let mha = "ObjectType = Image\nNDims = 3\nDimSize = 41 37 33\nElementType = MET_USHORT\n\
               BinaryData = False\nElementDataFile = LOCAL\n";
    std::fs::write(dir.join("ascii.mha"), format!("{mha}{numbers}")).unwrap();
    let vtk = "# vtk DataFile Version 3.0\nml\nASCII\nDATASET STRUCTURED_POINTS\n\
               DIMENSIONS 41 37 33\nSPACING 1 1 1\nORIGIN 0 0 0\nPOINT_DATA 50061\n\
               SCALARS ml unsigned_short\nLOOKUP_TABLE default\n";
    std::fs::write(dir.join("ascii.vtk"), format!("{vtk}{numbers}")).unwrap();
    let vti = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\">\n\
         <ImageData WholeExtent=\"0 40 0 36 0 32\" Origin=\"0 0 0\" Spacing=\"1 1 1\">\n\
         <Piece Extent=\"0 40 0 36 0 32\">\n<PointData>\n\
         <DataArray type=\"UInt16\" Name=\"ml\" format=\"ascii\">\n{numbers}</DataArray>\n\
         </PointData>\n</Piece>\n</ImageData>\n</VTKFile>\n"
    );
    std::fs::write(dir.join("ascii.vti"), vti).unwrap();
    // A brick parses the numbers up to its last only: with the file's last number spoiled,
    // the front brick of two still reads, the whole does not.
    for name in ["ascii.nrrd", "ascii.mha", "ascii.vtk", "ascii.vti"] {
        use volray::io::volume_file::{ReadOptions, read_volume};
        use volray::io::window::BrickOf;
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let last = text.rfind(char::is_numeric).unwrap();
        let at = text[..last].rfind(char::is_whitespace).unwrap() + 1;
        let spoiled = dir.join(format!("spoiled-{name}"));
        std::fs::write(&spoiled, format!("{}x{}", &text[..at], &text[at + 1..])).unwrap();
        let brick = BrickOf {
            rank: 0,
            ranks: 2,
            ghost: 2,
            flip: [false; 3],
        };
        let front = ReadOptions {
            brick: Some(brick),
            ..ReadOptions::default()
        };
        read_volume(&spoiled, &front).unwrap_or_else(|e| panic!("{name}: {e}"));
        let e = read_volume(&spoiled, &ReadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("is not a number"), "{name}: {e}");
    }
    let view = "[image]\nwidth = 72\nheight = 60\n[camera]\nkind = \"perspective\"\n\
                eye = [1.3, 0.8, 1.5]\nlookat = [0.0, 0.0, 0.0]\nfov = 40.0\n\
                [[light]]\nkind = \"headlight\"\n";
    let scenes = [
        (
            "raw, flipped on x and z, a preset over the data's range",
            "[[volume]]\ndata = \"ml.raw\"\ndims = [41, 37, 33]\ntype = \"u16\"\n\
             endian = \"big\"\nflip = [true, false, true]\ncolormap = \"fire\"\n\
             shading = \"phong\"\n",
        ),
        (
            "NRRD placed by its header, flipped on y, a colormap file",
            "[[volume]]\ndata = \"ml.nrrd\"\nflip = [false, true, false]\n\
             colormap = [[0.0, 0.0, 0.0, 0.0, 0.0], [20000.0, 1.0, 0.6, 0.2, 4.0], \
             [63750.0, 0.9, 0.9, 1.0, 20.0]]\nshading = \"lambert\"\n",
        ),
        (
            "MetaImage placed by its header (LPS), streamed",
            "[[volume]]\ndata = \"ml.mha\"\ncolormap = \"fire\"\nshading = \"phong\"\n",
        ),
        (
            "legacy VTK, binary, streamed",
            "[[volume]]\ndata = \"ml.vtk\"\ncolormap = \"fire\"\nshading = \"lambert\"\n",
        ),
        (
            "VTI, appended raw, streamed",
            "[[volume]]\ndata = \"ml.vti\"\ncolormap = \"fire\"\nshading = \"phong\"\n",
        ),
        (
            "ascii NRRD, parsed to the brick's last number",
            "[[volume]]\ndata = \"ascii.nrrd\"\ncolormap = \"fire\"\nshading = \"phong\"\n",
        ),
        (
            "ascii MetaImage, parsed to the brick's last number",
            "[[volume]]\ndata = \"ascii.mha\"\ncolormap = \"fire\"\n",
        ),
        (
            "ascii legacy VTK, parsed to the brick's last number",
            "[[volume]]\ndata = \"ascii.vtk\"\nflip = [true, false, false]\ncolormap = \"fire\"\n",
        ),
        (
            "ascii VTI, parsed to the brick's last number",
            "[[volume]]\ndata = \"ascii.vti\"\ncolormap = \"fire\"\nshading = \"lambert\"\n",
        ),
        (
            "NumPy array, streamed",
            "[[volume]]\ndata = \"ml.npy\"\nflip = [false, true, false]\ncolormap = \"fire\"\n",
        ),
        // Steps whose reach along the finest axis only the file's spacing tells: the bricks
        // are read again with as many ghost layers as it takes.
        (
            "NRRD of unequal cells, pre-integrated at two cells a step",
            "[[volume]]\ndata = \"ml.nrrd\"\n\
             colormap = [[0.0, 0.0, 0.0, 0.0, 0.0], [20000.0, 1.0, 0.6, 0.2, 0.5], \
             [63750.0, 0.9, 0.9, 1.0, 2.0]]\nshading = \"lambert\"\n\
             preintegrated = true\ncell_step = 2.0\n",
        ),
        (
            "NRRD of unequal cells, an isosurface at a world step",
            "[[volume]]\ndata = \"ml.nrrd\"\ncolormap = \"grey\"\nmode = \"isosurface\"\n\
             iso = [30000.0]\n\
             world_step = 0.06\n",
        ),
    ];
    for (name, volume) in scenes {
        let path = dir.join("scene.toml");
        std::fs::write(&path, format!("{view}{volume}")).unwrap();
        let whole = load_scene(&path).unwrap().scene;
        let one = single(&whole, Accel::ALL);
        let brightest = one
            .pixels()
            .iter()
            .map(|p| p.max_element())
            .fold(0.0, f32::max);
        assert!(brightest > 0.1, "{name}: the image is nearly black");
        for ranks in [2, 3, 4, 8] {
            let scenes = brick_scenes(&path, ranks);
            // Each brick read from the file is the whole volume's brick, voxel for voxel.
            let split = KdSplit::new(whole.volumes()[0].lattice().dims(), ranks).unwrap();
            let ghost = whole.volumes()[0].brick_ghost(GHOST_LAYERS);
            for (rank, s) in scenes.iter().enumerate() {
                let expected = whole.volumes()[0]
                    .brick(&split.bricks()[rank], ghost)
                    .unwrap();
                let got = &s.volumes()[0];
                assert_eq!(
                    got.data(),
                    expected.data(),
                    "{name}: rank {rank} of {ranks}"
                );
                assert_eq!(got.lattice(), expected.lattice(), "{name}: rank {rank}");
                assert_eq!(got.whole_lattice(), whole.volumes()[0].lattice());
            }
            let (image, _) = render_bricks_local(scenes, options(Accel::ALL)).unwrap();
            let d = max_difference(&one, &image);
            assert!(d <= 1e-5, "{name}, {ranks} ranks: differs by {d}");
        }
        // The preset spans the whole volume's range only when the ranks agree on it.
        if name.starts_with("raw") {
            use volray::io::scene_build::{BrickPart, BuildOptions};
            let alone = BuildOptions {
                brick: Some(BrickPart {
                    rank: 0,
                    ranks: 8,
                    ghost: GHOST_LAYERS,
                }),
            };
            let loaded = load_scene_with(&path, &alone).unwrap();
            assert!(loaded.value_ranges[0].fitted.is_some());
            let brick_range = loaded.value_ranges[0].values.unwrap();
            assert!(brick_range != whole.volumes()[0].data().value_range().unwrap());
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "needs ../shared/data (the CT DICOM series)"]
fn a_dicom_series_read_brick_by_brick_renders_as_the_whole_series() {
    // Each rank opens only the slices its brick spans and keeps its rows and columns of each.
    let series = shared_data().join("dicom_ct_series");
    let keys = "colormap = \"ct-skin-bone\"\nshading = \"phong\"\n";
    assert_file_bricks_render_as_whole("dicom", &series, keys);
}

#[test]
fn a_nanovdb_grid_read_brick_by_brick_renders_as_the_whole_grid() {
    // Each rank densifies only its brick of the sparse grid.
    let cloud = repo().join("examples/data/teapot_cloud.nvdb");
    let keys = "colormap = [[0.0, 0.0, 0.0, 0.0, 0.0], [50.0, 0.9, 0.9, 1.0, 40.0]]\n\
                shading = \"lambert\"\n";
    assert_file_bricks_render_as_whole("nanovdb", &cloud, keys);
}

/// Asserts that the volume at `data` (with the scene keys `keys`), seen from above and in
/// front, renders from 2, 3, 4 and 8 bricks read from the file as from the whole volume, each
/// rank holding about its share of the voxels.
fn assert_file_bricks_render_as_whole(name: &str, data: &std::path::Path, keys: &str) {
    use volray::render::sort_last::render_bricks_local;
    let dir = scratch(&format!("{name}-bricks"));
    let path = dir.join("scene.toml");
    let scene = format!(
        "[image]\nwidth = 64\nheight = 56\n[camera]\nkind = \"perspective\"\n\
         eye = [2.6, -3.6, 1.6]\nlookat = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov = 36.0\n\
         [[light]]\nkind = \"headlight\"\n\
         [[volume]]\ndata = {:?}\ncenter = [0.0, 0.0, 0.0]\nsize = 2.0\n{keys}",
        data.display().to_string()
    );
    std::fs::write(&path, scene).unwrap();
    let whole = load_scene(&path).unwrap().scene;
    let one = single(&whole, Accel::ALL);
    let lit = one
        .pixels()
        .iter()
        .filter(|p| p.max_element() > 0.1)
        .count();
    assert!(
        lit > one.pixels().len() / 20,
        "{name}: {lit} pixels lit: the volume is not seen"
    );
    for ranks in [2, 3, 4, 8] {
        let scenes = brick_scenes(&path, ranks);
        let voxels = |s: &Scene| s.volumes()[0].lattice().dims().iter().product::<usize>();
        let held = scenes.iter().map(voxels).max().unwrap();
        let share = held as f64 / voxels(&whole) as f64;
        assert!(
            share < 1.2 / ranks as f64,
            "{name}, {ranks} ranks: a rank holds {share} of the voxels"
        );
        let (image, _) = render_bricks_local(scenes, options(Accel::ALL)).unwrap();
        let d = max_difference(&one, &image);
        assert!(d <= 1e-5, "{name}, {ranks} ranks: differs by {d}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn projections_split_equal_one_process() {
    use volray::volume::{ClipPlane, ClipSphere, VolumeMode};
    // The maximum, minimum and mean of the samples along each ray, merged over the bricks in
    // any order; with and without a cut-away (whose kept chord each brick measures).
    for mode in [VolumeMode::Mip, VolumeMode::Minip, VolumeMode::Average] {
        for cut in [false, true] {
            let mut scene = marschner_lobb(VolumeShading::Emission, 0.9922, perspective());
            let material = scene.volumes_mut()[0].material_mut();
            material.set_mode(mode);
            if cut {
                let n = Vec3::new(1.0, 1.0, 0.3).normalize();
                material.set_clip(vec![ClipPlane::new(n, n.dot(Vec3::splat(140.0))).unwrap()]);
                material.set_clip_sphere(Some(
                    ClipSphere::new(Vec3::new(90.0, 120.0, 200.0), 60.0).unwrap(),
                ));
            }
            let name = format!("{mode:?}, cut {cut}");
            assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        }
    }
    let mut scene = marschner_lobb(VolumeShading::Emission, 0.9922, perspective());
    scene.volumes_mut()[0]
        .material_mut()
        .set_mode(VolumeMode::Mip);
    assert_split_renders_match("MIP, reference path", &scene, Accel::REFERENCE, 1e-5);
}

#[test]
fn projections_with_opaque_surfaces_split_equal_one_process() {
    use volray::volume::VolumeMode;
    // The surfaces end each brick's projection where they end one process's (a sphere inside
    // the volume, one through its face), and are shaded behind the merged layer with the
    // light the bricks let through to them (the floor under the volume's shadow).
    for mode in [VolumeMode::Mip, VolumeMode::Minip, VolumeMode::Average] {
        let mut scene = marschner_lobb_with_surfaces();
        scene.volumes_mut()[0].material_mut().set_mode(mode);
        assert!(check_scene(&scene).is_ok(), "{mode:?}");
        let name = format!("{mode:?} with surfaces");
        assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        if mode == VolumeMode::Mip {
            assert_split_renders_match(&name, &scene, Accel::REFERENCE, 1e-5);
            let mut scene = scene.clone();
            scene.set_spp(3).unwrap();
            assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        }
    }
}

#[test]
fn projections_with_mirrors_split_equal_one_process() {
    use volray::volume::VolumeMode;
    // Each mirror ray (from a sphere inside the volume, one through its face) is projected
    // through the bricks in its own direction, merged, and shaded where it ends.
    for mode in [VolumeMode::Mip, VolumeMode::Minip, VolumeMode::Average] {
        let projecting = |reflect: f32| {
            let mut scene = marschner_lobb_with_surfaces_reflecting(reflect);
            scene.volumes_mut()[0].material_mut().set_mode(mode);
            scene
        };
        let (scene, matte) = (projecting(0.6), projecting(0.0));
        assert!(check_scene(&scene).is_ok(), "{mode:?}");
        let mirrored = max_difference(&single(&scene, Accel::ALL), &single(&matte, Accel::ALL));
        assert!(
            mirrored > 0.1,
            "{mode:?}: the mirrors show nothing ({mirrored})"
        );
        let name = format!("{mode:?} with mirrors");
        assert_split_renders_match(&name, &scene, Accel::ALL, 1e-5);
        if mode == VolumeMode::Mip {
            assert_split_renders_match(&name, &scene, Accel::REFERENCE, 1e-5);
        }
    }
}

#[test]
fn preintegrated_volumes_split_equal_one_process() {
    use volray::color::Rgb;
    use volray::geometry::Shape;
    use volray::material::Material;
    use volray::scene::Object;
    use volray::volume::ShadowMethod;
    // Each brick's first sample stands for the segment from the sample before it, which lies
    // in the brick in front: read from ghost layers grown with the step (two cells in the
    // shipped shells, 3.7 along the CT head's slices at cell_step 2).
    let load = |name: &str| {
        load_scene(&repo().join("examples").join(name))
            .unwrap()
            .scene
    };
    let mut shells = load("shells-preintegrated.toml");
    shells.set_size(120, 120).unwrap();
    for accel in [Accel::ALL, Accel::REFERENCE] {
        assert_split_renders_match("shells", &shells, accel, 1e-5);
    }
    // Self-shadowed (light grids, whose shadow rays cross the bricks as segments too) over a
    // floor the shells shadow.
    let mut volume = shells.volumes()[0].clone();
    let material = volume.material_mut();
    material.set_shading(VolumeShading::PhongShadowed);
    let grid = ShadowMethod::Grid { dims: [24, 24, 24] };
    material.set_shadows(grid).unwrap();
    let floor = Object {
        shape: Shape::Plane {
            point: Vec3::new(0.0, 0.0, -1.05),
            normal: Vec3::Z,
        },
        material: 0,
    };
    let shadowed = Scene::builder(*shells.camera(), 120, 120)
        .ambient(Rgb::splat(0.2))
        .lights(shells.lights().to_vec())
        .materials([Material::lambert(Rgb::splat(0.7))])
        .objects([floor])
        .volume(volume)
        .build()
        .unwrap();
    assert_split_renders_match("shadowed shells", &shadowed, Accel::ALL, 1e-5);
    // The CT head's cells are 3.2 x 3.2 x 1.5 mm: the step reaches furthest along z.
    let path = repo().join("examples/head.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let pre = "cell_step = 2.0\npreintegrated = true";
    assert_eq!(text.matches("cell_step = 0.25").count(), 1);
    let text = text.replace("cell_step = 0.25", pre);
    let mut head = volray::io::scene_build::scene_from_text(&path, &text)
        .unwrap()
        .scene;
    head.set_size(120, 100).unwrap();
    assert_split_renders_match("pre-integrated head", &head, Accel::ALL, 1e-5);
}

#[test]
fn preintegrated_bricks_without_the_ghost_layers_their_step_needs_are_refused() {
    use volray::render::sort_last::{GHOST_LAYERS, render_bricks_local};
    use volray::volume::KdSplit;
    let scene = load_scene(&repo().join("examples/shells-preintegrated.toml"))
        .unwrap()
        .scene;
    let whole = &scene.volumes()[0];
    let split = KdSplit::new(whole.lattice().dims(), 2).unwrap();
    let scenes: Vec<Scene> = split
        .bricks()
        .iter()
        .map(|cells| {
            let mut s = scene.clone();
            s.volumes_mut()[0] = whole.brick(cells, GHOST_LAYERS).unwrap();
            s
        })
        .collect();
    let err = render_bricks_local(scenes, options(Accel::ALL))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("pre-integration at a step of 2.0") && err.contains("ghost layers"),
        "{err}"
    );
}
