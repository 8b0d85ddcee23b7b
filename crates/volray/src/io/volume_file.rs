//! Picking the reader for a volume file.

#[cfg(feature = "formats")]
use super::metaimage::read_metaimage_brick;
#[cfg(feature = "formats")]
use super::nanovdb::read_nanovdb_brick;
#[cfg(feature = "formats")]
use super::nifti::read_nifti_brick;
#[cfg(feature = "formats")]
use super::npy::read_npy_brick;
#[cfg(feature = "formats")]
use super::nrrd::read_nrrd_brick;
use super::raw::{Endian, read_raw_window};
#[cfg(feature = "formats")]
use super::vti::read_vti_brick;
#[cfg(feature = "formats")]
use super::vtk_legacy::read_vtk_legacy_brick;
use super::window::{BrickOf, VoxelWindow, brick_window};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Lattice, VoxelData, VoxelType};
use std::path::Path;

/// How to read a headerless raw file.
///
/// ```
/// use volray::io::{RawLayout, load_volume};
/// use volray::io::raw::Endian;
/// use volray::volume::VoxelType;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/data/headsq_quarter_64x64x93_int16_le.raw");
/// let layout = RawLayout { dims: [64, 64, 93], voxel_type: VoxelType::I16, endian: Endian::Little, offset: 0 };
/// let head = load_volume(std::path::Path::new(path), Some(layout))?;
/// assert_eq!(head.data.voxel_type(), VoxelType::I16);
/// // The file is shorter than a bigger layout says: an error naming it, not a short read.
/// let wrong = RawLayout { dims: [64, 64, 94], ..layout };
/// assert!(load_volume(std::path::Path::new(path), Some(wrong)).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawLayout {
    /// Voxels per axis, x fastest.
    pub dims: [usize; 3],
    /// Voxel type.
    pub voxel_type: VoxelType,
    /// Byte order.
    pub endian: Endian,
    /// Bytes to skip at the start of the file.
    pub offset: u64,
}

/// What to read from a volume file beyond what its header says.
///
/// ```
/// use volray::io::volume_file::{ReadOptions, read_volume};
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/data/hydrogen.nrrd");
/// // `array` names a VTK file's point array; a NRRD file has one value a voxel.
/// let options = ReadOptions { array: Some("density".into()), ..ReadOptions::default() };
/// let e = read_volume(std::path::Path::new(path), &options).unwrap_err();
/// assert!(e.to_string().contains("`array` applies to VTK files"), "{e}");
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// The layout of a headerless raw file (required for one, refused for others).
    pub raw: Option<RawLayout>,
    /// The point array of a VTK file (`.vtk`, `.vti`); the first one when `None`.
    pub array: Option<String>,
    /// The DICOM series (SeriesInstanceUID or SeriesNumber) among several in a folder; the
    /// largest when `None`.
    pub series: Option<String>,
    /// One brick of the volume to read instead of all of it: raw and NRRD files seek to its
    /// rows; compressed or ascii NRRD data, NIfTI, NumPy, MetaImage, legacy VTK and VTI data
    /// are streamed and the rest dropped; a DICOM series opens only the slices the brick
    /// spans; a NanoVDB grid is densified over the brick only.
    pub brick: Option<BrickOf>,
}

/// A volume read from a file.
///
/// ```
/// use volray::io::volume_file::LoadedVolume;
/// use volray::math::Vec3;
/// use volray::volume::{Grid, VoxelData};
///
/// let mut loaded = LoadedVolume::bare(VoxelData::U8(Grid::new([2, 2, 2], vec![0; 8])?));
/// loaded.spacing = Some(Vec3::new(0.5, 0.5, 2.0));
/// // No placement in the header: voxel 0 at the origin, the spacing along the world axes.
/// let lattice = loaded.file_lattice()?;
/// assert_eq!(lattice.bounds().max, Vec3::new(0.5, 0.5, 2.0));
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct LoadedVolume {
    /// The voxels.
    pub data: VoxelData,
    /// Voxel spacing from the file's header, when it has one.
    pub spacing: Option<Vec3>,
    /// Where the header places the lattice in the world, when it says (see [`FilePlacement`]).
    pub placement: Option<FilePlacement>,
    /// What else the file says, as (label, text) pairs for a listing such as `volray info`:
    /// a DICOM series' UID, modality and slice count, the VTK array read.
    pub details: Vec<(String, String)>,
    /// What the reader noticed in the file and worked around, for the user to know: uneven
    /// slice gaps, a gantry tilt, other series left out.
    pub warnings: Vec<String>,
    /// The voxels of the whole grid in the file; `data` holds a window of them when a brick
    /// was read ([`ReadOptions::brick`]).
    pub whole_dims: [usize; 3],
    /// Where `data`'s first voxel lies in the whole grid (zero when it is the whole).
    pub window_lo: [usize; 3],
}

