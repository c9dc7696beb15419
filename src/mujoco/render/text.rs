//! MuJoCo's fonts and text panels' corners, and text reduced to what those fonts can draw.

use std::ffi::CString;

use crate::mujoco::sys;

/// A corner of the frame, for MuJoCo's text panels (`mjtGridPos`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Corner {
    /// `mjGRID_TOPLEFT`.
    TopLeft,
    /// `mjGRID_TOPRIGHT`.
    TopRight,
    /// `mjGRID_BOTTOMLEFT`.
    BottomLeft,
    /// `mjGRID_BOTTOMRIGHT`.
    BottomRight,
}

/// MuJoCo's fonts (`mjtFont`), scaled with the frame height (see
/// [`Renderer::new`](super::Renderer::new)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Font {
    /// MuJoCo's normal font (`mjFONT_NORMAL`);
    /// [`Renderer::text_height`](super::Renderer::text_height) gives its line height.
    Normal,
    /// Normal with a dark shadow, readable on any background.
    Shadow,
    /// MuJoCo's big font (`mjFONT_BIG`), for titles.
    Big,
}

impl Font {
    pub(super) fn raw(self) -> i32 {
        (match self {
            Font::Normal => sys::mjFONT_NORMAL,
            Font::Shadow => sys::mjFONT_SHADOW,
            Font::Big => sys::mjFONT_BIG,
        }) as i32
    }
}

/// Replaces what MuJoCo's fonts cannot draw: they have glyphs for printable ASCII only, and
/// MuJoCo indexes its 127-entry width tables with the raw byte, so any byte above 126 would be
/// read out of bounds. Tabs become spaces; newlines are kept where `newlines` says so.
pub(super) fn printable(text: &str, newlines: bool) -> String {
    text.chars()
        .map(|c| match c {
            ' '..='~' => c,
            '\n' if newlines => '\n',
            '\t' => ' ',
            _ => '?',
        })
        .collect()
}

pub(super) fn c_text(text: &str, newlines: bool) -> CString {
    CString::new(printable(text, newlines)).expect("printable ASCII has no NUL")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_reduced_to_what_the_fonts_can_draw() {
        assert_eq!(printable("a\tb\nc→é", false), "a b?c??");
        assert_eq!(printable("x\ny", true), "x\ny");
    }
}
