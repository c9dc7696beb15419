//! Rendering a [`Data`] into RGB frames with MuJoCo's OpenGL renderer (`mjv_*`/`mjr_*`).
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

use std::ffi::{c_void, CStr, CString};
use std::marker::PhantomData;
use std::sync::OnceLock;

use super::data::Data;
use super::error::{guarded, init, take_thread_warnings, MjError, ObjKind};
use super::model::{BodyId, CameraId, GeomId, Model};
use super::sys;

pub use super::egl::EglContext;

/// Debian packages that give a working headless OpenGL (glvnd's libEGL and Mesa's llvmpipe).
const GL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// Most MuJoCo warnings a renderer keeps until [`Renderer::take_warnings`].
const MAX_KEPT_WARNINGS: usize = 64;

/// Size of the scene's geom buffer: MuJoCo's own samples (`simulate`, `record`) use 2000, far
/// above what the dual-arm scenes need (about 60 geoms and 40 sites, plus decorations). On
/// overflow MuJoCo drops the extra geoms and counts a `VisualGeomFull` warning in the data.
const MAX_GEOMS: i32 = 2000;

/// Longest text `mjr_overlay` takes safely, bytes: it copies each line into a buffer of
/// `mjMAXOVERLAY` (500) characters and writes the terminating NUL one past the last character,
/// so a 500-character line would overflow it.
pub const MAX_OVERLAY_BYTES: usize = sys::mjMAXOVERLAY as usize - 1;

/// Largest frame, pixels: the maximum frame size of H.264's highest level, 6.2 (139 264
/// macroblocks of 16 × 16 pixels, ITU-T H.264 Table A-1), so about 8K UHD. Every frame this
/// renderer makes can be encoded, and a typo in a size cannot ask llvmpipe for gigabytes.
pub const MAX_PIXELS: u64 = 139_264 * 256;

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
    /// The requested frame size is empty or larger than OpenGL or [`MAX_PIXELS`] allow.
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
        /// The most MuJoCo takes, bytes ([`MAX_OVERLAY_BYTES`]).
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

/// Anti-aliasing and shadows: on Mesa's software rasteriser they set the frame rate. The
/// defaults of a model (4× MSAA, 4096² shadow map) render 4–6 times slower than [`Quality::FAST`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quality {
    /// Multisamples of the offscreen buffer (0: no anti-aliasing). OpenGL clamps it to its
    /// maximum.
    pub samples: u32,
    /// Side of the square shadow map, pixels; `None`: no shadows.
    pub shadow_size: Option<u32>,
}

impl Quality {
    /// No anti-aliasing, no shadows: the fastest, for tests and long replays.
    pub const FAST: Quality = Quality {
        samples: 0,
        shadow_size: None,
    };
    /// 4× anti-aliasing and 2048² shadows: for videos meant to be watched.
    pub const GOOD: Quality = Quality {
        samples: 4,
        shadow_size: Some(2048),
    };

    /// What the model's `<visual><quality>` asks for.
    pub fn of_model(model: &Model) -> Quality {
        let q = &model.visual().quality;
        Quality {
            samples: q.offsamples.max(0) as u32,
            shadow_size: (q.shadowsize > 0).then_some(q.shadowsize as u32),
        }
    }
}

/// Where the picture is taken from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A camera of the model, e.g. `Camera::Fixed(model.camera("front")?)`.
    Fixed(CameraId),
    /// A camera orbiting a point, as in MuJoCo's viewer.
    Free(FreeCamera),
}

/// A free camera: it looks at `lookat` from `distance` away, from the direction given by
/// azimuth (about the world z axis, from +x) and elevation (above the horizontal plane:
/// negative looks down), the conventions of MuJoCo's `mjvCamera`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeCamera {
    /// World frame, m.
    pub lookat: [f64; 3],
    /// m, > 0.
    pub distance: f64,
    /// Degrees; the camera looks along (cos az cos el, sin az cos el, sin el).
    pub azimuth_deg: f64,
    /// Degrees.
    pub elevation_deg: f64,
}

impl FreeCamera {
    /// MuJoCo's default free camera for a model (`mjv_defaultFreeCamera`): it frames the
    /// model's extent from the `<visual><global azimuth elevation>` direction.
    pub fn of_model(model: &Model) -> FreeCamera {
        let mut cam = sys::mjvCamera::default();
        // SAFETY: the model is valid and `cam` is a writable camera record; the function only
        // reads the model's statistics and visual settings.
        unsafe { sys::mjv_defaultFreeCamera(model.as_ptr(), &mut cam) };
        FreeCamera {
            lookat: cam.lookat,
            distance: cam.distance,
            azimuth_deg: cam.azimuth,
            elevation_deg: cam.elevation,
        }
    }

    fn check(&self) -> Result<(), MjError> {
        let finite = self.lookat.iter().all(|v| v.is_finite())
            && self.azimuth_deg.is_finite()
            && self.elevation_deg.is_finite();
        if finite && self.distance.is_finite() && self.distance > 0.0 {
            Ok(())
        } else {
            Err(MjError::InvalidInput(format!(
                "free camera needs finite angles and look-at point and a positive distance, \
                 got {self:?}"
            )))
        }
    }
}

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
    geoms: Vec<i32>,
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

