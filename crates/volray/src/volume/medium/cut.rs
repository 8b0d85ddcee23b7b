//! What of a volume is cut away besides its clip planes: a crop box with VTK's region modes,
//! and a clip sphere. Unlike the clip planes these keep a set that need not be convex, so a
//! ray's kept part is a few pieces ([`KeptPieces`]) rather than one interval.

use crate::error::{Error, Result};
use crate::math::{Interval, Ray, Vec3};

/// Which of the 27 regions that the crop box's six planes cut the volume into are kept (VTK's
/// cropping region modes). A region is named by how many of its axes lie between the crop
/// planes: 3 for the central box, 2 for the six boxes on its faces, 1 for the twelve on its
/// edges, 0 for the eight corners.
///
/// ```
/// use volray::volume::CropRegions;
///
/// assert!(CropRegions::Subvolume.keeps(3) && !CropRegions::Subvolume.keeps(2));
/// assert!(CropRegions::Fence.keeps(1) && !CropRegions::Fence.keeps(0));
/// assert_eq!(CropRegions::parse("inverted-cross"), Some(CropRegions::InvertedCross));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CropRegions {
    /// The central box only.
    #[default]
    Subvolume,
    /// Everything but the central box.
    Inverted,
    /// The central box and the six on its faces (a 3D cross).
    Cross,
    /// The cross's complement: the edges and corners.
    InvertedCross,
    /// Every region with an axis between the planes: three orthogonal slabs.
    Fence,
    /// The fence's complement: the eight corners.
    InvertedFence,
}

impl CropRegions {
    /// Every mode, with its name in scene files.
    pub const NAMES: [(&'static str, CropRegions); 6] = [
        ("subvolume", CropRegions::Subvolume),
        ("inverted", CropRegions::Inverted),
        ("cross", CropRegions::Cross),
        ("inverted-cross", CropRegions::InvertedCross),
        ("fence", CropRegions::Fence),
        ("inverted-fence", CropRegions::InvertedFence),
    ];

    /// The mode of a scene-file name.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        crate::volume::names::parse(&Self::NAMES, name)
    }

    /// The mode's name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        crate::volume::names::name_of(&Self::NAMES, self, "subvolume")
    }

    /// Whether a region with `inside` of its three axes between the crop planes is kept.
    #[must_use]
    pub fn keeps(self, inside: u32) -> bool {
        match self {
            CropRegions::Subvolume => inside == 3,
            CropRegions::Inverted => inside < 3,
            CropRegions::Cross => inside >= 2,
            CropRegions::InvertedCross => inside < 2,
            CropRegions::Fence => inside >= 1,
            CropRegions::InvertedFence => inside == 0,
        }
    }
}

/// A crop box: planes at `min` and `max` along each of the volume's own axes (in its local
/// frame, the world frame of a volume without a `transform`) and the regions kept.
///
/// ```
/// use volray::math::Vec3;
/// use volray::volume::{Crop, CropRegions};
///
/// let crop = Crop::new(Vec3::splat(-0.5), Vec3::splat(0.5), CropRegions::Fence)?;
/// assert!(crop.keeps(Vec3::new(0.0, 0.9, 0.9)) && !crop.keeps(Vec3::splat(0.9)));
/// assert!(Crop::new(Vec3::ONE, Vec3::ZERO, CropRegions::Cross).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crop {
    min: Vec3,
    max: Vec3,
    regions: CropRegions,
}

impl Crop {
    /// The crop; errors unless `min` and `max` are finite and `min <= max` on every axis.
    pub fn new(min: Vec3, max: Vec3, regions: CropRegions) -> Result<Self> {
        if !(min.is_finite() && max.is_finite()) {
            return Err(Error::Invalid(format!(
                "the crop planes must be finite, got min {min} and max {max}"
            )));
        }
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            if min[axis] > max[axis] {
                return Err(Error::Invalid(format!(
                    "the crop's min {name} {} is above its max {name} {}",
                    min[axis], max[axis]
                )));
            }
        }
        Ok(Crop { min, max, regions })
    }

    /// The low planes.
    #[must_use]
    pub fn min(&self) -> Vec3 {
        self.min
    }

    /// The high planes.
    #[must_use]
    pub fn max(&self) -> Vec3 {
        self.max
    }

    /// The regions kept.
    #[must_use]
    pub fn regions(&self) -> CropRegions {
        self.regions
    }

    /// Whether the point `p` (local frame) lies in a kept region; a point on a plane counts as
    /// between the planes.
    #[must_use]
    pub fn keeps(&self, p: Vec3) -> bool {
        let inside = (0..3)
            .filter(|&a| self.min[a] <= p[a] && p[a] <= self.max[a])
            .count() as u32;
        self.regions.keeps(inside)
    }
}

