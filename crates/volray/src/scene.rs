//! Layer 3: the runtime world. Built by `io` from a scene file, or directly in code; no parsing.

use crate::camera::Camera;
use crate::color::Rgb;
use crate::environment::Environment;
use crate::error::{Error, Result};
use crate::geometry::{Bvh, Hit, Shape};
use crate::image::Channels;
use crate::light::Light;
use crate::material::Material;
use crate::math::{Interval, Ray};
use crate::volume::{Volume, VolumeMode, VolumeShading};

/// An opaque surface: a shape and the index of its material in [`Scene::materials`].
///
/// ```
/// use volray::geometry::Shape;
/// use volray::math::Vec3;
/// use volray::scene::Object;
///
/// let floor = Object { shape: Shape::Plane { point: Vec3::ZERO, normal: Vec3::Z }, material: 0 };
/// assert_eq!(floor.material, 0);
/// ```
#[derive(Clone, Debug)]
pub struct Object {
    /// Geometry.
    pub shape: Shape,
    /// Index into the scene's materials.
    pub material: usize,
}

/// Everything a render needs, built by [`Scene::builder`] (or read from a scene file) and
/// checked there; the few changes a front end makes between renders (image size, camera, a
/// volume's classification or material, path-tracer settings) go through methods, and
/// [`render`](crate::render::render) checks the whole scene again.
///
/// ```
/// use volray::camera::Camera;
/// use volray::color::Rgb;
/// use volray::geometry::Shape;
/// use volray::material::Material;
/// use volray::math::Vec3;
/// use volray::scene::{Object, Scene};
///
/// let camera = Camera::perspective(Vec3::new(0.0, -3.0, 0.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0)
///     .unwrap();
/// let ball = Object { shape: Shape::Sphere { center: Vec3::ZERO, radius: 1.0 }, material: 0 };
/// let scene = Scene::builder(camera, 16, 16)
///     .material(Material::lambert(Rgb::splat(0.8)))
///     .object(ball.clone())
///     .build()?;
/// assert!(scene.validate().is_ok());
/// // An object naming a material the scene lacks is refused.
/// let bad = Object { material: 3, ..ball };
/// assert!(Scene::builder(camera, 16, 16).object(bad).build().is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Scene {
    /// The camera (its aspect ratio is reset to the image's when rendering).
    pub(crate) camera: Camera,
    /// Image width in pixels.
    pub(crate) width: u32,
    /// Image height in pixels.
    pub(crate) height: u32,
    /// Colour of rays that hit nothing.
    pub(crate) background: Rgb,
    /// Ambient light on surfaces (times their diffuse colour).
    pub(crate) ambient: Rgb,
    /// Light sources.
    pub(crate) lights: Vec<Light>,
    /// Surface materials.
    pub(crate) materials: Vec<Material>,
    /// Opaque surfaces.
    pub(crate) objects: Vec<Object>,
    /// Sampled volumes; where their boxes overlap they blend (see `integrator::overlap`).
    pub(crate) volumes: Vec<Volume>,
    /// Maximum number of mirror bounces (ray casting).
    pub(crate) max_depth: u32,
    /// Light from far away, seen by path-traced rays that leave the scene.
    pub(crate) environment: Environment,
    /// How the scene is rendered.
    pub(crate) integrator: Integrator,
    /// The film's channels besides colour.
    pub(crate) channels: Channels,
    /// Camera samples per pixel of a ray-cast render (path tracing takes its own).
    pub(crate) spp: u32,
    /// The hierarchy over the objects' parts, built from `objects` when the scene is built.
    pub(crate) surfaces: SurfaceIndex,
}

/// One bounding volume hierarchy over every bounded surface of a scene (each triangle of each
/// mesh, each sphere, box and triangle), and the unbounded ones (planes) tested on their own.
#[derive(Clone, Debug, Default)]
pub(crate) struct SurfaceIndex {
    bvh: Bvh,
    /// The object and its part for each primitive of the hierarchy.
    parts: Vec<(u32, u32)>,
    /// Objects without bounds.
    unbounded: Vec<u32>,
}

