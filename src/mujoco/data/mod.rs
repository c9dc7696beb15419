//! [`Data`]: the simulation state of one run, borrowed from its [`Model`].
//!
//! Every call that can make MuJoCo raise an error or silently reset the state goes through
//! [`Data::run`], which converts `mju_error` into [`MjError::Engine`] and MuJoCo's "bad number"
//! warnings (after which 2.2.2 resets the data and carries on) into [`MjError::Unstable`]. After
//! either, the `Data` is poisoned: every stepping call fails until [`Data::reset`].
//!
//! One job per file: this one owns the `mjData` (its memory, its time, the checked views of its
//! arrays); `step` runs MuJoCo's routines on it and keeps the poisoned state and the warnings,
//! `state` views the state and the poses it derives, and `dynamics` gives the contacts,
//! Jacobians and mass matrix.

mod dynamics;
mod state;
mod step;

pub use dynamics::Contact;

use std::ptr::NonNull;

use super::error::{guarded, init, take_thread_warnings, MjError, ObjKind};
use super::model::Model;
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
}
