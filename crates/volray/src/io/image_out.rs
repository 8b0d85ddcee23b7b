//! Image writers: 8-bit PNG and float PFM, chosen by extension, always written atomically.

use super::write_atomically;
use crate::error::{Error, Result};
use crate::image::Image;
use std::io::Write;
use std::path::Path;

/// Image file formats volray writes.
///
/// ```
/// use std::path::Path;
/// use volray::io::image_out::ImageFormat;
///
/// assert_eq!(ImageFormat::from_path(Path::new("head.PNG"))?, ImageFormat::Png);
/// assert_eq!(ImageFormat::from_path(Path::new("head.pfm"))?, ImageFormat::Pfm);
/// assert!(ImageFormat::from_path(Path::new("head.jpg")).is_err());
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ImageFormat {
    /// 8-bit RGB PNG.
    Png,
    /// Portable float map: 32-bit float linear RGB.
    Pfm,
}

impl ImageFormat {
    /// The format for `path`'s extension, or an error naming it.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .as_deref()
        {
            Some("png") => Ok(ImageFormat::Png),
            Some("pfm") => Ok(ImageFormat::Pfm),
            _ => Err(Error::Invalid(format!(
                "{}: unknown image format (use .png or .pfm)",
                path.display()
            ))),
        }
    }
}

/// Writes `image` to `path` as PNG (sRGB-encoded when `srgb`, else linear clamped) or PFM
/// (linear float, `srgb` ignored), by the extension.
pub fn write_image(path: &Path, image: &Image, srgb: bool) -> Result<()> {
    match ImageFormat::from_path(path)? {
        #[cfg(feature = "formats")]
        ImageFormat::Png => write_png(path, image, srgb),
        #[cfg(not(feature = "formats"))]
        ImageFormat::Png => {
            let _ = srgb;
            Err(Error::Invalid(format!(
                "{}: this build of volray writes PFM only (the `formats` feature is off)",
                path.display()
            )))
        }
        ImageFormat::Pfm => write_pfm(path, image),
    }
}

#[cfg(feature = "formats")]
fn write_png(path: &Path, image: &Image, srgb: bool) -> Result<()> {
    let bytes = image.to_rgb8(srgb);
    write_atomically(path, |w| {
        let mut encoder = png::Encoder::new(w, image.width(), image.height());
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        if srgb {
            encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&bytes)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    })
}

/// PFM: header `PF\n<w> <h>\n-1.0\n` (negative scale = little-endian), then rows bottom to top.
fn write_pfm(path: &Path, image: &Image) -> Result<()> {
    write_atomically(path, |w| {
        write!(w, "PF\n{} {}\n-1.0\n", image.width(), image.height())?;
        for y in (0..image.height()).rev() {
            for x in 0..image.width() {
                let c = image.get(x, y);
                for v in [c.x, c.y, c.z] {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
        }
        Ok(())
    })
}

/// Reads a PFM file written by [`write_image`] (3 channels, either byte order).
pub fn read_pfm(path: &Path) -> Result<Image> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: &str| Error::data(path, format!("not a colour PFM file: {m}"));
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("short header"));
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1;
    if fields[0] != "PF" {
        return Err(bad("magic is not PF"));
    }
    let w: u32 = fields[1].parse().map_err(|_| bad("width"))?;
    let h: u32 = fields[2].parse().map_err(|_| bad("height"))?;
    let scale: f32 = fields[3].parse().map_err(|_| bad("scale"))?;
    let data = bytes.get(pos..).ok_or_else(|| bad("no data"))?;
    if data.len() != w as usize * h as usize * 12 {
        return Err(bad("data size does not match width and height"));
    }
    let mut image = Image::new(w, h);
    let read = |i: usize| {
        let b: [u8; 4] = data[4 * i..4 * i + 4].try_into().expect("4 bytes");
        if scale < 0.0 {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    for row in 0..h {
        for x in 0..w {
            let i = 3 * (row as usize * w as usize + x as usize);
            image.set(
                x,
                h - 1 - row,
                crate::color::Rgb::new(read(i), read(i + 1), read(i + 2)),
            );
        }
    }
    Ok(image)
}
