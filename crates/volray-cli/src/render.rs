//! `volray render SCENE`: load, render, write, report.

use crate::args::{Layers, RenderArgs};
use crate::progress::Progress;
use crate::report::Report;
use anyhow::{Result, bail};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;
use volray::image::Channels;
use volray::integrator::LightGridCache;
use volray::io::atomic::check_writable;
use volray::io::image_out::{ImageFormat, write_depth, write_image_with};
use volray::io::load_scene;
use volray::io::scene_build::LoadedScene;
use volray::render::{RenderOptions, render_progressive};

pub fn run(args: RenderArgs) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| default_output(&args.scene));
    check_outputs(&output, &args.layers)?;
    if args.width == Some(0) || args.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    if args.spp == Some(0) {
        bail!("--spp must be at least 1");
    }
    if args.orbit == Some(0) {
        bail!("--orbit must be at least 1 frame");
    }
    let setup_start = Instant::now();
    let loaded = load_scene(&args.scene)?;
    render_loaded(&args, loaded, &output, setup_start.elapsed())
}

/// Checks the output formats and that the files can be written before the (possibly long) load
/// and render: the image at `output`, and the depth image `layers` name.
pub fn check_outputs(output: &Path, layers: &Layers) -> Result<()> {
    let format = ImageFormat::from_path(output)?;
    let channels = Channels {
        alpha: layers.alpha,
        depth: layers.depth.is_some(),
    };
    format.check_channels(output, channels)?;
    check_writable(output)?;
    if let Some(depth) = &layers.depth {
        if !matches!(
            ImageFormat::from_path(depth)?,
            ImageFormat::Exr | ImageFormat::Pfm
        ) {
            bail!(
                "{}: a depth image is written as .exr or .pfm (float distances)",
                depth.display()
            );
        }
        if depth == output {
            bail!("--depth names the output image {}", output.display());
        }
        check_writable(depth)?;
    }
    Ok(())
}

/// The film channels of a render: the scene's `[image] alpha` and `depth`, and those the
/// command line adds. A depth channel needs somewhere to go: OpenEXR output or `--depth`.
fn channels(
    scene: Channels,
    layers: &Layers,
    format: ImageFormat,
    output: &Path,
) -> Result<Channels> {
    let channels = Channels {
        alpha: scene.alpha || layers.alpha,
        depth: scene.depth || layers.depth.is_some(),
    };
    format.check_channels(output, channels)?;
    if channels.depth && format != ImageFormat::Exr && layers.depth.is_none() {
        bail!(
            "the scene keeps a depth channel (`[image] depth = true`) but {} cannot store it: \
             write .exr, or give --depth FILE",
            output.display()
        );
    }
    Ok(channels)
}

/// Renders a loaded scene as `args` say (its size, threads, samples, report) to `output`,
/// whose format and folder have been checked; `setup_time` is the loading's.
pub fn render_loaded(
    args: &RenderArgs,
    mut loaded: LoadedScene,
    output: &std::path::Path,
    setup_time: std::time::Duration,
) -> Result<()> {
    let format = ImageFormat::from_path(output)?;
    let channels = channels(loaded.scene.channels(), &args.layers, format, output)?;
    loaded.scene.set_channels(channels);
    for warning in &loaded.warnings {
        eprintln!("volray: warning: {warning}");
    }
    let scene = &mut loaded.scene;
    scene.set_size(
        args.width.unwrap_or(scene.width()),
        args.height.unwrap_or(scene.height()),
    )?;
    if let Some(spp) = args.spp {
        match loaded.scene.path_settings_mut() {
            Some(path) => path.spp = spp,
            None => loaded.scene.set_spp(spp)?,
        }
    }
    volray::io::memory::check_image_size(loaded.scene.width(), loaded.scene.height())?;
    if let Some(warning) = long_render(&loaded.scene) {
        eprintln!("volray: warning: {warning}");
    }
    if let Some(frames) = args.orbit {
        return render_orbit(args, &mut loaded, output, frames);
    }
    let progress = Progress::new(!args.quiet);
    let render_start = Instant::now();
    let srgb = loaded.srgb;
    let (image, stats) = render_progressive(
        &loaded.scene,
        RenderOptions {
            threads: args.threads.unwrap_or(0),
            ..RenderOptions::default()
        },
        &mut LightGridCache::new(),
        &|d, t| progress.update(d, t),
        &mut |partial, _spp| {
            if args.progressive {
                write_image_with(output, partial, srgb, args.layers.png_compression)?;
            }
            Ok(())
        },
    )?;
    let render_time = render_start.elapsed();
    progress.finish();
    if stats.non_finite_pixels > 0 {
        eprintln!(
            "volray: warning: {} pixels came out NaN or infinite (radiance beyond single \
             precision, or NaN arithmetic) and were written as 0 (NaN) or the largest float (+inf)",
            stats.non_finite_pixels
        );
    }
    let post_start = Instant::now();
    write_outputs(&args.layers, (output, None), &image, loaded.srgb)?;
    let post_time = post_start.elapsed();
    if !args.quiet {
        let report = Report {
            scene: &args.scene,
            output,
            format,
            srgb: loaded.srgb,
            loaded: &loaded,
            stats,
            setup_time,
            render_time,
            post_time,
        };
        // A closed pipe is an error here, not a panic; `main` ends quietly on it.
        write!(std::io::stdout().lock(), "{report}")?;
    }
    Ok(())
}

/// Writes `image` to `output` and, when `layers` asks for one, its depth image: as frame `i`
/// of a turntable (both files numbered, [`frame_path`]) for `Some(i)`.
pub fn write_outputs(
    layers: &Layers,
    (output, frame): (&Path, Option<u32>),
    image: &volray::image::Image,
    srgb: bool,
) -> Result<()> {
    let numbered = |path: &Path| frame.map_or_else(|| path.to_path_buf(), |i| frame_path(path, i));
    write_image_with(&numbered(output), image, srgb, layers.png_compression)?;
    if let Some(depth) = &layers.depth {
        write_depth(&numbered(depth), image)?;
    }
    Ok(())
}

