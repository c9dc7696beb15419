//! The flags of `simple teach`, `simple execute` and `simple correct` and their validation:
//! `ARM=FILE` and `ARM:START:END[:FX,FY,FZ]` arguments, the scene and rate every session
//! command shares, and the demonstration and waypoint files, loaded before any work starts.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use super::{validate, ArgError, CliError};
use crate::execution::SessionParams;
use crate::mujoco::Model;
use crate::policy::{ArmDemo, DemoError, Recording};
use crate::robot::Side;

/// A `--demo side=FILE` argument.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoArg {
    /// The arm.
    pub side: Side,
    /// The file (our CSV or an authors' .npz).
    pub path: PathBuf,
}

impl std::str::FromStr for DemoArg {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<DemoArg, ArgError> {
        let (side, path) = s
            .split_once('=')
            .ok_or_else(|| ArgError::DemoSpec(s.to_owned()))?;
        Ok(DemoArg {
            side: validate::side(side)?,
            path: PathBuf::from(path),
        })
    }
}

/// A `--push arm:start:end:fx,fy,fz` or `--hold arm:start:end` argument (times in s of the
/// execution, the push's force in N in the world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionArg {
    /// The arm.
    pub side: Side,
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// The push's force, N.
    pub offset: Option<Vector3<f64>>,
    pub(super) text: String,
}

impl std::str::FromStr for ActionArg {
    type Err = ArgError;
    fn from_str(s: &str) -> Result<ActionArg, ArgError> {
        let bad = || ArgError::ActionSpec(s.to_owned());
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() < 3 || parts.len() > 4 {
            return Err(bad());
        }
        let num = |t: &str| validate::finite(t).map_err(|_| bad());
        let (start_s, end_s) = (num(parts[1])?, num(parts[2])?);
        if !(start_s >= 0.0 && end_s > start_s) {
            return Err(bad());
        }
        let offset = match parts.get(3) {
            None => None,
            Some(o) => {
                let v: Vec<f64> = o.split(',').map(num).collect::<Result<_, _>>()?;
                let v: [f64; 3] = v.as_slice().try_into().map_err(|_| bad())?;
                Some(Vector3::from(v))
            }
        };
        Ok(ActionArg {
            side: validate::side(parts[0])?,
            start_s,
            end_s,
            offset,
            text: s.to_owned(),
        })
    }
}

/// Loads a model, turning every load problem into bad input (exit code 2).
pub fn load_model(scene: &Path) -> Result<Model, CliError> {
    Ok(Model::from_xml_file(scene)?)
}

/// Reads every `--demo` into one demonstration per arm of the scene (None: not given).
pub(super) fn load_demos(demos: &[DemoArg], rate: f64) -> Result<Vec<Option<ArmDemo>>, CliError> {
    if demos.is_empty() {
        return Err(ArgError::NoDemo.into());
    }
    let mut out = vec![None, None];
    for d in demos {
        let rec = Recording::read(&d.path, rate, d.side)?;
        let demo = rec.arm(d.side).cloned().ok_or_else(|| ArgError::DemoArm {
            path: d.path.clone(),
            side: d.side,
        })?;
        let slot = &mut out[d.side.index()];
        if slot.is_some() {
            return Err(ArgError::DemoTwice { side: d.side }.into());
        }
        *slot = Some(demo);
    }
    Ok(out)
}

/// The flags every session command shares, as parsed.
#[derive(Debug, Clone)]
pub struct SessionArgs {
    /// The scene file.
    pub scene: PathBuf,
    /// Sample rate of .npz files and policy rate, Hz.
    pub rate: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupled: bool,
}

/// A scene and session parameters, validated.
pub struct SessionInputs {
    /// The scene file, for the manifest.
    pub scene: PathBuf,
    /// The compiled scene.
    pub model: Model,
    /// The session's parameters.
    pub params: SessionParams,
}

impl SessionArgs {
    /// Loads the scene (the rate was checked by its parser, [`validate::rate_hz`]).
    pub fn validate(&self) -> Result<SessionInputs, CliError> {
        Ok(SessionInputs {
            scene: self.scene.clone(),
            model: load_model(&self.scene)?,
            params: SessionParams {
                rate_hz: self.rate,
                coupling: self.coupled.then(crate::control::CouplingParams::default),
                ..SessionParams::default()
            },
        })
    }
}

/// A waypoint as read: position (m, base frame) and optional orientation (w, x, y, z).
pub type WaypointRow = ([f64; 3], Option<[f64; 4]>);

/// Most waypoints a `--path` file may hold: at the hand's 0.15 m/s, 10 000 waypoints 5 cm
/// apart take an hour of simulated teaching.
pub const MAX_WAYPOINTS: usize = 10_000;

/// Reads waypoints (x_m, y_m, z_m in the arm's base frame, optionally qw, qx, qy, qz): at
/// most [`MAX_WAYPOINTS`], lines of at most 64 KiB, refused past either before more is read.
pub fn read_waypoints(path: &Path) -> Result<Vec<WaypointRow>, DemoError> {
    let format = |line: Option<usize>, message: String| DemoError::format(path, line, message);
    let limits = crate::io::ReadLimits {
        max_bytes: (MAX_WAYPOINTS as u64 + 1) * crate::policy::demo::MAX_CSV_LINE_BYTES,
        max_lines: MAX_WAYPOINTS as u64 + 1,
        max_line_bytes: crate::policy::demo::MAX_CSV_LINE_BYTES,
    };
    let file = std::fs::File::open(path).map_err(|source| DemoError::Io {
        path: path.to_owned(),
        source,
    })?;
    let mut r = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(crate::io::LimitedRead::new(file, limits));
    let h = r
        .headers()
        .map_err(|e| format(Some(1), e.to_string()))?
        .clone();
    let col = |names: &[&str]| h.iter().position(|c| names.contains(&c));
    let (Some(x), Some(y), Some(z)) = (col(&["x_m", "x"]), col(&["y_m", "y"]), col(&["z_m", "z"]))
    else {
        return Err(format(None, "needs columns x_m, y_m, z_m".into()));
    };
    let q = [col(&["qw"]), col(&["qx"]), col(&["qy"]), col(&["qz"])];
    let mut out = Vec::new();
    for (row, rec) in r.records().enumerate() {
        let line = row + 2;
        let rec = rec.map_err(|e| format(Some(line), e.to_string()))?;
        let num = |c: usize| -> Result<f64, DemoError> {
            rec.get(c)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| format(Some(line), "not a finite number".into()))
        };
        let p = [num(x)?, num(y)?, num(z)?];
        let rot = match q {
            [Some(a), Some(b), Some(c), Some(d)] => Some([num(a)?, num(b)?, num(c)?, num(d)?]),
            _ => None,
        };
        out.push((p, rot));
    }
    if out.is_empty() {
        return Err(format(None, "no waypoints".into()));
    }
    Ok(out)
}
