//! Image writers: 8-bit PNG (RGB, or RGBA with straight alpha), float PFM and OpenEXR (float
//! RGB, premultiplied alpha and depth as `A` and `Z`), chosen by extension, always written
//! atomically; depth images on their own (OpenEXR `Z` or grey PFM).

use super::write_atomically;
use crate::error::{Error, Result};
use crate::image::{Channels, Image};
use std::io::Write;
use std::path::Path;

/// How hard PNG output is compressed: a speed against file size choice that never changes
/// the pixels. Measured on 512x512 renders (`docs/performance.md`): `Fast` encodes in about a
/// millisecond, 20 to 25 times faster than `Balanced`, for files 6 to 50% larger; `Smallest`
/// takes 2.5 to 3.5 times `Balanced` for 1 to 5% less.
///
/// ```
/// use volray::io::image_out::PngCompression;
///
/// assert_eq!(PngCompression::default(), PngCompression::Fast);
/// assert_eq!(PngCompression::parse("smallest"), Some(PngCompression::Smallest));
/// assert_eq!(PngCompression::parse("zip"), None);
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PngCompression {
    /// A deflate tuned for images (fdeflate): as fast as writing the bytes, the default.
    #[default]
    Fast,
    /// zlib's usual level: a render's time or more to encode.
    Balanced,
    /// The smallest file the encoder makes, slowest.
    Smallest,
}

impl PngCompression {
    /// The names and levels, as the command line and docs spell them.
    pub const NAMES: [(&'static str, PngCompression); 3] = [
        ("fast", PngCompression::Fast),
        ("balanced", PngCompression::Balanced),
        ("smallest", PngCompression::Smallest),
    ];

    /// The level named `name`.
    #[must_use]
    pub fn parse(name: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, c)| *c)
    }
}

/// Image file formats volray writes.
///
/// ```
/// use std::path::Path;
/// use volray::io::image_out::ImageFormat;
///
/// assert_eq!(ImageFormat::from_path(Path::new("head.PNG"))?, ImageFormat::Png);
/// assert_eq!(ImageFormat::from_path(Path::new("head.pfm"))?, ImageFormat::Pfm);
/// assert_eq!(ImageFormat::from_path(Path::new("head.exr"))?, ImageFormat::Exr);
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
    /// OpenEXR: 32-bit float linear RGB, with the film's alpha (`A`, the colour premultiplied
    /// by it, as OpenEXR defines) and depth (`Z`) when it keeps them; ZIP compressed.
    Exr,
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
            Some("exr") => Ok(ImageFormat::Exr),
            _ => Err(Error::Invalid(format!(
                "{}: unknown image format (use .png, .exr or .pfm)",
                path.display()
            ))),
        }
    }

    /// Checks that this format stores a film with `channels`, naming `path`: PFM has no alpha
    /// (PNG and OpenEXR do); a depth channel goes to OpenEXR output, or to a depth image of its
    /// own ([`write_depth`]) beside any other format.
    pub fn check_channels(self, path: &Path, channels: Channels) -> Result<()> {
        match self {
            ImageFormat::Pfm if channels.alpha => Err(Error::Invalid(format!(
                "{}: PFM stores no alpha; write .png or .exr for an image with alpha",
                path.display()
            ))),
            ImageFormat::Png | ImageFormat::Pfm | ImageFormat::Exr => Ok(()),
        }
    }
}

/// Writes `image` to `path` by the extension: PNG (sRGB-encoded when `srgb`, else linear
/// clamped; RGBA with straight alpha when the film keeps alpha), PFM (linear float RGB) or
/// OpenEXR (linear float; `srgb` ignored by both). A film's depth is written only by OpenEXR.
/// Errors when the format cannot store the film's alpha ([`ImageFormat::check_channels`]).
pub fn write_image(path: &Path, image: &Image, srgb: bool) -> Result<()> {
    write_image_with(path, image, srgb, PngCompression::default())
}

