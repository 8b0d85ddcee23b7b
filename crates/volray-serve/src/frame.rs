//! A rendered image as the page receives it: a little-endian `u32` header length, the JSON
//! [`FrameHeader`], then the image as JPEG (frames while moving, partial passes: small and
//! fast) or PNG (the final frame: the exact 8-bit pixels `volray render` writes).

use crate::protocol::FrameHeader;
use std::time::Instant;
use volray::image::Image;
use volray::io::image_out::{PngCompression, encode_png};

/// JPEG quality of the frames sent while moving.
const JPEG_QUALITY: u8 = 85;

/// How a frame's image is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Lossy, for frames that are soon replaced.
    Jpeg,
    /// Lossless, for the final frame.
    Png,
}

/// What the renderer tells about a frame.
#[derive(Clone, Copy, Debug)]
pub struct Header {
    /// The view's number.
    pub seq: u64,
    /// `draft`, `pass` or `final`.
    pub quality: &'static str,
    /// Milliseconds the render took.
    pub render_ms: f64,
    /// Volume samples taken.
    pub samples: u64,
    /// Samples per pixel.
    pub spp: u32,
}

/// The bytes of one binary WebSocket message carrying `image`, sRGB-encoded when `srgb`.
pub fn encode_frame(image: &Image, srgb: bool, encoding: Encoding, header: Header) -> Vec<u8> {
    let start = Instant::now();
    let (width, height) = (image.width(), image.height());
    let mut body = Vec::new();
    let format = match encoding {
        Encoding::Png => {
            // Writing into a vector fails only if the encoder refuses the image, which has a
            // valid size by construction; an empty body then shows as a broken frame.
            let _ = encode_png(&mut body, image, srgb, PngCompression::Fast);
            "png"
        }
        Encoding::Jpeg => {
            let rgb = image.to_rgb8(srgb);
            let encoder = jpeg_encoder::Encoder::new(&mut body, JPEG_QUALITY);
            // JPEG sides are at most 65535; images are capped far below (protocol::MAX_SIDE).
            let _ = encoder.encode(
                &rgb,
                width as u16,
                height as u16,
                jpeg_encoder::ColorType::Rgb,
            );
            "jpeg"
        }
    };
    let header = FrameHeader {
        seq: header.seq,
        quality: header.quality,
        format,
        width,
        height,
        render_ms: header.render_ms,
        encode_ms: start.elapsed().as_secs_f64() * 1e3,
        samples: header.samples,
        spp: header.spp,
    };
    let json = serde_json::to_vec(&header).unwrap_or_default();
    let mut frame = Vec::with_capacity(4 + json.len() + body.len());
    frame.extend_from_slice(&(json.len() as u32).to_le_bytes());
    frame.extend_from_slice(&json);
    frame.extend_from_slice(&body);
    frame
}
