//! Command-line arguments (clap derive), validated into jobs by each subcommand.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use volray::io::image_out::PngCompression;
use volray::io::raw::Endian;
use volray::io::{RawLayout, ReadOptions};
use volray::volume::VoxelType;

/// volray: a CPU volume renderer built into a ray tracer.
#[derive(Debug, Parser)]
#[command(name = "volray", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Memory this process may use, as bytes or with a unit (512M, 8G, 1.5GiB): volumes,
    /// images and grids beyond it are refused before they are allocated. Without it the
    /// bound is the machine's memory, `ulimit -v`/`-d` and the cgroup limit.
    #[arg(long, global = true, value_name = "SIZE", value_parser = parse_memory_size)]
    pub max_memory: Option<u64>,
}

/// A memory size: a number of bytes, or a number with K, M, G or T (powers of 1024; `B`, `iB`
/// and lower case accepted).
fn parse_memory_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let digits = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(digits);
    let shift = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        other => return Err(format!("unknown unit `{other}` (use K, M, G or T)")),
    };
    let value: f64 = number
        .parse()
        .map_err(|_| format!("`{text}` is not a size like 512M or 8G"))?;
    let bytes = value * (1u64 << shift) as f64;
    if !(1.0..1.8e19).contains(&bytes) {
        return Err(format!("`{text}` is not a size between 1 byte and 16 EiB"));
    }
    Ok(bytes as u64)
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a TOML scene file to a PNG, OpenEXR or PFM image.
    Render(RenderArgs),
    /// Print dims, voxel type, spacing, value range and a histogram of a volume file.
    Info(InfoArgs),
    /// Render a volume file in one command: framed, lit and classified from its values.
    View(ViewArgs),
    /// Serve an interactive viewer of a scene or a volume file to a web browser.
    Serve(ServeArgs),
    /// Time the benchmark workloads of bench/ (fast path and reference path in one run).
    Bench(volray_bench::BenchArgs),
    /// Write an analytic test volume to a NRRD file.
    Generate(volray_bench::GenerateArgs),
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene file (TOML; see docs/scene-format.md).
    pub scene: PathBuf,
    /// Output image; the format follows the extension (.png, .exr or .pfm).
    /// Default: the scene's name with .png, in the current folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub layers: Layers,
    /// Image width in pixels (overrides the scene's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (overrides the scene's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Worker threads (default: one per logical CPU).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no report.
    #[arg(short, long)]
    pub quiet: bool,
    /// Samples per pixel (overrides the scene's `[image] spp`, or a path-traced scene's
    /// `[path] spp`).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Path-traced scenes: write the image after every pass (1, 2, 4, ... samples per pixel)
    /// so it can be watched while it converges.
    #[arg(long)]
    pub progressive: bool,
    /// A turntable of N frames: the camera turned about its lookat point and up direction,
    /// 360/N degrees a frame, written as numbered images (OUT-000.png, ...) and an animated
    /// GIF (OUT.gif).
    #[arg(long, value_name = "N")]
    pub orbit: Option<u32>,
}

/// `volray view`'s framing when not told otherwise (also `volray serve FILE`'s).
pub const DEFAULT_AZIMUTH: f32 = 30.0;
/// See [`DEFAULT_AZIMUTH`].
pub const DEFAULT_ELEVATION: f32 = 15.0;
/// See [`DEFAULT_AZIMUTH`].
pub const DEFAULT_ZOOM: f32 = 1.0;
/// See [`DEFAULT_AZIMUTH`].
pub const DEFAULT_SIZE: u32 = 512;

