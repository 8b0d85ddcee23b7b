//! `volray serve`: what it refuses before serving (the page itself is tested in a browser by
//! `crates/volray-serve/tests/browser`).

mod common;
use common::*;

#[test]
fn a_missing_or_broken_scene_is_refused_before_serving() {
    let dir = scratch("serve-bad");
    let missing = dir.join("missing.toml");
    let run = volray(&["serve", missing.to_str().unwrap(), "--port", "0"]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("missing.toml") && err.contains("cannot read"),
        "{err}"
    );

    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "[image]\nwidth = 8\n").unwrap();
    let run = volray(&["serve", broken.to_str().unwrap(), "--port", "0"]);
    assert_eq!(run.status.code(), Some(2));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("broken.toml:1") && err.contains("height"),
        "{err}"
    );

    let run = volray(&["serve", dir.join("missing.nrrd").to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("missing.nrrd"));
}

#[test]
fn the_server_prints_its_address_and_answers_the_page() {
    use std::io::{BufRead, BufReader, Read, Write};
    let scene = repo().join("examples/head.toml");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_volray"))
        .args(["serve", scene.to_str().unwrap(), "--port", "0"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .trim()
        .strip_prefix("volray serve: http://")
        .unwrap_or("");
    let host = address.trim_end_matches('/').to_string();
    let answer = (|| {
        let mut s = std::net::TcpStream::connect(&host).ok()?;
        write!(
            s,
            "GET / HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
        )
        .ok()?;
        let mut body = String::new();
        s.read_to_string(&mut body).ok()?;
        Some(body)
    })();
    child.kill().unwrap();
    child.wait().unwrap();
    let answer = answer.unwrap_or_else(|| panic!("no answer from {line:?}"));
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(answer.contains("/assets/app.js"));
}
