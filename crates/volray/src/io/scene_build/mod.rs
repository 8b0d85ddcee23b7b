//! Scene file -> runtime [`Scene`]: parse (serde, located by line), then build with typed
//! values, defaults and checks; every error names the file and the key (`volume[0].dims`).

use super::scene_file::*;

mod fitted;
mod inputs;
mod path_settings;
mod volume;
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::geometry::Shape;
use crate::image::Channels;
use crate::light::Light;
use crate::material::{Material, SurfaceModel};
use crate::math::{Aabb, Vec3};
use crate::scene::{
    DEFAULT_AMBIENT, DEFAULT_MAX_DEPTH, Integrator, MAX_SPP, Object, Scene, SurfaceIndex,
};
use crate::volume::VolumeShading;
pub use fitted::FittedTransfer;
pub use inputs::SceneInputs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Default marching step: half a cell (two samples per voxel along a ray, the Nyquist rate).
pub const DEFAULT_CELL_STEP: f32 = 0.5;
/// Default vertical field of view in degrees.
pub const DEFAULT_FOV: f32 = 40.0;

/// A scene read from a file, with what the file says about output and how long loading took.
///
/// ```
/// use volray::io::load_scene;
///
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/hydrogen.toml");
/// let loaded = load_scene(std::path::Path::new(path))?;
/// assert!(loaded.srgb);
/// assert!(loaded.data_files[0].ends_with("hydrogen.nrrd"));
/// assert_eq!(loaded.scene.volumes().len(), 1);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Debug)]
pub struct LoadedScene {
    /// The runtime scene.
    pub scene: Scene,
    /// `[image] srgb`: encode PNG output as sRGB (default true).
    pub srgb: bool,
    /// Time spent reading volume data files.
    pub data_load_time: Duration,
    /// The data files read, in scene order.
    pub data_files: Vec<PathBuf>,
    /// What the scene asks for that will not show as the author likely meant, one sentence
    /// each naming its key (a volume its colormap makes invisible); for a front end to print.
    pub warnings: Vec<String>,
    /// The value range of each volume's voxels as built (a brick's, for
    /// [`BuildOptions::brick`]), in scene order.
    pub value_ranges: Vec<ValueRange>,
}

/// The finite values of one volume's voxels, and how its classification spans them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ValueRange {
    /// Smallest and largest finite value; `None` when there is none.
    pub values: Option<(f32, f32)>,
    /// The transfer function's recipe when it was spread over the data's range (a named
    /// preset, a ParaView map without `range`): then a brick's classification must be spread
    /// over the whole volume's range ([`LoadedScene::classify_over`]) to equal the whole
    /// volume's. `None` for an isosurface volume, whose image does not depend on it.
    pub fitted: Option<FittedTransfer>,
}

impl LoadedScene {
    /// Spreads each volume's classification that spans its data's range
    /// ([`ValueRange::fitted`]) over `ranges` instead, the whole volume's value range of each
    /// in scene order, where that differs from the voxels built: what a brick of a sort-last
    /// render needs to classify as the whole volume, without reading its voxels again. An
    /// error names the scene file `path` it was built from and the volume's key.
    pub fn classify_over(&mut self, path: &Path, ranges: &[Option<(f32, f32)>]) -> Result<()> {
        let volumes = self.scene.volumes_mut().iter_mut();
        for (i, (volume, built)) in volumes.zip(&self.value_ranges).enumerate() {
            let Some(fitted) = &built.fitted else {
                continue;
            };
            let whole = ranges.get(i).copied().flatten();
            if whole == built.values {
                continue;
            }
            let located = |e: Error| Error::Scene {
                path: path.into(),
                key: format!("volume[{i}].colormap"),
                message: e.to_string(),
            };
            let transfer = fitted.over(whole.unwrap_or((0.0, 1.0))).map_err(located)?;
            volume.set_transfer(transfer).map_err(located)?;
        }
        Ok(())
    }
}

/// How [`load_scene_with`] builds a scene beyond what its file says: as one rank of a
/// sort-last render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BuildOptions {
    /// Build only this brick of each volume, reading only its voxels where the format allows
    /// ([`ReadOptions::brick`](crate::io::ReadOptions::brick)); every other part of the scene
    /// is built whole; a classification spread over the data's range spans the brick's
    /// ([`LoadedScene::classify_over`] spreads it over the whole volume's).
    pub brick: Option<BrickPart>,
}

