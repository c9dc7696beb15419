//! `TaskEnv`: one dual-arm task ([`simple_bimanual::experiment::env`]) stepped from Python,
//! the core of the Gymnasium environments; and its images from the headless EGL renderer.

use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use simple_bimanual::execution::StepError;
use simple_bimanual::experiment::env::{Episode, StepInfo, Task, TaskSpec, ACTION_LEN};
use simple_bimanual::mujoco::render::{EglContext, Quality, Renderer};
use simple_bimanual::mujoco::{BorrowsModel, Model, WithModel};

use super::{bad, compiled, layers, sim};

/// The task of a name ("crate_sync", "CrateSync-v0", "SimpleBimanual/CrateSync-v0").
pub(crate) fn task(name: &str) -> PyResult<Task> {
    Task::from_name(name).ok_or_else(|| {
        let known: Vec<String> = Task::ALL
            .iter()
            .map(|t| format!("{} ({})", t.gym_name(), t.name()))
            .collect();
        PyValueError::new_err(format!(
            "unknown task {name:?}: expected one of {}",
            known.join(", ")
        ))
    })
}

/// An episode, borrowing its scene.
struct EpisodeOf;
impl BorrowsModel for EpisodeOf {
    type Of<'m> = Episode<'m>;
}

struct Inner {
    spec: TaskSpec,
    model: Arc<Model>,
    episode: Option<WithModel<EpisodeOf>>,
}

/// One task's simulation, stepped one policy step (1/30 s) at a time.
#[pyclass(module = "simple_bimanual._core")]
pub struct TaskEnv {
    inner: Mutex<Inner>,
}

fn step_err(e: StepError) -> PyErr {
    match e {
        StepError::Action(a) => bad(a),
        StepError::Engine(m) => sim(m),
    }
}

fn info_dict<'py>(py: Python<'py>, i: &StepInfo, sim_time: f64) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t_s", i.t_s)?;
    d.set_item("sim_time_s", sim_time)?;
    d.set_item("steps", i.steps)?;
    d.set_item("truncated", i.truncated)?;
    d.set_item("is_success", i.is_success)?;
    d.set_item("failures", &i.failures)?;
    d.set_item("error_m", i.error_m)?;
    Ok(d)
}

