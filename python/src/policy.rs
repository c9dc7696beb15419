//! Demonstrations (`Demo`: our CSV, the authors' `.npz`, a run folder), SIMPLe's policies as
//! an actor of the environment (`SimplePolicy`, over the library's `PolicyDriver`), and
//! `simple execute` in process (`execute`).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use simple_bimanual::execution::{PolicyDriver, Pose};
use simple_bimanual::experiment::env::{SessionConfig, TaskSpec, ACTION_LEN};
use simple_bimanual::policy::Recording;
use simple_bimanual::robot::Side;

use super::{bad, env::task, layers};

fn side(name: &str) -> PyResult<Side> {
    match name {
        "left" => Ok(Side::Left),
        "right" => Ok(Side::Right),
        _ => Err(PyValueError::new_err(format!(
            "an arm is \"left\" or \"right\", not {name:?}"
        ))),
    }
}

/// A demonstration of one or both arms, each in its arm's base frame.
#[pyclass(module = "simple_bimanual._core")]
#[derive(Clone)]
pub struct Demo {
    rec: Recording,
    #[pyo3(get)]
    source: String,
}

#[pymethods]
impl Demo {
    /// Reads `path`: our demonstration CSV, an authors' `.npz` (samples at `rate_hz`; a
    /// single-arm file stands for `arm`), or a run folder of `simple execute` (its
    /// `executed.csv`, what the arms did).
    #[staticmethod]
    #[pyo3(signature = (path, rate_hz=30.0, arm="right"))]
    fn load(py: Python<'_>, path: PathBuf, rate_hz: f64, arm: &str) -> PyResult<Demo> {
        let single = side(arm)?;
        if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 1000.0) {
            return Err(PyValueError::new_err(format!(
                "rate_hz must be in (0, 1000], not {rate_hz}"
            )));
        }
        let file = if path.is_dir() {
            let f = path.join("executed.csv");
            if !f.is_file() {
                return Err(PyValueError::new_err(format!(
                    "{}: a run folder holds executed.csv (a `simple execute` output); this one does not",
                    path.display()
                )));
            }
            f
        } else {
            path.clone()
        };
        let rec = py
            .detach(|| Recording::read(&file, rate_hz, single))
            .map_err(bad)?;
        Ok(Demo {
            rec,
            source: path.display().to_string(),
        })
    }

    /// The arms it holds, in file order ("left", "right").
    fn arms(&self) -> Vec<&'static str> {
        self.rec.arms.iter().map(|(s, _)| s.name()).collect()
    }

    /// Arm `arm`'s samples: `t_s` (n), `pos_m` (n × 3), `quat_wxyz` (n × 4, or None) and
    /// `gripper_m` (n, or None), base frame.
    fn arm<'py>(&self, py: Python<'py>, arm: &str) -> PyResult<Bound<'py, PyDict>> {
        let s = side(arm)?;
        let d = self
            .rec
            .arm(s)
            .ok_or_else(|| PyValueError::new_err(format!("the demonstration has no {s} arm")))?;
        let out = PyDict::new(py);
        out.set_item("t_s", PyArray1::from_slice(py, &d.times))?;
        let rows = |v: Vec<Vec<f64>>| PyArray2::from_vec2(py, &v);
        let pos = rows(d.positions.iter().map(|p| p.to_vec()).collect())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        out.set_item("pos_m", pos)?;
        match &d.orientations {
            Some(o) => out.set_item(
                "quat_wxyz",
                rows(o.iter().map(|q| q.to_vec()).collect())
                    .map_err(|e| PyValueError::new_err(e.to_string()))?,
            )?,
            None => out.set_item("quat_wxyz", py.None())?,
        }
        match &d.gripper {
            Some(g) => out.set_item("gripper_m", PyArray1::from_slice(py, g))?,
            None => out.set_item("gripper_m", py.None())?,
        }
        Ok(out)
    }

    /// Writes it as our CSV, or as the authors' `.npz` if `path` ends in `.npz`.
    fn write(&self, path: PathBuf) -> PyResult<()> {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
        {
            self.rec.write_npz(&path).map_err(bad)
        } else {
            self.rec.write_csv(&path).map_err(bad)
        }
    }

    fn __len__(&self) -> usize {
        self.rec.arms.first().map_or(0, |(_, d)| d.len())
    }

    fn __repr__(&self) -> String {
        format!(
            "Demo({:?}: {})",
            self.source,
            self.rec
                .arms
                .iter()
                .map(|(s, d)| format!("{s} {} samples over {:.2} s", d.len(), d.duration()))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

/// An isometry from 7 numbers (position, quaternion w, x, y, z).
fn isometry(v: &[f64]) -> PyResult<Isometry3<f64>> {
    if v.len() != 7 || v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "a base frame is 7 finite numbers, not {v:?}"
        )));
    }
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    if q.norm() < 1e-6 {
        return Err(PyValueError::new_err(
            "a base frame's quaternion has no direction",
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(v[0], v[1], v[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// SIMPLe's two arm policies (GGP with time belief, paper §III) over a demonstration, as an
/// actor of the environments.
#[pyclass(module = "simple_bimanual._core")]
pub struct SimplePolicy {
    inner: Mutex<PolicyDriver>,
}

impl SimplePolicy {
    fn lock(&self) -> std::sync::MutexGuard<'_, PolicyDriver> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl SimplePolicy {
    /// Policies over `demo`'s arms (`arms`: which of them; all by default), in base frames
    /// `bases` (2 × 7, left then right, from the environment), with the `policy` section of
    /// task `task`'s configuration (`files`, then `sets`).
    #[new]
    #[pyo3(signature = (demo, bases, task_name="crate_sync", files=vec![], sets=vec![], arms=None))]
    fn new(
        demo: &Demo,
        bases: PyReadonlyArray2<'_, f64>,
        task_name: &str,
        files: Vec<PathBuf>,
        sets: Vec<String>,
        arms: Option<Vec<String>>,
    ) -> PyResult<SimplePolicy> {
        let b = bases.as_array();
        if b.shape() != [2, 7] {
            return Err(PyValueError::new_err(format!(
                "bases is 2 × 7 (left, right), not {:?}",
                b.shape()
            )));
        }
        let row = |k: usize| isometry(&b.row(k).to_vec());
        let bases = [row(0)?, row(1)?];
        let spec = TaskSpec::resolve(task(task_name)?, &layers(&files, &sets)?).map_err(bad)?;
        let wanted: Vec<Side> = match arms {
            None => demo.rec.arms.iter().map(|(s, _)| *s).collect(),
            Some(a) => a.iter().map(|n| side(n)).collect::<PyResult<_>>()?,
        };
        let get =
            |s: Side| -> PyResult<Option<simple_bimanual::policy::ArmDemo>> {
                if !wanted.contains(&s) {
                    return Ok(None);
                }
                demo.rec.arm(s).cloned().map(Some).ok_or_else(|| {
                    PyValueError::new_err(format!("the demonstration has no {s} arm"))
                })
            };
        let driver = PolicyDriver::new(
            [get(Side::Left)?, get(Side::Right)?],
            bases,
            spec.policy.ggp(),
        )
        .map_err(bad)?;
        Ok(SimplePolicy {
            inner: Mutex::new(driver),
        })
    }

    /// Where each demonstration starts (world frame), 8 numbers per arm in the action layout,
    /// None for an arm without a policy.
    fn start_pose<'py>(&self, py: Python<'py>) -> Vec<Option<Bound<'py, PyArray1<f64>>>> {
        let g = self.lock();
        let gripper = |k: usize| {
            g.policy(k)
                .and_then(|p| p.demo().gripper.as_ref().map(|v| v[0]))
                .unwrap_or(simple_bimanual::robot::panda::GRIPPER_MAX_OPENING)
        };
        g.start_poses()
            .iter()
            .enumerate()
            .map(|(k, p)| {
                p.map(|(pos, rot)| {
                    let q = rot.quaternion();
                    PyArray1::from_vec(
                        py,
                        vec![pos.x, pos.y, pos.z, q.w, q.i, q.j, q.k, gripper(k)],
                    )
                })
            })
            .collect()
    }

    /// One policy step from `agent_pos` (16): the action with each arm's β (18 numbers).
    fn act<'py>(
        &self,
        py: Python<'py>,
        agent_pos: PyReadonlyArray1<'_, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let a = agent_pos.as_array().to_vec();
        if a.len() != ACTION_LEN || a.iter().any(|v| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "agent_pos is {ACTION_LEN} finite numbers, not {} ({a:?})",
                a.len()
            )));
        }
        let pose = |k: usize| -> PyResult<Pose> {
            let o = 8 * k;
            let q = Quaternion::new(a[o + 3], a[o + 4], a[o + 5], a[o + 6]);
            if q.norm() < 1e-6 {
                return Err(PyValueError::new_err("agent_pos holds a zero quaternion"));
            }
            Ok((
                Vector3::new(a[o], a[o + 1], a[o + 2]),
                UnitQuaternion::from_quaternion(q),
            ))
        };
        let poses = [pose(0)?, pose(1)?];
        let actions = self.lock().act(&poses);
        let mut out = Vec::with_capacity(ACTION_LEN + 2);
        for act in &actions {
            let q = act.rot.quaternion();
            out.extend_from_slice(&[
                act.pos.x,
                act.pos.y,
                act.pos.z,
                q.w,
                q.i,
                q.j,
                q.k,
                act.gripper_m,
            ]);
        }
        out.extend(actions.iter().map(|a| a.beta));
        Ok(PyArray1::from_vec(py, out))
    }

    /// Back to the start of the demonstrations (time beliefs at their first samples).
    fn reset(&self) {
        self.lock().reset();
    }

    /// The last step's σ, β, time belief (s) and selected node per arm (NaN for an arm
    /// without a policy).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = self.lock();
        let d = PyDict::new(py);
        let field = |f: fn(&simple_bimanual::execution::PolicyOut) -> f64| -> Vec<f64> {
            (0..2).map(|k| g.last(k).map_or(f64::NAN, f)).collect()
        };
        d.set_item("sigma", PyArray1::from_vec(py, field(|o| o.sigma)))?;
        d.set_item("beta", PyArray1::from_vec(py, field(|o| o.beta)))?;
        d.set_item(
            "time_belief_s",
            PyArray1::from_vec(py, field(|o| o.time_belief)),
        )?;
        d.set_item("node", PyArray1::from_vec(py, field(|o| o.node as f64)))?;
        d.set_item("at_end", g.at_end())?;
        Ok(d)
    }
}