/// MuJoCo's fonts (`mjtFont`), scaled with the frame height (see [`Renderer::new`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Font {
    /// MuJoCo's normal font (`mjFONT_NORMAL`); [`Renderer::text_height`] gives its line height.
    Normal,
    /// Normal with a dark shadow, readable on any background.
    Shadow,
    /// MuJoCo's big font (`mjFONT_BIG`), for titles.
    Big,
}

impl Font {
    fn raw(self) -> i32 {
        (match self {
            Font::Normal => sys::mjFONT_NORMAL,
            Font::Shadow => sys::mjFONT_SHADOW,
            Font::Big => sys::mjFONT_BIG,
        }) as i32
    }
}

/// The few OpenGL functions the renderer calls itself (everything else is MuJoCo's).
struct Gl {
    get_integerv: unsafe extern "C" fn(pname: u32, data: *mut i32),
    get_string: unsafe extern "C" fn(name: u32) -> *const u8,
    pixel_storei: unsafe extern "C" fn(pname: u32, param: i32),
}

// OpenGL enums (OpenGL 4.5 compatibility profile specification, and glcorearb.h).
const GL_RENDERER: u32 = 0x1F01;
const GL_VERSION: u32 = 0x1F02;
const GL_MAX_VIEWPORT_DIMS: u32 = 0x0D3A;
const GL_MAX_RENDERBUFFER_SIZE: u32 = 0x84E8;
const GL_PACK_ROW_LENGTH: u32 = 0x0D02;
const GL_PACK_SKIP_ROWS: u32 = 0x0D03;
const GL_PACK_SKIP_PIXELS: u32 = 0x0D04;
const GL_PACK_ALIGNMENT: u32 = 0x0D05;

impl Gl {
    fn load(ctx: &dyn GlContext) -> Result<Gl, RenderError> {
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
    fn integers(&self, pname: u32) -> [i32; 2] {
        let mut out = [0; 2];
        // SAFETY: the queries used here return one or two integers; `out` has room for two.
        unsafe { (self.get_integerv)(pname, out.as_mut_ptr()) };
        out
    }

    fn string(&self, name: u32) -> String {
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
    fn pack_tightly(&self) {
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
static GL_FAILURE: OnceLock<String> = OnceLock::new();

/// Whether a `mjr_makeContext` error is about loading or accepting OpenGL (the sticky kind).
fn is_gl_load_failure(message: &str) -> bool {
    message.contains("gladLoadGL") || message.starts_with("OpenGL ")
}

/// Draws a [`Data`] into frames of a fixed size: the owner of MuJoCo's scene, GPU context,
/// camera, option and perturbation records.
///
/// Not `Send` (the raw pointers inside make it so, and `PhantomData` says so explicitly): its
/// GPU resources belong to an OpenGL context that is current on the thread that made it, and
/// an OpenGL context is current on one thread at a time. Use one context and one renderer per
/// thread.
pub struct Renderer<'a> {
    ctx: &'a dyn GlContext,
    model: &'a Model,
    width: u32,
    height: u32,
    /// What the last `draw` drew into: the offscreen buffer (`width × height`) or the window
    /// (its framebuffer size then). Overlays and read-back use its size.
    target: Target,
    quality: Quality,
    gl: Gl,
    gl_info: String,
    scene: Box<sys::mjvScene>,
    context: Box<sys::mjrContext>,
    camera: Box<sys::mjvCamera>,
    option: Box<sys::mjvOption>,
    perturb: Box<sys::mjvPerturb>,
    /// Warnings MuJoCo printed during this renderer's calls (OpenGL errors, a full scene).
    warnings: Vec<String>,
    _not_send: PhantomData<*const ()>,
}

impl std::fmt::Debug for Renderer<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("quality", &self.quality)
            .field("gl", &self.gl_info)
            .finish_non_exhaustive()
    }
}

/// The font scale for a frame height: 100 % at 480 rows, so that text takes the same share of
/// the frame at every size. MuJoCo rounds it to a multiple of 50 and clamps it to 100–300.
fn font_scale(height: u32) -> i32 {
    let scale = f64::from(height) / 480.0 * 100.0;
    ((scale / 50.0).round() as i32 * 50).clamp(100, 300)
}

impl<'a> Renderer<'a> {
    /// A renderer for `model` with `width × height` frames, with the model's own anti-aliasing
    /// and shadow settings. The text size follows the frame height (100 % at 480 rows).
    pub fn new(
        ctx: &'a dyn GlContext,
        model: &'a Model,
        width: u32,
        height: u32,
    ) -> Result<Renderer<'a>, RenderError> {
        Renderer::with_quality(ctx, model, width, height, Quality::of_model(model))
    }