/// Brick `rank` of the k-d split ([`KdSplit`](crate::volume::KdSplit)) of a volume's lattice
/// into `ranks` bricks, with `ghost` layers of points around its cells
/// ([`GHOST_LAYERS`](crate::render::sort_last::GHOST_LAYERS) for sort-last rendering).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BrickPart {
    /// The brick, `0..ranks`.
    pub rank: usize,
    /// Bricks in the split.
    pub ranks: usize,
    /// Layers of lattice points around the brick's cells.
    pub ghost: usize,
}

/// Checks the iso-values of each isosurface volume of `scene` (built from the scene file
/// `path` with [`BuildOptions::brick`]) against `ranges`, the whole data's value range of each
/// volume in scene order, which a brick's build cannot know: the error one process's build of
/// the whole scene gives.
pub fn check_iso_values(
    path: &Path,
    scene: &crate::scene::Scene,
    ranges: &[Option<(f32, f32)>],
) -> Result<()> {
    for (i, volume) in scene.volumes().iter().enumerate() {
        let material = volume.material();
        if material.mode() != crate::volume::VolumeMode::Isosurface {
            continue;
        }
        let values: Vec<f32> = material.isosurfaces().iter().map(|s| s.value).collect();
        let range = DataRange::Known(ranges.get(i).copied().flatten());
        if let Some((key, message)) = iso_value_error(i, &values, range) {
            return Err(Error::Scene {
                path: path.into(),
                key,
                message,
            });
        }
    }
    Ok(())
}

/// What a build knows of a volume's finite values.
#[derive(Clone, Copy, Debug)]
enum DataRange {
    /// Nothing: a brick holds part of the values only.
    Unknown,
    /// Their smallest and largest (`None` when there is no finite value).
    Known(Option<(f32, f32)>),
}

/// The key and message of the error for the first of volume `i`'s iso-values that is not
/// finite or, where the data's value range is known, lies outside it.
fn iso_value_error(i: usize, values: &[f32], range: DataRange) -> Option<(String, String)> {
    for (k, &value) in values.iter().enumerate() {
        let key = format!("volume[{i}].iso[{k}]");
        if !value.is_finite() {
            return Some((key, format!("must be a finite number, got {value}")));
        }
        match range {
            DataRange::Known(Some((lo, hi))) if value < lo || value > hi => {
                let message =
                    format!("{value} is outside the data's range {lo} .. {hi}: no surface there");
                return Some((key, message));
            }
            DataRange::Known(None) => {
                return Some((key, "the data has no finite value: no surface there".into()));
            }
            DataRange::Known(Some(_)) | DataRange::Unknown => {}
        }
    }
    None
}

/// A warning when some voxels of volume `i` are NaN or infinite: they are transparent (no
/// medium when path traced), which the author may not expect of their data.
fn non_finite(i: usize, volume: &crate::volume::Volume) -> Option<String> {
    use crate::volume::VoxelType;
    let data = volume.data();
    if !matches!(data.voxel_type(), VoxelType::F32 | VoxelType::F64) {
        return None;
    }
    let stats = crate::volume::VolumeStats::of(data, 1);
    let total: usize = stats.dims.iter().product();
    (stats.non_finite > 0).then(|| {
        format!(
            "volume[{i}]: {} of {total} voxels are NaN or infinite; samples touching them are \
             transparent (no medium when path traced)",
            stats.non_finite
        )
    })
}

/// A warning when volume `i` cannot show: its colormap gives zero opacity over the whole range
/// of its data (or the data has no finite value).
fn invisible(i: usize, volume: &crate::volume::Volume) -> Option<String> {
    if volume.active_fraction() > 0.0 {
        return None;
    }
    let key = format!("volume[{i}].colormap");
    let Some((lo, hi)) = volume.data().value_range() else {
        return Some(format!(
            "volume[{i}]: the data has no finite value; nothing will show"
        ));
    };
    let visible = match volume.transfer().visible_range() {
        None => "it is transparent for every value".to_string(),
        Some((a, b)) if a == f32::NEG_INFINITY => format!("it is visible below {b}"),
        Some((a, b)) if b == f32::INFINITY => format!("it is visible above {a}"),
        Some((a, b)) => format!("it is visible between {a} and {b}"),
    };
    Some(format!(
        "{key}: zero opacity over the data's whole range {lo} .. {hi} ({visible}); the volume will not show"
    ))
}

