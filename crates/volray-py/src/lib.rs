//! `volray._native`: the extension module under the `volray` Python package. The package's
//! Python code (`python/volray`) keeps the user-facing classes; this module builds scenes from
//! scene-file text and in-memory arrays, renders them with the GIL released, reads volume
//! files into numpy arrays and encodes images.

mod built;
mod errors;
mod toml_value;
mod voxels;

use built::Built;
use errors::{bad_argument, to_py};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray3, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use std::path::PathBuf;
use volray::io::scene_build::{SceneInputs, scene_from_text_with};
use volray::io::volume_file::FilePlacement;
use volray::io::{LoadedVolume, RawLayout, ReadOptions, read_volume as read_file};
use volray::math::Vec3;
use volray::volume::VoxelType;

/// What a volume file's header says beyond its voxels.
#[pyclass(frozen, module = "volray._native")]
struct FileMeta {
    spacing: Option<Vec3>,
    placement: Option<FilePlacement>,
    bounds: ([f32; 3], [f32; 3]),
    warnings: Vec<String>,
    details: Vec<(String, String)>,
}

#[pymethods]
impl FileMeta {
    /// Voxel spacing `(x, y, z)` from the header, or `None`.
    #[getter]
    fn spacing(&self) -> Option<[f32; 3]> {
        self.spacing.map(|s| s.to_array())
    }
    /// World position `(x, y, z)` of voxel 0 the header gives, or `None`.
    #[getter]
    fn origin(&self) -> Option<[f32; 3]> {
        self.placement.map(|p| p.origin.to_array())
    }
    /// The world box `(min, max)` of the lattice where the header places it.
    #[getter]
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        self.bounds
    }
    /// What the reader noticed and worked around.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }
    /// What else the file says, as (label, text) pairs.
    #[getter]
    fn details(&self) -> Vec<(String, String)> {
        self.details.clone()
    }
}

/// Reads a volume file (or a DICOM folder) into a `(nz, ny, nx)` array of its own voxel type,
/// moved into numpy without a copy, and what its header says.
#[pyfunction]
#[pyo3(signature = (path, array=None, series=None, dims=None, voxel_type=None, endian=None, offset=None))]
#[allow(clippy::too_many_arguments)]
fn read_volume<'py>(
    py: Python<'py>,
    path: PathBuf,
    array: Option<String>,
    series: Option<String>,
    dims: Option<[usize; 3]>,
    voxel_type: Option<String>,
    endian: Option<String>,
    offset: Option<u64>,
) -> PyResult<(Bound<'py, PyAny>, FileMeta)> {
    let raw = match (dims, voxel_type) {
        (None, None) => None,
        (Some(dims), Some(t)) => {
            let voxel_type = VoxelType::from_name(&t)
                .ok_or_else(|| bad_argument(py, "type", format!("unknown voxel type `{t}`")))?;
            let endian = match endian.as_deref() {
                None | Some("little") => volray::io::raw::Endian::Little,
                Some("big") => volray::io::raw::Endian::Big,
                Some(other) => {
                    return Err(bad_argument(
                        py,
                        "endian",
                        format!("`{other}` is neither little nor big"),
                    ));
                }
            };
            Some(RawLayout {
                dims,
                voxel_type,
                endian,
                offset: offset.unwrap_or(0),
            })
        }
        (Some(_), None) => return Err(bad_argument(py, "type", "a raw file needs dims and type")),
        (None, Some(_)) => return Err(bad_argument(py, "dims", "a raw file needs dims and type")),
    };
    let options = ReadOptions {
        raw,
        array,
        series,
        ..ReadOptions::default()
    };
    let loaded = py
        .detach(|| read_file(&path, &options))
        .map_err(|e| to_py(py, e))?;
    let lattice = loaded.file_lattice().map_err(|e| to_py(py, e))?;
    let b = lattice.bounds();
    let meta = FileMeta {
        spacing: loaded.spacing,
        placement: loaded.placement,
        bounds: (b.min.to_array(), b.max.to_array()),
        warnings: loaded.warnings,
        details: loaded.details,
    };
    Ok((voxels::to_numpy(py, loaded.data)?, meta))
}

