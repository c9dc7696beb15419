//! What a replay needs, typed until written: the full `qpos` of the scene at every logged
//! instant ([`QposFrame`], kept beside the per-arm [`LogRow`]s), and the *run folder* that
//! `simple render` reads back: `trajectory.csv` (the log, with phase, stiffness, σ and force for
//! the overlay), `qpos.csv` (the frames) and `manifest.json` naming the scene ([`RunScene`]).
//!
//! `qpos.csv` has `t_s` and one column per coordinate, named from the model's joints with
//! their units: a hinge `<joint>_rad`, a slide `<joint>_m`, a free joint `<joint>_x_m`,
//! `_y_m`, `_z_m`, `_qw`, `_qx`, `_qy`, `_qz`, a ball joint the four quaternion columns. A joint
//! without a name is `joint<index>`. Reading checks the header against the model, so a file of
//! another scene is an error naming the first column that differs, never a wrong picture.
//!
//! Between logged instants [`QposTrack`] interpolates: linearly for hinges and slides, and the
//! normalised linear blend on the short arc for quaternions (close to the slerp for the small
//! rotations between two log instants, and cheaper).

use std::path::{Path, PathBuf};

use super::log::{LogRow, Phase};
use crate::io::number::fixed;
use crate::mujoco::{JointType, Model};
use crate::robot::Side;

/// Decimals of the qpos columns: 1 µrad, 1 µm and 1e-6 of a unit quaternion, far below what a
/// frame of video resolves.
pub const QPOS_DECIMALS: usize = 6;

/// The scene's full joint position at one logged instant.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct QposFrame {
    /// Simulation time, s (the same instants as the log's rows).
    pub t_s: f64,
    /// `qpos` (nq values, MuJoCo's order: per joint its coordinates, quaternions w, x, y, z).
    pub qpos: Vec<f64>,
}

impl QposFrame {
    /// The frame at the resolution it is written with (time 1 ms, coordinates 1e-6), so that a
    /// frame kept in memory and one read back from `qpos.csv` are equal.
    pub fn quantized(mut self) -> QposFrame {
        self.t_s = super::log::at_resolution(self.t_s, 3);
        for v in &mut self.qpos {
            *v = super::log::at_resolution(*v, QPOS_DECIMALS);
        }
        self
    }
}

/// Why a run folder or one of its files cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// A file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// A file is not what a run folder holds.
    #[error("{path}: {}{problem}", line.map_or(String::new(), |l| format!("line {l}: ")))]
    Format {
        /// The file.
        path: PathBuf,
        /// The line, 1-based, if the problem is on one.
        line: Option<usize>,
        /// What is wrong.
        problem: String,
    },
}

impl ReplayError {
    fn format(path: &Path, line: Option<usize>, problem: impl Into<String>) -> ReplayError {
        ReplayError::Format {
            path: path.to_owned(),
            line,
            problem: problem.into(),
        }
    }
}

/// How the joints of a model map onto `qpos`: (type, first address) per joint, in joint order.
fn layout(model: &Model) -> Vec<(JointType, usize, String)> {
    (0..model.njnt())
        .filter_map(|j| {
            let id = model.joint_at(j).ok()?;
            let name = model
                .name(crate::mujoco::ObjKind::Joint, j)
                .map_or_else(|| format!("joint{j}"), str::to_owned);
            Some((model.joint_type(id), model.joint_qpos_adr(id), name))
        })
        .collect()
}

/// The columns of `qpos.csv` for `model`: `t_s`, then every coordinate, named with its unit.
pub fn qpos_columns(model: &Model) -> Vec<String> {
    let mut cols = vec!["t_s".to_owned()];
    let mut by_adr = layout(model);
    by_adr.sort_by_key(|(_, adr, _)| *adr);
    for (kind, _, name) in by_adr {
        let quat = ["qw", "qx", "qy", "qz"].map(|q| format!("{name}_{q}"));
        match kind {
            JointType::Hinge => cols.push(format!("{name}_rad")),
            JointType::Slide => cols.push(format!("{name}_m")),
            JointType::Ball => cols.extend(quat),
            JointType::Free => {
                cols.extend(["x_m", "y_m", "z_m"].map(|a| format!("{name}_{a}")));
                cols.extend(quat);
            }
        }
    }
    cols
}

