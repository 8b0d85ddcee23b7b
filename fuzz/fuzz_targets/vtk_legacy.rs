#![no_main]
//! Legacy VTK STRUCTURED_POINTS files (ascii and binary) from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::vtk_legacy::read_vtk_legacy_from(
        std::path::Path::new("/fuzz/input.vtk"),
        data,
        None,
    );
});
