#![no_main]
//! Raw volumes: the layout a scene or `volray info` gives (dims, voxel type, byte order) and
//! the bytes that follow, decoded whole and streamed.
mod limits;

use volray::io::raw::{Endian, decode, read_voxels};
use volray::volume::VoxelType;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    limits::init();
    let Some((head, bytes)) = data.split_first_chunk::<8>() else {
        return;
    };
    let dims = [0, 1, 2].map(|a| usize::from(u16::from_le_bytes([head[2 * a], head[2 * a + 1]])));
    let voxel_type = VoxelType::ALL[usize::from(head[6] % 8)];
    let endian = if head[7] & 1 == 0 {
        Endian::Little
    } else {
        Endian::Big
    };
    let _ = decode(bytes, dims, voxel_type, endian);
    let _ = read_voxels(
        std::path::Path::new("/fuzz/input.raw"),
        &mut &bytes[..],
        dims,
        voxel_type,
        endian,
    );
});
