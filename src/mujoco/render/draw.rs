//! Drawing a [`Data`] into a renderer's offscreen buffer or its context's window, and reading
//! the frame or a geom mask back.

use super::camera::Camera;
use super::context::RenderError;
use super::frame::{Frame, GeomMask};
use super::interact::Perturbation;
use super::overlay::Pass;
use super::renderer::{Renderer, Target};
use crate::mujoco::data::Data;
use crate::mujoco::error::{guarded, MjError, ObjKind};
use crate::mujoco::sys;

impl<'a> Renderer<'a> {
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
}
