//! How a volume sample is lit.

/// The per-volume shading model; a closed set. The default, for volumes built in code and in
/// scene files alike, is [`VolumeShading::Phong`].
///
/// ```
/// use volray::volume::VolumeShading;
///
/// assert_eq!(VolumeShading::default(), VolumeShading::Phong);
/// assert!(VolumeShading::Lambert.is_lit() && !VolumeShading::Emission.is_lit());
/// assert!(!VolumeShading::Lambert.has_specular());
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum VolumeShading {
    /// The transfer-function colour as emitted light; no normals, no lights.
    Emission,
    /// `c * (ambient + diffuse * sum(max(0, n . l) * light))`.
    Lambert,
    /// Lambert plus `specular * sum(max(0, r . v)^shininess * light)`.
    #[default]
    Phong,
    /// Phong with self-shadowing: each light's colour is scaled by the light that reaches the
    /// sample through this volume, the other volumes and the surfaces (see [`ShadowMethod`]).
    PhongShadowed,
    /// A participating medium, path traced: `sigma_t` from the transfer function's attenuation,
    /// scattering by [`ScatterParams`]. A scene with such a volume is rendered by the path tracer.
    Scatter,
}

impl VolumeShading {
    /// True when samples are lit by the lights (they need gradients).
    #[must_use]
    pub fn is_lit(self) -> bool {
        !matches!(self, VolumeShading::Emission | VolumeShading::Scatter)
    }

    /// True when the model has a specular term.
    #[must_use]
    pub fn has_specular(self) -> bool {
        matches!(self, VolumeShading::Phong | VolumeShading::PhongShadowed)
    }
}

/// How [`VolumeShading::PhongShadowed`] finds the light reaching a sample.
///
/// ```
/// use volray::volume::{ShadowMethod, VolumeMaterial, VolumeShading};
///
/// let mut material = VolumeMaterial::new(VolumeShading::PhongShadowed);
/// // A coarser grid than the default: cheaper to build, softer shadows.
/// material.set_shadows(ShadowMethod::Grid { dims: [32, 32, 32] })?;
/// assert_eq!(material.shadows(), Some(ShadowMethod::Grid { dims: [32, 32, 32] }));
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ShadowMethod {
    /// One shadow ray per sample and light, marched like a primary ray: the reference.
    Exact,
    /// A precomputed grid per light of the transmittance from its points to the light (a
    /// "shadow volume"), interpolated trilinearly; rebuilt when the light, the transfer function
    /// or the scene changes.
    Grid {
        /// Grid points per axis (at least 2), spanning the volume box.
        dims: [usize; 3],
    },
}

/// Phong coefficients of a volume (scalars, as in VTK's volume property).
///
/// ```
/// use volray::volume::{PhongParams, VolumeMaterial, VolumeShading};
///
/// let matte = PhongParams { specular: 0.0, ..PhongParams::default() };
/// let mut material = VolumeMaterial::new(VolumeShading::Phong);
/// material.set_phong(matte)?;
/// assert_eq!(material.phong().diffuse, PhongParams::default().diffuse);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhongParams {
    /// Ambient weight: the sample keeps `ambient * c` with no light at all.
    pub ambient: f32,
    /// Diffuse weight.
    pub diffuse: f32,
    /// Specular weight (white highlights).
    pub specular: f32,
    /// Phong exponent.
    pub shininess: f32,
}

impl Default for PhongParams {
    fn default() -> Self {
        PhongParams {
            ambient: 0.2,
            diffuse: 0.7,
            specular: 0.3,
            shininess: 20.0,
        }
    }
}

/// Where a scattering medium's albedo comes from.
///
/// ```
/// use volray::volume::{Albedo, ScatterParams};
///
/// // Coloured smoke: each channel scatters as much as the transfer function's colour says.
/// let smoke = ScatterParams { albedo: Albedo::FromColor, ..ScatterParams::default() };
/// assert_eq!(ScatterParams::default().albedo, Albedo::Constant(0.9));
/// assert_ne!(smoke.albedo, ScatterParams::default().albedo);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Albedo {
    /// The same single-scattering albedo `sigma_s / sigma_t` everywhere, in [0, 1].
    Constant(f32),
    /// The transfer function's colour at the sample, per channel.
    FromColor,
}

/// A participating medium (pbrt-v4 chapter 11): extinction `sigma_t = density_scale *
/// attenuation(value)`, scattering `sigma_s = albedo * sigma_t`, Henyey-Greenstein phase.
///
/// ```
/// use volray::volume::{ScatterParams, VolumeMaterial, VolumeShading};
///
/// let mut cloud = VolumeMaterial::new(VolumeShading::Scatter);
/// cloud.set_scatter(ScatterParams { g: 0.8, ..ScatterParams::default() })?; // forward scattering
/// assert!(cloud.set_scatter(ScatterParams { g: 1.0, ..ScatterParams::default() }).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatterParams {
    /// Single-scattering albedo.
    pub albedo: Albedo,
    /// Henyey-Greenstein asymmetry `g` in (-1, 1).
    pub g: f32,
    /// Emitted radiance per unit `sigma_a`, times the transfer-function colour (0: none).
    pub emission: f32,
}

impl Default for ScatterParams {
    fn default() -> Self {
        ScatterParams {
            albedo: Albedo::Constant(0.9),
            g: 0.0,
            emission: 0.0,
        }
    }
}
