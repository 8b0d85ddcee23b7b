//! Building `[[volume]]` tables: data, placement, transfer function, sampling and shading.

use super::ValueRange;
use super::fitted::FittedTransfer;
use super::{Builder, DEFAULT_CELL_STEP};
use crate::error::{Error, Result};
use crate::io::colormap::read_colormap;
use crate::io::memory::checked_volume_bytes;
use crate::io::presets::slicer::{SlicerPreset, shipped_presets};
use crate::io::raw::Endian;
use crate::io::scene_file::*;
use crate::io::volume_file::{LoadedVolume, RawLayout, ReadOptions, read_volume};
use crate::io::window::BrickOf;
use crate::math::{Aabb, Mat3, Vec3};
use crate::volume::{
    Albedo, ClipPlane, ClipSphere, ControlPoint, Crop, CropRegions, Filter, GradientOpacity,
    Lattice, PhongParams, SampleReach, ScatterParams, ShadowMethod, StepSize, TransferFunction,
    Transform, Volume, VolumeMaterial, VolumeMode, VolumeShading, VoxelData, VoxelType,
    ghost_layers_for, hypertexture::Hypertexture,
};

/// Default baking resolution of a procedural volume, per axis.
pub const DEFAULT_RESOLUTION: usize = 128;

/// The smallest voxel spacing accepted: boxes are fitted and cells divided in single
/// precision, where spacings near 1e-38 underflow.
const MIN_SPACING: f32 = 1e-30;

