//! `safety.csv`: the safety peaks of every run a study made (one row per run and arm, from
//! [`SafetyPeaks`] measured at every 1 kHz control cycle), and the check of a results folder
//! against the bounds: commanded torques within the Panda's limits, torque rate ≤ 1 Nm/ms,
//! end-effector speed ≤ 1.1 v_max and the impedance law's force ≤ 1.1 F_max outside the
//! teacher's pushes (`simple check-safety`).

use std::path::{Path, PathBuf};

use crate::execution::{SafetyPeaks, SessionResult};
use crate::io::csv::Fixed;
use crate::io::IoError;
use crate::robot::Side;

/// One run's peaks on one arm.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SafetyRow {
    /// The trial (or unit) it belongs to, if the study has trials.
    pub trial: Option<usize>,
    /// Which run (teaching, uncorrected, correction_1, execution_0, a check's name…).
    pub run: String,
    /// The arm.
    pub arm: Side,
    /// Its peaks.
    pub peaks: SafetyPeaks,
}

/// The rows of a run's arms.
pub fn rows(trial: Option<usize>, run: &str, peaks: &[(Side, SafetyPeaks)]) -> Vec<SafetyRow> {
    peaks
        .iter()
        .map(|(arm, peaks)| SafetyRow {
            trial,
            run: run.to_owned(),
            arm: *arm,
            peaks: *peaks,
        })
        .collect()
}

/// The rows of a session's arms.
pub fn session_rows(trial: Option<usize>, run: &str, result: &SessionResult) -> Vec<SafetyRow> {
    rows(trial, run, &result.safety)
}

crate::csv_record!(SafetyRow as r {
    "trial" => r.trial,
    "run" => r.run.as_str(),
    "arm" => r.arm.name(),
    "cycles" => r.peaks.cycles,
    "pushed_cycles" => r.peaks.pushed_cycles,
    "torque_ratio_max" => Fixed(r.peaks.torque_ratio, 6),
    "torque_rate_max_nm_per_ms" => Fixed(r.peaks.torque_rate_nm_per_ms(), 6),
    "ee_speed_max_m_per_s" => Fixed(r.peaks.ee_speed_m_per_s, 6),
    "ee_speed_max_t_s" => Fixed(r.peaks.ee_speed_t_s, 3),
    "v_max_m_per_s" => Fixed(r.peaks.v_max_m_per_s, 6),
    "policy_force_max_n" => Fixed(r.peaks.policy_force_n, 6),
    "policy_force_max_t_s" => Fixed(r.peaks.policy_force_t_s, 3),
    "f_max_n" => Fixed(r.peaks.f_max_n, 6),
    "dt_s" => Fixed(r.peaks.dt_s, 6),
});

/// Writes `dir/safety.csv`.
pub fn write(dir: &Path, rows: &[SafetyRow]) -> Result<(), IoError> {
    crate::io::csv::write(&dir.join("safety.csv"), rows)
}

/// The bounds a run is checked against, as multiples (the issue's: 1.1 v_max, 1.1 F_max).
pub const SPEED_FACTOR: f64 = 1.1;
/// See [`SPEED_FACTOR`].
pub const FORCE_FACTOR: f64 = 1.1;
/// 1 Nm per ms (Franka's 1000 Nm/s).
pub const TORQUE_RATE_MAX_NM_PER_MS: f64 = 1.0;
/// Round-off allowed on the clamped quantities (torque ratio and rate).
const SLACK: f64 = 1e-9;

/// The columns the check reads.
const REQUIRED: [&str; 9] = [
    "trial",
    "run",
    "arm",
    "torque_ratio_max",
    "torque_rate_max_nm_per_ms",
    "ee_speed_max_m_per_s",
    "v_max_m_per_s",
    "policy_force_max_n",
    "f_max_n",
];

/// One row of a `safety.csv` as read back by the check.
#[derive(Debug, Clone, serde::Deserialize)]
struct ReadRow {
    trial: Option<usize>,
    run: String,
    arm: String,
    torque_ratio_max: f64,
    torque_rate_max_nm_per_ms: f64,
    ee_speed_max_m_per_s: f64,
    v_max_m_per_s: f64,
    policy_force_max_n: f64,
    f_max_n: f64,
}

/// The worst value of one bound over the checked runs, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Worst {
    /// The value (in the quantity's unit, or a ratio).
    pub value: f64,
    /// Its bound.
    pub bound: f64,
    /// file: trial/run/arm.
    pub at: String,
}

/// The result of checking some folders.
#[derive(Debug, Clone, Default)]
pub struct SafetyCheck {
    /// The `safety.csv` files read.
    pub files: Vec<PathBuf>,
    /// Rows (run × arm) checked.
    pub rows: usize,
    /// Worst |τ|/τ_max, against 1.
    pub torque_ratio: Option<Worst>,
    /// Worst torque rate, Nm/ms, against 1.
    pub torque_rate: Option<Worst>,
    /// Worst end-effector speed as a multiple of v_max, against 1.1.
    pub speed: Option<Worst>,
    /// Worst policy force as a multiple of F_max, against 1.1.
    pub force: Option<Worst>,
    /// One line per row over a bound.
    pub violations: Vec<String>,
}

