//! Files the unit tests read back, in one folder per test module under the system's
//! temporary folder. The folders have fixed names, so that every run reuses them rather than
//! leaving a folder per process behind; each file is written beside its final name and
//! renamed into place, so that two test processes writing the same file never read half of
//! it.

use std::path::PathBuf;

/// Writes `bytes` to the file `name` of `module`'s folder and returns its path.
pub(crate) fn write(module: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join("volray-unit-tests").join(module);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let part = dir.join(format!("{name}.{}.part", std::process::id()));
    std::fs::write(&part, bytes).unwrap();
    std::fs::rename(&part, &path).unwrap();
    path
}