/// The image of frame `i` of a turntable written to `output`: `OUT-000.png` beside it.
pub fn frame_path(output: &std::path::Path, i: u32) -> PathBuf {
    let stem = output.file_stem().unwrap_or_default().to_string_lossy();
    let ext = output.extension().unwrap_or_default().to_string_lossy();
    output.with_file_name(format!("{stem}-{i:03}.{ext}"))
}

/// Renders `frames` frames of a turntable of the loaded scene (its camera turned about its
/// lookat point and up direction, 360/frames degrees a frame) with one progress bar over all
/// of them; writes each frame beside `output` and an animated GIF of them (`OUT.gif`, 25
/// frames a second, looping).
fn render_orbit(
    args: &RenderArgs,
    loaded: &mut LoadedScene,
    output: &std::path::Path,
    frames: u32,
) -> Result<()> {
    let gif_path = output.with_extension("gif");
    check_writable(&gif_path)?;
    // The camera is turned in place: the scene (its volumes) is not copied.
    let srgb = loaded.srgb;
    let scene = &mut loaded.scene;
    let base = *scene.camera();
    let (width, height) = (scene.width(), scene.height());
    if width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
        bail!("a GIF holds at most 65535x65535 pixels");
    }
    let progress = Progress::new(!args.quiet);
    let start = Instant::now();
    let mut cache = LightGridCache::new();
    let mut gif_frames = Vec::with_capacity(frames as usize);
    for i in 0..frames {
        scene.set_camera(base.orbited(360.0 * i as f32 / frames as f32));
        let done_before = |total: usize| i as usize * total;
        let (image, _) = render_progressive(
            scene,
            RenderOptions {
                threads: args.threads.unwrap_or(0),
                ..RenderOptions::default()
            },
            &mut cache,
            &|d, t| progress.update(done_before(t) + d, t * frames as usize),
            &mut |_, _| Ok(()),
        )?;
        write_outputs(&args.layers, (output, Some(i)), &image, srgb)?;
        gif_frames.push(image.to_rgb8(srgb));
    }
    progress.finish();
    write_gif(&gif_path, width, height, &gif_frames)?;
    if !args.quiet {
        let seconds = start.elapsed().as_secs_f64();
        writeln!(
            std::io::stdout().lock(),
            "volray orbit: {frames} frames of {width}x{height} in {seconds:.2} s ({:.2} s a frame): {} .. {}, {}",
            seconds / f64::from(frames),
            frame_path(output, 0).display(),
            frame_path(output, frames - 1).display(),
            gif_path.display()
        )?;
    }
    Ok(())
}

/// Writes `frames` (8-bit RGB, `width x height`, at most 65535 on a side) as an animated GIF at
/// `path`: 25 frames a second, looping.
pub fn write_gif(path: &Path, width: u32, height: u32, frames: &[Vec<u8>]) -> Result<()> {
    if width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
        bail!("a GIF holds at most 65535x65535 pixels");
    }
    volray::io::write_atomically(path, |w| {
        let to_io = |e: gif::EncodingError| std::io::Error::other(e.to_string());
        let mut encoder = gif::Encoder::new(w, width as u16, height as u16, &[]).map_err(to_io)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(to_io)?;
        for rgb in frames {
            let mut frame = gif::Frame::from_rgb_speed(width as u16, height as u16, rgb, 10);
            frame.delay = 4;
            encoder.write_frame(&frame).map_err(to_io)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// `<scene stem>.png` in the current folder.
pub fn default_output(scene: &std::path::Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "volray".into());
    PathBuf::from(format!("{stem}.png"))
}

/// A warning when the scene's work bound would take more than an hour at a rate this renderer
/// reaches on one core (1e8 volume samples or 1e6 paths a second).
fn long_render(scene: &volray::scene::Scene) -> Option<String> {
    use volray::scene::WorkBound;
    let (count, what, rate) = match scene.work_bound() {
        WorkBound::VolumeSamples(n) => (n, "volume samples", 1e8),
        WorkBound::Paths(n) => (n, "paths", 1e6),
    };
    let hours = count / rate / 3600.0;
    (hours > 1.0).then(|| {
        format!(
            "this render takes up to {count:.1e} {what} ({}x{} pixels): about {hours:.1} hours \
             on one core at {rate:.0e} a second",
            scene.width(),
            scene.height()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::long_render;

    fn scene(width: u32, cell_step: f32) -> volray::scene::Scene {
        let text = format!(
            "[image]\nwidth = {width}\nheight = {width}\n[camera]\nkind = \"perspective\"\n\
             eye = [0.0, 0.0, 4.0]\nlookat = [0.0, 0.0, 0.0]\n[[volume]]\n\
             density = \"sphere(0.5)\"\nresolution = [4, 4, 4]\ncolormap = \"grey\"\n\
             cell_step = {cell_step}\n"
        );
        volray::io::scene_from_text(std::path::Path::new("s.toml"), &text)
            .unwrap()
            .scene
    }

    #[test]
    fn renders_of_more_than_an_hour_are_warned_about() {
        // 1e8 pixels, about 5,200 samples per ray at this step: 5.2e11 samples.
        let warning = long_render(&scene(10_000, 1e-3)).unwrap();
        assert!(
            warning.contains("5.2e11 volume samples (10000x10000 pixels): about 1.4 hours"),
            "{warning}"
        );
        assert_eq!(long_render(&scene(10_000, 0.5)), None);
    }
}
