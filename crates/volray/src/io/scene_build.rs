//! Scene file -> runtime [`Scene`]: parse (serde, located by line), then build with typed
//! values, defaults and checks; every error names the file and the key (`volume[0].dims`).

use super::colormap::read_colormap;
use super::raw::Endian;
use super::scene_file::*;
use super::volume_file::{RawLayout, load_volume};
use crate::camera::Camera;
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::geometry::Shape;
use crate::light::Light;
use crate::material::{Material, SurfaceModel};
use crate::math::{Aabb, Vec3};
use crate::scene::{Object, Scene};
use crate::volume::{
    ClipPlane, Lattice, PhongParams, StepSize, TransferFunction, Volume, VolumeShading, VoxelType,
    preset,
};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Default marching step: half a cell (two samples per voxel along a ray, the Nyquist rate).
pub const DEFAULT_CELL_STEP: f32 = 0.5;
/// Default vertical field of view in degrees.
pub const DEFAULT_FOV: f32 = 40.0;
/// Default number of mirror bounces.
pub const DEFAULT_MAX_DEPTH: u32 = 5;

/// A scene read from a file, with what the file says about output and how long loading took.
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
}

/// Reads and builds the scene file at `path`.
pub fn load_scene(path: &Path) -> Result<LoadedScene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file = parse_scene(path, &text)?;
    Builder {
        path,
        dir: path.parent().unwrap_or(Path::new("")),
    }
    .build(file)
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