/// A clip sphere: what lies inside it is cut away (a spherical cut-away, as clip planes cut
/// away their positive side). In world coordinates.
///
/// ```
/// use volray::math::Vec3;
/// use volray::volume::ClipSphere;
///
/// let sphere = ClipSphere::new(Vec3::ZERO, 0.5)?;
/// assert!(!sphere.keeps(Vec3::new(0.1, 0.0, 0.0)) && sphere.keeps(Vec3::ONE));
/// assert!(ClipSphere::new(Vec3::ZERO, 0.0).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipSphere {
    center: Vec3,
    radius: f32,
}

impl ClipSphere {
    /// The sphere; errors unless the centre is finite and the radius finite and positive.
    pub fn new(center: Vec3, radius: f32) -> Result<Self> {
        if !(center.is_finite() && radius.is_finite() && radius > 0.0) {
            return Err(Error::Invalid(format!(
                "a clip sphere needs a finite centre and a radius > 0, got {center} and {radius}"
            )));
        }
        Ok(ClipSphere { center, radius })
    }

    /// The centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        self.center
    }

    /// The radius.
    #[must_use]
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// Whether `p` lies outside the sphere (on it counts as outside).
    #[must_use]
    pub fn keeps(&self, p: Vec3) -> bool {
        (p - self.center).length_squared() >= self.radius * self.radius
    }

    /// Where `ray` (unit direction) enters and leaves the sphere, if it meets it.
    #[must_use]
    pub fn crossings(&self, ray: &Ray) -> Option<(f32, f32)> {
        let oc = ray.origin - self.center;
        let b = oc.dot(ray.dir);
        let c = oc.length_squared() - self.radius * self.radius;
        let disc = b * b - c;
        // A ray that misses (or grazes) the sphere, or a NaN, cuts nothing.
        if disc.is_nan() || disc <= 0.0 {
            return None;
        }
        let root = disc.sqrt();
        Some((-b - root, -b + root))
    }
}

/// The surface that cut a ray's segment where a kept piece begins: what a cap is drawn on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CutSurface {
    /// A crop plane normal to the volume's local axis `0`, `1` or `2`.
    CropPlane(usize),
    /// The clip sphere.
    Sphere,
}

/// The most pieces a ray's segment can split into: six crop planes and two sphere crossings
/// cut it at most eight times.
const MAX_PIECES: usize = 9;

/// The kept parts of a ray segment, front to back, disjoint and not touching (adjacent kept
/// parts are merged). A fixed array: no allocation per ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeptPieces {
    pieces: [Interval; MAX_PIECES],
    /// The cut each piece begins at (`None`: it begins where the segment does).
    starts: [Option<CutSurface>; MAX_PIECES],
    count: usize,
}

impl KeptPieces {
    /// The whole `segment` (nothing cut), or nothing when it is empty.
    #[must_use]
    pub fn whole(segment: Interval) -> Self {
        let mut kept = KeptPieces {
            pieces: [Interval::EMPTY; MAX_PIECES],
            starts: [None; MAX_PIECES],
            count: 0,
        };
        if !segment.is_empty() {
            kept.pieces[0] = segment;
            kept.count = 1;
        }
        kept
    }

    /// The parts of `segment` of `ray` that `crop` (tested on the ray `local` in the volume's
    /// local frame, the same `t`) and `sphere` keep.
    #[must_use]
    pub fn cut(
        ray: &Ray,
        local: &Ray,
        segment: Interval,
        crop: Option<&Crop>,
        sphere: Option<&ClipSphere>,
    ) -> Self {
        let mut kept = KeptPieces::whole(Interval::EMPTY);
        if segment.is_empty() {
            return kept;
        }
        let mut cuts = [(0.0f32, CutSurface::Sphere); MAX_PIECES - 1];
        let mut n = 0;
        let mut add = |t: f32, surface: CutSurface| {
            if segment.min < t && t < segment.max && n < cuts.len() {
                cuts[n] = (t, surface);
                n += 1;
            }
        };
        if let Some(c) = crop {
            for axis in 0..3 {
                if local.dir[axis] != 0.0 {
                    for plane in [c.min[axis], c.max[axis]] {
                        let t = (plane - local.origin[axis]) / local.dir[axis];
                        add(t, CutSurface::CropPlane(axis));
                    }
                }
            }
        }
        if let Some((t0, t1)) = sphere.and_then(|s| s.crossings(ray)) {
            add(t0, CutSurface::Sphere);
            add(t1, CutSurface::Sphere);
        }
        let cuts = &mut cuts[..n];
        cuts.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let keeps = |t: f32| {
            crop.is_none_or(|c| c.keeps(local.at(t))) && sphere.is_none_or(|s| s.keeps(ray.at(t)))
        };
        let (mut start, mut surface) = (segment.min, None);
        for (end, next) in cuts
            .iter()
            .map(|&(t, s)| (t, Some(s)))
            .chain([(segment.max, None)])
        {
            if end > start && keeps(0.5 * (start + end)) {
                kept.push(Interval::new(start, end), surface);
            }
            (start, surface) = (end, next);
        }
        kept
    }