impl SurfaceIndex {
    /// The index of `objects`.
    fn new(objects: &[Object]) -> Self {
        let mut parts = Vec::new();
        let mut bounds = Vec::new();
        let mut unbounded = Vec::new();
        for (o, object) in objects.iter().enumerate() {
            let n = object.shape.part_count();
            if n == 0 {
                unbounded.push(o as u32);
            }
            parts.reserve(n);
            bounds.reserve(n);
            for i in 0..n {
                parts.push((o as u32, i as u32));
                bounds.push(object.shape.part_bounds(i));
            }
        }
        SurfaceIndex {
            bvh: Bvh::build(&bounds),
            parts,
            unbounded,
        }
    }
}

/// How a scene is rendered; a closed set that will grow.
///
/// ```
/// use volray::camera::Camera;
/// use volray::math::Vec3;
/// use volray::scene::{Integrator, PathSettings, Scene};
///
/// let camera = Camera::perspective(Vec3::new(0.0, -3.0, 0.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0)
///     .unwrap();
/// let settings = PathSettings { spp: 64, ..PathSettings::default() };
/// let scene = Scene::builder(camera, 32, 32).integrator(Integrator::PathTrace(settings)).build()?;
/// assert!(scene.is_path_traced());
/// assert_eq!(scene.path_settings().map(|p| p.spp), Some(64));
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Integrator {
    /// Whitted-style ray casting: volumes composited front to back (emission, Lambert, Phong,
    /// self-shadowed Phong), mirrors, shadow rays. No volume may scatter.
    RayCast,
    /// The volumetric path tracer: every volume is a scattering medium (`Scatter` shading),
    /// surfaces are Lambertian, light comes from the lights and the environment.
    PathTrace(PathSettings),
}

/// The most mirror bounces a ray-cast scene may ask for: each bounce is a recursive call of
/// the tracer, so the depth must stay far from the render threads' stack size.
pub const MAX_MIRROR_DEPTH: u32 = 64;

/// Mirror bounces of a scene that does not say (in code and in scene files).
pub const DEFAULT_MAX_DEPTH: u32 = 5;

/// Ambient light on surfaces of a scene that does not say (in code and in scene files).
pub const DEFAULT_AMBIENT: Rgb = Rgb::splat(0.1);

/// Builds a [`Scene`] and checks it ([`Scene::validate`]) before handing it out; what it is
/// not told takes the same defaults as a scene file: a black background (also the
/// environment), ambient [`DEFAULT_AMBIENT`], [`DEFAULT_MAX_DEPTH`] mirror bounces, ray
/// casting.
///
/// ```
/// use volray::camera::Camera;
/// use volray::color::Rgb;
/// use volray::light::Light;
/// use volray::math::Vec3;
/// use volray::scene::Scene;
///
/// let camera = Camera::perspective(Vec3::new(0.0, -3.0, 0.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0)
///     .unwrap();
/// let scene = Scene::builder(camera, 64, 48)
///     .background(Rgb::new(0.1, 0.1, 0.2))
///     .light(Light::Directional { direction: -Vec3::Z, color: Rgb::ONE })
///     .build()?;
/// assert_eq!((scene.width(), scene.height(), scene.lights().len()), (64, 48, 1));
/// assert!(Scene::builder(camera, 64, 48).max_depth(1000).build().is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug)]
#[must_use]
pub struct SceneBuilder {
    scene: Scene,
    environment_set: bool,
}

impl SceneBuilder {
    /// The colour of rays that hit nothing (and, unless [`SceneBuilder::environment`] says
    /// otherwise, the constant environment of path-traced rays).
    pub fn background(mut self, color: Rgb) -> Self {
        self.scene.background = color;
        self
    }

    /// Ambient light on surfaces.
    pub fn ambient(mut self, color: Rgb) -> Self {
        self.scene.ambient = color;
        self
    }

    /// Adds a light.
    pub fn light(mut self, light: Light) -> Self {
        self.scene.lights.push(light);
        self
    }