    /// A renderer as [`Renderer::new`], with the given anti-aliasing and shadows.
    pub fn with_quality(
        ctx: &'a dyn GlContext,
        model: &'a Model,
        width: u32,
        height: u32,
        quality: Quality,
    ) -> Result<Renderer<'a>, RenderError> {
        init()?;
        let bad_size = |reason: String| RenderError::BadSize {
            width,
            height,
            reason,
        };
        if width == 0 || height == 0 {
            return Err(bad_size("a frame needs at least one pixel".to_owned()));
        }
        if u64::from(width) * u64::from(height) > MAX_PIXELS {
            return Err(bad_size(format!(
                "more than {MAX_PIXELS} pixels (H.264 level 6.2, about 8K UHD)"
            )));
        }
        ctx.make_current()?;
        let gl = Gl::load(ctx)?;
        let max_buffer = gl.integers(GL_MAX_RENDERBUFFER_SIZE)[0];
        let [max_vw, max_vh] = gl.integers(GL_MAX_VIEWPORT_DIMS);
        let max_w = max_buffer.min(max_vw).max(0) as u32;
        let max_h = max_buffer.min(max_vh).max(0) as u32;
        if width > max_w || height > max_h {
            return Err(bad_size(format!(
                "this OpenGL's offscreen buffers hold at most {max_w}×{max_h}"
            )));
        }
        let gl_info = format!(
            "{} / OpenGL {}",
            gl.string(GL_RENDERER),
            gl.string(GL_VERSION)
        );
        if let Some(message) = GL_FAILURE.get() {
            return Err(RenderError::OpenGl {
                message: format!("{message} (in an earlier renderer of this process)"),
            });
        }

        // The GPU resources are built from a copy whose offscreen size is the frame size, so
        // the shared model stays untouched (other threads may be simulating with it).
        let mut sized = model.try_clone()?;
        {
            let vis = sized.visual_mut();
            vis.global.offwidth = width as i32;
            vis.global.offheight = height as i32;
            vis.quality.offsamples = quality.samples.min(i32::MAX as u32) as i32;
            if let Some(size) = quality.shadow_size {
                vis.quality.shadowsize = size.min(i32::MAX as u32) as i32;
            }
        }

