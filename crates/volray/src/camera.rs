//! Layer 2: cameras turn a pixel position into a primary ray.

use crate::math::{Ray, Vec3};

/// A camera frame: the eye and an orthonormal basis (`right`, `up`, `forward`).
#[derive(Clone, Copy, Debug)]
struct Frame {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
    /// The point looked at and the approximate up direction given, kept so the camera can
    /// be turned about them ([`Camera::orbited`]).
    lookat: Vec3,
    up_hint: Vec3,
}

impl Frame {
    /// The frame looking from `eye` at `lookat`, with `up` as the approximate up direction.
    /// `None` when the view direction is zero or parallel to `up`.
    fn look_at(eye: Vec3, lookat: Vec3, up_hint: Vec3) -> Option<Frame> {
        let forward = (lookat - eye).try_normalize()?;
        let right = forward.cross(up_hint).try_normalize()?;
        let up = right.cross(forward);
        Some(Frame {
            eye,
            right,
            up,
            forward,
            lookat,
            up_hint,
        })
    }
}

/// The projection of a camera; a closed set.
#[derive(Clone, Copy, Debug)]
enum Projection {
    /// `tan(fov / 2)`: half the image plane height at distance 1.
    Perspective { tan_half_fov: f32 },
    /// Half the visible height in world units.
    Orthographic { half_height: f32 },
}

/// A pinhole perspective or an orthographic camera.
///
/// ```
/// use volray::camera::Camera;
/// use volray::math::Vec3;
///
/// let camera = Camera::perspective(Vec3::new(0.0, -3.0, 0.0), Vec3::ZERO, Vec3::Z, 40.0, 1.0)
///     .expect("eye and lookat differ, up is not along the view");
/// let ray = camera.ray(0.0, 0.0); // the image centre
/// assert!((ray.dir - Vec3::Y).length() < 1e-6);
/// assert!(Camera::perspective(Vec3::ZERO, Vec3::ZERO, Vec3::Z, 40.0, 1.0).is_none());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    frame: Frame,
    projection: Projection,
    aspect: f32,
}

impl Camera {
    /// A perspective camera with vertical field of view `fov_degrees` in (0, 180) and
    /// `aspect = width / height`. `None` for a degenerate view (see [`Camera::orthographic`]).
    #[must_use]
    pub fn perspective(
        eye: Vec3,
        lookat: Vec3,
        up: Vec3,
        fov_degrees: f32,
        aspect: f32,
    ) -> Option<Self> {
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return None;
        }
        let tan_half_fov = (0.5 * fov_degrees.to_radians()).tan();
        Some(Camera {
            frame: Frame::look_at(eye, lookat, up)?,
            projection: Projection::Perspective { tan_half_fov },
            aspect,
        })
    }

    /// An orthographic camera showing `height` world units vertically. `None` when `height` is
    /// not positive, `eye == lookat`, or `up` is parallel to the view direction.
    #[must_use]
    pub fn orthographic(
        eye: Vec3,
        lookat: Vec3,
        up: Vec3,
        height: f32,
        aspect: f32,
    ) -> Option<Self> {
        if height.is_nan() || height <= 0.0 {
            return None;
        }
        Some(Camera {
            frame: Frame::look_at(eye, lookat, up)?,
            projection: Projection::Orthographic {
                half_height: 0.5 * height,
            },
            aspect,
        })
    }

    /// The camera turned by `degrees` about the line through the point it looks at along the
    /// up direction it was given (right-handed): one frame of a turntable. The lookat point
    /// and the up direction stay.
    ///
    /// ```
    /// use volray::camera::Camera;
    /// use volray::math::Vec3;
    ///
    /// let c = Camera::perspective(Vec3::new(0.0, -4.0, 1.0), Vec3::ZERO, Vec3::Z, 30.0, 1.0).unwrap();
    /// let quarter = c.orbited(90.0);
    /// assert!((quarter.eye() - Vec3::new(4.0, 0.0, 1.0)).length() < 1e-5);
    /// assert!((c.orbited(360.0).eye() - c.eye()).length() < 1e-5);
    /// ```
    #[must_use]
    pub fn orbited(&self, degrees: f32) -> Self {
        let f = self.frame;
        let axis = f.up_hint.normalize_or_zero();
        let turn = crate::math::Quat::from_axis_angle(axis, degrees.to_radians());
        let eye = f.lookat + turn * (f.eye - f.lookat);
        // A rotation about the up direction keeps the view direction off it, so the frame
        // exists; the fallback keeps the camera as it was should rounding say otherwise.
        let frame = Frame::look_at(eye, f.lookat, f.up_hint).unwrap_or(f);
        Camera { frame, ..*self }
    }

    /// The same camera for an image of aspect ratio `aspect = width / height`.
    #[must_use]
    pub fn with_aspect(self, aspect: f32) -> Self {
        Camera { aspect, ..self }
    }

    /// The eye position (also the headlight position).
    #[must_use]
    pub fn eye(&self) -> Vec3 {
        self.frame.eye
    }

    /// The viewing direction (unit length): the centre ray's, and every ray's when
    /// orthographic.
    #[must_use]
    pub fn forward(&self) -> Vec3 {
        self.frame.forward
    }

    /// True for an orthographic camera, whose rays are parallel.
    #[must_use]
    pub fn is_orthographic(&self) -> bool {
        matches!(self.projection, Projection::Orthographic { .. })
    }

    /// The ray through the film point `(u, v)`, both in `[-1, 1]`, `u` to the right and `v` up.
    #[must_use]
    pub fn ray(&self, u: f32, v: f32) -> Ray {
        let f = &self.frame;
        match self.projection {
            Projection::Perspective { tan_half_fov } => {
                let dir = f.forward
                    + (u * self.aspect * tan_half_fov) * f.right
                    + (v * tan_half_fov) * f.up;
                Ray::new(f.eye, dir)
            }
            Projection::Orthographic { half_height } => {
                let origin =
                    f.eye + (u * self.aspect * half_height) * f.right + (v * half_height) * f.up;
                Ray::new(origin, f.forward)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_lookat() {
        let cam =
            Camera::perspective(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 40.0, 1.5).unwrap();
        let r = cam.ray(0.0, 0.0);
        assert!((r.dir - -Vec3::Z).length() < 1e-6);
        // The top edge of the film is fov/2 above the axis.
        let top = cam.ray(0.0, 1.0);
        assert!((top.dir.angle_between(r.dir).to_degrees() - 20.0).abs() < 1e-3);
    }

    #[test]
    fn orthographic_rays_are_parallel_and_span_height() {
        let cam =
            Camera::orthographic(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y, 4.0, 1.0).unwrap();
        let a = cam.ray(0.0, 1.0);
        let b = cam.ray(0.0, -1.0);
        assert_eq!(a.dir, b.dir);
        assert!(((a.origin - b.origin).length() - 4.0).abs() < 1e-5);
    }

    #[test]
    fn degenerate_views_are_refused() {
        assert!(Camera::perspective(Vec3::ZERO, Vec3::ZERO, Vec3::Y, 40.0, 1.0).is_none());
        assert!(Camera::perspective(Vec3::ZERO, Vec3::Y, Vec3::Y, 40.0, 1.0).is_none());
        assert!(Camera::perspective(Vec3::Z, Vec3::ZERO, Vec3::Y, 180.0, 1.0).is_none());
        assert!(Camera::orthographic(Vec3::Z, Vec3::ZERO, Vec3::Y, 0.0, 1.0).is_none());
    }
}
