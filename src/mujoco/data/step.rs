//! Running MuJoCo's routines on a [`Data`]: every call that can raise an error or silently
//! reset the state goes through one guard, which poisons the state after a failure; resets,
//! and the warnings MuJoCo counted or printed.

use super::Data;
use crate::mujoco::error::{guarded, MjError, ObjKind, Warning};
use crate::mujoco::model::KeyId;
use crate::mujoco::sys;

impl Data<'_> {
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
}