        let mut scene = Box::<sys::mjvScene>::default();
        let mut context = Box::<sys::mjrContext>::default();
        let mut camera = Box::<sys::mjvCamera>::default();
        let mut option = Box::<sys::mjvOption>::default();
        let mut perturb = Box::<sys::mjvPerturb>::default();
        // SAFETY: each pointer is a valid, writable record of the matching type; the default
        // functions only fill in fields and cannot fail.
        unsafe {
            sys::mjv_defaultScene(scene.as_mut());
            sys::mjr_defaultContext(context.as_mut());
            sys::mjv_defaultCamera(camera.as_mut());
            sys::mjv_defaultOption(option.as_mut());
            sys::mjv_defaultPerturb(perturb.as_mut());
        }
        let (m, scn) = (model.as_ptr(), scene.as_mut() as *mut sys::mjvScene);
        // SAFETY: a valid model and a default scene; MuJoCo allocates the scene's buffers
        // (raising mju_error, caught, if it cannot). From here `scene` owns them: it is freed
        // below on every failure path, or by the renderer's `Drop`.
        if let Err(e) = guarded(|| unsafe { sys::mjv_makeScene(m, scn, MAX_GEOMS) }) {
            // SAFETY: mjv_freeScene accepts a partially made scene (it frees what is non-NULL).
            unsafe { sys::mjv_freeScene(scn) };
            return Err(e.into());
        }
        let (sized_ptr, con) = (sized.as_ptr(), context.as_mut() as *mut sys::mjrContext);
        let fontscale = font_scale(height);
        // SAFETY: a GL context is current (made so above; the copy and the scene since did not
        // touch OpenGL), the model copy is valid, and `con` is a default context record. mju_error inside (a failed GL
        // load, an incomplete framebuffer) unwinds to `guarded`.
        let made = guarded(|| unsafe {
            sys::mjr_makeContext(sized_ptr, con, fontscale);
            sys::mjr_setBuffer(sys::mjFB_OFFSCREEN as i32, con);
        });
        drop(sized);
        if let Err(e) = made {
            // SAFETY: the GL context is still current; mjr_freeContext deletes only the GL
            // objects whose names are non-zero, so a half-made context is freed correctly.
            let _ = guarded(|| unsafe { sys::mjr_freeContext(con) });
            // SAFETY: the scene was made above and is freed once, here.
            unsafe { sys::mjv_freeScene(scn) };
            return Err(match e {
                MjError::Engine { message } if is_gl_load_failure(&message) => {
                    let _ = GL_FAILURE.set(message.clone());
                    RenderError::OpenGl { message }
                }
                MjError::Engine { message } if message.contains("framebuffer") => {
                    RenderError::BadSize {
                        width,
                        height,
                        reason: format!("MuJoCo could not make the offscreen buffer: {message}"),
                    }
                }
                other => other.into(),
            });
        }
        let renderer = Renderer {
            ctx,
            model,
            width,
            height,
            target: Target::Offscreen,
            quality,
            gl,
            gl_info,
            scene,
            context,
            camera,
            option,
            perturb,
            warnings: Vec::new(),
            _not_send: PhantomData,
        };
        let (ow, oh) = (renderer.context.offWidth, renderer.context.offHeight);
        if (ow, oh) != (width as i32, height as i32) {
            return Err(RenderError::BadSize {
                width,
                height,
                reason: format!("MuJoCo made a {ow}×{oh} offscreen buffer instead"),
            });
        }
        let mut renderer = renderer;
        renderer.scene.flags[sys::mjRND_SHADOW as usize] = u8::from(quality.shadow_size.is_some());
        renderer.collect_warnings();
        Ok(renderer)
    }

    /// Keeps the warnings MuJoCo raised on this thread during the renderer's last call. Every
    /// `Data` call drains them the same way right after it runs, so none are someone else's.
    fn collect_warnings(&mut self) {
        let new = take_thread_warnings();
        let room = MAX_KEPT_WARNINGS.saturating_sub(self.warnings.len());
        self.warnings.extend(new.into_iter().take(room));
    }

    /// Drains the warnings MuJoCo printed while this renderer worked, e.g. "OpenGL error ... in
    /// or before mjr_makeContext", or a scene too small for all geoms.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Frame width, pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Frame height, pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The anti-aliasing and shadows in use (samples as OpenGL granted them).
    pub fn quality(&self) -> Quality {
        Quality {
            samples: self.context.offSamples.max(0) as u32,
            ..self.quality
        }
    }

    /// The OpenGL renderer and version, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) / OpenGL 4.5
    /// (Compatibility Profile) Mesa 22.3.6": for logs and benchmark reports.
    pub fn gl_info(&self) -> &str {
        &self.gl_info
    }

    /// The model this renderer draws.
    pub fn model(&self) -> &'a Model {
        self.model
    }

    fn check_group(group: usize) -> Result<usize, RenderError> {
        if group < sys::mjNGROUP as usize {
            Ok(group)
        } else {
            Err(MjError::InvalidInput(format!(
                "visibility group {group} does not exist: MuJoCo has groups 0 to {}",
                sys::mjNGROUP - 1
            ))
            .into())
        }
    }

    /// Shows or hides the geoms of a group (0–5, the MJCF `group` attribute). The Panda's links
    /// are in group 1 in the generated scenes.
    pub fn set_geom_group(&mut self, group: usize, visible: bool) -> Result<(), RenderError> {
        let g = Self::check_group(group)?;
        self.option.geomgroup[g] = u8::from(visible);
        Ok(())
    }

    /// Shows or hides the sites of a group (0–5); markers are in group 2 in the generated scenes.
    pub fn set_site_group(&mut self, group: usize, visible: bool) -> Result<(), RenderError> {
        let g = Self::check_group(group)?;
        self.option.sitegroup[g] = u8::from(visible);
        Ok(())
    }

    /// Width of `text` in `font`, pixels (as MuJoCo will draw it, after the replacement of
    /// characters it has no glyph for).
    pub fn text_width(&self, font: Font, text: &str) -> u32 {
        let widths = match font {
            Font::Big => &self.context.charWidthBig,
            _ => &self.context.charWidth,
        };
        printable(text, false)
            .as_bytes()
            .iter()
            .map(|&b| widths[b as usize].max(0) as u32)
            .sum()
    }

    /// Height of one line of `font`, pixels.
    pub fn text_height(&self, font: Font) -> u32 {
        (match font {
            Font::Big => self.context.charHeightBig,
            _ => self.context.charHeight,
        })
        .max(0) as u32
    }

    /// Renders `data` seen from `camera` and reads the frame back.
    pub fn render(&mut self, data: &Data, camera: &Camera) -> Result<Frame, RenderError> {
        self.draw(data, camera)?.finish()
    }

    /// Which geom each pixel shows, seen from `camera`: MuJoCo draws every object of the scene
    /// in a flat colour that encodes its index (`mjRND_SEGMENT` with `mjRND_IDCOLOR`), which is
    /// decoded through the scene. Needs a renderer without anti-aliasing, since blending the id
    /// colours at edges would invent ids.
    pub fn render_geoms(&mut self, data: &Data, camera: &Camera) -> Result<GeomMask, RenderError> {
        if self.context.offSamples > 0 {
            return Err(MjError::InvalidInput(
                "a geom mask needs a renderer without anti-aliasing (Quality::samples = 0)"
                    .to_owned(),
            )
            .into());
        }
        let (seg, id) = (sys::mjRND_SEGMENT as usize, sys::mjRND_IDCOLOR as usize);
        let saved = (self.scene.flags[seg], self.scene.flags[id]);
        self.scene.flags[seg] = 1;
        self.scene.flags[id] = 1;
        let frame = self.render(data, camera);
        self.scene.flags[seg] = saved.0;
        self.scene.flags[id] = saved.1;
        let frame = frame?;
        let ngeom = self.scene.ngeom.max(0) as usize;
        // SAFETY: after mjv_updateScene the scene's `geoms` buffer holds `ngeom` initialised
        // entries (ngeom ≤ maxgeom); it is read while `self` is borrowed, so nothing changes it.
        let scene_geoms: &[sys::mjvGeom] = if ngeom == 0 || self.scene.geoms.is_null() {
            &[]
        } else {
            unsafe { std::slice::from_raw_parts(self.scene.geoms, ngeom) }
        };
        let model_geoms = self.model.ngeom();
        let geoms = frame
            .rgb
            .chunks_exact(3)
            .map(|p| {
                // The colour is segid + 1 in little-endian RGB; 0 is the cleared background.
                let v = usize::from(p[0]) | usize::from(p[1]) << 8 | usize::from(p[2]) << 16;
                match v.checked_sub(1).and_then(|segid| scene_geoms.get(segid)) {
                    Some(g)
                        if g.objtype == sys::mjOBJ_GEOM as i32
                            && (g.objid as usize) < model_geoms
                            && g.objid >= 0 =>
                    {
                        g.objid
                    }
                    _ => -1,
                }
            })
            .collect();
        Ok(GeomMask {
            width: frame.width,
            height: frame.height,
            geoms,
        })
    }

    /// Renders `data` seen from `camera`, and returns the pass in which overlays are drawn
    /// before [`Pass::finish`] reads the frame.
    pub fn draw(&mut self, data: &Data, camera: &Camera) -> Result<Pass<'_, 'a>, RenderError> {
        self.draw_into(data, camera, None, Target::Offscreen)
    }

    /// Renders `data` seen from `camera` into the context's window, `width × height` pixels
    /// (its framebuffer size), drawing `perturbation`'s selection and spring if it is active.
    /// Overlays are drawn in the pass; swap the window's buffers once it is dropped (or read
    /// the window's back buffer with [`Pass::finish`]).
    pub fn draw_window(
        &mut self,
        data: &Data,
        camera: &Camera,
        perturbation: Option<&Perturbation>,
        width: u32,
        height: u32,
    ) -> Result<Pass<'_, 'a>, RenderError> {
        if !self.ctx.has_window() {
            return Err(RenderError::NoWindow);
        }
        if width == 0 || height == 0 {
            return Err(RenderError::BadSize {
                width,
                height,
                reason: "the window has no drawable area (minimised?)".to_owned(),
            });
        }
        self.draw_into(data, camera, perturbation, Target::Window { width, height })
    }

    fn draw_into(
        &mut self,
        data: &Data,
        camera: &Camera,
        perturbation: Option<&Perturbation>,
        target: Target,
    ) -> Result<Pass<'_, 'a>, RenderError> {
        if !std::ptr::eq(data.model(), self.model) {
            return Err(RenderError::ModelMismatch);
        }
        match camera {
            Camera::Fixed(id) => {
                self.model.check_id(ObjKind::Camera, id.index())?;
                self.camera.type_ = sys::mjCAMERA_FIXED as i32;
                self.camera.fixedcamid = id.index() as i32;
            }
            Camera::Free(free) => {
                free.check()?;
                self.camera.type_ = sys::mjCAMERA_FREE as i32;
                self.camera.lookat = free.lookat;
                self.camera.distance = free.distance;
                self.camera.azimuth = free.azimuth_deg;
                self.camera.elevation = free.elevation_deg;
            }
        }
        self.ctx.make_current()?;
        let m = self.model.as_ptr();
        let d = data.as_mut_ptr_for_read();
        let opt: *const sys::mjvOption = self.option.as_ref();
        let pert: *const sys::mjvPerturb = match perturbation {
            Some(p) => p.raw.as_ref(),
            None => self.perturb.as_ref(),
        };
        let cam: *mut sys::mjvCamera = self.camera.as_mut();
        let scn: *mut sys::mjvScene = self.scene.as_mut();
        let con: *mut sys::mjrContext = self.context.as_mut();
        self.target = target;
        let buffer = match target {
            Target::Offscreen => sys::mjFB_OFFSCREEN,
            Target::Window { .. } => sys::mjFB_WINDOW,
        } as i32;
        let viewport = self.full_viewport();
        // SAFETY: model and data belong together (checked above), the records are this
        // renderer's and valid, the camera id is in range (checked), and the GL context is
        // current. mjv_updateScene takes `mjData*` but only reads it, except that it counts a
        // VisualGeomFull warning in `d->warning` if the scene overflows; `Data` is not `Sync`
        // and no Rust view of its warning counters outlives a method call, so nothing observes
        // that write concurrently. mju_error inside unwinds to `guarded`.
        // The perturbation record is the renderer's or the caller's (`Perturbation` owns a
        // valid mjvPerturb); mjv_updateScene only reads it, to draw the selection.
        let drawn = guarded(|| unsafe {
            sys::mjv_updateScene(m, d, opt, pert, cam, sys::mjCAT_ALL as i32, scn);
            sys::mjr_setBuffer(buffer, con);
            sys::mjr_render(viewport, scn, con);
        });
        self.collect_warnings();
        drawn?;
        Ok(Pass { renderer: self })
    }

    /// The size of what is drawn into now, pixels.
    fn target_size(&self) -> (u32, u32) {
        match self.target {
            Target::Offscreen => (self.width, self.height),
            Target::Window { width, height } => (width, height),
        }
    }

    fn full_viewport(&self) -> sys::mjrRect {
        let (width, height) = self.target_size();
        sys::mjrRect {
            left: 0,
            bottom: 0,
            width: width as i32,
            height: height as i32,
        }
    }

    /// A frame-pixel rectangle (origin top left) as an OpenGL viewport (origin bottom left).
    fn gl_rect(&self, r: Rect) -> sys::mjrRect {
        let clamp = |v: i64| v.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32;
        let bottom = i64::from(self.target_size().1) - i64::from(r.y) - i64::from(r.height);
        sys::mjrRect {
            left: r.x,
            bottom: clamp(bottom),
            width: clamp(i64::from(r.width)),
            height: clamp(i64::from(r.height)),
        }
    }
}

