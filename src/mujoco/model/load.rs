//! Compiling a [`Model`] from an MJCF file or from XML text, after the caps of
//! [`mjcf_limits`]; and copying one.

use std::ffi::{c_char, c_int, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

use super::Model;
use crate::mujoco::error::{guarded, init, MjError};
use crate::mujoco::mjcf_limits::{self, LimitError};
use crate::mujoco::sys;

/// Size of the buffer MuJoCo writes load errors into; its messages are one or two lines.
const LOAD_ERROR_CAPACITY: usize = 1024;

/// File name under which an XML string is placed in the virtual file system.
const VFS_FILE_NAME: &str = "model.xml";

impl Model {
    /// Loads and compiles an MJCF (or URDF) file. Included files and assets are resolved
    /// relative to it. On failure the error carries MuJoCo's message with the line number.
    ///
    /// Before MuJoCo sees it, the file (at most [`mjcf_limits::MAX_MODEL_BYTES`], UTF-8) and
    /// its includes are scanned and refused ([`MjError::Refused`]) if they declare more than
    /// the caps of [`mjcf_limits`]: bodies, degrees of freedom, geoms, height-field and texture
    /// sizes, asset file sizes and the allocation sizes of `<size>`.
    pub fn from_xml_file(path: impl AsRef<Path>) -> Result<Model, MjError> {
        init()?;
        let path = path.as_ref();
        let source_name = path.display().to_string();
        let text = path.to_str().ok_or_else(|| {
            MjError::InvalidInput(format!("the path {source_name} is not valid UTF-8"))
        })?;
        let c_path = CString::new(text).map_err(|_| {
            MjError::InvalidInput(format!("the path {source_name:?} contains a NUL byte"))
        })?;
        // MuJoCo's own message for a missing file is terse; say plainly what is wrong.
        if !path.is_file() {
            return Err(MjError::Load {
                source_name,
                message: "no such file".to_owned(),
            });
        }
        // What the model declares is checked before MuJoCo allocates it (mjcf_limits).
        let refuse = |reason: LimitError| MjError::Refused {
            source_name: source_name.clone(),
            reason: Box::new(reason),
        };
        let text =
            mjcf_limits::read_model_file(path, mjcf_limits::MAX_MODEL_BYTES).map_err(refuse)?;
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        mjcf_limits::check(&text, dir).map_err(refuse)?;
        Self::load(&c_path, None, source_name)
    }

    /// Compiles a model from MJCF text. MuJoCo 2.2.2 has no string loader, so the text is put
    /// into a virtual file system under a fixed name and loaded from there; `<include>` and
    /// asset files therefore cannot be resolved from disk. The text is checked against the
    /// caps of [`mjcf_limits`] first, as in [`Model::from_xml_file`].
    pub fn from_xml_str(xml: &str) -> Result<Model, MjError> {
        init()?;
        let source_name = "<xml string>";
        let refuse = |reason: LimitError| MjError::Refused {
            source_name: source_name.to_owned(),
            reason: Box::new(reason),
        };
        if xml.is_empty() {
            return Err(MjError::Load {
                source_name: source_name.to_owned(),
                message: "the XML text is empty".to_owned(),
            });
        }
        if xml.len() as u64 > mjcf_limits::MAX_MODEL_BYTES {
            return Err(refuse(LimitError::TextTooLarge {
                bytes: xml.len() as u64,
                cap: mjcf_limits::MAX_MODEL_BYTES,
            }));
        }
        mjcf_limits::check(xml, Path::new(".")).map_err(refuse)?;
        let vfs = Vfs::with_file(VFS_FILE_NAME, xml.as_bytes())?;
        let name = CString::new(VFS_FILE_NAME).expect("constant has no NUL");
        Self::load(&name, Some(&vfs), source_name.to_owned())
    }

    fn load(c_path: &CStr, vfs: Option<&Vfs>, source_name: String) -> Result<Model, MjError> {
        let mut error = vec![0 as c_char; LOAD_ERROR_CAPACITY];
        let vfs_ptr = vfs.map_or(std::ptr::null(), |v| v.as_ptr());
        let raw = guarded(|| {
            // SAFETY: the path is NUL-terminated, the VFS (if any) is initialised and outlives
            // the call, and `error` has the length we pass.
            unsafe {
                sys::mj_loadXML(
                    c_path.as_ptr(),
                    vfs_ptr,
                    error.as_mut_ptr(),
                    LOAD_ERROR_CAPACITY as c_int,
                )
            }
        })?;
        // SAFETY: MuJoCo NUL-terminates the message within the buffer (it is zero-filled).
        let message = unsafe { CStr::from_ptr(error.as_ptr()) }
            .to_string_lossy()
            .trim()
            .to_owned();
        match NonNull::new(raw) {
            Some(raw) => Ok(Model {
                raw,
                // A non-empty message on success is a compiler warning.
                load_warnings: if message.is_empty() {
                    Vec::new()
                } else {
                    vec![message]
                },
            }),
            None => Err(MjError::Load {
                source_name,
                message: if message.is_empty() {
                    "unknown error".to_owned()
                } else {
                    message
                },
            }),
        }
    }

    /// A separate copy of this model (`mj_copyModel`), e.g. to change visual settings for one
    /// renderer without touching the model that simulations share.
    pub(crate) fn try_clone(&self) -> Result<Model, MjError> {
        // SAFETY: the source is a valid model; with a NULL destination MuJoCo allocates a new
        // model (raising mju_error, caught, if it cannot).
        let raw = guarded(|| unsafe { sys::mj_copyModel(std::ptr::null_mut(), self.as_ptr()) })?;
        let raw = NonNull::new(raw).ok_or_else(|| MjError::Engine {
            message: "mj_copyModel returned no model (out of memory?)".to_owned(),
        })?;
        Ok(Model {
            raw,
            load_warnings: self.load_warnings.clone(),
        })
    }
}

/// An owned, heap-allocated MuJoCo virtual file system. `mjVFS` is 2 MB, too big for a
/// thread's stack, so it is allocated zeroed on the heap.
struct Vfs {
    raw: Box<sys::mjVFS>,
}

impl Vfs {
    fn with_file(name: &str, contents: &[u8]) -> Result<Vfs, MjError> {
        // SAFETY: mjVFS is plain C data (counts, names, pointers) for which all-zero is the
        // empty state; mj_defaultVFS below sets it up properly anyway.
        let mut raw: Box<sys::mjVFS> = unsafe { Box::new_zeroed().assume_init() };
        // SAFETY: `raw` points at writable memory of the right size.
        unsafe { sys::mj_defaultVFS(raw.as_mut()) };
        let mut vfs = Vfs { raw };
        let c_name = CString::new(name).expect("VFS names are constants without NUL");
        let size = c_int::try_from(contents.len()).map_err(|_| {
            MjError::InvalidInput(format!("XML text of {} bytes is too large", contents.len()))
        })?;
        // MuJoCo raises mju_error (not a status) for a size of 0, which must not unwind past
        // `guarded`: the caller refuses empty text first, this catches what else it raises.
        let raw_vfs = vfs.raw.as_mut();
        // SAFETY: the VFS is initialised; MuJoCo allocates `size` bytes for the file.
        let status =
            guarded(|| unsafe { sys::mj_makeEmptyFileVFS(raw_vfs, c_name.as_ptr(), size) })?;
        if status != 0 {
            return Err(MjError::InvalidInput(format!(
                "cannot create the in-memory file (MuJoCo status {status})"
            )));
        }
        // SAFETY: the file was just created, so the look-up finds it.
        let index = unsafe { sys::mj_findFileVFS(vfs.raw.as_ref(), c_name.as_ptr()) };
        let index = usize::try_from(index)
            .map_err(|_| MjError::InvalidInput("in-memory file vanished".to_owned()))?;
        let dest = vfs.raw.filedata[index] as *mut u8;
        // SAFETY: MuJoCo allocated `filesize[index] == contents.len()` bytes at `dest`, which
        // cannot overlap our slice.
        unsafe { std::ptr::copy_nonoverlapping(contents.as_ptr(), dest, contents.len()) };
        Ok(vfs)
    }

    fn as_ptr(&self) -> *const sys::mjVFS {
        self.raw.as_ref()
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the file buffers MuJoCo allocated; the model does not reference them.
        unsafe { sys::mj_deleteVFS(self.raw.as_mut()) };
    }
}
