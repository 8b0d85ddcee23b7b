//! `volray view FILE`: a picture of a volume file in one command.
//!
//! The volume is read once to choose the scene, which is then written as TOML and built by the
//! scene loader like any scene file, so `--save-scene` saves exactly what was rendered. The
//! volume sits where its file puts it (its oriented box), scaled into a box of diagonal 2
//! about the origin, so that presets given per world unit for a box of 1 to 3 units apply.

use crate::args::{RenderArgs, ViewArgs, ViewMode};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use volray::io::volume_file::VolumeFormat;
use volray::io::{LoadedVolume, read_volume, scene_from_text};
use volray::math::Vec3;
use volray::volume::VolumeStats;

/// Vertical field of view, degrees.
const FOV: f32 = 30.0;
/// Histogram bins for the robust percentiles.
const BINS: usize = 256;
/// The attenuation per world unit at the top of an automatic opacity ramp: a ray through a
/// tenth of the box (diagonal 2) at the top value keeps e^-4 of the light behind.
const RAMP_TOP: f32 = 20.0;

pub fn run(args: ViewArgs) -> Result<()> {
    if args.size == 0 {
        bail!("--size must be at least 1");
    }
    if !(args.zoom.is_finite() && args.zoom > 0.0) {
        bail!("--zoom must be a positive number");
    }
    if !(args.azimuth.is_finite() && args.elevation.is_finite()) {
        bail!("--azimuth and --elevation must be numbers of degrees");
    }
    let options = args.source.read_options()?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.source.file));
    crate::render::check_outputs(&output, &args.layers)?;
    let setup_start = Instant::now();
    let loaded = read_volume(&args.source.file, &options)?;
    let text = scene_text(&args, &loaded)?;
    let scene_path = args
        .save_scene
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.view.toml", output.display())));
    drop(loaded);
    let scene = scene_from_text(&scene_path, &text)?;
    // Saved once it builds: a scene that names an unknown preset is not left behind.
    if let Some(path) = &args.save_scene {
        volray::io::write_atomically(path, |w| std::io::Write::write_all(w, text.as_bytes()))?;
    }
    let render_args = RenderArgs {
        scene: scene_path,
        output: Some(output.clone()),
        layers: args.layers.clone(),
        width: None,
        height: None,
        threads: args.threads,
        quiet: args.quiet,
        spp: None,
        progressive: false,
        orbit: args.orbit,
    };
    crate::render::render_loaded(&render_args, scene, &output, setup_start.elapsed())
}

/// `<file stem>.png` in the current folder (`.nii.gz` and the like lose both extensions).
fn default_output(file: &Path) -> PathBuf {
    let name = file
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "volume".into());
    let stem = name
        .split('.')
        .next()
        .filter(|s| !s.is_empty())
        .unwrap_or("volume");
    PathBuf::from(format!("{stem}.png"))
}

/// The volume's up axis: z in the RAS+ frame of medical and VTK files, y for NanoVDB grids
/// (OpenVDB's and Houdini's convention).
fn up_axis(file: &Path) -> Vec3 {
    if VolumeFormat::of(file) == VolumeFormat::NanoVdb {
        Vec3::Y
    } else {
        Vec3::Z
    }
}

/// True for CT data in Hounsfield units: a DICOM series of modality CT, or values reaching
/// down to air (-1000) and up past soft tissue.
fn is_ct_in_hu(loaded: &LoadedVolume, range: (f32, f32)) -> bool {
    let modality = loaded
        .details
        .iter()
        .find(|(k, _)| k == "modality")
        .map(|(_, m)| m.as_str());
    match modality {
        Some("CT") => true,
        Some(_) => false,
        None => range.0 <= -900.0 && range.1 >= 200.0,
    }
}