impl Drop for Renderer<'_> {
    fn drop(&mut self) {
        let con: *mut sys::mjrContext = self.context.as_mut();
        let scn: *mut sys::mjvScene = self.scene.as_mut();
        // The GPU objects belong to the GL context, so they are deleted with it current. If it
        // cannot be made current, they are left to the context's own destruction (an
        // mjrContext holds GL object names only, no CPU memory).
        if self.ctx.make_current().is_ok() {
            // SAFETY: the context record was made by mjr_makeContext in this context and is
            // freed once, here; `guarded` keeps an (unexpected) mju_error from escaping drop.
            let _ = guarded(|| unsafe { sys::mjr_freeContext(con) });
        }
        // SAFETY: the scene's buffers were allocated by mjv_makeScene and are freed once, here.
        let _ = guarded(|| unsafe { sys::mjv_freeScene(scn) });
    }
}

/// What a renderer draws into.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    /// MuJoCo's offscreen framebuffer, of the renderer's size.
    Offscreen,
    /// The context's window, of its framebuffer size.
    Window { width: u32, height: u32 },
}

/// A mouse motion as MuJoCo's viewer maps it (`mjtMouse`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MouseMove {
    /// Orbit the camera, or turn a perturbation about the vertical and the horizontal axis.
    RotateV,
    /// As `RotateV`, the other pair of axes.
    RotateH,
    /// Move in the vertical plane facing the camera: right/left, and up/down in world z.
    MoveV,
    /// Move in the horizontal plane: right/left and forward/back.
    MoveH,
    /// Zoom the camera (perturbations ignore it).
    Zoom,
}