    /// Adds lights.
    pub fn lights(mut self, lights: impl IntoIterator<Item = Light>) -> Self {
        self.scene.lights.extend(lights);
        self
    }

    /// Adds a surface material; objects name it by its index (the first is 0).
    pub fn material(mut self, material: Material) -> Self {
        self.scene.materials.push(material);
        self
    }

    /// Adds surface materials, in index order.
    pub fn materials(mut self, materials: impl IntoIterator<Item = Material>) -> Self {
        self.scene.materials.extend(materials);
        self
    }

    /// Adds an opaque surface.
    pub fn object(mut self, object: Object) -> Self {
        self.scene.objects.push(object);
        self
    }

    /// Adds opaque surfaces.
    pub fn objects(mut self, objects: impl IntoIterator<Item = Object>) -> Self {
        self.scene.objects.extend(objects);
        self
    }

    /// Adds a volume.
    pub fn volume(mut self, volume: Volume) -> Self {
        self.scene.volumes.push(volume);
        self
    }

    /// Adds volumes.
    pub fn volumes(mut self, volumes: impl IntoIterator<Item = Volume>) -> Self {
        self.scene.volumes.extend(volumes);
        self
    }

    /// Mirror bounces (ray casting), at most [`MAX_MIRROR_DEPTH`].
    pub fn max_depth(mut self, depth: u32) -> Self {
        self.scene.max_depth = depth;
        self
    }

    /// The light from far away that path-traced rays see when they leave the scene.
    pub fn environment(mut self, environment: Environment) -> Self {
        self.scene.environment = environment;
        self.environment_set = true;
        self
    }

    /// The film's channels besides colour (none unless told): alpha and depth, see
    /// [`Channels`].
    pub fn channels(mut self, channels: Channels) -> Self {
        self.scene.channels = channels;
        self
    }

    /// Camera samples per pixel of a ray-cast render (1 unless told; see [`Scene::spp`]).
    pub fn spp(mut self, spp: u32) -> Self {
        self.scene.spp = spp;
        self
    }

    /// How the scene is rendered (ray casting unless told).
    pub fn integrator(mut self, integrator: Integrator) -> Self {
        self.scene.integrator = integrator;
        self
    }

    /// The scene, or the first invariant it breaks ([`Scene::validate`]).
    pub fn build(mut self) -> Result<Scene> {
        if !self.environment_set {
            self.scene.environment = Environment::Constant(self.scene.background);
        }
        self.scene.validate()?;
        self.scene.index_surfaces();
        Ok(self.scene)
    }
}

/// Errors unless the light's numbers are finite, its colour non-negative and a directional
/// light's direction of unit length (the shading uses its negation as the unit vector towards
/// the light).
fn check_light(light: &Light) -> Result<()> {
    let (place, color) = match *light {
        Light::Point { position, color } => (position, color),
        Light::Directional { direction, color } => {
            if !direction.is_normalized() {
                return Err(Error::Invalid(format!(
                    "the direction {direction} is not a unit vector (length {})",
                    direction.length()
                )));
            }
            (direction, color)
        }
    };
    if !(place.is_finite() && color.is_finite() && color.min_element() >= 0.0) {
        return Err(Error::Invalid(format!(
            "needs finite coordinates and a finite colour >= 0, got {light:?}"
        )));
    }
    Ok(())
}

/// Which tracking majorant the path tracer uses.
///
/// ```
/// use volray::scene::{MajorantKind, PathSettings};
///
/// // One bound per volume: more null collisions, the same expected image.
/// let global = PathSettings { majorant: MajorantKind::Global, ..PathSettings::default() };
/// assert_eq!(PathSettings::default().majorant, MajorantKind::Auto);
/// assert_ne!(global, PathSettings::default());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MajorantKind {
    /// Chosen per volume by the expected work of a tracking call (the default): local
    /// majorants per macrocell (of the volume's grid, or of one coarsened by 2, 4, ...) where
    /// the null collisions they save outweigh the cost of walking the macrocells, else one
    /// global majorant (a dense medium). [`Volume::tracking_macrocell_cells`] tells which. A
    /// homogeneous medium (every voxel one value) is sampled in closed form instead
    /// ([`Volume::homogeneous_medium`]).
    ///
    /// [`Volume::homogeneous_medium`]: crate::volume::Volume::homogeneous_medium
    ///
    /// [`Volume::tracking_macrocell_cells`]: crate::volume::Volume::tracking_macrocell_cells
    Auto,
    /// Per macrocell of the volume's grid, from its value range, always (for comparison).
    Local,
    /// One per volume, the largest local one, always (for comparison).
    Global,
}

