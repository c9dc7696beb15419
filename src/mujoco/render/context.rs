//! What a renderer needs from OpenGL: the [`GlContext`] an implementation provides, the few
//! OpenGL functions the renderer calls itself (loaded from that context), and
//! [`RenderError`], what can go wrong while rendering.

use std::ffi::{c_void, CStr};
use std::sync::OnceLock;

use crate::mujoco::error::MjError;

/// Debian packages that give a working headless OpenGL (glvnd's libEGL and Mesa's llvmpipe).
const GL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// An OpenGL context MuJoCo can render with.
///
/// # Safety
///
/// Implementors guarantee that after `make_current` returns `Ok`, an OpenGL context of at least
/// version 1.5 in a compatibility profile (MuJoCo 2.2.2 uses display lists, fixed-function fog,
/// `ARB_framebuffer_object` and `ARB_vertex_buffer_object`) is current on the calling thread;
/// that the context stays valid as long as `self` lives; and that `get_proc_address` returns
/// NULL or a pointer to the OpenGL function of that name, with its C signature, usable while the
/// context is current. `unsafe impl` is only possible inside `crate::mujoco`, where every
/// implementation lives.
pub unsafe trait GlContext {
    /// Makes the context current on the calling thread (a no-op if it already is).
    fn make_current(&self) -> Result<(), RenderError>;
    /// The address of an OpenGL function, or NULL.
    fn get_proc_address(&self, name: &CStr) -> *const c_void;
    /// Whether the context has a window (a default framebuffer) besides MuJoCo's offscreen one.
    fn has_window(&self) -> bool;
}

/// What can go wrong while rendering.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// An EGL call failed; `name` is the EGL error code's name.
    #[error(
        "cannot create a headless OpenGL context: {call} failed with {name} (0x{code:04x}); \
         are Debian's {GL_PACKAGES} installed?"
    )]
    Egl {
        /// The EGL function that failed, e.g. `eglInitialize`.
        call: &'static str,
        /// `eglGetError()` right after the call (EGL 1.5 specification §3.1).
        code: i32,
        /// The code's name, e.g. `EGL_NOT_INITIALIZED`.
        name: &'static str,
    },
    /// No suitable headless OpenGL exists on this machine.
    #[error("headless OpenGL is not available: {reason}")]
    Unavailable {
        /// What is missing (an extension, a config) and which Debian packages provide it.
        reason: String,
    },
    /// MuJoCo could not load or accept OpenGL in `mjr_makeContext`. It loads OpenGL once per
    /// process and keeps the result, so no later renderer of this process can succeed either.
    #[error(
        "MuJoCo cannot use OpenGL: {message}. MuJoCo loads OpenGL once per process and keeps a \
         failure, so restart the program; it needs a compatibility-profile context (Debian's \
         {GL_PACKAGES})"
    )]
    OpenGl {
        /// MuJoCo's own message, e.g. "gladLoadGL error".
        message: String,
    },
    /// The requested frame size is empty or larger than OpenGL or
    /// [`MAX_PIXELS`](super::MAX_PIXELS) allow.
    #[error("cannot render {width}×{height} frames: {reason}")]
    BadSize {
        /// Requested frame width, pixels.
        width: u32,
        /// Requested frame height, pixels.
        height: u32,
        /// Which limit it breaks.
        reason: String,
    },
    /// The data belongs to another model than the one the renderer was built for.
    #[error(
        "the simulation state belongs to another model than this renderer's; build a renderer \
         for that model"
    )]
    ModelMismatch,
    /// Overlay text longer than MuJoCo's overlay buffer.
    #[error("overlay text of {len} bytes is longer than the {max} bytes MuJoCo's overlay takes")]
    TextTooLong {
        /// Length of the text, bytes.
        len: usize,
        /// The most MuJoCo takes, bytes
        /// ([`MAX_OVERLAY_BYTES`](super::MAX_OVERLAY_BYTES)).
        max: usize,
    },
    /// A window could not be opened or its context made current.
    #[error("cannot open a window: {reason}")]
    Window {
        /// What GLFW or the display said.
        reason: String,
    },
    /// A window target on a context without a window.
    #[error("the OpenGL context has no window to draw into")]
    NoWindow,
    /// A MuJoCo failure (an `mju_error` inside a render call, an unknown name, a bad id, ...).
    #[error(transparent)]
    Mujoco(#[from] MjError),
}