/// [`write_image`] with PNG files compressed at `png` (other formats ignore it).
pub fn write_image_with(path: &Path, image: &Image, srgb: bool, png: PngCompression) -> Result<()> {
    let format = ImageFormat::from_path(path)?;
    format.check_channels(path, image.channels())?;
    match format {
        #[cfg(feature = "formats")]
        ImageFormat::Png => write_png(path, image, srgb, png),
        #[cfg(feature = "formats")]
        ImageFormat::Exr => write_exr(path, image, true),
        #[cfg(not(feature = "formats"))]
        ImageFormat::Png | ImageFormat::Exr => {
            let _ = (srgb, png);
            Err(without_formats(path))
        }
        ImageFormat::Pfm => write_pfm(path, image),
    }
}

/// Writes the film's depth channel to `path` on its own: OpenEXR with one `Z` channel, or a
/// grey PFM (`Pf`). Pixels whose ray met nothing hold `+inf` in both. Errors when the image keeps
/// no depth or the extension is neither.
pub fn write_depth(path: &Path, image: &Image) -> Result<()> {
    let Some(depth) = image.depth() else {
        return Err(Error::Invalid(format!(
            "{}: the image keeps no depth channel",
            path.display()
        )));
    };
    match ImageFormat::from_path(path)? {
        #[cfg(feature = "formats")]
        ImageFormat::Exr => write_exr(path, image, false),
        #[cfg(not(feature = "formats"))]
        ImageFormat::Exr => Err(without_formats(path)),
        ImageFormat::Pfm => write_atomically(path, |w| {
            write!(w, "Pf\n{} {}\n-1.0\n", image.width(), image.height())?;
            let width = image.width() as usize;
            for row in depth.chunks(width.max(1)).rev() {
                for v in row {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
            Ok(())
        }),
        ImageFormat::Png => Err(Error::Invalid(format!(
            "{}: a depth image is written as .exr or .pfm (float distances)",
            path.display()
        ))),
    }
}

#[cfg(not(feature = "formats"))]
fn without_formats(path: &Path) -> Error {
    Error::Invalid(format!(
        "{}: this build of volray writes PFM only (the `formats` feature is off)",
        path.display()
    ))
}

/// OpenEXR: the colour as `R`, `G`, `B` (when `color`), with `A` and `Z` for the channels the
/// film keeps (only `Z` when not `color`), 32-bit float, ZIP compressed (lossless).
#[cfg(feature = "formats")]
fn write_exr(path: &Path, image: &Image, color: bool) -> Result<()> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Layer, LayerAttributes, SmallVec,
        WritableImage,
    };
    let pixels = image.pixels();
    let mut channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    let channel = |name: &str, values: Vec<f32>| AnyChannel::new(name, FlatSamples::F32(values));
    if color {
        channels.push(channel("R", pixels.iter().map(|c| c.x).collect()));
        channels.push(channel("G", pixels.iter().map(|c| c.y).collect()));
        channels.push(channel("B", pixels.iter().map(|c| c.z).collect()));
        if let Some(alpha) = image.alpha() {
            channels.push(channel("A", alpha.to_vec()));
        }
    }
    if let Some(depth) = image.depth() {
        channels.push(channel("Z", depth.to_vec()));
    }
    let size = (image.width() as usize, image.height() as usize);
    let attributes = LayerAttributes {
        software_name: Some("volray".into()),
        ..LayerAttributes::default()
    };
    let layer = Layer::new(
        size,
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let exr_image = exr::prelude::Image::from_layer(layer);
    write_atomically(path, |w| {
        exr_image
            .write()
            .to_buffered(w)
            .map_err(|e| std::io::Error::other(e.to_string()))
    })
}

/// Reads an OpenEXR file written by [`write_image`] or [`write_depth`]: its first layer's `R`,
/// `G`, `B` channels (black when absent), and `A` and `Z` as the film's alpha and depth when
/// present. The header's size is checked against the memory the process may use before any
/// pixel is read. Errors name the file.
#[cfg(feature = "formats")]
pub fn read_exr(path: &Path) -> Result<Image> {
    use exr::prelude::{ReadChannels, ReadLayers};
    let bad =
        |e: exr::error::Error| Error::data(path, format!("not an OpenEXR file volray reads: {e}"));
    let meta = exr::meta::MetaData::read_from_file(path, false).map_err(bad)?;
    let header = meta
        .headers
        .first()
        .ok_or_else(|| Error::data(path, "no layer"))?;
    let (w, h) = (header.layer_size.0 as u64, header.layer_size.1 as u64);
    // The decoded channels as f32, and the image built from them (colour, alpha, depth).
    let per_pixel = 4 * header.channels.list.len() as u64 + 20;
    super::memory::check_working_memory(w.saturating_mul(h).saturating_mul(per_pixel), || {
        format!("{}: an OpenEXR image of {w}x{h} needs", path.display())
    })?;
    let exr_image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(bad)?;
    let layer = &exr_image.layer_data;
    let (width, height) = (layer.size.0, layer.size.1);
    let find = |name: &str| {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name == *name)
            .map(|c| c.sample_data.values_as_f32().collect::<Vec<f32>>())
    };
    let (alpha, depth) = (find("A"), find("Z"));
    let channels = Channels {
        alpha: alpha.is_some(),
        depth: depth.is_some(),
    };
    let (w, h) = (
        u32::try_from(width).map_err(|_| Error::data(path, "width"))?,
        u32::try_from(height).map_err(|_| Error::data(path, "height"))?,
    );
    let mut image = Image::with_channels(w, h, channels);
    let rgb = [find("R"), find("G"), find("B")];
    for (i, p) in image.pixels_mut().iter_mut().enumerate() {
        for (axis, values) in rgb.iter().enumerate() {
            if let Some(v) = values {
                p[axis] = v[i];
            }
        }
    }
    if let (Some(out), Some(a)) = (image.alpha_mut(), alpha) {
        out.copy_from_slice(&a);
    }
    if let (Some(out), Some(z)) = (image.depth_mut(), depth) {
        out.copy_from_slice(&z);
    }
    Ok(image)
}

