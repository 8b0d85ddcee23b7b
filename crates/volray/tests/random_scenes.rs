//! Property: any small valid scene (volumes of every shading, surfaces, lights, ray casting or
//! path tracing, an environment) renders without a NaN or infinite pixel, and gives the same
//! bytes with 1 and 2 threads. Scenes are drawn as scene-file text, so the parser and the
//! builder are exercised with the renderer.

use proptest::prelude::*;
use std::path::Path;
use volray::io::scene_from_text;
use volray::render::{RenderOptions, render};

fn number(lo: f32, hi: f32) -> impl Strategy<Value = f32> {
    lo..hi
}

fn vector(lo: f32, hi: f32) -> impl Strategy<Value = String> {
    (number(lo, hi), number(lo, hi), number(lo, hi))
        .prop_map(|(x, y, z)| format!("[{x}, {y}, {z}]"))
}

const DENSITIES: [&str; 6] = [
    "smoothstep(0, 0.1, sphere(0.8))",
    "smoothstep(0, 0.05, box(0.7)) * (0.5 + 0.5 * fbm(3, 3))",
    "smoothstep(0, 0.1, torus(0.5, 0.3))",
    "clamp(1 - r, 0, 1) * turbulence(2, 2)",
    "x * y + z",
    "1e38 * 1e38 - 1e38 * 1e38",
];

const COLORMAPS: [&str; 4] = ["grey", "fire", "ct-bone", "ct-skin-bone"];

/// The shadings of ray casting; path-traced scenes have only `scatter` volumes.
const SHADINGS: [&str; 4] = ["emission", "lambert", "phong", "phong-shadowed"];

/// One `[[volume]]` table: a hypertexture in the half-space x < 0 (`side` -1) or x > 0 (+1),
/// so that two never overlap.
fn volume(side: f32, path_traced: bool) -> impl Strategy<Value = String> {
    (
        0..DENSITIES.len(),
        0..COLORMAPS.len(),
        0..SHADINGS.len(),
        (2usize..9, 2usize..9, 2usize..9),
        number(0.2, 0.9),
        number(0.1, 2.0),
        number(0.0, 20.0),
        any::<bool>(),
        0u32..4,
    )
        .prop_map(
            move |(d, c, s, (nx, ny, nz), size, step, density_scale, exact, seed)| {
                let shading = if path_traced { "scatter" } else { SHADINGS[s] };
                let shadows = if shading == "phong-shadowed" && exact {
                    "shadows = \"exact\"\n"
                } else {
                    ""
                };
                format!(
                    "\n[[volume]]\ndensity = \"{}\"\nresolution = [{nx}, {ny}, {nz}]\nseed = {seed}\n\
                     center = [{}, 0.0, 0.0]\nsize = {size}\ncolormap = \"{}\"\nshading = \"{shading}\"\n\
                     cell_step = {step}\ndensity_scale = {density_scale}\n{shadows}",
                    DENSITIES[d],
                    side * 1.0,
                    COLORMAPS[c],
                )
            },
        )
}

fn object() -> impl Strategy<Value = String> {
    prop_oneof![
        (vector(-2.0, 2.0), number(0.05, 1.0)).prop_map(|(c, r)| format!(
            "\n[[object]]\nkind = \"sphere\"\ncenter = {c}\nradius = {r}\n"
        )),
        number(-3.0, -1.0).prop_map(|z| format!(
            "\n[[object]]\nkind = \"plane\"\npoint = [0.0, 0.0, {z}]\nnormal = [0.0, 0.3, 1.0]\n"
        )),
        (vector(-2.0, 2.0), number(0.1, 1.0)).prop_map(|(a, h)| format!(
            "\n[[object]]\nkind = \"triangle\"\na = {a}\nb = [{h}, 0.0, -2.5]\nc = [0.0, {h}, -2.6]\n"
        )),
    ]
}

fn light() -> impl Strategy<Value = String> {
    prop_oneof![
        (vector(-3.0, 3.0), number(0.0, 5.0)).prop_map(|(p, e)| format!(
            "\n[[light]]\nkind = \"point\"\nposition = {p}\ncolor = [{e}, {e}, {e}]\n"
        )),
        (vector(-1.0, 1.0), number(0.0, 5.0)).prop_map(|(d, e)| format!(
            "\n[[light]]\nkind = \"directional\"\ndirection = {d}\ncolor = [{e}, {e}, {e}]\n"
        )),
    ]
}

/// A whole scene, ray cast or path traced (then with a `[path]` table, scattering volumes
/// and maybe an environment).
fn scene() -> impl Strategy<Value = String> {
    any::<bool>().prop_flat_map(|path_traced| {
        (
            (2u32..10, 2u32..10),
            (number(-1.0, 1.0), number(-1.0, 1.0), number(2.5, 6.0)),
            number(20.0, 80.0),
            prop::option::of(volume(-1.0, path_traced)),
            prop::option::of(volume(1.0, path_traced)),
            prop::collection::vec(object(), 0..3),
            prop::collection::vec(light(), 0..3),
            (1u32..3, 1u32..8, any::<u32>()),
            prop::option::of(number(0.0, 2.0)),
        )
            .prop_map(
                move |((w, h), (ex, ey, ez), fov, left, right, objects, lights, path, sky)| {
                    let mut text = format!(
                        "[image]\nwidth = {w}\nheight = {h}\n\n[camera]\nkind = \"perspective\"\n\
                         eye = [{ex}, {ey}, {ez}]\nlookat = [0.0, 0.0, 0.0]\nfov = {fov}\n"
                    );
                    for v in [left, right].into_iter().flatten() {
                        text += &v;
                    }
                    text += &objects.concat();
                    text += &lights.concat();
                    if path_traced {
                        let (spp, depth, seed) = path;
                        text +=
                            &format!("\n[path]\nspp = {spp}\nmax_depth = {depth}\nseed = {seed}\n");
                        if let Some(e) = sky {
                            text += &format!(
                                "\n[environment]\nkind = \"constant\"\ncolor = [{e}, {e}, {e}]\n"
                            );
                        }
                    }
                    text
                },
            )
    })
}

proptest! {
    // No failure file in the source tree: a failing case prints its scene in full.
    #![proptest_config(ProptestConfig {
        cases: 1000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_scenes_render_finite_and_the_same_with_1_and_2_threads(text in scene()) {
        let loaded = match scene_from_text(Path::new("random.toml"), &text) {
            Ok(loaded) => loaded,
            Err(e) => return Err(TestCaseError::fail(format!("invalid scene: {e}\n{text}"))),
        };
        let image = |threads| {
            render(&loaded.scene, RenderOptions { threads, ..RenderOptions::default() }, &|_, _| {})
                .unwrap()
                .0
        };
        let (one, two) = (image(1), image(2));
        prop_assert!(
            one.pixels().iter().all(|p| p.is_finite()),
            "a non-finite pixel:\n{}", text
        );
        let bits = |i: &volray::image::Image| -> Vec<u32> {
            i.pixels().iter().flat_map(|p| p.to_array()).map(f32::to_bits).collect()
        };
        prop_assert!(bits(&one) == bits(&two), "1 and 2 threads differ:\n{}", text);
    }
}
