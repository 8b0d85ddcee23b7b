//! The library's error type. Every variant names where the problem is (file, line, key).

use std::path::PathBuf;

/// Result with the library's [`Error`].
///
/// ```
/// use volray::Result;
/// use volray::volume::{Grid, VoxelData};
///
/// fn checkerboard() -> Result<VoxelData> {
///     let voxels = (0..8u8).map(|i| (i.count_ones() % 2) as u8 * 255).collect();
///     Ok(VoxelData::U8(Grid::new([2, 2, 2], voxels)?))
/// }
/// assert_eq!(checkerboard()?.dims(), [2, 2, 2]);
/// # Ok::<(), volray::Error>(())
/// ```
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong with user input or files.
///
/// ```
/// use volray::Error;
/// use volray::io::load_scene;
///
/// let err = load_scene(std::path::Path::new("no/such/scene.toml")).unwrap_err();
/// // Each variant names where the problem is; its text is ready for a user.
/// assert!(matches!(err, Error::Io { .. }));
/// assert!(err.to_string().starts_with("no/such/scene.toml: "), "{err}");
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A text file (scene, colormap, NRRD header) has a problem at a line.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A scene value is invalid; `key` is its dotted path, e.g. `volume[0].dims`.
    #[error("{}: {key}: {message}", path.display())]
    Scene {
        /// The scene file.
        path: PathBuf,
        /// The dotted key path.
        key: String,
        /// What is wrong.
        message: String,
    },
    /// A volume data file is malformed or does not match its description.
    #[error("{}: {message}", path.display())]
    Data {
        /// The data file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An invalid value given to the library directly (not from a file).
    #[error("{0}")]
    Invalid(String),
    /// The render was stopped through its [`Cancel`](crate::render::Cancel) flag.
    #[error("the render was cancelled")]
    Cancelled,
}

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An [`Error::Data`] for `path`.
    pub fn data(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Data {
            path: path.into(),
            message: message.into(),
        }
    }
}
