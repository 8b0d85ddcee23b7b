//! Command-line arguments (clap derive), validated into jobs by each subcommand.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use volray::io::raw::Endian;
use volray::volume::VoxelType;

/// volray: a CPU volume renderer built into a ray tracer.
#[derive(Debug, Parser)]
#[command(name = "volray", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a TOML scene file to a PNG or PFM image.
    Render(RenderArgs),
    /// Print dims, voxel type, spacing, value range and a histogram of a volume file.
    Info(InfoArgs),
    /// Time the benchmark workloads of bench/ (fast path and reference path in one run).
    Bench(BenchArgs),
    /// Write an analytic test volume to a NRRD file.
    Generate(GenerateArgs),
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Workloads to run: mlobb, mlobb-unshaded, cthead, heptane (default: all).
    pub workloads: Vec<String>,
    /// Timed frames per workload, after one warm-up frame.
    #[arg(long, default_value_t = 7)]
    pub frames: usize,
    /// Frames of the reference path (every optimization off), for the speedup.
    #[arg(long, default_value_t = 1)]
    pub reference_frames: usize,
    /// Worker threads (default: one per logical CPU).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write the figures as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Folder holding the workload scenes.
    #[arg(long, default_value = "bench")]
    pub bench_dir: PathBuf,
    /// Macrocell edge in lattice cells for empty-space skipping (default: the library's).
    #[arg(long)]
    pub macrocell: Option<usize>,
    /// Also time each workload with one optimization off at a time.
    #[arg(long)]
    pub ablation: bool,
    /// Instead of the workloads: time per sample for the Marschner-Lobb volume at 64^3 to 512^3.
    #[arg(long)]
    pub scaling: bool,
    /// Instead of the workloads: self-shadowing of the CT head with the light grid against
    /// exact shadow rays (and unshadowed Phong), in one run.
    #[arg(long)]
    pub shadows: bool,
    /// Instead of the workloads: nanoseconds per sample of the hypertexture noise (5-octave
    /// turbulence and fractal sums, and the eroded-cube expression), single-threaded.
    #[arg(long)]
    pub noise: bool,
    /// Instead of the workloads: the path-traced cloud (bench/cloud.toml) with local and with
    /// global majorants: time, paths per second and collisions.
    #[arg(long)]
    pub scatter: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Generator {
    /// The Marschner-Lobb signal (f_M = 6, alpha = 0.25) on [-1,1]^3, u8.
    MarschnerLobb,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// What to generate.
    #[arg(value_enum)]
    pub what: Generator,
    /// Points per axis.
    #[arg(long, default_value_t = 256)]
    pub size: usize,
    /// Output NRRD file.
    #[arg(short, long)]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene file (TOML; see docs/scene-format.md).
    pub scene: PathBuf,
    /// Output image; the format follows the extension (.png or .pfm).
    /// Default: the scene's name with .png, in the current folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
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
    /// Samples per pixel of a path-traced scene (overrides the scene's `[path] spp`).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Path-traced scenes: write the image after every pass (1, 2, 4, ... samples per pixel)
    /// so it can be watched while it converges.
    #[arg(long)]
    pub progressive: bool,
}

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A volume file: .nrrd, .nhdr, .nii, .nii.gz, or raw (then give --dims and --type).
    pub file: PathBuf,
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
