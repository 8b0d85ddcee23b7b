//! Where a grid's voxels live: a vector the grid owns, or memory another owner lends for the
//! grid's lifetime (a numpy array, a memory-mapped file), read without a copy.

use std::fmt;
use std::sync::Arc;

/// Voxels held by someone else and lent to a [`Grid`](super::grid::Grid) without a copy.
///
/// The implementor keeps the memory alive and unmoved for as long as it exists, and nothing
/// resizes or frees it meanwhile; `voxels` returns the same slice on every call.
///
/// ```
/// use std::sync::Arc;
/// use volray::volume::{Grid, VoxelBuffer};
///
/// #[derive(Debug)]
/// struct Lent(Vec<u8>);
/// impl VoxelBuffer<u8> for Lent {
///     fn voxels(&self) -> &[u8] {
///         &self.0
///     }
/// }
/// let buffer = Arc::new(Lent(vec![0, 1, 2, 3, 4, 5, 6, 7]));
/// let grid = Grid::shared([2, 2, 2], buffer.clone())?;
/// assert_eq!(grid.data().as_ptr(), buffer.0.as_ptr(), "the grid reads the lent memory");
/// # Ok::<(), volray::Error>(())
/// ```
pub trait VoxelBuffer<T>: Send + Sync + fmt::Debug {
    /// The voxels, x fastest.
    fn voxels(&self) -> &[T];
}

/// A grid's voxels: owned, or lent by a [`VoxelBuffer`].
#[derive(Clone)]
pub(super) enum Storage<T> {
    Owned(Vec<T>),
    Shared(Arc<dyn VoxelBuffer<T>>),
}

impl<T: Copy> Storage<T> {
    #[inline]
    pub(super) fn as_slice(&self) -> &[T] {
        match self {
            Storage::Owned(v) => v,
            Storage::Shared(b) => b.voxels(),
        }
    }

    /// The voxels to change in place; lent voxels are copied first, so the lender's memory is
    /// never written.
    pub(super) fn make_mut(&mut self) -> &mut [T] {
        if let Storage::Shared(b) = self {
            *self = Storage::Owned(b.voxels().to_vec());
        }
        match self {
            Storage::Owned(v) => v,
            Storage::Shared(_) => unreachable!("replaced by an owned copy above"),
        }
    }

    /// The same voxels behind a shared pointer: owned ones are moved (not copied) into a
    /// buffer that clones of the storage then share.
    pub(super) fn into_shared(self) -> Self
    where
        T: Send + Sync + 'static,
    {
        match self {
            Storage::Owned(v) => Storage::Shared(Arc::new(SharedVec(v))),
            shared @ Storage::Shared(_) => shared,
        }
    }

    pub(super) fn is_shared(&self) -> bool {
        matches!(self, Storage::Shared(_))
    }
}

/// Voxels a grid gave up to be shared among its clones.
struct SharedVec<T>(Vec<T>);

impl<T: Send + Sync> VoxelBuffer<T> for SharedVec<T> {
    fn voxels(&self) -> &[T] {
        &self.0
    }
}

impl<T> fmt::Debug for SharedVec<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "SharedVec({} voxels)", self.0.len())
    }
}

impl<T> fmt::Debug for Storage<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Storage::Owned(v) => write!(f, "Owned({} voxels)", v.len()),
            Storage::Shared(b) => write!(f, "Shared({b:?})"),
        }
    }
}