/// Settings of the path tracer.
///
/// ```
/// use volray::scene::PathSettings;
///
/// let preview = PathSettings { spp: 4, seed: 42, ..PathSettings::default() };
/// assert_eq!((preview.spp, PathSettings::default().spp), (4, 16));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSettings {
    /// Samples (paths) per pixel.
    pub spp: u32,
    /// Largest number of scattering events and surface bounces on a path.
    pub max_depth: u32,
    /// Seed of the per-pixel random numbers.
    pub seed: u64,
    /// Majorant used by delta and ratio tracking.
    pub majorant: MajorantKind,
}

impl Default for PathSettings {
    fn default() -> Self {
        PathSettings {
            spp: 16,
            max_depth: 64,
            seed: 0,
            majorant: MajorantKind::Auto,
        }
    }
}

/// An upper bound of a render's work ([`Scene::work_bound`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WorkBound {
    /// Ray casting: volume samples.
    VolumeSamples(f64),
    /// Path tracing: paths, each of up to `max_depth` events.
    Paths(f64),
}

impl Scene {
    /// A builder for a scene seen by `camera` in an image of `width` x `height` pixels.
    pub fn builder(camera: Camera, width: u32, height: u32) -> SceneBuilder {
        SceneBuilder {
            scene: Scene {
                camera,
                width,
                height,
                background: Rgb::ZERO,
                ambient: DEFAULT_AMBIENT,
                lights: Vec::new(),
                materials: Vec::new(),
                objects: Vec::new(),
                volumes: Vec::new(),
                max_depth: DEFAULT_MAX_DEPTH,
                environment: Environment::Constant(Rgb::ZERO),
                integrator: Integrator::RayCast,
                channels: Channels::default(),
                spp: 1,
                surfaces: SurfaceIndex::default(),
            },
            environment_set: false,
        }
    }