/// A `safety.csv` that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SafetyError {
    /// A file or folder could not be read.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A malformed row.
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// What the CSV reader said (with the line).
        #[source]
        source: csv::Error,
    },
    /// A header without a column the check needs.
    #[error("{path}: no column {column:?} in the header; is it a safety.csv of this tool?")]
    Header {
        /// The file.
        path: PathBuf,
        /// The first missing column.
        column: &'static str,
    },
    /// A value that is not a finite, non-negative number.
    #[error("{at}: a peak or bound is not a finite non-negative number")]
    Value {
        /// The file.
        path: PathBuf,
        /// The row.
        at: String,
    },
    /// No `safety.csv` below the folders.
    #[error("no safety.csv below {dirs}")]
    Nothing {
        /// The folders, joined.
        dirs: String,
    },
}

fn find_files(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), IoError> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| IoError::new(dir, e))?
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
        let hidden = name.as_deref().is_some_and(|n| n.starts_with('.'));
        // Symbolic links to folders are not followed (a loop would never end).
        let folder = std::fs::symlink_metadata(&p).is_ok_and(|m| m.is_dir());
        if folder && !hidden {
            find_files(&p, out)?;
        } else if name.as_deref() == Some("safety.csv") {
            out.push(p);
        }
    }
    Ok(())
}

fn keep_worst(slot: &mut Option<Worst>, value: f64, bound: f64, at: &str) {
    if slot.as_ref().is_none_or(|w| value > w.value) {
        *slot = Some(Worst {
            value,
            bound,
            at: at.to_owned(),
        });
    }
}

/// Checks every `safety.csv` below `dirs` (hidden folders skipped).
pub fn check(dirs: &[PathBuf]) -> Result<SafetyCheck, SafetyError> {
    let mut c = SafetyCheck::default();
    for d in dirs {
        find_files(d, &mut c.files)?;
    }
    if c.files.is_empty() {
        return Err(SafetyError::Nothing {
            dirs: dirs
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    for path in &c.files.clone() {
        let mut reader = csv::Reader::from_path(path).map_err(|source| SafetyError::Csv {
            path: path.clone(),
            source,
        })?;
        let headers = reader.headers().map_err(|source| SafetyError::Csv {
            path: path.clone(),
            source,
        })?;
        if let Some(missing) = REQUIRED.iter().find(|c| !headers.iter().any(|h| h == **c)) {
            return Err(SafetyError::Header {
                path: path.clone(),
                column: missing,
            });
        }
        for row in reader.deserialize::<ReadRow>() {
            let r = row.map_err(|source| SafetyError::Csv {
                path: path.clone(),
                source,
            })?;
            c.rows += 1;
            let at = format!(
                "{}: {}{}/{}",
                path.display(),
                r.trial.map_or(String::new(), |t| format!("trial {t} ")),
                r.run,
                r.arm
            );
            let values = [
                r.torque_ratio_max,
                r.torque_rate_max_nm_per_ms,
                r.ee_speed_max_m_per_s,
                r.v_max_m_per_s,
                r.policy_force_max_n,
                r.f_max_n,
            ];
            if values.iter().any(|v| !v.is_finite() || *v < 0.0) {
                return Err(SafetyError::Value {
                    path: path.clone(),
                    at: at.clone(),
                });
            }
            // A bound of 0 allows nothing above 0.
            let ratio = |v: f64, b: f64| {
                if b > 0.0 {
                    v / b
                } else if v > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                }
            };
            let speed = ratio(r.ee_speed_max_m_per_s, r.v_max_m_per_s);
            let force = ratio(r.policy_force_max_n, r.f_max_n);
            keep_worst(&mut c.torque_ratio, r.torque_ratio_max, 1.0, &at);
            keep_worst(
                &mut c.torque_rate,
                r.torque_rate_max_nm_per_ms,
                TORQUE_RATE_MAX_NM_PER_MS,
                &at,
            );
            keep_worst(&mut c.speed, speed, SPEED_FACTOR, &at);
            keep_worst(&mut c.force, force, FORCE_FACTOR, &at);
            let mut over = Vec::new();
            if !(r.torque_ratio_max <= 1.0 + SLACK) {
                over.push(format!("|τ|/τ_max = {:.4}", r.torque_ratio_max));
            }
            if !(r.torque_rate_max_nm_per_ms <= TORQUE_RATE_MAX_NM_PER_MS + SLACK) {
                over.push(format!(
                    "torque rate {:.4} Nm/ms",
                    r.torque_rate_max_nm_per_ms
                ));
            }
            if !(speed <= SPEED_FACTOR) {
                over.push(format!(
                    "speed {:.4} m/s = {:.3} v_max",
                    r.ee_speed_max_m_per_s, speed
                ));
            }
            if !(force <= FORCE_FACTOR) {
                over.push(format!(
                    "policy force {:.2} N = {:.3} F_max",
                    r.policy_force_max_n, force
                ));
            }
            if !over.is_empty() {
                c.violations.push(format!("{at}: {}", over.join(", ")));
            }
        }
    }
    Ok(c)
}
