//! The statistics report printed after a render, in the spirit of the classic render report.

use std::fmt;
use std::path::Path;
use std::time::Duration;
use volray::io::image_out::ImageFormat;
use volray::io::scene_build::LoadedScene;
use volray::render::RenderStats;

pub struct Report<'a> {
    pub scene: &'a Path,
    pub output: &'a Path,
    pub format: ImageFormat,
    pub srgb: bool,
    pub loaded: &'a LoadedScene,
    pub stats: RenderStats,
    pub setup_time: Duration,
    pub render_time: Duration,
    pub post_time: Duration,
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.loaded.scene;
        let secs = self.render_time.as_secs_f64().max(1e-9);
        let alpha = s.channels().alpha;
        let format = match (self.format, self.srgb, alpha) {
            (ImageFormat::Png, true, false) => "PNG, 8-bit sRGB",
            (ImageFormat::Png, false, false) => "PNG, 8-bit linear",
            (ImageFormat::Png, true, true) => "PNG, 8-bit sRGB with alpha",
            (ImageFormat::Png, false, true) => "PNG, 8-bit linear with alpha",
            (ImageFormat::Pfm, _, _) => "PFM, float linear",
            (ImageFormat::Exr, _, false) => "OpenEXR, float linear",
            (ImageFormat::Exr, _, true) => "OpenEXR, float linear, premultiplied alpha",
            _ => "image",
        };
        writeln!(f, "volray render report")?;
        writeln!(f, "  scene           {}", self.scene.display())?;
        for data in &self.loaded.data_files {
            writeln!(f, "  data file       {}", data.display())?;
        }
        writeln!(
            f,
            "  output          {} ({}x{}, {format})",
            self.output.display(),
            s.width(),
            s.height()
        )?;
        writeln!(f, "  cpu             {}", volray_bench::cpu_model())?;
        writeln!(f, "  threads         {}", self.stats.threads)?;
        writeln!(
            f,
            "  setup + load    {:.3} s (data files {:.3} s)",
            self.setup_time.as_secs_f64(),
            self.loaded.data_load_time.as_secs_f64()
        )?;
        writeln!(
            f,
            "  render          {:.3} s",
            self.render_time.as_secs_f64()
        )?;
        writeln!(
            f,
            "  post-process    {:.3} s (encode and write)",
            self.post_time.as_secs_f64()
        )?;
        writeln!(
            f,
            "  image size      {} x {} = {} pixels",
            s.width(),
            s.height(),
            s.width() as u64 * s.height() as u64
        )?;
        let rays = self.stats.rays.rays;
        writeln!(
            f,
            "  rays            {rays} ({:.2} M/s)",
            rays as f64 / secs / 1e6
        )?;
        if let Some(path) = self.loaded.scene.path_settings() {
            let r = &self.stats.rays;
            let spp = path.spp;
            let per_pixel = s.width() as f64 * s.height() as f64;
            writeln!(
                f,
                "  path tracing    {spp} spp ({:.2} M paths/s); collisions: {} real, {} null or ratio",
                spp as f64 * per_pixel / secs / 1e6,
                r.real_collisions,
                r.null_collisions
            )?;
            return Ok(());
        }
        let samples = self.stats.rays.volume_samples;
        writeln!(
            f,
            "  volume samples  {samples} ({:.2} M/s)",
            samples as f64 / secs / 1e6
        )?;
        if self.stats.rays.shadow_samples > 0 {
            writeln!(
                f,
                "  shadow samples  {} ({:.2} M/s)",
                self.stats.rays.shadow_samples,
                self.stats.rays.shadow_samples as f64 / secs / 1e6
            )?;
        }
        Ok(())
    }
}