/// Reads and builds the scene file at `path`.
pub fn load_scene(path: &Path) -> Result<LoadedScene> {
    load_scene_with(path, &BuildOptions::default())
}

/// [`load_scene`] as `options` say: for one rank of a sort-last render, its brick of each
/// volume.
pub fn load_scene_with(path: &Path, options: &BuildOptions) -> Result<LoadedScene> {
    let text = crate::io::text::read_text(path, "scene file")?;
    let file = parse_scene(path, &text)?;
    Builder {
        path,
        dir: path.parent().unwrap_or(Path::new("")),
        inputs: &SceneInputs::new(),
        options,
    }
    .build(file)
}

/// Builds the scene `text` as if read from `path`: files it names are found relative to
/// `path`'s folder, and errors name `path`.
///
/// ```
/// use std::path::Path;
/// use volray::io::scene_from_text;
///
/// let text = "[image]\nwidth = 8\nheight = 8\n[camera]\nkind = \"perspective\"\n\
///             eye = [0.0, 0.0, 3.0]\nlookat = [0.0, 0.0, 0.0]\n\
///             [[object]]\nkind = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\n";
/// let loaded = scene_from_text(Path::new("memory.toml"), text)?;
/// assert_eq!((loaded.scene.width(), loaded.scene.objects().len()), (8, 1));
/// # Ok::<(), volray::Error>(())
/// ```
pub fn scene_from_text(path: &Path, text: &str) -> Result<LoadedScene> {
    scene_from_text_with(path, text, &SceneInputs::new())
}

/// [`scene_from_text`] with volumes in memory: a `data` key naming one of `inputs` takes it
/// from there instead of reading a file (see [`SceneInputs`]).
pub fn scene_from_text_with(path: &Path, text: &str, inputs: &SceneInputs) -> Result<LoadedScene> {
    let file = parse_scene(path, text)?;
    Builder {
        path,
        dir: path.parent().unwrap_or(Path::new("")),
        inputs,
        options: &BuildOptions::default(),
    }
    .build(file)
}

/// Gives `scene`, built from a variant of `text`, the image size, camera and lights that `text`
/// (as if read from `path`) builds, building nothing else: for a front end that moves the
/// camera of a scene it built once (a headlight follows the eye, so the lights are rebuilt
/// too). The rest of `text` must build what `scene` holds; only its light count is checked.
///
/// ```
/// use std::path::Path;
/// use volray::io::scene_build::apply_view;
/// use volray::io::scene_from_text;
///
/// let scene = |eye: &str| format!("[image]\nwidth = 8\nheight = 4\n[camera]\nkind = \"perspective\"\n\
///     eye = {eye}\nlookat = [0.0, 0.0, 0.0]\n[[light]]\nkind = \"headlight\"\n");
/// let path = Path::new("view.toml");
/// let mut moved = scene_from_text(path, &scene("[0.0, 0.0, 3.0]"))?.scene;
/// apply_view(&mut moved, path, &scene("[3.0, 0.0, 0.0]"))?;
/// let built = scene_from_text(path, &scene("[3.0, 0.0, 0.0]"))?.scene;
/// assert_eq!(format!("{:?}", moved.camera()), format!("{:?}", built.camera()));
/// assert_eq!(moved.lights(), built.lights());
/// # Ok::<(), volray::Error>(())
/// ```
pub fn apply_view(scene: &mut Scene, path: &Path, text: &str) -> Result<()> {
    let file = parse_scene(path, text)?;
    let builder = Builder {
        path,
        dir: path.parent().unwrap_or(Path::new("")),
        inputs: &SceneInputs::new(),
        options: &BuildOptions::default(),
    };
    let image = &file.image;
    if image.width == 0 || image.height == 0 {
        return Err(builder.err("image.width", "width and height must be at least 1"));
    }
    super::memory::check_image_size(image.width, image.height)
        .map_err(|e| builder.err("image.width", e.to_string()))?;
    let camera = builder.camera(&file.camera, image.width as f32 / image.height as f32)?;
    let lights: Vec<Light> = file
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| builder.light(i, l, camera.eye()))
        .collect::<Result<_>>()?;
    if lights.len() != scene.lights().len() {
        return Err(builder.err(
            "light",
            format!(
                "{} lights where the built scene has {}",
                lights.len(),
                scene.lights().len()
            ),
        ));
    }
    scene.set_size(image.width, image.height)?;
    scene.set_camera(camera);
    scene.lights_mut().copy_from_slice(&lights);
    Ok(())
}