#[derive(Debug, Args)]
pub struct ViewArgs {
    #[command(flatten)]
    pub source: VolumeSource,
    /// The transfer function: a built-in preset (grey, fire, ct-bone-hu, ct-skin-bone-hu,
    /// ...), slicer:NAME, paraview:NAME or a colormap file. Default: chosen from the values
    /// (CT in Hounsfield units: skin and bone; other data: a ramp over robust percentiles).
    #[arg(long)]
    pub preset: Option<String>,
    /// How the volume shows: composited and lit (the default), as a maximum, minimum or mean
    /// intensity projection (grey over the values' robust range unless --preset says), or as
    /// an isosurface.
    #[arg(long, value_enum, default_value_t = ViewMode::Composite)]
    pub mode: ViewMode,
    /// Output image (.png, .exr or .pfm). Default: the file's name with .png, in the current
    /// folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub layers: Layers,
    /// Degrees the camera turns about the volume's up axis from the front view.
    #[arg(long, default_value_t = DEFAULT_AZIMUTH, allow_negative_numbers = true)]
    pub azimuth: f32,
    /// Degrees the camera rises above the volume's horizontal plane.
    #[arg(long, default_value_t = DEFAULT_ELEVATION, allow_negative_numbers = true)]
    pub elevation: f32,
    /// Magnification: 2 brings the camera twice as close as the framing of the whole volume.
    #[arg(long, default_value_t = DEFAULT_ZOOM)]
    pub zoom: f32,
    /// Image width and height in pixels.
    #[arg(long, default_value_t = DEFAULT_SIZE)]
    pub size: u32,
    /// Write the scene used to this TOML file, to refine it by hand and `volray render` it.
    #[arg(long)]
    pub save_scene: Option<PathBuf>,
    /// A turntable of N frames about the volume, as numbered images and an animated GIF.
    #[arg(long, value_name = "N")]
    pub orbit: Option<u32>,
    /// Worker threads (default: one per logical CPU).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no report.
    #[arg(short, long)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A scene file (.toml), or a volume file framed as `volray view` frames it (with the
    /// reader options below).
    #[command(flatten)]
    pub source: VolumeSource,
    /// Volume files: the transfer function (as `volray view --preset`).
    #[arg(long)]
    pub preset: Option<String>,
    /// Volume files: how the volume shows at first (as `volray view --mode`).
    #[arg(long, value_enum, default_value_t = ViewMode::Composite)]
    pub mode: ViewMode,
    /// The port to listen on (0: any free port).
    #[arg(long, default_value_t = 8000)]
    pub port: u16,
    /// The address to listen on. Any address but a loopback one (127.0.0.1, ::1) makes the
    /// server require the token it prints on every request.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: std::net::IpAddr,
    /// Open the page in the default web browser.
    #[arg(long)]
    pub open: bool,
    /// Worker threads per render (default: one per logical CPU).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Pages (browser tabs) served at once; more are refused until one closes.
    #[arg(long, default_value_t = volray_serve::DEFAULT_MAX_PAGES)]
    pub max_pages: usize,
}

/// The rendering modes `volray view` offers (a volume's `mode` in scene files).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewMode {
    /// Emission and absorption, lit.
    Composite,
    /// Maximum intensity projection.
    Mip,
    /// Minimum intensity projection.
    Minip,
    /// Mean intensity along each ray.
    Average,
    /// An opaque, lit isosurface (bone at 300 HU for CT in Hounsfield units; elsewhere the low
    /// end of the values' robust range, the object's outer surface).
    #[value(alias = "iso")]
    Isosurface,
}

impl ViewMode {
    /// The library's mode (whose `name` is the scene file's).
    pub fn mode(self) -> volray::volume::VolumeMode {
        use volray::volume::VolumeMode;
        match self {
            ViewMode::Composite => VolumeMode::Composite,
            ViewMode::Mip => VolumeMode::Mip,
            ViewMode::Minip => VolumeMode::Minip,
            ViewMode::Average => VolumeMode::Average,
            ViewMode::Isosurface => VolumeMode::Isosurface,
        }
    }
}

