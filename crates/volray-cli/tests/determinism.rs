//! The same scene gives the same bytes with 1 or 2 threads: ray casting with surfaces, the
//! self-shadowed head (light grid) and the path-traced cloud.

mod common;
use common::*;

#[test]
fn one_and_two_threads_give_identical_bytes() {
    for example in ["spheres-in-volume", "head", "cloud"] {
        check(example);
    }
}

fn check(example: &str) {
    let dir = scratch(&format!("determinism-{example}"));
    let scene = repo().join(format!("examples/{example}.toml"));
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        for ext in ["png", "pfm"] {
            let out = dir.join(format!("t{threads}.{ext}"));
            let args = [
                "--threads",
                threads,
                "--width",
                "96",
                "--height",
                "64",
                "--spp",
                "2",
                "-q",
            ];
            let run = render_to(&scene, &out, &args);
            assert!(
                run.status.success(),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
            outputs.push(std::fs::read(&out).unwrap());
        }
    }
    assert_eq!(
        outputs[0], outputs[2],
        "{example}: PNG differs between 1 and 2 threads"
    );
    assert_eq!(
        outputs[1], outputs[3],
        "{example}: PFM differs between 1 and 2 threads"
    );
}

#[test]
fn progressive_passes_end_in_the_same_image() {
    // `--progressive` writes the image after every pass; the final file must be the same bytes
    // as a render that shows nothing on the way.
    let dir = scratch("progressive");
    let scene = repo().join("examples/cloud.toml");
    let mut outputs = Vec::new();
    for extra in [&["--progressive"][..], &[][..]] {
        let out = dir.join(format!("p{}.pfm", extra.len()));
        let mut args = vec!["--width", "24", "--height", "16", "--spp", "5", "-q"];
        args.extend_from_slice(extra);
        let run = render_to(&scene, &out, &args);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(
        outputs[0], outputs[1],
        "progressive output ends in a different image"
    );
    // No temporary file is left beside the output.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "left {left:?}");
}
