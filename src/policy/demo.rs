//! Demonstrations: timestamps, positions (2-D or 3-D), and optionally orientations and gripper
//! widths. The label of sample i is sample i + 1 (the next sample); the last is its own label.
//! Also the caps every demonstration file is read under ([`MAX_SAMPLES`], [`CSV_LIMITS`]).

use std::path::{Path, PathBuf};

use crate::io::{LimitedRead, ReadLimits};

/// Most samples a demonstration or recording file may hold: one hour at 1 kHz, the control
/// rate and the highest `--rate` the tool accepts (the paper records at 30 Hz, where this is
/// 33 hours). Longer files are refused before their samples are read, so that a file (or an
/// `.npz` header) claiming a billion samples cannot make the loader allocate gigabytes: at
/// the cap one arm's samples take 260 MB (9 numbers of 8 bytes each).
pub const MAX_SAMPLES: usize = 3_600_000;

/// Longest line of a CSV file, bytes: a row of ours is at most 17 numbers of 25 characters.
pub const MAX_CSV_LINE_BYTES: u64 = 64 * 1024;

/// The caps a demonstration or recording CSV is read under: [`MAX_SAMPLES`] rows and the
/// header, lines of at most [`MAX_CSV_LINE_BYTES`], 2 GiB in all (a dual-arm recording at the
/// sample cap is about 1.5 GB). The reader stops at the first byte past a cap, so that an
/// endless input (`/dev/zero`, a FIFO) is refused, not read forever.
pub const CSV_LIMITS: ReadLimits = ReadLimits {
    max_bytes: 2 << 30,
    max_lines: MAX_SAMPLES as u64 + 1,
    max_line_bytes: MAX_CSV_LINE_BYTES,
};

/// A CSV reader of the file at `path` (headers on, fields trimmed) under `limits`.
pub(crate) fn open_csv(
    path: &Path,
    limits: ReadLimits,
) -> Result<csv::Reader<LimitedRead<std::fs::File>>, DemoError> {
    let file = std::fs::File::open(path).map_err(|source| DemoError::Io {
        path: path.to_owned(),
        source,
    })?;
    Ok(csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(LimitedRead::new(file, limits)))
}

/// A recorded or synthetic demonstration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "DemoWire", try_from = "DemoWire")]
pub struct Demonstration<const D: usize> {
    /// s, non-decreasing.
    pub times: Vec<f64>,
    /// In the demonstration's length unit (m on the robot).
    pub positions: Vec<[f64; D]>,
    /// Unit quaternions w, x, y, z, one per sample, if recorded.
    pub orientations: Option<Vec<[f64; 4]>>,
    /// Gripper opening widths, m, if recorded.
    pub gripper: Option<Vec<f64>>,
}

/// Problems reading or using a demonstration.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a demonstration of the expected form.
    #[error("{path}: {}{problem}", line.map_or(String::new(), |l| format!("line {l}: ")))]
    Format {
        /// The file.
        path: PathBuf,
        /// The line of a text file, 1-based, if the problem is on one.
        line: Option<usize>,
        /// What is wrong.
        problem: String,
    },
}

impl DemoError {
    /// A format problem of `path`, on `line` if given.
    pub fn format(path: &Path, line: Option<usize>, problem: impl Into<String>) -> DemoError {
        DemoError::Format {
            path: path.to_owned(),
            line,
            problem: problem.into(),
        }
    }
}

/// A demonstration as serde sees it: positions as rows of any length (serde has no
/// impls for arrays of a generic length), checked against `D` when read back.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct DemoWire {
    times: Vec<f64>,
    positions: Vec<Vec<f64>>,
    orientations: Option<Vec<[f64; 4]>>,
    gripper: Option<Vec<f64>>,
}

