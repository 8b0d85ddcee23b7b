#![no_main]
//! A DICOM file (the bytes after the 128-byte preamble and `DICM`), read as a series of one
//! file from a folder of its own.
mod limits;

use std::sync::OnceLock;

static FOLDER: OnceLock<std::path::PathBuf> = OnceLock::new();

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let folder = FOLDER.get_or_init(|| {
        let f = std::env::temp_dir().join(format!("volray-fuzz-dicom-{}", std::process::id()));
        std::fs::create_dir_all(&f).expect("a scratch folder");
        f
    });
    let file = folder.join("slice.dcm");
    let mut bytes = vec![0u8; 128];
    bytes.extend_from_slice(b"DICM");
    bytes.extend_from_slice(data);
    std::fs::write(&file, &bytes).expect("the scratch file");
    let _ = volray::io::dicom::read_dicom(folder, None);
});
