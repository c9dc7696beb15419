//! Robot demonstrations on disk: our CSV, and the authors' `.npz` recordings.
//!
//! A recording holds, per arm, the end-effector position in that arm's base frame (m), its
//! orientation (w, x, y, z) and the gripper width (m), sampled at a fixed rate; timestamps are
//! explicit in our CSV and implied by `--rate` for the `.npz` files, which store none.
//!
//! Our CSV: `t_s`, then per arm `<arm>_x_m, <arm>_y_m, <arm>_z_m, <arm>_qw, <arm>_qx, <arm>_qy,
//! <arm>_qz, <arm>_gripper_m`, with `<arm>` = left or right. A single-arm file may leave the
//! prefix out.
//!
//! The authors' `.npz` formats (their SIMPLe repository, `data/`; described with the fixtures in
//! `tests/data/simple-recordings/PROVENANCE.md`): single arm `recorded_traj` (3, N),
//! `recorded_ori` (4, N), `recorded_gripper` (1, N) and optionally the commanded stiffness;
//! dual `recorded_traj_dual` (6, N) etc. with the right arm first.

use std::path::Path;

use super::demo::{open_csv, DemoError, Demonstration, CSV_LIMITS};
use crate::robot::Side;

/// One arm's demonstration with orientation and gripper (all three always present).
pub type ArmDemo = Demonstration<3>;

/// Demonstrations of one or two arms, sampled together.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Recording {
    /// Each arm's demonstration in its own base frame, in column order.
    pub arms: Vec<(Side, ArmDemo)>,
}

pub(super) fn format_err(path: &Path, message: impl Into<String>) -> DemoError {
    DemoError::format(path, None, message)
}

pub(super) fn line_err(path: &Path, line: usize, message: impl Into<String>) -> DemoError {
    DemoError::format(path, Some(line), message)
}

pub(super) fn io_err(path: &Path, source: std::io::Error) -> DemoError {
    DemoError::Io {
        path: path.to_owned(),
        source,
    }
}

impl Recording {
    /// The demonstration of the arm on `side`, if recorded.
    pub fn arm(&self, side: Side) -> Option<&ArmDemo> {
        self.arms.iter().find(|(s, _)| *s == side).map(|(_, d)| d)
    }

