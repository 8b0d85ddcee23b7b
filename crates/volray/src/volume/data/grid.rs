//! Voxel storage: a dense x-fastest array in the file's native type.

use super::storage::{Storage, VoxelBuffer};
use crate::error::{Error, Result};
use std::sync::Arc;

/// The voxel types volray reads; a closed set. Named by [`VoxelType::name`] in scene files
/// (deserialized from those names) and on the command line ([`std::str::FromStr`]).
///
/// ```
/// use volray::volume::VoxelType;
///
/// let t: VoxelType = "i16".parse().unwrap();
/// assert_eq!((t, t.size(), t.name()), (VoxelType::I16, 2, "i16"));
/// assert_eq!(VoxelType::from_name("float"), None); // the names are Rust's
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "scene-files",
    derive(serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum VoxelType {
    /// unsigned 8-bit
    U8,
    /// signed 8-bit
    I8,
    /// unsigned 16-bit
    U16,
    /// signed 16-bit
    I16,
    /// unsigned 32-bit
    U32,
    /// signed 32-bit
    I32,
    /// 32-bit float
    F32,
    /// 64-bit float
    F64,
}

impl VoxelType {
    /// Bytes per voxel.
    #[must_use]
    pub fn size(self) -> usize {
        match self {
            VoxelType::U8 | VoxelType::I8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::U32 | VoxelType::I32 | VoxelType::F32 => 4,
            VoxelType::F64 => 8,
        }
    }

    /// The short name used in scene files (`u8`, `i16`, `f32`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            VoxelType::U8 => "u8",
            VoxelType::I8 => "i8",
            VoxelType::U16 => "u16",
            VoxelType::I16 => "i16",
            VoxelType::U32 => "u32",
            VoxelType::I32 => "i32",
            VoxelType::F32 => "f32",
            VoxelType::F64 => "f64",
        }
    }

    /// All types, for messages and parsing.
    pub const ALL: [VoxelType; 8] = [
        VoxelType::U8,
        VoxelType::I8,
        VoxelType::U16,
        VoxelType::I16,
        VoxelType::U32,
        VoxelType::I32,
        VoxelType::F32,
        VoxelType::F64,
    ];

    /// The type with short name `name`.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl std::str::FromStr for VoxelType {
    type Err = String;

    /// The type named `s` (`u8`, `i16`, `f32`, ...), or a message listing the names.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        VoxelType::from_name(s).ok_or_else(|| {
            let names: Vec<&str> = VoxelType::ALL.iter().map(|t| t.name()).collect();
            format!(
                "unknown voxel type `{s}`, expected one of {}",
                names.join(", ")
            )
        })
    }
}

impl std::fmt::Display for VoxelType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A voxel value type: plain numbers converted to f32 for reconstruction. Sealed: the voxel
/// types are the closed set [`VoxelType`] names, each with its own fast fetches.
///
/// ```
/// use volray::volume::{Grid, Voxel};
///
/// // Code generic over the voxel type reads every grid the same way.
/// fn mean<T: Voxel>(grid: &Grid<T>) -> f32 {
///     let values = grid.data();
///     values.iter().map(|v| v.to_f32()).sum::<f32>() / values.len() as f32
/// }
/// assert_eq!(mean(&Grid::new([2, 2, 2], vec![-4i16, 4, 0, 0, 1, 1, 1, 1])?), 0.5);
/// # Ok::<(), volray::Error>(())
/// ```
pub trait Voxel: sealed::Sealed + Copy + Send + Sync + 'static {
    /// The value as f32 (exact for 8/16-bit integers, rounded for wider types).
    fn to_f32(self) -> f32;
}

pub(crate) mod sealed {
    use crate::volume::Narrow;

    /// The crate-private part of [`Voxel`](super::Voxel): only this crate implements it.
    pub trait Sealed: Sized {
        /// The voxels as one of the types the fast path has explicit AVX2 fetches for (the
        /// narrow integers and f32), or [`Narrow::Other`].
        #[inline(always)]
        fn narrow(data: &[Self]) -> Narrow<'_> {
            let _ = data;
            Narrow::Other
        }
    }
}

