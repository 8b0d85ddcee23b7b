//! Shared by every target: a memory limit far below libFuzzer's RSS limit, so that a header
//! claiming a huge size is refused by volray's own check (an error, the behaviour under test)
//! instead of being allocated.

/// Sets a 256 MiB limit, once per process.
#[allow(dead_code)]
pub fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| volray::io::memory::set_memory_limit(Some(256 << 20)));
}

/// Sets the limit to `bytes` above what the process holds now, before each input: scene
/// inputs bake procedural volumes (128^3 by default), and a small working budget keeps
/// them small, each run short, and the refusal path exercised.
#[allow(dead_code)]
pub fn working(bytes: u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let resident = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse::<u64>().ok())
        .unwrap_or(0)
        * 1024;
    volray::io::memory::set_memory_limit(Some(resident + bytes));
}
