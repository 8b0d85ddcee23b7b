//! Where the image goes: checked before any work, written through symbolic links, never left
//! half written by a signal, and a reader that goes away ends the command quietly.

mod common;
use common::*;
use std::path::Path;
use std::process::{Command, Stdio};

/// True when `bytes` are a whole PNG: the signature first and the IEND chunk last.
fn is_complete_png(bytes: &[u8]) -> bool {
    const SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";
    const IEND: &[u8] = b"\0\0\0\0IEND\xae\x42\x60\x82";
    bytes.starts_with(SIGNATURE) && bytes.ends_with(IEND)
}

/// The names in `dir`.
fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn an_unwritable_output_is_refused_before_the_scene_is_read() {
    let dir = scratch("unwritable");
    // The scene does not exist: the error being the output's shows it was checked first.
    let scene = dir.join("not-read.toml");
    std::fs::create_dir_all(dir.join("folder.png")).unwrap();
    for (out, expect) in [
        (dir.join("missing/out.png"), "does not exist"),
        (dir.join("folder.png"), "is a folder"),
    ] {
        let run = render_to(&scene, &out, &["--quiet"]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(out.to_str().unwrap()) && stderr.contains(expect),
            "{stderr}"
        );
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
    }
    assert_eq!(names(&dir), ["folder.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[cfg(unix)]
#[test]
fn a_symlinked_output_is_written_through_to_its_target() {
    let dir = scratch("symlink");
    std::fs::create_dir_all(dir.join("renders")).unwrap();
    std::fs::write(dir.join("renders/v1.png"), b"old").unwrap();
    std::os::unix::fs::symlink("renders/v1.png", dir.join("latest.png")).unwrap();
    let run = render_to(
        &repo().join("examples/hydrogen.toml"),
        &dir.join("latest.png"),
        &["--width", "16", "--height", "16", "--quiet"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let link = std::fs::symlink_metadata(dir.join("latest.png")).unwrap();
    assert!(link.file_type().is_symlink(), "the link is kept");
    assert!(is_complete_png(
        &std::fs::read(dir.join("renders/v1.png")).unwrap()
    ));
    assert_eq!(names(&dir.join("renders")), ["v1.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_name_of_250_characters_is_written() {
    let dir = scratch("long-name");
    let name = format!("{}.png", "h".repeat(246));
    let run = render_to(
        &repo().join("examples/hydrogen.toml"),
        &dir.join(&name),
        &["--width", "8", "--height", "8", "--quiet"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(names(&dir), [name]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    let dir = scratch("pipe");
    let out = dir.join("out.png");
    let hydrogen = repo().join("examples/hydrogen.toml");
    let data = repo().join("examples/data/hydrogen.nrrd");
    let commands: [Vec<&str>; 2] = [
        // The report goes to standard output after the image is written.
        vec![
            "render",
            hydrogen.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "8",
            "--height",
            "8",
        ],
        vec!["info", data.to_str().unwrap()],
    ];
    for args in commands {
        let mut child = Command::new(env!("CARGO_BIN_EXE_volray"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader goes away before anything is written (`volray ... | head -0`).
        drop(child.stdout.take());
        let run = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(is_complete_png(&std::fs::read(&out).unwrap()));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A grey ball on a large image: a quick render and a long PNG write.
const BALL: &str = r#"
[image]
width = 1600
height = 1600

[camera]
kind = "perspective"
eye = [0.0, -4.0, 0.0]
lookat = [0.0, 0.0, 0.0]
up = [0.0, 0.0, 1.0]

[[light]]
kind = "headlight"

[[material]]
name = "grey"
kind = "lambert"
diffuse = [0.6, 0.6, 0.6]

[[object]]
kind = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "grey"
"#;

/// SIGINT and SIGTERM at moments spread over a render whose image write takes about half of
/// it: each run leaves the previous output or a complete new one, and no temporary file.
#[cfg(unix)]
#[test]
fn signals_leave_the_old_output_or_a_complete_new_one() {
    let dir = scratch("signals");
    let scene = dir.join("ball.toml");
    std::fs::write(&scene, BALL).unwrap();
    let out = dir.join("ball.png");
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_volray"))
            .args([
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--quiet",
            ])
            .stderr(Stdio::null())
            .spawn()
            .unwrap()
    };
    // How long an uninterrupted run takes sets the moments.
    let start = std::time::Instant::now();
    assert!(spawn().wait().unwrap().success());
    let whole = start.elapsed();
    let runs = 16u32;
    let mut interrupted = 0;
    for i in 0..runs {
        std::fs::write(&out, b"old").unwrap();
        let mut child = spawn();
        std::thread::sleep(whole * i / runs);
        let signal = if i % 2 == 0 { "-INT" } else { "-TERM" };
        let _ = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status();
        let status = child.wait().unwrap();
        interrupted += usize::from(!status.success());
        let bytes = std::fs::read(&out).unwrap();
        assert!(
            bytes == b"old" || is_complete_png(&bytes),
            "run {i} ({signal}): a partial image of {} bytes",
            bytes.len()
        );
        let expected = ["ball.png", "ball.toml"];
        assert_eq!(names(&dir), expected, "run {i} ({signal})");
    }
    assert!(
        interrupted >= 8,
        "only {interrupted} of {runs} runs were interrupted"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn alpha_and_depth_go_to_openexr_png_and_a_depth_image() {
    let dir = scratch("layers");
    let scene = repo().join("examples/hydrogen.toml");
    let size = ["--width", "24", "--height", "16", "--quiet"];
    let exr = dir.join("h.exr");
    let depth = dir.join("h-depth.pfm");
    let run = render_to(
        &scene,
        &exr,
        &[&size[..], &["--alpha", "--depth", depth.to_str().unwrap()]].concat(),
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let film = volray::io::image_out::read_exr(&exr).unwrap();
    let alpha = film.alpha().expect("an A channel");
    let z = film.depth().expect("a Z channel");
    assert!(alpha.iter().any(|&a| a > 0.2) && alpha.contains(&0.0));
    // Where the ray met nothing the depth is +inf, and the depth image holds the same values.
    assert!(
        z.iter()
            .zip(alpha)
            .all(|(d, &a)| a > 0.0 || *d == f32::INFINITY)
    );
    let pfm = std::fs::read(&depth).unwrap();
    assert!(pfm.starts_with(b"Pf\n24 16\n-1.0\n"));
    assert_eq!(pfm.len(), 14 + 24 * 16 * 4);

    let png = dir.join("h.png");
    let run = render_to(&scene, &png, &[&size[..], &["--alpha"]].concat());
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    // IHDR's colour type byte: 6 is RGBA.
    assert_eq!(bytes[25], 6, "an RGBA PNG");
    assert_eq!(names(&dir), ["h-depth.pfm", "h.exr", "h.png"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_channel_the_output_cannot_store_is_refused_before_rendering() {
    let dir = scratch("layers-refused");
    let hydrogen = repo().join("examples/hydrogen.toml");
    let with_depth = dir.join("depth.toml");
    let text = "[image]\nwidth = 8\nheight = 8\ndepth = true\n[camera]\nkind = \"perspective\"\n\
                eye = [0.0, 0.0, 4.0]\nlookat = [0.0, 0.0, 0.0]\n[[volume]]\n\
                density = \"sphere(0.5)\"\nresolution = [4, 4, 4]\ncolormap = \"grey\"\n";
    std::fs::write(&with_depth, text).unwrap();
    let cases: [(&Path, &str, Vec<&str>, &str); 4] = [
        (&hydrogen, "h.pfm", vec!["--alpha"], "PFM stores no alpha"),
        (
            &hydrogen,
            "h.png",
            vec!["--depth", "d.png"],
            "written as .exr or .pfm",
        ),
        (
            &hydrogen,
            "h.exr",
            vec!["--depth", "h.exr"],
            "--depth names the output",
        ),
        (&with_depth, "h.png", vec![], "cannot store it"),
    ];
    for (scene, out, extra, expect) in cases {
        let extra: Vec<String> = extra
            .iter()
            .map(|a| {
                if a.contains('.') {
                    dir.join(a).display().to_string()
                } else {
                    a.to_string()
                }
            })
            .collect();
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let run = render_to(scene, &dir.join(out), &[&["--quiet"][..], &extra].concat());
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{out} {extra:?}: {stderr}");
        assert!(stderr.contains(expect), "{stderr}");
    }
    assert_eq!(names(&dir), ["depth.toml"], "nothing written");
    // The scene's `[image] depth = true` goes into OpenEXR output as its Z channel.
    let run = render_to(&with_depth, &dir.join("d.exr"), &["--quiet"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let film = volray::io::image_out::read_exr(&dir.join("d.exr")).unwrap();
    assert!(
        film.depth()
            .is_some_and(|z| z.iter().any(|d| d.is_finite()))
    );
    assert!(film.alpha().is_none());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The pixels of a PNG file, and its size in bytes.
fn png_pixels(path: &Path) -> (Vec<u8>, usize) {
    let bytes = std::fs::read(path).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes.clone()));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut pixels).unwrap();
    pixels.truncate(info.buffer_size());
    (pixels, bytes.len())
}

#[test]
fn every_png_compression_level_writes_the_same_pixels() {
    let dir = scratch("png-levels");
    let scene = repo().join("examples/hydrogen.toml");
    let mut results = Vec::new();
    for level in ["fast", "balanced", "smallest"] {
        let out = dir.join(format!("{level}.png"));
        let run = render_to(
            &scene,
            &out,
            &[
                "--width",
                "96",
                "--height",
                "96",
                "--quiet",
                "--png-compression",
                level,
            ],
        );
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        results.push(png_pixels(&out));
    }
    let default = dir.join("default.png");
    assert!(
        render_to(
            &scene,
            &default,
            &["--width", "96", "--height", "96", "--quiet"]
        )
        .status
        .success()
    );
    assert_eq!(
        std::fs::read(&default).unwrap(),
        std::fs::read(dir.join("fast.png")).unwrap()
    );
    assert!(
        results.iter().all(|(p, _)| *p == results[0].0),
        "the same pixels"
    );
    assert!(results[0].0.iter().any(|&v| v > 40), "not a black image");
    assert!(
        results[2].1 <= results[1].1 && results[1].1 <= results[0].1,
        "sizes {:?}",
        results.iter().map(|r| r.1).collect::<Vec<_>>()
    );

    let bad = render_to(&scene, &dir.join("x.png"), &["--png-compression", "zip"]);
    assert_eq!(bad.status.code(), Some(2));
    let message = String::from_utf8_lossy(&bad.stderr);
    assert!(
        message.contains("zip") && message.contains("smallest"),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
