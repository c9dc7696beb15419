//! Errors of the MuJoCo wrapper, and the one place where MuJoCo's error and warning hooks are
//! turned into Rust values.
//!
//! MuJoCo reports fatal errors through the global hook `mju_user_error`, which must not return
//! (the caller would carry on with corrupt state). The default hook waits on stdin and calls
//! `exit`, which would hang a batch run. We install a hook that unwinds back to the nearest
//! [`guarded`] call with a private payload, where it becomes [`MjError::Engine`]. Every call into
//! MuJoCo that can raise an error goes through [`guarded`]; bindings are generated with the
//! "C-unwind" ABI so that the unwind through MuJoCo's C frames is defined behaviour.
//!
//! Warnings arrive through `mju_user_warning` on the thread that caused them, so they are kept in
//! a thread-local buffer and drained by the caller.

use std::cell::RefCell;
use std::ffi::{c_char, CStr};
use std::fmt;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::OnceLock;

use super::sys;

/// What can go wrong when talking to MuJoCo.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MjError {
    /// The shared library is not the version the bindings were generated from.
    #[error(
        "MuJoCo library version {library} does not match the header version {header} this \
         program was built against; install Debian's libmujoco-dev 2.2.2 and rebuild"
    )]
    VersionMismatch {
        /// `mj_version()` of the loaded library (222 for 2.2.2).
        library: i32,
        /// `mjVERSION_HEADER` of the headers the bindings were generated from.
        header: i32,
    },
    /// The XML could not be parsed or compiled; `message` is MuJoCo's, with the line number.
    #[error("cannot load model {source_name}: {message}")]
    Load {
        /// The file path, or a label for XML given as a string.
        source_name: String,
        /// MuJoCo's compiler message.
        message: String,
    },
    /// The model was refused before MuJoCo compiled it: a file that cannot be read as a model,
    /// or a declaration past a cap of [`mjcf_limits`](super::mjcf_limits) (bodies, degrees of
    /// freedom, geoms, sizes), with the element and line where it is.
    #[error("cannot load model {source_name}: {reason}")]
    Refused {
        /// The file path, or a label for XML given as a string.
        source_name: String,
        /// What was refused, and where (boxed: it is larger than the other variants).
        #[source]
        reason: Box<super::mjcf_limits::LimitError>,
    },
    /// A name look-up found nothing; MuJoCo would have returned -1.
    #[error("the model has no {kind} named {name:?}")]
    UnknownName {
        /// What kind of object was looked up.
        kind: ObjKind,
        /// The name that was not found.
        name: String,
    },
    /// An id that does not index into this model (for example one taken from another model).
    #[error("{kind} id {id} is out of range: the model has {count}")]
    BadId {
        /// What kind of object the id was meant for.
        kind: ObjKind,
        /// The id given.
        id: usize,
        /// How many objects of that kind the model has.
        count: usize,
    },
    /// `mju_error` was raised inside MuJoCo (for example a stack overflow during a step).
    #[error("MuJoCo error: {message}")]
    Engine {
        /// The text MuJoCo passed to `mju_error`.
        message: String,
    },
    /// MuJoCo found NaN, Inf or a huge value in the state or the controls. In 2.2.2 it then
    /// resets the data (or zeroes the controls) and carries on silently; we stop the run instead.
    #[error(
        "simulation became unstable at t = {time:.3} s: {warning} (index {index}); MuJoCo reset the \
         data, so this run is abandoned"
    )]
    Unstable {
        /// Simulation time when the warning was raised, s.
        time: f64,
        /// Which of the [`Warning::RESETTING`] warnings fired.
        warning: Warning,
        /// MuJoCo's `lastinfo` for it: the index of the offending `qpos`/`qvel`/`qacc`/`ctrl`
        /// entry.
        index: i32,
    },
    /// An earlier call on this `Data` failed; its contents cannot be trusted until `reset`.
    #[error("this simulation state failed earlier ({reason}) and must be reset before use")]
    Poisoned {
        /// The earlier error, as text.
        reason: String,
    },
    /// A caller-provided buffer has the wrong length.
    #[error("{what}: buffer has length {got}, expected {expected}")]
    SizeMismatch {
        /// Which buffer (the name of the call or field).
        what: &'static str,
        /// The length the model requires.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// Input that MuJoCo cannot take (an interior NUL in a name, a non-UTF-8 path, ...).
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

/// Kinds of named model objects that the wrapper looks up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjKind {
    /// `mjOBJ_BODY`.
    Body,
    /// `mjOBJ_JOINT`.
    Joint,
    /// `mjOBJ_GEOM`.
    Geom,
    /// `mjOBJ_SITE`.
    Site,
    /// `mjOBJ_ACTUATOR`.
    Actuator,
    /// `mjOBJ_KEY`: a keyframe.
    Key,
    /// `mjOBJ_CAMERA`: a camera of the model (`<camera>`), e.g. the scenes' `front`.
    Camera,
}

impl ObjKind {
    /// The `mjtObj` code MuJoCo uses for this kind.
    pub(crate) fn raw(self) -> i32 {
        (match self {
            ObjKind::Body => sys::mjOBJ_BODY,
            ObjKind::Joint => sys::mjOBJ_JOINT,
            ObjKind::Geom => sys::mjOBJ_GEOM,
            ObjKind::Site => sys::mjOBJ_SITE,
            ObjKind::Actuator => sys::mjOBJ_ACTUATOR,
            ObjKind::Key => sys::mjOBJ_KEY,
            ObjKind::Camera => sys::mjOBJ_CAMERA,
        }) as i32
    }
}