/// The values at 20% and 99.5% of the voxels brighter than the most common value (the
/// background: air, empty space): the ramp that hides the background and the faintest
/// tissue and saturates just below the brightest voxels.
fn robust_range(stats: &VolumeStats) -> Option<(f32, f32)> {
    let h = &stats.histogram;
    let background = (0..h.len()).max_by_key(|&i| h[i])?;
    let first = if background + 1 < h.len() {
        background + 1
    } else {
        0
    };
    let total: u64 = h[first..].iter().sum();
    if total == 0 {
        return stats.range;
    }
    let at = |fraction: f64| {
        let target = (total as f64 * fraction) as u64;
        let mut seen = 0;
        for (i, &count) in h.iter().enumerate().skip(first) {
            seen += count;
            if seen > target {
                return stats.bin_start(i).map(|v| v as f32);
            }
        }
        stats.range.map(|r| r.1)
    };
    let (lo, hi) = (at(0.2)?, at(0.995)?);
    let (_, max) = stats.range?;
    Some(if hi > lo {
        (lo, hi)
    } else {
        (lo, max.max(lo + 1.0))
    })
}

/// The camera distance from the box's centre at which every corner of the lattice's oriented
/// box (centred and scaled as the scene places it) lies inside the field of view, with a
/// margin of 8%.
fn framing_distance(
    lattice: &volray::volume::Lattice,
    center: Vec3,
    scale: f32,
    direction: Vec3,
    up: Vec3,
) -> f32 {
    let right = up.cross(direction).normalize();
    let true_up = direction.cross(right);
    let tan = (FOV.to_radians() * 0.5).tan() / 1.08;
    let [nx, ny, nz] = lattice.dims().map(|n| (n - 1) as f32);
    let mut distance: f32 = 0.0;
    for corner in 0..8 {
        let l = Vec3::new(
            if corner & 1 == 0 { 0.0 } else { nx },
            if corner & 2 == 0 { 0.0 } else { ny },
            if corner & 4 == 0 { 0.0 } else { nz },
        );
        let p = (lattice.world_from_lattice(l) - center) * scale;
        let lateral = p.dot(right).abs().max(p.dot(true_up).abs());
        distance = distance.max(p.dot(direction) + lateral / tan);
    }
    distance
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn vec3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// The scene that frames, lights and classifies `loaded` as `args` ask.
pub fn scene_text(args: &ViewArgs, loaded: &LoadedVolume) -> Result<String> {
    let lattice = loaded
        .file_lattice()
        .with_context(|| format!("{}: cannot place the volume", args.source.file.display()))?;
    let bounds = lattice.bounds();
    let center = (bounds.min + bounds.max) * 0.5;
    let diagonal = (bounds.max - bounds.min).length();
    let scale = 2.0 / diagonal;
    let stats = VolumeStats::of(&loaded.data, BINS);
    let Some(range) = stats.range else {
        bail!(
            "{}: the volume has no finite values to show",
            args.source.file.display()
        );
    };
    let up = up_axis(&args.source.file);
    // The front: anterior (+y) for z-up data, +z for y-up grids.
    let front = if up == Vec3::Z { Vec3::Y } else { Vec3::Z };
    let (az, el) = (args.azimuth.to_radians(), args.elevation.to_radians());
    let turned = volray::math::Quat::from_axis_angle(up, az) * front;
    let direction = turned * el.cos() + up * el.sin();
    let distance = framing_distance(&lattice, center, scale, direction, up) / args.zoom;
    let file =
        std::fs::canonicalize(&args.source.file).unwrap_or_else(|_| args.source.file.clone());
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(
        w,
        "# Written by `volray view`: render with `volray render THIS_FILE`."
    );
    let _ = writeln!(w, "ambient = [0.15, 0.15, 0.15]\n");
    let _ = writeln!(
        w,
        "[image]\nwidth = {0}\nheight = {0}\nbackground = [0.02, 0.02, 0.03]",
        args.size
    );
    if args.layers.alpha {
        let _ = writeln!(w, "alpha = true");
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "[camera]\nkind = \"perspective\"\neye = {}\nlookat = [0.0, 0.0, 0.0]\nup = {}\nfov = {FOV}\n",
        vec3(direction * distance),
        vec3(up)
    );
    let _ = writeln!(
        w,
        "[[light]]\nkind = \"headlight\"\ncolor = [1.0, 1.0, 1.0]\n"
    );
    let _ = writeln!(
        w,
        "[[volume]]\ndata = {}",
        toml_string(&file.to_string_lossy())
    );
    if let Some(l) = options_layout(args) {
        let _ = writeln!(w, "{l}");
    }
    if let Some(a) = &args.source.array {
        let _ = writeln!(w, "array = {}", toml_string(a));
    }
    if let Some(s) = &args.source.series {
        let _ = writeln!(w, "series = {}", toml_string(s));
    }
    let _ = writeln!(
        w,
        "# Where the file puts it, scaled into a box of diagonal 2 about the origin."
    );
    let _ = writeln!(w, "placement = \"file\"");
    let _ = writeln!(
        w,
        "transform = {{ scale = {scale}, translate = {} }}",
        vec3(-center * scale)
    );
    let projection = args.mode.mode().is_projection();
    let colormap = match &args.preset {
        Some(p) => p.clone(),
        // A projection shows values as grey levels, as radiologists read them.
        None if projection => "paraview:Grayscale".to_string(),
        None if is_ct_in_hu(loaded, range) => "ct-skin-bone-hu".to_string(),
        None if up == Vec3::Z && anatomical(&args.source.file) => "paraview:Grayscale".to_string(),
        None => "paraview:Viridis".to_string(),
    };
    let _ = writeln!(w, "colormap = {}", toml_string(&colormap));
    if colormap.starts_with("paraview:") {
        let (lo, hi) = robust_range(&stats).unwrap_or(range);
        // A projection's brightest rays are its point: grey up to the largest value, not
        // saturated at the 99.5th percentile.
        let hi = if projection { range.1.max(hi) } else { hi };
        let _ = writeln!(
            w,
            "# Transparent up to the 20th percentile of the non-background voxels, opaque at the 99.5th (at the largest value for a projection)."
        );
        let _ = writeln!(w, "opacity = [[{lo}, 0.0], [{hi}, {RAMP_TOP}]]");
        let _ = writeln!(w, "range = [{lo}, {hi}]");
    }
    if args.mode == ViewMode::Isosurface {
        let iso = if is_ct_in_hu(loaded, range) {
            300.0f32.clamp(range.0, range.1)
        } else {
            robust_range(&stats).map_or(0.5 * (range.0 + range.1), |(lo, _)| lo)
        };
        let _ = writeln!(
            w,
            "mode = \"isosurface\"\niso = [{iso}]\niso_material = [\"surface\"]\n\n\
             [[material]]\nname = \"surface\"\nkind = \"phong\"\ndiffuse = [0.9, 0.86, 0.78]\n\
             specular = [0.3, 0.3, 0.3]\nshininess = 24"
        );
    } else if projection {
        let _ = writeln!(
            w,
            "mode = \"{}\"\nshading = \"emission\"",
            args.mode.mode().name()
        );
    } else if !colormap.starts_with("slicer:") {
        let _ = writeln!(
            w,
            "shading = \"phong\"\nambient = 0.3\ndiffuse = 0.7\nspecular = 0.25\nshininess = 20"
        );
    }
    Ok(t)
}

/// The raw layout keys, when the file is raw.
fn options_layout(args: &ViewArgs) -> Option<String> {
    let source = &args.source;
    let (d, t) = (source.dims.as_ref()?, source.voxel_type?);
    let endian = match source.endian {
        volray::io::raw::Endian::Little => "little",
        volray::io::raw::Endian::Big => "big",
    };
    Some(format!(
        "dims = [{}, {}, {}]\ntype = \"{}\"\nendian = \"{endian}\"\noffset = {}",
        d[0],
        d[1],
        d[2],
        t.name(),
        source.offset
    ))
}

/// True for formats of medical images (an anatomical frame): DICOM, NIfTI, NRRD, MetaImage.
fn anatomical(file: &Path) -> bool {
    file.is_dir()
        || matches!(
            VolumeFormat::of(file),
            VolumeFormat::Nifti | VolumeFormat::Nrrd | VolumeFormat::MetaImage | VolumeFormat::Raw
        )
}