/// How the image is written: the channels for compositing, besides the scene's
/// `[image] alpha` and `depth`, and the PNG compression.
#[derive(Clone, Debug, Default, Args)]
pub struct Layers {
    /// Leave the background out and write the coverage as alpha (PNG: straight alpha;
    /// OpenEXR: premultiplied), as `[image] alpha = true`.
    #[arg(long)]
    pub alpha: bool,
    /// Write a depth image to this file (.exr with a `Z` channel, or .pfm): the distance to the
    /// first opaque surface or to where the volumes' opacity reaches 0.5; +inf where the ray
    /// meets nothing.
    #[arg(long, value_name = "FILE")]
    pub depth: Option<PathBuf>,
    /// PNG compression: `fast` (the default: about a millisecond at 512x512), `balanced`
    /// (zlib's usual level, some 20x the time for a smaller file) or `smallest`. The pixels
    /// are the same.
    #[arg(long, value_name = "LEVEL", default_value = "fast", value_parser = parse_png_compression)]
    pub png_compression: PngCompression,
}

fn parse_png_compression(text: &str) -> Result<PngCompression, String> {
    PngCompression::parse(text).ok_or_else(|| {
        let names: Vec<&str> = PngCompression::NAMES.iter().map(|(n, _)| *n).collect();
        format!("unknown level `{text}` (use {})", names.join(", "))
    })
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    #[command(flatten)]
    pub source: VolumeSource,
}

/// A volume file and what its reader may need to be told: shared by `info` and `view`.
#[derive(Debug, Args)]
pub struct VolumeSource {
    /// A volume file (.nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd, .vti, .vtk, .npy, .nvdb), a
    /// DICOM series (its folder or one of its files), or raw voxels (then give --dims and
    /// --type).
    pub file: PathBuf,
    /// VTK files: the point array to read (the first one by default).
    #[arg(long)]
    pub array: Option<String>,
    /// DICOM: the series to read (SeriesInstanceUID or SeriesNumber), when a folder holds
    /// several (the largest by default).
    #[arg(long)]
    pub series: Option<String>,
    /// Raw files: voxels per axis, x fastest, as NX,NY,NZ.
    #[arg(long, value_delimiter = ',')]
    pub dims: Option<Vec<usize>>,
    /// Raw files: voxel type (u8, i8, u16, i16, u32, i32, f32 or f64).
    #[arg(long = "type")]
    pub voxel_type: Option<VoxelType>,
    /// Raw files: byte order (little or big).
    #[arg(long, default_value = "little")]
    pub endian: Endian,
    /// Raw files: bytes to skip at the start.
    #[arg(long, default_value_t = 0)]
    pub offset: u64,
}

impl VolumeSource {
    /// The reader's options, the raw layout checked: `--dims` takes three numbers and goes
    /// with `--type`.
    pub fn read_options(&self) -> anyhow::Result<ReadOptions> {
        if self.dims.as_ref().is_some_and(|d| d.len() != 3) {
            anyhow::bail!("--dims takes three numbers: NX,NY,NZ");
        }
        let raw = match (&self.dims, self.voxel_type) {
            (Some(d), Some(t)) => Some(RawLayout {
                dims: [d[0], d[1], d[2]],
                voxel_type: t,
                endian: self.endian,
                offset: self.offset,
            }),
            (None, None) => None,
            _ => anyhow::bail!("--dims and --type go together"),
        };
        Ok(ReadOptions {
            raw,
            array: self.array.clone(),
            series: self.series.clone(),
            ..ReadOptions::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::parse_memory_size;

    #[test]
    fn memory_sizes_parse_with_units() {
        assert_eq!(parse_memory_size("4096"), Ok(4096));
        assert_eq!(parse_memory_size("512M"), Ok(512 << 20));
        assert_eq!(parse_memory_size("1.5GiB"), Ok(3 << 29));
        assert_eq!(parse_memory_size("8g"), Ok(8 << 30));
        for bad in ["", "M", "-1G", "12X", "1e30", "0"] {
            assert!(parse_memory_size(bad).is_err(), "{bad}");
        }
    }
}
