//! [`Data`]: the simulation state of one run, borrowed from its [`Model`].
//!
//! Every call that can make MuJoCo raise an error or silently reset the state goes through
//! [`Data::run`], which converts `mju_error` into [`MjError::Engine`] and MuJoCo's "bad number"
//! warnings (after which 2.2.2 resets the data and carries on) into [`MjError::Unstable`]. After
//! either, the `Data` is poisoned: every stepping call fails until [`Data::reset`].

use std::ptr::NonNull;

use super::error::{guarded, init, take_thread_warnings, MjError, ObjKind, Warning};
use super::model::{BodyId, CameraId, GeomId, KeyId, Model, SiteId};
use super::sys;

/// The simulation state (`mjData`) of one run of a [`Model`].
pub struct Data<'m> {
    raw: NonNull<sys::mjData>,
    model: &'m Model,
    /// Why the state cannot be trusted, if an earlier call failed.
    poisoned: Option<String>,
    /// Warnings MuJoCo printed during calls on this `Data` since the last drain.
    warnings: Vec<String>,
}

// SAFETY: an mjData is a self-contained block of memory owned by this value; it holds no
// pointer to thread-local state and MuJoCo keeps no per-thread bookkeeping for it. It refers to
// its model only through the `&'m Model` we pass on each call, and `Model` is `Sync`. `Data` is
// deliberately not `Sync`: `&Data` methods such as `jac_site` still let MuJoCo use scratch
// memory, so concurrent use of one `Data` is not allowed.
unsafe impl Send for Data<'_> {}

impl Drop for Data<'_> {
    fn drop(&mut self) {
        // SAFETY: `raw` came from mj_makeData and is freed exactly once, here.
        unsafe { sys::mj_deleteData(self.raw.as_ptr()) };
    }
}

impl std::fmt::Debug for Data<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time", &self.time())
            .field("poisoned", &self.poisoned)
            .finish()
    }
}

/// One active contact, as MuJoCo reports it after collision detection.
#[repr(transparent)]
pub struct Contact(sys::mjContact);

impl Contact {
    /// Signed distance between the surfaces, m (negative: penetration).
    pub fn dist(&self) -> f64 {
        self.0.dist
    }
    /// Contact point in the world frame, m.
    pub fn pos(&self) -> [f64; 3] {
        self.0.pos
    }
    /// Contact frame, row-major; its first row is the contact normal.
    pub fn frame(&self) -> [f64; 9] {
        self.0.frame
    }
    /// The two geoms in contact.
    pub fn geoms(&self) -> (GeomId, GeomId) {
        (
            GeomId::new_unchecked(self.0.geom1 as usize),
            GeomId::new_unchecked(self.0.geom2 as usize),
        )
    }
    /// Whether the contact is excluded from the constraint solver (it is in the margin only).
    pub fn excluded(&self) -> bool {
        self.0.exclude != 0
    }
}

