//! [`Pass`]: one frame being drawn, with MuJoCo's overlays (text panels, free text, filled
//! rectangles, labelled boxes) in frame pixels from the top left, then read back.

use super::context::RenderError;
use super::frame::{Frame, Rect};
use super::renderer::Renderer;
use super::text::{c_text, Corner, Font};
use super::MAX_OVERLAY_BYTES;
use crate::mujoco::error::guarded;
use crate::mujoco::sys;

/// One frame being drawn: the scene is rendered, overlays can be added, and
/// [`Pass::finish`] reads the pixels.
pub struct Pass<'r, 'a> {
    pub(super) renderer: &'r mut Renderer<'a>,
}

impl std::fmt::Debug for Pass<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pass").finish_non_exhaustive()
    }
}

impl Pass<'_, '_> {
    /// Width of what is drawn (the frame, or the window), pixels.
    pub fn width(&self) -> u32 {
        self.renderer.target_size().0
    }

    /// Height of what is drawn, pixels.
    pub fn height(&self) -> u32 {
        self.renderer.target_size().1
    }

    /// Width of `text` in `font`, pixels ([`Renderer::text_width`]).
    pub fn text_width(&self, font: Font, text: &str) -> u32 {
        self.renderer.text_width(font, text)
    }

    /// Height of one line of `font`, pixels ([`Renderer::text_height`]).
    pub fn text_height(&self, font: Font) -> u32 {
        self.renderer.text_height(font)
    }

    /// MuJoCo's text panel in a corner of the frame, on a translucent dark box: `titles` in
    /// grey and, if not empty, `values` in white in a second column; lines split at '\n'.
    pub fn overlay(
        &mut self,
        corner: Corner,
        font: Font,
        titles: &str,
        values: &str,
    ) -> Result<(), RenderError> {
        for text in [titles, values] {
            if text.len() > MAX_OVERLAY_BYTES {
                return Err(RenderError::TextTooLong {
                    len: text.len(),
                    max: MAX_OVERLAY_BYTES,
                });
            }
        }
        let (t, v) = (c_text(titles, true), c_text(values, true));
        let grid = (match corner {
            Corner::TopLeft => sys::mjGRID_TOPLEFT,
            Corner::TopRight => sys::mjGRID_TOPRIGHT,
            Corner::BottomLeft => sys::mjGRID_BOTTOMLEFT,
            Corner::BottomRight => sys::mjGRID_BOTTOMRIGHT,
        }) as i32;
        let r = &mut *self.renderer;
        r.ctx.make_current()?;
        let viewport = r.full_viewport();
        let con: *const sys::mjrContext = r.context.as_ref();
        // SAFETY: the context is current and the strings are NUL-terminated and short enough
        // for MuJoCo's overlay buffer (checked above); the font index is a valid mjtFont.
        guarded(|| unsafe {
            sys::mjr_overlay(font.raw(), grid, viewport, t.as_ptr(), v.as_ptr(), con)
        })?;
        Ok(())
    }

    /// One line of text whose top-left corner is at pixel (x, y) of the frame.
    pub fn text(
        &mut self,
        font: Font,
        text: &str,
        x: i32,
        y: i32,
        rgb: [f32; 3],
    ) -> Result<(), RenderError> {
        let t = c_text(text, false);
        let r = &mut *self.renderer;
        r.ctx.make_current()?;
        let (w, h) = r.target_size();
        let (w, h) = (w as f32, h as f32);
        let line = r.text_height(font) as f32;
        // mjr_text places the bottom-left of the line at (x, y), relative to the current
        // viewport, in [0, 1]; other overlays change the viewport, so a rectangle of zero
        // opacity over the whole frame resets it first (it changes no pixel).
        let rel_x = x as f32 / w;
        let rel_y = (h - y as f32 - line) / h;
        let viewport = r.full_viewport();
        let con: *const sys::mjrContext = r.context.as_ref();
        // SAFETY: the context is current; the string is NUL-terminated printable ASCII.
        guarded(|| unsafe {
            sys::mjr_rectangle(viewport, 0.0, 0.0, 0.0, 0.0);
            sys::mjr_text(
                font.raw(),
                t.as_ptr(),
                con,
                rel_x,
                rel_y,
                rgb[0],
                rgb[1],
                rgb[2],
            );
        })?;
        Ok(())
    }