impl MouseMove {
    fn raw(self) -> i32 {
        (match self {
            MouseMove::RotateV => sys::mjMOUSE_ROTATE_V,
            MouseMove::RotateH => sys::mjMOUSE_ROTATE_H,
            MouseMove::MoveV => sys::mjMOUSE_MOVE_V,
            MouseMove::MoveH => sys::mjMOUSE_MOVE_H,
            MouseMove::Zoom => sys::mjMOUSE_ZOOM,
        }) as i32
    }
}

/// What a click hit: the body of the nearest geom along the ray, and the point, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// The body the hit geom belongs to.
    pub body: BodyId,
    /// The hit geom.
    pub geom: GeomId,
    /// Where the ray hit it, world frame, m.
    pub point: [f64; 3],
}

/// MuJoCo's mouse perturbation (`mjvPerturb`): a spring from a reference pose to a selected
/// body, which [`Perturbation::apply`] turns into a force on the body (`mjv_applyPerturbForce`).
/// In MuJoCo 2.2.2 the translational spring pulls the body's centre of mass with stiffness
/// `visual/map/stiffness` × the body's mass seen at `qpos0` (1 / `body_invweight0`), critically
/// damped; in translation mode the torque is zero.
#[derive(Clone)]
pub struct Perturbation {
    raw: Box<sys::mjvPerturb>,
}

impl std::fmt::Debug for Perturbation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Perturbation")
            .field("body", &self.body())
            .field("active", &self.is_active())
            .field("reference", &self.reference())
            .finish()
    }
}

impl Default for Perturbation {
    fn default() -> Perturbation {
        Perturbation::new()
    }
}

impl Perturbation {
    /// Nothing selected, nothing active.
    pub fn new() -> Perturbation {
        let mut raw = Box::<sys::mjvPerturb>::default();
        // SAFETY: a valid, writable perturbation record; the function only fills in fields.
        unsafe { sys::mjv_defaultPerturb(raw.as_mut()) };
        Perturbation { raw }
    }

    /// The selected body (None: nothing, or the world).
    pub fn body(&self) -> Option<BodyId> {
        (self.raw.select > 0).then(|| BodyId::new_unchecked(self.raw.select as usize))
    }

    /// Selects `body` (highlighted when drawn) without perturbing it; None clears.
    pub fn select(&mut self, body: Option<BodyId>) {
        self.stop();
        self.raw.select = body.map_or(0, |b| b.index() as i32);
        self.raw.skinselect = -1;
    }

    /// Whether the spring is pulling.
    pub fn is_active(&self) -> bool {
        self.raw.active != 0
    }

    /// Stops pulling (the selection stays).
    pub fn stop(&mut self) {
        self.raw.active = 0;
        self.raw.active2 = 0;
    }

    /// The spring's reference position (the selected body's centre of mass at the start,
    /// moved by the mouse), world frame, m.
    pub fn reference(&self) -> [f64; 3] {
        self.raw.refpos
    }

    /// Moves the reference position, world frame, m.
    pub fn set_reference(&mut self, pos: [f64; 3]) {
        self.raw.refpos = pos;
    }

    /// Starts pulling `body` in translation from where its centre of mass is now, without a
    /// camera (the reference is then moved with [`Perturbation::set_reference`]): e.g. the
    /// second hand of a two-hand drag.
    pub fn grab(&mut self, data: &Data, body: BodyId) -> Result<(), MjError> {
        data.model().check_id(ObjKind::Body, body.index())?;
        if body.index() == 0 {
            return Err(MjError::InvalidInput(
                "the world body cannot be perturbed".to_owned(),
            ));
        }
        self.raw.select = body.index() as i32;
        self.raw.skinselect = -1;
        self.raw.refpos = data.body_com(body);
        self.raw.localpos = [0.0; 3];
        self.raw.active = sys::mjPERT_TRANSLATE as i32;
        Ok(())
    }