impl LoadedVolume {
    /// The voxels with neither spacing nor placement.
    #[must_use]
    pub fn bare(data: VoxelData) -> Self {
        LoadedVolume::placed(data, None, None)
    }

    /// The voxels with the spacing and placement a header gives.
    #[must_use]
    pub fn placed(
        data: VoxelData,
        spacing: Option<Vec3>,
        placement: Option<FilePlacement>,
    ) -> Self {
        LoadedVolume {
            whole_dims: data.dims(),
            window_lo: [0; 3],
            data,
            spacing,
            placement,
            details: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// The same, its voxels being the window at `lo` of a grid of `whole_dims`.
    #[must_use]
    pub fn in_whole(mut self, whole_dims: [usize; 3], lo: [usize; 3]) -> Self {
        self.whole_dims = whole_dims;
        self.window_lo = lo;
        self
    }

    /// Whether `data` is a window of a larger grid.
    #[must_use]
    pub fn is_window(&self) -> bool {
        self.whole_dims != self.data.dims()
    }

    /// The window `window` of the voxels, cut in memory (for readers that read the whole).
    /// Errors when `data` is already a window or `window` leaves it.
    pub fn cut(self, window: VoxelWindow) -> Result<Self> {
        if self.is_window() {
            return Err(Error::Invalid("a window cannot be cut again".into()));
        }
        let whole = self.data.dims();
        let data = self.data.window(window.lo, window.dims)?;
        Ok(LoadedVolume { data, ..self }.in_whole(whole, window.lo))
    }

    /// The lattice of the whole grid where the file puts it: its placement, or else voxel 0 at the world origin
    /// with the file's spacing (1 when it has none) along the world axes. Errors when the
    /// header's axes are not orthogonal (a sheared lattice).
    pub fn file_lattice(&self) -> Result<Lattice> {
        let placement = self.placement.unwrap_or_else(|| {
            let s = self.spacing.unwrap_or(Vec3::ONE);
            FilePlacement {
                origin: Vec3::ZERO,
                axes: [Vec3::X * s.x, Vec3::Y * s.y, Vec3::Z * s.z],
            }
        });
        Lattice::from_axes(self.whole_dims, placement.origin, placement.axes)
    }
}

/// A file's index-to-world map: lattice point `(i, j, k)` at
/// `origin + i * axes[0] + j * axes[1] + k * axes[2]`.
///
/// The world frame is the one NIfTI and 3D Slicer use for medical images, RAS+: +x towards the
/// patient's right, +y anterior, +z superior, in the file's units (millimetres for medical
/// formats). Readers of LPS headers
/// (DICOM's frame, NRRD's `left-posterior-superior`) negate x and y; files with no anatomical
/// frame (NanoVDB, NRRD's `scanner-xyz` or no `space`) keep their coordinates.
///
/// ```
/// use volray::io::load_volume;
///
/// // hydrogen.nrrd says where it is: its placement becomes the lattice's.
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/data/hydrogen.nrrd");
/// let loaded = load_volume(std::path::Path::new(path), None)?;
/// if let Some(placement) = loaded.placement {
///     assert_eq!(loaded.file_lattice()?.origin(), placement.origin);
/// }
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilePlacement {
    /// World position of lattice point 0.
    pub origin: Vec3,
    /// World step of one index along each lattice axis.
    pub axes: [Vec3; 3],
}

/// The formats volray reads; chosen by file name.
///
/// ```
/// use std::path::Path;
/// use volray::io::volume_file::VolumeFormat;
///
/// assert_eq!(VolumeFormat::of(Path::new("brain.NII.GZ")), VolumeFormat::Nifti);
/// assert_eq!(VolumeFormat::of(Path::new("cloud.nvdb")), VolumeFormat::NanoVdb);
/// assert_eq!(VolumeFormat::of(Path::new("engine.raw")), VolumeFormat::Raw);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum VolumeFormat {
    /// `.nrrd`, `.nhdr`
    Nrrd,
    /// `.nii`, `.nii.gz`
    Nifti,
    /// `.nvdb` (NanoVDB, codec NONE or ZIP), densified
    NanoVdb,
    /// `.mha`, `.mhd` (MetaImage)
    MetaImage,
    /// `.vtk` (legacy VTK, STRUCTURED_POINTS)
    VtkLegacy,
    /// `.vti` (VTK XML ImageData)
    Vti,
    /// `.npy` (NumPy array)
    Npy,
    /// anything else: headerless voxels described by a [`RawLayout`]
    Raw,
}

impl VolumeFormat {
    /// The format a file name implies.
    #[must_use]
    pub fn of(path: &Path) -> Self {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
            VolumeFormat::Nrrd
        } else if name.ends_with(".nii") || name.ends_with(".nii.gz") {
            VolumeFormat::Nifti
        } else if name.ends_with(".nvdb") {
            VolumeFormat::NanoVdb
        } else if name.ends_with(".mha") || name.ends_with(".mhd") {
            VolumeFormat::MetaImage
        } else if name.ends_with(".vtk") {
            VolumeFormat::VtkLegacy
        } else if name.ends_with(".vti") {
            VolumeFormat::Vti
        } else if name.ends_with(".npy") {
            VolumeFormat::Npy
        } else {
            VolumeFormat::Raw
        }
    }
}

