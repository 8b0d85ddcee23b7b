//! `volray view FILE`: one command from a volume file to a picture, and the scene it saves
//! renders the same picture.

mod common;
use common::*;

/// The pixels of a PFM written by volray (bottom row first, RGB f32 little-endian).
fn pfm_pixels(path: &std::path::Path) -> Vec<[f32; 3]> {
    let bytes = std::fs::read(path).unwrap();
    let mut lines = 0;
    let start = bytes
        .iter()
        .position(|&b| {
            lines += usize::from(b == b'\n');
            lines == 3
        })
        .unwrap()
        + 1;
    bytes[start..]
        .chunks_exact(12)
        .map(|c| {
            std::array::from_fn(|i| f32::from_le_bytes(c[4 * i..4 * i + 4].try_into().unwrap()))
        })
        .collect()
}

#[test]
fn a_raw_ct_head_gives_a_framed_picture_and_a_scene_that_renders_it_again() {
    let dir = scratch("view-headsq");
    let data = repo().join("examples/data/headsq_quarter_64x64x93_int16_le.raw");
    let (image, scene) = (dir.join("head.pfm"), dir.join("head.toml"));
    let run = volray(&[
        "view",
        data.to_str().unwrap(),
        "--dims",
        "64,64,93",
        "--type",
        "i16",
        "--size",
        "48",
        "--quiet",
        "-o",
        image.to_str().unwrap(),
        "--save-scene",
        scene.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let pixels = pfm_pixels(&image);
    assert_eq!(pixels.len(), 48 * 48);
    // The head covers the middle of the picture and leaves the corners to the background.
    let bright = |p: &[f32; 3]| p[0] + p[1] + p[2] > 0.15;
    let centre = pixels[24 * 48 + 24];
    assert!(bright(&centre), "{centre:?}");
    for corner in [0, 47, 47 * 48, 48 * 48 - 1] {
        assert!(!bright(&pixels[corner]), "{:?}", pixels[corner]);
    }
    let lit = pixels.iter().filter(|p| bright(p)).count();
    assert!((48 * 48 / 10..48 * 48 * 9 / 10).contains(&lit), "{lit}");
    // The saved scene is the one rendered.
    let again = dir.join("again.pfm");
    let run = render_to(&scene, &again, &["--quiet"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert_eq!(
        std::fs::read(&again).unwrap(),
        std::fs::read(&image).unwrap()
    );
    let text = std::fs::read_to_string(&scene).unwrap();
    assert!(
        text.contains("placement = \"file\"") && text.contains("opacity = "),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_view_arguments_exit_2_naming_the_problem() {
    let data = repo().join("examples/data/hydrogen.nrrd");
    let data = data.to_str().unwrap();
    let dir = scratch("view-bad");
    let (out, saved) = (dir.join("x.png"), dir.join("x.toml"));
    let (out, saved) = (out.to_str().unwrap(), saved.to_str().unwrap());
    for (args, expect) in [
        (
            vec!["view", data, "--zoom", "0"],
            "--zoom must be a positive number",
        ),
        (
            vec!["view", data, "--size", "0"],
            "--size must be at least 1",
        ),
        (
            vec!["view", data, "--dims", "2,2"],
            "--dims takes three numbers",
        ),
        (
            vec!["view", data, "--dims", "2,2,2"],
            "--dims and --type go together",
        ),
        (
            vec![
                "view",
                data,
                "--preset",
                "no-such-preset",
                "-o",
                out,
                "--save-scene",
                saved,
            ],
            "`no-such-preset` is neither a preset",
        ),
        (vec!["view", "/no/such/file.nii"], "/no/such/file.nii"),
    ] {
        let run = volray(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expect), "{args:?}: {stderr}");
    }
    // Neither the image nor the scene of a failed view is written.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
#[ignore = "needs ../shared"]
fn every_shared_dataset_gives_a_picture() {
    let d = shared_data();
    let dir = scratch("view-shared");
    let files: [(&str, &[&str]); 14] = [
        ("dicom_ct_series", &[]),
        ("dicom_mr_series", &["--azimuth", "180"]),
        ("mni_icbm152_t1_tal_nlin_sym_09a_converted.nii.gz", &[]),
        ("engine.nii.gz", &[]),
        ("bonsai.nii.gz", &[]),
        ("heptane.nii.gz", &[]),
        ("HeadMRVolume.mhd", &[]),
        ("ironProt.vtk", &[]),
        ("hydrogen.vti", &[]),
        ("teapot_cloud-RENDER-0.85.nvdb", &[]),
        ("teapot_cloud_codec-none.nvdb", &[]),
        (
            "tooth_103x94x161_uint8.raw",
            &["--dims", "103,94,161", "--type", "u8"],
        ),
        (
            "neghip_64x64x64_uint8.raw",
            &["--dims", "64,64,64", "--type", "u8"],
        ),
        (
            "cthead_256x256x113_uint16_be.raw",
            &["--dims", "256,256,113", "--type", "u16", "--endian", "big"],
        ),
    ];
    for (name, extra) in files {
        let out = dir.join(format!("{name}.pfm"));
        let path = d.join(name);
        let mut args = vec![
            "view",
            path.to_str().unwrap(),
            "--size",
            "32",
            "--quiet",
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let run = volray(&args);
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let pixels = pfm_pixels(&out);
        let background = pixels[0];
        let differs = pixels
            .iter()
            .filter(|p| p.iter().zip(background).any(|(a, b)| (a - b).abs() > 0.02))
            .count();
        // Something fills a fair part of the frame, and the frame holds all of it.
        assert!(
            differs > pixels.len() / 20,
            "{name}: {differs} pixels differ from the background"
        );
        let edge_lit = (0..32).filter(|&i| {
            [
                pixels[i],
                pixels[31 * 32 + i],
                pixels[i * 32],
                pixels[i * 32 + 31],
            ]
            .iter()
            .any(|p| p.iter().zip(background).any(|(a, b)| (a - b).abs() > 0.05))
        });
        assert!(
            edge_lit.count() < 4,
            "{name}: the picture is cut at its edges"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_orbit_writes_numbered_frames_and_a_looping_gif_whose_first_frame_is_the_plain_render() {
    let dir = scratch("orbit");
    let scene = repo().join("examples/head.toml");
    let plain = dir.join("plain.png");
    let run = render_to(
        &scene,
        &plain,
        &["--width", "24", "--height", "24", "--quiet"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = dir.join("turn.png");
    let run = render_to(
        &scene,
        &out,
        &["--width", "24", "--height", "24", "--orbit", "4"],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("4 frames of 24x24"), "{stdout}");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "plain.png",
            "turn-000.png",
            "turn-001.png",
            "turn-002.png",
            "turn-003.png",
            "turn.gif"
        ]
    );
    assert_eq!(
        std::fs::read(dir.join("turn-000.png")).unwrap(),
        std::fs::read(&plain).unwrap()
    );
    // A quarter turn about the head changes the picture.
    let (first, second) = (
        std::fs::read(dir.join("turn-000.png")).unwrap(),
        std::fs::read(dir.join("turn-001.png")).unwrap(),
    );
    assert!(first != second, "frames 0 and 1 are the same picture");
    let gif = std::fs::read(dir.join("turn.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a") && gif.ends_with(b";"));
    // The NETSCAPE2.0 block makes it loop; 4 frames, each with its graphic control block.
    assert!(gif.windows(11).any(|w| w == b"NETSCAPE2.0"));
    let controls = gif.windows(3).filter(|w| w == &[0x21, 0xF9, 0x04]).count();
    assert_eq!(controls, 4);
    let run = render_to(&scene, &out, &["--orbit", "0"]);
    assert_eq!(run.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn view_modes_show_projections_and_isosurfaces_and_save_the_mode() {
    let dir = scratch("view-modes");
    let data = repo().join("examples/data/headsq_quarter_64x64x93_int16_le.raw");
    let mut means = Vec::new();
    for mode in ["mip", "minip", "average", "composite", "isosurface"] {
        let (image, scene) = (
            dir.join(format!("{mode}.pfm")),
            dir.join(format!("{mode}.toml")),
        );
        let run = volray(&[
            "view",
            data.to_str().unwrap(),
            "--dims",
            "64,64,93",
            "--type",
            "i16",
            "--mode",
            mode,
            "--size",
            "32",
            "--quiet",
            "-o",
            image.to_str().unwrap(),
            "--save-scene",
            scene.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = std::fs::read_to_string(&scene).unwrap();
        assert_eq!(
            text.contains(&format!("mode = \"{mode}\"")),
            mode != "composite",
            "{text}"
        );
        let pixels = pfm_pixels(&image);
        let mean = pixels.iter().map(|p| p[0]).sum::<f32>() / pixels.len() as f32;
        means.push(mean);
    }
    // Grey levels of the maximum, mean and minimum along each ray, in that order.
    let (mip, minip, average) = (means[0], means[1], means[2]);
    assert!(mip > average && average > minip, "{means:?}");
    // The isosurface is an opaque lit surface over the dark background.
    assert!(means[4] > 0.1, "{means:?}");
    // `iso` is short for `isosurface`; an unknown mode exits 2.
    let short = dir.join("iso.pfm");
    let out = short.to_str().unwrap();
    let raw = [
        "--dims", "64,64,93", "--type", "i16", "--size", "8", "--quiet", "-o", out,
    ];
    let run = volray(&[&["view", data.to_str().unwrap(), "--mode", "iso"][..], &raw].concat());
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run = volray(
        &[
            &["view", data.to_str().unwrap(), "--mode", "xray"][..],
            &raw,
        ]
        .concat(),
    );
    assert_eq!(run.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn view_with_alpha_saves_a_scene_that_keeps_it() {
    let dir = scratch("view-alpha");
    let data = repo().join("examples/data/headsq_quarter_64x64x93_int16_le.raw");
    let (image, scene) = (dir.join("head.png"), dir.join("head.toml"));
    let run = volray(&[
        "view",
        data.to_str().unwrap(),
        "--dims",
        "64,64,93",
        "--type",
        "i16",
        "--alpha",
        "--size",
        "16",
        "--quiet",
        "-o",
        image.to_str().unwrap(),
        "--save-scene",
        scene.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        std::fs::read_to_string(&scene)
            .unwrap()
            .contains("alpha = true")
    );
    // IHDR's colour type byte: 6 is RGBA.
    assert_eq!(std::fs::read(&image).unwrap()[25], 6);
    std::fs::remove_dir_all(&dir).unwrap();
}