    /// Checks the invariants the integrator relies on: an image with pixels, material indices
    /// in range, overlapping volumes that can blend (both in `composite` mode, neither
    /// capped), volumes whose shading the integrator renders (scattering
    /// volumes under the path tracer, the others under ray casting) and at most
    /// [`MAX_MIRROR_DEPTH`] mirror bounces. Errors name the offending items.
    pub fn validate(&self) -> Result<()> {
        check_spp(self.spp)?;
        if self.width == 0 || self.height == 0 {
            return Err(Error::Invalid(format!(
                "image size {}x{} has no pixels",
                self.width, self.height
            )));
        }
        if self.max_depth > MAX_MIRROR_DEPTH {
            return Err(Error::Invalid(format!(
                "max_depth {} is more than the {MAX_MIRROR_DEPTH} mirror bounces supported",
                self.max_depth
            )));
        }
        for (i, o) in self.objects.iter().enumerate() {
            if o.material >= self.materials.len() {
                return Err(Error::Invalid(format!(
                    "object {i} uses material {} of {}",
                    o.material,
                    self.materials.len()
                )));
            }
        }
        let scattering = self.is_path_traced();
        for (i, v) in self.volumes.iter().enumerate() {
            if scattering && v.material.shading() != VolumeShading::Scatter {
                return Err(Error::Invalid(format!(
                    "volume {i} is ray cast ({:?} shading) in a path-traced scene; \
                     a scene is either path traced (every volume `scatter`) or ray cast",
                    v.material.shading()
                )));
            }
            if v.material.mode() == VolumeMode::Isosurface {
                if v.material.isosurfaces().is_empty() {
                    return Err(Error::Invalid(format!(
                        "volume {i} is an isosurface volume without iso-values"
                    )));
                }
                if let Some(s) = v
                    .material
                    .isosurfaces()
                    .iter()
                    .find(|s| s.material >= self.materials.len())
                {
                    return Err(Error::Invalid(format!(
                        "volume {i}'s isosurface at {} uses material {} of {}",
                        s.value,
                        s.material,
                        self.materials.len()
                    )));
                }
                if scattering {
                    return Err(Error::Invalid(format!(
                        "volume {i} is an isosurface in a path-traced scene; isosurfaces are ray cast"
                    )));
                }
            }
            if scattering && v.material.mode().is_projection() {
                return Err(Error::Invalid(format!(
                    "volume {i} is a {:?} projection in a path-traced scene; projections are ray cast",
                    v.material.mode()
                )));
            }
            if !scattering && v.material.shading() == VolumeShading::Scatter {
                return Err(Error::Invalid(format!(
                    "volume {i} scatters in a ray-cast scene; scattering volumes need the path \
                     tracer (`Integrator::PathTrace`)"
                )));
            }
        }
        for (i, light) in self.lights.iter().enumerate() {
            check_light(light).map_err(|e| Error::Invalid(format!("light {i}: {e}")))?;
        }
        if self.path_settings().is_some_and(|p| p.spp == 0) {
            return Err(Error::Invalid("the path tracer needs spp >= 1".into()));
        }
        for (i, j) in self.overlapping_volumes() {
            for k in [i, j] {
                let m = &self.volumes[k].material;
                if m.mode() != VolumeMode::Composite || m.cap() {
                    let other = if k == i { j } else { i };
                    return Err(Error::Invalid(format!(
                        "volume {k} overlaps volume {other} and is {}; overlapping volumes \
                         blend in `composite` mode without `cap`",
                        if m.cap() {
                            "capped".to_string()
                        } else {
                            format!("in `{}` mode", m.mode().name())
                        }
                    )));
                }
            }
        }
        Ok(())
    }

    /// The pairs `(i, j)`, `i < j`, of volumes whose boxes overlap (touching faces do not).
    pub(crate) fn overlapping_volumes(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let volumes = &self.volumes;
        (0..volumes.len()).flat_map(move |i| {
            (i + 1..volumes.len())
                .filter(move |&j| volumes[i].bounds().overlaps(&volumes[j].bounds()))
                .map(move |j| (i, j))
        })
    }

    /// True when the boxes of two volumes overlap, so rays may need the overlap spans.
    #[must_use]
    pub(crate) fn has_overlapping_volumes(&self) -> bool {
        self.overlapping_volumes().next().is_some()
    }

    /// The camera (its aspect ratio is reset to the image's when rendering).
    #[must_use]
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// Image width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Colour of rays that hit nothing.
    #[must_use]
    pub fn background(&self) -> Rgb {
        self.background
    }

    /// Ambient light on surfaces (times their diffuse colour).
    #[must_use]
    pub fn ambient(&self) -> Rgb {
        self.ambient
    }

    /// The light sources.
    #[must_use]
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// The surface materials, which objects name by index.
    #[must_use]
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The opaque surfaces.
    #[must_use]
    pub fn objects(&self) -> &[Object] {
        &self.objects
    }

    /// The sampled volumes.
    #[must_use]
    pub fn volumes(&self) -> &[Volume] {
        &self.volumes
    }

    /// The volumes, to change through their own checked setters (classification, material);
    /// what they must agree on (the integrator, the modes of overlapping volumes) is checked again when rendering.
    pub fn volumes_mut(&mut self) -> &mut [Volume] {
        &mut self.volumes
    }

    /// The most mirror bounces (ray casting).
    #[must_use]
    pub fn max_depth(&self) -> u32 {
        self.max_depth
    }

    /// Whether a ray can bounce off a surface: some object's material reflects and the scene
    /// allows a bounce.
    #[must_use]
    pub fn has_mirrors(&self) -> bool {
        self.max_depth > 0
            && self.objects.iter().any(|object| {
                self.materials
                    .get(object.material)
                    .is_some_and(|material| material.reflect > 0.0)
            })
    }

