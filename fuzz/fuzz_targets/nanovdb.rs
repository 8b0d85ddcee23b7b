#![no_main]
//! NanoVDB files (codec NONE and ZIP) from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::nanovdb::read_nanovdb_from(std::path::Path::new("/fuzz/input.nvdb"), data);
});
