//! The scene file as written: TOML parsed into these types with serde, unknown keys refused.
//! Validation and defaults happen in [`scene_build`](super::scene_build); the keys are
//! documented one by one in `docs/scene-format.md`.
#![allow(missing_docs)] // Each field is documented in docs/scene-format.md, key by key.

use crate::io::raw::Endian;
use crate::volume::VoxelType;
use serde::Deserialize;

/// `[f32; 3]` as written in the file.
pub type Vec3Desc = [f32; 3];

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub ambient: Option<Vec3Desc>,
    pub max_depth: Option<u32>,
    pub image: ImageDesc,
    pub camera: CameraDesc,
    #[serde(default)]
    pub light: Vec<LightDesc>,
    #[serde(default)]
    pub material: Vec<MaterialDesc>,
    #[serde(default)]
    pub object: Vec<ObjectDesc>,
    #[serde(default)]
    pub volume: Vec<VolumeDesc>,
    pub environment: Option<EnvironmentDesc>,
    pub path: Option<PathDesc>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum EnvironmentKind {
    Constant,
    Sky,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    pub kind: EnvironmentKind,
    pub color: Option<Vec3Desc>,
    pub zenith: Option<Vec3Desc>,
    pub horizon: Option<Vec3Desc>,
    pub ground: Option<Vec3Desc>,
    pub up: Option<Vec3Desc>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum MajorantDesc {
    Auto,
    Local,
    Global,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathDesc {
    pub spp: Option<u32>,
    pub max_depth: Option<u32>,
    pub seed: Option<u64>,
    pub majorant: Option<MajorantDesc>,
}

/// `albedo = 0.8` or `albedo = "color"`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum AlbedoDesc {
    Value(f32),
    Name(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub background: Option<Vec3Desc>,
    pub srgb: Option<bool>,
    pub alpha: Option<bool>,
    pub depth: Option<bool>,
    pub spp: Option<i64>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CameraKind {
    Perspective,
    Orthographic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub kind: CameraKind,
    pub eye: Vec3Desc,
    pub lookat: Vec3Desc,
    pub up: Option<Vec3Desc>,
    pub fov: Option<f32>,
    pub height: Option<f32>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Point,
    Directional,
    Headlight,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    pub kind: LightKind,
    pub position: Option<Vec3Desc>,
    pub direction: Option<Vec3Desc>,
    pub color: Option<Vec3Desc>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum MaterialKind {
    Lambert,
    Phong,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    pub name: String,
    pub kind: MaterialKind,
    pub diffuse: Option<Vec3Desc>,
    pub specular: Option<Vec3Desc>,
    pub shininess: Option<f32>,
    pub reflect: Option<f32>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ObjectKind {
    Sphere,
    Plane,
    Box,
    Triangle,
    Mesh,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    pub kind: ObjectKind,
    pub material: Option<String>,
    pub center: Option<Vec3Desc>,
    pub radius: Option<f32>,
    pub point: Option<Vec3Desc>,
    pub normal: Option<Vec3Desc>,
    pub min: Option<Vec3Desc>,
    pub max: Option<Vec3Desc>,
    pub a: Option<Vec3Desc>,
    pub b: Option<Vec3Desc>,
    pub c: Option<Vec3Desc>,
    pub file: Option<String>,
    pub coordinates: Option<CoordinatesDesc>,
    pub transform: Option<TransformDesc>,
}

/// `coordinates = "ras"` (as the file says: volray's world frame) or `"lps"` (x and y negated
/// into RAS+, as 3D Slicer exports segmentations by default and as DICOM positions are).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CoordinatesDesc {
    Ras,
    Lps,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingDesc {
    Emission,
    Lambert,
    Phong,
    PhongShadowed,
    Scatter,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShadowsDesc {
    Exact,
    Grid,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VolumeDesc {
    pub data: Option<String>,
    pub array: Option<String>,
    pub series: Option<String>,
    pub density: Option<String>,
    pub resolution: Option<[usize; 3]>,
    pub seed: Option<u64>,
    pub dims: Option<[usize; 3]>,
    #[serde(rename = "type")]
    pub voxel_type: Option<VoxelType>,
    pub endian: Option<Endian>,
    pub offset: Option<u64>,
    pub spacing: Option<Vec3Desc>,
    pub flip: Option<[bool; 3]>,
    pub min: Option<Vec3Desc>,
    pub max: Option<Vec3Desc>,
    pub center: Option<Vec3Desc>,
    pub size: Option<f32>,
    pub scale: Option<f32>,
    pub colormap: ColormapDesc,
    pub opacity: Option<Vec<[f32; 2]>>,
    pub range: Option<[f32; 2]>,
    pub density_scale: Option<f32>,
    pub cell_step: Option<f32>,
    pub world_step: Option<f32>,
    pub shading: Option<ShadingDesc>,
    pub mode: Option<String>,
    pub iso: Option<Vec<f32>>,
    pub iso_material: Option<Vec<String>>,
    pub iso_opacity: Option<Vec<f32>>,
    pub iso_normal: Option<String>,
    pub termination: Option<f32>,
    pub ambient: Option<f32>,
    pub diffuse: Option<f32>,
    pub specular: Option<f32>,
    pub shininess: Option<f32>,
    pub clip: Option<Vec<[f32; 4]>>,
    pub crop: Option<CropDesc>,
    pub jitter: Option<bool>,
    pub preintegrated: Option<bool>,
    pub filter: Option<String>,
    pub gradient_opacity: Option<Vec<[f32; 2]>>,
    pub cap: Option<bool>,
    pub clip_sphere: Option<[f32; 4]>,
    pub absorption: Option<Vec3Desc>,
    pub shadows: Option<ShadowsDesc>,
    pub shadow_grid: Option<[usize; 3]>,
    pub albedo: Option<AlbedoDesc>,
    pub g: Option<f32>,
    pub emission: Option<f32>,
    pub placement: Option<PlacementDesc>,
    pub transform: Option<TransformDesc>,
}

/// `colormap = "grey"` (a preset, `paraview:NAME`, `slicer:NAME` or a colormap file) or
/// `colormap = [[value, r, g, b, attenuation], ...]`, the control points written inline.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum ColormapDesc {
    Name(String),
    Points(Vec<[f32; 5]>),
}

/// `crop = { min = [..], max = [..], regions = ".." }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CropDesc {
    pub min: Vec3Desc,
    pub max: Vec3Desc,
    pub regions: Option<String>,
}

/// `placement = "fit"` (the box keys) or `"file"` (where the file's header puts the lattice).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PlacementDesc {
    Fit,
    File,
}

/// `transform = { translate = [..], rotate = { axis = [..], degrees = .. }, scale = .. }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    pub translate: Option<Vec3Desc>,
    pub rotate: Option<RotateDesc>,
    pub scale: Option<ScaleDesc>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateDesc {
    pub axis: Vec3Desc,
    pub degrees: f32,
}

/// `scale = 2.0` or `scale = [1.0, 2.0, 1.0]`.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum ScaleDesc {
    Uniform(f32),
    PerAxis(Vec3Desc),
}
