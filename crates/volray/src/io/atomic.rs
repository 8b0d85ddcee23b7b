//! Writing a file so that it is either complete or absent: write a temporary file beside the
//! target, then rename it over the target (atomic on POSIX file systems).
//!
//! The temporary files being written are listed process-wide, so that a front end's signal
//! handler can remove them ([`remove_unfinished`]) before the process ends: an interrupted write
//! then leaves the old file untouched and nothing else.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// The temporary files of writes in progress. A path is listed before its file is created and
/// unlisted after the rename, so at any moment every temporary file on disk is listed.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Distinguishes the temporary files of one process.
static NEXT_TEMPORARY: AtomicU64 = AtomicU64::new(0);

/// Writes `path` by calling `write` on a buffered temporary file in the same folder and renaming
/// it to `path` once everything is flushed. On any error the temporary file is removed and
/// `path` is left as it was. A symbolic link at `path` is written through: its target gets the
/// new contents and the link stays.
///
/// ```
/// use std::io::Write;
/// use volray::io::write_atomically;
///
/// let dir = std::env::temp_dir().join(format!("volray-doc-atomic-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let target = dir.join("figures.txt");
/// write_atomically(&target, |w| w.write_all(b"42\n"))?;
/// // A write that fails leaves the previous contents.
/// let failed = write_atomically(&target, |w| {
///     w.write_all(b"half")?;
///     Err(std::io::Error::other("disk full"))
/// });
/// assert!(failed.is_err());
/// assert_eq!(std::fs::read(&target).unwrap(), b"42\n");
/// # std::fs::remove_dir_all(&dir).unwrap();
/// # Ok::<(), volray::Error>(())
/// ```
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let target = write_target(path).map_err(|e| Error::io(path, e))?;
    let tmp = temporary_path(&target);
    list(&tmp);
    let result = File::create(&tmp).and_then(|file| {
        let mut w = BufWriter::new(file);
        write(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()
    });
    let result = result.and_then(|()| std::fs::rename(&tmp, &target));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    unlist(&tmp);
    result.map_err(|e| Error::io(path, e))
}

/// Checks that [`write_atomically`] can write `path`, before the work that produces its
/// contents: `path` is not a folder, its folder exists, and a file can be created there (one is
/// created and removed). Errors name `path` and say which of these fails.
///
/// ```
/// use volray::io::atomic::check_writable;
///
/// let dir = std::env::temp_dir();
/// assert!(check_writable(&dir.join("volray-doc-check.png")).is_ok());
/// assert!(check_writable(&dir).is_err()); // a folder
/// assert!(check_writable(&dir.join("no-such-folder/out.png")).is_err());
/// ```
pub fn check_writable(path: &Path) -> Result<()> {
    let target = write_target(path).map_err(|e| Error::io(path, e))?;
    if target.is_dir() {
        return Err(Error::Invalid(format!(
            "{}: is a folder, not a file name",
            path.display()
        )));
    }
    let folder = match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !folder.is_dir() {
        return Err(Error::Invalid(format!(
            "{}: the folder {} does not exist",
            path.display(),
            folder.display()
        )));
    }
    let probe = temporary_path(&target);
    list(&probe);
    let created = File::create(&probe);
    let _ = std::fs::remove_file(&probe);
    unlist(&probe);
    created.map(drop).map_err(|e| {
        Error::Invalid(format!(
            "{}: cannot create a file in {}: {e}",
            path.display(),
            folder.display()
        ))
    })
}

/// Removes the temporary files of every write in progress, for a signal handler that is about
/// to end the process. Their targets keep their previous contents.
pub fn remove_unfinished() {
    // A poisoned list still holds the paths; a panicking writer does not make them less stale.
    let list = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    for tmp in list.iter() {
        let _ = std::fs::remove_file(tmp);
    }
}

/// The file a write of `path` replaces: `path`, or the file a symbolic link there points to
/// (followed to the end of a chain; relative targets resolve against the link's folder).
fn write_target(path: &Path) -> std::io::Result<PathBuf> {
    let mut target = path.to_path_buf();
    // A bound on the chain, as the kernel's (40 on Linux), so a loop of links ends in an error.
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)?;
                target = match target.parent() {
                    Some(folder) => folder.join(link),
                    None => link,
                };
            }
            _ => return Ok(target),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// `folder/.volray-PID-N.tmp`: hidden, in the target's folder (so the rename stays on one file
/// system), distinct per process and write, and short whatever the target's name (a valid
/// name must not become too long for the file system).
fn temporary_path(target: &Path) -> PathBuf {
    let n = NEXT_TEMPORARY.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(format!(".volray-{}-{n}.tmp", std::process::id()))
}

fn list(tmp: &Path) {
    let mut list = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    list.push(tmp.to_path_buf());
}

fn unlist(tmp: &Path) {
    let mut list = UNFINISHED.lock().unwrap_or_else(|e| e.into_inner());
    list.retain(|p| p != tmp);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("volray-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = scratch("failed");
        let target = dir.join("out.bin");
        let err = write_atomically(&target, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(err.is_err());
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomically(&target, |w| w.write_all(b"whole")).unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_write_in_progress_is_listed_so_a_signal_handler_can_remove_it() {
        let dir = scratch("unfinished");
        let target = dir.join("out.bin");
        std::fs::write(&target, b"old").unwrap();
        let err = write_atomically(&target, |w| {
            w.write_all(b"new, half written")?;
            w.flush()?;
            // What a signal handler does while the write is under way (only this test's file:
            // other tests write at the same time).
            let listed: Vec<PathBuf> = UNFINISHED.lock().unwrap().clone();
            let ours: Vec<&PathBuf> = listed.iter().filter(|p| p.starts_with(&dir)).collect();
            assert_eq!(ours.len(), 1, "the temporary file is listed while written");
            assert!(ours[0].exists());
            std::fs::remove_file(ours[0])?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_symbolic_link_is_written_through() {
        let dir = scratch("link");
        std::fs::create_dir_all(dir.join("real")).unwrap();
        std::fs::write(dir.join("real/image.png"), b"old").unwrap();
        std::os::unix::fs::symlink("real/image.png", dir.join("latest.png")).unwrap();
        write_atomically(&dir.join("latest.png"), |w| w.write_all(b"new")).unwrap();
        let link = std::fs::symlink_metadata(dir.join("latest.png")).unwrap();
        assert!(link.file_type().is_symlink());
        assert_eq!(std::fs::read(dir.join("real/image.png")).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn a_loop_of_links_is_an_error() {
        let dir = scratch("loop");
        std::os::unix::fs::symlink("b", dir.join("a")).unwrap();
        std::os::unix::fs::symlink("a", dir.join("b")).unwrap();
        let err = write_atomically(&dir.join("a"), |w| w.write_all(b"x")).unwrap_err();
        assert!(err.to_string().contains("symbolic links"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_longest_valid_name_can_be_written() {
        let dir = scratch("long");
        let name = format!("{}.png", "n".repeat(251));
        write_atomically(&dir.join(&name), |w| w.write_all(b"x")).unwrap();
        assert!(check_writable(&dir.join(&name)).is_ok());
        assert_eq!(std::fs::read(dir.join(&name)).unwrap(), b"x");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unwritable_destinations_are_named_before_any_work() {
        let dir = scratch("check");
        let err = check_writable(&dir).unwrap_err().to_string();
        assert!(err.contains("is a folder"), "{err}");
        let err = check_writable(&dir.join("missing/out.png"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("does not exist"), "{err}");
        assert!(check_writable(&dir.join("out.png")).is_ok());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "the probe is removed"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
