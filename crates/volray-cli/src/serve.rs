//! `volray serve SCENE | FILE`: the browser viewer. A scene file is served as written; a volume
//! file is framed, lit and classified as `volray view` would, and that scene is served.

use crate::args::{
    DEFAULT_AZIMUTH, DEFAULT_ELEVATION, DEFAULT_SIZE, DEFAULT_ZOOM, Layers, ServeArgs, ViewArgs,
};
use anyhow::Result;
use std::path::PathBuf;
use volray_serve::{Ready, ServeOptions};

pub fn run(args: ServeArgs) -> Result<()> {
    let file = args.source.file.clone();
    let is_scene = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
    let (scene_path, scene_text) = if is_scene {
        let text = std::fs::read_to_string(&file)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the scene file: {e}", file.display()))?;
        (file.clone(), text)
    } else {
        let options = args.source.read_options()?;
        let loaded = volray::io::read_volume(&file, &options)?;
        let view = ViewArgs {
            source: args.source,
            preset: args.preset,
            mode: args.mode,
            output: None,
            layers: Layers::default(),
            azimuth: DEFAULT_AZIMUTH,
            elevation: DEFAULT_ELEVATION,
            zoom: DEFAULT_ZOOM,
            size: DEFAULT_SIZE,
            save_scene: None,
            orbit: None,
            threads: args.threads,
            quiet: true,
        };
        let text = crate::view::scene_text(&view, &loaded)?;
        // Relative names in the framed scene would be found beside this (absent) file: the
        // volume's own path is already absolute.
        (PathBuf::from("view.toml"), text)
    };
    let open = args.open;
    volray_serve::serve(
        ServeOptions {
            scene_path,
            scene_text,
            host: args.host,
            port: args.port,
            threads: args.threads.unwrap_or(0),
            max_pages: args.max_pages,
        },
        |ready: &Ready| {
            for warning in &ready.warnings {
                eprintln!("volray: warning: {warning}");
            }
            // The address on stdout, alone on its line, for scripts that start the server.
            let _ = outln!("volray serve: {}", ready.url);
            let _ = std::io::Write::flush(&mut std::io::stdout());
            if !ready.addr.ip().is_loopback() {
                eprintln!(
                    "volray: the server is reachable from other machines; requests need the token above"
                );
            }
            if open {
                open_browser(&ready.url);
            }
        },
    )
}

/// Opens `url` in the desktop's browser; a headless machine has none, which is said and not an
/// error (the address is printed).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    if std::process::Command::new(opener)
        .arg(url)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .is_err()
    {
        eprintln!("volray: warning: cannot start `{opener}` to open the page; open {url} by hand");
    }
}
