//! Reading the text files a user hands over (scenes, colormaps) with a size cap: a text input
//! that is a device (`/dev/zero`), a folder or a huge file is refused after at most the cap,
//! not read until memory runs out.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The most bytes of a scene or colormap file: far more than any hand-written or generated
/// one needs (a 4096-entry colormap is about 200 KB).
pub(crate) const MAX_TEXT_BYTES: u64 = 16 << 20;

/// The text of `path`, a `what` (for the error), refused when it is a folder, holds more than
/// [`MAX_TEXT_BYTES`] or is not UTF-8.
pub(crate) fn read_text(path: &Path, what: &str) -> Result<String> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(Error::data(path, format!("is a folder, not a {what}")));
    }
    let mut bytes = Vec::new();
    file.take(MAX_TEXT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > MAX_TEXT_BYTES {
        return Err(Error::data(
            path,
            format!(
                "more than {} MiB: too large for a {what}",
                MAX_TEXT_BYTES >> 20
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::data(
            path,
            format!(
                "not UTF-8 text (byte {} of a {what})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn an_endless_device_is_refused_after_the_cap() {
        let err = read_text(Path::new("/dev/zero"), "scene file").unwrap_err();
        assert!(
            err.to_string().contains("too large for a scene file"),
            "{err}"
        );
    }

    #[test]
    fn a_folder_and_binary_bytes_are_refused_by_name() {
        let dir = std::env::temp_dir();
        let err = read_text(&dir, "colormap file").unwrap_err().to_string();
        assert!(err.contains("is a folder, not a colormap file"), "{err}");
        let f = dir.join(format!("volray-text-{}.toml", std::process::id()));
        std::fs::write(&f, b"width = 1\n\xff\xfe").unwrap();
        let err = read_text(&f, "scene file").unwrap_err().to_string();
        std::fs::remove_file(&f).unwrap();
        assert!(err.contains("not UTF-8 text (byte 10"), "{err}");
    }
}
