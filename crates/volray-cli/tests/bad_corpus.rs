//! The hand-made bad inputs of `tests/bad/` (listed with what each must give in
//! `tests/bad/cases.toml`) through the CLI under a 4 GiB address-space limit: each exits as
//! listed within a second, a refusal is one line naming the file and the key or byte offset,
//! nothing panics, and nothing is left behind in the output folder.

mod common;
use common::*;
use serde::Deserialize;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Corpus {
    case: Vec<Case>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    args: Vec<String>,
    #[serde(default = "refused")]
    exit: i32,
    #[serde(default)]
    expect: Vec<String>,
    /// Files or folders of the output folder that may remain (made before the run when the
    /// case refuses, so that a folder can stand where an image is asked for).
    #[serde(default)]
    keeps: Vec<String>,
}

fn refused() -> i32 {
    2
}

/// The 4 GiB address-space limit of every run, in KiB for `ulimit -v`.
const ADDRESS_SPACE_KIB: u64 = 4 << 20;

/// A case's time bound. The machine running the tests may be busy with other tests, so a run
/// over it is tried twice more before the case fails.
const TIME_BOUND: Duration = Duration::from_secs(1);

fn run_limited(args: &[String]) -> (Output, Duration) {
    let start = Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""
        ))
        .arg(env!("CARGO_BIN_EXE_volray"))
        .args(args)
        .output()
        .unwrap();
    (out, start.elapsed())
}

fn check(case: &Case, bad: &Path, out: &Path) {
    let name = &case.name;
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| {
            a.replace("{bad}", bad.to_str().unwrap())
                .replace("{out}", out.to_str().unwrap())
        })
        .collect();
    if case.exit != 0 {
        for keep in &case.keeps {
            std::fs::create_dir_all(out.join(keep)).unwrap();
        }
    }
    let (mut run, mut elapsed) = run_limited(&args);
    for _ in 0..2 {
        if elapsed < TIME_BOUND {
            break;
        }
        (run, elapsed) = run_limited(&args);
    }
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(case.exit), "{name}: {stderr}");
    assert!(elapsed < TIME_BOUND, "{name}: took {elapsed:?}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"),
        "{name}: {stderr}"
    );
    for e in &case.expect {
        assert!(
            stderr.contains(e.as_str()),
            "{name}: `{e}` not in: {stderr}"
        );
    }
    if case.exit == 2 {
        assert_eq!(stderr.trim().lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.starts_with("volray: error: "), "{name}: {stderr}");
    }
    let left: Vec<String> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !case.keeps.contains(n))
        .collect();
    assert!(left.is_empty(), "{name}: left {left:?}");
    for keep in case.keeps.iter().filter(|k| k.ends_with(".pfm")) {
        let (_, _, pixels) = read_pfm(&out.join(keep));
        assert!(
            pixels.iter().flatten().all(|c| c.is_finite()),
            "{name}: a non-finite pixel in {keep}"
        );
    }
}

#[test]
fn every_bad_input_of_the_corpus_is_handled_as_listed() {
    let bad = repo().join("crates/volray-cli/tests/bad");
    let text = std::fs::read_to_string(bad.join("cases.toml")).unwrap();
    let corpus: Corpus = toml::from_str(&text).unwrap();
    assert!(corpus.case.len() >= 40, "{} cases", corpus.case.len());
    for (i, case) in corpus.case.iter().enumerate() {
        let out = scratch(&format!("bad-corpus-{i}"));
        check(case, &bad, &out);
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn a_nrrd_header_without_newlines_fails_at_its_bound() {
    let dir = scratch("bad-corpus-no-newline");
    let mut bytes = b"NRRD0004\n".to_vec();
    bytes.extend(std::iter::repeat_n(b'a', 3 << 20));
    std::fs::write(dir.join("no-newline.nrrd"), bytes).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let case = Case {
        name: "a NRRD header line of 3 MiB".into(),
        args: vec![
            "info".into(),
            dir.join("no-newline.nrrd").display().to_string(),
        ],
        exit: 2,
        expect: vec!["no-newline.nrrd".into(), "longer than 1 MiB".into()],
        keeps: vec![],
    };
    check(&case, &dir, &out);
}
