#![no_main]
//! NRRD headers and attached data (raw, gzip, ascii) from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::nrrd::read_nrrd_from(std::path::Path::new("/fuzz/input.nrrd"), data);
});