/// What volray reads, for the errors on other files.
const READS: &str = "volray reads raw voxels, NRRD (.nrrd, .nhdr), NIfTI-1 (.nii, .nii.gz), \
                     MetaImage (.mha, .mhd), VTK ImageData \
                     (.vti, legacy .vtk), NumPy (.npy) and NanoVDB (.nvdb)";

/// The format of a file volray does not read, told by its name or first bytes (DICOM's
/// `DICM` at byte 128, VTK's and MetaImage's text headers, OpenVDB's magic number).
fn foreign_format(path: &Path) -> Option<&'static str> {
    use std::io::Read;
    let name = path.file_name()?.to_string_lossy().to_ascii_lowercase();
    let mut head = Vec::new();
    let _ = std::fs::File::open(path).and_then(|f| f.take(132).read_to_end(&mut head));
    let starts = |magic: &[u8]| head.starts_with(magic);
    if head.get(128..132) == Some(b"DICM") || name.ends_with(".dcm") {
        Some("a DICOM file (a DICOM series is a folder of them)")
    } else if starts(b"# vtk DataFile") {
        Some("a legacy VTK file (name it .vtk)")
    } else if head.windows(8).any(|w| w == b"<VTKFile") {
        Some("a VTK XML file (volray reads ImageData named .vti)")
    } else if starts(b"ObjectType") || starts(b"NDims") {
        Some("a MetaImage file (name it .mha or .mhd)")
    } else if starts(&[0x20, 0x42, 0x44, 0x56]) || name.ends_with(".vdb") {
        Some("an OpenVDB file (convert it to NanoVDB, .nvdb, with nanovdb_convert)")
    } else {
        None
    }
}

/// True when `path` is a DICOM file (by its `DICM` magic) or a folder holding one.
#[cfg(feature = "dicom")]
fn is_dicom(path: &Path) -> bool {
    let dicom = |p: &Path| foreign_format(p).is_some_and(|f| f.starts_with("a DICOM"));
    if path.is_dir() {
        holds_dicom(path)
    } else {
        dicom(path)
    }
}

/// True when one of the first files in `folder` is a DICOM file.
fn holds_dicom(folder: &Path) -> bool {
    std::fs::read_dir(folder).is_ok_and(|entries| {
        entries
            .flatten()
            .take(8)
            .any(|e| foreign_format(&e.path()).is_some_and(|f| f.starts_with("a DICOM")))
    })
}

/// Reads the volume at `path`. A raw file needs `raw`; a file with a header must not get one.
pub fn load_volume(path: &Path, raw: Option<RawLayout>) -> Result<LoadedVolume> {
    read_volume(
        path,
        &ReadOptions {
            raw,
            ..ReadOptions::default()
        },
    )
}

