//! `simple_bimanual._core`: the Python binding of the simple-bimanual library. Every function
//! here converts arguments (numpy arrays, strings), calls the library with the GIL released
//! where it simulates, and converts the result back; nothing is computed here that the library
//! does not compute for the command line. Bad input raises `ValueError` with the library's
//! message and its causes; a MuJoCo failure raises `SimulationError`.

#![deny(unsafe_code)]

mod env;
mod policy;

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock, Weak};

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use simple_bimanual::io::layered::Layers;
use simple_bimanual::mujoco::Model;

create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "MuJoCo failed or the simulation went unstable; the episode must be reset."
);

/// An error's message followed by each of its causes not already in it (": " between them).
pub(crate) fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let m = s.to_string();
        if !text.contains(&m) {
            text.push_str(": ");
            text.push_str(&m);
        }
        source = s.source();
    }
    text
}

/// A `ValueError` carrying the error chain.
pub(crate) fn bad(e: impl std::error::Error + 'static) -> PyErr {
    PyValueError::new_err(chain(&e))
}

/// A `SimulationError` carrying the error chain.
pub(crate) fn sim(e: impl std::error::Error + 'static) -> PyErr {
    SimulationError::new_err(chain(&e))
}

/// The configuration layers: files (TOML, or a run's manifest.json), then `key=value` sets.
pub(crate) fn layers(files: &[PathBuf], sets: &[String]) -> PyResult<Layers> {
    let mut l = Layers::new();
    for f in files {
        l.file(f).map_err(bad)?;
    }
    for s in sets {
        l.set(s).map_err(bad)?;
    }
    Ok(l)
}

/// The compiled scene of an MJCF text: compiled once and shared while something uses it (an
/// environment, an episode, a renderer); the cache keeps only weak handles, so a scene no
/// environment uses any more is freed with its last user.
pub(crate) fn compiled(xml: &str) -> PyResult<Arc<Model>> {
    let mut map = MODELS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    map.retain(|_, m| m.strong_count() > 0);
    if let Some(m) = map.get(xml).and_then(Weak::upgrade) {
        return Ok(m);
    }
    let model = Arc::new(Model::from_xml_str(xml).map_err(bad)?);
    map.insert(xml.to_owned(), Arc::downgrade(&model));
    Ok(model)
}

static MODELS: OnceLock<Mutex<HashMap<String, Weak<Model>>>> = OnceLock::new();

/// How many compiled scenes are alive in this process (the environments', their episodes'
/// and renderers'): what `compiled` keeps no longer than they do.
#[pyfunction]
fn live_models() -> usize {
    MODELS.get().map_or(0, |m| {
        m.lock()
            .unwrap_or_else(|e| e.into_inner())
            .values()
            .filter(|w| w.strong_count() > 0)
            .count()
    })
}

/// The resolved configuration as TOML: of an environment (`kind="env"`, `name` a task such as
/// "crate_sync" or "CrateSync-v0") or of a study (`kind="study"`, as `simple run NAME
/// --print-config`), with `files` and `sets` ("key.path=VALUE") applied.
#[pyfunction]
#[pyo3(signature = (kind, name, files=vec![], sets=vec![], quick=false))]
fn config_toml(
    kind: &str,
    name: &str,
    files: Vec<PathBuf>,
    sets: Vec<String>,
    quick: bool,
) -> PyResult<String> {
    let l = layers(&files, &sets)?;
    match kind {
        "env" => {
            let task = env::task(name)?;
            simple_bimanual::experiment::env::config_toml(task, &l).map_err(bad)
        }
        "session" => {
            let c: simple_bimanual::experiment::env::SessionConfig =
                l.resolve(&Default::default()).map_err(bad)?;
            Ok(simple_bimanual::io::layered::to_toml(&c))
        }
        "study" => {
            let study = simple_bimanual::app::run_cmd::find_study(name)
                .map_err(|e| PyValueError::new_err(e.error.to_string()))?;
            study.config_toml(&plan(quick), &l).map_err(bad)
        }
        _ => Err(PyValueError::new_err(format!(
            "kind must be \"env\", \"session\" or \"study\", not {kind:?}"
        ))),
    }
}

fn plan(quick: bool) -> simple_bimanual::experiment::Plan {
    simple_bimanual::experiment::Plan {
        quick,
        seed: 0,
        log_rate_hz: 50.0,
    }
}

/// Runs the study `name` into the folder `out` as `simple run NAME --out OUT` does (files,
/// then sets; `quick` for the reduced sizes), with `jobs` worker threads, the GIL released.
/// Returns the summary text the command prints.
#[pyfunction]
#[pyo3(signature = (name, out, files=vec![], sets=vec![], quick=false, jobs=1))]
fn run_study(
    py: Python<'_>,
    name: &str,
    out: PathBuf,
    files: Vec<PathBuf>,
    sets: Vec<String>,
    quick: bool,
    jobs: usize,
) -> PyResult<String> {
    use simple_bimanual::app::run_cmd;
    let study =
        run_cmd::find_study(name).map_err(|e| PyValueError::new_err(e.error.to_string()))?;
    let l = layers(&files, &sets)?;
    if jobs == 0 {
        return Err(PyValueError::new_err("jobs must be at least 1"));
    }
    let inputs = run_cmd::RunInputs {
        study,
        plan: plan(quick),
        layers: l,
        out,
        jobs,
        print_config: false,
    };
    py.detach(|| run_cmd::run(inputs)).map_err(cli)
}

/// A command-line error as Python sees it: bad input is a `ValueError`, the rest a
/// `RuntimeError`.
pub(crate) fn cli(e: simple_bimanual::app::CliError) -> PyErr {
    let text = chain(e.error.as_ref());
    if e.code == 2 {
        PyValueError::new_err(text)
    } else {
        PyRuntimeError::new_err(text)
    }
}

/// The MuJoCo version the library runs (222 for Debian's 2.2.2).
#[pyfunction]
fn mujoco_version() -> i32 {
    simple_bimanual::mujoco::library_version()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_function(wrap_pyfunction!(config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run_study, m)?)?;
    m.add_function(wrap_pyfunction!(mujoco_version, m)?)?;
    m.add_function(wrap_pyfunction!(live_models, m)?)?;
    m.add_function(wrap_pyfunction!(policy::execute, m)?)?;
    m.add_class::<env::TaskEnv>()?;
    m.add_class::<policy::Demo>()?;
    m.add_class::<policy::SimplePolicy>()?;
    m.add("ACTION_LEN", simple_bimanual::experiment::env::ACTION_LEN)?;
    Ok(())
}
