//! How a volume's samples along a ray become what the ray sees: composited (emission and
//! absorption, the default), or projected to one value (maximum, minimum or mean) that the
//! transfer function then maps.

/// A volume's rendering mode; a closed set.
///
/// The projections take the maximum, minimum or mean of the reconstructed value over the ray's
/// samples inside the volume (after clip planes), on the same sample grid as compositing. The
/// transfer function maps that value `v` to a colour `c(v)` and an attenuation `mu(v)`; the
/// volume then shows as a layer of colour `c(v)` and opacity `1 - exp(-mu(v) * L)`, where `L`
/// is the length of the ray inside the volume, composited over what lies behind: as if the
/// whole chord held the projected value. So a constant volume looks the same in every mode
/// (with emission shading), and a transfer function opaque for every value gives each pixel
/// the colour of its projected value. Projections are not lit.
///
/// ```
/// use volray::volume::VolumeMode;
///
/// assert_eq!(VolumeMode::default(), VolumeMode::Composite);
/// assert!(VolumeMode::Mip.is_projection() && !VolumeMode::Composite.is_projection());
/// assert_eq!(VolumeMode::parse("minip"), Some(VolumeMode::Minip));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum VolumeMode {
    /// Front-to-back emission and absorption with the volume's shading.
    #[default]
    Composite,
    /// Maximum intensity projection.
    Mip,
    /// Minimum intensity projection.
    Minip,
    /// The mean of the samples.
    Average,
    /// Opaque surfaces where the reconstructed value crosses the material's iso-values
    /// ([`VolumeMaterial::isosurfaces`](crate::volume::VolumeMaterial::isosurfaces)), shaded
    /// with surface materials and lit like any surface.
    Isosurface,
}

impl VolumeMode {
    /// Every mode, with its name in scene files.
    pub const NAMES: [(&'static str, VolumeMode); 5] = [
        ("composite", VolumeMode::Composite),
        ("mip", VolumeMode::Mip),
        ("minip", VolumeMode::Minip),
        ("average", VolumeMode::Average),
        ("isosurface", VolumeMode::Isosurface),
    ];

    /// The mode of a scene-file name.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        crate::volume::names::parse(&Self::NAMES, name)
    }

    /// The mode's name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        crate::volume::names::name_of(&Self::NAMES, self, "composite")
    }

    /// True for the projections (one value per ray).
    #[must_use]
    pub fn is_projection(self) -> bool {
        match self {
            VolumeMode::Composite | VolumeMode::Isosurface => false,
            VolumeMode::Mip | VolumeMode::Minip | VolumeMode::Average => true,
        }
    }
}
