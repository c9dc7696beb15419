//! The Python package (`python/`): builds it with maturin into a virtual environment of the
//! system Python 3.11 (Debian's `/usr/bin/python3`), cached under `~/.cache`, and runs its
//! pytest suite (`python/tests/`: Gymnasium's checker, determinism, bad actions, SIMPLe through
//! the environment against the `simple execute` binary built for this test run). Then, where
//! a LeRobot environment exists (`SIMPLE_LEROBOT_VENV`, or the cached one of
//! `scripts/lerobot-roundtrip`), the lerobot plugin's tests in it.
//!
//! The packages come from PyPI (maturin, numpy, gymnasium, pandas, pytest). Without PyPI this
//! test says loudly that it skipped.

mod common;

use common::text;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// What the Python tests need, besides the package itself.
const REQUIREMENTS: &[&str] = &[
    "maturin>=1.8,<2",
    "pytest>=7",
    "numpy>=1.24",
    "gymnasium>=1.0",
    "pandas>=2",
    "matplotlib>=3.6",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn cache_dir() -> PathBuf {
    let home = std::env::var_os("HOME").map_or_else(std::env::temp_dir, PathBuf::from);
    home.join(".cache")
}

/// Debian's Python 3.11 if there, else the first python3 on PATH.
fn system_python() -> PathBuf {
    let debian = Path::new("/usr/bin/python3");
    if debian.exists() {
        debian.to_owned()
    } else {
        PathBuf::from("python3")
    }
}

fn run(cmd: &mut Command) -> Output {
    let shown = format!("{cmd:?}");
    match cmd.output() {
        Ok(o) => o,
        Err(e) => panic!("could not run {shown}: {e}"),
    }
}

/// Says so on the process's own stderr, which the test harness does not capture.
fn skipped(why: &str) {
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "\n************************************************************************\n\
         SKIPPED: tests/python.rs could not install the Python test packages from PyPI.\n\
         {why}\n\
         ************************************************************************\n"
    );
}

/// Whether pip's failure is a missing network, not a wrong requirement.
fn offline(o: &Output) -> bool {
    let t = text(o);
    [
        "Network is unreachable",
        "Temporary failure in name resolution",
        "Failed to establish a new connection",
        "No matching distribution found",
        "ConnectTimeoutError",
        "ReadTimeoutError",
    ]
    .iter()
    .any(|m| t.contains(m))
}

/// `python -m <args…>`.
fn module(python: &Path, args: &[&str]) -> Command {
    let mut c = Command::new(python);
    c.arg("-m").args(args);
    c
}

/// `pip install`, quietly, in the environment of `python`.
fn pip(python: &Path) -> Command {
    module(
        python,
        &["pip", "install", "--quiet", "--disable-pip-version-check"],
    )
}

/// `pip install`s `requirements` from PyPI into the environment of `python`; None (and a
/// loud SKIPPED) when PyPI is unreachable.
fn pip_from_pypi(python: &Path, requirements: &[&str]) -> Option<()> {
    let pip = run(pip(python).args(requirements));
    if !pip.status.success() {
        if offline(&pip) {
            skipped(&format!(
                "pip said: {}",
                text(&pip).lines().last().unwrap_or("")
            ));
            return None;
        }
        panic!("pip install failed: {}", text(&pip));
    }
    Some(())
}

/// The cached environment with the requirements installed (None: PyPI unreachable).
fn venv() -> Option<PathBuf> {
    let python = system_python();
    let version = run(
        Command::new(&python).args(["-c", "import sys; print('%d.%d' % sys.version_info[:2])"])
    );
    assert!(version.status.success(), "{}", text(&version));
    let version = String::from_utf8_lossy(&version.stdout).trim().to_owned();
    let dir = std::env::var_os("SIMPLE_PYTHON_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            cache_dir()
                .join("simple-bimanual")
                .join(format!("python-py{version}"))
        });
    let bin = dir.join("bin").join("python");
    if !bin.exists() {
        let made = run(Command::new(&python).arg("-m").arg("venv").arg(&dir));
        assert!(
            made.status.success(),
            "python3 -m venv failed (Debian needs python3-venv, which scripts/setup installs): {}",
            text(&made)
        );
    }
    pip_from_pypi(&bin, REQUIREMENTS)?;
    Some(bin)
}

/// PATH with the environment's bin/ first.
fn with_bin(python: &Path) -> std::ffi::OsString {
    let bin = python.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut paths = vec![bin];
    paths.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    std::env::join_paths(paths).unwrap_or_default()
}

