//! numpy arrays as voxel grids without a copy, and voxel grids read from files as numpy arrays
//! without a copy.

use crate::errors::bad_argument;
use numpy::{Element, PyArray1, PyArray3, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use std::sync::Arc;
use volray::volume::{Grid, Voxel, VoxelBuffer, VoxelData};

/// The voxels of a numpy array, read in place. The array object is held, so its memory lives
/// as long as any grid reading it; numpy cannot resize an array others refer to.
struct NumpyVoxels<T> {
    _array: Py<PyAny>,
    ptr: *const T,
    len: usize,
}

// SAFETY: the pointer is into the memory of the array `_array` holds alive; it is only read.
// A write to the array from Python during a render is the caller's documented choice (the
// same as with any view), not memory unsafety of the grid's own.
unsafe impl<T> Send for NumpyVoxels<T> {}
unsafe impl<T> Sync for NumpyVoxels<T> {}

impl<T> std::fmt::Debug for NumpyVoxels<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "numpy array of {} voxels at {:p}", self.len, self.ptr)
    }
}

impl<T: Copy> VoxelBuffer<T> for NumpyVoxels<T> {
    fn voxels(&self) -> &[T] {
        // SAFETY: `ptr` and `len` describe the array's contiguous, aligned data, alive while
        // `_array` is held (see the type's comment).
        unsafe { std::slice::from_raw_parts(self.ptr, self.len) }
    }
}

/// A grid over `array` (3D, contiguous, native byte order) when its dtype is `T`.
fn shared<T: Voxel + Element>(
    array: &Bound<'_, PyUntypedArray>,
    dims: [usize; 3],
) -> Option<PyResult<Grid<T>>> {
    let typed = array.cast::<PyArray3<T>>().ok()?;
    let buffer = NumpyVoxels {
        _array: array.clone().into_any().unbind(),
        ptr: typed.data().cast_const(),
        len: dims.iter().product(),
    };
    Some(Grid::shared(dims, Arc::new(buffer)).map_err(|e| bad_argument(array.py(), "array", e)))
}

/// The voxel grid of `array`, read in place: a 3D array whose memory has x varying fastest
/// (C order of shape `(nz, ny, nx)` or Fortran order of shape `(nx, ny, nz)`), aligned, native
/// byte order, of a voxel dtype (u1 i1 u2 i2 u4 i4 f4 f8). The Python layer makes other arrays
/// so by one copy before they get here.
pub fn voxel_data(array: &Bound<'_, PyUntypedArray>) -> PyResult<VoxelData> {
    let py = array.py();
    let shape = array.shape();
    let [a, b, c] = <[usize; 3]>::try_from(shape)
        .map_err(|_| bad_argument(py, "array", format!("{} axes; a volume has 3", shape.len())))?;
    let dims = if array.is_c_contiguous() {
        [c, b, a]
    } else if array.is_fortran_contiguous() {
        [a, b, c]
    } else {
        return Err(bad_argument(py, "array", "not contiguous"));
    };
    if !array.is_aligned() {
        return Err(bad_argument(py, "array", "not aligned"));
    }
    macro_rules! try_types {
        ($($t:ty => $v:ident),*) => {
            $(if let Some(grid) = shared::<$t>(array, dims) {
                return Ok(VoxelData::$v(grid?));
            })*
        };
    }
    try_types!(u8 => U8, i8 => I8, u16 => U16, i16 => I16, u32 => U32, i32 => I32,
        f32 => F32, f64 => F64);
    Err(bad_argument(
        py,
        "array",
        format!(
            "dtype {} is not a voxel type (uint8, int8, uint16, int16, uint32, int32, float32, \
             float64 in native byte order)",
            array.dtype()
        ),
    ))
}

/// Moves a grid's voxels into a new numpy array (no copy) of shape `(nz, ny, nx)`, C order.
/// Lent voxels (never the case for a file just read) are copied.
pub fn to_numpy<'py>(py: Python<'py>, data: VoxelData) -> PyResult<Bound<'py, PyAny>> {
    let [nx, ny, nz] = data.dims();
    macro_rules! arm {
        ($g:ident) => {{
            let voxels = $g.into_vec();
            Ok(PyArray1::from_vec(py, voxels)
                .reshape([nz, ny, nx])?
                .into_any())
        }};
    }
    match data {
        VoxelData::U8(g) => arm!(g),
        VoxelData::I8(g) => arm!(g),
        VoxelData::U16(g) => arm!(g),
        VoxelData::I16(g) => arm!(g),
        VoxelData::U32(g) => arm!(g),
        VoxelData::I32(g) => arm!(g),
        VoxelData::F32(g) => arm!(g),
        VoxelData::F64(g) => arm!(g),
    }
}
