//! The options of `volray bench` and `volray generate`, parsed by the command line.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// What `volray bench` times.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Workloads to run: mlobb, mlobb-unshaded, mlobb-iso, cthead, cthead-mip, cthead-iso,
    /// cthead-tricubic, cthead-preintegrated, mr-mip, heptane (default: all).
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
    /// Instead of the workloads: the cost of a ray against triangle meshes of 1k to 1M
    /// triangles through the scene's bounding volume hierarchy.
    #[arg(long)]
    pub meshes: bool,
    /// Instead of the workloads: a naive scalar ray caster (one ray and one sample at a time,
    /// trilinear, table lookup, front-to-back, no skipping) against volray's render of the
    /// Marschner-Lobb workloads, one thread: samples per second of each and their ratio.
    #[arg(long)]
    pub scalar: bool,
}

/// The analytic volumes `volray generate` writes.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Generator {
    /// The Marschner-Lobb signal (f_M = 6, alpha = 0.25) on [-1,1]^3, u8.
    MarschnerLobb,
    /// The smooth dense field of bench/dense.toml on [-1,1]^3, f32 in [0, 1].
    DenseField,
}

/// What `volray generate` writes, and where.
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