impl<const D: usize> From<Demonstration<D>> for DemoWire {
    fn from(d: Demonstration<D>) -> DemoWire {
        DemoWire {
            times: d.times,
            positions: d.positions.iter().map(|p| p.to_vec()).collect(),
            orientations: d.orientations,
            gripper: d.gripper,
        }
    }
}

/// A serialised demonstration whose positions do not have `D` coordinates.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("position {index} has {len} coordinates, expected {expected}")]
pub struct WrongDimension {
    /// The sample.
    pub index: usize,
    /// How many it has.
    pub len: usize,
    /// How many it needs.
    pub expected: usize,
}

impl<const D: usize> TryFrom<DemoWire> for Demonstration<D> {
    type Error = WrongDimension;
    fn try_from(w: DemoWire) -> Result<Demonstration<D>, WrongDimension> {
        let positions = w
            .positions
            .iter()
            .enumerate()
            .map(|(index, p)| {
                <[f64; D]>::try_from(p.as_slice()).map_err(|_| WrongDimension {
                    index,
                    len: p.len(),
                    expected: D,
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Demonstration {
            times: w.times,
            positions,
            orientations: w.orientations,
            gripper: w.gripper,
        })
    }
}

impl<const D: usize> Demonstration<D> {
    /// Positions with timestamps only.
    pub fn new(times: Vec<f64>, positions: Vec<[f64; D]>) -> Demonstration<D> {
        Demonstration {
            times,
            positions,
            orientations: None,
            gripper: None,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The label (goal) of sample i: the next sample, or itself at the end.
    pub fn label(&self, i: usize) -> usize {
        (i + 1).min(self.len().saturating_sub(1))
    }

    /// The samples with times in [t0, t1], their times shifted so that the first is 0.
    pub fn window(&self, t0: f64, t1: f64) -> Demonstration<D> {
        let keep: Vec<usize> = (0..self.len())
            .filter(|&i| self.times[i] >= t0 && self.times[i] <= t1)
            .collect();
        let start = keep.first().map_or(0.0, |&i| self.times[i]);
        Demonstration {
            times: keep.iter().map(|&i| self.times[i] - start).collect(),
            positions: keep.iter().map(|&i| self.positions[i]).collect(),
            orientations: self
                .orientations
                .as_ref()
                .map(|o| keep.iter().map(|&i| o[i]).collect()),
            gripper: self
                .gripper
                .as_ref()
                .map(|g| keep.iter().map(|&i| g[i]).collect()),
        }
    }

    /// Duration from the first to the last sample, s.
    pub fn duration(&self) -> f64 {
        match (self.times.first(), self.times.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The largest side of the bounding box of the positions.
    pub fn extent(&self) -> f64 {
        (0..D)
            .map(|k| {
                let (lo, hi) = self
                    .positions
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                        (l.min(p[k]), h.max(p[k]))
                    });
                hi - lo
            })
            .fold(0.0, f64::max)
    }
}

/// Column names for the position axes.
const AXES: [&str; 3] = ["x", "y", "z"];

impl<const D: usize> Demonstration<D> {
    /// Reads a CSV with a header naming columns `t` (or `t_s`) and `x`, `y` (and `z` for 3-D),
    /// optionally with unit suffixes (`x_m`). Other columns are ignored. Timestamps must be
    /// finite and non-decreasing. The file is read under [`CSV_LIMITS`]: at most
    /// [`MAX_SAMPLES`] samples.
    pub fn read_csv(path: &Path) -> Result<Demonstration<D>, DemoError> {
        let format = |line: Option<usize>, problem: String| DemoError::format(path, line, problem);
        let mut reader = open_csv(path, CSV_LIMITS)?;
        let headers = reader
            .headers()
            .map_err(|e| format(Some(1), e.to_string()))?
            .clone();
        let column = |want: &str| {
            headers.iter().position(|h| {
                let h = h.to_ascii_lowercase();
                h == want
                    || h.strip_prefix(want)
                        .is_some_and(|rest| rest.starts_with('_'))
            })
        };
        let t_col = column("t").ok_or_else(|| format(Some(1), "no column `t`".to_owned()))?;
        let mut axis_cols = [0usize; D];
        for (k, col) in axis_cols.iter_mut().enumerate() {
            *col = column(AXES[k])
                .ok_or_else(|| format(Some(1), format!("no column `{}`", AXES[k])))?;
        }
        let mut demo = Demonstration::new(Vec::new(), Vec::new());
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| format(Some(line), e.to_string()))?;
            let field = |c: usize| -> Result<f64, DemoError> {
                let text = record.get(c).unwrap_or("");
                let v: f64 = text
                    .parse()
                    .map_err(|_| format(Some(line), format!("{text:?} is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(format(Some(line), format!("{text:?} is not finite")))
                }
            };
            let t = field(t_col)?;
            if demo.times.last().is_some_and(|&last| t < last) {
                return Err(format(Some(line), format!("time goes backwards ({t} s)")));
            }
            let mut p = [0.0; D];
            for k in 0..D {
                p[k] = field(axis_cols[k])?;
            }
            demo.times.push(t);
            demo.positions.push(p);
        }
        if demo.len() < 2 {
            return Err(format(
                None,
                "a demonstration needs at least two samples".to_owned(),
            ));
        }
        Ok(demo)
    }

    /// The CSV text: `t,x,y[,z]`, the format `read_csv` takes, with 6 fixed decimals.
    pub fn to_csv(&self) -> Vec<u8> {
        use crate::io::number::fixed;
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = vec!["t".to_owned()];
        header.extend(AXES[..D].iter().map(|s| s.to_string()));
        w.write_record(&header).expect("in-memory CSV");
        for (t, p) in self.times.iter().zip(&self.positions) {
            let mut row = vec![fixed(*t, 6)];
            row.extend(p.iter().map(|v| fixed(*v, 6)));
            w.write_record(&row).expect("in-memory CSV");
        }
        w.into_inner().expect("in-memory CSV")
    }

    /// Writes `to_csv` atomically.
    pub fn write_csv(&self, path: &Path) -> Result<(), crate::io::IoError> {
        crate::io::write_atomic(path, &self.to_csv())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_and_errors() {
        let dir = std::env::temp_dir().join(format!("simple-demo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let demo = Demonstration::new(
            vec![0.0, 0.5, 1.0],
            vec![[0.0, 1.0], [0.25, -1e-7], [1.0 / 3.0, 2.0]],
        );
        let path = dir.join("d.csv");
        demo.write_csv(&path).unwrap();
        let back = Demonstration::<2>::read_csv(&path).unwrap();
        // Six fixed decimals: each value back within half of the last one (5e-7), and a value
        // that rounds to zero is written as zero, not "-0.000000".
        assert_eq!(back.times, demo.times);
        for (b, d) in back.positions.iter().zip(&demo.positions) {
            for k in 0..2 {
                assert!((b[k] - d[k]).abs() <= 5e-7, "{b:?} vs {d:?}");
            }
        }
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .contains("0.250000,0.000000"));
        std::fs::write(&path, "t_s,x_m,y_m,extra\n0,1,2,a\n1,3,4,b\n").unwrap();
        let d = Demonstration::<2>::read_csv(&path).unwrap();
        assert_eq!(d.positions, vec![[1.0, 2.0], [3.0, 4.0]]);
        std::fs::write(&path, "t,x,y\n0,1,2\n-1,3,4\n").unwrap();
        let e = Demonstration::<2>::read_csv(&path).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("backwards"), "{e}");
        std::fs::write(&path, "t,x\n0,1\n").unwrap();
        assert!(Demonstration::<2>::read_csv(&path)
            .unwrap_err()
            .to_string()
            .contains("`y`"));
        std::fs::write(&path, "t,x,y\n0,1,nan\n1,2,3\n").unwrap();
        assert!(Demonstration::<2>::read_csv(&path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
