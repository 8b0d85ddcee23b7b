//! Which normal shades an isosurface.

/// The normal of an isosurface hit; a closed set.
///
/// The crossing is a root of the reconstructed field along the ray; its exact normal is that
/// field's gradient. For the trilinear field the exact gradient is the derivative inside the
/// hit's cell, continuous within a cell and not across its faces, so a coarse surface shows
/// its cells as facets of shading; the blended central differences are continuous (smooth
/// shading) and differ from it by the discretisation of the differences. With the tricubic
/// filter both are the B-spline's analytic gradient, which is smooth.
///
/// ```
/// use volray::volume::IsoNormal;
///
/// assert_eq!(IsoNormal::default(), IsoNormal::Smooth);
/// assert_eq!(IsoNormal::parse("analytic"), Some(IsoNormal::Analytic));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum IsoNormal {
    /// The central-difference gradients of the lattice points, blended across the cell.
    #[default]
    Smooth,
    /// The analytic gradient of the reconstructed field at the hit.
    Analytic,
}

impl IsoNormal {
    /// Every choice, with its name in scene files.
    pub const NAMES: [(&'static str, IsoNormal); 2] = [
        ("smooth", IsoNormal::Smooth),
        ("analytic", IsoNormal::Analytic),
    ];

    /// The choice of a scene-file name.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        crate::volume::names::parse(&Self::NAMES, name)
    }

    /// The choice's name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        crate::volume::names::name_of(&Self::NAMES, self, "smooth")
    }
}
