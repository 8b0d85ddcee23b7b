//! How a volume sample is lit.

/// The per-volume shading model; a closed set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeShading {
    /// The transfer-function colour as emitted light; no normals, no lights.
    Emission,
    /// `c * (ambient + diffuse * sum(max(0, n . l) * light))`.
    Lambert,
    /// Lambert plus `specular * sum(max(0, r . v)^shininess * light)`.
    Phong,
}

/// Phong coefficients of a volume (scalars, as in VTK's volume property).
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
