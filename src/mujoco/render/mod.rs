//! Rendering a [`Data`](super::Data) into RGB frames with MuJoCo's OpenGL renderer
//! (`mjv_*`/`mjr_*`).
//!
//! The order MuJoCo needs cannot be got wrong: a [`Renderer`] is built from a [`GlContext`],
//! which only exists once an OpenGL context is current, and `mjr_makeContext` runs inside
//! [`Renderer::new`]. This matters because MuJoCo loads OpenGL once per process and keeps a
//! failure (`mjGladLoadGL` caches its result in a static), so an early call would break every
//! later renderer of the process. [`EglContext`] is the headless context; a window's context can
//! implement [`GlContext`] too and use the same renderer.
//!
//! A [`Renderer`] owns everything MuJoCo allocates for drawing (the abstract scene with its geom
//! buffer, the GPU resources of `mjrContext`, and the camera, option and perturbation records)
//! and frees it on drop. Its offscreen framebuffer has exactly the requested size: the model is
//! copied and the copy's `<visual><global offwidth offheight>` set, since MuJoCo 2.2.2 sizes the
//! buffer from the model and has no `mjr_resizeOffscreen`; rendering a larger viewport into a
//! smaller buffer would silently leave the rest black.
//!
//! Frames are read back with `mjr_readPixels` (rows bottom-up, as OpenGL stores them) and
//! flipped so that [`Frame::rgb`] starts with the top row. Overlays (MuJoCo's text panels, free
//! text, filled rectangles and labelled boxes) are drawn between rendering and reading through a
//! [`Pass`]; their coordinates are frame pixels with the origin at the top left, like the frame.
//!
//! One job per file: `context` (the OpenGL context a renderer needs, the errors), `egl` (the
//! headless context), `camera` and `frame` (what a picture is taken with and what it gives),
//! `text` (MuJoCo's fonts), `renderer` (the owner of MuJoCo's drawing resources), `draw` (a
//! scene into a frame or a window), `overlay` (what is drawn over it) and `interact` (the
//! mouse: selection, perturbation, camera motion).

mod camera;
mod context;
mod draw;
mod egl;
mod frame;
mod interact;
mod overlay;
mod renderer;
mod text;

pub use camera::{Camera, FreeCamera, Quality};
pub use context::{GlContext, RenderError};
pub use egl::EglContext;
pub use frame::{Frame, GeomMask, Rect};
pub use interact::{MouseMove, Perturbation, Selection};
pub use overlay::Pass;
pub use renderer::Renderer;
pub use text::{Corner, Font};

use super::sys;

/// Longest text `mjr_overlay` takes safely, bytes: it copies each line into a buffer of
/// `mjMAXOVERLAY` (500) characters and writes the terminating NUL one past the last character,
/// so a 500-character line would overflow it.
pub const MAX_OVERLAY_BYTES: usize = sys::mjMAXOVERLAY as usize - 1;

/// Largest frame, pixels: the maximum frame size of H.264's highest level, 6.2 (139 264
/// macroblocks of 16 × 16 pixels, ITU-T H.264 Table A-1), so about 8K UHD. Every frame this
/// renderer makes can be encoded, and a typo in a size cannot ask llvmpipe for gigabytes.
pub const MAX_PIXELS: u64 = 139_264 * 256;