impl<'m> Data<'m> {
    /// Allocates the state for `model`, at its default (qpos0) configuration.
    pub fn new(model: &'m Model) -> Result<Data<'m>, MjError> {
        init()?;
        // SAFETY: the model is valid; mj_makeData raises mju_error (caught) if it cannot
        // allocate, and returns NULL in some other failure paths, both handled.
        let raw = guarded(|| unsafe { sys::mj_makeData(model.as_ptr()) })?;
        let raw = NonNull::new(raw).ok_or_else(|| MjError::Engine {
            message: "mj_makeData returned no data (out of memory?)".to_owned(),
        })?;
        let mut data = Data {
            raw,
            model,
            poisoned: None,
            warnings: Vec::new(),
        };
        data.collect_warnings();
        Ok(data)
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    fn raw(&self) -> &sys::mjData {
        // SAFETY: valid for the lifetime of `self`.
        unsafe { self.raw.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut sys::mjData {
        // SAFETY: valid, and `&mut self` makes the access exclusive.
        unsafe { self.raw.as_mut() }
    }

    fn collect_warnings(&mut self) {
        let new = take_thread_warnings();
        self.warnings.extend(new);
    }

    /// Runs one MuJoCo routine on this state: refuses if the state is poisoned, catches
    /// `mju_error`, and detects the silent resets that NaN or divergence cause.
    fn run(
        &mut self,
        what: &str,
        call: unsafe extern "C-unwind" fn(*const sys::mjModel, *mut sys::mjData),
    ) -> Result<(), MjError> {
        if let Some(reason) = &self.poisoned {
            return Err(MjError::Poisoned {
                reason: reason.clone(),
            });
        }
        let time_before = self.time();
        let before = self.warning_counts();
        let (m, d) = (self.model.as_ptr(), self.raw.as_ptr());
        // SAFETY: model and data are valid and belong together (`Data<'m>` is only ever made
        // from `model`), and `&mut self` gives exclusive access to the data.
        let result = guarded(|| unsafe { call(m, d) });
        self.collect_warnings();
        let failure = match result {
            Err(e) => Some(e),
            Ok(()) => self.new_bad_number(&before, time_before),
        };
        match failure {
            None => Ok(()),
            Some(e) => {
                self.poisoned = Some(format!("{what}: {e}"));
                Err(e)
            }
        }
    }

    /// The first "bad number" warning raised since `before`, as an error. A healthy `Data`
    /// always has these counters at zero (any increase poisons it, and `reset` clears them), so
    /// a change in any of them means MuJoCo reset the data or zeroed the controls.
    fn new_bad_number(&self, before: &[i32; 8], time: f64) -> Option<MjError> {
        let after = self.warning_counts();
        Warning::RESETTING.iter().find_map(|&w| {
            (after[w.index()] != before[w.index()]).then(|| MjError::Unstable {
                time,
                warning: w,
                index: self.raw().warning[w.index()].lastinfo,
            })
        })
    }

    /// Advances the simulation by one time step (`mj_step`).
    pub fn step(&mut self) -> Result<(), MjError> {
        self.run("mj_step", sys::mj_step)
    }

    /// First half of a step (`mj_step1`): positions and velocities are evaluated, so the
    /// kinematics, Jacobians and mass matrix describe the current state. Set controls, then
    /// call [`Data::step2`]. Note that MuJoCo uses Euler for a split step even if RK4 is set.
    pub fn step1(&mut self) -> Result<(), MjError> {
        self.run("mj_step1", sys::mj_step1)
    }

    /// Second half of a step (`mj_step2`): applies the controls and integrates.
    pub fn step2(&mut self) -> Result<(), MjError> {
        self.run("mj_step2", sys::mj_step2)
    }

    /// Computes everything derived from the current state without integrating (`mj_forward`).
    pub fn forward(&mut self) -> Result<(), MjError> {
        self.run("mj_forward", sys::mj_forward)
    }

    /// Resets to the model's default state (qpos0, zero velocity and controls) and clears the
    /// poisoned flag and the warning counters.
    pub fn reset(&mut self) {
        // SAFETY: valid model and data that belong together; mj_resetData cannot fail.
        unsafe { sys::mj_resetData(self.model.as_ptr(), self.raw.as_ptr()) };
        self.poisoned = None;
    }

    /// Resets to a keyframe of the model, like [`Data::reset`].
    pub fn reset_to_key(&mut self, key: KeyId) -> Result<(), MjError> {
        self.model.check_id(ObjKind::Key, key.index())?;
        // SAFETY: the key index was checked against this model.
        unsafe {
            sys::mj_resetDataKeyframe(self.model.as_ptr(), self.raw.as_ptr(), key.index() as i32)
        };
        self.poisoned = None;
        Ok(())
    }

    /// Whether an earlier failure left this state unusable until `reset`.
    pub fn is_poisoned(&self) -> bool {
        self.poisoned.is_some()
    }

    /// How often MuJoCo raised each warning since the last reset, indexed like [`Warning::ALL`].
    pub fn warning_counts(&self) -> [i32; 8] {
        let mut counts = [0; 8];
        for (c, w) in counts.iter_mut().zip(Warning::ALL) {
            *c = self.raw().warning[w.index()].number;
        }
        counts
    }

    /// How often `warning` was raised since the last reset.
    pub fn warning_count(&self, warning: Warning) -> i32 {
        self.raw().warning[warning.index()].number
    }

    /// Drains the warning messages MuJoCo printed during calls on this state.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Simulation time, s.
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    /// Sets the simulation time, s.
    pub fn set_time(&mut self, t: f64) {
        self.raw_mut().time = t;
    }

    /// A view of `len` numbers of one of the data's arrays.
    fn array(&self, ptr: *const f64, len: usize) -> &[f64] {
        // SAFETY: `ptr` is one of mjData's arrays, and callers pass its size from the model.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }

    fn array_mut(&mut self, ptr: *mut f64, len: usize) -> &mut [f64] {
        // SAFETY: as `array`, and `&mut self` makes the view exclusive.
        unsafe { std::slice::from_raw_parts_mut(ptr, len) }
    }

    /// Joint positions (nq).
    pub fn qpos(&self) -> &[f64] {
        self.array(self.raw().qpos, self.model.nq())
    }
    /// Joint positions (nq), writable; call `forward` before reading derived quantities.
    pub fn qpos_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qpos, self.model.nq());
        self.array_mut(p, n)
    }
    /// Joint velocities (nv).
    pub fn qvel(&self) -> &[f64] {
        self.array(self.raw().qvel, self.model.nv())
    }
    /// Joint velocities (nv), writable.
    pub fn qvel_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qvel, self.model.nv());
        self.array_mut(p, n)
    }
    /// The constraint solver's warm start (nv): with qpos, qvel, ctrl and the applied forces it
    /// makes the next step exactly reproducible (same solver iterations).
    pub fn qacc_warmstart(&self) -> &[f64] {
        self.array(self.raw().qacc_warmstart, self.model.nv())
    }
    /// The solver's warm start (nv), writable, to restore a saved state exactly.
    pub fn qacc_warmstart_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qacc_warmstart, self.model.nv());
        self.array_mut(p, n)
    }
    /// Joint accelerations (nv), from the last forward dynamics.
    pub fn qacc(&self) -> &[f64] {
        self.array(self.raw().qacc, self.model.nv())
    }
    /// Actuator controls (nu).
    pub fn ctrl(&self) -> &[f64] {
        self.array(self.raw().ctrl, self.model.nu())
    }
    /// Actuator controls (nu), writable; read by the next step.
    pub fn ctrl_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().ctrl, self.model.nu());
        self.array_mut(p, n)
    }
    /// Actuator lengths (nu): the joint or tendon position each actuator acts on, m or rad.
    pub fn actuator_length(&self) -> &[f64] {
        self.array(self.raw().actuator_length, self.model.nu())
    }
    /// Bias forces (nv): gravity, Coriolis and centrifugal, i.e. `mj_rne` at zero acceleration.
    pub fn qfrc_bias(&self) -> &[f64] {
        self.array(self.raw().qfrc_bias, self.model.nv())
    }
    /// Actuator forces in joint space (nv).
    pub fn qfrc_actuator(&self) -> &[f64] {
        self.array(self.raw().qfrc_actuator, self.model.nv())
    }
    /// Constraint forces in joint space (nv): contacts, limits, equalities.
    pub fn qfrc_constraint(&self) -> &[f64] {
        self.array(self.raw().qfrc_constraint, self.model.nv())
    }
    /// Applied generalised forces (nv), user input.
    pub fn qfrc_applied(&self) -> &[f64] {
        self.array(self.raw().qfrc_applied, self.model.nv())
    }
    /// Applied generalised forces (nv), writable; they persist until overwritten.
    pub fn qfrc_applied_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().qfrc_applied, self.model.nv());
        self.array_mut(p, n)
    }
    /// Applied Cartesian wrenches (nbody × 6: force, then torque, world frame, at each body's
    /// centre of mass), user input.
    pub fn xfrc_applied(&self) -> &[f64] {
        self.array(self.raw().xfrc_applied, 6 * self.model.nbody())
    }
    /// Applied Cartesian wrenches (nbody × 6, as [`Self::xfrc_applied`]), writable; they
    /// persist until overwritten.
    pub fn xfrc_applied_mut(&mut self) -> &mut [f64] {
        let (p, n) = (self.raw().xfrc_applied, 6 * self.model.nbody());
        self.array_mut(p, n)
    }

    /// Position of a site in the world frame, m.
    pub fn site_pos(&self, site: SiteId) -> [f64; 3] {
        let s = self.checked(ObjKind::Site, site.index());
        let p = self.array(self.raw().site_xpos, 3 * self.model.nsite());
        [p[3 * s], p[3 * s + 1], p[3 * s + 2]]
    }

    /// Orientation of a site in the world frame, row-major 3×3.
    pub fn site_mat(&self, site: SiteId) -> [f64; 9] {
        let s = self.checked(ObjKind::Site, site.index());
        let m = self.array(self.raw().site_xmat, 9 * self.model.nsite());
        m[9 * s..9 * s + 9].try_into().expect("9 entries")
    }

    /// Position of a body frame in the world frame, m.
    pub fn body_pos(&self, body: BodyId) -> [f64; 3] {
        let b = self.checked(ObjKind::Body, body.index());
        let p = self.array(self.raw().xpos, 3 * self.model.nbody());
        [p[3 * b], p[3 * b + 1], p[3 * b + 2]]
    }

    /// Orientation of a body frame in the world frame, quaternion w, x, y, z.
    pub fn body_quat(&self, body: BodyId) -> [f64; 4] {
        let b = self.checked(ObjKind::Body, body.index());
        let q = self.array(self.raw().xquat, 4 * self.model.nbody());
        [q[4 * b], q[4 * b + 1], q[4 * b + 2], q[4 * b + 3]]
    }

    /// Centre of mass of a body in the world frame, m (`xipos`): where `xfrc_applied` acts.
    pub fn body_com(&self, body: BodyId) -> [f64; 3] {
        let b = self.checked(ObjKind::Body, body.index());
        let p = self.array(self.raw().xipos, 3 * self.model.nbody());
        [p[3 * b], p[3 * b + 1], p[3 * b + 2]]
    }

    /// 6-D velocity [rot; lin] of a body (`cvel`): world axes, about the centre of mass of the
    /// subtree the body belongs to (not about the body's origin).
    pub fn body_cvel(&self, body: BodyId) -> [f64; 6] {
        let b = self.checked(ObjKind::Body, body.index());
        let v = self.array(self.raw().cvel, 6 * self.model.nbody());
        v[6 * b..6 * b + 6].try_into().expect("6 entries")
    }

    /// Position of a camera in the world frame, m (`cam_xpos`, computed by `forward`).
    pub fn camera_pos(&self, camera: CameraId) -> [f64; 3] {
        let c = self.checked(ObjKind::Camera, camera.index());
        let p = self.array(self.raw().cam_xpos, 3 * self.model.ncam());
        [p[3 * c], p[3 * c + 1], p[3 * c + 2]]
    }

    /// Orientation of a camera in the world frame, row-major 3×3 (`cam_xmat`): its columns are
    /// the camera's x (image right), y (image up) and z axes; the camera looks along −z.
    pub fn camera_mat(&self, camera: CameraId) -> [f64; 9] {
        let c = self.checked(ObjKind::Camera, camera.index());
        let m = self.array(self.raw().cam_xmat, 9 * self.model.ncam());
        m[9 * c..9 * c + 9].try_into().expect("9 entries")
    }

    /// The raw pointer, for MuJoCo routines that take `mjData*` but only read it (see the
    /// renderer). Callers must not let MuJoCo write through it while Rust views are alive.
    pub(crate) fn as_mut_ptr_for_read(&self) -> *mut sys::mjData {
        self.raw.as_ptr()
    }

    /// The raw pointer for a MuJoCo routine that writes the data; `&mut self` makes the
    /// access exclusive for as long as the pointer is used within the caller's call.
    pub(crate) fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.raw.as_ptr()
    }

    /// Contacts found by the last collision detection.
    pub fn contacts(&self) -> &[Contact] {
        let n = self.raw().ncon.max(0) as usize;
        if n == 0 {
            return &[];
        }
        // SAFETY: `contact` holds `ncon` initialised entries, and `Contact` is a transparent
        // wrapper of `mjContact`, so the cast keeps layout and alignment.
        unsafe { std::slice::from_raw_parts(self.raw().contact as *const Contact, n) }
    }

    /// The wrench of contact `index` (`mj_contactForce`) in its contact frame: normal force
    /// first, then the tangential ones, then torques; N and Nm. `None` for a bad index.
    pub fn contact_force(&self, index: usize) -> Option<[f64; 6]> {
        if index >= self.contacts().len() {
            return None;
        }
        let mut out = [0.0; 6];
        // SAFETY: the index is below ncon; `out` has the 6 entries MuJoCo writes.
        unsafe {
            sys::mj_contactForce(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                index as i32,
                out.as_mut_ptr(),
            )
        };
        Some(out)
    }

    /// Checks an id against the model; an id from another model is a programming error.
    fn checked(&self, kind: ObjKind, id: usize) -> usize {
        if let Err(e) = self.model.check_id(kind, id) {
            panic!("{e}: an id from another model was used");
        }
        id
    }

    fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), MjError> {
        if got == expected {
            Ok(())
        } else {
            Err(MjError::SizeMismatch {
                what,
                expected,
                got,
            })
        }
    }

    /// Translational and rotational Jacobians of a site (`mj_jacSite`), each row-major 3 × nv,
    /// for the kinematics of the last `forward`/`step1`. Either output may be omitted.
    pub fn jac_site(
        &self,
        site: SiteId,
        jacp: Option<&mut [f64]>,
        jacr: Option<&mut [f64]>,
    ) -> Result<(), MjError> {
        let s = self.checked(ObjKind::Site, site.index());
        let nv3 = 3 * self.model.nv();
        let jacp = Self::out_ptr("jacp", jacp, nv3)?;
        let jacr = Self::out_ptr("jacr", jacr, nv3)?;
        // SAFETY: ids checked, buffers have 3·nv entries or are NULL, which MuJoCo allows.
        unsafe { sys::mj_jacSite(self.model.as_ptr(), self.raw.as_ptr(), jacp, jacr, s as i32) };
        Ok(())
    }

    /// Jacobians of a world-frame point attached to `body` (`mj_jac`), each row-major 3 × nv.
    pub fn jac(
        &self,
        body: BodyId,
        point: [f64; 3],
        jacp: Option<&mut [f64]>,
        jacr: Option<&mut [f64]>,
    ) -> Result<(), MjError> {
        let b = self.checked(ObjKind::Body, body.index());
        let nv3 = 3 * self.model.nv();
        let jacp = Self::out_ptr("jacp", jacp, nv3)?;
        let jacr = Self::out_ptr("jacr", jacr, nv3)?;
        // SAFETY: as in `jac_site`; the point is read only.
        unsafe {
            sys::mj_jac(
                self.model.as_ptr(),
                self.raw.as_ptr(),
                jacp,
                jacr,
                point.as_ptr(),
                b as i32,
            )
        };
        Ok(())
    }

    fn out_ptr(
        what: &'static str,
        buf: Option<&mut [f64]>,
        len: usize,
    ) -> Result<*mut f64, MjError> {
        match buf {
            None => Ok(std::ptr::null_mut()),
            Some(b) => {
                Self::check_len(what, b.len(), len)?;
                Ok(b.as_mut_ptr())
            }
        }
    }

    /// The dense joint-space mass matrix M (`mj_fullM`), row-major nv × nv, for the state of the
    /// last `forward`/`step1`.
    pub fn full_mass_matrix(&self, dst: &mut [f64]) -> Result<(), MjError> {
        let nv = self.model.nv();
        Self::check_len("mass matrix", dst.len(), nv * nv)?;
        // SAFETY: dst has nv² entries; qM is the data's sparse mass matrix.
        unsafe { sys::mj_fullM(self.model.as_ptr(), dst.as_mut_ptr(), self.raw().qM) };
        Ok(())
    }

    /// The joint-space mass matrix in MuJoCo's sparse layout (`qM`, [`Model::nm`] entries;
    /// [`Model::mass_sparse_index`] says where M\[i, j\] is), for the state of the last
    /// `forward`/`step1`. Reading a few entries from here costs nothing, where
    /// [`Data::full_mass_matrix`] fills all nv² of them.
    pub fn mass_sparse(&self) -> &[f64] {
        self.array(self.raw().qM, self.model.nm())
    }

    /// Solves M x = y in place for one or more right-hand sides stored one after the other
    /// (`mj_solveM`, using the factorisation of the last `forward`/`step1`).
    pub fn solve_mass(&mut self, xy: &mut [f64]) -> Result<(), MjError> {
        let nv = self.model.nv();
        if nv == 0 || xy.is_empty() || !xy.len().is_multiple_of(nv) {
            // Report the nearest whole number of right-hand sides (at least one).
            return Err(MjError::SizeMismatch {
                what: "mass solve (a multiple of nv)",
                expected: nv * (xy.len() / nv.max(1)).max(1),
                got: xy.len(),
            });
        }
        let n = (xy.len() / nv) as i32;
        let (m, d) = (self.model.as_ptr(), self.raw.as_ptr());
        let p = xy.as_mut_ptr();
        // SAFETY: x == y is allowed by MuJoCo; the buffer holds n·nv numbers. solveM may use the
        // data's stack, so it is guarded like a step.
        guarded(|| unsafe { sys::mj_solveM(m, d, p, p, n) })
    }
}
