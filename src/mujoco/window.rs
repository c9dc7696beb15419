//! [`Window`]: an on-screen window with an OpenGL context, from GLFW 3.3 (Debian's `libglfw3`,
//! X11 and GLX), that MuJoCo's renderer draws into like into the headless context: it
//! implements [`GlContext`]. Input arrives as GLFW's events ([`WindowEvent`]), timestamped by
//! GLFW when its callback ran, so that a double click is recognised even when both clicks
//! arrive within one slow frame.
//!
//! The context is made without version hints, so GLX gives Mesa's highest *compatibility*
//! profile, which MuJoCo 2.2.2 needs (display lists, fixed-function fog). GLFW must be used
//! from the main thread (GLFW 3.3 documentation, "Thread safety"); `Window` is not `Send`.
//! Every method takes `&self` (the GLFW handles sit in `RefCell`s) because the renderer keeps
//! a shared borrow of its context while the program polls events and swaps buffers.

use std::cell::{Cell, RefCell};
use std::ffi::{c_void, CStr};
use std::marker::PhantomData;

use glfw::Context as _;

pub use glfw::{Action, Key, Modifiers, MouseButton, WindowEvent};

use super::render::{GlContext, RenderError};

/// The Debian packages a window needs: GLFW, and an X server to show it (Xvfb without a
/// screen).
const WINDOW_PACKAGES: &str = "libglfw3 (and xvfb to run without a screen)";

thread_local! {
    /// The last message of GLFW's error callback on this thread (GLFW reports errors only
    /// through the callback).
    static LAST_ERROR: RefCell<Option<String>> = const { RefCell::new(None) };
}

fn take_glfw_error() -> Option<String> {
    LAST_ERROR.with(|e| e.borrow_mut().take())
}

/// A window with an OpenGL context, current on the thread that opened it.
pub struct Window {
    // Declared (so dropped) before `glfw`: the window is destroyed while GLFW is initialised
    // (it also holds a handle of its own, so GLFW terminates only after it).
    window: RefCell<glfw::PWindow>,
    glfw: RefCell<glfw::Glfw>,
    events: glfw::GlfwReceiver<(f64, WindowEvent)>,
    /// Raw handle, to make the context current without borrowing the window mutably.
    handle: *mut glfw::ffi::GLFWwindow,
    closing: Cell<bool>,
    _not_send: PhantomData<*const ()>,
}

impl std::fmt::Debug for Window {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Window")
            .field("size", &self.window_size())
            .finish_non_exhaustive()
    }
}