/// Voxel slices by type, for the type-specific fast fetches.
#[derive(Clone, Copy, Debug)]
pub enum Narrow<'a> {
    /// Bytes.
    U8(&'a [u8]),
    /// Unsigned 16-bit voxels.
    U16(&'a [u16]),
    /// Signed 16-bit voxels.
    I16(&'a [i16]),
    /// 32-bit floats.
    F32(&'a [f32]),
    /// Any other type.
    Other,
}

macro_rules! impl_voxel {
    ($($t:ty),*) => { $(
        impl Voxel for $t {
            #[inline]
            fn to_f32(self) -> f32 {
                self as f32
            }
        }
    )* };
}
impl_voxel!(u8, i8, u16, i16, u32, i32, f32, f64);

macro_rules! impl_wide_sealed {
    ($($t:ty),*) => { $(impl sealed::Sealed for $t {})* };
}
impl_wide_sealed!(i8, u32, i32, f64);

macro_rules! impl_narrow_voxel {
    ($($t:ty => $v:ident),*) => { $(
        impl sealed::Sealed for $t {
            #[inline(always)]
            fn narrow(data: &[$t]) -> Narrow<'_> {
                Narrow::$v(data)
            }
        }
    )* };
}
impl_narrow_voxel!(u8 => U8, u16 => U16, i16 => I16, f32 => F32);

/// A dense 3D array, x varying fastest (`index = x + nx * (y + ny * z)`).
///
/// ```
/// use volray::volume::Grid;
///
/// let grid = Grid::new([2, 3, 2], (0u8..12).collect())?;
/// assert_eq!(grid.at(1, 2, 1), 11.0);
/// assert!(Grid::new([1, 3, 2], vec![0u8; 6]).is_err(), "every axis needs 2 points");
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Grid<T> {
    dims: [usize; 3],
    data: Storage<T>,
}

impl<T: Voxel + PartialEq> PartialEq for Grid<T> {
    fn eq(&self, other: &Self) -> bool {
        self.dims == other.dims && self.data() == other.data()
    }
}

impl<T: Voxel> Grid<T> {
    /// A grid of `dims` over `data`; errors unless every axis has at least 2 points (a
    /// trilinear cell needs two on each axis) and `data.len()` is the voxel count.
    pub fn new(dims: [usize; 3], data: Vec<T>) -> Result<Self> {
        Self::check(dims, data.len())?;
        Ok(Grid {
            dims,
            data: Storage::Owned(data),
        })
    }

    /// A grid of `dims` reading `buffer`'s voxels in place, without a copy; the same checks
    /// as [`Grid::new`]. Changing the grid in place ([`Grid::flip`]) copies the voxels first.
    pub fn shared(dims: [usize; 3], buffer: Arc<dyn VoxelBuffer<T>>) -> Result<Self> {
        Self::check(dims, buffer.voxels().len())?;
        Ok(Grid {
            dims,
            data: Storage::Shared(buffer),
        })
    }

    /// The voxels as a vector, x fastest: the grid's own, moved out, or a copy of lent ones.
    #[must_use]
    pub fn into_vec(self) -> Vec<T> {
        match self.data {
            Storage::Owned(v) => v,
            Storage::Shared(b) => b.voxels().to_vec(),
        }
    }

    /// The same grid with its voxels shared: owned voxels move (without a copy) behind a
    /// reference count, so that clones of the grid, and volumes built from them, read one copy.
    /// For a program that builds many scenes over the same data (an interactive viewer).
    #[must_use]
    pub fn into_shared(self) -> Self {
        Grid {
            dims: self.dims,
            data: self.data.into_shared(),
        }
    }

    /// Whether the voxels are lent by a [`VoxelBuffer`] rather than owned.
    #[must_use]
    pub fn is_shared(&self) -> bool {
        self.data.is_shared()
    }

    fn check(dims: [usize; 3], len: usize) -> Result<()> {
        if dims.iter().any(|&n| n < 2) {
            return Err(Error::Invalid(format!(
                "a grid of {}x{}x{} voxels: every axis needs at least 2 voxels",
                dims[0], dims[1], dims[2]
            )));
        }
        let count = dims.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
        if count != Some(len) {
            return Err(Error::Invalid(format!(
                "grid of {}x{}x{} needs that many voxels, got {len}",
                dims[0], dims[1], dims[2],
            )));
        }
        Ok(())
    }

    /// Voxels per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The raw voxels, x fastest.
    #[must_use]
    pub fn data(&self) -> &[T] {
        self.data.as_slice()
    }

    /// Mirrors the grid along `axis` (0 = x, 1 = y, 2 = z) in place: index `i` becomes
    /// `n - 1 - i`. In place, so flipping a large volume needs no second copy (lent voxels are
    /// copied once, never written).
    pub fn flip(&mut self, axis: usize) {
        // The grid is blocks of `n` runs of `inner` voxels (the axes below `axis`, x fastest);
        // mirroring swaps run `k` with run `n - 1 - k` of every block, whole runs at a time.
        let inner: usize = self.dims[..axis].iter().product();
        let n = self.dims[axis];
        let data = self.data.make_mut();
        if inner == 1 {
            data.chunks_exact_mut(n).for_each(<[T]>::reverse);
            return;
        }
        for block in data.chunks_exact_mut(n * inner) {
            for k in 0..n / 2 {
                let (front, back) = block.split_at_mut((n - 1 - k) * inner);
                front[k * inner..(k + 1) * inner].swap_with_slice(&mut back[..inner]);
            }
        }
    }

    /// The value at lattice index `(x, y, z)`; indices must be in range.
    #[must_use]
    #[inline]
    pub fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        self.data()[x + self.dims[0] * (y + self.dims[1] * z)].to_f32()
    }

    /// A copy of the `dims` voxels from index `lo` on (a brick of a larger grid); errors when
    /// the window leaves the grid or is thinner than 2 voxels on an axis.
    pub fn window(&self, lo: [usize; 3], dims: [usize; 3]) -> Result<Self> {
        if (0..3).any(|a| {
            lo[a]
                .checked_add(dims[a])
                .is_none_or(|end| end > self.dims[a])
        }) {
            return Err(Error::Invalid(format!(
                "a window of {}x{}x{} voxels at {lo:?} leaves the {}x{}x{} grid",
                dims[0], dims[1], dims[2], self.dims[0], self.dims[1], self.dims[2]
            )));
        }
        let src = self.data();
        let mut out = Vec::with_capacity(dims.iter().product());
        for z in lo[2]..lo[2] + dims[2] {
            for y in lo[1]..lo[1] + dims[1] {
                let row = lo[0] + self.dims[0] * (y + self.dims[1] * z);
                out.extend_from_slice(&src[row..row + dims[0]]);
            }
        }
        Grid::new(dims, out)
    }
}

/// Voxel data in its native type; a closed set dispatched with [`with_grid!`](crate::with_grid).
///
/// ```
/// use volray::volume::{Grid, VoxelData, VoxelType};
///
/// let data = VoxelData::I16(Grid::new([2, 2, 2], vec![-1000, 0, 0, 0, 0, 0, 0, 3000])?);
/// assert_eq!(data.voxel_type(), VoxelType::I16);
/// assert_eq!(data.value_range(), Some((-1000.0, 3000.0)));
/// assert_eq!(data.at(1, 1, 1), 3000.0);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum VoxelData {
    /// u8 voxels
    U8(Grid<u8>),
    /// i8 voxels
    I8(Grid<i8>),
    /// u16 voxels
    U16(Grid<u16>),
    /// i16 voxels
    I16(Grid<i16>),
    /// u32 voxels
    U32(Grid<u32>),
    /// i32 voxels
    I32(Grid<i32>),
    /// f32 voxels
    F32(Grid<f32>),
    /// f64 voxels
    F64(Grid<f64>),
}