/// `qpos.csv` of `frames` for `model`.
pub fn qpos_csv(model: &Model, frames: &[QposFrame]) -> Vec<u8> {
    let mut out = qpos_columns(model).join(",");
    out.push('\n');
    for f in frames {
        out.push_str(&fixed(f.t_s, 3));
        for v in &f.qpos {
            out.push(',');
            out.push_str(&fixed(*v, QPOS_DECIMALS));
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// Reads `qpos.csv` for `model`: the header must be the model's columns, and time must
/// increase.
pub fn read_qpos_csv(path: &Path, model: &Model) -> Result<Vec<QposFrame>, ReplayError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReplayError::Io {
        path: path.to_owned(),
        source,
    })?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let expected = qpos_columns(model);
    if let Some(k) = (0..expected.len().max(header.len()))
        .find(|&k| header.get(k).copied() != expected.get(k).map(String::as_str))
    {
        return Err(ReplayError::format(
            path,
            Some(1),
            format!(
                "column {} is {:?} but this scene's is {:?}: the file was written for another \
                 scene ({} columns, the scene has {})",
                k + 1,
                header.get(k).copied().unwrap_or("(none)"),
                expected.get(k).map_or("(none)", String::as_str),
                header.len(),
                expected.len()
            ),
        ));
    }
    let mut frames: Vec<QposFrame> = Vec::new();
    for (i, line) in lines.enumerate() {
        let n = i + 2;
        let values: Option<Vec<f64>> = line
            .split(',')
            .map(|c| c.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        let values = values
            .ok_or_else(|| ReplayError::format(path, Some(n), "a cell is not a finite number"))?;
        if values.len() != expected.len() {
            return Err(ReplayError::format(
                path,
                Some(n),
                format!("{} cells, the header has {}", values.len(), expected.len()),
            ));
        }
        let t = values[0];
        if frames.last().is_some_and(|f| t <= f.t_s) {
            return Err(ReplayError::format(path, Some(n), "time does not increase"));
        }
        frames.push(QposFrame {
            t_s: t,
            qpos: values[1..].to_vec(),
        });
    }
    if frames.is_empty() {
        return Err(ReplayError::format(path, None, "no frames"));
    }
    Ok(frames)
}

/// Frames with the scene's layout, to look up the joint position at any time.
#[derive(Debug, Clone)]
pub struct QposTrack {
    /// The first qpos address of each quaternion (free joints: after the position).
    quaternions: Vec<usize>,
    frames: Vec<QposFrame>,
}

impl QposTrack {
    /// A track over `frames` (in time order, each of `model.nq()` values).
    pub fn new(model: &Model, frames: Vec<QposFrame>) -> QposTrack {
        let quaternions = layout(model)
            .into_iter()
            .filter_map(|(kind, adr, _)| match kind {
                JointType::Free => Some(adr + 3),
                JointType::Ball => Some(adr),
                _ => None,
            })
            .collect();
        QposTrack {
            quaternions,
            frames,
        }
    }

    /// First and last time, s.
    pub fn span(&self) -> (f64, f64) {
        match (self.frames.first(), self.frames.last()) {
            (Some(a), Some(b)) => (a.t_s, b.t_s),
            _ => (0.0, 0.0),
        }
    }

    /// The frames.
    pub fn frames(&self) -> &[QposFrame] {
        &self.frames
    }

    /// Writes the joint position at time `t` (clamped to the span) into `out`.
    pub fn at(&self, t: f64, out: &mut [f64]) {
        let Some(first) = self.frames.first() else {
            return;
        };
        let k = self.frames.partition_point(|f| f.t_s <= t);
        if k == 0 || k == self.frames.len() {
            let f = if k == 0 { first } else { &self.frames[k - 1] };
            out.copy_from_slice(&f.qpos);
            return;
        }
        let (a, b) = (&self.frames[k - 1], &self.frames[k]);
        let w = ((t - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
        for (o, (x, y)) in out.iter_mut().zip(a.qpos.iter().zip(&b.qpos)) {
            *o = x + w * (y - x);
        }
        for &q in &self.quaternions {
            let (qa, qb) = (&a.qpos[q..q + 4], &b.qpos[q..q + 4]);
            // q and −q are one rotation: blend on the short arc.
            let sign = if (0..4).map(|i| qa[i] * qb[i]).sum::<f64>() < 0.0 {
                -1.0
            } else {
                1.0
            };
            let mut blend = [0.0; 4];
            for i in 0..4 {
                blend[i] = (1.0 - w) * qa[i] + w * sign * qb[i];
            }
            let norm = blend.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 1e-9 {
                for i in 0..4 {
                    out[q + i] = blend[i] / norm;
                }
            }
        }
    }
}

/// The scene a run was made in: a generated preset (`scene::SceneParams` by name, as the
/// studies' run folders named it before they kept their scene) or a file (`simple execute`,
/// and the studies' `scene.xml`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunScene {
    /// A preset of `scene::SceneParams::all()`, e.g. "crate".
    Preset(String),
    /// An MJCF file, as given on the command line.
    File(PathBuf),
}

/// Writes a run folder's replay files into `dir` (which must exist): `trajectory.csv` from
/// `log` and `qpos.csv` from `frames`. The manifest is the caller's, with a `scene_preset` or
/// `scene` parameter ([`read_run_scene`]).
pub fn write_run_files(
    dir: &Path,
    model: &Model,
    log: &[LogRow],
    frames: &[QposFrame],
) -> Result<(), crate::io::IoError> {
    crate::io::write_atomic(
        &dir.join("trajectory.csv"),
        &super::log::trajectory_csv(log),
    )?;
    crate::io::write_atomic(&dir.join("qpos.csv"), &qpos_csv(model, frames))
}

/// The scene named by a run folder's `manifest.json` (its `config`, or `parameters` in a
/// folder written before manifests had `config`): `scene_preset`, or `scene`, a file (the
/// studies' runs keep theirs in the folder as `scene.xml`; `simple execute` names the file
/// given on its command line). A relative path is taken from the run folder when the file is
/// there, and else from the working directory, as given.
pub fn read_run_scene(dir: &Path) -> Result<RunScene, ReplayError> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|source| ReplayError::Io {
        path: path.clone(),
        source,
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| ReplayError::format(&path, Some(e.line()), e.to_string()))?;
    let params = if json["config"].is_object() {
        &json["config"]
    } else {
        &json["parameters"]
    };
    if let Some(name) = params["scene_preset"].as_str() {
        return Ok(RunScene::Preset(name.to_owned()));
    }
    if let Some(file) = params["scene"].as_str() {
        let p = PathBuf::from(file);
        let p = if p.is_relative() && dir.join(&p).is_file() {
            dir.join(p)
        } else {
            p
        };
        return Ok(RunScene::File(p));
    }
    Err(ReplayError::format(
        &path,
        None,
        "names no scene (config.scene_preset or config.scene): not a run folder of \
         `simple execute` or of a study",
    ))
}

/// Reads `trajectory.csv` (the [`super::log::FullRow`] columns) back into log rows.
pub fn read_trajectory_csv(path: &Path) -> Result<Vec<LogRow>, ReplayError> {
    use crate::io::csv::Record;
    let fmt = |line: Option<usize>, m: String| ReplayError::format(path, line, m);
    let mut r = csv::ReaderBuilder::new()
        .from_path(path)
        .map_err(|e| match e.into_kind() {
            csv::ErrorKind::Io(source) => ReplayError::Io {
                path: path.to_owned(),
                source,
            },
            other => fmt(None, format!("{other:?}")),
        })?;
    let header = r
        .headers()
        .map_err(|e| fmt(Some(1), e.to_string()))?
        .clone();
    // Every column of the schema, by name (so that column order does not matter); the
    // columns added since the first runs were written may be missing (read as empty).
    let names = super::log::FullRow::HEADER;
    let mut index = Vec::with_capacity(names.len());
    for name in names {
        let k = header.iter().position(|h| h == *name);
        if k.is_none() && !super::log::FULL_ROW_ADDED.contains(name) {
            return Err(fmt(Some(1), format!("has no column {name}")));
        }
        index.push(k);
    }
    let at = |name: &str| index[names.iter().position(|n| *n == name).expect("a column")];
    let mut rows = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| fmt(Some(line), e.to_string()))?;
        let cell = |name: &str| at(name).and_then(|k| rec.get(k)).unwrap_or("");
        let opt = |name: &str| -> Result<Option<f64>, ReplayError> {
            let c = cell(name);
            if c.is_empty() {
                return Ok(None);
            }
            c.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or_else(|| fmt(Some(line), format!("{name} is not a finite number")))
        };
        let num = |name: &str| -> Result<f64, ReplayError> {
            opt(name)?.ok_or_else(|| fmt(Some(line), format!("{name} is empty")))
        };
        let arm: Side = cell("arm")
            .parse()
            .map_err(|e: crate::robot::UnknownSide| fmt(Some(line), e.to_string()))?;
        let phase = match cell("phase") {
            "approach" => Phase::Approach,
            "execute" => Phase::Execute,
            other => return Err(fmt(Some(line), format!("unknown phase {other:?}"))),
        };
        let object = match (opt("object_x_m")?, opt("object_y_m")?, opt("object_z_m")?) {
            (Some(x), Some(y), Some(z)) => Some([x, y, z]),
            _ => None,
        };
        let goal_quat = match (
            opt("goal_qw")?,
            opt("goal_qx")?,
            opt("goal_qy")?,
            opt("goal_qz")?,
        ) {
            (Some(w), Some(x), Some(y), Some(z)) => Some([w, x, y, z]),
            _ => None,
        };
        rows.push(LogRow {
            t_s: num("t_s")?,
            arm,
            pos: [num("x_m")?, num("y_m")?, num("z_m")?],
            quat: [num("qw")?, num("qx")?, num("qy")?, num("qz")?],
            goal: [num("goal_x_m")?, num("goal_y_m")?, num("goal_z_m")?],
            goal_quat,
            k_lin_n_per_m: num("k_lin_n_per_m")?,
            sigma: opt("sigma")?,
            beta: opt("beta")?,
            time_belief_s: opt("time_belief_s")?,
            f_ext_n: num("f_ext_n")?,
            gripper_m: opt("gripper_m")?,
            goal_gripper_m: opt("goal_gripper_m")?,
            phase,
            object,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_JOINTS: &str = r#"
<mujoco>
  <worldbody>
    <body name="arm"><joint name="hinge" type="hinge"/><geom size="0.1"/>
      <body pos="0 0 1"><joint type="slide"/><geom size="0.1"/></body>
    </body>
    <body name="box" pos="1 0 0"><freejoint name="box_free"/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
</mujoco>"#;

    #[test]
    fn columns_name_every_coordinate_with_its_unit_and_read_back_exactly() {
        let model = Model::from_xml_str(TWO_JOINTS).unwrap();
        let cols = qpos_columns(&model);
        assert_eq!(
            cols.join(","),
            "t_s,hinge_rad,joint1_m,box_free_x_m,box_free_y_m,box_free_z_m,box_free_qw,\
             box_free_qx,box_free_qy,box_free_qz"
        );
        let frames = vec![
            QposFrame {
                t_s: 0.0,
                qpos: vec![0.1, -0.2, 1.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0],
            },
            QposFrame {
                t_s: 0.1,
                qpos: vec![0.3, -0.1, 1.0, 0.5, 0.1, 0.0, 0.0, 0.0, 1.0],
            },
        ];
        let dir = std::env::temp_dir().join(format!("simple-qpos-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("qpos.csv");
        std::fs::write(&path, qpos_csv(&model, &frames)).unwrap();
        assert_eq!(read_qpos_csv(&path, &model).unwrap(), frames);

        // Halfway: hinge and slide linear, the free joint's quaternion the normalised blend
        // (a 180° turn about z from w = 1: halfway is 90°, w = z = 1/√2).
        let track = QposTrack::new(&model, frames);
        let mut q = [0.0; 9];
        track.at(0.05, &mut q);
        assert!((q[0] - 0.2).abs() < 1e-12 && (q[1] + 0.15).abs() < 1e-12);
        assert!((q[3] - 0.25).abs() < 1e-12);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (q[5] - h).abs() < 1e-12 && (q[8] - h).abs() < 1e-12,
            "{q:?}"
        );
        // Outside the span: the end frames.
        track.at(-1.0, &mut q);
        assert_eq!(q[0], 0.1);
        track.at(5.0, &mut q);
        assert_eq!(q[0], 0.3);

        // A file of another scene names the first column that differs.
        std::fs::write(&path, "t_s,hinge_rad,other_m\n0,0,0\n").unwrap();
        let e = read_qpos_csv(&path, &model).unwrap_err().to_string();
        assert!(e.contains("column 3") && e.contains("other_m"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