/// `simple execute` in process: runs `left` and/or `right` (Demos) from their start poses in
/// the scene file `scene` with the session configuration (`policy`, `controller`,
/// `execution` sections: `files`, then `sets`), logging at `log_rate_hz`, and writes the run
/// folder `out` (trajectory.csv, qpos.csv, executed.csv, safety.csv, manifest.json) as the
/// command does. Returns the command's summary line.
#[pyfunction]
#[pyo3(signature = (scene, out, left=None, right=None, files=vec![], sets=vec![], log_rate_hz=50.0))]
// The arguments are the Python function's keywords, each with its default (a struct would be
// a Python class the caller must build first).
#[allow(clippy::too_many_arguments)]
pub fn execute(
    py: Python<'_>,
    scene: PathBuf,
    out: PathBuf,
    left: Option<PyRef<'_, Demo>>,
    right: Option<PyRef<'_, Demo>>,
    files: Vec<PathBuf>,
    sets: Vec<String>,
    log_rate_hz: f64,
) -> PyResult<String> {
    use simple_bimanual::app::session_cmd::{execute, DemoArg, ExecuteInputs, SessionInputs};
    if !(log_rate_hz.is_finite() && log_rate_hz > 0.0 && log_rate_hz <= 1000.0) {
        return Err(PyValueError::new_err(format!(
            "log_rate_hz must be in (0, 1000], not {log_rate_hz}"
        )));
    }
    let config: SessionConfig = layers(&files, &sets)?
        .resolve(&SessionConfig::default())
        .map_err(bad)?;
    let mut params = config.session_params();
    params.log_rate_hz = log_rate_hz;
    let mut demos = vec![None, None];
    let mut demo_files = Vec::new();
    for (s, d) in [(Side::Left, left), (Side::Right, right)] {
        if let Some(d) = d {
            let arm =
                d.rec.arm(s).cloned().ok_or_else(|| {
                    PyValueError::new_err(format!("{}: has no {s} arm", d.source))
                })?;
            demos[s.index()] = Some(arm);
            demo_files.push(DemoArg {
                side: s,
                path: Path::new(&d.source).to_owned(),
            });
        }
    }
    if demo_files.is_empty() {
        return Err(PyValueError::new_err(
            "execute needs a demonstration for at least one arm",
        ));
    }
    let model = simple_bimanual::app::session_cmd::load_model(&scene).map_err(super::cli)?;
    let inputs = ExecuteInputs {
        session: SessionInputs {
            scene,
            model,
            params,
        },
        demo_files,
        demos,
        out,
    };
    py.detach(|| execute(inputs)).map_err(super::cli)
}