    /// A filled rectangle, blended with its opacity `rgba[3]` (e.g. the bars of a gauge).
    pub fn rect(&mut self, rect: Rect, rgba: [f32; 4]) -> Result<(), RenderError> {
        let r = &mut *self.renderer;
        r.ctx.make_current()?;
        let viewport = r.gl_rect(rect);
        // SAFETY: the context is current; any viewport is valid for mjr_rectangle (empty ones
        // are skipped by MuJoCo).
        guarded(|| unsafe { sys::mjr_rectangle(viewport, rgba[0], rgba[1], rgba[2], rgba[3]) })?;
        Ok(())
    }

    /// A filled rectangle with `text` centred in it.
    pub fn label(
        &mut self,
        rect: Rect,
        font: Font,
        text: &str,
        background: [f32; 4],
        text_rgb: [f32; 3],
    ) -> Result<(), RenderError> {
        let t = c_text(text, false);
        let r = &mut *self.renderer;
        r.ctx.make_current()?;
        let viewport = r.gl_rect(rect);
        let con: *const sys::mjrContext = r.context.as_ref();
        let [br, bg, bb, ba] = background;
        let [tr, tg, tb] = text_rgb;
        // SAFETY: the context is current; the string is NUL-terminated printable ASCII, so
        // MuJoCo's width look-ups stay inside its 127-entry tables.
        guarded(|| unsafe {
            sys::mjr_label(
                viewport,
                font.raw(),
                t.as_ptr(),
                br,
                bg,
                bb,
                ba,
                tr,
                tg,
                tb,
                con,
            )
        })?;
        Ok(())
    }

    /// Reads the frame (rows flipped to top-down): the offscreen buffer, or the window's back
    /// buffer after [`Renderer::draw_window`] (a screenshot of what the next swap shows).
    pub fn finish(self) -> Result<Frame, RenderError> {
        let r = self.renderer;
        r.ctx.make_current()?;
        let (width, height) = r.target_size();
        let (w, h) = (width as usize, height as usize);
        let mut rgb = vec![0u8; 3 * w * h];
        r.gl.pack_tightly();
        let viewport = r.full_viewport();
        let con: *const sys::mjrContext = r.context.as_ref();
        let out = rgb.as_mut_ptr();
        // SAFETY: the context is current; with tight packing (set just above) glReadPixels
        // writes exactly 3·w·h bytes for the w × h viewport, which is what `rgb` holds; no depth
        // is requested (NULL).
        guarded(|| unsafe { sys::mjr_readPixels(out, std::ptr::null_mut(), viewport, con) })?;
        flip_rows(&mut rgb, 3 * w);
        Ok(Frame { width, height, rgb })
    }
}

/// Reverses the order of the rows of an image stored row after row (`stride` bytes each).
fn flip_rows(pixels: &mut [u8], stride: usize) {
    if stride == 0 {
        return;
    }
    let rows = pixels.len() / stride;
    for top in 0..rows / 2 {
        let bottom = rows - 1 - top;
        let (upper, lower) = pixels.split_at_mut(bottom * stride);
        upper[top * stride..(top + 1) * stride].swap_with_slice(&mut lower[..stride]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flipping_reverses_rows_and_twice_is_identity() {
        let mut px: Vec<u8> = (0..12).collect();
        flip_rows(&mut px, 4);
        assert_eq!(px, [8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3]);
        flip_rows(&mut px, 4);
        assert_eq!(px, (0..12).collect::<Vec<u8>>());
    }
}