struct Builder<'a> {
    path: &'a Path,
    dir: &'a Path,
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
        let objects = file
            .object
            .iter()
            .enumerate()
            .map(|(i, o)| self.object(i, o, &file.material))
            .collect::<Result<_>>()?;
        let started = Instant::now();
        let mut data_files = Vec::new();
        let mut volumes = Vec::new();
        for (i, v) in file.volume.iter().enumerate() {
            data_files.push(self.resolve(&v.data));
            volumes.push(self.volume(i, v)?);
        }
        let scene = Scene {
            camera,
            width: image.width,
            height: image.height,
            background: self.color("image.background", image.background, Rgb::ZERO)?,
            ambient: self.color("ambient", file.ambient, Rgb::splat(0.1))?,
            lights,
            materials,
            objects,
            volumes,
            max_depth: file.max_depth.unwrap_or(DEFAULT_MAX_DEPTH),
        };
        scene
            .validate()
            .map_err(|e| self.err("volume", e.to_string()))?;
        Ok(LoadedScene {
            scene,
            srgb: image.srgb.unwrap_or(true),
            data_load_time: started.elapsed(),
            data_files,
        })
    }

    fn vec3(&self, key: &str, v: Vec3Desc) -> Result<Vec3> {
        let v = Vec3::from_array(v);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(key, "values must be finite numbers"))
        }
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
        let c = v.map(|c| self.vec3(key, c)).transpose()?.unwrap_or(default);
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
                let height = self.positive(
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
            self.err(
                "camera",
                "eye and lookat must differ and up must not be parallel to the view direction",
            )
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

    fn object(&self, i: usize, o: &ObjectDesc, materials: &[MaterialDesc]) -> Result<Object> {
        let key = |k: &str| format!("object[{i}].{k}");
        // Index 0 is the default material; named materials follow in file order.
        let material = match &o.material {
            None => 0,
            Some(name) => {
                1 + materials
                    .iter()
                    .position(|m| &m.name == name)
                    .ok_or_else(|| {
                        self.err(key("material"), format!("no material named `{name}`"))
                    })?
            }
        };
        let allowed: &[&str] = match o.kind {
            ObjectKind::Sphere => &["center", "radius"],
            ObjectKind::Plane => &["point", "normal"],
            ObjectKind::Box => &["min", "max"],
            ObjectKind::Triangle => &["a", "b", "c"],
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
        ];
        for (name, is_present) in present {
            self.unused(
                &key(name),
                is_present && !allowed.contains(&name),
                &format!("a {:?}", o.kind).to_lowercase(),
            )?;
        }
        let shape = match o.kind {
            ObjectKind::Sphere => Shape::Sphere {
                center: self.required(&key("center"), o.center)?,
                radius: self.positive(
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
        };
        Ok(Object { shape, material })
    }

    fn volume(&self, i: usize, v: &VolumeDesc) -> Result<Volume> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let data_path = self.resolve(&v.data);
        let layout = self.raw_layout(i, v)?;
        let mut loaded = load_volume(&data_path, layout)?;
        for (axis, _) in v
            .flip
            .unwrap_or_default()
            .iter()
            .enumerate()
            .filter(|(_, f)| **f)
        {
            loaded.data.flip(axis);
        }
        let dims = loaded.data.dims();
        if dims.iter().any(|&n| n < 2) {
            return Err(self.err(
                key("dims"),
                format!(
                    "{}x{}x{}: every axis needs at least 2 voxels",
                    dims[0], dims[1], dims[2]
                ),
            ));
        }
        let spacing = match v.spacing {
            Some(s) => {
                let s = self.vec3(&key("spacing"), s)?;
                if s.min_element() <= 0.0 {
                    return Err(self.err(key("spacing"), "must be positive on every axis"));
                }
                s
            }
            None => loaded.spacing.unwrap_or(Vec3::ONE),
        };
        let bounds = self.placement(i, v, dims, spacing)?;
        let lattice = Lattice::new(bounds, dims)
            .ok_or_else(|| self.err(key("max"), "the volume box is flat"))?;
        let range = loaded.data.value_range().unwrap_or((0.0, 1.0));
        let transfer = self.transfer(i, &v.colormap, range)?;
        if v.cell_step.is_some() && v.world_step.is_some() {
            return Err(self.err(key("world_step"), "give cell_step or world_step, not both"));
        }
        let step = match v.world_step {
            Some(w) => StepSize::World(self.positive(&key("world_step"), Some(w), 1.0)?),
            None => {
                StepSize::Cells(self.positive(&key("cell_step"), v.cell_step, DEFAULT_CELL_STEP)?)
            }
        };
        let density_scale = self.non_negative(&key("density_scale"), v.density_scale, 1.0)?;
        let mut volume = Volume::new(lattice, loaded.data, transfer, step, density_scale);
        volume.shading = match v.shading.unwrap_or(ShadingDesc::Phong) {
            ShadingDesc::Emission => VolumeShading::Emission,
            ShadingDesc::Lambert => VolumeShading::Lambert,
            ShadingDesc::Phong => VolumeShading::Phong,
        };
        let d = PhongParams::default();
        volume.phong = PhongParams {
            ambient: self.non_negative(&key("ambient"), v.ambient, d.ambient)?,
            diffuse: self.non_negative(&key("diffuse"), v.diffuse, d.diffuse)?,
            specular: self.non_negative(&key("specular"), v.specular, d.specular)?,
            shininess: self.positive(&key("shininess"), v.shininess, d.shininess)?,
        };
        let termination = self.positive(&key("termination"), v.termination, 0.999)?;
        if termination > 1.0 {
            return Err(self.err(
                key("termination"),
                format!("must be in (0, 1], got {termination}"),
            ));
        }
        volume.termination = termination;
        volume.clip = v
            .clip
            .iter()
            .flatten()
            .enumerate()
            .map(|(j, c)| self.clip_plane(&format!("volume[{i}].clip[{j}]"), *c))
            .collect::<Result<_>>()?;
        Ok(volume)
    }

    fn raw_layout(&self, i: usize, v: &VolumeDesc) -> Result<Option<RawLayout>> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let given =
            v.dims.is_some() || v.voxel_type.is_some() || v.endian.is_some() || v.offset.is_some();
        if !given {
            return Ok(None);
        }
        let dims = v
            .dims
            .ok_or_else(|| self.err(key("dims"), "a raw file needs dims = [nx, ny, nz]"))?;
        let voxel_type = v.voxel_type.ok_or_else(|| {
            self.err(
                key("type"),
                "a raw file needs type (u8, i8, u16, i16, u32, i32, f32, f64)",
            )
        })?;
        let voxel_type = match voxel_type {
            VoxelTypeDesc::U8 => VoxelType::U8,
            VoxelTypeDesc::I8 => VoxelType::I8,
            VoxelTypeDesc::U16 => VoxelType::U16,
            VoxelTypeDesc::I16 => VoxelType::I16,
            VoxelTypeDesc::U32 => VoxelType::U32,
            VoxelTypeDesc::I32 => VoxelType::I32,
            VoxelTypeDesc::F32 => VoxelType::F32,
            VoxelTypeDesc::F64 => VoxelType::F64,
        };
        let endian = match v.endian.unwrap_or(EndianDesc::Little) {
            EndianDesc::Little => Endian::Little,
            EndianDesc::Big => Endian::Big,
        };
        Ok(Some(RawLayout {
            dims,
            voxel_type,
            endian,
            offset: v.offset.unwrap_or(0),
        }))
    }

    /// The world box: `min`/`max` as given, or centred on `center` with the physical aspect
    /// `(dims - 1) * spacing`, scaled so the longest side is `size` (default 1) or by `scale`.
    fn placement(&self, i: usize, v: &VolumeDesc, dims: [usize; 3], spacing: Vec3) -> Result<Aabb> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let centred = v.center.is_some() || v.size.is_some() || v.scale.is_some();
        match (v.min, v.max) {
            (Some(min), Some(max)) => {
                self.unused(&key("center"), centred, "a volume placed by min and max")?;
                let (min, max) = (self.vec3(&key("min"), min)?, self.vec3(&key("max"), max)?);
                if !min.cmplt(max).all() {
                    return Err(self.err(key("max"), "must be larger than min on every axis"));
                }
                Ok(Aabb::new(min, max))
            }
            (Some(_), None) => Err(self.err(key("max"), "min needs max")),
            (None, Some(_)) => Err(self.err(key("min"), "max needs min")),
            (None, None) => {
                if v.size.is_some() && v.scale.is_some() {
                    return Err(self.err(key("scale"), "give size or scale, not both"));
                }
                let center = self.vec3(&key("center"), v.center.unwrap_or([0.0; 3]))?;
                let physical = Vec3::new(
                    dims[0] as f32 - 1.0,
                    dims[1] as f32 - 1.0,
                    dims[2] as f32 - 1.0,
                ) * spacing;
                let extent = match v.scale {
                    Some(s) => physical * self.positive(&key("scale"), Some(s), 1.0)?,
                    None => {
                        physical
                            * (self.positive(&key("size"), v.size, 1.0)? / physical.max_element())
                    }
                };
                Ok(Aabb::new(center - 0.5 * extent, center + 0.5 * extent))
            }
        }
    }

    /// A preset name (no `/` or `.` in it) or a colormap file relative to the scene.
    fn transfer(&self, i: usize, colormap: &str, range: (f32, f32)) -> Result<TransferFunction> {
        if colormap.contains(['/', '.', '\\']) {
            return read_colormap(&self.resolve(colormap));
        }
        preset(colormap, range).ok_or_else(|| {
            self.err(
                format!("volume[{i}].colormap"),
                format!(
                    "`{colormap}` is neither a preset ({}) nor a file name",
                    crate::volume::PRESET_NAMES.join(", ")
                ),
            )
        })
    }

    fn clip_plane(&self, key: &str, c: [f32; 4]) -> Result<ClipPlane> {
        let normal = self.vec3(key, [c[0], c[1], c[2]])?;
        if normal == Vec3::ZERO || !c[3].is_finite() {
            return Err(self.err(key, "expected [nx, ny, nz, d] with a non-zero normal"));
        }
        Ok(ClipPlane { normal, d: c[3] })
    }
}