/// Builds the scene `text` as if read from `path`, taking each volume `arrays` names
/// (`{data name: (array, FileMeta or None)}`) from memory, without a copy.
#[pyfunction]
fn build(py: Python<'_>, text: &str, path: PathBuf, arrays: &Bound<'_, PyDict>) -> PyResult<Built> {
    let mut inputs = SceneInputs::new();
    for (name, item) in arrays.iter() {
        let name: String = name.extract()?;
        let item = item.cast::<PyTuple>()?;
        let array = item.get_item(0)?;
        let array = array.cast::<PyUntypedArray>()?;
        let data = voxels::voxel_data(array)?;
        let meta = item.get_item(1)?;
        let loaded = match meta.cast::<FileMeta>() {
            Ok(m) => {
                let m = m.get();
                LoadedVolume::placed(data, m.spacing, m.placement)
            }
            Err(_) => LoadedVolume::bare(data),
        };
        inputs.insert(name, loaded);
    }
    let loaded = py
        .detach(|| scene_from_text_with(&path, text, &inputs))
        .map_err(|e| to_py(py, e))?;
    Ok(Built::new(loaded))
}

/// Linear float RGBA `(h, w, 4)` (colour premultiplied by alpha) as 8-bit sRGB RGBA with
/// straight alpha, exactly as volray writes PNG files.
#[pyfunction]
fn to_srgb8<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
) -> PyResult<Bound<'py, PyAny>> {
    let view = image.as_array();
    let (h, w, c) = view.dim();
    if c != 4 {
        return Err(bad_argument(
            py,
            "image",
            format!("has {c} channels; expected (height, width, 4)"),
        ));
    }
    let channels = volray::image::Channels {
        alpha: true,
        depth: false,
    };
    let mut film = volray::image::Image::with_channels(w as u32, h as u32, channels);
    for y in 0..h {
        for x in 0..w {
            let p = |k| view[[y, x, k]];
            film.set(
                x as u32,
                y as u32,
                volray::color::Rgb::new(p(0), p(1), p(2)),
            );
        }
    }
    if let Some(alpha) = film.alpha_mut() {
        for (i, a) in alpha.iter_mut().enumerate() {
            *a = view[[i / w, i % w, 3]];
        }
    }
    let bytes = py.detach(|| film.to_rgba8(true));
    Ok(PyArray1::from_vec(py, bytes).reshape([h, w, 4])?.into_any())
}

/// An 8-bit RGBA array `(h, w, 4)` as the bytes of a PNG file.
#[pyfunction]
fn encode_png<'py>(
    py: Python<'py>,
    rgba: PyReadonlyArray3<'py, u8>,
) -> PyResult<Bound<'py, PyBytes>> {
    let (h, w, c) = rgba.as_array().dim();
    if c != 4 {
        return Err(bad_argument(
            py,
            "image",
            format!("has {c} channels; expected (height, width, 4)"),
        ));
    }
    let pixels = rgba
        .as_slice()
        .map_err(|_| bad_argument(py, "image", "not contiguous"))?;
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, w as u32, h as u32);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        // As `volray render` writes PNG by default: about a millisecond at 512x512.
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder
            .write_header()
            .map_err(|e| bad_argument(py, "image", e))?;
        writer
            .write_image_data(pixels)
            .map_err(|e| bad_argument(py, "image", e))?;
    }
    Ok(PyBytes::new(py, &out))
}

/// The names a `colormap` may give: volray's presets, then `slicer:` and `paraview:` ones.
#[pyfunction]
fn presets() -> Vec<String> {
    volray::io::presets::names()
}

/// Whether `array`'s memory is what a volume built from it reads: the data address.
#[pyfunction]
fn data_address(array: &Bound<'_, PyUntypedArray>) -> usize {
    // SAFETY: reads the `data` field of a live array object.
    unsafe { (*array.as_array_ptr()).fields.data as usize }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Built>()?;
    m.add_class::<FileMeta>()?;
    m.add_function(wrap_pyfunction!(build, m)?)?;
    m.add_function(wrap_pyfunction!(read_volume, m)?)?;
    m.add_function(wrap_pyfunction!(to_srgb8, m)?)?;
    m.add_function(wrap_pyfunction!(encode_png, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(data_address, m)?)?;
    m.add_function(wrap_pyfunction!(toml_value::dumps_toml, m)?)?;
    m.add_function(wrap_pyfunction!(toml_value::loads_toml, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
