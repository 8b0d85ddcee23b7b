//! Screen-space culling: a tile whose rays all miss every volume box is background without
//! tracing its rays (in a scene without surfaces). About half of a typical view's pixels see
//! no volume, and each such ray would still be clipped against every box.

use crate::camera::Camera;
use crate::math::{Aabb, Ray, Vec3};

/// The pixels `[x0, x1) x [y0, y1)` of a `width x height` image, whose rays `camera` casts
/// through their centres.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tile {
    pub x0: u32,
    pub x1: u32,
    pub y0: u32,
    pub y1: u32,
    pub width: u32,
    pub height: u32,
}

impl Tile {
    /// The whole `width x height` image as one tile.
    pub fn whole(width: u32, height: u32) -> Self {
        Tile {
            x0: 0,
            x1: width,
            y0: 0,
            y1: height,
            width,
            height,
        }
    }

    /// The ray through the image point `(px, py)` (pixel units, y down): the render loop's
    /// rays through pixel centres, and the culling test's corner rays.
    pub fn ray(&self, camera: &Camera, px: f32, py: f32) -> Ray {
        let u = 2.0 * px / self.width as f32 - 1.0;
        let v = 1.0 - 2.0 * py / self.height as f32;
        camera.ray(u, v)
    }
}

/// True when every ray of `tile` misses every box of `boxes`.
///
/// The rays through a rectangle of the image fill a pyramid (perspective) or a prism
/// (orthographic) bounded by the four planes through adjacent corner rays. A box lies outside
/// it when all eight of its corners are outside one of those planes, and a convex box outside
/// a half-space is missed by every ray inside it. The rectangle is the tile widened by one
/// pixel on every side, so that the rounding of ray directions (far below a pixel) cannot let
/// a ray of the tile hit a box declared missed. Conservative: a box near a corner of the
/// pyramid may be missed by every ray and still not be declared so.
pub(super) fn tile_misses(camera: &Camera, tile: Tile, boxes: &[Aabb]) -> bool {
    let (u0, u1) = (tile.x0 as f32 - 0.5, tile.x1 as f32 + 0.5);
    let (v0, v1) = (tile.y0 as f32 - 0.5, tile.y1 as f32 + 0.5);
    // The corner rays, in order around the rectangle.
    let corners = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)].map(|(u, v)| tile.ray(camera, u, v));
    let mut sides = [(Vec3::ZERO, Vec3::ZERO); 4];
    for (i, side) in sides.iter_mut().enumerate() {
        let (a, b, opposite) = (corners[i], corners[(i + 1) % 4], corners[(i + 2) % 4]);
        // The plane holding rays a and b (which share an origin or a direction): through a's
        // origin, spanned by a's direction and a point of b.
        let mut normal = a.dir.cross(b.origin + b.dir - a.origin);
        // Oriented so that the rays of the tile (the opposite corner's) are on its positive side.
        let inside = normal.dot(opposite.origin + opposite.dir - a.origin);
        if inside == 0.0 || inside.is_nan() {
            return false;
        }
        if inside < 0.0 {
            normal = -normal;
        }
        *side = (normal, a.origin);
    }
    boxes.iter().all(|b| {
        sides.iter().any(|&(normal, origin)| {
            (0..8).all(|k| {
                let corner = Vec3::new(
                    if k & 1 == 0 { b.min.x } else { b.max.x },
                    if k & 2 == 0 { b.min.y } else { b.max.y },
                    if k & 4 == 0 { b.min.z } else { b.max.z },
                );
                normal.dot(corner - origin) < 0.0
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Interval;

    /// Every ray of every tile declared missed misses every box (traced pixel by pixel), for
    /// perspective and orthographic cameras and boxes in and out of view; and tiles are
    /// declared missed (the test is not vacuous) and kept (not all of them).
    #[test]
    fn declared_misses_are_misses() {
        let boxes = [
            Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0)),
            Aabb::new(Vec3::new(2.5, 0.2, -0.5), Vec3::new(3.0, 1.7, 0.4)),
        ];
        let eye = Vec3::new(0.5, -1.5, 9.0);
        let cameras = [
            Camera::perspective(eye, Vec3::ZERO, Vec3::Y, 35.0, 1.25).unwrap(),
            Camera::perspective(eye, Vec3::new(4.0, 3.0, 0.0), Vec3::Y, 50.0, 1.25).unwrap(),
            Camera::orthographic(eye, Vec3::ZERO, Vec3::Y, 7.0, 1.25).unwrap(),
        ];
        let (width, height) = (80, 64);
        let (mut culled, mut kept) = (0, 0);
        for camera in &cameras {
            for y0 in (0..height).step_by(8) {
                for x0 in (0..width).step_by(8) {
                    let tile = Tile {
                        x0,
                        x1: (x0 + 8).min(width),
                        y0,
                        y1: (y0 + 8).min(height),
                        width,
                        height,
                    };
                    if !tile_misses(camera, tile, &boxes) {
                        kept += 1;
                        continue;
                    }
                    culled += 1;
                    for y in tile.y0..tile.y1 {
                        for x in tile.x0..tile.x1 {
                            let ray = tile.ray(camera, x as f32 + 0.5, y as f32 + 0.5);
                            for b in &boxes {
                                let hit = b.clip(&ray, Interval::POSITIVE);
                                assert!(hit.is_empty(), "pixel ({x}, {y}) hits {b:?}");
                            }
                        }
                    }
                }
            }
        }
        assert!(culled > 30 && kept > 30, "culled {culled}, kept {kept}");
    }
}
