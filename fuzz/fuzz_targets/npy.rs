#![no_main]
//! NumPy .npy headers and data from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::npy::read_npy_from(std::path::Path::new("/fuzz/input.npy"), data);
});
