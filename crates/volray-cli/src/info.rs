//! `volray info FILE`.

use crate::args::InfoArgs;
use anyhow::Result;
use volray::io::read_volume;
use volray::io::volume_file::FilePlacement;
use volray::math::Vec3;
use volray::volume::VolumeStats;

/// Histogram bins printed.
const BINS: usize = 16;

pub fn run(args: InfoArgs) -> Result<()> {
    let args = args.source;
    let options = args.read_options()?;
    let loaded = read_volume(&args.file, &options)?;
    for warning in &loaded.warnings {
        eprintln!("volray: warning: {}: {warning}", args.file.display());
    }
    let stats = VolumeStats::of(&loaded.data, BINS);
    let [nx, ny, nz] = stats.dims;
    outln!("file      {}", args.file.display())?;
    outln!("dims      {nx} x {ny} x {nz} ({} voxels)", nx * ny * nz)?;
    outln!("type      {}", stats.voxel_type.name())?;
    match loaded.spacing {
        Some(s) => outln!("spacing   {} x {} x {}", s.x, s.y, s.z)?,
        None => outln!("spacing   (not in the file)")?,
    }
    match &loaded.placement {
        Some(p) => {
            // Adding 0 turns the -0 of a negated zero into 0.
            let o = p.origin + Vec3::ZERO;
            outln!("origin    {}, {}, {} (world, RAS+)", o.x, o.y, o.z)?;
            outln!("axes      {}", orientation(p))?;
        }
        None => outln!("origin    (not in the file: voxel 0 at the world origin)")?,
    }
    for (label, text) in &loaded.details {
        outln!("{label:<9} {text}")?;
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

/// The lattice axes as anatomical letters (`LPS`: i towards the left, j posterior, k
/// superior), with the direction cosines when an axis is oblique.
fn orientation(p: &FilePlacement) -> String {
    let letters: String = p.axes.iter().map(|a| axis_letter(*a)).collect();
    let oblique = p.axes.iter().any(|a| {
        let u = a.normalize();
        u.abs().max_element() < 0.9998
    });
    if oblique {
        let cosines: Vec<String> = p
            .axes
            .iter()
            .map(|a| {
                let u = a.normalize();
                format!("({:.4}, {:.4}, {:.4})", u.x, u.y, u.z)
            })
            .collect();
        format!(
            "oblique, nearest {letters}: i {}, j {}, k {}",
            cosines[0], cosines[1], cosines[2]
        )
    } else {
        format!("{letters} (i, j, k towards {})", words(&letters))
    }
}

/// The anatomical direction an axis points to most: R/L for +x/-x, A/P for +y/-y, S/I for
/// +z/-z (volray's world is RAS+).
fn axis_letter(a: Vec3) -> char {
    let m = a.abs();
    let (positive, negative, c) = if m.x >= m.y && m.x >= m.z {
        ('R', 'L', a.x)
    } else if m.y >= m.z {
        ('A', 'P', a.y)
    } else {
        ('S', 'I', a.z)
    };
    if c >= 0.0 { positive } else { negative }
}

fn words(letters: &str) -> String {
    letters
        .chars()
        .map(|c| match c {
            'R' => "right",
            'L' => "left",
            'A' => "anterior",
            'P' => "posterior",
            'S' => "superior",
            _ => "inferior",
        })
        .collect::<Vec<_>>()
        .join(", ")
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