    /// The light from far away that path-traced rays see when they leave the scene.
    #[must_use]
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    /// How the scene is rendered.
    #[must_use]
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// The film's channels besides colour.
    #[must_use]
    pub fn channels(&self) -> Channels {
        self.channels
    }

    /// Changes the film's channels besides colour.
    pub fn set_channels(&mut self, channels: Channels) {
        self.channels = channels;
    }

    /// Camera samples per pixel of a ray-cast render. One sample is the ray through the pixel
    /// centre; `n > 1` are `n` rays through stratified points of the pixel (a Hammersley set,
    /// rotated per pixel), averaged: anti-aliasing, and with jittered volumes
    /// ([`VolumeMaterial::jitter`](crate::volume::VolumeMaterial::jitter)) the average over `n`
    /// offsets of the sample grid. Path tracing takes its own count ([`PathSettings::spp`]).
    #[must_use]
    pub fn spp(&self) -> u32 {
        self.spp
    }

    /// Sets the camera samples per pixel of a ray-cast render; errors (leaving the scene
    /// unchanged) unless it is in `1 ..= MAX_SPP`.
    pub fn set_spp(&mut self, spp: u32) -> Result<()> {
        check_spp(spp)?;
        self.spp = spp;
        Ok(())
    }

    /// Sets the image size; errors (leaving the scene unchanged) when it has no pixels.
    pub fn set_size(&mut self, width: u32, height: u32) -> Result<()> {
        if width == 0 || height == 0 {
            return Err(Error::Invalid(format!(
                "image size {width}x{height} has no pixels"
            )));
        }
        self.width = width;
        self.height = height;
        Ok(())
    }

    /// Replaces the camera.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    /// The lights, to move or recolour; checked again when rendering.
    pub fn lights_mut(&mut self) -> &mut [Light] {
        &mut self.lights
    }

    /// Changes how the scene is rendered; the volumes' shading must agree, which is checked
    /// again when rendering.
    pub fn set_integrator(&mut self, integrator: Integrator) {
        self.integrator = integrator;
    }

    /// True when the scene is rendered by the path tracer.
    #[must_use]
    pub fn is_path_traced(&self) -> bool {
        matches!(self.integrator, Integrator::PathTrace(_))
    }

    /// An upper bound of the work of a render: for ray casting, the volume samples of one ray
    /// through every volume's box diagonal at its step, times the pixels (mirror bounces not
    /// counted); for path tracing, the paths (pixels times samples per pixel). For a front end
    /// to warn before a render that would run for hours.
    ///
    /// ```
    /// use volray::camera::Camera;
    /// use volray::math::Vec3;
    /// use volray::scene::{Scene, WorkBound};
    ///
    /// let camera = Camera::perspective(Vec3::Z * 4.0, Vec3::ZERO, Vec3::Y, 40.0, 1.0).unwrap();
    /// let scene = Scene::builder(camera, 100, 50).build()?;
    /// assert_eq!(scene.work_bound(), WorkBound::VolumeSamples(0.0));
    /// # Ok::<(), volray::Error>(())
    /// ```
    #[must_use]
    pub fn work_bound(&self) -> WorkBound {
        let pixels = f64::from(self.width) * f64::from(self.height);
        match &self.integrator {
            Integrator::PathTrace(settings) => WorkBound::Paths(pixels * f64::from(settings.spp)),
            Integrator::RayCast => WorkBound::VolumeSamples(
                pixels
                    * self
                        .volumes
                        .iter()
                        .map(|v| f64::from(v.bounds().extent().length() / v.world_step()))
                        .sum::<f64>(),
            ),
        }
    }

    /// The path tracer's settings, when the scene is path traced.
    #[must_use]
    pub fn path_settings(&self) -> Option<&PathSettings> {
        match &self.integrator {
            Integrator::PathTrace(settings) => Some(settings),
            Integrator::RayCast => None,
        }
    }

