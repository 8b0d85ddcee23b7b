//! Layer 1: the film, a width x height array of linear RGB pixels with optional alpha and
//! depth channels, and its 8-bit encoding.

use crate::color::{Rgb, quantize_u8, srgb8};

/// A rendered image in linear RGB. Row 0 is the top row.
///
/// ```
/// use volray::color::Rgb;
/// use volray::image::Image;
///
/// let mut image = Image::new(4, 2);
/// image.set(3, 1, Rgb::new(1.0, 0.5, 0.0));
/// assert_eq!(image.get(3, 1), Rgb::new(1.0, 0.5, 0.0));
/// assert_eq!(image.to_rgb8(false)[3 * (4 + 3)..][..3], [255, 128, 0]);
/// ```
///
/// ```
/// use volray::color::Rgb;
/// use volray::image::Image;
///
/// let mut image = Image::new(4, 2);
/// image.set(3, 1, Rgb::new(1.0, 0.5, 0.0));
/// assert_eq!(image.get(3, 1), Rgb::new(1.0, 0.5, 0.0));
/// let bytes = image.to_rgb8(false);
/// assert_eq!((bytes.len(), &bytes[21..24]), (24, &[255u8, 128, 0][..]));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    pixels: Vec<Rgb>,
    /// Coverage per pixel, when kept: then `pixels` hold colour premultiplied by it, with no
    /// background composited.
    alpha: Option<Vec<f32>>,
    /// Distance along each pixel's camera ray to what it shows, when kept.
    depth: Option<Vec<f32>>,
}

/// The channels a film keeps besides colour.
///
/// - `alpha`: the coverage of each pixel, for compositing over other pictures. The colour is
///   then premultiplied by it and the scene's background is left out: a ray that meets nothing
///   has colour 0 and alpha 0, one that ends on a surface or stops in a volume (early
///   termination) alpha 1, one through translucent volumes only the opacity it accumulated.
///   Composited over the background, the film gives the picture rendered without alpha.
///   Path-traced pixels take the fraction of their paths that met something.
/// - `depth`: the distance along the pixel centre's camera ray (from the camera's eye, or its
///   image plane for an orthographic camera) to the first of: an opaque surface, or the sample
///   where the opacity accumulated through the volumes reaches 0.5. A ray that meets neither
///   holds `+inf`.
///
/// ```
/// use volray::image::{Channels, Image};
///
/// let film = Image::with_channels(4, 2, Channels { alpha: true, depth: false });
/// assert_eq!(film.alpha().map(<[f32]>::len), Some(8));
/// assert!(film.depth().is_none());
/// assert_eq!(film.channels(), Channels { alpha: true, depth: false });
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Channels {
    /// Keep the coverage (and leave the background out of the colour).
    pub alpha: bool,
    /// Keep the depth.
    pub depth: bool,
}

/// The rows of a band of an [`Image`], each channel as a mutable slice (row-major, full
/// width), so bands can be rendered in parallel.
#[derive(Debug)]
pub struct BandMut<'a> {
    /// Colour.
    pub pixels: &'a mut [Rgb],
    /// Alpha, when the image keeps it.
    pub alpha: Option<&'a mut [f32]>,
    /// Depth, when the image keeps it.
    pub depth: Option<&'a mut [f32]>,
}

