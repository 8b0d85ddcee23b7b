//! `volray info FILE`.

use crate::args::InfoArgs;
use anyhow::{Result, bail};
use volray::io::{RawLayout, load_volume};
use volray::volume::VolumeStats;

/// Histogram bins printed.
const BINS: usize = 16;

pub fn run(args: InfoArgs) -> Result<()> {
    if args.dims.as_ref().is_some_and(|d| d.len() != 3) {
        bail!("--dims takes three numbers: NX,NY,NZ");
    }
    let layout = match (&args.dims, args.voxel_type) {
        (Some(d), Some(t)) => Some(RawLayout {
            dims: [d[0], d[1], d[2]],
            voxel_type: t,
            endian: args.endian,
            offset: args.offset,
        }),
        (None, None) => None,
        _ => bail!("--dims and --type go together"),
    };
    let loaded = load_volume(&args.file, layout)?;
    let stats = VolumeStats::of(&loaded.data, BINS);
    let [nx, ny, nz] = stats.dims;
    outln!("file      {}", args.file.display())?;
    outln!("dims      {nx} x {ny} x {nz} ({} voxels)", nx * ny * nz)?;
    outln!("type      {}", stats.voxel_type.name())?;
    match loaded.spacing {
        Some(s) => outln!("spacing   {} x {} x {}", s.x, s.y, s.z)?,
        None => outln!("spacing   (not in the file)")?,
    }
    let Some((lo, hi)) = stats.range else {
        outln!("range     (no finite values)")?;
        return Ok(());
    };
    outln!("range     {lo} .. {hi}")?;
    if stats.non_finite > 0 {
        outln!("non-finite voxels {}", stats.non_finite)?;
    }
    outln!("histogram ({BINS} bins)")?;
    let most = stats.histogram.iter().copied().max().unwrap_or(1).max(1);
    let width = (hi - lo) / BINS as f32;
    for (i, &count) in stats.histogram.iter().enumerate() {
        // A square-root scale keeps small bins visible next to a huge background bin.
        let bar = ((count as f64 / most as f64).sqrt() * 40.0).round() as usize;
        outln!(
            "  {:>12.6} {:>10} {}",
            lo + i as f32 * width,
            count,
            "#".repeat(bar)
        )?;
    }
    Ok(())
}
