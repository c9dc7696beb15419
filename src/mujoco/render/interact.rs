//! The mouse, as MuJoCo's viewer maps it: what a click selects ([`Selection`]), where a world
//! point appears, MuJoCo's perturbation spring ([`Perturbation`]) that pulls a selected body,
//! and the motions of a free camera.

use super::camera::FreeCamera;
use super::context::RenderError;
use super::renderer::Renderer;
use crate::mujoco::data::Data;
use crate::mujoco::error::{guarded, MjError, ObjKind};
use crate::mujoco::model::{BodyId, GeomId};
use crate::mujoco::sys;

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
    pub(super) raw: Box<sys::mjvPerturb>,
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
