//! What a volume's samples do with light: the shading model and its parameters, checked when set.

use super::cut::{ClipSphere, Crop};
use super::iso_normal::IsoNormal;
use super::mode::VolumeMode;

use super::shading::{Albedo, PhongParams, ScatterParams, ShadowMethod, VolumeShading};
use crate::color::Rgb;
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::volume::{Filter, GradientOpacity, SampleReach};

/// The opacity at which a march stops unless a volume says otherwise (in code and in scene
/// files).
pub const DEFAULT_TERMINATION: f32 = 0.999;

/// The most points per axis of a light grid ([`ShadowMethod::Grid`]): a grid per light is
/// rebuilt whenever the scene changes, and its cost is its number of points.
pub const MAX_LIGHT_GRID_AXIS: usize = 512;

/// A half-space cut away from a volume: samples with `normal . p > d` are skipped.
///
/// ```
/// use volray::math::Vec3;
/// use volray::volume::ClipPlane;
///
/// // Keep x <= 0.5.
/// let plane = ClipPlane::new(Vec3::X, 0.5)?;
/// assert_eq!((plane.normal(), plane.d()), (Vec3::X, 0.5));
/// assert!(ClipPlane::new(Vec3::ZERO, 0.0).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipPlane {
    normal: Vec3,
    d: f32,
}

impl ClipPlane {
    /// The half-space `normal . p > d` (the normal of any non-zero length); errors unless the
    /// normal is finite and non-zero and `d` finite.
    pub fn new(normal: Vec3, d: f32) -> Result<Self> {
        if normal.is_finite() && normal != Vec3::ZERO && d.is_finite() {
            Ok(ClipPlane { normal, d })
        } else {
            Err(Error::Invalid(format!(
                "a clip plane needs a finite non-zero normal and a finite offset, got {normal} and {d}"
            )))
        }
    }

    /// The plane normal.
    #[must_use]
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// The plane offset.
    #[must_use]
    pub fn d(&self) -> f32 {
        self.d
    }
}

/// One isosurface of a volume: where the reconstructed value crosses `value`, an opaque
/// surface of the scene's material `material` (an index into
/// [`Scene::materials`](crate::scene::Scene::materials)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoSurface {
    /// The iso-value, in the data's units.
    pub value: f32,
    /// The surface material's index in the scene.
    pub material: usize,
    /// The surface's opacity in `(0, 1]`: 1 is opaque (the ray ends there); below 1 the
    /// shaded surface is composited front to back and the ray goes on to the surfaces behind,
    /// and light passing through keeps `1 - opacity`.
    pub opacity: f32,
}

/// How a volume's samples are lit, and what the marchers may assume of it.
///
/// Built with [`VolumeMaterial::new`] (the parameters at their defaults, shared with scene
/// files) and changed by setters that refuse values the marchers cannot use, so a material in
/// hand is always valid.
///
/// ```
/// use volray::color::Rgb;
/// use volray::volume::{ShadowMethod, VolumeMaterial, VolumeShading, DEFAULT_TERMINATION};
///
/// let mut material = VolumeMaterial::new(VolumeShading::PhongShadowed);
/// assert_eq!(material.termination(), DEFAULT_TERMINATION);
/// material.set_shadows(ShadowMethod::Exact)?;
/// material.set_absorption(Rgb::new(0.2, 0.6, 1.0))?;
/// // An opacity that can never be reached would march every ray to the end; refused.
/// assert!(material.set_termination(1.5).is_err());
/// assert!(material.set_shadows(ShadowMethod::Grid { dims: [1, 8, 8] }).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeMaterial {
    shading: VolumeShading,
    mode: VolumeMode,
    isosurfaces: Vec<IsoSurface>,
    iso_normal: IsoNormal,
    phong: PhongParams,
    termination: f32,
    clip: Vec<ClipPlane>,
    crop: Option<Crop>,
    clip_sphere: Option<ClipSphere>,
    jitter: bool,
    preintegrated: bool,
    filter: Filter,
    gradient_opacity: Option<GradientOpacity>,
    cap: bool,
    absorption: Rgb,
    /// `None`: a light grid of the volume's default resolution.
    shadows: Option<ShadowMethod>,
    scatter: ScatterParams,
}

impl Default for VolumeMaterial {
    fn default() -> Self {
        VolumeMaterial::new(VolumeShading::default())
    }
}

impl VolumeMaterial {
    /// `shading` with every parameter at its default: [`PhongParams::default`], termination at
    /// [`DEFAULT_TERMINATION`], no clip planes, grey absorption, shadows from a light grid of
    /// the volume's default resolution, [`ScatterParams::default`].
    #[must_use]
    pub fn new(shading: VolumeShading) -> Self {
        VolumeMaterial {
            shading,
            mode: VolumeMode::Composite,
            isosurfaces: Vec::new(),
            phong: PhongParams::default(),
            termination: DEFAULT_TERMINATION,
            clip: Vec::new(),
            crop: None,
            clip_sphere: None,
            jitter: false,
            preintegrated: false,
            iso_normal: IsoNormal::Smooth,
            filter: Filter::Trilinear,
            gradient_opacity: None,
            cap: false,
            absorption: Rgb::ONE,
            shadows: None,
            scatter: ScatterParams::default(),
        }
    }

