//! A share of an image's bands of rows, for image-parallel rendering: the bands of
//! [`TILE`](super::TILE) rows dealt round-robin over `parts` renderers, so each gets rows from
//! the top to the bottom of the image and about the same work, wherever the scene is dense.

use crate::error::{Error, Result};
use std::ops::Range;

/// Bands `part`, `part + parts`, `part + 2 parts`, ... of an image cut into bands of 16 rows.
///
/// ```
/// use volray::render::BandShare;
///
/// let second = BandShare::new(1, 3)?;
/// // A 40-row image is three bands (rows 0..16, 16..32, 32..40); the second of three shares
/// // holds the middle one.
/// assert_eq!(second.rows(40).collect::<Vec<_>>(), vec![16..32]);
/// assert_eq!(BandShare::WHOLE.rows(40).collect::<Vec<_>>(), vec![0..16, 16..32, 32..40]);
/// # Ok::<(), volray::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BandShare {
    part: usize,
    parts: usize,
}

impl BandShare {
    /// Every band.
    pub const WHOLE: BandShare = BandShare { part: 0, parts: 1 };

    /// Share `part` of `parts` (`part < parts`).
    pub fn new(part: usize, parts: usize) -> Result<Self> {
        if part >= parts {
            return Err(Error::Invalid(format!(
                "band share {part} of {parts}: a share is 0 .. {parts}"
            )));
        }
        Ok(BandShare { part, parts })
    }

    /// Which share this is.
    #[must_use]
    pub fn part(&self) -> usize {
        self.part
    }

    /// How many shares there are.
    #[must_use]
    pub fn parts(&self) -> usize {
        self.parts
    }

    /// True when band `band` (rows `16 band ..`) is in this share.
    #[must_use]
    pub fn holds(&self, band: usize) -> bool {
        band % self.parts == self.part
    }

    /// The rows of this share's bands in an image of `height` rows, top to bottom.
    pub fn rows(&self, height: u32) -> impl Iterator<Item = Range<u32>> + use<> {
        let tile = super::TILE;
        let share = *self;
        (0..height.div_ceil(tile))
            .filter(move |&b| share.holds(b as usize))
            .map(move |b| b * tile..((b + 1) * tile).min(height))
    }

    /// How many of an image's `bands` bands this share holds.
    #[must_use]
    pub fn bands_of(&self, bands: usize) -> usize {
        (bands + self.parts - 1 - self.part) / self.parts
    }
}

#[cfg(test)]
mod tests {
    use super::BandShare;

    #[test]
    fn shares_cover_every_row_once() {
        for parts in 1..6 {
            for height in [1, 15, 16, 17, 100] {
                let mut rows = Vec::new();
                for part in 0..parts {
                    let share = BandShare::new(part, parts).unwrap();
                    let mine: Vec<u32> = share.rows(height).flatten().collect();
                    let bands = height.div_ceil(16) as usize;
                    assert_eq!(share.rows(height).count(), share.bands_of(bands));
                    rows.extend(mine);
                }
                rows.sort_unstable();
                assert_eq!(rows, (0..height).collect::<Vec<_>>(), "{parts} parts");
            }
        }
        assert!(BandShare::new(3, 3).is_err());
        assert!(BandShare::new(0, 0).is_err());
    }
}
