//! Layer 1: the film, a width x height array of linear RGB pixels, and its 8-bit encoding.

use crate::color::{Rgb, quantize_u8, srgb_encode};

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
}

impl Image {
    /// A black image.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            pixels: vec![Rgb::ZERO; width as usize * height as usize],
        }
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
    pub fn replace_non_finite(&mut self) -> u64 {
        let mut count = 0;
        for p in &mut self.pixels {
            if !p.is_finite() {
                count += 1;
                *p = Rgb::from_array(p.to_array().map(|c| match c {
                    c if c.is_nan() || c == f32::NEG_INFINITY => 0.0,
                    f32::INFINITY => f32::MAX,
                    c => c,
                }));
            }
        }
        count
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Interleaved 8-bit RGB: sRGB-encoded when `srgb`, else linear values clamped to `[0, 1]`.
    #[must_use]
    pub fn to_rgb8(&self, srgb: bool) -> Vec<u8> {
        let encode = |v: f32| {
            if srgb {
                quantize_u8(srgb_encode(v))
            } else {
                quantize_u8(v)
            }
        };
        self.pixels
            .iter()
            .flat_map(|c| [encode(c.x), encode(c.y), encode(c.z)])
            .collect()
    }
}
