#![no_main]
//! Scene TOML, parsed and built (files it names are looked for in a folder that does not
//! exist, so only absolute paths reach the readers).
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::working(4 << 20);
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = volray::io::scene_from_text(std::path::Path::new("/fuzz/none/scene.toml"), text);
    }
});