/// The keys that tell a file's reader what the file leaves open (a raw layout, a VTK array, a
/// DICOM series), and whether each is given: refused for volumes no reader reads.
fn reader_keys(v: &VolumeDesc) -> [(&'static str, bool); 6] {
    [
        ("dims", v.dims.is_some()),
        ("type", v.voxel_type.is_some()),
        ("endian", v.endian.is_some()),
        ("offset", v.offset.is_some()),
        ("array", v.array.is_some()),
        ("series", v.series.is_some()),
    ]
}

impl Builder<'_> {
    /// The volume of table `i`, with what its file's reader reported. A brick read from a
    /// file takes as many ghost layers as its samples reach ([`Volume::brick_ghost`]), which
    /// a world step or unequal cells make known only once the file gives its spacing: then the
    /// brick is read again with them.
    pub(super) fn volume(
        &self,
        i: usize,
        v: &VolumeDesc,
    ) -> Result<(Volume, Vec<String>, ValueRange)> {
        let built = self.volume_with_ghost(i, v, 0)?;
        if !built.0.ghost_falls_short() {
            return Ok(built);
        }
        let ghost = built.0.brick_ghost(0);
        // The first read's voxels go before the second's come.
        drop(built);
        self.volume_with_ghost(i, v, ghost)
    }

    /// [`Builder::volume`] with at least `least_ghost` ghost layers read around a brick.
    fn volume_with_ghost(
        &self,
        i: usize,
        v: &VolumeDesc,
        least_ghost: usize,
    ) -> Result<(Volume, Vec<String>, ValueRange)> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let mut warnings = Vec::new();
        // The spacing in the file's own units (millimetres for medical images), against which
        // the final lattice's cells give the scale at which presets per millimetre apply; and
        // where the data lies in the lattice when it is a brick's window of it.
        let (data, lattice, file_spacing, window_lo) = match (&v.data, &v.density) {
            (Some(file), None) => self.sampled_data(i, v, file, least_ghost, &mut warnings)?,
            (None, Some(expression)) => {
                let (data, lattice) = self.procedural_data(i, v, expression)?;
                let cells = lattice.cellsize();
                (data, lattice, cells, None)
            }
            (Some(_), Some(_)) => {
                return Err(self.err(
                    key("density"),
                    "give data (a file) or density (an expression), not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    key("data"),
                    "a volume needs data (a file) or density (an expression)",
                ));
            }
        };
        let lattice = match &v.transform {
            None => lattice,
            Some(t) => lattice
                .transformed(&self.transform(&format!("volume[{i}]"), t)?)
                .map_err(|e| self.err(key("transform"), e.to_string()))?,
        };
        let ratio = lattice.cellsize() / file_spacing;
        let world_per_file_unit = (ratio.x * ratio.y * ratio.z).cbrt();
        let values = data.value_range();
        let range = values.unwrap_or((0.0, 1.0));
        let name = match &v.colormap {
            ColormapDesc::Name(name) => name.as_str(),
            ColormapDesc::Points(_) => "",
        };
        let slicer = self.slicer_preset(i, name)?;
        let (transfer, fitted) = match &slicer {
            Some(p) => {
                if !p.gradient_opacity_is_one() {
                    warnings.push(format!(
                        "volume[{i}]: the gradient opacity of Slicer preset {} is not applied \
                         (volray classifies by value only)",
                        p.name
                    ));
                }
                let transfer = p
                    .transfer_function(world_per_file_unit)
                    .map_err(|e| self.err(key("colormap"), e.to_string()))?;
                (transfer, None)
            }
            None => match name.strip_prefix("paraview:") {
                Some(name) => {
                    let span = match v.range {
                        None => range,
                        Some([lo, hi]) if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
                        Some(_) => {
                            return Err(
                                self.err(key("range"), "expected [low, high] with low < high")
                            );
                        }
                    };
                    let map = self.paraview(i, name, v.opacity.as_deref())?;
                    let transfer = map
                        .over(span)
                        .map_err(|e| self.err(key("colormap"), e.to_string()))?;
                    (transfer, v.range.is_none().then_some(map))
                }
                None => {
                    let other = "a colormap other than paraview:";
                    self.unused(&key("opacity"), v.opacity.is_some(), other)?;
                    self.unused(&key("range"), v.range.is_some(), other)?;
                    self.transfer(i, &v.colormap, range)?
                }
            },
        };
        if slicer.is_some() {
            let preset = "a Slicer preset (it has its own opacity, in absolute values)";
            self.unused(&key("opacity"), v.opacity.is_some(), preset)?;
            self.unused(&key("range"), v.range.is_some(), preset)?;
        }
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
        let step_key = key(if v.world_step.is_some() {
            "world_step"
        } else {
            "cell_step"
        });
        // The brick in the lattice's own order (the data are already flipped upright).
        let brick = self.brick_of(v, least_ghost).map(|b| BrickOf {
            flip: [false; 3],
            ..b
        });
        let volume = match (brick, window_lo) {
            (Some(of), Some(lo)) => {
                let cells = of
                    .cells(lattice.dims())
                    .map_err(|e| self.err(key("data"), e.to_string()))?;
                Volume::brick_of(lattice, &cells, lo, data, transfer, step, density_scale)
            }
            _ => Volume::new(lattice, data, transfer, step, density_scale),
        }
        .map_err(|e| self.err(step_key, e.to_string()))?;
        let material = self.material(i, v, slicer.as_ref())?;
        let mut volume = volume.with_material(material);
        // A volume built whole (a procedural one) is cut to its brick here.
        if let (Some(of), None) = (brick, window_lo) {
            let cells = of
                .cells(volume.lattice().dims())
                .map_err(|e| self.err(key("data"), e.to_string()))?;
            volume = volume.brick(&cells, volume.brick_ghost(of.ghost))?;
        }
        // An isosurface's image does not depend on its colormap (its surfaces have their own
        // materials, its shadows block light by crossings): a brick's needs no whole range.
        let isosurface = volume.material().mode() == VolumeMode::Isosurface;
        let fitted = fitted.filter(|_| !isosurface);
        Ok((volume, warnings, ValueRange { values, fitted }))
    }

    /// How the volume is lit: `shading` and the keys of its model. Keys left out keep
    /// [`VolumeMaterial::new`]'s defaults, the same as for volumes built in code.
    /// A Slicer preset gives the shading and Phong coefficients the keys leave out.
    fn material(
        &self,
        i: usize,
        v: &VolumeDesc,
        slicer: Option<&SlicerPreset>,
    ) -> Result<VolumeMaterial> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let located = |k: &str| {
            let k = key(k);
            move |e: Error| self.err(k, e.to_string())
        };
        let shading = match v.shading {
            None if slicer.is_some_and(|p| !p.shade) => VolumeShading::Emission,
            None => VolumeShading::default(),
            Some(ShadingDesc::Emission) => VolumeShading::Emission,
            Some(ShadingDesc::Lambert) => VolumeShading::Lambert,
            Some(ShadingDesc::Phong) => VolumeShading::Phong,
            Some(ShadingDesc::PhongShadowed) => VolumeShading::PhongShadowed,
            Some(ShadingDesc::Scatter) => VolumeShading::Scatter,
        };
        let mut material = VolumeMaterial::new(shading);
        if let Some(name) = &v.mode {
            let mode = VolumeMode::parse(name).ok_or_else(|| {
                let names: Vec<&str> = VolumeMode::NAMES.iter().map(|(n, _)| *n).collect();
                self.err(
                    key("mode"),
                    format!("unknown mode `{name}` (use {})", names.join(", ")),
                )
            })?;
            if mode.is_projection() && shading == VolumeShading::Scatter {
                return Err(self.err(
                    key("mode"),
                    format!("a `{name}` projection is ray cast; it cannot scatter (shading = \"scatter\")"),
                ));
            }
            material.set_mode(mode);
        }
        material
            .set_scatter(self.scatter_params(i, v, shading)?)
            .map_err(located("g"))?;
        if let Some(a) = v.absorption {
            let a = self.vec3(&key("absorption"), a)?;
            material.set_absorption(a).map_err(located("absorption"))?;
        }
        if (v.shadows.is_some() || v.shadow_grid.is_some())
            && shading != VolumeShading::PhongShadowed
        {
            let k = if v.shadows.is_some() {
                "shadows"
            } else {
                "shadow_grid"
            };
            return Err(self.err(key(k), "only used with shading = \"phong-shadowed\""));
        }
        if let Some(method) = self.shadow_method(i, v)? {
            material
                .set_shadows(method)
                .map_err(located("shadow_grid"))?;
        }
        let d = match slicer {
            Some(p) => PhongParams {
                ambient: p.ambient,
                diffuse: p.diffuse,
                specular: p.specular,
                shininess: p.specular_power,
            },
            None => PhongParams::default(),
        };
        let phong = PhongParams {
            ambient: self.non_negative(&key("ambient"), v.ambient, d.ambient)?,
            diffuse: self.non_negative(&key("diffuse"), v.diffuse, d.diffuse)?,
            specular: self.non_negative(&key("specular"), v.specular, d.specular)?,
            shininess: self.positive(&key("shininess"), v.shininess, d.shininess)?,
        };
        material.set_phong(phong).map_err(located("shininess"))?;
        if let Some(t) = v.termination {
            material
                .set_termination(t)
                .map_err(located("termination"))?;
        }
        let clip = v
            .clip
            .iter()
            .flatten()
            .enumerate()
            .map(|(j, c)| self.clip_plane(&format!("volume[{i}].clip[{j}]"), *c))
            .collect::<Result<_>>()?;
        material.set_clip(clip);
        material.set_jitter(v.jitter.unwrap_or(false));
        if v.preintegrated == Some(true) {
            if material.mode() != VolumeMode::Composite || shading == VolumeShading::Scatter {
                return Err(self.err(
                    key("preintegrated"),
                    "pre-integration classifies the segments of a ray-cast `composite` volume; \
                     this volume is a projection, an isosurface or scattering",
                ));
            }
            material.set_preintegrated(true);
        }
        if let Some(points) = &v.gradient_opacity {
            let k = key("gradient_opacity");
            let composite = material.mode() == VolumeMode::Composite;
            if !composite || shading == VolumeShading::Scatter {
                return Err(self.err(
                    k,
                    "gradient opacity scales the samples of a ray-cast `composite` volume; \
                     this volume is a projection, an isosurface or scattering",
                ));
            }
            let curve = GradientOpacity::new(points.iter().map(|p| (p[0], p[1])).collect())
                .map_err(|e| self.err(&k, e.to_string()))?;
            material.set_gradient_opacity(Some(curve));
        }
        if let Some(name) = &v.filter {
            let filter = Filter::parse(name).ok_or_else(|| {
                let names: Vec<&str> = Filter::NAMES.iter().map(|(n, _)| *n).collect();
                self.err(
                    key("filter"),
                    format!("unknown filter `{name}` (use {})", names.join(", ")),
                )
            })?;
            material.set_filter(filter);
        }
        if let Some(c) = &v.crop {
            material.set_crop(Some(self.crop(&key("crop"), c)?));
        }
        if let Some(s) = v.clip_sphere {
            let k = key("clip_sphere");
            let center = self.vec3(&k, [s[0], s[1], s[2]])?;
            let sphere = ClipSphere::new(center, s[3]).map_err(|_| {
                self.err(
                    &k,
                    format!("expected [cx, cy, cz, r] with r > 0, got r = {}", s[3]),
                )
            })?;
            material.set_clip_sphere(Some(sphere));
        }
        if v.cap == Some(true) {
            let k = key("cap");
            if material.mode() != VolumeMode::Composite || shading == VolumeShading::Scatter {
                return Err(self.err(
                    k,
                    "caps are drawn on ray-cast `composite` volumes; this volume is a \
                     projection, an isosurface or scattering",
                ));
            }
            if material.clip().is_empty() && !material.has_cuts() {
                return Err(self.err(
                    k,
                    "nothing is cut away to cap: give `clip`, `crop` or `clip_sphere`",
                ));
            }
            material.set_cap(true);
        }
        Ok(material)
    }

    /// A crop box: its planes and region mode (`subvolume` unless named).
    fn crop(&self, key: &str, c: &CropDesc) -> Result<Crop> {
        let min = self.vec3(&format!("{key}.min"), c.min)?;
        let max = self.vec3(&format!("{key}.max"), c.max)?;
        let regions = match &c.regions {
            None => CropRegions::default(),
            Some(name) => CropRegions::parse(name).ok_or_else(|| {
                let names: Vec<&str> = CropRegions::NAMES.iter().map(|(n, _)| *n).collect();
                self.err(
                    format!("{key}.regions"),
                    format!("unknown regions `{name}` (use {})", names.join(", ")),
                )
            })?,
        };
        Crop::new(min, max, regions).map_err(|e| self.err(key, e.to_string()))
    }

    /// Reads the file `file` of volume table `i` with the reader keys the table gives.
    /// A brick is read with at least `least_ghost` ghost layers ([`Builder::brick_of`]).
    pub(super) fn read_data(
        &self,
        i: usize,
        v: &VolumeDesc,
        file: &str,
        least_ghost: usize,
    ) -> Result<LoadedVolume> {
        let options = ReadOptions {
            raw: self.raw_layout(i, v)?,
            array: v.array.clone(),
            series: v.series.clone(),
            brick: self.brick_of(v, least_ghost),
        };
        read_volume(&self.resolve(file), &options)
    }

    /// The brick of volume table `v` to read, as the build options ask: in the file's order,
    /// mirrored on the axes `flip` names. Pre-integrated samples reach a step beyond the
    /// brick, and isosurfaces a cell further ([`Volume::brick_ghost`]); before the file gives
    /// the spacing that is counted as `cell_step` cells, or as one cell for a `world_step`
    /// (exact for cubic cells; where that falls short, [`Builder::volume`] reads the brick
    /// again with `least_ghost` layers, as many as the built volume's samples reach).
    fn brick_of(&self, v: &VolumeDesc, least_ghost: usize) -> Option<BrickOf> {
        let step = match v.world_step {
            Some(_) => 1.0,
            None => v.cell_step.unwrap_or(DEFAULT_CELL_STEP),
        };
        let mode = v.mode.as_deref().and_then(VolumeMode::parse);
        let reach = SampleReach::of(mode.unwrap_or_default(), v.preintegrated == Some(true))
            .cells(Vec3::splat(step))
            .x;
        self.options.brick.map(|b| BrickOf {
            rank: b.rank,
            ranks: b.ranks,
            ghost: b.ghost.max(ghost_layers_for(reach)).max(least_ghost),
            flip: v.flip.unwrap_or_default(),
        })
    }

    /// The voxels of a file and their lattice.
    fn sampled_data(
        &self,
        i: usize,
        v: &VolumeDesc,
        file: &str,
        least_ghost: usize,
        warnings: &mut Vec<String>,
    ) -> Result<(VoxelData, Lattice, Vec3, Option<[usize; 3]>)> {
        let key = |k: &str| format!("volume[{i}].{k}");
        for (k, given) in [
            ("resolution", v.resolution.is_some()),
            ("seed", v.seed.is_some()),
        ] {
            self.unused(&key(k), given, "a volume read from a file")?;
        }
        let data_path = self.resolve(file);
        let mut loaded = match self.inputs.held(file) {
            Some((held, read_with_keys)) => {
                if !read_with_keys {
                    for (k, given) in reader_keys(v) {
                        self.unused(&key(k), given, "a volume held in memory")?;
                    }
                }
                match self.brick_of(v, least_ghost) {
                    Some(b) => {
                        let window = b
                            .file_window(held.data.dims())
                            .map_err(|e| self.err(key("data"), e.to_string()))?;
                        held.clone().cut(window)?
                    }
                    None => held.clone(),
                }
            }
            None => self.read_data(i, v, file, least_ghost)?,
        };
        warnings.extend(
            loaded
                .warnings
                .iter()
                .map(|w| format!("volume[{i}]: {}: {w}", data_path.display())),
        );
        let flip = v.flip.unwrap_or_default();
        for (axis, _) in flip.iter().enumerate().filter(|(_, f)| **f) {
            loaded.data.flip(axis);
        }
        // A brick's window, where it lies in the lattice (mirrored with the data).
        let whole = loaded.whole_dims;
        let window_lo = loaded.is_window().then(|| {
            crate::io::window::VoxelWindow {
                lo: loaded.window_lo,
                dims: loaded.data.dims(),
            }
            .mirrored(whole, flip)
            .lo
        });
        if v.placement == Some(PlacementDesc::File) {
            let centred = v.center.is_some() || v.size.is_some() || v.scale.is_some();
            let boxed = v.min.is_some() || v.max.is_some();
            for (k, given) in [
                ("spacing", v.spacing.is_some()),
                ("flip", v.flip.is_some()),
                ("center", centred),
                ("min", boxed),
            ] {
                self.unused(&key(k), given, "a volume placed where its file says")?;
            }
            let lattice = loaded
                .file_lattice()
                .map_err(|e| self.err(key("placement"), format!("{}: {e}", file)))?;
            let spacing = lattice.cellsize();
            return Ok((loaded.data, lattice, spacing, window_lo));
        }
        // Grids have at least 2 points on every axis (`Grid::new` refuses fewer).
        let dims = whole;
        let spacing = match v.spacing {
            Some(s) => {
                let s = self.vec3(&key("spacing"), s)?;
                if s.min_element() <= 0.0 {
                    return Err(self.err(key("spacing"), "must be positive on every axis"));
                }
                if s.min_element() < MIN_SPACING {
                    return Err(self.err(
                        key("spacing"),
                        format!("{s} is too small for single precision (at least {MIN_SPACING:e})"),
                    ));
                }
                s
            }
            None => loaded.spacing.unwrap_or(Vec3::ONE),
        };
        let bounds = self.placement(i, v, dims, spacing)?;
        Ok((
            loaded.data,
            self.lattice(i, bounds, dims)?,
            spacing,
            window_lo,
        ))
    }

    /// The axis-aligned lattice of `dims` points spanning `bounds`.
    fn lattice(&self, i: usize, bounds: Aabb, dims: [usize; 3]) -> Result<Lattice> {
        Lattice::new(bounds, dims).ok_or_else(|| {
            let extent = bounds.extent();
            let message = if !extent.is_finite() {
                format!(
                    "the volume box {} .. {} is not finite in single precision",
                    bounds.min, bounds.max
                )
            } else if extent.min_element() <= 0.0 {
                format!("the volume box is flat (extent {extent})")
            } else {
                format!(
                    "the volume's cells are too small for single precision (box extent {extent})"
                )
            };
            self.err(format!("volume[{i}].max"), message)
        })
    }

    /// A hypertexture baked at `resolution` over its box.
    fn procedural_data(
        &self,
        i: usize,
        v: &VolumeDesc,
        expression: &str,
    ) -> Result<(VoxelData, Lattice)> {
        let key = |k: &str| format!("volume[{i}].{k}");
        for (k, given) in reader_keys(v).into_iter().chain([
            ("spacing", v.spacing.is_some()),
            ("flip", v.flip.is_some()),
            ("placement", v.placement == Some(PlacementDesc::File)),
        ]) {
            self.unused(&key(k), given, "a procedural volume (density = ...)")?;
        }
        let dims = v.resolution.unwrap_or([DEFAULT_RESOLUTION; 3]);
        if dims.iter().any(|&n| !(2..=2048).contains(&n)) {
            return Err(self.err(key("resolution"), "each axis needs 2 to 2048 points"));
        }
        checked_volume_bytes(self.path, dims.map(|n| n as u64), VoxelType::F32).map_err(|e| {
            let message = match e {
                Error::Data { message, .. } => message,
                other => other.to_string(),
            };
            self.err(key("resolution"), message)
        })?;
        let bounds = self.placement(i, v, [2, 2, 2], Vec3::ONE)?;
        let texture = Hypertexture::new(expression, bounds, v.seed.unwrap_or(0))
            .map_err(|e| self.err(key("density"), e.to_string()))?;
        Ok((texture.bake(bounds, dims)?, self.lattice(i, bounds, dims)?))
    }

    /// `shadows` and `shadow_grid`: exact shadow rays or a light grid of the given points;
    /// `None` for the material's default (a light grid of the volume's default resolution).
    fn shadow_method(&self, i: usize, v: &VolumeDesc) -> Result<Option<ShadowMethod>> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let method = match (v.shadows, v.shadow_grid) {
            (Some(ShadowsDesc::Exact), Some(_)) => {
                return Err(self.err(key("shadow_grid"), "only used with shadows = \"grid\""));
            }
            (Some(ShadowsDesc::Exact), None) => Some(ShadowMethod::Exact),
            (_, Some(dims)) => Some(ShadowMethod::Grid { dims }),
            (_, None) => None,
        };
        Ok(method)
    }

    /// `albedo`, `g` and `emission` of a scattering medium.
    fn scatter_params(
        &self,
        i: usize,
        v: &VolumeDesc,
        shading: VolumeShading,
    ) -> Result<ScatterParams> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let given = [
            ("albedo", v.albedo.is_some()),
            ("g", v.g.is_some()),
            ("emission", v.emission.is_some()),
        ];
        if shading != VolumeShading::Scatter {
            for (k, present) in given {
                if present {
                    return Err(self.err(key(k), "only used with shading = \"scatter\""));
                }
            }
        }
        let d = ScatterParams::default();
        let albedo = match &v.albedo {
            None => d.albedo,
            Some(AlbedoDesc::Value(a)) if (0.0..=1.0).contains(a) => Albedo::Constant(*a),
            Some(AlbedoDesc::Value(a)) => {
                return Err(self.err(key("albedo"), format!("must be in [0, 1], got {a}")));
            }
            Some(AlbedoDesc::Name(n)) if n == "color" => Albedo::FromColor,
            Some(AlbedoDesc::Name(n)) => {
                return Err(self.err(
                    key("albedo"),
                    format!("expected a number in [0, 1] or \"color\", got \"{n}\""),
                ));
            }
        };
        let g = v.g.unwrap_or(d.g);
        if !(g > -1.0 && g < 1.0) {
            return Err(self.err(key("g"), format!("must be in (-1, 1), got {g}")));
        }
        Ok(ScatterParams {
            albedo,
            g,
            emission: self.non_negative(&key("emission"), v.emission, d.emission)?,
        })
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
        let endian = v.endian.unwrap_or(Endian::Little);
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

    /// `transform = { translate, rotate = { axis, degrees }, scale }`, each part optional, of
    /// the table at `owner` (`volume[0]`, `object[2]`), which the error keys name.
    pub(super) fn transform(&self, owner: &str, t: &TransformDesc) -> Result<Transform> {
        let key = |k: &str| format!("{owner}.transform.{k}");
        let d = Transform::default();
        let translate = match t.translate {
            Some(v) => self.vec3(&key("translate"), v)?,
            None => d.translate,
        };
        let rotate = match &t.rotate {
            None => d.rotate,
            Some(r) => {
                let axis = self.vec3(&key("rotate.axis"), r.axis)?;
                if axis.length() == 0.0 || !axis.length().is_finite() {
                    return Err(self.err(key("rotate.axis"), "must be a non-zero direction"));
                }
                if !r.degrees.is_finite() {
                    return Err(self.err(key("rotate.degrees"), "must be a finite angle"));
                }
                Mat3::from_axis_angle(axis.normalize(), r.degrees.to_radians())
            }
        };
        let scale = match t.scale {
            None => d.scale,
            Some(ScaleDesc::Uniform(s)) => Vec3::splat(s),
            Some(ScaleDesc::PerAxis(s)) => self.vec3(&key("scale"), s)?,
        };
        if !(scale.is_finite() && scale.min_element() > 0.0) {
            return Err(self.err(key("scale"), "must be positive and finite on every axis"));
        }
        Ok(Transform {
            translate,
            rotate,
            scale,
        })
    }

    /// A preset name (no `/` or `.` in it) or a colormap file relative to the scene.
    /// The Slicer preset a `slicer:NAME` colormap names, `None` for other colormaps.
    fn slicer_preset(&self, i: usize, colormap: &str) -> Result<Option<SlicerPreset>> {
        let Some(name) = colormap.strip_prefix("slicer:") else {
            return Ok(None);
        };
        let (presets, _) = shipped_presets();
        let names: Vec<&str> = presets.iter().map(|p| p.name.as_str()).collect();
        match presets.iter().find(|p| p.name == name) {
            Some(p) => Ok(Some(p.clone())),
            None => Err(self.err(
                format!("volume[{i}].colormap"),
                format!(
                    "no Slicer preset `{name}`; the presets are {}",
                    names.join(", ")
                ),
            )),
        }
    }

    /// The ParaView colour map `name` with the `opacity` ramp given, checked (the name is
    /// looked up when the map is spread over a range, [`FittedTransfer::over`]).
    #[cfg(feature = "formats")]
    fn paraview(
        &self,
        i: usize,
        name: &str,
        opacity: Option<&[[f32; 2]]>,
    ) -> Result<FittedTransfer> {
        let key = |k: &str| format!("volume[{i}].{k}");
        let opacity = match opacity {
            None => None,
            Some(points) => {
                let ok = !points.is_empty()
                    && points
                        .iter()
                        .all(|p| p[0].is_finite() && p[1].is_finite() && p[1] >= 0.0)
                    && points.windows(2).all(|w| w[1][0] > w[0][0]);
                if !ok {
                    return Err(self.err(
                        key("opacity"),
                        "expected [[value, attenuation], ...] with increasing values and \
                         attenuations of 0 or more",
                    ));
                }
                Some(points.iter().map(|p| (p[0], p[1])).collect())
            }
        };
        Ok(FittedTransfer::ParaView {
            name: name.into(),
            opacity,
        })
    }

    #[cfg(not(feature = "formats"))]
    fn paraview(
        &self,
        i: usize,
        _name: &str,
        _opacity: Option<&[[f32; 2]]>,
    ) -> Result<FittedTransfer> {
        Err(self.err(
            format!("volume[{i}].colormap"),
            "ParaView colour maps need the `formats` feature",
        ))
    }

    /// The transfer function of `colormap` (a preset spread over `range`, a file, inline
    /// points), with the recipe of a preset.
    fn transfer(
        &self,
        i: usize,
        colormap: &ColormapDesc,
        range: (f32, f32),
    ) -> Result<(TransferFunction, Option<FittedTransfer>)> {
        let colormap = match colormap {
            ColormapDesc::Name(name) => name.as_str(),
            ColormapDesc::Points(points) => return Ok((self.inline_transfer(i, points)?, None)),
        };
        if colormap.contains(['/', '.', '\\']) {
            return Ok((read_colormap(&self.resolve(colormap))?, None));
        }
        let key = format!("volume[{i}].colormap");
        if !crate::volume::PRESET_NAMES.contains(&colormap) {
            return Err(self.err(
                key,
                format!(
                    "`{colormap}` is neither a preset ({}) nor a file name",
                    crate::volume::PRESET_NAMES.join(", ")
                ),
            ));
        }
        let fitted = FittedTransfer::Preset(colormap.into());
        let transfer = fitted.over(range).map_err(|_| {
            self.err(
                key,
                format!(
                    "the preset `{colormap}` cannot span the data's value range {} .. {} \
                     (non-finite values?); give a colormap file",
                    range.0, range.1
                ),
            )
        })?;
        Ok((transfer, Some(fitted)))
    }

    /// `colormap = [[value, r, g, b, attenuation], ...]`: the points of a colormap file, inline.
    fn inline_transfer(&self, i: usize, points: &[[f32; 5]]) -> Result<TransferFunction> {
        let key = format!("volume[{i}].colormap");
        let points = points
            .iter()
            .map(|&[value, r, g, b, attenuation]| ControlPoint {
                value,
                color: crate::color::Rgb::new(r, g, b),
                attenuation,
            })
            .collect();
        TransferFunction::new(points).map_err(|e| self.err(key, e.to_string()))
    }

    fn clip_plane(&self, key: &str, c: [f32; 4]) -> Result<ClipPlane> {
        let normal = self.vec3(key, [c[0], c[1], c[2]])?;
        ClipPlane::new(normal, c[3])
            .map_err(|_| self.err(key, "expected [nx, ny, nz, d] with a non-zero normal"))
    }
}
