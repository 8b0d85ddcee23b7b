#![no_main]
//! NanoVDB files (codec NONE and ZIP): from a stream, and brick 0 of 2 from a file (which
//! follows the lower nodes to the leaves it needs and seeks past the others).
mod limits;

use std::path::PathBuf;
use std::sync::OnceLock;

/// The file each input is written to, one per fuzzing process, left in the temporary folder
/// when the fuzzer stops.
fn input_file() -> &'static PathBuf {
    static FILE: OnceLock<PathBuf> = OnceLock::new();
    FILE.get_or_init(|| {
        std::env::temp_dir().join(format!("volray-fuzz-{}.nvdb", std::process::id()))
    })
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::nanovdb::read_nanovdb_from(std::path::Path::new("/fuzz/input.nvdb"), data);
    let path = input_file();
    if std::fs::write(path, data).is_ok() {
        let brick = volray::io::window::BrickOf {
            rank: 0,
            ranks: 2,
            ghost: 2,
            flip: [false, true, false],
        };
        let _ = volray::io::nanovdb::read_nanovdb_brick(path, Some(&brick));
    }
});
