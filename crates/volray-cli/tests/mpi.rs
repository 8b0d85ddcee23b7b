//! `mpirun -np N volray render` (the binary built with `--features mpi`) writes the image one
//! process writes: within 1e-5 per channel in PFM and 1/255 in PNG, for 1, 2, 3, 4 and 8
//! ranks (`mpirun --oversubscribe`, so 8 ranks run on 2 cores). `.ci/run` installs OpenMPI and
//! runs these; without the feature they are one ignored test that says so.

mod common;

#[cfg(not(feature = "mpi"))]
#[test]
#[ignore = "needs the binary built with --features mpi and mpirun (OpenMPI): .ci/run runs it"]
fn split_renders_over_mpi_ranks_equal_one_process() {}

#[cfg(feature = "mpi")]
mod with_mpi {
    use super::common::{read_pfm, repo, scratch, volray};
    use std::path::Path;
    use std::process::{Command, Output};
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// `mpirun --oversubscribe -np N volray ARGS`, allowed to run as root (CI containers) and
    /// kept to shared memory between the ranks of this one machine. Each run has a session
    /// directory of its own (`TMPDIR`): the tests start several at once, and OpenMPI's shared
    /// one under `/tmp` is removed by whichever run ends first, which fails a run that is just
    /// creating its own directory inside it.
    fn mpirun(n: usize, args: &[&str]) -> Output {
        static RUNS: AtomicUsize = AtomicUsize::new(0);
        let session = scratch(&format!(
            "ompi-session-{}",
            RUNS.fetch_add(1, Ordering::Relaxed)
        ));
        let out = Command::new("mpirun")
            .args(["--oversubscribe", "-np", &n.to_string()])
            .arg(env!("CARGO_BIN_EXE_volray"))
            .args(args)
            .env("TMPDIR", &session)
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
            .env("OMPI_MCA_btl", "self,vader")
            .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
            .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
            .output()
            .expect("mpirun runs (install openmpi-bin)");
        let _ = std::fs::remove_dir_all(&session);
        out
    }

    fn ok(out: &Output, what: &str) {
        assert!(
            out.status.success(),
            "{what}: {}\n{}",
            String::from_utf8_lossy(&out.stderr),
            String::from_utf8_lossy(&out.stdout)
        );
    }

