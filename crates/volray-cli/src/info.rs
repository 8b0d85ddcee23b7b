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
    outln!("range     {} .. {}", value(lo), value(hi))?;
    if stats.non_finite > 0 {
        outln!("non-finite voxels {}", stats.non_finite)?;
    }
    outln!("histogram ({BINS} bins)")?;
    let most = stats.histogram.iter().copied().max().unwrap_or(1).max(1);
    for (i, &count) in stats.histogram.iter().enumerate() {
        // A square-root scale keeps small bins visible next to a huge background bin.
        let bar = ((count as f64 / most as f64).sqrt() * 40.0).round() as usize;
        let start = stats.bin_start(i).unwrap_or(f64::NAN);
        outln!("  {:>12} {:>10} {}", label(start), count, "#".repeat(bar))?;
    }
    Ok(())
}

/// A bin edge: fixed point with six decimals for everyday magnitudes, scientific beyond.
fn label(x: f64) -> String {
    if everyday(x) {
        format!("{x:.6}")
    } else {
        format!("{x:.4e}")
    }
}

/// A data value as written in full for everyday magnitudes, in scientific notation beyond.
fn value(x: f32) -> String {
    if everyday(f64::from(x)) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// True for 0 and magnitudes from a thousandth to a million, which print well in full.
fn everyday(x: f64) -> bool {
    x == 0.0 || (1e-3..1e6).contains(&x.abs())
}