impl Window {
    /// Opens a `width × height` window titled `title` at the top-left of the screen, with
    /// `samples` multisamples (0: none, the fastest on a software renderer), vertical sync off,
    /// every input event polled, and its context current. Fails with a typed error when there
    /// is no display (DISPLAY unset, no X server) or GLFW cannot make the context.
    pub fn open(title: &str, width: u32, height: u32, samples: u32) -> Result<Window, RenderError> {
        let fail = |what: &str| RenderError::Window {
            reason: match take_glfw_error() {
                Some(m) => format!("{what}: {m}"),
                None => what.to_owned(),
            },
        };
        if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
            return Err(RenderError::Window {
                reason: format!(
                    "DISPLAY is not set: a window needs an X server (run under `xvfb-run`, or \
                     start Xvfb and export DISPLAY); install Debian's {WINDOW_PACKAGES}"
                ),
            });
        }
        let mut glfw = glfw::init(|_, message: String| {
            LAST_ERROR.with(|e| *e.borrow_mut() = Some(message));
        })
        .map_err(|_| fail("GLFW could not be initialised"))?;
        glfw.window_hint(glfw::WindowHint::Samples(Some(samples)));
        glfw.window_hint(glfw::WindowHint::Resizable(true));
        let (mut window, events) = glfw
            .create_window(width, height, title, glfw::WindowMode::Windowed)
            .ok_or_else(|| fail("GLFW could not open a window with an OpenGL context"))?;
        // Without a window manager (Xvfb) the position is honoured, so screen pixels are
        // window pixels: what the window tests click.
        window.set_pos(0, 0);
        window.make_current();
        glfw.set_swap_interval(glfw::SwapInterval::None);
        window.set_all_polling(true);
        let handle = window.window_ptr();
        Ok(Window {
            window: RefCell::new(window),
            glfw: RefCell::new(glfw),
            events,
            handle,
            closing: Cell::new(false),
            _not_send: PhantomData,
        })
    }

    /// Processes pending input and returns the events since the last call, each with GLFW's
    /// time stamp (s, [`Window::time`]).
    pub fn events(&self) -> Vec<(f64, WindowEvent)> {
        self.glfw.borrow_mut().poll_events();
        glfw::flush_messages(&self.events).collect()
    }

    /// Shows what was drawn (swaps the front and back buffers).
    pub fn swap_buffers(&self) {
        self.window.borrow_mut().swap_buffers();
    }

    /// Whether the window was asked to close (its close button, or [`Window::close`]).
    pub fn should_close(&self) -> bool {
        self.closing.get() || self.window.borrow().should_close()
    }

    /// Asks the window to close; [`Window::should_close`] then says so.
    pub fn close(&self) {
        self.closing.set(true);
        self.window.borrow_mut().set_should_close(true);
    }

    /// Size of the drawable area, pixels (the OpenGL viewport).
    pub fn framebuffer_size(&self) -> (u32, u32) {
        let (w, h) = self.window.borrow().get_framebuffer_size();
        (w.max(0) as u32, h.max(0) as u32)
    }

    /// Size of the window in screen coordinates (the unit of cursor positions).
    pub fn window_size(&self) -> (u32, u32) {
        let (w, h) = self.window.borrow().get_size();
        (w.max(0) as u32, h.max(0) as u32)
    }

    /// The cursor position in screen coordinates from the top-left of the window.
    pub fn cursor_pos(&self) -> (f64, f64) {
        self.window.borrow().get_cursor_pos()
    }

    /// Whether `key` is held down.
    pub fn key_down(&self, key: Key) -> bool {
        self.window.borrow().get_key(key) != Action::Release
    }

    /// GLFW's clock, s since it was initialised: the clock of the events' time stamps.
    pub fn time(&self) -> f64 {
        self.glfw.borrow().get_time()
    }

    /// Sets the window's title.
    pub fn set_title(&self, title: &str) {
        self.window.borrow_mut().set_title(title);
    }

    /// GLFW's version string, e.g. "3.3.8 X11 GLX EGL OSMesa clock_gettime evdev shared".
    pub fn glfw_version() -> String {
        glfw::get_version_string()
    }
}

// SAFETY: `make_current` makes the window's context current on the calling thread
// (glfwMakeContextCurrent), and the context is Mesa's highest compatibility profile (no version
// hints were given, so GLX makes a legacy context, which Mesa gives as its compatibility
// profile, 4.5 on llvmpipe), which has OpenGL ≥ 1.5 with ARB_framebuffer_object. The context
// lives as long as the window, i.e. as long as `self`. `get_proc_address` returns
// glfwGetProcAddress's pointers, which are the named OpenGL functions of the current context
// (it is made current first), or NULL.
unsafe impl GlContext for Window {
    fn make_current(&self) -> Result<(), RenderError> {
        // SAFETY: `handle` is this window's, valid until the window is dropped with `self`;
        // the window is used only on the thread that made it (`Window` is not `Send`).
        unsafe {
            if glfw::ffi::glfwGetCurrentContext() != self.handle {
                glfw::ffi::glfwMakeContextCurrent(self.handle);
            }
        }
        // SAFETY: as above.
        if unsafe { glfw::ffi::glfwGetCurrentContext() } == self.handle {
            Ok(())
        } else {
            Err(RenderError::Window {
                reason: take_glfw_error()
                    .unwrap_or_else(|| "the window's context cannot be made current".to_owned()),
            })
        }
    }

    fn get_proc_address(&self, name: &CStr) -> *const c_void {
        if self.make_current().is_err() {
            return std::ptr::null();
        }
        // SAFETY: the context is current (just checked); the name is NUL-terminated, and GLFW
        // returns NULL for functions it does not know.
        unsafe { glfw::ffi::glfwGetProcAddress(name.as_ptr()) }
    }

    fn has_window(&self) -> bool {
        true
    }
}
