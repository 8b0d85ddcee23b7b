#![no_main]
//! PLY meshes (ascii and binary) from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let path = std::path::Path::new("/fuzz/input.ply");
    let _ = volray::io::mesh::read_ply_from(path, &mut &data[..], data.len() as u64);
});
