//! Shared by every target: a memory limit far below libFuzzer's RSS limit, so that a header
//! claiming a huge size is refused by volray's own check (an error, the behaviour under test)
//! instead of being allocated.

/// Sets the limit once per process.
pub fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| volray::io::memory::set_memory_limit(Some(256 << 20)));
}
