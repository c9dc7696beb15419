//! What a [`Data`] says of the dynamics at its state: the active contacts and their forces,
//! the Jacobians of sites and points, and the joint-space mass matrix (dense, sparse, solved).

use super::Data;
use crate::mujoco::error::{guarded, MjError, ObjKind};
use crate::mujoco::model::{BodyId, GeomId, SiteId};
use crate::mujoco::sys;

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

impl Data<'_> {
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
    ///
    /// [`Model::nm`]: crate::mujoco::Model::nm
    /// [`Model::mass_sparse_index`]: crate::mujoco::Model::mass_sparse_index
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
