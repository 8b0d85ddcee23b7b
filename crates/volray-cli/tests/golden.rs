//! Tiny golden images: the shipped examples rendered at 48x48 must stay within a tolerance of
//! the committed PFM files. Regenerate deliberately with `VOLRAY_BLESS=1 cargo test golden`
//! after a change that is meant to alter the pictures, and look at the new images.

mod common;
use common::*;

/// Largest allowed per-channel difference (linear), and the allowed mean difference.
const MAX_DIFF: f32 = 2.0 / 255.0;
const MEAN_DIFF: f32 = 0.25 / 255.0;

fn check(example: &str) {
    check_with(example, &[]);
}

/// [`check`] with extra `render` arguments (the same for the blessed image).
fn check_with(example: &str, extra: &[&str]) {
    let args: Vec<&str> = ["-q"].iter().chain(extra).copied().collect();
    let (_, got) = render_example(example, 48, &args);
    let golden = repo()
        .join("crates/volray-cli/tests/golden")
        .join(format!("{example}-48.pfm"));
    if std::env::var_os("VOLRAY_BLESS").is_some() {
        let out = scratch(&format!("example-{example}-48")).join("out.pfm");
        let scene = repo().join("examples").join(format!("{example}.toml"));
        assert!(
            render_to(
                &scene,
                &out,
                &[["--width", "48", "--height", "48"].as_slice(), &args].concat()
            )
            .status
            .success()
        );
        std::fs::copy(&out, &golden).unwrap();
        return;
    }
    let (_, _, want) = read_pfm(&golden);
    assert_eq!(got.len(), want.len());
    let diffs: Vec<f32> = got
        .iter()
        .zip(&want)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
        .collect();
    let max = diffs.iter().cloned().fold(0.0f32, f32::max);
    let mean = diffs.iter().sum::<f32>() / diffs.len() as f32;
    assert!(
        max <= MAX_DIFF && mean <= MEAN_DIFF,
        "{example}: max diff {max}, mean {mean} against {}",
        golden.display()
    );
}

#[test]
fn golden_head() {
    check("head");
}

#[test]
fn golden_spheres_in_volume() {
    check("spheres-in-volume");
}

/// The path tracer's image is a function of the scene and its seed alone (per-pixel, per-sample
/// random streams), so a few samples per pixel make a golden image as well as a converged
/// render would: the teapot cloud (NanoVDB), delta and ratio tracking under a sun and a sky.
#[test]
fn golden_cloud_path_traced() {
    check_with("cloud", &["--spp", "8"]);
}
