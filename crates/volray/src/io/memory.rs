//! Refusing sizes that would exhaust memory, before allocating.
//!
//! The bound is what this process may really allocate, not the machine's RAM: the smallest of
//! the physical memory, the address-space and data-size limits (`ulimit -v`, `ulimit -d`) less
//! what the process already maps, the cgroup memory limit (a container, a batch job) less what
//! the group already uses, and a limit the embedding program sets with [`set_memory_limit`]
//! (the CLI's `--max-memory`). Exceeding it would make the allocator abort the process, which
//! no caller can handle; refusing it first gives an error naming the sizes and the limit.

use crate::error::{Error, Result};
use crate::volume::VoxelType;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// The limit set by [`set_memory_limit`]; `u64::MAX` when none is.
static USER_LIMIT: AtomicU64 = AtomicU64::new(u64::MAX);

/// Caps the memory this process may use to `bytes` (`None` lifts the cap): sizes read from
/// files and image and grid sizes beyond it are refused with an error instead of allocated.
/// Process-wide, like the rlimits it adds to.
///
/// ```
/// use volray::io::memory::{memory_budget, set_memory_limit};
///
/// set_memory_limit(Some(1 << 30));
/// assert!(memory_budget().bytes <= 1 << 30);
/// set_memory_limit(None);
/// ```
pub fn set_memory_limit(bytes: Option<u64>) {
    USER_LIMIT.store(bytes.unwrap_or(u64::MAX), Ordering::Relaxed);
}

/// How much more memory this process may allocate, and which limit says so.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryBudget {
    /// Bytes that may still be allocated.
    pub bytes: u64,
    /// The limit that sets `bytes`, for messages ("the address-space limit (ulimit -v)").
    pub source: &'static str,
}

impl std::fmt::Display for MemoryBudget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", gib(self.bytes), self.source)
    }
}

/// The memory this process may still allocate: the smallest of the limits in the
/// [module docs](self). The limits are read once per process; what the process and its
/// cgroup use is read afresh on each call (one or two small `/proc` and `/sys` files, and
/// none when no limit below the machine's memory is set).
#[must_use]
pub fn memory_budget() -> MemoryBudget {
    let limits = process_limits();
    let user = USER_LIMIT.load(Ordering::Relaxed);
    let mut best = MemoryBudget {
        bytes: limits.physical,
        source: "the machine's memory",
    };
    if limits.address_space.is_none()
        && limits.data_size.is_none()
        && limits.cgroup.is_none()
        && user == u64::MAX
    {
        return best;
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let used = |key: &str| status_kib(&status, key).unwrap_or(0);
    let mut consider = |bytes: Option<u64>, source: &'static str| {
        if let Some(bytes) = bytes
            && bytes < best.bytes
        {
            best = MemoryBudget { bytes, source };
        }
    };
    consider(
        limits
            .address_space
            .map(|l| l.saturating_sub(used("VmSize:"))),
        "the address-space limit (ulimit -v)",
    );
    consider(
        limits.data_size.map(|l| l.saturating_sub(used("VmData:"))),
        "the data-size limit (ulimit -d)",
    );
    consider(
        limits.cgroup.as_ref().map(|(limit, usage_file)| {
            let usage = std::fs::read_to_string(usage_file)
                .ok()
                .and_then(|t| t.trim().parse().ok())
                .unwrap_or(0);
            limit.saturating_sub(usage)
        }),
        "the cgroup memory limit",
    );
    consider(
        (user != u64::MAX).then(|| user.saturating_sub(used("VmRSS:"))),
        "the memory limit set for this process",
    );
    best
}

/// The limits of this process that do not change while it runs.
struct ProcessLimits {
    physical: u64,
    address_space: Option<u64>,
    data_size: Option<u64>,
    /// The tightest cgroup memory limit and the file giving that group's usage.
    cgroup: Option<(u64, std::path::PathBuf)>,
}

fn process_limits() -> &'static ProcessLimits {
    static LIMITS: std::sync::OnceLock<ProcessLimits> = std::sync::OnceLock::new();
    LIMITS.get_or_init(|| {
        let limits = std::fs::read_to_string("/proc/self/limits").unwrap_or_default();
        ProcessLimits {
            // Without /proc/meminfo, still refuse what no machine here could hold.
            physical: physical_memory().unwrap_or(1 << 40),
            address_space: rlimit(&limits, "Max address space"),
            data_size: rlimit(&limits, "Max data size"),
            cgroup: cgroup_limit(),
        }
    })
}

/// Physical memory of the machine in bytes (`MemTotal` of `/proc/meminfo`), or `None` where it
/// cannot be read.
#[must_use]
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    status_kib(&text, "MemTotal:")
}

/// The peak resident memory of this process so far (`VmHWM` of `/proc/self/status`).
#[must_use]
pub fn peak_resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    status_kib(&text, "VmHWM:")
}

