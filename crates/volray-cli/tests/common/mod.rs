//! Helpers shared by the CLI integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// `../shared/data` beside the checkout. The tests that read it are `#[ignore = "needs
/// ../shared"]`; run where the folder is (CI has it), they fail with this message if it is
/// missing.
pub fn shared_data() -> PathBuf {
    let p = repo().join("../shared/data");
    assert!(
        p.is_dir(),
        "{} is missing: this test needs the project's shared datasets beside the checkout",
        p.display()
    );
    p
}

/// A fresh empty folder for one test, under cargo's temporary folder for tests in `target/`,
/// named by the test binary and `name`: the next run of the same test empties it, so runs do
/// not pile up folders (and the last run's files stay there to look at).
pub fn scratch(name: &str) -> PathBuf {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dir = tmp.join(format!("volray-cli-{}-{name}", env!("CARGO_CRATE_NAME")));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the volray binary with `args`.
pub fn volray(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_volray"))
        .args(args)
        .output()
        .expect("volray runs")
}

/// Runs `volray render SCENE -o OUT` with `extra` arguments.
pub fn render_to(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    volray(&args)
}

/// Renders `examples/NAME.toml` at `size` x `size` into a PFM in a scratch folder; returns the
/// run (asserted successful) and the pixels.
pub fn render_example(name: &str, size: u32, extra: &[&str]) -> (Output, Vec<[f32; 3]>) {
    let dir = scratch(&format!("example-{name}-{size}"));
    let out = dir.join("out.pfm");
    let scene = repo().join("examples").join(format!("{name}.toml"));
    let size = size.to_string();
    let mut args = vec!["--width", size.as_str(), "--height", size.as_str()];
    args.extend_from_slice(extra);
    let run = render_to(&scene, &out, &args);
    assert!(
        run.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let pixels = read_pfm(&out).2;
    (run, pixels)
}

/// Writes a raw little-endian f32 volume of `dims` with values `f(x, y, z)`.
pub fn write_f32_volume(path: &Path, dims: [usize; 3], f: impl Fn(usize, usize, usize) -> f32) {
    let mut bytes = Vec::new();
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                bytes.extend(f(x, y, z).to_le_bytes());
            }
        }
    }
    std::fs::write(path, bytes).unwrap();
}

/// Reads a PFM image written by volray: (width, height, rgb floats top row first).
pub fn read_pfm(path: &Path) -> (u32, u32, Vec<[f32; 3]>) {
    let image = volray::io::image_out::read_pfm(path).unwrap();
    let pixels = image.pixels().iter().map(|c| [c.x, c.y, c.z]).collect();
    (image.width(), image.height(), pixels)
}