/// The few OpenGL functions the renderer calls itself (everything else is MuJoCo's).
pub(super) struct Gl {
    get_integerv: unsafe extern "C" fn(pname: u32, data: *mut i32),
    get_string: unsafe extern "C" fn(name: u32) -> *const u8,
    pixel_storei: unsafe extern "C" fn(pname: u32, param: i32),
}

// OpenGL enums (OpenGL 4.5 compatibility profile specification, and glcorearb.h).
pub(super) const GL_RENDERER: u32 = 0x1F01;
pub(super) const GL_VERSION: u32 = 0x1F02;
pub(super) const GL_MAX_VIEWPORT_DIMS: u32 = 0x0D3A;
pub(super) const GL_MAX_RENDERBUFFER_SIZE: u32 = 0x84E8;
const GL_PACK_ROW_LENGTH: u32 = 0x0D02;
const GL_PACK_SKIP_ROWS: u32 = 0x0D03;
const GL_PACK_SKIP_PIXELS: u32 = 0x0D04;
const GL_PACK_ALIGNMENT: u32 = 0x0D05;

impl Gl {
    pub(super) fn load(ctx: &dyn GlContext) -> Result<Gl, RenderError> {
        let get = |name: &CStr| {
            let p = ctx.get_proc_address(name);
            if p.is_null() {
                Err(RenderError::OpenGl {
                    message: format!("the context offers no {}", name.to_string_lossy()),
                })
            } else {
                Ok(p)
            }
        };
        let (gi, gs, ps) = (
            get(c"glGetIntegerv")?,
            get(c"glGetString")?,
            get(c"glPixelStorei")?,
        );
        // SAFETY: the `GlContext` contract: a non-NULL address is the named OpenGL function,
        // whose C signatures (OpenGL 4.5 specification and glcorearb.h) these types spell out.
        unsafe {
            Ok(Gl {
                get_integerv: std::mem::transmute::<
                    *const c_void,
                    unsafe extern "C" fn(u32, *mut i32),
                >(gi),
                get_string: std::mem::transmute::<
                    *const c_void,
                    unsafe extern "C" fn(u32) -> *const u8,
                >(gs),
                pixel_storei: std::mem::transmute::<*const c_void, unsafe extern "C" fn(u32, i32)>(
                    ps,
                ),
            })
        }
    }

    /// `glGetIntegerv` for a query returning at most two values (the context must be current).
    pub(super) fn integers(&self, pname: u32) -> [i32; 2] {
        let mut out = [0; 2];
        // SAFETY: the queries used here return one or two integers; `out` has room for two.
        unsafe { (self.get_integerv)(pname, out.as_mut_ptr()) };
        out
    }

    pub(super) fn string(&self, name: u32) -> String {
        // SAFETY: GL_RENDERER and GL_VERSION return NULL or a static NUL-terminated string.
        let p = unsafe { (self.get_string)(name) };
        if p.is_null() {
            return String::new();
        }
        // SAFETY: non-NULL, NUL-terminated, owned by the GL implementation; copied at once.
        unsafe { CStr::from_ptr(p.cast()) }
            .to_string_lossy()
            .into_owned()
    }

    /// Makes `glReadPixels` write tightly packed rows from the first pixel, so that it writes
    /// exactly `3 · width · height` bytes for RGB (the pack parameters of glPixelStorei in the
    /// OpenGL 4.5 specification: rows are padded to PACK_ALIGNMENT bytes). MuJoCo sets
    /// the alignment once in `mjr_makeContext`; set it again in case other code shares the
    /// context, because a larger alignment would write past the end of the buffer.
    pub(super) fn pack_tightly(&self) {
        // SAFETY: valid parameter names and values for glPixelStorei.
        unsafe {
            (self.pixel_storei)(GL_PACK_ALIGNMENT, 1);
            (self.pixel_storei)(GL_PACK_ROW_LENGTH, 0);
            (self.pixel_storei)(GL_PACK_SKIP_ROWS, 0);
            (self.pixel_storei)(GL_PACK_SKIP_PIXELS, 0);
        }
    }
}

/// MuJoCo's OpenGL load result is cached for the process: once `mjr_makeContext` has failed to
/// load or accept OpenGL, it fails again every time. Remember the message to say so.
pub(super) static GL_FAILURE: OnceLock<String> = OnceLock::new();

/// Whether a `mjr_makeContext` error is about loading or accepting OpenGL (the sticky kind).
pub(super) fn is_gl_load_failure(message: &str) -> bool {
    message.contains("gladLoadGL") || message.starts_with("OpenGL ")
}