/// A `KEY: N kB` line of `/proc/meminfo` or `/proc/self/status`, in bytes.
fn status_kib(text: &str, key: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// The soft limit in bytes of a `/proc/self/limits` row (`None` when unlimited or absent).
fn rlimit(limits: &str, name: &str) -> Option<u64> {
    let rest = limits.lines().find_map(|l| l.strip_prefix(name))?;
    rest.split_whitespace().next()?.parse().ok()
}

/// The memory limit of this process's cgroup (v2 `memory.max`, or v1
/// `memory.limit_in_bytes`) and the file of the group's usage, the tightest where several
/// apply; `None` when there is no limit or no cgroup file to read. The group's own path and
/// the mount's root are both tried: inside a container the mount shows the container's group
/// at its root.
fn cgroup_limit() -> Option<(u64, std::path::PathBuf)> {
    let groups = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    let mut best: Option<(u64, std::path::PathBuf)> = None;
    for line in groups.lines() {
        let mut parts = line.splitn(3, ':');
        let (Some(_), Some(controllers), Some(group)) = (parts.next(), parts.next(), parts.next())
        else {
            continue;
        };
        let (root, limit_file, usage_file) = if controllers.is_empty() {
            ("/sys/fs/cgroup", "memory.max", "memory.current")
        } else if controllers.split(',').any(|c| c == "memory") {
            (
                "/sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            )
        } else {
            continue;
        };
        let group = group.trim_start_matches('/');
        for folder in [Path::new(root).join(group), Path::new(root).to_path_buf()] {
            let limit: Option<u64> = std::fs::read_to_string(folder.join(limit_file))
                .ok()
                .and_then(|t| t.trim().parse().ok());
            // "max" (v2) does not parse; v1 reports no limit as a number near 2^63.
            if let Some(limit) = limit.filter(|&l| l < 1 << 62)
                && best.as_ref().is_none_or(|(b, _)| limit < *b)
            {
                best = Some((limit, folder.join(usage_file)));
            }
        }
    }
    best
}

/// Refuses `bytes` of memory for `what` (a sentence's subject: "dims 2x2x2 u8 need") beyond
/// the [`memory_budget`].
fn check_budget(bytes: u64, what: impl FnOnce() -> String) -> std::result::Result<(), String> {
    let budget = memory_budget();
    if bytes > budget.bytes {
        return Err(format!(
            "{} {} of memory, more than the {budget} this process may allocate",
            what(),
            gib(bytes)
        ));
    }
    Ok(())
}

/// Bytes of a `dims` array of `voxel_type`, refusing a voxel count that overflows or a size
/// beyond the [`memory_budget`]. `path` names the file in the error.
pub fn checked_volume_bytes(path: &Path, dims: [u64; 3], voxel_type: VoxelType) -> Result<usize> {
    let desc = || format!("{}x{}x{} {}", dims[0], dims[1], dims[2], voxel_type.name());
    let bytes = volume_bytes(path, dims, voxel_type)?;
    check_budget(bytes, || format!("dims {} need", desc())).map_err(|m| Error::data(path, m))?;
    usize::try_from(bytes)
        .map_err(|_| Error::data(path, format!("dims {} do not fit in memory", desc())))
}

/// Bytes of a `dims` array of `voxel_type`, refusing a voxel count that overflows (but not a
/// size beyond the budget: for a file of which only a window is read).
pub fn volume_bytes(path: &Path, dims: [u64; 3], voxel_type: VoxelType) -> Result<u64> {
    dims.iter()
        .try_fold(1u64, |acc, &n| acc.checked_mul(n))
        .and_then(|count| count.checked_mul(voxel_type.size() as u64))
        .ok_or_else(|| {
            Error::data(
                path,
                format!(
                    "dims {}x{}x{} {}: the voxel count overflows",
                    dims[0],
                    dims[1],
                    dims[2],
                    voxel_type.name()
                ),
            )
        })
}

/// Bytes of the `dims` grid of `voxel_type` a file holds, of which `window` is read: checked
/// against the [`memory_budget`] when the window is the whole grid, and otherwise only for
/// overflow (the window's own memory is checked when it is read).
pub(crate) fn file_volume_bytes(
    path: &Path,
    dims: [usize; 3],
    voxel_type: VoxelType,
    window: &super::window::VoxelWindow,
) -> Result<u64> {
    let dims64 = dims.map(|n| n as u64);
    if window.is_whole(dims) {
        Ok(checked_volume_bytes(path, dims64, voxel_type)? as u64)
    } else {
        volume_bytes(path, dims64, voxel_type)
    }
}

/// Refuses an allocation of `bytes` read from the header of the file at `path` beyond the
/// [`memory_budget`].
pub fn check_allocation(path: &Path, bytes: u64) -> Result<()> {
    check_budget(bytes, || "the header asks for".to_string()).map_err(|m| Error::data(path, m))
}

/// Refuses `bytes` of working memory for `what` ("a light grid of 512x512x512 needs") beyond
/// the [`memory_budget`], as [`Error::Invalid`].
pub fn check_working_memory(bytes: u64, what: impl FnOnce() -> String) -> Result<()> {
    check_budget(bytes, what).map_err(Error::Invalid)
}

/// Refuses an image whose pixel buffers (linear float RGB plus the 8-bit copy written out,
/// about 16 bytes a pixel) would not fit in the [`memory_budget`].
pub fn check_image_size(width: u32, height: u32) -> Result<()> {
    let bytes = u64::from(width) * u64::from(height) * 16;
    check_working_memory(bytes, || format!("an image of {width}x{height} needs"))
}

fn gib(bytes: u64) -> String {
    if bytes < 1 << 30 {
        format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64)
    } else {
        format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
    }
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
        assert!(
            e.contains("3725290.3 GiB of memory, more than the") && e.contains("may allocate"),
            "{e}"
        );
    }

    #[test]
    fn limits_parse_from_proc_text() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units\n\
                      Max data size             unlimited            unlimited            bytes\n\
                      Max address space         8589934592           unlimited            bytes\n";
        assert_eq!(rlimit(limits, "Max address space"), Some(8 << 30));
        assert_eq!(rlimit(limits, "Max data size"), None);
        assert_eq!(status_kib("VmSize:\t  2048 kB\n", "VmSize:"), Some(2 << 20));
        let budget = memory_budget();
        assert!(budget.bytes > 0 && !budget.source.is_empty(), "{budget}");
    }
}
