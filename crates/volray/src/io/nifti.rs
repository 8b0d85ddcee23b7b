//! NIfTI-1 `.nii` and `.nii.gz` files, through the `nifti` crate.
//!
//! The header is read (by the crate) and checked first (dims, type, memory), then the voxels
//! are streamed from `vox_offset`. Data with a
//! scaling (`scl_slope` not 0 or 1, or `scl_inter` not 0) is converted to f32 with the scaling
//! applied; unscaled data keeps its native type. Spacing comes from `pixdim[1..4]`; the
//! placement (NIfTI's world is RAS+, volray's frame for files) from the sform when its code is
//! set, else from the qform (quaternion, offset, `pixdim` and the `qfac` sign in `pixdim[0]`),
//! as nibabel chooses; a file with neither has none.

use super::memory::file_volume_bytes;
use super::raw::{Endian, read_voxels};
use super::volume_file::{FilePlacement, LoadedVolume};
use super::window::{BrickOf, brick_window, read_window_streaming};
use crate::error::{Error, Result};
use crate::math::{Mat3, Quat, Vec3};
use crate::volume::{Grid, VoxelData, VoxelType};
use nifti::{NiftiHeader, NiftiType};
use std::io::{BufRead, Read};
use std::path::Path;

/// Reads a NIfTI-1 volume: voxels, spacing and placement.
pub fn read_nifti(path: &Path) -> Result<LoadedVolume> {
    read_nifti_brick(path, None)
}

/// [`read_nifti`] of one brick of the volume (all of it for `None`): the voxels are streamed
/// (decompressed for `.nii.gz`) up to the brick's last row, those outside it dropped, so
/// memory holds only the brick.
pub fn read_nifti_brick(path: &Path, brick: Option<&BrickOf>) -> Result<LoadedVolume> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    read_nifti_brick_from(path, std::io::BufReader::new(file), brick)
}

/// The bytes of a NIfTI-1 header.
const HEADER_BYTES: usize = 348;

/// [`read_nifti`] from a stream (a socket, an archive member, bytes in memory), gzipped or not
/// (told by the gzip magic, whatever the name); `path` names the source in errors. One pass:
/// the header, then the voxels streamed from `vox_offset` on, so memory peaks near the voxels'
/// size.
///
/// ```
/// use std::path::Path;
/// use volray::io::nifti::read_nifti_from;
///
/// let e = read_nifti_from(Path::new("memory.nii"), &b"not a header"[..]).unwrap_err();
/// assert!(e.to_string().contains("memory.nii"), "{e}");
/// ```
pub fn read_nifti_from(path: &Path, reader: impl BufRead) -> Result<LoadedVolume> {
    read_nifti_brick_from(path, reader, None)
}

