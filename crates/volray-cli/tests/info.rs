//! `volray info` on real files.

mod common;
use common::*;

#[test]
fn info_on_the_shipped_nrrd() {
    let f = repo().join("examples/data/hydrogen.nrrd");
    let run = volray(&["info", f.to_str().unwrap()]);
    assert!(run.status.success());
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(
        out.contains("64 x 64 x 64") && out.contains("f32") && out.contains("range     0 .. 1"),
        "{out}"
    );
    assert_eq!(
        out.lines().filter(|l| l.starts_with("  ")).count(),
        16,
        "{out}"
    );
}

#[test]
#[ignore = "needs ../shared"]
fn info_on_the_big_endian_ct_head() {
    let data = shared_data();
    let f = data.join("cthead_256x256x113_uint16_be.raw");
    let run = volray(&[
        "info",
        f.to_str().unwrap(),
        "--dims",
        "256,256,113",
        "--type",
        "u16",
        "--endian",
        "big",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(out.contains("range     0 .. 3272"), "{out}");
}

#[test]
fn info_refuses_a_raw_file_without_dims() {
    let f = repo().join("examples/data/headsq_quarter_64x64x93_int16_le.raw");
    let run = volray(&["info", f.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("needs its dims and voxel type"));
}

/// Output into a pipe whose reader has gone (`volray info F | head -1`) ends the command with
/// exit 0 and no panic message.
#[test]
fn info_into_a_closed_pipe_exits_quietly() {
    use std::process::{Command, Stdio};
    let f = repo().join("examples/data/hydrogen.nrrd");
    let mut child = Command::new(env!("CARGO_BIN_EXE_volray"))
        .args(["info", f.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the reading end before the command writes anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(0), "{stderr}");
}

#[test]
fn data_spanning_most_of_f32_gets_finite_labels() {
    let dir = scratch("huge-range");
    let f = dir.join("huge.raw");
    let values = [-3.4e38f32, 3.4e38, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0];
    std::fs::write(&f, values.map(f32::to_le_bytes).concat()).unwrap();
    let run = volray(&[
        "info",
        f.to_str().unwrap(),
        "--dims",
        "2,2,2",
        "--type",
        "f32",
    ]);
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{out}");
    assert!(out.contains("range     -3.4e38 .. 3.4e38"), "{out}");
    // The figures, not the file's path (which may hold "inf").
    let figures: Vec<&str> = out.lines().filter(|l| !l.starts_with("file")).collect();
    let figures = figures.join("\n");
    assert!(
        !figures.contains("NaN") && !figures.contains("inf"),
        "{out}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
