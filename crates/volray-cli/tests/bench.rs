//! `volray generate` and `volray bench` work end to end (on a tiny stand-in for the 256^3
//! Marschner-Lobb data, so the test stays fast).

mod common;
use common::*;

#[test]
fn bench_writes_json_with_fast_and_reference_figures() {
    let dir = scratch("bench");
    std::fs::create_dir_all(dir.join("data")).unwrap();
    let data = dir.join("data/mlobb_256.nrrd");
    let run = volray(&[
        "generate",
        "marschner-lobb",
        "--size",
        "24",
        "-o",
        data.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let info = volray(&["info", data.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&info.stdout).contains("24 x 24 x 24"));
    let scene = std::fs::read_to_string(repo().join("bench/mlobb.toml"))
        .unwrap()
        .replace("width = 512", "width = 32")
        .replace("height = 512", "height = 32");
    std::fs::write(dir.join("mlobb.toml"), scene).unwrap();
    std::fs::copy(
        repo().join("bench/mlobb.colormap.txt"),
        dir.join("mlobb.colormap.txt"),
    )
    .unwrap();
    let json = dir.join("figures.json");
    let run = volray(&[
        "bench",
        "mlobb",
        "--frames",
        "2",
        "--bench-dir",
        dir.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = String::from_utf8_lossy(&run.stdout);
    assert!(out.contains("mlobb") && out.contains("speedup"), "{out}");
    let text = std::fs::read_to_string(&json).unwrap();
    for key in [
        "\"median_ms\"",
        "\"min_ms\"",
        "\"volume_samples\"",
        "\"samples_per_s\"",
        "\"rays_per_s\"",
        "\"reference_ms\"",
        "\"speedup\"",
        "\"peak_mib\"",
    ] {
        assert!(text.contains(key), "{key} missing in {text}");
    }
    assert!(!text.contains("\"volume_samples\": 0,"), "{text}");
    let unknown = volray(&["bench", "nope", "--bench-dir", dir.to_str().unwrap()]);
    assert_eq!(unknown.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("unknown workload"));
}
