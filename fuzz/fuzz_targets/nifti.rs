#![no_main]
//! NIfTI-1 files, plain or gzipped, from a stream.
mod limits;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let _ = volray::io::nifti::read_nifti_from(std::path::Path::new("/fuzz/input.nii"), data);
});