    /// Checks that every arm has orientations and grippers, the same length and times.
    pub fn validate(&self, path: &Path) -> Result<(), DemoError> {
        let Some((_, first)) = self.arms.first() else {
            return Err(format_err(path, "no arm in the recording"));
        };
        for (side, d) in &self.arms {
            let n = d.len();
            if n < 2 {
                return Err(format_err(
                    path,
                    format!("{} arm: fewer than two samples", side.name()),
                ));
            }
            if d.orientations.as_ref().map(Vec::len) != Some(n)
                || d.gripper.as_ref().map(Vec::len) != Some(n)
            {
                return Err(format_err(
                    path,
                    format!("{} arm: orientation or gripper missing", side.name()),
                ));
            }
            if d.times != first.times {
                return Err(format_err(path, "arms are not sampled at the same times"));
            }
            for (i, w) in d.times.windows(2).enumerate() {
                if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                    return Err(format_err(
                        path,
                        format!("time does not increase at sample {}", i + 1),
                    ));
                }
            }
            let bad = d
                .positions
                .iter()
                .flatten()
                .chain(d.orientations.iter().flatten().flatten())
                .chain(d.gripper.iter().flatten())
                .any(|v| !v.is_finite());
            if bad {
                return Err(format_err(
                    path,
                    format!("{} arm: a value is not finite", side.name()),
                ));
            }
        }
        Ok(())
    }

    /// Reads our CSV. Columns are looked up by name; a missing one is an error naming it. The
    /// file is read under [`CSV_LIMITS`]: at most [`MAX_SAMPLES`](super::demo::MAX_SAMPLES) samples.
    pub fn read_csv(path: &Path) -> Result<Recording, DemoError> {
        let mut reader = open_csv(path, CSV_LIMITS)?;
        let headers = reader
            .headers()
            .map_err(|e| format_err(path, e.to_string()))?
            .clone();
        let col = |name: &str| headers.iter().position(|h| h == name);
        let t_col = col("t_s")
            .or_else(|| col("t"))
            .ok_or_else(|| format_err(path, "no column `t_s`"))?;
        // Which arms are present: prefixed columns, or one unprefixed arm (reported as right
        // unless the caller re-labels it).
        let mut layouts: Vec<(Side, String)> = Side::BOTH
            .iter()
            .filter(|s| col(&format!("{}x_m", s.prefix())).is_some())
            .map(|s| (*s, s.prefix().to_owned()))
            .collect();
        if layouts.is_empty() {
            layouts.push((Side::Right, String::new()));
        }
        let mut cols = Vec::new();
        for (side, prefix) in &layouts {
            let mut c = Vec::new();
            for field in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "gripper_m"] {
                let name = format!("{prefix}{field}");
                c.push(col(&name).ok_or_else(|| format_err(path, format!("no column `{name}`")))?);
            }
            cols.push((*side, c));
        }
        let mut times = Vec::new();
        let mut data: Vec<Vec<[f64; 8]>> = vec![Vec::new(); cols.len()];
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| line_err(path, line, e.to_string()))?;
            let num = |c: usize| -> Result<f64, DemoError> {
                let s = record.get(c).unwrap_or("");
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(line_err(
                        path,
                        line,
                        format!("{s:?} is not a finite number"),
                    )),
                }
            };
            times.push(num(t_col)?);
            for (k, (_, c)) in cols.iter().enumerate() {
                let mut v = [0.0; 8];
                for (j, &ci) in c.iter().enumerate() {
                    v[j] = num(ci)?;
                }
                data[k].push(v);
            }
        }
        if times.is_empty() {
            return Err(format_err(path, "the file has no samples"));
        }
        let arms = cols
            .iter()
            .zip(data)
            .map(|((side, _), rows)| {
                let mut d = Demonstration::new(
                    times.clone(),
                    rows.iter().map(|v| [v[0], v[1], v[2]]).collect(),
                );
                d.orientations = Some(rows.iter().map(|v| [v[3], v[4], v[5], v[6]]).collect());
                d.gripper = Some(rows.iter().map(|v| v[7]).collect());
                (*side, d)
            })
            .collect();
        let rec = Recording { arms };
        rec.validate(path)?;
        Ok(rec)
    }

    /// Our CSV text (prefixed columns for every arm), every number in the shortest form that
    /// reads back exactly: a demonstration saved by `simple teach` or the studio is, once
    /// loaded, the same demonstration bit for bit (its executions are the same).
    pub fn to_csv(&self) -> Vec<u8> {
        self.csv_with(crate::io::number::exact, crate::io::number::exact)
    }

    /// Our CSV text with `decimals` fixed decimals (6: µm and 1e-6 of a quaternion), for
    /// result files; times with 3 (1 ms, the control cycle on whose grid the runs record).
    pub fn to_csv_fixed(&self, decimals: usize) -> Vec<u8> {
        self.csv_with(
            |t| crate::io::number::fixed(t, 3),
            |v| crate::io::number::fixed(v, decimals),
        )
    }

    fn csv_with(&self, time: impl Fn(f64) -> String, num: impl Fn(f64) -> String) -> Vec<u8> {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = vec!["t_s".to_owned()];
        for (side, _) in &self.arms {
            for field in ["x_m", "y_m", "z_m", "qw", "qx", "qy", "qz", "gripper_m"] {
                header.push(format!("{}{field}", side.prefix()));
            }
        }
        w.write_record(&header).expect("in-memory CSV");
        let n = self.arms.first().map_or(0, |(_, d)| d.len());
        for i in 0..n {
            let mut row = vec![time(self.arms[0].1.times[i])];
            for (_, d) in &self.arms {
                let p = d.positions[i];
                let q = d
                    .orientations
                    .as_ref()
                    .map_or([1.0, 0.0, 0.0, 0.0], |o| o[i]);
                let g = d.gripper.as_ref().map_or(0.0, |g| g[i]);
                for v in [p[0], p[1], p[2], q[0], q[1], q[2], q[3], g] {
                    row.push(num(v));
                }
            }
            w.write_record(&row).expect("in-memory CSV");
        }
        w.into_inner().expect("in-memory CSV")
    }

    /// Writes [`Self::to_csv`] to `path`, atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), crate::io::IoError> {
        crate::io::write_atomic(path, &self.to_csv())
    }

    /// Reads a file by extension: `.npz` (authors') or our CSV, under the caps of
    /// [`Recording::read_npz`] and [`Recording::read_csv`].
    pub fn read(path: &Path, rate_hz: f64, single_side: Side) -> Result<Recording, DemoError> {
        let mut rec = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npz"))
        {
            Recording::read_npz(path, rate_hz, single_side)?
        } else {
            Recording::read_csv(path)?
        };
        // A single-arm file stands for the arm it was given for.
        if rec.arms.len() == 1 {
            rec.arms[0].0 = single_side;
        }
        Ok(rec)
    }
}