fn read_nifti_brick_from(
    path: &Path,
    reader: impl BufRead,
    brick: Option<&BrickOf>,
) -> Result<LoadedVolume> {
    let mut reader = reader;
    let gzipped = reader
        .fill_buf()
        .map_err(|e| Error::io(path, e))?
        .starts_with(&[0x1f, 0x8b]);
    let mut reader: Box<dyn Read> = if gzipped {
        Box::new(flate2::bufread::GzDecoder::new(reader))
    } else {
        Box::new(reader)
    };
    let truncated = || {
        Error::data(
            path,
            "not a NIfTI-1 file, or truncated: the file ended early",
        )
    };
    let mut head = [0u8; HEADER_BYTES];
    reader.read_exact(&mut head).map_err(|e| match e.kind() {
        std::io::ErrorKind::UnexpectedEof => truncated(),
        _ if gzipped => Error::data(path, format!("gzip data is corrupt: {e}")),
        _ => Error::io(path, e),
    })?;
    let header = NiftiHeader::from_reader(&head[..]).map_err(|e| match e {
        nifti::NiftiError::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => truncated(),
        nifti::NiftiError::Io(e) => Error::io(path, e),
        other => Error::data(path, format!("not a readable NIfTI-1 file: {other}")),
    })?;
    let (dims, voxel_type) = check_header(path, &header)?;
    let window = brick_window(path, brick, dims)?;
    let whole = window.is_whole(dims);
    file_volume_bytes(path, dims, voxel_type, &window)?;
    let endian = match header.endianness {
        nifti::Endianness::Little => Endian::Little,
        nifti::Endianness::Big => Endian::Big,
    };
    // `vox_offset` counts from the start of the file, the header included.
    let offset = (header.vox_offset.max(0.0) as u64).saturating_sub(HEADER_BYTES as u64);
    let skipped = std::io::copy(&mut (&mut reader).take(offset), &mut std::io::sink())
        .map_err(|e| Error::io(path, e))?;
    if skipped < offset {
        return Err(Error::data(
            path,
            "truncated: the file ends before vox_offset",
        ));
    }
    let data = if whole {
        read_voxels(path, &mut reader, dims, voxel_type, endian)?
    } else {
        read_window_streaming(path, &mut reader, dims, window, voxel_type, endian)?
    };
    let spacing = Vec3::new(header.pixdim[1], header.pixdim[2], header.pixdim[3]);
    let spacing = (spacing.is_finite() && spacing.min_element() > 0.0).then_some(spacing);
    let (slope, inter) = (header.scl_slope, header.scl_inter);
    let data =
        if slope != 0.0 && (slope != 1.0 || inter != 0.0) && slope.is_finite() && inter.is_finite()
        {
            scaled(&data, slope, inter)?
        } else {
            data
        };
    let loaded = LoadedVolume::placed(data, spacing, placement(&header));
    Ok(if whole {
        loaded
    } else {
        loaded.in_whole(dims, window.lo)
    })
}

/// The index-to-world map of the header: the sform when `sform_code` is set, else the qform
/// when `qform_code` is; `None` when neither is, or its numbers are not finite.
fn placement(h: &NiftiHeader) -> Option<FilePlacement> {
    let p = if h.sform_code > 0 {
        let rows = [h.srow_x, h.srow_y, h.srow_z];
        FilePlacement {
            origin: Vec3::new(rows[0][3], rows[1][3], rows[2][3]),
            axes: [0, 1, 2].map(|a| Vec3::new(rows[0][a], rows[1][a], rows[2][a])),
        }
    } else if h.qform_code > 0 {
        let (b, c, d) = (h.quatern_b, h.quatern_c, h.quatern_d);
        let a = (1.0 - (b * b + c * c + d * d)).max(0.0).sqrt();
        let r = Mat3::from_quat(Quat::from_xyzw(b, c, d, a).normalize());
        let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
        let scale = [h.pixdim[1], h.pixdim[2], h.pixdim[3] * qfac];
        FilePlacement {
            origin: Vec3::new(h.quatern_x, h.quatern_y, h.quatern_z),
            axes: [0, 1, 2].map(|i| r.col(i) * scale[i]),
        }
    } else {
        return None;
    };
    (p.origin.is_finite() && p.axes.iter().all(|a| a.is_finite())).then_some(p)
}

/// Dims and voxel type from the header; only 3D scalar volumes (extra dims of size 1 allowed).
fn check_header(path: &Path, header: &NiftiHeader) -> Result<([usize; 3], VoxelType)> {
    let rank = header.dim[0] as usize;
    if !(1..=7).contains(&rank) {
        return Err(Error::data(path, format!("invalid dim[0] = {rank}")));
    }
    let dim = |i: usize| if i <= rank { header.dim[i] as usize } else { 1 };
    if (4..=rank).any(|i| dim(i) != 1) {
        return Err(Error::data(
            path,
            format!(
                "a {rank}D image with extra dims {:?}: only 3D volumes are supported",
                &header.dim[4..=rank]
            ),
        ));
    }
    let voxel_type = match header.data_type() {
        Ok(NiftiType::Uint8) => VoxelType::U8,
        Ok(NiftiType::Int8) => VoxelType::I8,
        Ok(NiftiType::Uint16) => VoxelType::U16,
        Ok(NiftiType::Int16) => VoxelType::I16,
        Ok(NiftiType::Uint32) => VoxelType::U32,
        Ok(NiftiType::Int32) => VoxelType::I32,
        Ok(NiftiType::Float32) => VoxelType::F32,
        Ok(NiftiType::Float64) => VoxelType::F64,
        _ => {
            return Err(Error::data(
                path,
                format!("NIfTI datatype {} is not supported", header.datatype),
            ));
        }
    };
    Ok(([dim(1), dim(2), dim(3)], voxel_type))
}