/// Runs `$body` with `$g` bound to the typed [`Grid`] inside a [`VoxelData`], so generic code is
/// monomorphized per voxel type and the match happens once per call, not per voxel.
#[macro_export]
macro_rules! with_grid {
    ($data:expr, $g:ident => $body:expr) => {
        match $data {
            $crate::volume::VoxelData::U8($g) => $body,
            $crate::volume::VoxelData::I8($g) => $body,
            $crate::volume::VoxelData::U16($g) => $body,
            $crate::volume::VoxelData::I16($g) => $body,
            $crate::volume::VoxelData::U32($g) => $body,
            $crate::volume::VoxelData::I32($g) => $body,
            $crate::volume::VoxelData::F32($g) => $body,
            $crate::volume::VoxelData::F64($g) => $body,
        }
    };
}

impl VoxelData {
    /// Voxels per axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        with_grid!(self, g => g.dims())
    }

    /// The one value every voxel holds (as f32, which is what reconstruction reads), when
    /// they all hold the same finite value; `None` otherwise. Stops at the first voxel that
    /// differs.
    ///
    /// ```
    /// use volray::volume::{Grid, VoxelData};
    ///
    /// let fog = VoxelData::U8(Grid::new([2, 2, 2], vec![7; 8])?);
    /// assert_eq!(fog.constant_value(), Some(7.0));
    /// let mut values = vec![0.5f32; 8];
    /// values[7] = f32::NAN;
    /// assert_eq!(VoxelData::F32(Grid::new([2, 2, 2], values)?).constant_value(), None);
    /// # Ok::<(), volray::Error>(())
    /// ```
    #[must_use]
    pub fn constant_value(&self) -> Option<f32> {
        with_grid!(self, g => {
            let voxels = g.data();
            let first = voxels.first()?.to_f32();
            (first.is_finite() && voxels.iter().all(|v| v.to_f32() == first)).then_some(first)
        })
    }

    /// The voxel type.
    #[must_use]
    pub fn voxel_type(&self) -> VoxelType {
        match self {
            VoxelData::U8(_) => VoxelType::U8,
            VoxelData::I8(_) => VoxelType::I8,
            VoxelData::U16(_) => VoxelType::U16,
            VoxelData::I16(_) => VoxelType::I16,
            VoxelData::U32(_) => VoxelType::U32,
            VoxelData::I32(_) => VoxelType::I32,
            VoxelData::F32(_) => VoxelType::F32,
            VoxelData::F64(_) => VoxelType::F64,
        }
    }

    /// Mirrors the data along `axis` (0 = x, 1 = y, 2 = z) in place.
    pub fn flip(&mut self, axis: usize) {
        with_grid!(self, g => g.flip(axis))
    }

    /// The same voxels, shared among clones ([`Grid::into_shared`]).
    ///
    /// ```
    /// use volray::volume::{Grid, VoxelData};
    ///
    /// let data = VoxelData::U8(Grid::new([2, 2, 2], vec![7; 8])?).into_shared();
    /// let copy = data.clone();
    /// let (VoxelData::U8(a), VoxelData::U8(b)) = (&data, &copy) else { unreachable!() };
    /// assert_eq!(a.data().as_ptr(), b.data().as_ptr(), "one copy of the voxels");
    /// # Ok::<(), volray::Error>(())
    /// ```
    #[must_use]
    pub fn into_shared(self) -> Self {
        match self {
            VoxelData::U8(g) => VoxelData::U8(g.into_shared()),
            VoxelData::I8(g) => VoxelData::I8(g.into_shared()),
            VoxelData::U16(g) => VoxelData::U16(g.into_shared()),
            VoxelData::I16(g) => VoxelData::I16(g.into_shared()),
            VoxelData::U32(g) => VoxelData::U32(g.into_shared()),
            VoxelData::I32(g) => VoxelData::I32(g.into_shared()),
            VoxelData::F32(g) => VoxelData::F32(g.into_shared()),
            VoxelData::F64(g) => VoxelData::F64(g.into_shared()),
        }
    }

    /// The value at a lattice index, as f32.
    #[must_use]
    pub fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        with_grid!(self, g => g.at(x, y, z))
    }

    /// A copy of the `dims` voxels from index `lo` on ([`Grid::window`]).
    pub fn window(&self, lo: [usize; 3], dims: [usize; 3]) -> Result<Self> {
        Ok(match self {
            VoxelData::U8(g) => VoxelData::U8(g.window(lo, dims)?),
            VoxelData::I8(g) => VoxelData::I8(g.window(lo, dims)?),
            VoxelData::U16(g) => VoxelData::U16(g.window(lo, dims)?),
            VoxelData::I16(g) => VoxelData::I16(g.window(lo, dims)?),
            VoxelData::U32(g) => VoxelData::U32(g.window(lo, dims)?),
            VoxelData::I32(g) => VoxelData::I32(g.window(lo, dims)?),
            VoxelData::F32(g) => VoxelData::F32(g.window(lo, dims)?),
            VoxelData::F64(g) => VoxelData::F64(g.window(lo, dims)?),
        })
    }

    /// Smallest and largest finite value (NaN voxels are ignored); `None` if there is none.
    #[must_use]
    pub fn value_range(&self) -> Option<(f32, f32)> {
        with_grid!(self, g => {
            let (lo, hi) = g.data().iter().map(|v| v.to_f32()).filter(|v| v.is_finite())
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
            (lo <= hi).then_some((lo, hi))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_mirrors_one_axis() {
        // Odd and even extents, so the middle run stays and every other pair swaps.
        for dims in [[2, 3, 2], [3, 5, 4], [5, 2, 3], [4, 4, 7]] {
            let count = dims.iter().product::<usize>();
            let g = Grid::new(dims, (0..count).map(|i| i as u16).collect()).unwrap();
            for axis in 0..3 {
                let mut f = g.clone();
                f.flip(axis);
                for z in 0..dims[2] {
                    for y in 0..dims[1] {
                        for x in 0..dims[0] {
                            let mut src = [x, y, z];
                            src[axis] = dims[axis] - 1 - src[axis];
                            assert_eq!(
                                f.at(x, y, z),
                                g.at(src[0], src[1], src[2]),
                                "{dims:?} {axis}"
                            );
                        }
                    }
                }
                f.flip(axis);
                assert_eq!(f, g);
            }
        }
    }

    #[test]
    fn grids_need_two_points_on_every_axis() {
        for dims in [[1, 2, 2], [2, 1, 2], [2, 2, 1], [1, 1, 1], [0, 4, 4]] {
            let count = dims.iter().product();
            let err = Grid::new(dims, vec![0u8; count]).unwrap_err().to_string();
            assert!(err.contains("at least 2 voxels"), "{dims:?}: {err}");
        }
        assert!(Grid::new([2, 2, 2], vec![0u8; 7]).is_err());
        assert!(Grid::new([2, 2, 2], vec![0u8; 8]).is_ok());
    }
}
