//! Bad input exits with code 2, one message naming the problem, and no output file.

mod common;
use common::*;
use std::path::Path;

const GOOD_SCENE: &str = r#"
[image]
width = 16
height = 16

[camera]
kind = "perspective"
eye = [0.0, 0.0, 4.0]
lookat = [0.0, 0.0, 0.0]

[[volume]]
data = "v.raw"
dims = [4, 4, 4]
type = "u8"
colormap = "grey"
"#;

/// Runs `render` on `scene_text` in a folder holding a valid 4^3 u8 `v.raw`, and checks the
/// failure: exit code 2, stderr mentions every string in `expect`, no output (or temp) file.
fn assert_refused(name: &str, scene_text: &str, setup: impl Fn(&Path), expect: &[&str]) {
    let dir = scratch(name);
    std::fs::write(dir.join("v.raw"), [7u8; 64]).unwrap();
    setup(&dir);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    let out = dir.join("out.png");
    let run = render_to(&scene, &out, &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{name}: {stderr}");
    for e in expect {
        assert!(stderr.contains(e), "{name}: `{e}` not in: {stderr}");
    }
    assert_eq!(
        stderr.trim().lines().count(),
        1,
        "{name}: one line expected: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("out"))
        .collect();
    assert!(left.is_empty(), "{name}: left {left:?}");
}

#[test]
fn the_good_scene_renders() {
    let dir = scratch("good");
    std::fs::write(dir.join("v.raw"), [7u8; 64]).unwrap();
    std::fs::write(dir.join("scene.toml"), GOOD_SCENE).unwrap();
    let out = dir.join("out.png");
    let run = render_to(&dir.join("scene.toml"), &out, &["-q"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(out.exists());
}

#[test]
fn missing_scene_file() {
    let dir = scratch("missing-scene");
    let out = dir.join("out.png");
    let run = render_to(&dir.join("nope.toml"), &out, &[]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("nope.toml"));
    assert!(!out.exists());
}

#[test]
fn missing_data_file() {
    assert_refused(
        "missing-data",
        &GOOD_SCENE.replace("v.raw", "gone.raw"),
        |_| {},
        &["gone.raw", "No such file"],
    );
}

#[test]
fn truncated_raw_data() {
    assert_refused(
        "truncated",
        GOOD_SCENE,
        |d| std::fs::write(d.join("v.raw"), [7u8; 50]).unwrap(),
        &["v.raw", "truncated", "64 bytes"],
    );
}

#[test]
fn unknown_scene_key() {
    let text = GOOD_SCENE.replace("colormap = \"grey\"", "colormap = \"grey\"\ncolour = 3");
    assert_refused(
        "unknown-key",
        &text,
        |_| {},
        &["scene.toml:", "unknown field `colour`"],
    );
}

#[test]
fn unknown_top_level_table() {
    assert_refused(
        "unknown-table",
        &format!("{GOOD_SCENE}\n[render]\nspp = 4\n"),
        |_| {},
        &["scene.toml:", "unknown field `render`"],
    );
}

#[test]
fn unsorted_colormap() {
    let text = GOOD_SCENE.replace("\"grey\"", "\"tf.txt\"");
    assert_refused(
        "unsorted-colormap",
        &text,
        |d| {
            std::fs::write(
                d.join("tf.txt"),
                "# tf\n0 0 0 0 0\n100 1 1 1 1\n50 1 1 1 1\n",
            )
            .unwrap()
        },
        &["tf.txt:4:", "increase"],
    );
}

#[test]
fn voxel_count_overflow() {
    let text = GOOD_SCENE.replace("[4, 4, 4]", "[18446744073709551615, 4, 4]");
    assert_refused("overflow", &text, |_| {}, &["v.raw", "overflows"]);
}

#[test]
fn dims_needing_more_memory_than_the_process_may_allocate() {
    let text = GOOD_SCENE.replace("[4, 4, 4]", "[200000, 200000, 200000]");
    assert_refused(
        "too-big",
        &text,
        |_| {},
        &["v.raw", "this process may allocate"],
    );
}

#[test]
fn bad_values_name_their_key() {
    assert_refused(
        "bad-step",
        &GOOD_SCENE.replace("colormap = \"grey\"", "colormap = \"grey\"\ncell_step = -1"),
        |_| {},
        &["volume[0].cell_step", "positive"],
    );
    assert_refused(
        "bad-preset",
        &GOOD_SCENE.replace("\"grey\"", "\"greyish\""),
        |_| {},
        &["volume[0].colormap", "greyish"],
    );
    assert_refused(
        "bad-type",
        &GOOD_SCENE.replace("\"u8\"", "\"u12\""),
        |_| {},
        &["scene.toml:", "u12"],
    );
}

#[test]
fn bad_modes_crops_and_sample_counts_name_their_key() {
    let volume = |line: &str| {
        GOOD_SCENE.replace(
            "colormap = \"grey\"",
            &format!("colormap = \"grey\"\n{line}"),
        )
    };
    let cases: [(&str, String, &[&str]); 8] = [
        (
            "iso-normal",
            volume("mode = \"isosurface\"\niso = [7.0]\niso_normal = \"flat\""),
            &["volume[0].iso_normal", "flat"],
        ),
        (
            "preintegrated-mip",
            volume("mode = \"mip\"\npreintegrated = true"),
            &["volume[0].preintegrated", "composite"],
        ),
        (
            "mode",
            volume("mode = \"xray\""),
            &["volume[0].mode", "xray"],
        ),
        (
            "iso-range",
            volume("mode = \"isosurface\"\niso = [9.0]"),
            &["volume[0].iso[0]", "outside the data's range"],
        ),
        (
            "iso-empty",
            volume("mode = \"isosurface\"\niso = []"),
            &["volume[0].iso", "at least one"],
        ),
        (
            "crop",
            volume("crop = { min = [1.0, 0.0, 0.0], max = [0.0, 1.0, 1.0] }"),
            &["volume[0].crop", "above its max x"],
        ),
        (
            "sphere",
            volume("clip_sphere = [0.0, 0.0, 0.0, 0.0]"),
            &["volume[0].clip_sphere", "r > 0"],
        ),
        (
            "spp",
            GOOD_SCENE.replace("height = 16", "height = 16\nspp = -2"),
            &["image.spp", "got -2"],
        ),
    ];
    for (name, text, expect) in cases {
        assert_refused(name, &text, |_| {}, expect);
    }
}

#[test]
fn overlapping_projections_are_refused() {
    let text = format!(
        "{GOOD_SCENE}\n[[volume]]\ndata = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\ncolormap = \"grey\"\ncenter = [0.2, 0.0, 0.0]\nmode = \"mip\"\n"
    );
    assert_refused(
        "overlap",
        &text,
        |_| {},
        &["volume 1 overlaps volume 0", "mip"],
    );
}

#[test]
fn unknown_output_format() {
    let dir = scratch("bad-format");
    std::fs::write(dir.join("v.raw"), [7u8; 64]).unwrap();
    std::fs::write(dir.join("scene.toml"), GOOD_SCENE).unwrap();
    let out = dir.join("out.jpg");
    let run = render_to(&dir.join("scene.toml"), &out, &[]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains(".png, .exr or .pfm"));
    assert!(!out.exists());
}

#[test]
fn a_failed_render_keeps_the_previous_output() {
    let dir = scratch("keep-previous");
    std::fs::write(dir.join("scene.toml"), GOOD_SCENE).unwrap();
    let out = dir.join("out.png");
    std::fs::write(&out, b"previous").unwrap();
    let run = render_to(&dir.join("scene.toml"), &out, &[]);
    assert_eq!(run.status.code(), Some(2));
    assert_eq!(std::fs::read(&out).unwrap(), b"previous");
}

#[test]
fn image_too_big_for_memory() {
    let dir = scratch("huge-image");
    std::fs::write(dir.join("v.raw"), [7u8; 64]).unwrap();
    std::fs::write(dir.join("scene.toml"), GOOD_SCENE).unwrap();
    let out = dir.join("out.png");
    let run = render_to(
        &dir.join("scene.toml"),
        &out,
        &["--width", "4000000", "--height", "4000000"],
    );
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("this process may allocate"));
    assert!(!out.exists());
}

#[test]
fn io_errors_print_their_cause_once() {
    let dir = scratch("cause-once");
    let run = volray(&["info", dir.join("absent.nii").to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2));
    assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
}

#[test]
fn light_and_scattering_keys_are_checked() {
    let with = |extra: &str| {
        GOOD_SCENE.replace(
            "colormap = \"grey\"",
            &format!("colormap = \"grey\"\n{extra}"),
        )
    };
    assert_refused(
        "shadows-without-shadowed",
        &with("shadows = \"exact\""),
        |_| {},
        &["volume[0].shadows", "phong-shadowed"],
    );
    assert_refused(
        "bad-shadow-grid",
        &with("shading = \"phong-shadowed\"\nshadow_grid = [1, 8, 8]"),
        |_| {},
        &["volume[0].shadow_grid"],
    );
    assert_refused(
        "negative-absorption",
        &with("absorption = [1.0, -0.5, 1.0]"),
        |_| {},
        &["volume[0].absorption"],
    );
    assert_refused(
        "bad-g",
        &with("shading = \"scatter\"\ng = 1.0"),
        |_| {},
        &["volume[0].g", "(-1, 1)"],
    );
    assert_refused(
        "bad-albedo",
        &with("shading = \"scatter\"\nalbedo = \"colour\""),
        |_| {},
        &["volume[0].albedo", "colour"],
    );
    assert_refused(
        "albedo-without-scatter",
        &with("albedo = 0.5"),
        |_| {},
        &["volume[0].albedo", "scatter"],
    );
    assert_refused(
        "zero-spp",
        &format!("{}\n[path]\nspp = 0\n", with("shading = \"scatter\"")),
        |_| {},
        &["path.spp"],
    );
    assert_refused(
        "mixed-integrators",
        &format!(
            "{}\n[[volume]]\ndata = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\ncolormap = \"grey\"\ncenter = [3.0, 0.0, 0.0]\n",
            with("shading = \"scatter\"")
        ),
        |_| {},
        &["path traced"],
    );
}

#[test]
fn truncated_or_foreign_nanovdb_files_are_refused() {
    let scene = GOOD_SCENE.replace(
        "data = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\n",
        "data = \"c.nvdb\"\n",
    );
    let cloud = repo().join("examples/data/teapot_cloud.nvdb");
    let bytes = std::fs::read(&cloud).unwrap();
    assert_refused(
        "nvdb-truncated",
        &scene,
        |dir| std::fs::write(dir.join("c.nvdb"), &bytes[..bytes.len() / 2]).unwrap(),
        &["c.nvdb", "truncated"],
    );
    // A damaged zlib stream (bytes flipped in the middle of the compressed grid).
    let mut damaged = bytes.clone();
    let mid = damaged.len() / 2;
    damaged[mid..mid + 64].iter_mut().for_each(|b| *b ^= 0x5a);
    assert_refused(
        "nvdb-damaged",
        &scene,
        |dir| std::fs::write(dir.join("c.nvdb"), &damaged).unwrap(),
        &["c.nvdb", "ZIP"],
    );
    assert_refused(
        "nvdb-header-only",
        &scene,
        |dir| std::fs::write(dir.join("c.nvdb"), &bytes[..100]).unwrap(),
        &["c.nvdb", "truncated"],
    );
    assert_refused(
        "nvdb-not-vdb",
        &scene,
        |dir| std::fs::write(dir.join("c.nvdb"), [7u8; 64]).unwrap(),
        &["c.nvdb", "NanoVDB"],
    );
}

#[test]
fn procedural_density_errors_name_key_and_column() {
    let scene = GOOD_SCENE.replace(
        "data = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\n",
        "density = \"1 + nosie(2)\"\nresolution = [4, 4, 4]\n",
    );
    assert_refused(
        "density-unknown-name",
        &scene,
        |_| {},
        &["volume[0].density", "column 5", "nosie"],
    );
    // Nesting that would overflow the recursive parser is refused, not a crash.
    let deep = format!("{}1{}", "(".repeat(100_000), ")".repeat(100_000));
    let scene = GOOD_SCENE.replace(
        "data = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\n",
        &format!("density = \"{deep}\"\nresolution = [4, 4, 4]\n"),
    );
    assert_refused(
        "density-too-deep",
        &scene,
        |_| {},
        &["volume[0].density", "nested"],
    );
    let scene = GOOD_SCENE.replace(
        "data = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\n",
        "density = \"x\"\nresolution = [1, 4, 4]\n",
    );
    assert_refused(
        "density-resolution",
        &scene,
        |_| {},
        &["volume[0].resolution"],
    );
}

#[test]
fn too_many_mirror_bounces_are_refused() {
    // Each mirror bounce recurses; a huge max_depth between two mirrors overflowed the stack.
    assert_refused(
        "max-depth",
        &format!("max_depth = 1000000\n{GOOD_SCENE}"),
        |_| {},
        &["max_depth", "64"],
    );
}

#[test]
fn placement_and_transform_keys_are_checked() {
    let with = |extra: &str| {
        GOOD_SCENE.replace(
            "colormap = \"grey\"",
            &format!("colormap = \"grey\"\n{extra}"),
        )
    };
    assert_refused(
        "zero-axis",
        &with("transform = { rotate = { axis = [0.0, 0.0, 0.0], degrees = 30 } }"),
        |_| {},
        &["volume[0].transform.rotate.axis"],
    );
    assert_refused(
        "negative-scale",
        &with("transform = { scale = -1.0 }"),
        |_| {},
        &["volume[0].transform.scale"],
    );
    assert_refused(
        "unknown-transform-key",
        &with("transform = { spin = 3.0 }"),
        |_| {},
        &["scene.toml:", "unknown field `spin`"],
    );
    assert_refused(
        "file-placement-and-box",
        &with("placement = \"file\"\ncenter = [1.0, 0.0, 0.0]"),
        |_| {},
        &["volume[0].center"],
    );
    let sheared = |dir: &Path| {
        let mut f = b"NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nspace directions: (1,0,0) (0.5,1,0) (0,0,1)\n\n".to_vec();
        f.extend([9u8; 64]);
        std::fs::write(dir.join("sheared.nrrd"), f).unwrap();
    };
    let nrrd_scene = GOOD_SCENE
        .replace(
            "data = \"v.raw\"\ndims = [4, 4, 4]\ntype = \"u8\"\n",
            "data = \"sheared.nrrd\"\n",
        )
        .replace(
            "colormap = \"grey\"",
            "colormap = \"grey\"\nplacement = \"file\"",
        );
    assert_refused(
        "sheared-file",
        &nrrd_scene,
        sheared,
        &["volume[0].placement", "sheared.nrrd", "not orthogonal"],
    );
}

#[test]
fn generate_refuses_sizes_it_cannot_write() {
    let dir = scratch("generate-sizes");
    let out = dir.join("ml.nrrd");
    for (size, expect) in [
        ("0", "at least 2"),
        ("1", "at least 2"),
        ("100000", "memory"),
    ] {
        let run = volray(&[
            "generate",
            "marschner-lobb",
            "--size",
            size,
            "-o",
            out.to_str().unwrap(),
        ]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "size {size}: {stderr}");
        assert!(stderr.contains(expect), "size {size}: {stderr}");
    }
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_volume_its_colormap_makes_invisible_is_a_warning() {
    let dir = scratch("invisible");
    let scene = std::fs::read_to_string(repo().join("examples/hydrogen.toml"))
        .unwrap()
        .replace(
            "data = \"data/hydrogen.nrrd\"",
            &format!(
                "data = {:?}",
                repo().join("examples/data/hydrogen.nrrd").to_str().unwrap()
            ),
        );
    // The CT bone preset on a field of values 0 .. 1: nothing reaches its 1250.
    let colormap = scene
        .lines()
        .find(|l| l.starts_with("colormap"))
        .expect("the example names a colormap");
    std::fs::write(
        dir.join("bone.toml"),
        scene.replace(colormap, "colormap = \"ct-bone\""),
    )
    .unwrap();
    let out = dir.join("bone.png");
    let run = render_to(
        &dir.join("bone.toml"),
        &out,
        &["--width", "8", "--height", "8", "--quiet"],
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("volray: warning: volume[0].colormap: zero opacity")
            && stderr.contains("0 .. 1")
            && stderr.contains("visible above 1250"),
        "{stderr}"
    );
    // The example as shipped shows, and says nothing.
    let run = render_to(
        &repo().join("examples/hydrogen.toml"),
        &out,
        &["--width", "8", "--height", "8", "--quiet"],
    );
    assert!(
        run.status.success() && run.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sizes_are_checked_against_the_memory_limits_of_the_process() {
    let text = GOOD_SCENE.replace("[4, 4, 4]", "[1000, 1000, 100]");
    let dir = scratch("max-memory");
    std::fs::write(dir.join("scene.toml"), &text).unwrap();
    let out = dir.join("out.png");
    let scene = dir.join("scene.toml");
    let run = render_to(&scene, &out, &["--max-memory", "64M"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("95.4 MiB of memory, more than the")
            && stderr.contains("(the memory limit set for this process)"),
        "{stderr}"
    );
    // An address-space limit (ulimit -v, in KiB) is honoured the same way.
    let text = GOOD_SCENE.replace("[4, 4, 4]", "[2000, 2000, 1000]");
    std::fs::write(&scene, &text).unwrap();
    let run = std::process::Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2000000 && exec \"$0\" render -q \"$1\" -o \"$2\"")
        .arg(env!("CARGO_BIN_EXE_volray"))
        .args([&scene, &out])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("(the address-space limit (ulimit -v))"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn bad_mesh_files_are_refused_naming_file_and_place() {
    let mesh =
        |file: &str| format!("{GOOD_SCENE}\n[[object]]\nkind = \"mesh\"\nfile = \"{file}\"\n");
    let ply_head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                    property float y\nproperty float z\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n";
    let cases: [(&str, &str, Vec<u8>, &[&str]); 4] = [
        (
            "mesh-truncated-ply",
            "m.ply",
            [ply_head.as_bytes(), &[0u8; 36], &[3, 0, 0, 0, 0]].concat(),
            &["m.ply", "byte 210", "ends inside the data"],
        ),
        (
            "mesh-lying-ply",
            "m.ply",
            ply_head
                .replace("vertex 3", "vertex 900000000")
                .into_bytes(),
            &["m.ply", "declares 900000000 `vertex` records"],
        ),
        (
            "mesh-obj-index",
            "m.obj",
            b"v 0 0 0\nv 1 0 0\nf 1 2 9\n".to_vec(),
            &["m.obj", "line 3", "names vertex 9"],
        ),
        (
            "mesh-unknown-format",
            "m.stl",
            b"solid x\n".to_vec(),
            &["m.stl", "unknown mesh format"],
        ),
    ];
    for (name, file, bytes, expect) in cases {
        assert_refused(
            name,
            &mesh(file),
            |dir| std::fs::write(dir.join(file), &bytes).unwrap(),
            expect,
        );
    }
}