/// The package's wheel (`python/`; pip → maturin → cargo, into this workspace's target
/// directory, so the library is compiled once per profile), built once for both environments:
/// pyo3's `abi3-py310` makes it one wheel for every Python from 3.10, where a build per
/// environment compiled the crate again for the second interpreter.
fn wheel(python: &Path) -> &'static Path {
    static WHEEL: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    WHEEL.get_or_init(|| {
        let started = std::time::Instant::now();
        let dir = root().join("target").join("python-wheel");
        let _ = std::fs::remove_dir_all(&dir);
        let o = run(Command::new(python)
            .args([
                "-m",
                "pip",
                "wheel",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .args(["--no-build-isolation", "--no-deps", "--wheel-dir"])
            .arg(&dir)
            .arg(root().join("python"))
            // pip runs the environment's maturin (no build isolation: the cached one).
            .env("PATH", with_bin(python))
            .env("CARGO_TARGET_DIR", root().join("target")));
        assert!(
            o.status.success(),
            "building the wheel failed: {}",
            text(&o)
        );
        let wheels: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "whl"))
            .collect();
        assert_eq!(
            wheels.len(),
            1,
            "one wheel expected in {}: {wheels:?}",
            dir.display()
        );
        let name = wheels[0]
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(
            name.contains("-abi3-"),
            "{name}: not an abi3 wheel, so not one for every Python"
        );
        eprintln!(
            "python: built {name} in {:.0} s",
            started.elapsed().as_secs_f64()
        );
        wheels[0].clone()
    })
}

/// Installs the package's wheel and the checkout's pure-Python packages `dirs` (under
/// `python/`) into the environment of `python`.
fn install(python: &Path, dirs: &[&str]) {
    let wheel = wheel(python);
    let started = std::time::Instant::now();
    let o = run(pip(python)
        .args(["--no-build-isolation", "--no-deps", "--force-reinstall"])
        .arg(wheel)
        .args(dirs.iter().map(|d| root().join("python").join(d)))
        .env("PATH", with_bin(python)));
    assert!(
        o.status.success(),
        "pip install of the wheel and {dirs:?} failed: {}",
        text(&o)
    );
    eprintln!(
        "python: installed the wheel and {dirs:?} in {:.0} s",
        started.elapsed().as_secs_f64()
    );
}

/// pytest in the environment of `python`, quiet, with the skipped tests' reasons and the five
/// slowest tests' times.
fn pytest(python: &Path) -> Command {
    module(
        python,
        &[
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-rs",
            "--durations=5",
        ],
    )
}

#[test]
fn the_python_package_passes_its_tests() {
    let Some(python) = venv() else { return };
    install(&python, &[]);
    let versions = run(Command::new(&python).args([
        "-c",
        "import sys, numpy, gymnasium, simple_bimanual as s; \
         print(sys.version.split()[0], 'numpy', numpy.__version__, 'gymnasium', gymnasium.__version__, 'mujoco', s.mujoco_version())",
    ]));
    assert!(versions.status.success(), "{}", text(&versions));
    eprintln!(
        "python: {}",
        String::from_utf8_lossy(&versions.stdout).trim()
    );
    let o = run(pytest(&python)
        .arg(root().join("python").join("tests"))
        .env("SIMPLE_BIN", env!("CARGO_BIN_EXE_simple"))
        .current_dir(root()));
    eprintln!("{}", text(&o));
    assert!(o.status.success(), "the Python tests failed (output above)");
}

/// The cached lerobot environment, if one exists: `SIMPLE_LEROBOT_VENV`, else the one
/// `scripts/lerobot-roundtrip` makes (lerobot 0.6.1 on Python 3.12, else 0.4.4 on 3.11). This
/// test never installs lerobot itself (about 3 GB).
fn lerobot_venv() -> Option<PathBuf> {
    let candidates: Vec<PathBuf> = match std::env::var_os("SIMPLE_LEROBOT_VENV") {
        Some(v) => vec![PathBuf::from(v)],
        None => ["lerobot-0.6.1-py3.12", "lerobot-0.4.4-py3.11"]
            .iter()
            .map(|n| cache_dir().join("simple-bimanual").join(n))
            .collect(),
    };
    candidates
        .into_iter()
        .map(|d| d.join("bin").join("python"))
        .find(|p| {
            p.exists()
                && Command::new(p)
                    .args(["-c", "import lerobot"])
                    .output()
                    .is_ok_and(|o| o.status.success())
        })
}

#[test]
fn the_lerobot_plugin_works_in_lerobot() {
    use std::io::Write;
    let Some(python) = lerobot_venv() else {
        let _ = writeln!(
            std::io::stderr(),
            "\n************************************************************************\n\
             SKIPPED: tests/python.rs found no lerobot venv for the plugin's tests\n\
             (SIMPLE_LEROBOT_VENV, or ~/.cache/simple-bimanual/lerobot-*; \
             scripts/lerobot-roundtrip makes one).\n\
             ************************************************************************\n"
        );
        return;
    };
    // Into the shared venv: maturin and pytest (small), then the wheel and the plugins.
    if pip_from_pypi(&python, &["maturin>=1.8,<2", "pytest>=7"]).is_none() {
        return;
    }
    install(
        &python,
        &[
            "lerobot_env_simple_bimanual",
            "lerobot_policy_simple_bimanual",
        ],
    );
    let o = run(pytest(&python)
        .arg(root().join("python").join("tests").join("test_lerobot.py"))
        // Again here, where pyarrow is: its dataset checks skip in the plain venv.
        .arg(
            root()
                .join("python")
                .join("tests")
                .join("test_benchmark.py"),
        )
        .env("HF_HUB_OFFLINE", "1")
        .env("SIMPLE_BIN", env!("CARGO_BIN_EXE_simple"))
        .env("OMP_NUM_THREADS", "1")
        .current_dir(root()));
    eprintln!("{}", text(&o));
    assert!(
        o.status.success(),
        "the lerobot plugin's tests failed (output above)"
    );
}
