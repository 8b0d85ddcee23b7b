//! A brick's partial image: per pixel the colour its volume adds (premultiplied, as if nothing
//! lay in front) and the transmittance through it, composited with another brick's by the
//! "over" operator, and sent between ranks as little-endian `f32` quadruples.

use crate::color::Rgb;
use crate::error::{Error, Result};
use std::ops::Range;

/// Bytes per pixel on the wire: red, green, blue, transmittance.
pub(super) const PIXEL_BYTES: usize = 16;

/// Colour and transmittance per pixel, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct PartialImage {
    /// Premultiplied colour seen through this part, without the background.
    pub color: Vec<Rgb>,
    /// Transmittance through this part: 1 where it holds nothing, 0 where the ray terminated.
    pub transmittance: Vec<f32>,
}

impl PartialImage {
    /// `pixels` pixels of nothing: no colour, full transmittance.
    #[must_use]
    pub fn empty(pixels: usize) -> Self {
        PartialImage {
            color: vec![Rgb::ZERO; pixels],
            transmittance: vec![1.0; pixels],
        }
    }

    /// The number of pixels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.color.len()
    }

    /// True for an image of no pixels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.color.is_empty()
    }

    /// Adds `other`'s colour and transmittance pixel by pixel (the images of a pixel's
    /// samples, summed to be averaged).
    pub(super) fn add(&mut self, other: &PartialImage) {
        for (a, b) in self.color.iter_mut().zip(&other.color) {
            *a += *b;
        }
        for (a, b) in self.transmittance.iter_mut().zip(&other.transmittance) {
            *a += *b;
        }
    }

    /// Scales every pixel's colour and transmittance by `s`.
    pub(super) fn scale(&mut self, s: f32) {
        self.color.iter_mut().for_each(|c| *c *= s);
        self.transmittance.iter_mut().for_each(|t| *t *= s);
    }

    /// The pixels `range` as bytes.
    pub(super) fn encode(&self, range: Range<usize>) -> Vec<u8> {
        let mut out = Vec::with_capacity(range.len() * PIXEL_BYTES);
        for i in range {
            let c = self.color[i];
            for v in [c.x, c.y, c.z, self.transmittance[i]] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// Pixels `range` of an image sent by `from` as bytes, composited over (`front` true) or
    /// under this one's.
    pub(super) fn composite_bytes(
        &mut self,
        range: Range<usize>,
        bytes: &[u8],
        front: bool,
        from: usize,
    ) -> Result<()> {
        if bytes.len() != range.len() * PIXEL_BYTES {
            return Err(Error::Invalid(format!(
                "rank {from} sent {} bytes for {} pixels ({} expected)",
                bytes.len(),
                range.len(),
                range.len() * PIXEL_BYTES
            )));
        }
        for (i, px) in range.zip(bytes.chunks_exact(PIXEL_BYTES)) {
            let f = |k: usize| {
                let b: [u8; 4] = px[4 * k..4 * k + 4].try_into().unwrap_or([0; 4]);
                f32::from_le_bytes(b)
            };
            let (c, t) = (Rgb::new(f(0), f(1), f(2)), f(3));
            let (mine_c, mine_t) = (self.color[i], self.transmittance[i]);
            (self.color[i], self.transmittance[i]) = if front {
                over((c, t), (mine_c, mine_t))
            } else {
                over((mine_c, mine_t), (c, t))
            };
        }
        Ok(())
    }
}

/// `front` over `back`: what one march through both gives, front to back.
#[inline]
pub(super) fn over(front: (Rgb, f32), back: (Rgb, f32)) -> (Rgb, f32) {
    (front.0 + back.0 * front.1, front.1 * back.1)
}
