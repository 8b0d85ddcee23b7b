#![no_main]
//! Wavefront OBJ meshes from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let path = std::path::Path::new("/fuzz/input.obj");
    let _ = volray::io::mesh::read_obj_from(path, &mut &data[..], data.len() as u64);
});
