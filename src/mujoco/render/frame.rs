//! What a renderer gives back: RGB [`Frame`]s, [`GeomMask`]s (which geom each pixel shows),
//! and the [`Rect`]angles of frame pixels that overlays are placed with.

use crate::mujoco::model::GeomId;

/// One rendered image: `width × height` RGB pixels, 8 bits per channel, rows from the top.
#[derive(Clone, PartialEq, Eq)]
pub struct Frame {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// `3 · width · height` bytes, row-major from the top-left pixel.
    pub rgb: Vec<u8>,
}

impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Frame")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl Frame {
    /// The pixel at column `x` and row `y` (from the top), or `None` outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }
}

/// Which geom each pixel of a frame shows: a segmentation rendered with MuJoCo's id colours.
#[derive(Clone, PartialEq, Eq)]
pub struct GeomMask {
    /// Pixels per row, as the frame it was rendered as.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Geom index per pixel, row-major from the top left; -1 where no geom is drawn.
    pub(super) geoms: Vec<i32>,
}

impl std::fmt::Debug for GeomMask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GeomMask")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl GeomMask {
    /// The geom drawn at column `x`, row `y` (from the top); `None` for the background, for
    /// decorations that are not geoms of the model (sites, frames, ...), and outside the frame.
    pub fn geom_at(&self, x: u32, y: u32) -> Option<GeomId> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let g = self.geoms[y as usize * self.width as usize + x as usize];
        (g >= 0).then(|| GeomId::new_unchecked(g as usize))
    }
}

/// A rectangle in frame pixels, origin at the top left of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Column of the left edge, pixels from the left of the frame (may be negative: clipped).
    pub x: i32,
    /// Row of the top edge, pixels from the top of the frame (may be negative: clipped).
    pub y: i32,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
}