fn scaled(data: &VoxelData, slope: f32, inter: f32) -> Result<VoxelData> {
    let [nx, ny, nz] = data.dims();
    let mut out = Vec::with_capacity(nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                out.push(data.at(x, y, z) * slope + inter);
            }
        }
    }
    Ok(VoxelData::F32(Grid::new([nx, ny, nz], out)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A NIfTI-1 file of 2x3x2 u8 voxels `0..12`, spacing (0.5, 1, 2), no orientation.
    fn tiny_nifti() -> Vec<u8> {
        let mut h = vec![0u8; HEADER_BYTES];
        h[0..4].copy_from_slice(&348i32.to_le_bytes());
        for (i, d) in [3i16, 2, 3, 2, 1, 1, 1, 1].iter().enumerate() {
            h[40 + 2 * i..42 + 2 * i].copy_from_slice(&d.to_le_bytes());
        }
        h[70..72].copy_from_slice(&2i16.to_le_bytes()); // datatype: u8
        h[72..74].copy_from_slice(&8i16.to_le_bytes()); // bitpix
        for (i, p) in [1.0f32, 0.5, 1.0, 2.0].iter().enumerate() {
            h[76 + 4 * i..80 + 4 * i].copy_from_slice(&p.to_le_bytes());
        }
        h[108..112].copy_from_slice(&352.0f32.to_le_bytes()); // vox_offset
        h[344..348].copy_from_slice(b"n+1\0");
        h.extend([0u8; 4]); // no extensions
        h.extend(0u8..12);
        h
    }

    #[test]
    fn a_brick_streamed_from_plain_or_gzipped_data_equals_the_whole_volume_cut() {
        use crate::io::window::BrickOf;
        use crate::io::window::assert_bricks_read_as_cut;
        // 9 x 7 x 6 i16 scaled by slope 2 and intercept 1: the window is scaled as the whole.
        let dims = [9usize, 7, 6];
        let mut h = vec![0u8; HEADER_BYTES];
        h[0..4].copy_from_slice(&348i32.to_le_bytes());
        for (i, d) in [3i16, 9, 7, 6, 1, 1, 1, 1].iter().enumerate() {
            h[40 + 2 * i..42 + 2 * i].copy_from_slice(&d.to_le_bytes());
        }
        h[70..72].copy_from_slice(&4i16.to_le_bytes()); // datatype: i16
        h[72..74].copy_from_slice(&16i16.to_le_bytes()); // bitpix
        for (i, p) in [1.0f32, 1.0, 1.0, 1.0].iter().enumerate() {
            h[76 + 4 * i..80 + 4 * i].copy_from_slice(&p.to_le_bytes());
        }
        h[108..112].copy_from_slice(&352.0f32.to_le_bytes()); // vox_offset
        h[112..116].copy_from_slice(&2.0f32.to_le_bytes()); // scl_slope
        h[116..120].copy_from_slice(&1.0f32.to_le_bytes()); // scl_inter
        h[344..348].copy_from_slice(b"n+1\0");
        h.extend([0u8; 4]);
        for i in 0..9 * 7 * 6 {
            h.extend(((i * 37 % 1009) as i16 - 300).to_le_bytes());
        }
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, &h).unwrap();
        let gz = gz.finish().unwrap();
        let path = Path::new("memory.nii");
        for bytes in [&h[..], &gz[..]] {
            let whole = read_nifti_from(path, bytes).unwrap();
            assert_eq!(whole.data.dims(), dims);
            assert_bricks_read_as_cut("memory.nii", &whole, |brick| {
                read_nifti_brick_from(path, bytes, Some(brick))
            });
            // Cut short inside the data: an error naming the source, for a brick too.
            let brick = BrickOf {
                rank: 1,
                ranks: 2,
                ghost: 2,
                flip: [false; 3],
            };
            let short = &h[..h.len() - 5];
            let e = read_nifti_brick_from(path, short, Some(&brick)).unwrap_err();
            assert!(e.to_string().contains("memory.nii"), "{e}");
        }
    }

    #[test]
    fn plain_and_gzipped_streams_read_the_same() {
        let plain = tiny_nifti();
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut gz, &plain).unwrap();
        let gz = gz.finish().unwrap();
        let path = Path::new("memory.nii");
        let a = read_nifti_from(path, &plain[..]).unwrap();
        let b = read_nifti_from(path, &gz[..]).unwrap();
        assert_eq!(a.data, b.data);
        assert_eq!(a.data.dims(), [2, 3, 2]);
        assert_eq!(a.data.at(1, 2, 1), 11.0);
        assert_eq!(a.spacing, Some(Vec3::new(0.5, 1.0, 2.0)));
        assert_eq!(a.placement, None);
        // Cut short anywhere: an error naming the source, no panic.
        for cut in [0, 10, 347, 352, 355] {
            let e = read_nifti_from(path, &plain[..cut])
                .unwrap_err()
                .to_string();
            assert!(e.contains("memory.nii"), "cut at {cut}: {e}");
        }
        let e = read_nifti_from(path, &gz[..gz.len() / 2])
            .unwrap_err()
            .to_string();
        assert!(e.contains("memory.nii"), "{e}");
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-6
    }

    #[test]
    fn the_qform_gives_rotation_spacing_and_the_qfac_flip() {
        // A quarter turn about z, spacing (2, 3, 4), qfac -1 (the third axis mirrored).
        let h = NiftiHeader {
            qform_code: 1,
            sform_code: 0,
            quatern_d: std::f32::consts::FRAC_1_SQRT_2,
            quatern_x: 5.0,
            quatern_y: -6.0,
            quatern_z: 7.0,
            pixdim: [-1.0, 2.0, 3.0, 4.0, 1.0, 1.0, 1.0, 1.0],
            ..NiftiHeader::default()
        };
        let p = placement(&h).unwrap();
        assert_eq!(p.origin, Vec3::new(5.0, -6.0, 7.0));
        let expected = [
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(-3.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, -4.0),
        ];
        for (a, e) in p.axes.iter().zip(expected) {
            assert!(close(*a, e), "{a} != {e}");
        }
    }

    #[test]
    fn the_sform_wins_over_the_qform_and_neither_gives_none() {
        let h = NiftiHeader {
            qform_code: 1,
            sform_code: 2,
            srow_x: [0.0, 0.0, 1.5, -10.0],
            srow_y: [1.0, 0.0, 0.0, 20.0],
            srow_z: [0.0, -2.0, 0.0, 30.0],
            ..NiftiHeader::default()
        };
        let p = placement(&h).unwrap();
        assert_eq!(p.origin, Vec3::new(-10.0, 20.0, 30.0));
        assert_eq!(
            p.axes,
            [Vec3::Y, Vec3::new(0.0, 0.0, -2.0), Vec3::new(1.5, 0.0, 0.0)]
        );
        let none = NiftiHeader {
            qform_code: 0,
            sform_code: 0,
            ..NiftiHeader::default()
        };
        assert_eq!(placement(&none), None);
    }
}
