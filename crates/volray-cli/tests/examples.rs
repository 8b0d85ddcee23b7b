//! Every example scene renders, and the pictures are not blank.

mod common;
use common::*;

/// Renders `name` at 64x64 and returns the PFM pixels; the report must be printed.
fn render_example_64(name: &str) -> Vec<[f32; 3]> {
    // Path-traced examples at 4 samples per pixel (the option is ignored by ray casting).
    let (run, pixels) = render_example(name, 64, &["--spp", "4"]);
    let report = String::from_utf8_lossy(&run.stdout);
    assert!(
        report.contains("volume samples") || report.contains("path tracing"),
        "{name}: no report: {report}"
    );
    pixels
}

/// Luminance spread of an image: a blank (single-colour) image has none.
fn spread(pixels: &[[f32; 3]]) -> f32 {
    let lum: Vec<f32> = pixels
        .iter()
        .map(|p| 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2])
        .collect();
    lum.iter().cloned().fold(f32::MIN, f32::max) - lum.iter().cloned().fold(f32::MAX, f32::min)
}

#[test]
fn shipped_examples_render_with_content() {
    for name in [
        "head",
        "hydrogen",
        "spheres-in-volume",
        "cloud",
        "eroded-cube",
        "fireball",
        "cloud-puff",
        "head-fence",
        "eroded-cube-jitter",
        "head-overlay",
        "shells-preintegrated",
    ] {
        let pixels = render_example_64(name);
        assert!(spread(&pixels) > 0.2, "{name} looks blank");
    }
}

#[test]
#[ignore = "needs ../shared"]
fn full_ct_head_example_renders() {
    shared_data();
    assert!(spread(&render_example_64("cthead")) > 0.2);
}

#[test]
fn volume_shows_in_front_of_the_background() {
    // The head example's centre pixel is the head, brighter than the floor/background colour.
    let pixels = render_example_64("head");
    let centre = pixels[32 * 64 + 28];
    let corner = pixels[0];
    assert!(centre != corner);
}

#[test]
fn documentation_scenes_render_with_content() {
    // The building-block pictures of docs/hypertextures.md come from these scenes.
    let dir = repo().join("docs/scenes");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = scratch(&format!("doc-{}", count)).join("out.pfm");
            let run = render_to(&path, &out, &["--width", "48", "--height", "48", "-q"]);
            assert!(
                run.status.success(),
                "{}: {}",
                path.display(),
                String::from_utf8_lossy(&run.stderr)
            );
            let (_, _, pixels) = read_pfm(&out);
            assert!(spread(&pixels) > 0.2, "{} looks blank", path.display());
            count += 1;
        }
    }
    assert_eq!(count, 4, "docs/scenes should hold the four building blocks");
}

#[test]
#[ignore = "needs ../shared"]
fn mode_pictures_render_with_content() {
    // The pictures of docs/modes.md that read ../shared/data.
    shared_data();
    let scenes = [
        "docs/scenes/shared/engine-isosurfaces.toml",
        "docs/scenes/shared/cthead-capped.toml",
        "bench/mr-mip.toml",
        "bench/cthead-mip.toml",
        "bench/cthead-iso.toml",
    ];
    for (i, scene) in scenes.iter().enumerate() {
        let out = scratch(&format!("mode-{i}")).join("out.pfm");
        let run = render_to(
            &repo().join(scene),
            &out,
            &["--width", "64", "--height", "64", "-q"],
        );
        assert!(
            run.status.success(),
            "{scene}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let (_, _, pixels) = read_pfm(&out);
        assert!(spread(&pixels) > 0.2, "{scene} looks blank");
    }
}