    /// The shading model.
    #[must_use]
    pub fn shading(&self) -> VolumeShading {
        self.shading
    }

    /// The Phong/Lambert coefficients.
    #[must_use]
    pub fn phong(&self) -> PhongParams {
        self.phong
    }

    /// The opacity above which a march stops.
    #[must_use]
    pub fn termination(&self) -> f32 {
        self.termination
    }

    /// The cut-away half-spaces.
    #[must_use]
    pub fn clip(&self) -> &[ClipPlane] {
        &self.clip
    }

    /// True when each camera sample offsets the volume's sample grid by its own fraction of a
    /// step (against the rings of a fixed grid; see the render's `spp`).
    #[must_use]
    #[inline]
    pub fn jitter(&self) -> bool {
        self.jitter
    }

    /// True when composited samples take pre-integrated classification: each sample stands
    /// for the segment from the sample before it, its colour and opacity looked up over
    /// (front value, back value) (see `PreintegratedTable`).
    #[must_use]
    #[inline]
    pub fn preintegrated(&self) -> bool {
        self.preintegrated
    }

    /// What a sample of this material depends on besides its own point.
    #[must_use]
    pub(crate) fn sample_reach(&self) -> SampleReach {
        SampleReach::of(self.mode, self.preintegrated)
    }

    /// How values between lattice points are reconstructed.
    #[must_use]
    #[inline]
    pub fn filter(&self) -> Filter {
        self.filter
    }

    /// The gradient opacity curve, if any: each sample's opacity times its factor of the
    /// gradient magnitude (for the camera's rays, shadow rays, light grids and depth; such a
    /// volume takes the reference kernels).
    #[must_use]
    pub fn gradient_opacity(&self) -> Option<&GradientOpacity> {
        self.gradient_opacity.as_ref()
    }

    /// True when the walk must take the reference kernels: a filter other than trilinear, or
    /// a gradient opacity curve (the packets reconstruct trilinear values without gradients).
    #[must_use]
    #[inline]
    pub fn needs_reference_kernels(&self) -> bool {
        self.filter != Filter::Trilinear || self.gradient_opacity.is_some()
    }

    /// True when the cut faces (clip planes, crop faces, the clip sphere) are drawn as
    /// surfaces where they cut the material (see `cap` in docs/scene-format.md).
    #[must_use]
    #[inline]
    pub fn cap(&self) -> bool {
        self.cap
    }

    /// The crop box, if any.
    #[must_use]
    pub fn crop(&self) -> Option<&Crop> {
        self.crop.as_ref()
    }

    /// The clip sphere, if any.
    #[must_use]
    pub fn clip_sphere(&self) -> Option<&ClipSphere> {
        self.clip_sphere.as_ref()
    }

    /// True when a crop box or a clip sphere cuts the volume (so a ray's kept part may be
    /// several pieces).
    #[must_use]
    #[inline]
    pub fn has_cuts(&self) -> bool {
        self.crop.is_some() || self.clip_sphere.is_some()
    }

    /// Per-channel multiplier of the attenuation for light passing through (shadow rays and
    /// light grids).
    #[must_use]
    pub fn absorption(&self) -> Rgb {
        self.absorption
    }

    /// How `PhongShadowed` samples find their light; `None` for a light grid of the volume's
    /// default resolution ([`crate::volume::default_light_grid`]).
    #[must_use]
    pub fn shadows(&self) -> Option<ShadowMethod> {
        self.shadows
    }

    /// The medium's scattering properties, for `Scatter` shading.
    #[must_use]
    pub fn scatter(&self) -> ScatterParams {
        self.scatter
    }

    /// How samples become what a ray sees (compositing unless set).
    #[must_use]
    pub fn mode(&self) -> VolumeMode {
        self.mode
    }

    /// Sets the rendering mode (the scene checks that its integrator renders it, and that an
    /// isosurface volume has iso-values).
    pub fn set_mode(&mut self, mode: VolumeMode) {
        self.mode = mode;
    }

    /// The iso-values an [`VolumeMode::Isosurface`] volume shows, each with its surface
    /// material.
    #[must_use]
    pub fn isosurfaces(&self) -> &[IsoSurface] {
        &self.isosurfaces
    }

    /// Sets the iso-values; errors unless each is finite.
    pub fn set_isosurfaces(&mut self, isosurfaces: Vec<IsoSurface>) -> Result<()> {
        if let Some(bad) = isosurfaces.iter().find(|s| !s.value.is_finite()) {
            return Err(Error::Invalid(format!(
                "iso-value {} is not finite",
                bad.value
            )));
        }
        if let Some(bad) = isosurfaces
            .iter()
            .find(|s| !(s.opacity > 0.0 && s.opacity <= 1.0))
        {
            return Err(Error::Invalid(format!(
                "an isosurface's opacity must be in (0, 1], got {}",
                bad.opacity
            )));
        }
        self.isosurfaces = isosurfaces;
        Ok(())
    }

