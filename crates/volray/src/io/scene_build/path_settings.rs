//! Building the path tracer's tables: `[environment]` and `[path]`.

use super::Builder;
use crate::color::Rgb;
use crate::environment::Environment;
use crate::error::Result;
use crate::io::scene_file::*;
use crate::math::Vec3;
use crate::scene::{MajorantKind, PathSettings};

impl Builder<'_> {
    /// The environment; without an `[environment]` table, the background colour from every
    /// direction.
    pub(super) fn environment(
        &self,
        e: Option<&EnvironmentDesc>,
        background: Option<Vec3Desc>,
    ) -> Result<Environment> {
        let Some(e) = e else {
            return Ok(Environment::Constant(self.color(
                "image.background",
                background,
                Rgb::ZERO,
            )?));
        };
        match e.kind {
            EnvironmentKind::Constant => {
                for (key, given) in [
                    ("zenith", e.zenith.is_some()),
                    ("horizon", e.horizon.is_some()),
                    ("ground", e.ground.is_some()),
                    ("up", e.up.is_some()),
                ] {
                    self.unused(
                        &format!("environment.{key}"),
                        given,
                        "a constant environment",
                    )?;
                }
                Ok(Environment::Constant(self.color(
                    "environment.color",
                    e.color,
                    Rgb::ONE,
                )?))
            }
            EnvironmentKind::Sky => {
                self.unused("environment.color", e.color.is_some(), "a sky")?;
                let up = match e.up {
                    Some(_) => self.direction("environment.up", e.up)?,
                    None => Vec3::Z,
                };
                Ok(Environment::Sky {
                    zenith: self.color(
                        "environment.zenith",
                        e.zenith,
                        Rgb::new(0.25, 0.45, 0.9),
                    )?,
                    horizon: self.color(
                        "environment.horizon",
                        e.horizon,
                        Rgb::new(0.8, 0.85, 0.9),
                    )?,
                    ground: self.color("environment.ground", e.ground, Rgb::splat(0.2))?,
                    up,
                })
            }
        }
    }

    /// `[path]`: samples per pixel, depth, seed and majorant, with their defaults.
    pub(super) fn path_settings(&self, p: Option<&PathDesc>) -> Result<PathSettings> {
        let d = PathSettings::default();
        let Some(p) = p else { return Ok(d) };
        let spp = p.spp.unwrap_or(d.spp);
        if spp == 0 {
            return Err(self.err("path.spp", "must be at least 1"));
        }
        Ok(PathSettings {
            spp,
            max_depth: p.max_depth.unwrap_or(d.max_depth),
            seed: p.seed.unwrap_or(d.seed),
            majorant: match p.majorant {
                None => d.majorant,
                Some(MajorantDesc::Auto) => MajorantKind::Auto,
                Some(MajorantDesc::Local) => MajorantKind::Local,
                Some(MajorantDesc::Global) => MajorantKind::Global,
            },
        })
    }
}
