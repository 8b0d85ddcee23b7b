#![no_main]
//! VTK XML ImageData files (ascii, base64, appended, zlib blocks) from memory.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::vti::read_vti_from(
        std::path::Path::new("/fuzz/input.vti"),
        std::io::Cursor::new(data),
        data.len() as u64,
        None,
    );
});