/// A pose from 8 numbers (position, quaternion w, x, y, z, gripper), checked.
fn pose(v: &[f64]) -> PyResult<(Vector3<f64>, UnitQuaternion<f64>)> {
    if v.iter().take(7).any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "a start pose holds a number that is not finite: {v:?}"
        )));
    }
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    if q.norm() < 1e-6 {
        return Err(PyValueError::new_err(
            "a start pose's quaternion has no direction",
        ));
    }
    Ok((
        Vector3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

impl TaskEnv {
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn no_episode() -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err("call reset() before step(), observation or render")
}

#[pymethods]
impl TaskEnv {
    /// The task `name` with its defaults, then `files` and `sets` ("key.path=VALUE").
    #[new]
    #[pyo3(signature = (name, files=vec![], sets=vec![]))]
    fn new(name: &str, files: Vec<PathBuf>, sets: Vec<String>) -> PyResult<TaskEnv> {
        let spec = TaskSpec::resolve(task(name)?, &layers(&files, &sets)?).map_err(bad)?;
        let model = compiled(&spec.scene.to_mjcf())?;
        // Fails early on a camera the scene lacks.
        simple_bimanual::experiment::movie::camera(&model, &spec.env.camera).map_err(bad)?;
        Ok(TaskEnv {
            inner: Mutex::new(Inner {
                spec,
                model,
                episode: None,
            }),
        })
    }

    /// A new episode from `seed`; `start` (16 numbers, the action layout) replaces the
    /// task's home poses as where the arms are brought first. Returns whether they settled.
    #[pyo3(signature = (seed, start=None))]
    fn reset(
        &self,
        py: Python<'_>,
        seed: u64,
        start: Option<PyReadonlyArray1<'_, f64>>,
    ) -> PyResult<bool> {
        let start = match start {
            None => None,
            Some(a) => {
                let v = a.as_array().to_vec();
                if v.len() != ACTION_LEN {
                    return Err(PyValueError::new_err(format!(
                        "a start pose has {ACTION_LEN} numbers, not {}",
                        v.len()
                    )));
                }
                Some([pose(&v[..8])?, pose(&v[8..])?])
            }
        };
        let mut g = self.lock();
        let inner = &mut *g;
        inner.episode = None;
        let (spec, model) = (&inner.spec, inner.model.clone());
        let e = py
            .detach(|| WithModel::try_new(model, |m| Episode::new(spec, m, seed, start)))
            .map_err(|e| match e {
                simple_bimanual::experiment::env::EpisodeError::Setup(s) => bad(s),
                simple_bimanual::experiment::env::EpisodeError::Engine(m) => sim(m),
            })?;
        let settled = e.with(|_, e: &Episode| e.settled());
        inner.episode = Some(e);
        Ok(settled)
    }

    /// One step with `action` (16 float64 numbers, or 18 with each arm's stiffness factor β
    /// last). Returns the info dict; a refused action raises ValueError and changes nothing.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let a = action.as_array().to_vec();
        let mut g = self.lock();
        let e = g.episode.as_mut().ok_or_else(no_episode)?;
        let (info, t) =
            py.detach(|| e.with_mut(|_, e: &mut Episode| (e.step(&a), e.stepper().time())));
        info_dict(py, &info.map_err(step_err)?, t)
    }

    /// Runs every row of `actions` (n × 16 or n × 18) as a step, all in Rust with the GIL
    /// released: the same steps without the Python boundary (for the benchmark). Returns the
    /// last step's info.
    fn step_many<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let a = actions.as_array();
        let rows: Vec<Vec<f64>> = a.rows().into_iter().map(|r| r.to_vec()).collect();
        let mut g = self.lock();
        let e = g.episode.as_mut().ok_or_else(no_episode)?;
        let (info, t) = py.detach(|| {
            e.with_mut(|_, e: &mut Episode| {
                let mut run = || {
                    let mut last = e.info();
                    for r in &rows {
                        last = e.step(r)?;
                    }
                    Ok::<_, StepError>(last)
                };
                let info = run();
                (info, e.stepper().time())
            })
        });
        info_dict(py, &info.map_err(step_err)?, t)
    }

    /// The info of the state now (as the last step returned it).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.lock();
        let e = g.episode.as_ref().ok_or_else(no_episode)?;
        let (info, t) = e.with(|_, e: &Episode| (e.info(), e.stepper().time()));
        info_dict(py, &info, t)
    }

    /// `agent_pos` now (16: per arm position, quaternion w, x, y, z, gripper width).
    fn agent_pos<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.lock();
        let e = g.episode.as_ref().ok_or_else(no_episode)?;
        Ok(e.with(|_, e: &Episode| PyArray1::from_slice(py, e.agent_pos())))
    }

    /// `environment_state` now (7: the object's position and quaternion).
    fn environment_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.lock();
        let e = g.episode.as_ref().ok_or_else(no_episode)?;
        Ok(e.with(|_, e: &Episode| PyArray1::from_slice(py, e.environment_state())))
    }

    /// The arms' base frames, 2 × 7 (position, quaternion w, x, y, z): the frames of their
    /// demonstrations.
    fn bases<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.lock();
        let bases = match g.episode.as_ref() {
            Some(e) => e.with(|_, e: &Episode| e.bases()),
            // The bases are fixed in the scene: any fresh simulation of it has them.
            None => {
                let s = simple_bimanual::execution::Stepper::new(&g.model, g.spec.params.clone())
                    .map_err(bad)?;
                [s.base(0), s.base(1)]
            }
        };
        let rows: Vec<Vec<f64>> = bases
            .iter()
            .map(|b| {
                let (p, q) = (b.translation.vector, b.rotation.quaternion());
                vec![p.x, p.y, p.z, q.w, q.i, q.j, q.k]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The task's home poses in the action layout (16; gripper open).
    fn home<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let g = self.lock();
        let home = g.spec.home(&g.model).map_err(bad)?;
        let mut v = Vec::with_capacity(ACTION_LEN);
        for (p, r) in home {
            let q = r.quaternion();
            v.extend_from_slice(&[p.x, p.y, p.z, q.w, q.i, q.j, q.k]);
            v.push(simple_bimanual::robot::panda::GRIPPER_MAX_OPENING);
        }
        Ok(PyArray1::from_vec(py, v))
    }

    /// The image of camera `camera` (the configured one if None), `height × width × 3`
    /// uint8, from the headless EGL renderer (Mesa's llvmpipe: no GPU needed).
    #[pyo3(signature = (camera=None, width=None, height=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        camera: Option<String>,
        width: Option<u32>,
        height: Option<u32>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let g = self.lock();
        let e = g.episode.as_ref().ok_or_else(no_episode)?;
        let name = camera.unwrap_or_else(|| g.spec.env.camera.clone());
        let (w, h) = (
            width.unwrap_or(g.spec.env.width_px),
            height.unwrap_or(g.spec.env.height_px),
        );
        let cam = simple_bimanual::experiment::movie::camera(&g.model, &name).map_err(bad)?;
        let frame =
            e.with(|_, e: &Episode| render_frame(&g.model, &e.stepper().plant().data, &cam, w, h))?;
        let flat = numpy::ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), frame)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PyArray3::from_owned_array(py, flat))
    }

    /// The scene as MJCF (what `simple execute` can load).
    fn scene_xml(&self) -> String {
        self.lock().spec.scene.to_mjcf()
    }

    /// The resolved configuration as TOML.
    fn config_toml(&self) -> String {
        self.lock().spec.toml.clone()
    }

    /// The task's names: (study name, Gymnasium name, instruction).
    fn task(&self) -> (&'static str, &'static str, &'static str) {
        let t = self.lock().spec.task;
        (t.name(), t.gym_name(), t.instruction())
    }

    /// `env.max_steps`, policy.rate_hz, and the image size (width, height) and camera.
    fn settings(&self) -> (usize, f64, u32, u32, String) {
        let g = self.lock();
        let e = &g.spec.env;
        (
            e.max_steps,
            g.spec.params.rate_hz,
            e.width_px,
            e.height_px,
            e.camera.clone(),
        )
    }

    /// Simulation time now (a session log's `t_s`, the approach included), s.
    fn sim_time(&self) -> PyResult<f64> {
        let g = self.lock();
        Ok(g.episode
            .as_ref()
            .ok_or_else(no_episode)?
            .with(|_, e: &Episode| e.stepper().time()))
    }
}