    fn max_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
            .fold(0.0, f32::max)
    }

    fn strs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }

    fn png_bytes(path: &Path) -> Vec<u8> {
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        buf
    }

    /// One process's render of `scene` against `mpirun -np N` for every rank count, in PFM and
    /// PNG; the ranks render as `how` says ("sort-last" or "image-parallel").
    fn assert_ranks_match(name: &str, scene: &Path, size: &str, how: &str) {
        assert_ranks_match_with(name, scene, &["--width", size, "--height", size], how);
    }

    /// [`assert_ranks_match`] with the options `common` for every render.
    fn assert_ranks_match_with(name: &str, scene: &Path, common: &[&str], how: &str) {
        let dir = scratch(&format!("mpi-{name}"));
        let scene = scene.to_str().unwrap();
        let one_pfm = dir.join("one.pfm");
        let one_png = dir.join("one.png");
        for out in [&one_pfm, &one_png] {
            let mut args = vec!["render", scene, "-q", "-o", out.to_str().unwrap()];
            args.extend_from_slice(common);
            ok(&volray(&args), &format!("{name}: one process"));
        }
        let (_, _, one) = read_pfm(&one_pfm);
        let brightest = one.iter().flatten().fold(0.0f32, |m, &v| m.max(v));
        assert!(brightest > 0.1, "{name}: the image is nearly black");
        let one_png = png_bytes(&one_png);
        for n in [1, 2, 3, 4, 8] {
            let pfm = dir.join(format!("ranks-{n}.pfm"));
            let png = dir.join(format!("ranks-{n}.png"));
            for out in [&pfm, &png] {
                let mut args = vec!["render", scene, "-o", out.to_str().unwrap()];
                args.extend_from_slice(common);
                let run = mpirun(n, &args);
                ok(&run, &format!("{name}: {n} ranks"));
                let stdout = String::from_utf8_lossy(&run.stdout);
                if n > 1 {
                    // Rank 0 alone reports, with a line per rank.
                    assert_eq!(
                        stdout.matches("volray render report").count(),
                        1,
                        "{stdout}"
                    );
                    assert!(
                        stdout.contains(&format!("ranks           {n} ")),
                        "{stdout}"
                    );
                    assert!(
                        stdout.contains(&format!("volray render report ({how} over MPI)")),
                        "{name} renders {how}: {stdout}"
                    );
                }
            }
            let (_, _, split) = read_pfm(&pfm);
            let d = max_difference(&one, &split);
            assert!(d <= 1e-5, "{name}, {n} ranks: PFM differs by {d}");
            let split_png = png_bytes(&png);
            let d8 = one_png
                .iter()
                .zip(&split_png)
                .map(|(a, b)| a.abs_diff(*b))
                .max()
                .unwrap_or(0);
            assert!(d8 <= 1, "{name}, {n} ranks: PNG differs by {d8}/255");
        }
    }

    #[test]
    fn shipped_examples_over_mpi_ranks_equal_one_process() {
        // The emission fields, the CT head with its light grid, cut-away and floor (and
        // cropped in fence mode), the spheres (a mirror among them) inside a volume, the
        // pre-integrated shells and the procedural eroded cube (every brick evaluates its part
        // of the hypertexture).
        for name in [
            "hydrogen",
            "fireball",
            "head",
            "head-fence",
            "spheres-in-volume",
            "shells-preintegrated",
            "eroded-cube",
        ] {
            let scene = repo().join("examples").join(format!("{name}.toml"));
            assert_ranks_match(name, &scene, "160", "sort-last");
        }
        // Jittered samples, each composited over the bricks on its own (fewer samples per
        // pixel than shipped, to keep the test short).
        let scene = repo().join("examples/eroded-cube-jitter.toml");
        let common = ["--width", "120", "--height", "120", "--spp", "4"];
        assert_ranks_match_with("eroded-cube-jitter", &scene, &common, "sort-last");
    }

    #[test]
    #[ignore = "needs ../shared/data beside the checkout (the full CT head): .ci/run runs it"]
    fn the_full_ct_head_over_mpi_ranks_equals_one_process() {
        // The shipped example that reads its data from ../shared: 256x256x113 u16, big-endian,
        // self-shadowed by a light grid, cut away, on a floor.
        let scene = repo().join("examples/cthead.toml");
        assert_ranks_match("cthead", &scene, "160", "sort-last");
    }

    #[test]
    #[ignore = "needs ../shared/data beside the checkout (the CT DICOM series): .ci/run runs it"]
    fn a_dicom_series_over_mpi_ranks_equals_one_process() {
        // 28 CT slices of 512x512 in HU: each rank opens the slices its brick spans and keeps
        // its rows and columns of each; the skin and bone preset spans the range the ranks
        // agree on.
        let series = repo().join("../shared/data/dicom_ct_series");
        let keys = "colormap = \"ct-skin-bone\"\nshading = \"phong\"\n";
        assert_ranks_match(
            "dicom-ct",
            &file_scene("dicom", &series, keys),
            "96",
            "sort-last",
        );
    }

    #[test]
    fn a_nanovdb_grid_over_mpi_ranks_equals_one_process() {
        // The shipped teapot cloud, ray cast: each rank densifies only its brick of the
        // sparse grid.
        let cloud = repo().join("examples/data/teapot_cloud.nvdb");
        let keys = "colormap = [[0.0, 0.0, 0.0, 0.0, 0.0], [50.0, 0.9, 0.9, 1.0, 40.0]]\n\
                    shading = \"lambert\"\n";
        assert_ranks_match(
            "nanovdb",
            &file_scene("nanovdb", &cloud, keys),
            "96",
            "sort-last",
        );
    }

    /// A scene of the volume at `data` (with the volume keys `keys`) fitted in a box of side 2
    /// at the origin, seen from above and in front by a headlight, in a new directory; returns
    /// the scene's path.
    fn file_scene(name: &str, data: &Path, keys: &str) -> std::path::PathBuf {
        let scene = scratch(&format!("mpi-{name}-scene")).join("scene.toml");
        let text = format!(
            "[image]\nwidth = 96\nheight = 96\n[camera]\nkind = \"perspective\"\n\
             eye = [2.6, -3.6, 1.6]\n\
             lookat = [0.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov = 36.0\n\
             [[light]]\nkind = \"headlight\"\n[[volume]]\ndata = {:?}\n\
             center = [0.0, 0.0, 0.0]\nsize = 2.0\n{keys}",
            data.display().to_string()
        );
        std::fs::write(&scene, text).unwrap();
        scene
    }

    #[test]
    fn a_step_reaching_beyond_the_ghost_layers_counted_before_reading_splits_over_mpi_ranks() {
        // The CT head's cells are 3.2 x 3.2 x 1.5 mm: pre-integrated at two cells a step, the
        // step reaches 3.7 cells along the slices, more than the layers counted before the
        // file gives its spacing; each rank reads its brick again with enough.
        let text = std::fs::read_to_string(repo().join("examples/head.toml")).unwrap();
        assert_eq!(text.matches("cell_step = 0.25").count(), 1);
        let data = repo().join("examples/data");
        let text = text
            .replace("cell_step = 0.25", "cell_step = 2.0\npreintegrated = true")
            .replace("\"data/", &format!("\"{}/", data.display()));
        let scene = scratch("mpi-preintegrated-head-scene").join("head.toml");
        std::fs::write(&scene, text).unwrap();
        assert_ranks_match("preintegrated-head", &scene, "96", "sort-last");
    }

    #[test]
    fn depth_images_over_mpi_ranks_equal_one_process() {
        // The spheres inside a volume: the depth is a sphere's, the floor's or where the
        // volume's opacity reaches one half, found in whichever brick it lies.
        let scene = repo().join("examples/spheres-in-volume.toml");
        assert_depths_match("mpi-depth", &scene);
        // Opaque isosurfaces: the depth of the first crossing, which may lie between two
        // bricks' samples.
        let iso = "mode = \"isosurface\"\niso = [90.0, 170.0]\n";
        assert_depths_match(
            "mpi-iso-depth",
            &mlobb_scene("mpi-iso-depth-scene", 64, iso),
        );
        // Translucent ones: the crossing that takes the transmittance to one half.
        let translucent = format!("{iso}iso_opacity = [0.4, 0.7]\n");
        assert_depths_match(
            "mpi-translucent-iso-depth",
            &mlobb_scene("mpi-translucent-iso-depth-scene", 64, &translucent),
        );
        // A projection: where the opacity of its samples reaches one half.
        assert_depths_match(
            "mpi-mip-depth",
            &mlobb_scene("mpi-mip-depth-scene", 64, "mode = \"mip\"\n"),
        );
    }

    /// `scene`'s depth image over 1 to 8 ranks, rendered sort-last, has the bytes of one
    /// process's, of which at least a quarter of the pixels are finite.
    fn assert_depths_match(name: &str, scene: &Path) {
        let dir = scratch(name);
        let scene = scene.to_str().unwrap();
        let size = ["--width", "120", "--height", "120"];
        let render = |depth: &Path, out: &Path| {
            let mut args = vec!["render", scene, "-o", out.to_str().unwrap()];
            args.extend_from_slice(&size);
            args.extend_from_slice(&["--depth", depth.to_str().unwrap()]);
            args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
        };
        let (one_depth, one_image) = (dir.join("one-depth.pfm"), dir.join("one.pfm"));
        let mut one_args = render(&one_depth, &one_image);
        one_args.push("-q".into());
        ok(&volray(&strs(&one_args)), "one process");
        let one = std::fs::read(&one_depth).unwrap();
        // A grey PFM: three header lines, then a float a pixel.
        let header = one
            .iter()
            .enumerate()
            .filter(|&(_, &b)| b == b'\n')
            .nth(2)
            .map(|(i, _)| i + 1)
            .unwrap();
        let finite = one[header..]
            .chunks_exact(4)
            .filter(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite())
            .count();
        assert!(
            finite > 120 * 120 / 4,
            "{name}: {finite} pixels have a depth"
        );
        for n in [1, 2, 3, 4, 8] {
            let (depth, image) = (dir.join(format!("depth-{n}.pfm")), dir.join("split.pfm"));
            let run = mpirun(n, &strs(&render(&depth, &image)));
            ok(&run, &format!("{n} ranks"));
            let stdout = String::from_utf8_lossy(&run.stdout);
            assert!(
                n == 1 || stdout.contains("volray render report (sort-last over MPI)"),
                "{name}: the depth renders sort-last: {stdout}"
            );
            assert!(
                std::fs::read(&depth).unwrap() == one,
                "{name}, {n} ranks: the depth differs"
            );
        }
    }

    #[test]
    fn examples_beyond_the_split_over_mpi_ranks_equal_one_process() {
        // Image-parallel, every rank holding the whole scene: two volumes (the head and its
        // hot spot) and the path-traced clouds (fewer samples per pixel than shipped, to keep
        // the test short).
        for (name, spp) in [
            ("head-overlay", None),
            ("cloud", Some("4")),
            ("cloud-puff", Some("8")),
        ] {
            let scene = repo().join("examples").join(format!("{name}.toml"));
            let mut common = vec!["--width", "120", "--height", "120"];
            if let Some(spp) = spp {
                common.extend_from_slice(&["--spp", spp]);
            }
            assert_ranks_match_with(name, &scene, &common, "image-parallel");
        }
    }

    /// The bench scene (Phong headlight, VTK's termination) on a generated `size`^3 lattice,
    /// with `extra` TOML appended, in a new directory `name`; returns the scene's path.
    fn mlobb_scene(name: &str, size: usize, extra: &str) -> std::path::PathBuf {
        let dir = scratch(name);
        let data = dir.join("mlobb.nrrd");
        let size = size.to_string();
        let generate = ["generate", "marschner-lobb", "--size", &size, "-o"];
        let mut args = generate.to_vec();
        args.push(data.to_str().unwrap());
        ok(&volray(&args), "generate");
        let text = std::fs::read_to_string(repo().join("bench/mlobb.toml"))
            .unwrap()
            .replace("data/mlobb_256.nrrd", "mlobb.nrrd");
        std::fs::copy(
            repo().join("bench/mlobb.colormap.txt"),
            dir.join("mlobb.colormap.txt"),
        )
        .unwrap();
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, text + extra).unwrap();
        scene
    }

    #[test]
    fn marschner_lobb_over_mpi_ranks_equals_one_process() {
        let scene = mlobb_scene("mpi-mlobb-scene", 96, "");
        assert_ranks_match("mlobb", &scene, "128", "sort-last");
        // Its maximum intensity projection: the bricks' maxima merged in any order.
        let scene = mlobb_scene("mpi-mlobb-mip-scene", 96, "mode = \"mip\"\n");
        assert_ranks_match("mlobb-mip", &scene, "128", "sort-last");
    }

    #[test]
    fn opaque_surfaces_over_mpi_ranks_equal_one_process() {
        // A sphere through the volume's box and a floor below it, lit through the volume by
        // a light above: the shadow rays cross the bricks of several ranks.
        let surfaces = r#"
[[light]]
kind = "point"
position = [60.0, 200.0, 900.0]
color = [0.9, 0.9, 0.9]

[[material]]
name = "blue"
kind = "phong"
diffuse = [0.15, 0.3, 0.8]
specular = [0.5, 0.5, 0.5]
shininess = 40

[[material]]
name = "floor"
kind = "lambert"
diffuse = [0.6, 0.6, 0.6]

[[object]]
kind = "sphere"
material = "blue"
center = [250.0, 160.0, 110.0]
radius = 55.0

[[object]]
kind = "plane"
material = "floor"
point = [0.0, 0.0, -30.0]
normal = [0.0, 0.0, 1.0]
"#;
        let scene = mlobb_scene("mpi-surfaces-scene", 96, surfaces);
        assert_ranks_match("surfaces", &scene, "128", "sort-last");
        // The volume as two opaque isosurfaces among them: each rank finds the crossings in
        // its brick and shades the visible ones with the light through every brick, and the
        // isosurfaces shadow the sphere and the floor across the bricks.
        let iso =
            "mode = \"isosurface\"\niso = [90.0, 170.0]\niso_material = [\"blue\", \"floor\"]\n";
        let scene = mlobb_scene("mpi-isosurfaces-scene", 96, &format!("{iso}{surfaces}"));
        assert_ranks_match("isosurfaces", &scene, "128", "sort-last");
        // Translucent: every crossing a ray shows, over several bricks, is shaded with the
        // light through every brick and weighted by the transmittance in front of it.
        let translucent = format!("{iso}iso_opacity = [0.4, 0.7]\n{surfaces}");
        let scene = mlobb_scene("mpi-translucent-isosurfaces-scene", 96, &translucent);
        assert_ranks_match("translucent isosurfaces", &scene, "128", "sort-last");
        // The maximum intensity projection with the sphere a mirror: each mirror ray is
        // projected through every brick in its own direction and its partials merged.
        let mirror = surfaces.replace("shininess = 40\n", "shininess = 40\nreflect = 0.6\n");
        assert_ne!(mirror, surfaces);
        let scene = mlobb_scene(
            "mpi-mip-mirror-scene",
            96,
            &format!("mode = \"mip\"\n{mirror}"),
        );
        assert_ranks_match("MIP with a mirror", &scene, "128", "sort-last");
    }

    #[test]
    fn a_volume_too_large_for_one_process_renders_over_four_ranks() {
        // 384^3 u8 (54 MiB) under a 48 MiB limit: one process refuses it before allocating;
        // four ranks each read a quarter of the file and render the image one process
        // without the limit renders.
        let scene = mlobb_scene("mpi-max-memory", 384, "");
        let dir = scene.parent().unwrap().to_path_buf();
        let scene = scene.to_str().unwrap();
        let image = ["--width", "96", "--height", "96", "-q"];
        let render = |limit: Option<&str>, out: &Path| {
            let mut args = limit.map_or(vec![], |l| vec!["--max-memory", l]);
            args.extend_from_slice(&["render", scene, "-o", out.to_str().unwrap()]);
            args.extend_from_slice(&image);
            args.into_iter().map(str::to_owned).collect::<Vec<_>>()
        };
        let refused = dir.join("refused.png");
        let out = volray(&strs(&render(Some("48M"), &refused)));
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("need 54.0 MiB"), "{stderr}");
        assert!(!refused.exists(), "nothing written");
        let one = dir.join("one.png");
        ok(&volray(&strs(&render(None, &one))), "one process, no limit");
        let four = dir.join("four.png");
        ok(&mpirun(4, &strs(&render(Some("48M"), &four))), "4 ranks");
        let (a, b) = (png_bytes(&one), png_bytes(&four));
        assert!(a.iter().any(|&v| v > 25), "the image is nearly black");
        let worst = a.iter().zip(&b).map(|(p, q)| p.abs_diff(*q)).max();
        assert!(worst <= Some(1), "4 ranks differ by {worst:?}/255");
    }

    #[test]
    fn orbit_frames_shared_over_ranks_are_one_process_frames() {
        // Image-parallel: each rank renders every third frame of the whole scene (here the
        // CT head with its shadows and floor).
        let scene = repo().join("examples/head.toml");
        let scene = scene.to_str().unwrap();
        let dir = scratch("mpi-orbit");
        let (one, split) = (dir.join("one.png"), dir.join("split.png"));
        let size = ["--width", "48", "--height", "40", "--orbit", "5", "-q"];
        let mut args = vec!["render", scene, "-o", one.to_str().unwrap()];
        args.extend_from_slice(&size);
        ok(&volray(&args), "one process");
        let mut args = vec!["render", scene, "-o", split.to_str().unwrap()];
        args.extend_from_slice(&size);
        ok(&mpirun(3, &args), "3 ranks");
        for i in 0..5 {
            let a = png_bytes(&dir.join(format!("one-{i:03}.png")));
            let b = png_bytes(&dir.join(format!("split-{i:03}.png")));
            assert_eq!(a, b, "frame {i}");
        }
        let gif = |p: &str| std::fs::read(dir.join(p)).unwrap();
        assert_eq!(
            gif("one.gif"),
            gif("split.gif"),
            "the GIFs are the same bytes"
        );
    }

    #[test]
    fn a_scene_beyond_the_split_and_the_memory_limit_is_refused_once_with_exit_2() {
        // Self-shadowing by exact shadow rays is not split into bricks; rendered
        // image-parallel, every rank would hold the whole 54 MiB volume, beyond the 48 MiB
        // limit.
        let scene = mlobb_scene("mpi-refused", 384, "");
        let text = std::fs::read_to_string(&scene).unwrap().replace(
            "shading = \"phong\"",
            "shading = \"phong-shadowed\"\nshadows = \"exact\"",
        );
        std::fs::write(&scene, text).unwrap();
        let out = scene.with_file_name("mip.png");
        let args = [
            "--max-memory",
            "48M",
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--width",
            "32",
            "--height",
            "32",
        ];
        let run = mpirun(3, &args);
        assert_eq!(run.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(
            stderr.matches("volray: error:").count(),
            1,
            "one rank tells: {stderr}"
        );
        assert!(
            stderr.contains("not split into bricks (self-shadowing by exact shadow rays"),
            "{stderr}"
        );
        assert!(stderr.contains("need 54.0 MiB"), "{stderr}");
        assert!(!out.exists(), "nothing written");
        // Without the limit the ranks share the image.
        let run = mpirun(3, &args[2..]);
        ok(&run, "3 ranks, no limit");
        assert!(out.exists());
    }

    #[test]
    fn an_iso_value_outside_the_whole_data_is_refused_over_ranks_as_by_one_process() {
        // No brick alone can tell whether an iso-value lies in the whole data's range
        // (0 .. 255): the ranks agree on that range, refuse 300 with one process's error,
        // once, writing nothing, and render 254.9, which few bricks' values reach.
        let scene = mlobb_scene(
            "mpi-iso-range",
            32,
            "mode = \"isosurface\"\niso = [300.0]\n",
        );
        let out = scene.with_file_name("out.png");
        let args = [
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ];
        let one = volray(&args);
        let one_err = String::from_utf8_lossy(&one.stderr);
        assert_eq!(one.status.code(), Some(2), "{one_err}");
        assert!(
            one_err.contains("volume[0].iso[0]: 300 is outside"),
            "{one_err}"
        );
        let run = mpirun(3, &args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{stderr}");
        assert_eq!(
            stderr.matches("volray: error:").count(),
            1,
            "one rank tells: {stderr}"
        );
        let line = one_err
            .lines()
            .find(|l| l.contains("volray: error:"))
            .unwrap();
        assert!(stderr.contains(line), "{stderr}");
        assert!(!out.exists(), "nothing written");
        let text = std::fs::read_to_string(&scene).unwrap();
        std::fs::write(&scene, text.replace("iso = [300.0]", "iso = [254.9]")).unwrap();
        ok(&mpirun(3, &args), "an iso-value inside the whole range");
        assert!(out.exists());
    }

    #[test]
    fn progressive_renders_over_ranks_end_with_one_process_image() {
        // A path-traced cloud (image-parallel: rank 0 writes every pass's gathered image) and
        // the CT head (split: one pass, as in one process).
        let dir = scratch("mpi-progressive");
        for (name, n, spp) in [("cloud-puff", 3, "4"), ("head", 2, "1")] {
            let scene = repo().join("examples").join(format!("{name}.toml"));
            let scene = scene.to_str().unwrap();
            let (one, split) = (
                dir.join(format!("{name}-1.png")),
                dir.join(format!("{name}-n.png")),
            );
            let size = [
                "--width",
                "64",
                "--height",
                "64",
                "--spp",
                spp,
                "--progressive",
                "-q",
            ];
            let mut args = vec!["render", scene, "-o", one.to_str().unwrap()];
            args.extend_from_slice(&size);
            ok(&volray(&args), "one process");
            let mut args = vec!["render", scene, "-o", split.to_str().unwrap()];
            args.extend_from_slice(&size);
            let run = mpirun(n, &args);
            ok(&run, &format!("{name}: {n} ranks"));
            assert_eq!(png_bytes(&one), png_bytes(&split), "{name}");
        }
    }

    #[test]
    fn data_warnings_are_printed_once_over_ranks() {
        // The CT bone preset on the hydrogen field (values 0 .. 1): nothing shows, which rank
        // 0 tells once, split into bricks (one sample per pixel) or not (two).
        let dir = scratch("mpi-warnings");
        let data = repo().join("examples/data/hydrogen.nrrd");
        let scene = std::fs::read_to_string(repo().join("examples/hydrogen.toml"))
            .unwrap()
            .replace(
                "data = \"data/hydrogen.nrrd\"",
                &format!("data = {:?}", data.to_str().unwrap()),
            );
        let colormap = scene.lines().find(|l| l.starts_with("colormap")).unwrap();
        let path = dir.join("bone.toml");
        std::fs::write(&path, scene.replace(colormap, "colormap = \"ct-bone\"")).unwrap();
        for spp in ["1", "2"] {
            let out = dir.join(format!("bone-{spp}.png"));
            let (path, out) = (path.to_str().unwrap(), out.to_str().unwrap());
            let size = ["--width", "16", "--height", "16", "-q", "--spp", spp];
            let mut args = vec!["render", path, "-o", out];
            args.extend_from_slice(&size);
            let run = mpirun(3, &args);
            ok(&run, &format!("spp {spp}"));
            let stderr = String::from_utf8_lossy(&run.stderr);
            assert_eq!(
                stderr
                    .matches("volray: warning: volume[0].colormap")
                    .count(),
                1,
                "spp {spp}: {stderr}"
            );
        }
    }
}
