#![no_main]
//! MetaImage headers and local data (raw, zlib, gzip, ascii) from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ =
        volray::io::metaimage::read_metaimage_from(std::path::Path::new("/fuzz/input.mha"), data);
});