/// A renderer, borrowing its scene.
struct RendererOf;
impl BorrowsModel for RendererOf {
    type Of<'m> = Renderer<'m>;
}

/// Per thread (an OpenGL context is current on one thread): the EGL context, made once, and
/// one renderer per scene and frame size, each holding its scene. A renderer whose scene no
/// environment holds any more is dropped at the next render, and its scene with it.
struct Gl {
    ctx: &'static EglContext,
    renderers: Vec<((u32, u32), WithModel<RendererOf>)>,
}

thread_local! {
    static GL: RefCell<Option<Gl>> = const { RefCell::new(None) };
}

fn render_frame(
    model: &Arc<Model>,
    data: &simple_bimanual::mujoco::Data<'_>,
    cam: &simple_bimanual::mujoco::render::Camera,
    w: u32,
    h: u32,
) -> PyResult<Vec<u8>> {
    GL.with(|cell| {
        let mut slot = cell.borrow_mut();
        if slot.is_none() {
            let ctx: &'static EglContext = Box::leak(Box::new(EglContext::new().map_err(sim)?));
            *slot = Some(Gl {
                ctx,
                renderers: Vec::new(),
            });
        }
        let gl = slot.as_mut().ok_or_else(|| sim_msg("no OpenGL context"))?;
        // The cache's own handle is the last one: nothing renders that scene any more.
        gl.renderers
            .retain(|(_, r)| Arc::strong_count(r.model()) > 1 || Arc::ptr_eq(r.model(), model));
        let found = gl
            .renderers
            .iter()
            .position(|(size, r)| *size == (w, h) && Arc::ptr_eq(r.model(), model));
        let i = match found {
            Some(i) => i,
            None => {
                let ctx = gl.ctx;
                let r = WithModel::try_new(model.clone(), |m| {
                    Renderer::with_quality(ctx, m, w, h, Quality::FAST)
                })
                .map_err(bad)?;
                gl.renderers.push(((w, h), r));
                gl.renderers.len() - 1
            }
        };
        gl.renderers[i]
            .1
            .with_mut(|_, r: &mut Renderer| r.render(data, cam).map(|f| f.rgb))
            .map_err(sim)
    })
}

fn sim_msg(m: &str) -> PyErr {
    super::SimulationError::new_err(m.to_owned())
}