    /// Sets the shading model (every model is valid with any parameters).
    pub fn set_shading(&mut self, shading: VolumeShading) {
        self.shading = shading;
    }

    /// Sets the Phong/Lambert coefficients; errors unless the weights are finite and `>= 0`
    /// and the exponent finite and `> 0`.
    pub fn set_phong(&mut self, phong: PhongParams) -> Result<()> {
        let weights = [
            ("ambient", phong.ambient),
            ("diffuse", phong.diffuse),
            ("specular", phong.specular),
        ];
        for (name, w) in weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::Invalid(format!(
                    "{name} must be a number >= 0, got {w}"
                )));
            }
        }
        if !(phong.shininess.is_finite() && phong.shininess > 0.0) {
            return Err(Error::Invalid(format!(
                "shininess must be a positive number, got {}",
                phong.shininess
            )));
        }
        self.phong = phong;
        Ok(())
    }

    /// Sets the opacity at which a march stops; errors unless it is in `(0, 1]`.
    pub fn set_termination(&mut self, termination: f32) -> Result<()> {
        if !(termination > 0.0 && termination <= 1.0) {
            return Err(Error::Invalid(format!(
                "termination must be in (0, 1], got {termination}"
            )));
        }
        self.termination = termination;
        Ok(())
    }

    /// Sets the cut-away half-spaces (each valid by construction).
    pub fn set_clip(&mut self, clip: Vec<ClipPlane>) {
        self.clip = clip;
    }

    /// Sets the reconstruction filter (any filter is valid).
    pub fn set_filter(&mut self, filter: Filter) {
        self.filter = filter;
    }

    /// Sets (or removes) the gradient opacity curve (valid by construction).
    pub fn set_gradient_opacity(&mut self, curve: Option<GradientOpacity>) {
        self.gradient_opacity = curve;
    }

    /// Turns the drawing of cut faces on or off.
    pub fn set_cap(&mut self, cap: bool) {
        self.cap = cap;
    }

    /// Which normal shades the isosurfaces.
    #[must_use]
    pub fn iso_normal(&self) -> IsoNormal {
        self.iso_normal
    }

    /// Chooses the normal that shades the isosurfaces.
    pub fn set_iso_normal(&mut self, normal: IsoNormal) {
        self.iso_normal = normal;
    }

    /// Turns pre-integrated classification on or off (composite mode; other modes ignore it).
    pub fn set_preintegrated(&mut self, preintegrated: bool) {
        self.preintegrated = preintegrated;
    }

    /// Turns the jittered sample grid on or off.
    pub fn set_jitter(&mut self, jitter: bool) {
        self.jitter = jitter;
    }

    /// Sets (or removes) the crop box (valid by construction).
    pub fn set_crop(&mut self, crop: Option<Crop>) {
        self.crop = crop;
    }

    /// Sets (or removes) the clip sphere (valid by construction).
    pub fn set_clip_sphere(&mut self, sphere: Option<ClipSphere>) {
        self.clip_sphere = sphere;
    }

    /// Sets the per-channel attenuation multiplier of light passing through; errors unless
    /// every channel is finite and `>= 0`.
    pub fn set_absorption(&mut self, absorption: Rgb) -> Result<()> {
        if !(absorption.is_finite() && absorption.min_element() >= 0.0) {
            return Err(Error::Invalid(format!(
                "absorption must be finite and >= 0, got {absorption}"
            )));
        }
        self.absorption = absorption;
        Ok(())
    }

    /// Sets how `PhongShadowed` samples find their light; errors when a light grid has fewer
    /// than 2 or more than [`MAX_LIGHT_GRID_AXIS`] points on an axis.
    pub fn set_shadows(&mut self, shadows: ShadowMethod) -> Result<()> {
        let ShadowMethod::Grid { dims } = shadows else {
            self.shadows = Some(shadows);
            return Ok(());
        };
        if dims
            .iter()
            .any(|&n| !(2..=MAX_LIGHT_GRID_AXIS).contains(&n))
        {
            return Err(Error::Invalid(format!(
                "a light grid needs 2 to {MAX_LIGHT_GRID_AXIS} points per axis, got {}x{}x{}",
                dims[0], dims[1], dims[2]
            )));
        }
        self.shadows = Some(shadows);
        Ok(())
    }

    /// Sets the scattering properties; errors unless a constant albedo is in `[0, 1]`, `g` in
    /// `(-1, 1)` and the emission finite and `>= 0`.
    pub fn set_scatter(&mut self, scatter: ScatterParams) -> Result<()> {
        if let Albedo::Constant(a) = scatter.albedo
            && !(0.0..=1.0).contains(&a)
        {
            return Err(Error::Invalid(format!("albedo must be in [0, 1], got {a}")));
        }
        if !(scatter.g > -1.0 && scatter.g < 1.0) {
            return Err(Error::Invalid(format!(
                "g must be in (-1, 1), got {}",
                scatter.g
            )));
        }
        if !(scatter.emission.is_finite() && scatter.emission >= 0.0) {
            return Err(Error::Invalid(format!(
                "emission must be a number >= 0, got {}",
                scatter.emission
            )));
        }
        self.scatter = scatter;
        Ok(())
    }
}