/// Parses scene TOML; `path` only names the source in errors.
pub fn parse_scene(path: &Path, text: &str) -> Result<SceneFile> {
    toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| {
            text[..s.start.min(text.len())].matches('\n').count() + 1
        });
        Error::Parse {
            path: path.into(),
            line,
            message: e.message().trim().to_string(),
        }
    })
}

/// The largest magnitude of a coordinate, radius or length in a scene file. Intersections
/// take products of up to three lengths in single precision; within +-1e9 they stay far inside
/// its range (3.4e38), where 1e19 overflows and a sphere of radius 1e20 would silently vanish.
pub const MAX_COORDINATE: f32 = 1e9;

struct Builder<'a> {
    path: &'a Path,
    dir: &'a Path,
    inputs: &'a SceneInputs,
    options: &'a BuildOptions,
}

impl Builder<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Scene {
            path: self.path.into(),
            key: key.into(),
            message: message.into(),
        }
    }

    fn resolve(&self, file: &str) -> PathBuf {
        self.dir.join(file)
    }

    fn build(&self, file: SceneFile) -> Result<LoadedScene> {
        let image = &file.image;
        if image.width == 0 || image.height == 0 {
            return Err(self.err("image.width", "width and height must be at least 1"));
        }
        super::memory::check_image_size(image.width, image.height)
            .map_err(|e| self.err("image.width", e.to_string()))?;
        let aspect = image.width as f32 / image.height as f32;
        let camera = self.camera(&file.camera, aspect)?;
        let lights = file
            .light
            .iter()
            .enumerate()
            .map(|(i, l)| self.light(i, l, camera.eye()))
            .collect::<Result<_>>()?;
        let materials = self.materials(&file.material)?;
        let mut objects = Vec::with_capacity(file.object.len());
        let mut mesh_warnings = Vec::new();
        let mut mesh_files = Vec::new();
        for (i, o) in file.object.iter().enumerate() {
            let (object, warnings) = self.object(i, o, &file.material)?;
            if let Some(f) = &o.file {
                mesh_files.push(self.resolve(f));
            }
            mesh_warnings.extend(warnings);
            objects.push(object);
        }
        if let Some(d) = file.max_depth
            && d > crate::scene::MAX_MIRROR_DEPTH
        {
            return Err(self.err(
                "max_depth",
                format!(
                    "{d} mirror bounces: at most {} are supported",
                    crate::scene::MAX_MIRROR_DEPTH
                ),
            ));
        }
        let started = Instant::now();
        let mut data_files = mesh_files;
        let mut volumes = Vec::new();
        let mut warnings = mesh_warnings;
        let mut value_ranges = Vec::with_capacity(file.volume.len());
        for (i, v) in file.volume.iter().enumerate() {
            if let Some(data) = &v.data
                && self.inputs.get(data).is_none()
            {
                data_files.push(self.resolve(data));
            }
            let (mut volume, read, range) = self.volume(i, v)?;
            value_ranges.push(range);
            self.isosurfaces(i, v, &mut volume, &file.material)?;
            warnings.extend(read);
            warnings.extend(invisible(i, &volume).or_else(|| non_finite(i, &volume)));
            volumes.push(volume);
        }
        let scene = Scene {
            camera,
            width: image.width,
            height: image.height,
            background: self.color("image.background", image.background, Rgb::ZERO)?,
            ambient: self.color("ambient", file.ambient, DEFAULT_AMBIENT)?,
            lights,
            materials,
            objects,
            volumes,
            max_depth: file.max_depth.unwrap_or(DEFAULT_MAX_DEPTH),
            environment: self.environment(file.environment.as_ref(), image.background)?,
            integrator: Integrator::RayCast,
            channels: Channels {
                alpha: image.alpha.unwrap_or(false),
                depth: image.depth.unwrap_or(false),
            },
            spp: 1,
            surfaces: SurfaceIndex::default(),
        };
        // A scene file's integrator follows its volumes: scattering volumes are path traced.
        let mut path = self.path_settings(file.path.as_ref())?;
        let image_spp = self.image_spp(image.spp)?;
        let mut scene = scene;
        if scene
            .volumes
            .iter()
            .any(|v| v.material().shading() == VolumeShading::Scatter)
        {
            // `[image] spp` counts the path tracer's samples too, said once.
            if let Some(spp) = image_spp {
                if file.path.as_ref().is_some_and(|p| p.spp.is_some()) {
                    return Err(self.err(
                        "image.spp",
                        "a path-traced scene takes its samples per pixel once:                          `[image] spp` or `[path] spp`, not both",
                    ));
                }
                path.spp = spp;
            }
            scene.integrator = Integrator::PathTrace(path);
        } else {
            scene.spp = image_spp.unwrap_or(1);
        }
        scene
            .validate()
            .map_err(|e| self.err("volume", e.to_string()))?;
        scene.index_surfaces();
        Ok(LoadedScene {
            scene,
            srgb: image.srgb.unwrap_or(true),
            data_load_time: started.elapsed(),
            data_files,
            warnings,
            value_ranges,
        })
    }

    /// `[image] spp`, checked: 1 to [`MAX_SPP`].
    fn image_spp(&self, spp: Option<i64>) -> Result<Option<u32>> {
        match spp {
            None => Ok(None),
            Some(n) if (1..=i64::from(MAX_SPP)).contains(&n) => Ok(Some(n as u32)),
            Some(n) => Err(self.err(
                "image.spp",
                format!("samples per pixel must be 1 to {MAX_SPP}, got {n}"),
            )),
        }
    }

    fn vec3(&self, key: &str, v: Vec3Desc) -> Result<Vec3> {
        let v = Vec3::from_array(v);
        if !v.is_finite() {
            return Err(self.err(key, "values must be finite numbers"));
        }
        if v.abs().max_element() > MAX_COORDINATE {
            return Err(self.err(
                key,
                format!(
                    "{v} lies beyond +-{MAX_COORDINATE:e}, the range of volray's single-precision geometry"
                ),
            ));
        }
        Ok(v)
    }

    /// A positive length (a radius, a camera height) within the range of the geometry.
    fn length(&self, key: &str, v: Option<f32>, default: f32) -> Result<f32> {
        let x = self.positive(key, v, default)?;
        if x > MAX_COORDINATE {
            return Err(self.err(
                key,
                format!(
                    "{x:e} is beyond {MAX_COORDINATE:e}, the range of volray's single-precision geometry"
                ),
            ));
        }
        Ok(x)
    }

    fn required(&self, key: &str, v: Option<Vec3Desc>) -> Result<Vec3> {
        self.vec3(key, v.ok_or_else(|| self.err(key, "is required here"))?)
    }

    fn direction(&self, key: &str, v: Option<Vec3Desc>) -> Result<Vec3> {
        self.required(key, v)?
            .try_normalize()
            .ok_or_else(|| self.err(key, "must not be the zero vector"))
    }

    fn color(&self, key: &str, v: Option<Vec3Desc>, default: Rgb) -> Result<Rgb> {
        let c = v.map(Vec3::from_array).unwrap_or(default);
        if !c.is_finite() {
            return Err(self.err(key, "values must be finite numbers"));
        }
        if c.min_element() < 0.0 {
            Err(self.err(key, "colour channels must not be negative"))
        } else {
            Ok(c)
        }
    }

    fn positive(&self, key: &str, v: Option<f32>, default: f32) -> Result<f32> {
        let x = v.unwrap_or(default);
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be a positive number, got {x}")))
        }
    }

    fn non_negative(&self, key: &str, v: Option<f32>, default: f32) -> Result<f32> {
        let x = v.unwrap_or(default);
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(key, format!("must be a number >= 0, got {x}")))
        }
    }

    /// Errors when a key that does not apply to this kind is present.
    /// `iso` and `iso_material` of volume `i` (in `mode = "isosurface"` only): each iso-value
    /// inside the data's range, each material a name of `materials` (the default grey one
    /// when not given).
    fn isosurfaces(
        &self,
        i: usize,
        v: &VolumeDesc,
        volume: &mut crate::volume::Volume,
        materials: &[MaterialDesc],
    ) -> Result<()> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let iso_mode = volume.material().mode() == crate::volume::VolumeMode::Isosurface;
        let what = "a volume whose mode is not \"isosurface\"";
        self.unused(&key("iso"), v.iso.is_some() && !iso_mode, what)?;
        self.unused(
            &key("iso_material"),
            v.iso_material.is_some() && !iso_mode,
            what,
        )?;
        self.unused(
            &key("iso_opacity"),
            v.iso_opacity.is_some() && !iso_mode,
            what,
        )?;
        self.unused(
            &key("iso_normal"),
            v.iso_normal.is_some() && !iso_mode,
            what,
        )?;
        if !iso_mode {
            return Ok(());
        }
        if let Some(name) = &v.iso_normal {
            use crate::volume::IsoNormal;
            let normal = IsoNormal::parse(name).ok_or_else(|| {
                let names: Vec<&str> = IsoNormal::NAMES.iter().map(|(n, _)| *n).collect();
                self.err(
                    key("iso_normal"),
                    format!("unknown normal `{name}` (use {})", names.join(", ")),
                )
            })?;
            volume.material_mut().set_iso_normal(normal);
        }
        let values = v.iso.as_deref().unwrap_or(&[]);
        if values.is_empty() {
            return Err(self.err(
                key("iso"),
                "an isosurface volume needs at least one iso-value",
            ));
        }
        // A brick holds part of the values only: its range says nothing of the whole volume's,
        // which the ranks check together ([`check_iso_values`]).
        let range = match self.options.brick {
            None => DataRange::Known(volume.data().value_range()),
            Some(_) => DataRange::Unknown,
        };
        if let Some((k, message)) = iso_value_error(i, values, range) {
            return Err(self.err(k, message));
        }
        let names = v.iso_material.as_deref().unwrap_or(&[]);
        if !names.is_empty() && names.len() != values.len() {
            return Err(self.err(
                key("iso_material"),
                format!("{} materials for {} iso-values", names.len(), values.len()),
            ));
        }
        let opacities = v.iso_opacity.as_deref().unwrap_or(&[]);
        if v.iso_opacity.is_some() && opacities.len() != values.len() {
            return Err(self.err(
                key("iso_opacity"),
                format!(
                    "{} opacities for {} iso-values",
                    opacities.len(),
                    values.len()
                ),
            ));
        }
        let mut surfaces = Vec::with_capacity(values.len());
        for (k, &value) in values.iter().enumerate() {
            let material = self.material_index(
                &format!("volume[{i}].iso_material[{k}]"),
                names.get(k),
                materials,
            )?;
            let opacity = opacities.get(k).copied().unwrap_or(1.0);
            if !(opacity > 0.0 && opacity <= 1.0) {
                return Err(self.err(
                    format!("volume[{i}].iso_opacity[{k}]"),
                    format!("must be in (0, 1], got {opacity}"),
                ));
            }
            surfaces.push(crate::volume::IsoSurface {
                value,
                material,
                opacity,
            });
        }
        volume
            .material_mut()
            .set_isosurfaces(surfaces)
            .map_err(|e| self.err(key("iso"), e.to_string()))
    }

    /// The scene's index of the material `name` (index 0 is the default material; named
    /// materials follow in file order), 0 without a name; an unknown name is an error at `key`.
    fn material_index(
        &self,
        key: &str,
        name: Option<&String>,
        materials: &[MaterialDesc],
    ) -> Result<usize> {
        let Some(name) = name else { return Ok(0) };
        let found = materials.iter().position(|m| &m.name == name);
        found
            .map(|m| 1 + m)
            .ok_or_else(|| self.err(key, format!("no material named `{name}`")))
    }

    fn unused(&self, key: &str, present: bool, what: &str) -> Result<()> {
        if present {
            Err(self.err(key, format!("does not apply to {what}")))
        } else {
            Ok(())
        }
    }

    fn camera(&self, c: &CameraDesc, aspect: f32) -> Result<Camera> {
        let eye = self.vec3("camera.eye", c.eye)?;
        let lookat = self.vec3("camera.lookat", c.lookat)?;
        let up = self.vec3("camera.up", c.up.unwrap_or([0.0, 1.0, 0.0]))?;
        let camera = match c.kind {
            CameraKind::Perspective => {
                self.unused(
                    "camera.height",
                    c.height.is_some(),
                    "a perspective camera (use fov)",
                )?;
                let fov = c.fov.unwrap_or(DEFAULT_FOV);
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(self.err(
                        "camera.fov",
                        format!("must be between 0 and 180 degrees, got {fov}"),
                    ));
                }
                Camera::perspective(eye, lookat, up, fov, aspect)
            }
            CameraKind::Orthographic => {
                self.unused(
                    "camera.fov",
                    c.fov.is_some(),
                    "an orthographic camera (use height)",
                )?;
                let height = self.length(
                    "camera.height",
                    Some(c.height.ok_or_else(|| {
                        self.err("camera.height", "is required for an orthographic camera")
                    })?),
                    1.0,
                )?;
                Camera::orthographic(eye, lookat, up, height, aspect)
            }
        };
        camera.ok_or_else(|| {
            let view = lookat - eye;
            let message = if view == Vec3::ZERO {
                "eye and lookat must differ"
            } else if view.normalize().cross(up.normalize()).length() < 1e-6 {
                "up must not be parallel to the view direction (lookat - eye)"
            } else {
                "eye, lookat and up do not make a camera frame in single precision"
            };
            self.err("camera", message)
        })
    }

    fn light(&self, i: usize, l: &LightDesc, eye: Vec3) -> Result<Light> {
        let key = |k: &str| format!("light[{i}].{k}");
        let color = self.color(&key("color"), l.color, Rgb::ONE)?;
        Ok(match l.kind {
            LightKind::Point => {
                self.unused(&key("direction"), l.direction.is_some(), "a point light")?;
                Light::Point {
                    position: self.required(&key("position"), l.position)?,
                    color,
                }
            }
            LightKind::Directional => {
                self.unused(
                    &key("position"),
                    l.position.is_some(),
                    "a directional light",
                )?;
                Light::Directional {
                    direction: self.direction(&key("direction"), l.direction)?,
                    color,
                }
            }
            LightKind::Headlight => {
                self.unused(
                    &key("position"),
                    l.position.is_some(),
                    "a headlight (it sits at the eye)",
                )?;
                self.unused(&key("direction"), l.direction.is_some(), "a headlight")?;
                Light::Point {
                    position: eye,
                    color,
                }
            }
        })
    }

    fn materials(&self, descs: &[MaterialDesc]) -> Result<Vec<Material>> {
        let mut out = vec![Material::lambert(Rgb::splat(0.8))];
        for (i, m) in descs.iter().enumerate() {
            let key = |k: &str| format!("material[{i}].{k}");
            if descs[..i].iter().any(|o| o.name == m.name) {
                return Err(self.err(
                    key("name"),
                    format!("material `{}` is defined twice", m.name),
                ));
            }
            let model = match m.kind {
                MaterialKind::Lambert => {
                    self.unused(&key("specular"), m.specular.is_some(), "a lambert material")?;
                    self.unused(
                        &key("shininess"),
                        m.shininess.is_some(),
                        "a lambert material",
                    )?;
                    SurfaceModel::Lambert
                }
                MaterialKind::Phong => SurfaceModel::Phong {
                    specular: self.color(&key("specular"), m.specular, Rgb::splat(0.5))?,
                    shininess: self.positive(&key("shininess"), m.shininess, 32.0)?,
                },
            };
            let reflect = self.non_negative(&key("reflect"), m.reflect, 0.0)?;
            if reflect > 1.0 {
                return Err(self.err(key("reflect"), format!("must be in [0, 1], got {reflect}")));
            }
            out.push(Material {
                diffuse: self.color(&key("diffuse"), m.diffuse, Rgb::splat(0.8))?,
                model,
                reflect,
            });
        }
        Ok(out)
    }

    /// Object `i`, and what its mesh file's reader left out.
    fn object(
        &self,
        i: usize,
        o: &ObjectDesc,
        materials: &[MaterialDesc],
    ) -> Result<(Object, Vec<String>)> {
        let key = |k: &str| format!("object[{i}].{k}");
        let material = self.material_index(&key("material"), o.material.as_ref(), materials)?;
        let allowed: &[&str] = match o.kind {
            ObjectKind::Sphere => &["center", "radius"],
            ObjectKind::Plane => &["point", "normal"],
            ObjectKind::Box => &["min", "max"],
            ObjectKind::Triangle => &["a", "b", "c"],
            ObjectKind::Mesh => &["file", "coordinates", "transform"],
        };
        let present = [
            ("center", o.center.is_some()),
            ("radius", o.radius.is_some()),
            ("point", o.point.is_some()),
            ("normal", o.normal.is_some()),
            ("min", o.min.is_some()),
            ("max", o.max.is_some()),
            ("a", o.a.is_some()),
            ("b", o.b.is_some()),
            ("c", o.c.is_some()),
            ("file", o.file.is_some()),
            ("coordinates", o.coordinates.is_some()),
            ("transform", o.transform.is_some()),
        ];
        for (name, is_present) in present {
            self.unused(
                &key(name),
                is_present && !allowed.contains(&name),
                &format!("a {:?}", o.kind).to_lowercase(),
            )?;
        }
        let mut warnings = Vec::new();
        let shape = match o.kind {
            ObjectKind::Sphere => Shape::Sphere {
                center: self.required(&key("center"), o.center)?,
                radius: self.length(
                    &key("radius"),
                    Some(
                        o.radius
                            .ok_or_else(|| self.err(key("radius"), "is required here"))?,
                    ),
                    1.0,
                )?,
            },
            ObjectKind::Plane => Shape::Plane {
                point: self.required(&key("point"), o.point)?,
                normal: self.direction(&key("normal"), o.normal)?,
            },
            ObjectKind::Box => {
                let (min, max) = (
                    self.required(&key("min"), o.min)?,
                    self.required(&key("max"), o.max)?,
                );
                if !min.cmplt(max).all() {
                    return Err(self.err(key("max"), "must be larger than min on every axis"));
                }
                Shape::Box(Aabb::new(min, max))
            }
            ObjectKind::Triangle => {
                let (a, b, c) = (
                    self.required(&key("a"), o.a)?,
                    self.required(&key("b"), o.b)?,
                    self.required(&key("c"), o.c)?,
                );
                if (b - a).cross(c - a).length_squared() == 0.0 {
                    return Err(self.err(
                        key("c"),
                        "the triangle is degenerate (its corners are collinear)",
                    ));
                }
                Shape::Triangle { a, b, c }
            }
            ObjectKind::Mesh => {
                let (mesh, read) = self.mesh(i, o)?;
                warnings = read;
                Shape::Mesh(std::sync::Arc::new(mesh))
            }
        };
        Ok((Object { shape, material }, warnings))
    }

    /// The mesh of object `i`: its `file` read and moved by its `transform`.
    #[cfg(feature = "formats")]
    fn mesh(
        &self,
        i: usize,
        o: &ObjectDesc,
    ) -> Result<(crate::geometry::TriangleMesh, Vec<String>)> {
        let owner = format!("object[{i}]");
        let file = o
            .file
            .as_deref()
            .ok_or_else(|| self.err(format!("{owner}.file"), "is required for a mesh"))?;
        let loaded = super::mesh::read_mesh(&self.resolve(file))?;
        // The file's frame into RAS+ first, then the transform.
        let frame = match o.coordinates.unwrap_or(CoordinatesDesc::Ras) {
            CoordinatesDesc::Ras => glam::Affine3A::IDENTITY,
            CoordinatesDesc::Lps => glam::Affine3A::from_scale(glam::Vec3::new(-1.0, -1.0, 1.0)),
        };
        let moved = match &o.transform {
            None => glam::Affine3A::IDENTITY,
            Some(t) => {
                let t = self.transform(&owner, t)?;
                glam::Affine3A::from_mat3_translation(
                    t.rotate * glam::Mat3::from_diagonal(t.scale),
                    t.translate,
                )
            }
        };
        let m = moved * frame;
        if m == glam::Affine3A::IDENTITY {
            return Ok((loaded.mesh, loaded.warnings));
        }
        let mesh = loaded
            .mesh
            .transformed(m)
            .map_err(|e| self.err(format!("{owner}.transform"), e.to_string()))?;
        Ok((mesh, loaded.warnings))
    }

    /// Without the `formats` feature no mesh file is read.
    #[cfg(not(feature = "formats"))]
    fn mesh(
        &self,
        i: usize,
        _: &ObjectDesc,
    ) -> Result<(crate::geometry::TriangleMesh, Vec<String>)> {
        Err(self.err(
            format!("object[{i}].kind"),
            "this build of volray reads no mesh files (the `formats` feature is off)",
        ))
    }
}