    /// The path tracer's settings to change (samples per pixel, seed, ...), when the scene is
    /// path traced.
    pub fn path_settings_mut(&mut self) -> Option<&mut PathSettings> {
        match &mut self.integrator {
            Integrator::PathTrace(settings) => Some(settings),
            Integrator::RayCast => None,
        }
    }

    /// The volumes `ray` crosses within `range`, nearest entry first (ties in scene order),
    /// each with its index and its segment (clipped to the box and clip planes). Where no boxes
    /// overlap the segments are disjoint and entry order is front-to-back order; where they
    /// do, the integrators split the segments into spans inside the same set of boxes, and
    /// blend the volumes there. Each step is a linear scan: no allocation per ray, and scenes
    /// hold few volumes.
    pub fn volumes_along(
        &self,
        ray: Ray,
        range: Interval,
    ) -> impl Iterator<Item = (usize, &Volume, Interval)> {
        // The last volume returned, as (entry, index): the next one comes after it in that order.
        let mut after = (f32::NEG_INFINITY, 0usize);
        let mut first = true;
        // Each volume comes at most once (entries strictly increase), so once all have come
        // there is nothing to scan for (a one-volume scene's ray is then clipped once).
        let mut returned = 0;
        std::iter::from_fn(move || {
            if returned == self.volumes.len() {
                return None;
            }
            let (index, volume, segment) = self
                .volumes
                .iter()
                .enumerate()
                .map(|(i, v)| (i, v, v.ray_interval(&ray, range)))
                .filter(|(i, _, seg)| !seg.is_empty() && (first || (seg.min, *i) > after))
                .min_by(|a, b| a.2.min.total_cmp(&b.2.min).then(a.0.cmp(&b.0)))?;
            after = (segment.min, index);
            first = false;
            returned += 1;
            Some((index, volume, segment))
        })
    }

    /// Builds the hierarchy over the objects (after they change).
    pub(crate) fn index_surfaces(&mut self) {
        self.surfaces = SurfaceIndex::new(&self.objects);
    }

    /// The nearest surface hit in `range` and the material there: the unbounded objects one
    /// by one, then the hierarchy up to the nearest hit so far.
    #[must_use]
    pub fn intersect_surfaces(&self, ray: &Ray, range: Interval) -> Option<(Hit, &Material)> {
        // Volume-only scenes (the common case) pay one compare per ray.
        if self.objects.is_empty() {
            return None;
        }
        let index = &self.surfaces;
        let mut nearest: Option<(Hit, usize)> = None;
        let mut range = range;
        for &o in &index.unbounded {
            let o = &self.objects[o as usize];
            if let Some(hit) = o.shape.intersect(ray, range) {
                range.max = hit.t;
                nearest = Some((hit, o.material));
            }
        }
        let mut found = None;
        index.bvh.closest(ray, range, |p, range| {
            let (o, part) = index.parts[p as usize];
            let object = &self.objects[o as usize];
            let hit = object.shape.intersect_part(part as usize, ray, range)?;
            found = Some((hit, object.material));
            Some(hit.t)
        });
        nearest = found.or(nearest);
        nearest.map(|(hit, m)| (hit, &self.materials[m]))
    }

    /// True when an opaque surface lies along `ray` strictly inside `range` (shadow rays).
    #[must_use]
    pub fn occluded(&self, ray: &Ray, range: Interval) -> bool {
        let index = &self.surfaces;
        index.unbounded.iter().any(|&o| {
            self.objects[o as usize]
                .shape
                .intersect(ray, range)
                .is_some()
        }) || index.bvh.any(ray, range, |p, range| {
            let (o, part) = index.parts[p as usize];
            let shape = &self.objects[o as usize].shape;
            shape.intersect_part(part as usize, ray, range).is_some()
        })
    }
}

/// The most camera samples per pixel of a ray-cast render.
pub const MAX_SPP: u32 = 65_536;

/// Errors unless `spp` is in `1 ..= MAX_SPP`.
fn check_spp(spp: u32) -> Result<()> {
    if (1..=MAX_SPP).contains(&spp) {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "samples per pixel must be 1 to {MAX_SPP}, got {spp}"
        )))
    }
}