    /// Adds the spring's force on the selected body to `data`'s `xfrc_applied` (replacing
    /// that body's entry); nothing if inactive. Zero `xfrc_applied` first each step, as the
    /// spring is recomputed from the current state.
    pub fn apply(&self, data: &mut Data) -> Result<(), MjError> {
        if !self.is_active() || self.raw.select <= 0 {
            return Ok(());
        }
        let model = data.model();
        model.check_id(ObjKind::Body, self.raw.select as usize)?;
        let m = model.as_ptr();
        let d = data.as_mut_ptr();
        let pert: *const sys::mjvPerturb = self.raw.as_ref();
        // SAFETY: model and data belong together, the selected body index was checked, and
        // the function writes only the six xfrc_applied entries of that body (after reading
        // its velocity, mj_objectVelocity, which uses the data's current kinematics).
        guarded(|| unsafe { sys::mjv_applyPerturbForce(m, d, pert) })?;
        Ok(())
    }
}

impl Renderer<'_> {
    /// The body under the pixel (x, y) of the last drawn picture (origin top left), as
    /// MuJoCo's viewer picks it (`mjv_select`: a ray from the camera through the pixel, the
    /// nearest visible geom); None for the background.
    pub fn select(&self, data: &Data, x: f64, y: f64) -> Result<Option<Selection>, RenderError> {
        if !std::ptr::eq(data.model(), self.model) {
            return Err(RenderError::ModelMismatch);
        }
        let (w, h) = self.target_size();
        if !(x.is_finite() && y.is_finite()) {
            return Ok(None);
        }
        let (relx, rely) = (x / f64::from(w), (f64::from(h) - y) / f64::from(h));
        let aspect = f64::from(w) / f64::from(h);
        let mut point = [0.0; 3];
        let (mut geom, mut skin) = (-1, -1);
        let (m, d) = (self.model.as_ptr(), data.as_mut_ptr_for_read());
        let (opt, scn): (*const sys::mjvOption, *const sys::mjvScene) =
            (self.option.as_ref(), self.scene.as_ref());
        let (pp, gp, sp) = (
            point.as_mut_ptr(),
            &mut geom as *mut i32,
            &mut skin as *mut i32,
        );
        // SAFETY: model and data belong together (checked); the scene's cameras were set by
        // the last mjv_updateScene; the outputs are valid for 3, 1 and 1 writes. mjv_select
        // only reads the data (ray casting).
        let body =
            guarded(|| unsafe { sys::mjv_select(m, d, opt, aspect, relx, rely, scn, pp, gp, sp) })?;
        if body <= 0 || geom < 0 || geom as usize >= self.model.ngeom() {
            return Ok(None);
        }
        Ok(Some(Selection {
            body: BodyId::new_unchecked(body as usize),
            geom: GeomId::new_unchecked(geom as usize),
            point,
        }))
    }

    /// Where a world point appears in the last drawn picture, pixels from its top left (the
    /// inverse of [`Renderer::select`]'s ray, through MuJoCo's OpenGL camera: the average of
    /// the scene's two eye cameras, its frustum at the near plane, the picture's aspect
    /// ratio); None behind the camera or before anything was drawn.
    pub fn project(&self, point: [f64; 3]) -> Option<(f64, f64)> {
        let cams = &self.scene.camera;
        let avg = |f: fn(&sys::mjvGLCamera) -> [f32; 3]| {
            let (a, b) = (f(&cams[0]), f(&cams[1]));
            [0, 1, 2].map(|k| 0.5 * (f64::from(a[k]) + f64::from(b[k])))
        };
        let pos = avg(|c| c.pos);
        let forward = normalized(avg(|c| c.forward))?;
        let up = normalized(avg(|c| c.up))?;
        let left = normalized(cross(up, forward))?;
        let c = &cams[0];
        let (near, bottom, top, center) = (
            f64::from(c.frustum_near),
            f64::from(c.frustum_bottom),
            f64::from(c.frustum_top),
            f64::from(c.frustum_center),
        );
        let v = [0, 1, 2].map(|k| point[k] - pos[k]);
        let depth = dot(v, forward);
        if depth <= 0.0 || near <= 0.0 || top <= bottom {
            return None;
        }
        let at_near = v.map(|x| x * near / depth);
        let (d_up, d_left) = (dot(at_near, up), dot(at_near, left));
        let (w, h) = self.target_size();
        let halfwidth = 0.5 * f64::from(w) / f64::from(h) * (top - bottom);
        let rely = (d_up - bottom) / (top - bottom);
        let relx = ((-d_left - center) / halfwidth + 1.0) / 2.0;
        Some((relx * f64::from(w), (1.0 - rely) * f64::from(h)))
    }

    /// Starts `perturbation` on what `selection` hit, in translation (`rotate`: in rotation):
    /// the reference starts at the body's centre of mass and the mouse scale is set so that
    /// the reference follows the cursor at the body's depth (`mjv_initPerturb`).
    pub fn start_perturbation(
        &self,
        data: &Data,
        perturbation: &mut Perturbation,
        selection: &Selection,
        rotate: bool,
    ) -> Result<(), RenderError> {
        if !std::ptr::eq(data.model(), self.model) {
            return Err(RenderError::ModelMismatch);
        }
        self.model.check_id(ObjKind::Body, selection.body.index())?;
        let raw = perturbation.raw.as_mut();
        raw.select = selection.body.index() as i32;
        raw.skinselect = -1;
        // The hit point in the body's frame (MuJoCo's viewer keeps it for drawing).
        let xpos = data.body_pos(selection.body);
        let [w, x, y, z] = data.body_quat(selection.body);
        let v = [0, 1, 2].map(|k| selection.point[k] - xpos[k]);
        // v in the body frame: Rᵀ v, with R the rotation matrix of the unit quaternion.
        let r = [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ];
        raw.localpos = [0, 1, 2].map(|i| r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2]);
        let (m, d) = (self.model.as_ptr(), data.as_mut_ptr_for_read());
        let scn: *const sys::mjvScene = self.scene.as_ref();
        let pert: *mut sys::mjvPerturb = raw;
        // SAFETY: model and data belong together (checked), the body index was checked, the
        // scene's cameras were set by the last draw; mjv_initPerturb reads the data and writes
        // only the perturbation record.
        guarded(|| unsafe { sys::mjv_initPerturb(m, d, scn, pert) })?;
        raw.active = (if rotate {
            sys::mjPERT_ROTATE
        } else {
            sys::mjPERT_TRANSLATE
        }) as i32;
        Ok(())
    }

    /// Moves an active perturbation's reference by a mouse motion of (dx, dy) pixels of the
    /// last drawn picture (`mjv_movePerturb`, with the motion relative to its height, as
    /// MuJoCo's viewer does).
    pub fn move_perturbation(
        &self,
        data: &Data,
        perturbation: &mut Perturbation,
        action: MouseMove,
        dx: f64,
        dy: f64,
    ) -> Result<(), RenderError> {
        if !std::ptr::eq(data.model(), self.model) {
            return Err(RenderError::ModelMismatch);
        }
        if !(perturbation.is_active() && dx.is_finite() && dy.is_finite()) {
            return Ok(());
        }
        let h = f64::from(self.target_size().1);
        let (m, d) = (self.model.as_ptr(), data.as_mut_ptr_for_read());
        let scn: *const sys::mjvScene = self.scene.as_ref();
        let pert: *mut sys::mjvPerturb = perturbation.raw.as_mut();
        // SAFETY: as in `start_perturbation`; mjv_movePerturb writes only the record.
        guarded(|| unsafe { sys::mjv_movePerturb(m, d, action.raw(), dx / h, dy / h, scn, pert) })?;
        Ok(())
    }

    /// Moves a free camera by a mouse motion of (dx, dy) pixels of the last drawn picture
    /// (`mjv_moveCamera`, as MuJoCo's viewer).
    pub fn move_camera(
        &self,
        camera: &mut FreeCamera,
        action: MouseMove,
        dx: f64,
        dy: f64,
    ) -> Result<(), RenderError> {
        if !(dx.is_finite() && dy.is_finite()) {
            return Ok(());
        }
        camera.check()?;
        let h = f64::from(self.target_size().1);
        let mut cam = sys::mjvCamera {
            type_: sys::mjCAMERA_FREE as i32,
            lookat: camera.lookat,
            distance: camera.distance,
            azimuth: camera.azimuth_deg,
            elevation: camera.elevation_deg,
            ..Default::default()
        };
        let (m, scn, c) = (
            self.model.as_ptr(),
            self.scene.as_ref() as *const sys::mjvScene,
            &mut cam as *mut sys::mjvCamera,
        );
        // SAFETY: a valid model, the scene of the last draw, a free camera record; the function
        // only writes the camera record.
        guarded(|| unsafe { sys::mjv_moveCamera(m, action.raw(), dx / h, dy / h, scn, c) })?;
        *camera = FreeCamera {
            lookat: cam.lookat,
            distance: cam.distance,
            azimuth_deg: cam.azimuth,
            elevation_deg: cam.elevation,
        };
        Ok(())
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalized(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = dot(a, a).sqrt();
    (n > 1e-12).then(|| a.map(|v| v / n))
}

/// Replaces what MuJoCo's fonts cannot draw: they have glyphs for printable ASCII only, and
/// MuJoCo indexes its 127-entry width tables with the raw byte, so any byte above 126 would be
/// read out of bounds. Tabs become spaces; newlines are kept where `newlines` says so.
fn printable(text: &str, newlines: bool) -> String {
    text.chars()
        .map(|c| match c {
            ' '..='~' => c,
            '\n' if newlines => '\n',
            '\t' => ' ',
            _ => '?',
        })
        .collect()
}

fn c_text(text: &str, newlines: bool) -> CString {
    CString::new(printable(text, newlines)).expect("printable ASCII has no NUL")
}

/// One frame being drawn: the scene is rendered, overlays can be added, and
/// [`Pass::finish`] reads the pixels.
pub struct Pass<'r, 'a> {
    renderer: &'r mut Renderer<'a>,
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

    #[test]
    fn font_scale_follows_the_frame_height() {
        assert_eq!(font_scale(480), 100);
        assert_eq!(font_scale(720), 150);
        assert_eq!(font_scale(240), 100);
        assert_eq!(font_scale(4320), 300);
    }

    #[test]
    fn text_is_reduced_to_what_the_fonts_can_draw() {
        assert_eq!(printable("a\tb\nc→é", false), "a b?c??");
        assert_eq!(printable("x\ny", true), "x\ny");
    }
}