    /// Appends `piece` (beginning at the cut `start`), merging it with the last piece when
    /// they touch.
    fn push(&mut self, piece: Interval, start: Option<CutSurface>) {
        if self.count > 0 && self.pieces[self.count - 1].max == piece.min {
            self.pieces[self.count - 1].max = piece.max;
        } else if self.count < MAX_PIECES {
            self.pieces[self.count] = piece;
            self.starts[self.count] = start;
            self.count += 1;
        }
    }

    /// The cut each piece begins at, in the order of [`KeptPieces::as_slice`] (`None`: where
    /// the segment begins).
    #[must_use]
    pub fn starts(&self) -> &[Option<CutSurface>] {
        &self.starts[..self.count]
    }

    /// The pieces.
    #[must_use]
    pub fn as_slice(&self) -> &[Interval] {
        &self.pieces[..self.count]
    }

    /// Their total length.
    #[must_use]
    pub fn length(&self) -> f32 {
        self.as_slice().iter().map(Interval::length).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every VTK region mode keeps the regions its bit mask in VTK names (region
    /// `x + 3 y + 9 z`, 1 the middle third of an axis).
    #[test]
    fn region_modes_match_vtk_masks() {
        let masks = [
            (CropRegions::Subvolume, 0x0002000u32),
            (CropRegions::Fence, 0x2ebfeba),
            (CropRegions::InvertedFence, 0x5140145),
            (CropRegions::Cross, 0x0417410),
            (CropRegions::InvertedCross, 0x7be8bef),
            (CropRegions::Inverted, 0x7ffdfff),
        ];
        for (mode, mask) in masks {
            for region in 0..27u32 {
                let inside = [region % 3, region / 3 % 3, region / 9]
                    .iter()
                    .filter(|&&c| c == 1)
                    .count() as u32;
                assert_eq!(
                    mode.keeps(inside),
                    mask >> region & 1 == 1,
                    "{} region {region}",
                    mode.name()
                );
            }
        }
    }

    #[test]
    fn a_ray_through_a_fence_and_a_sphere_keeps_the_right_pieces() {
        let ray = Ray::new(Vec3::new(-2.0, 0.0, 0.0), Vec3::X);
        let segment = Interval::new(1.0, 3.0); // x from -1 to 1
        // The ray runs along y = z = 0, between the y and z planes: kept everywhere by a
        // fence, and by a subvolume only between the x planes.
        let crop = |regions| Crop::new(Vec3::splat(-0.5), Vec3::splat(0.5), regions).unwrap();
        let fence = crop(CropRegions::Fence);
        let all = KeptPieces::cut(&ray, &ray, segment, Some(&fence), None);
        assert_eq!(all.as_slice(), &[segment]);
        let sub = crop(CropRegions::Subvolume);
        let middle = KeptPieces::cut(&ray, &ray, segment, Some(&sub), None);
        assert_eq!(middle.as_slice(), &[Interval::new(1.5, 2.5)]);
        let inverted = crop(CropRegions::Inverted);
        let ends = KeptPieces::cut(&ray, &ray, segment, Some(&inverted), None);
        assert_eq!(
            ends.as_slice(),
            &[Interval::new(1.0, 1.5), Interval::new(2.5, 3.0)]
        );
        assert!((ends.length() - 1.0).abs() < 1e-6);
        // A sphere of radius 0.25 at the origin cuts the middle out of the subvolume.
        let sphere = ClipSphere::new(Vec3::ZERO, 0.25).unwrap();
        let both = KeptPieces::cut(&ray, &ray, segment, Some(&sub), Some(&sphere));
        assert_eq!(
            both.as_slice(),
            &[Interval::new(1.5, 1.75), Interval::new(2.25, 2.5)]
        );
        // Each piece knows the cut it begins at.
        assert_eq!(
            both.starts(),
            &[Some(CutSurface::CropPlane(0)), Some(CutSurface::Sphere)]
        );
        assert_eq!(ends.starts(), &[None, Some(CutSurface::CropPlane(0))]);
        // Nothing kept, and an empty segment.
        let corners = crop(CropRegions::InvertedFence);
        assert!(
            KeptPieces::cut(&ray, &ray, segment, Some(&corners), None)
                .as_slice()
                .is_empty()
        );
        assert!(
            KeptPieces::cut(&ray, &ray, Interval::EMPTY, Some(&sub), None)
                .as_slice()
                .is_empty()
        );
    }
}