impl Image {
    /// A black image.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Image::with_channels(width, height, Channels::default())
    }

    /// A black image keeping `channels` (alpha 0, depth `+inf`).
    #[must_use]
    pub fn with_channels(width: u32, height: u32, channels: Channels) -> Self {
        let n = width as usize * height as usize;
        Image {
            width,
            height,
            pixels: vec![Rgb::ZERO; n],
            alpha: channels.alpha.then(|| vec![0.0; n]),
            depth: channels.depth.then(|| vec![f32::INFINITY; n]),
        }
    }

    /// The channels kept besides colour.
    #[must_use]
    pub fn channels(&self) -> Channels {
        Channels {
            alpha: self.alpha.is_some(),
            depth: self.depth.is_some(),
        }
    }

    /// Coverage per pixel, row by row from the top, when kept (see [`Channels`]).
    #[must_use]
    pub fn alpha(&self) -> Option<&[f32]> {
        self.alpha.as_deref()
    }

    /// Depth per pixel, row by row from the top, when kept (see [`Channels`]).
    #[must_use]
    pub fn depth(&self) -> Option<&[f32]> {
        self.depth.as_deref()
    }

    /// Coverage per pixel, mutable, when kept.
    pub fn alpha_mut(&mut self) -> Option<&mut [f32]> {
        self.alpha.as_deref_mut()
    }

    /// Depth per pixel, mutable, when kept.
    pub fn depth_mut(&mut self) -> Option<&mut [f32]> {
        self.depth.as_deref_mut()
    }

    /// The image cut into bands of `rows` rows (the last one shorter), every channel with it.
    ///
    /// ```
    /// use volray::image::{Channels, Image};
    ///
    /// let mut film = Image::with_channels(3, 5, Channels { alpha: false, depth: true });
    /// let bands = film.bands_mut(2);
    /// assert_eq!(bands.len(), 3);
    /// assert_eq!(bands[2].pixels.len(), 3);
    /// assert!(bands[2].alpha.is_none() && bands[2].depth.as_ref().unwrap().len() == 3);
    /// ```
    pub fn bands_mut(&mut self, rows: u32) -> Vec<BandMut<'_>> {
        let len = (rows.max(1) as usize) * self.width.max(1) as usize;
        let mut alpha = self.alpha.as_deref_mut().map(|a| a.chunks_mut(len));
        let mut depth = self.depth.as_deref_mut().map(|d| d.chunks_mut(len));
        self.pixels
            .chunks_mut(len)
            .map(|pixels| BandMut {
                pixels,
                alpha: alpha.as_mut().and_then(Iterator::next),
                depth: depth.as_mut().and_then(Iterator::next),
            })
            .collect()
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixel at column `x`, row `y` (row 0 on top).
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[self.index(x, y)]
    }

    /// Sets the pixel at column `x`, row `y`.
    pub fn set(&mut self, x: u32, y: u32, c: Rgb) {
        let i = self.index(x, y);
        self.pixels[i] = c;
    }

    /// All pixels, row by row from the top.
    #[must_use]
    pub fn pixels(&self) -> &[Rgb] {
        &self.pixels
    }

    /// All pixels, mutable, row by row from the top.
    pub fn pixels_mut(&mut self) -> &mut [Rgb] {
        &mut self.pixels
    }

    /// Replaces every non-finite channel, so that no NaN or infinity is ever written out: NaN
    /// and -inf become 0, +inf the largest finite float (an overflow stays the brightest value
    /// there is). Returns how many pixels had such a channel.
    ///
    /// ```
    /// use volray::color::Rgb;
    /// use volray::image::Image;
    ///
    /// let mut image = Image::new(2, 1);
    /// image.set(0, 0, Rgb::new(f32::NAN, f32::INFINITY, 0.5));
    /// assert_eq!(image.replace_non_finite(), 1);
    /// assert_eq!(image.get(0, 0), Rgb::new(0.0, f32::MAX, 0.5));
    /// ```
    /// A non-finite alpha becomes 0 as well (its pixel counted once); depth keeps `+inf` for
    /// rays that meet nothing.
    pub fn replace_non_finite(&mut self) -> u64 {
        let mut count = 0;
        for (i, p) in self.pixels.iter_mut().enumerate() {
            let mut bad = false;
            if let Some(a) = self.alpha.as_mut().map(|a| &mut a[i])
                && !a.is_finite()
            {
                *a = 0.0;
                bad = true;
            }
            if !p.is_finite() {
                bad = true;
                *p = Rgb::from_array(p.to_array().map(|c| match c {
                    c if c.is_nan() || c == f32::NEG_INFINITY => 0.0,
                    f32::INFINITY => f32::MAX,
                    c => c,
                }));
            }
            count += u64::from(bad);
        }
        count
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Interleaved 8-bit RGB: sRGB-encoded when `srgb`, else linear values clamped to `[0, 1]`.
    #[must_use]
    pub fn to_rgb8(&self, srgb: bool) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|&c| encode_rgb8(c, srgb))
            .collect()
    }

    /// Interleaved 8-bit RGBA with straight (unpremultiplied) colour, as PNG stores it:
    /// colour divided by alpha where alpha is above 0, encoded as [`Image::to_rgb8`]; alpha is
    /// linear. An image without alpha is opaque.
    ///
    /// ```
    /// use volray::color::Rgb;
    /// use volray::image::{Channels, Image};
    ///
    /// let mut film = Image::with_channels(1, 1, Channels { alpha: true, depth: false });
    /// film.set(0, 0, Rgb::new(0.5, 0.25, 0.0)); // premultiplied by alpha 0.5
    /// film.alpha_mut().unwrap()[0] = 0.5;
    /// assert_eq!(film.to_rgba8(false), [255, 128, 0, 128]);
    /// ```
    #[must_use]
    pub fn to_rgba8(&self, srgb: bool) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 4);
        for (i, &c) in self.pixels.iter().enumerate() {
            let a = self.alpha.as_ref().map_or(1.0, |alpha| alpha[i]);
            let straight = if a > 0.0 { c / a } else { Rgb::ZERO };
            out.extend_from_slice(&encode_rgb8(straight, srgb));
            out.push(quantize_u8(a));
        }
        out
    }
}

/// One colour as 8-bit RGB: sRGB-encoded when `srgb`, else linear, clamped to `[0, 1]`.
fn encode_rgb8(c: Rgb, srgb: bool) -> [u8; 3] {
    let v = |v: f32| if srgb { srgb8(v) } else { quantize_u8(v) };
    [v(c.x), v(c.y), v(c.z)]
}
