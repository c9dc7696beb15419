//! Generates the Rust bindings to Debian's MuJoCo 2.2.2 (`libmujoco-dev`) with bindgen and
//! links `libmujoco`. The bindings land in `$OUT_DIR/mujoco_bindings.rs` and are included by
//! `src/mujoco/sys.rs`, the only place they are visible from.

use std::env;
use std::path::{Path, PathBuf};

/// Debian packages that provide everything this build needs (the headers, libclang for
/// bindgen, and the shared library itself).
const DEBIAN_PACKAGES: &str = "libmujoco-dev libclang-dev clang";

/// Where Debian's `libmujoco-dev` puts the headers. Overridable for other layouts.
const DEFAULT_INCLUDE_DIR: &str = "/usr/include";

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    git_revision();
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");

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
        // (`FP_NAN defined multiple times`). Render and UI types are not used here.
        .allowlist_function("mj_.*|mju_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .blocklist_type("mj[rv][A-Z].*|mjui.*|mjUI.*")
        // The error and warning hooks are declared by hand in `sys.rs` with the "C-unwind" ABI,
        // because our error handler unwinds out of MuJoCo (see src/mujoco/error.rs).
        .blocklist_item("mju_user_error|mju_user_warning")
        // mjModel, mjData and mjVFS own heap memory or are huge (mjVFS is 2 MB): never copy them.
        .no_copy("mjModel_|mjData_|mjVFS_")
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
}

/// Exposes the git revision being built as `SIMPLE_GIT_REVISION` (for the manifests), with
/// "-dirty" if the work tree has changes; "unknown" outside a git checkout.
fn git_revision() {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
    };
    let rev = run(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".to_owned());
    // --no-optional-locks: a plain `git status` rewrites .git/index when it refreshes stale
    // stat data (always, once, after a fresh clone), and the rerun-if-changed below would
    // then rebuild the crate at the next cargo command for nothing.
    let dirty = run(&[
        "--no-optional-locks",
        "status",
        "--porcelain",
        "--untracked-files=no",
    ])
    .is_some_and(|s| !s.is_empty());
    let rev = if dirty { format!("{rev}-dirty") } else { rev };
    println!("cargo:rustc-env=SIMPLE_GIT_REVISION={rev}");
    for path in [".git/HEAD", ".git/index"] {
        if Path::new(path).exists() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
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