/// Reads the volume at `path` as `options` say, choosing the reader by the file's name.
pub fn read_volume(path: &Path, options: &ReadOptions) -> Result<LoadedVolume> {
    #[cfg(feature = "dicom")]
    if is_dicom(path) {
        if options.raw.is_some() || options.array.is_some() {
            return Err(Error::data(
                path,
                "`dims`, `type`, `endian`, `offset` and `array` do not apply to a DICOM series",
            ));
        }
        let series = options.series.as_deref();
        return super::dicom::read_dicom_brick(path, series, options.brick.as_ref());
    }
    if options.series.is_some() {
        return Err(Error::data(
            path,
            "`series` applies to DICOM files (a folder of slices) only",
        ));
    }
    let format = VolumeFormat::of(path);
    if options.array.is_some() && !matches!(format, VolumeFormat::VtkLegacy | VolumeFormat::Vti) {
        return Err(Error::data(
            path,
            "`array` applies to VTK files (.vtk, .vti) only",
        ));
    }
    let raw = options.raw;
    if path.is_dir() {
        let what = if holds_dicom(path) {
            "is a folder of DICOM files (a series), not a volume file"
        } else {
            "is a folder, not a volume file"
        };
        return Err(Error::data(path, format!("{what}; {READS}")));
    }
    let loaded = match (format, raw) {
        (VolumeFormat::Raw, Some(l)) => {
            let window = brick_window(path, options.brick.as_ref(), l.dims)?;
            let data = read_raw_window(path, l.dims, l.voxel_type, l.endian, l.offset, window)
                .map_err(in_file(path))?;
            LoadedVolume::bare(data).in_whole(l.dims, window.lo)
        }
        (VolumeFormat::Raw, None) => {
            if let Some(what) = foreign_format(path) {
                return Err(Error::data(path, format!("this is {what}; {READS}")));
            }
            return Err(Error::data(
                path,
                "a raw file (not .nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd, .vti, .vtk, .npy, .nvdb) needs its dims and voxel \
                 type (scene keys `dims` and `type`; `volray info --dims NX,NY,NZ --type T`)",
            ));
        }
        (_, Some(_)) => {
            return Err(Error::data(
                path,
                "`dims`, `type`, `endian` and `offset` apply to raw files only; this file has a header",
            ));
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::Nrrd, None) => {
            read_nrrd_brick(path, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::Nifti, None) => {
            read_nifti_brick(path, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::MetaImage, None) => {
            read_metaimage_brick(path, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::VtkLegacy, None) => {
            let array = options.array.as_deref();
            read_vtk_legacy_brick(path, array, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::Npy, None) => {
            read_npy_brick(path, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::Vti, None) => {
            let array = options.array.as_deref();
            read_vti_brick(path, array, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(feature = "formats")]
        (VolumeFormat::NanoVdb, None) => {
            read_nanovdb_brick(path, options.brick.as_ref()).map_err(in_file(path))?
        }
        #[cfg(not(feature = "formats"))]
        (_, None) => {
            return Err(Error::data(
                path,
                "this build of volray reads raw files only (the `formats` feature is off)",
            ));
        }
    };
    Ok(loaded)
}

/// Names `path` in an error that a reader's storage step returned without it (such as a grid
/// too small to sample).
fn in_file(path: &Path) -> impl Fn(Error) -> Error + '_ {
    move |e| match e {
        Error::Invalid(message) => Error::data(path, message),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_volray_does_not_read_are_named_by_their_bytes() {
        let dir = std::env::temp_dir().join(format!("volray-foreign-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("series")).unwrap();
        let mut dicom = vec![0u8; 128];
        dicom.extend_from_slice(b"DICM\x02\x00");
        std::fs::write(dir.join("series/IM0001"), &dicom).unwrap();
        let files: [(&str, &[u8], &str); 4] = [
            (
                "field.data",
                b"# vtk DataFile Version 3.0\n",
                "a legacy VTK file",
            ),
            (
                "field.xml",
                b"<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\">",
                "a VTK XML file",
            ),
            (
                "head.bin",
                b"ObjectType = Image\nNDims = 3\n",
                "a MetaImage file",
            ),
            (
                "cloud.grid",
                &[0x20, 0x42, 0x44, 0x56, 0, 0, 0, 0],
                "an OpenVDB file",
            ),
        ];
        for (name, bytes, what) in files {
            std::fs::write(dir.join(name), bytes).unwrap();
            let err = load_volume(&dir.join(name), None).unwrap_err().to_string();
            assert!(
                err.contains(&format!("this is {what}")) && err.contains("volray reads"),
                "{err}"
            );
        }
        // A DICOM file, or a folder of them, goes to the DICOM reader when there is one.
        let err = load_volume(&dir.join("series"), None)
            .unwrap_err()
            .to_string();
        let expect = if cfg!(feature = "dicom") {
            "IM0001: truncated: the file ends inside a data element header"
        } else {
            "is a folder of DICOM files"
        };
        assert!(err.contains(expect), "{err}");
        std::fs::create_dir_all(dir.join("empty")).unwrap();
        let err = load_volume(&dir.join("empty"), None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("is a folder, not a volume file"), "{err}");
        // Bytes of no known format keep the raw file's message.
        std::fs::write(dir.join("voxels.bin"), [7u8; 64]).unwrap();
        let err = load_volume(&dir.join("voxels.bin"), None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("needs its dims and voxel type"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