impl fmt::Display for ObjKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ObjKind::Body => "body",
            ObjKind::Joint => "joint",
            ObjKind::Geom => "geom",
            ObjKind::Site => "site",
            ObjKind::Actuator => "actuator",
            ObjKind::Key => "keyframe",
            ObjKind::Camera => "camera",
        })
    }
}

/// MuJoCo's warning kinds (`mjtWarning`), counted per `Data` in `d->warning`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Warning {
    /// `mjWARN_INERTIA`: a (near) singular inertia matrix.
    Inertia,
    /// `mjWARN_CONTACTFULL`: more contacts than `nconmax`.
    ContactFull,
    /// `mjWARN_CNSTRFULL`: more constraints than `njmax`.
    ConstraintFull,
    /// `mjWARN_VGEOMFULL`: more visual geoms than the scene holds.
    VisualGeomFull,
    /// `mjWARN_BADQPOS`: NaN, Inf or a huge value in `qpos`; MuJoCo resets the data.
    BadQpos,
    /// `mjWARN_BADQVEL`: the same in `qvel`; MuJoCo resets the data.
    BadQvel,
    /// `mjWARN_BADQACC`: the same in `qacc`; MuJoCo resets the data.
    BadQacc,
    /// `mjWARN_BADCTRL`: the same in `ctrl`; MuJoCo zeroes the controls.
    BadCtrl,
}

impl Warning {
    /// Every kind, in `mjtWarning` order.
    pub const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VisualGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    /// Warnings after which MuJoCo has reset the data or zeroed the controls.
    pub const RESETTING: [Warning; 4] = [
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    /// Index into `mjData::warning`.
    pub(crate) fn index(self) -> usize {
        (match self {
            Warning::Inertia => sys::mjWARN_INERTIA,
            Warning::ContactFull => sys::mjWARN_CONTACTFULL,
            Warning::ConstraintFull => sys::mjWARN_CNSTRFULL,
            Warning::VisualGeomFull => sys::mjWARN_VGEOMFULL,
            Warning::BadQpos => sys::mjWARN_BADQPOS,
            Warning::BadQvel => sys::mjWARN_BADQVEL,
            Warning::BadQacc => sys::mjWARN_BADQACC,
            Warning::BadCtrl => sys::mjWARN_BADCTRL,
        }) as usize
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Warning::Inertia => "(near) singular inertia matrix",
            Warning::ContactFull => "too many contacts (nconmax)",
            Warning::ConstraintFull => "too many constraints (njmax)",
            Warning::VisualGeomFull => "too many visual geoms",
            Warning::BadQpos => "bad number in qpos",
            Warning::BadQvel => "bad number in qvel",
            Warning::BadQacc => "bad number in qacc",
            Warning::BadCtrl => "bad number in ctrl",
        })
    }
}

/// Payload our error hook unwinds with; private so that no other panic is mistaken for it.
struct EngineUnwind(String);

/// Most warnings kept per thread between two drains; a diverging run can warn every step.
const MAX_KEPT_WARNINGS: usize = 64;

thread_local! {
    static WARNINGS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// The installed `mju_user_error`: never returns, unwinds to the enclosing [`guarded`].
///
/// `resume_unwind` (unlike `panic!`) does not run the panic hook, so nothing is printed.
unsafe extern "C-unwind" fn on_mujoco_error(msg: *const c_char) {
    let text = message_text(msg);
    resume_unwind(Box::new(EngineUnwind(text)));
}

/// The installed `mju_user_warning`: keeps the message for the caller of the current call.
unsafe extern "C-unwind" fn on_mujoco_warning(msg: *const c_char) {
    let text = message_text(msg);
    WARNINGS.with(|w| {
        let mut w = w.borrow_mut();
        if w.len() < MAX_KEPT_WARNINGS {
            w.push(text);
        }
    });
}

fn message_text(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::from("(no message)");
    }
    // SAFETY: MuJoCo passes a NUL-terminated string that lives for the duration of the call.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .trim()
        .to_owned()
}

/// Drains the warnings MuJoCo raised on this thread since the last drain.
pub fn take_thread_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

/// Checks the library version and installs the hooks, once per process. Every constructor of
/// the wrapper calls this first, so no MuJoCo code can run with the default hooks.
pub(crate) fn init() -> Result<(), MjError> {
    static INIT: OnceLock<Result<(), MjError>> = OnceLock::new();
    INIT.get_or_init(|| {
        // SAFETY: mj_version has no preconditions.
        let library = unsafe { sys::mj_version() };
        let header = sys::mjVERSION_HEADER as i32;
        if library != header {
            return Err(MjError::VersionMismatch { library, header });
        }
        // SAFETY: the hooks are plain global function pointers read by MuJoCo when it reports;
        // OnceLock makes this the only write, and it happens before any model exists, so no
        // other thread can be inside MuJoCo reading them.
        unsafe {
            sys::mju_user_error = Some(on_mujoco_error);
            sys::mju_user_warning = Some(on_mujoco_warning);
        }
        Ok(())
    })
    .clone()
}

/// Runs `f`, which calls into MuJoCo, and turns an `mju_error` raised inside it into
/// [`MjError::Engine`]. Any other panic is passed on unchanged.
pub(crate) fn guarded<R>(f: impl FnOnce() -> R) -> Result<R, MjError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(value) => Ok(value),
        Err(payload) => match payload.downcast::<EngineUnwind>() {
            Ok(engine) => Err(MjError::Engine { message: engine.0 }),
            Err(other) => resume_unwind(other),
        },
    }
}
