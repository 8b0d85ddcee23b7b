//! Refusing sizes that would exhaust memory, before allocating.

use crate::error::{Error, Result};
use crate::volume::VoxelType;
use std::path::Path;

/// Physical memory of the machine in bytes (`MemTotal` of `/proc/meminfo`), or `None` where it
/// cannot be read.
#[must_use]
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The peak resident memory of this process so far (`VmHWM` of `/proc/self/status`).
#[must_use]
pub fn peak_resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Bytes of a `dims` array of `voxel_type`, refusing a voxel count that overflows or a size
/// larger than the machine's memory. `path` names the file in the error.
pub fn checked_volume_bytes(path: &Path, dims: [u64; 3], voxel_type: VoxelType) -> Result<usize> {
    let desc = || format!("{}x{}x{} {}", dims[0], dims[1], dims[2], voxel_type.name());
    let bytes = dims
        .iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .and_then(|count| count.checked_mul(voxel_type.size() as u64))
        .ok_or_else(|| Error::data(path, format!("dims {}: the voxel count overflows", desc())))?;
    // Without /proc/meminfo, still refuse what no 64-bit machine here could hold.
    let limit = physical_memory().unwrap_or(1 << 40);
    if bytes > limit {
        return Err(Error::data(
            path,
            format!(
                "dims {} need {} of memory, more than this machine has ({})",
                desc(),
                gib(bytes),
                gib(limit)
            ),
        ));
    }
    usize::try_from(bytes)
        .map_err(|_| Error::data(path, format!("dims {} do not fit in memory", desc())))
}

/// Refuses an allocation of `bytes` read from the header of the file at `path` that is larger
/// than the machine's memory.
pub fn check_allocation(path: &Path, bytes: u64) -> Result<()> {
    let limit = physical_memory().unwrap_or(1 << 40);
    if bytes > limit {
        return Err(Error::data(
            path,
            format!(
                "the header asks for {} of memory, more than this machine has ({})",
                gib(bytes),
                gib(limit)
            ),
        ));
    }
    Ok(())
}

/// Refuses an image whose pixel buffers (linear float RGB plus the 8-bit copy written out,
/// about 16 bytes a pixel) would not fit in the machine's memory.
pub fn check_image_size(width: u32, height: u32) -> Result<()> {
    let bytes = u64::from(width) * u64::from(height) * 16;
    let limit = physical_memory().unwrap_or(1 << 40);
    if bytes > limit {
        return Err(Error::Invalid(format!(
            "an image of {width}x{height} needs {} of memory, more than this machine has ({})",
            gib(bytes),
            gib(limit)
        )));
    }
    Ok(())
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overflow_and_huge_sizes_are_refused() {
        let p = Path::new("x.raw");
        assert_eq!(
            checked_volume_bytes(p, [2, 3, 4], VoxelType::U16).unwrap(),
            48
        );
        let e = checked_volume_bytes(p, [u64::MAX, 2, 2], VoxelType::U8)
            .unwrap_err()
            .to_string();
        assert!(e.contains("overflows"), "{e}");
        let e = checked_volume_bytes(p, [100_000, 100_000, 100_000], VoxelType::F32)
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than this machine has"), "{e}");
    }
}
