//! NIfTI-1 `.nii` and `.nii.gz` files, through the `nifti` crate.
//!
//! The header is read (by the crate) and checked first (dims, type, memory), then the voxels
//! are streamed from `vox_offset`. Data with a
//! scaling (`scl_slope` not 0 or 1, or `scl_inter` not 0) is converted to f32 with the scaling
//! applied; unscaled data keeps its native type. Spacing comes from `pixdim[1..4]`; the
//! orientation (qform/sform) is not used: voxel (0,0,0) is at the box's `min` corner.

use super::memory::checked_volume_bytes;
use super::raw::{Endian, read_voxels};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Grid, VoxelData, VoxelType};
use nifti::{NiftiHeader, NiftiType};
use std::io::Read;
use std::path::Path;

/// Reads a NIfTI-1 volume: voxels and spacing.
pub fn read_nifti(path: &Path) -> Result<(VoxelData, Option<Vec3>)> {
    let nifti_err = |e: nifti::NiftiError| match e {
        nifti::NiftiError::Io(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => Error::data(
            path,
            "not a NIfTI-1 file, or truncated: the file ended early",
        ),
        nifti::NiftiError::Io(e) => Error::io(path, e),
        other => Error::data(path, format!("not a readable NIfTI-1 file: {other}")),
    };
    let header = NiftiHeader::from_file(path).map_err(nifti_err)?;
    let (dims, voxel_type) = check_header(path, &header)?;
    checked_volume_bytes(path, dims.map(|n| n as u64), voxel_type)?;
    let endian = match header.endianness {
        nifti::Endianness::Little => Endian::Little,
        nifti::Endianness::Big => Endian::Big,
    };
    // The voxels are streamed from `vox_offset` on (through gunzip for .gz), instead of the
    // crate's whole-file read plus a copy: memory peaks near the voxels' size.
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let file = std::io::BufReader::new(file);
    let mut reader: Box<dyn Read> = if path.to_string_lossy().to_ascii_lowercase().ends_with(".gz")
    {
        Box::new(flate2::read::GzDecoder::new(file))
    } else {
        Box::new(file)
    };
    let offset = header.vox_offset.max(0.0) as u64;
    let skipped = std::io::copy(&mut (&mut reader).take(offset), &mut std::io::sink())
        .map_err(|e| Error::io(path, e))?;
    if skipped < offset {
        return Err(Error::data(
            path,
            "truncated: the file ends before vox_offset",
        ));
    }
    let data = read_voxels(path, &mut reader, dims, voxel_type, endian)?;
    let spacing = Vec3::new(header.pixdim[1], header.pixdim[2], header.pixdim[3]);
    let spacing = (spacing.is_finite() && spacing.min_element() > 0.0).then_some(spacing);
    let (slope, inter) = (header.scl_slope, header.scl_inter);
    if slope != 0.0 && (slope != 1.0 || inter != 0.0) && slope.is_finite() && inter.is_finite() {
        return Ok((scaled(&data, slope, inter)?, spacing));
    }
    Ok((data, spacing))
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