#[cfg(feature = "formats")]
fn write_png(path: &Path, image: &Image, srgb: bool, level: PngCompression) -> Result<()> {
    write_atomically(path, |w| png_stream(w, image, srgb, level))
}

/// Encodes `image` as PNG into `w`, as [`write_image`] writes a `.png` file (sRGB-encoded when
/// `srgb`, RGBA with straight alpha when the film keeps alpha), compressed at `level`: for a
/// front end that sends images rather than writing them (a viewer's frames).
#[cfg(feature = "formats")]
pub fn encode_png(
    w: impl Write,
    image: &Image,
    srgb: bool,
    level: PngCompression,
) -> std::io::Result<()> {
    png_stream(w, image, srgb, level)
}

/// The PNG stream of `image` (see [`encode_png`]); errors are the writer's or the encoder's.
#[cfg(feature = "formats")]
fn png_stream(
    w: impl Write,
    image: &Image,
    srgb: bool,
    level: PngCompression,
) -> std::io::Result<()> {
    let alpha = image.alpha().is_some();
    let bytes = if alpha {
        image.to_rgba8(srgb)
    } else {
        image.to_rgb8(srgb)
    };
    let mut encoder = png::Encoder::new(w, image.width(), image.height());
    encoder.set_color(if alpha {
        png::ColorType::Rgba
    } else {
        png::ColorType::Rgb
    });
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(match level {
        PngCompression::Fast => png::Compression::Fast,
        PngCompression::Balanced => png::Compression::Balanced,
        PngCompression::Smallest => png::Compression::High,
    });
    if srgb {
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    }
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(&bytes)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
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
