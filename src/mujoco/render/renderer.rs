//! [`Renderer`]: the owner of what MuJoCo allocates for drawing (the abstract scene, the GPU
//! resources of `mjrContext`, the camera, option and perturbation records), built for a
//! model and a frame size once an OpenGL context is current, and freed on drop.

use std::marker::PhantomData;

use super::camera::Quality;
use super::context::{
    is_gl_load_failure, Gl, GlContext, RenderError, GL_FAILURE, GL_MAX_RENDERBUFFER_SIZE,
    GL_MAX_VIEWPORT_DIMS, GL_RENDERER, GL_VERSION,
};
use super::frame::Rect;
use super::text::{printable, Font};
use super::MAX_PIXELS;
use crate::mujoco::error::{guarded, init, take_thread_warnings, MjError};
use crate::mujoco::model::Model;
use crate::mujoco::sys;

/// Most MuJoCo warnings a renderer keeps until [`Renderer::take_warnings`].
const MAX_KEPT_WARNINGS: usize = 64;

/// Size of the scene's geom buffer: MuJoCo's own samples (`simulate`, `record`) use 2000, far
/// above what the dual-arm scenes need (about 60 geoms and 40 sites, plus decorations). On
/// overflow MuJoCo drops the extra geoms and counts a `VisualGeomFull` warning in the data.
const MAX_GEOMS: i32 = 2000;

/// Draws a [`Data`](crate::mujoco::Data) into frames of a fixed size: the owner of MuJoCo's
/// scene, GPU context, camera, option and perturbation records.
///
/// Not `Send` (the raw pointers inside make it so, and `PhantomData` says so explicitly): its
/// GPU resources belong to an OpenGL context that is current on the thread that made it, and
/// an OpenGL context is current on one thread at a time. Use one context and one renderer per
/// thread.
pub struct Renderer<'a> {
    pub(super) ctx: &'a dyn GlContext,
    pub(super) model: &'a Model,
    pub(super) width: u32,
    pub(super) height: u32,
    /// What the last `draw` drew into: the offscreen buffer (`width × height`) or the window
    /// (its framebuffer size then). Overlays and read-back use its size.
    pub(super) target: Target,
    pub(super) quality: Quality,
    pub(super) gl: Gl,
    pub(super) gl_info: String,
    pub(super) scene: Box<sys::mjvScene>,
    pub(super) context: Box<sys::mjrContext>,
    pub(super) camera: Box<sys::mjvCamera>,
    pub(super) option: Box<sys::mjvOption>,
    pub(super) perturb: Box<sys::mjvPerturb>,
    /// Warnings MuJoCo printed during this renderer's calls (OpenGL errors, a full scene).
    pub(super) warnings: Vec<String>,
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
    pub(super) fn collect_warnings(&mut self) {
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

    /// The size of what is drawn into now, pixels.
    pub(super) fn target_size(&self) -> (u32, u32) {
        match self.target {
            Target::Offscreen => (self.width, self.height),
            Target::Window { width, height } => (width, height),
        }
    }

    pub(super) fn full_viewport(&self) -> sys::mjrRect {
        let (width, height) = self.target_size();
        sys::mjrRect {
            left: 0,
            bottom: 0,
            width: width as i32,
            height: height as i32,
        }
    }

    /// A frame-pixel rectangle (origin top left) as an OpenGL viewport (origin bottom left).
    pub(super) fn gl_rect(&self, r: Rect) -> sys::mjrRect {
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
pub(super) enum Target {
    /// MuJoCo's offscreen framebuffer, of the renderer's size.
    Offscreen,
    /// The context's window, of its framebuffer size.
    Window { width: u32, height: u32 },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn font_scale_follows_the_frame_height() {
        assert_eq!(font_scale(480), 100);
        assert_eq!(font_scale(720), 150);
        assert_eq!(font_scale(240), 100);
        assert_eq!(font_scale(4320), 300);
    }
}
