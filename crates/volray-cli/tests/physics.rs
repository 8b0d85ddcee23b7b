//! Physics through the whole program: scene file in, PFM image out.

mod common;
use common::*;

/// A constant-value box seen along z by an orthographic camera, emission shading, colour `c`,
/// attenuation `mu`, path length `L` (the box is L deep), background `b`.
fn constant_box_scene(
    dir: &std::path::Path,
    mu: f32,
    depth: f32,
    world_step: f32,
) -> std::path::PathBuf {
    write_f32_volume(&dir.join("const.raw"), [8, 8, 8], |_, _, _| 1.0);
    std::fs::write(
        dir.join("tf.txt"),
        format!("0 0.8 0.4 0.2 {mu}\n2 0.8 0.4 0.2 {mu}\n"),
    )
    .unwrap();
    let scene = format!(
        r#"
[image]
width = 8
height = 8
background = [0.1, 0.2, 0.9]
srgb = false

[camera]
kind = "orthographic"
eye = [0.0, 0.0, 5.0]
lookat = [0.0, 0.0, 0.0]
height = 0.5

[[volume]]
data = "const.raw"
dims = [8, 8, 8]
type = "f32"
min = [-1.0, -1.0, 0.0]
max = [1.0, 1.0, {depth}]
colormap = "tf.txt"
shading = "emission"
world_step = {world_step}
"#
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    path
}

#[test]
fn beer_lambert_through_a_constant_box() {
    let dir = scratch("beer-lambert");
    let (c, b) = ([0.8f32, 0.4, 0.2], [0.1f32, 0.2, 0.9]);
    for (mu, depth) in [(1.0f32, 1.0f32), (3.0, 0.5), (0.25, 2.0)] {
        // The march takes the samples of a global grid t = k * world_step inside the box, so
        // the sampled length is within one step of L and the error below mu * world_step * T
        // (at most 7e-4 here); 1/1024 is exact in binary, so here the count is exact too.
        let scene = constant_box_scene(&dir, mu, depth, 1.0 / 1024.0);
        let out = dir.join("beer.pfm");
        let run = volray(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let (_, _, pixels) = read_pfm(&out);
        let transmittance = (-mu * depth).exp();
        for p in &pixels {
            for ch in 0..3 {
                let expected = c[ch] * (1.0 - transmittance) + b[ch] * transmittance;
                assert!(
                    (p[ch] - expected).abs() < 1e-3,
                    "mu {mu} L {depth}: {} vs {expected}",
                    p[ch]
                );
            }
        }
    }
}

#[test]
fn halving_the_step_changes_the_image_little() {
    let dir = scratch("step-invariance");
    // A smooth blob with a transfer function ramp: a non-trivial integrand.
    write_f32_volume(&dir.join("blob.raw"), [24, 24, 24], |x, y, z| {
        let d = ((x as f32 - 11.5).powi(2) + (y as f32 - 11.5).powi(2) + (z as f32 - 11.5).powi(2))
            .sqrt();
        (1.0 - d / 12.0).max(0.0)
    });
    std::fs::write(
        dir.join("tf.txt"),
        "0 0 0 0 0\n0.3 1 0.5 0.1 2\n1 1 1 1 6\n",
    )
    .unwrap();
    let mut images = Vec::new();
    for step in [0.5f32, 0.25] {
        let scene = format!(
            r#"
[image]
width = 32
height = 32
srgb = false

[camera]
kind = "perspective"
eye = [1.5, -2.0, 1.2]
lookat = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]
fov = 45

[[volume]]
data = "blob.raw"
dims = [24, 24, 24]
type = "f32"
size = 2.0
colormap = "tf.txt"
shading = "emission"
cell_step = {step}
"#
        );
        let path = dir.join("scene.toml");
        std::fs::write(&path, scene).unwrap();
        let out = dir.join(format!("step{step}.pfm"));
        let run = volray(&[
            "render",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        images.push(read_pfm(&out).2);
    }
    let max_diff = images[0]
        .iter()
        .zip(&images[1])
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
        .fold(0.0f32, f32::max);
    let max_value = images[1].iter().flat_map(|p| *p).fold(0.0f32, f32::max);
    // The image is not black: the blob covers the centre with substantial opacity.
    assert!(max_value > 0.3, "image too dark to test: max {max_value}");
    assert!(
        max_diff < 1e-2,
        "halving the step changed a pixel by {max_diff}"
    );
}
