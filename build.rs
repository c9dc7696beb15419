//! Generates the Rust bindings to Debian's MuJoCo 2.2.2 (`libmujoco-dev`) and to the few EGL
//! functions the headless renderer needs (`libegl-dev`) with bindgen, and links `libmujoco` and
//! `libEGL`. The bindings land in `$OUT_DIR/mujoco_bindings.rs` and `$OUT_DIR/egl_bindings.rs`,
//! included by `src/mujoco/sys.rs` and `src/mujoco/egl.rs`, the only places they are visible from.

use std::env;
use std::path::{Path, PathBuf};

/// Debian packages that provide everything this build needs (the headers, libclang for
/// bindgen, and the shared library itself).
const DEBIAN_PACKAGES: &str = "libmujoco-dev libclang-dev clang";

/// Debian packages with the EGL header and library (glvnd's libEGL, which dispatches to Mesa).
const EGL_PACKAGES: &str = "libegl-dev libegl1 libegl-mesa0 libgl1-mesa-dri";

/// Sets `cfg(built_as_root)` when the build runs as root, so that a test that needs root (the
/// full-disk test mounts a tmpfs) is `#[ignore]`d with its reason elsewhere, and the test
/// summary counts it as ignored rather than passed.
fn built_as_root() {
    println!("cargo:rustc-check-cfg=cfg(built_as_root)");
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let root = status
        .lines()
        .find_map(|l| l.strip_prefix("Uid:"))
        .and_then(|ids| ids.split_whitespace().nth(1))
        == Some("0");
    if root {
        println!("cargo:rustc-cfg=built_as_root");
    }
}

/// Where Debian's `libmujoco-dev` puts the headers. Overridable for other layouts.
const DEFAULT_INCLUDE_DIR: &str = "/usr/include";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    built_as_root();

    let include_dir =
        env::var("MUJOCO_INCLUDE_DIR").unwrap_or_else(|_| DEFAULT_INCLUDE_DIR.to_owned());
    let header = Path::new(&include_dir).join("mujoco").join("mujoco.h");
    if !header.is_file() {
        fail(&format!(
            "the MuJoCo header {} was not found.\n\
             Install Debian's MuJoCo 2.2.2 with:\n    sudo apt-get install -y {DEBIAN_PACKAGES}\n\
             (or run ./scripts/setup, which does this), or point MUJOCO_INCLUDE_DIR at a folder \
             holding mujoco/mujoco.h.",
            header.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", header.display());

    // bindgen needs libclang at build time; without it, it panics with a message that does not
    // say which package to install, so probe for it first.
    if let Err(e) = std::panic::catch_unwind(clang_sys_probe) {
        let _ = e;
        fail(&format!(
            "libclang was not found, and bindgen needs it to read the MuJoCo headers.\n\
             Install it with:\n    sudo apt-get install -y {DEBIAN_PACKAGES}"
        ));
    }

    let bindings = bindgen::Builder::default()
        .header_contents("wrapper.h", "#include <mujoco/mujoco.h>\n")
        .clang_arg(format!("-I{include_dir}"))
        // Without an allowlist bindgen also emits libc's math macros, which collide
        // (`FP_NAN defined multiple times`). The abstract visualizer (mjv_) and the OpenGL
        // renderer (mjr_) are bound for src/mujoco/render.rs; the UI toolkit (mjui_) is not used.
        .allowlist_function("mj_.*|mju_.*|mjv_.*|mjr_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .blocklist_type("mjui.*|mjUI.*")
        // The error and warning hooks are declared by hand in `sys.rs` with the "C-unwind" ABI,
        // because our error handler unwinds out of MuJoCo (see src/mujoco/error.rs).
        .blocklist_item("mju_user_error|mju_user_warning")
        // mjModel, mjData, mjvScene and mjrContext own heap memory (or GPU objects), and mjVFS
        // is huge (2 MB): never copy them.
        .no_copy("mjModel_|mjData_|mjVFS_|mjvScene_|mjrContext_")
        .layout_tests(true)
        .derive_default(true)
        .derive_debug(true)
        // Every MuJoCo entry point may call mju_error, which with our handler unwinds; the
        // functions must therefore be declared "C-unwind" or the unwind would abort.
        .override_abi(bindgen::Abi::CUnwind, "mj.*")
        .prepend_enum_name(false)
        .generate_comments(false)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen failed on {}: {e}\nIs {DEBIAN_PACKAGES} installed and complete?",
                header.display()
            ))
        });

    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("mujoco_bindings.rs"))
        .unwrap_or_else(|e| fail(&format!("cannot write the bindings: {e}")));

    // Debian ships no pkg-config file for MuJoCo and its CMake config is broken (it points at a
    // missing qhull folder), so link the system library by name.
    println!("cargo:rustc-link-lib=dylib=mujoco");

    egl_bindings(&out);
}

/// Binds the EGL 1.5 entry points that create a headless (surfaceless) OpenGL context, and links
/// libEGL. MuJoCo's GL loader looks for `eglGetProcAddress` in the process first, so linking
/// libEGL is also what lets `mjr_makeContext` find OpenGL without a window system.
fn egl_bindings(out: &Path) {
    println!("cargo:rerun-if-env-changed=EGL_INCLUDE_DIR");
    let include_dir =
        env::var("EGL_INCLUDE_DIR").unwrap_or_else(|_| DEFAULT_INCLUDE_DIR.to_owned());
    let header = Path::new(&include_dir).join("EGL").join("egl.h");
    if !header.is_file() {
        fail(&format!(
            "the EGL header {} was not found (the headless renderer needs it).\n\
             Install it with:\n    sudo apt-get install -y {EGL_PACKAGES}\n\
             (or run ./scripts/setup), or point EGL_INCLUDE_DIR at a folder holding EGL/egl.h.",
            header.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", header.display());
    let bindings = bindgen::Builder::default()
        .header_contents(
            "egl_wrapper.h",
            "#include <EGL/egl.h>\n#include <EGL/eglext.h>\n",
        )
        .clang_arg(format!("-I{include_dir}"))
        // Only the functions src/mujoco/egl.rs calls. bindgen keeps the integer constants; the
        // pointer-valued ones (EGL_NO_CONTEXT, ...) are casts it skips, written by hand there.
        .allowlist_function(
            "eglGetPlatformDisplay|eglInitialize|eglQueryString|eglChooseConfig|eglBindAPI|\
             eglCreateContext|eglDestroyContext|eglMakeCurrent|eglGetCurrentContext|eglGetError|\
             eglGetProcAddress|eglReleaseThread",
        )
        .allowlist_var("EGL_.*")
        .layout_tests(true)
        .generate_comments(false)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen failed on {}: {e}\nIs {EGL_PACKAGES} installed and complete?",
                header.display()
            ))
        });
    bindings
        .write_to_file(out.join("egl_bindings.rs"))
        .unwrap_or_else(|e| fail(&format!("cannot write the EGL bindings: {e}")));
    // glvnd's libEGL.so (from libegl-dev; libegl1 at run time), which dispatches to Mesa.
    println!("cargo:rustc-link-lib=dylib=EGL");
}

/// Asks bindgen's clang loader whether libclang can be found; panics if not.
fn clang_sys_probe() {
    let _ = bindgen::clang_version();
}

/// Stops the build with a readable message (cargo shows build-script stderr on failure).
fn fail(message: &str) -> ! {
    eprintln!("\nerror: {message}\n");
    std::process::exit(1);
}
