//! The check of a results folder (`simple check-safety`): every `safety.csv` below it, each
//! row against what the paper and the Panda bound — the spring force |K Δx| ≤ F_max and torque
//! ≤ τ_max (eq. 14, the static bound: per Cartesian direction for the authors' per-axis
//! saturation), the coupling spring ≤ its F_max, the end-effector speed ≤ 1.1 v_max outside the
//! teacher's pushes (eq. 9), a static press ≤ 1.1 F_max, and the torque *sent* within the
//! Panda's limits and 1 Nm/ms. A run whose law demanded more torque or rate than the Panda
//! gives, so that the clamp or the rate limiter acted, is a warning with the count of cycles.
//! The total wrench and its damping share are reported, not bounded: the paper bounds the
//! static force, and the damping is what makes the law passive.

use std::path::{Path, PathBuf};

use crate::control::stiffness::Saturation;
use crate::io::IoError;

/// The speed bound as a multiple of v_max (eq. 9 is a steady-state bound; 10 % for the
/// transient of a 3–4 kg arm under the paper's unit-mass damping).
pub const SPEED_FACTOR: f64 = 1.1;
/// The static contact force's bound as a multiple of F_max (friction and the foam's damping
/// in the settling press).
pub const FORCE_FACTOR: f64 = 1.1;
/// 1 Nm per ms (Franka's 1000 Nm/s).
pub const TORQUE_RATE_MAX_NM_PER_MS: f64 = 1.0;
/// Relative tolerance on the quantities the law saturates exactly (spring force and torque,
/// coupling spring, sent torque and rate): round-off and the six decimals of `safety.csv`.
pub const EXACT_TOLERANCE: f64 = 1e-6;

/// The columns the check reads.
const REQUIRED: [&str; 20] = [
    "trial",
    "run",
    "arm",
    "saturation",
    "spring_force_max_n",
    "spring_force_axis_max_n",
    "f_max_n",
    "spring_torque_max_nm",
    "spring_torque_axis_max_nm",
    "tau_max_nm",
    "coupling_spring_max_n",
    "coupling_f_max_n",
    "ee_speed_max_m_per_s",
    "v_max_m_per_s",
    "static_contact_force_n",
    "total_force_max_n",
    "total_force_damping_n",
    "torque_ratio_max",
    "torque_demand_ratio_max",
    "torque_rate_max_nm_per_ms",
];

/// One row of a `safety.csv` as read back by the check.
#[derive(Debug, Clone, serde::Deserialize)]
struct ReadRow {
    trial: Option<usize>,
    run: String,
    arm: String,
    saturation: String,
    spring_force_max_n: f64,
    spring_force_axis_max_n: f64,
    f_max_n: f64,
    spring_torque_max_nm: f64,
    spring_torque_axis_max_nm: f64,
    tau_max_nm: f64,
    coupling_spring_max_n: f64,
    coupling_f_max_n: f64,
    ee_speed_max_m_per_s: f64,
    v_max_m_per_s: f64,
    static_contact_force_n: Option<f64>,
    total_force_max_n: f64,
    total_force_damping_n: f64,
    torque_ratio_max: f64,
    torque_demand_ratio_max: f64,
    torque_clamp_cycles: Option<u64>,
    torque_rate_max_nm_per_ms: f64,
    torque_demand_rate_max_nm_per_ms: Option<f64>,
    rate_clamp_cycles: Option<u64>,
}

/// The bounds, in the order they are reported.
pub const CHECKS: [&str; 7] = [
    "spring force",
    "spring torque",
    "coupling spring",
    "end-effector speed",
    "static contact force",
    "joint torque sent",
    "torque rate sent",
];

/// The worst value of one bound over the checked runs, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Worst {
    /// The value, in the quantity's unit.
    pub value: f64,
    /// Its bound, in the same unit.
    pub bound: f64,
    /// The unit.
    pub unit: &'static str,
    /// file: trial/run/arm.
    pub at: String,
}

impl Worst {
    /// value / bound (∞ for a positive value against a zero bound).
    pub fn ratio(&self) -> f64 {
        ratio(self.value, self.bound)
    }
}

fn ratio(v: f64, b: f64) -> f64 {
    if b > 0.0 {
        v / b
    } else if v > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The result of checking some folders.
#[derive(Debug, Clone, Default)]
pub struct SafetyCheck {
    /// The `safety.csv` files read.
    pub files: Vec<PathBuf>,
    /// Rows (run × arm) checked.
    pub rows: usize,
    /// Per bound of [`CHECKS`] (same order): the worst row as a ratio to its bound, if any row
    /// has that quantity.
    pub worst: Vec<Option<Worst>>,
    /// The largest total translational force |K Δx − D ẋ| (reported, not bounded), N, with
    /// the damping force at that instant as its `bound` field's place: see `total_damping_n`.
    pub total_force: Option<Worst>,
    /// |D ẋ| at the total's worst instant, N.
    pub total_damping_n: f64,
    /// The largest joint-torque demand before the clamp, as a fraction of the Panda's limit.
    pub torque_demand: Option<Worst>,
    /// One line per row over a bound.
    pub violations: Vec<String>,
    /// Every row whose law needed the torque clamp or the rate limiter.
    pub warnings: Vec<ClampWarning>,
}

/// A run whose law demanded more than the Panda gives, so that the torque clamp or the rate
/// limiter acted: within the bounds (the torque sent was the Panda's), but worth a look.
#[derive(Debug, Clone, PartialEq)]
pub struct ClampWarning {
    /// file: trial/run/arm.
    pub at: String,
    /// Cycles in which the clamp acted.
    pub torque_cycles: u64,
    /// The largest demand, as a fraction of the Panda's limit.
    pub demand_ratio: f64,
    /// Cycles in which the rate limiter acted.
    pub rate_cycles: u64,
    /// The largest demanded step, Nm/ms.
    pub demand_rate_nm_per_ms: f64,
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
    /// A value that is not a finite, non-negative number, or an unknown saturation.
    #[error("{at}: a peak or bound is not a finite non-negative number, or the saturation is unknown")]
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

fn keep_worst(slot: &mut Option<Worst>, value: f64, bound: f64, unit: &'static str, at: &str) {
    if slot.as_ref().is_none_or(|w| ratio(value, bound) > w.ratio()) {
        *slot = Some(Worst {
            value,
            bound,
            unit,
            at: at.to_owned(),
        });
    }
}

/// One bound of one row: its value, its bound and unit, and whether it is over.
struct Measured {
    value: f64,
    bound: f64,
    unit: &'static str,
    over: bool,
}

/// The row's value of each of [`CHECKS`] (None where the row has no such quantity).
fn measure(r: &ReadRow, saturation: Saturation) -> [Option<Measured>; 7] {
    let exact = |value: f64, bound: f64, unit| Measured {
        value,
        bound,
        unit,
        over: !(value <= bound * (1.0 + EXACT_TOLERANCE)),
    };
    let factor = |value: f64, bound: f64, k: f64, unit| Measured {
        value,
        bound: k * bound,
        unit,
        over: !(ratio(value, bound) <= k),
    };
    // The per-axis saturation bounds each Cartesian component, as the authors' controller.
    let (force, torque) = match saturation {
        Saturation::PerAxis => (r.spring_force_axis_max_n, r.spring_torque_axis_max_nm),
        _ => (r.spring_force_max_n, r.spring_torque_max_nm),
    };
    [
        Some(exact(force, r.f_max_n, "N")),
        Some(exact(torque, r.tau_max_nm, "Nm")),
        // Uncoupled runs have a zero coupling spring and a zero bound: nothing to check.
        (r.coupling_f_max_n > 0.0 || r.coupling_spring_max_n > 0.0)
            .then(|| exact(r.coupling_spring_max_n, r.coupling_f_max_n, "N")),
        Some(factor(r.ee_speed_max_m_per_s, r.v_max_m_per_s, SPEED_FACTOR, "m/s")),
        r.static_contact_force_n
            .map(|f| factor(f, r.f_max_n, FORCE_FACTOR, "N")),
        Some(exact(r.torque_ratio_max, 1.0, "τ_max")),
        Some(exact(
            r.torque_rate_max_nm_per_ms,
            TORQUE_RATE_MAX_NM_PER_MS,
            "Nm/ms",
        )),
    ]
}

/// Checks every `safety.csv` below `dirs` (hidden folders skipped).
pub fn check(dirs: &[PathBuf]) -> Result<SafetyCheck, SafetyError> {
    let mut c = SafetyCheck {
        worst: vec![None; CHECKS.len()],
        ..SafetyCheck::default()
    };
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
        check_file(path, &mut c)?;
    }
    Ok(c)
}

fn check_file(path: &Path, c: &mut SafetyCheck) -> Result<(), SafetyError> {
    let csv_error = |source| SafetyError::Csv {
        path: path.to_owned(),
        source,
    };
    let mut reader = csv::Reader::from_path(path).map_err(csv_error)?;
    let headers = reader.headers().map_err(csv_error)?;
    if let Some(missing) = REQUIRED.iter().find(|c| !headers.iter().any(|h| h == **c)) {
        return Err(SafetyError::Header {
            path: path.to_owned(),
            column: missing,
        });
    }
    for row in reader.deserialize::<ReadRow>() {
        let r = row.map_err(csv_error)?;
        c.rows += 1;
        let at = format!(
            "{}: {}{}/{}",
            path.display(),
            r.trial.map_or(String::new(), |t| format!("trial {t} ")),
            r.run,
            r.arm
        );
        let values = [
            r.spring_force_max_n,
            r.spring_force_axis_max_n,
            r.f_max_n,
            r.spring_torque_max_nm,
            r.spring_torque_axis_max_nm,
            r.tau_max_nm,
            r.coupling_spring_max_n,
            r.coupling_f_max_n,
            r.ee_speed_max_m_per_s,
            r.v_max_m_per_s,
            r.static_contact_force_n.unwrap_or(0.0),
            r.total_force_max_n,
            r.total_force_damping_n,
            r.torque_ratio_max,
            r.torque_demand_ratio_max,
            r.torque_rate_max_nm_per_ms,
            r.torque_demand_rate_max_nm_per_ms.unwrap_or(0.0),
        ];
        let saturation = Saturation::from_name(&r.saturation);
        let (true, Some(saturation)) = (values.iter().all(|v| v.is_finite() && *v >= 0.0), saturation)
        else {
            return Err(SafetyError::Value {
                path: path.to_owned(),
                at,
            });
        };
        let mut over = Vec::new();
        for (k, m) in measure(&r, saturation).into_iter().enumerate() {
            let Some(m) = m else { continue };
            keep_worst(&mut c.worst[k], m.value, m.bound, m.unit, &at);
            if m.over {
                over.push(format!(
                    "{} {:.4} {} over its bound {:.4}",
                    CHECKS[k], m.value, m.unit, m.bound
                ));
            }
        }
        if c
            .total_force
            .as_ref()
            .is_none_or(|w| r.total_force_max_n > w.value)
        {
            c.total_force = Some(Worst {
                value: r.total_force_max_n,
                bound: f64::INFINITY,
                unit: "N",
                at: at.clone(),
            });
            c.total_damping_n = r.total_force_damping_n;
        }
        keep_worst(&mut c.torque_demand, r.torque_demand_ratio_max, 1.0, "τ_max", &at);
        let clamps = r.torque_clamp_cycles.unwrap_or(0);
        let rates = r.rate_clamp_cycles.unwrap_or(0);
        if clamps > 0 || rates > 0 {
            c.warnings.push(ClampWarning {
                at: at.clone(),
                torque_cycles: clamps,
                demand_ratio: r.torque_demand_ratio_max,
                rate_cycles: rates,
                demand_rate_nm_per_ms: r.torque_demand_rate_max_nm_per_ms.unwrap_or(0.0),
            });
        }
        if !over.is_empty() {
            c.violations.push(format!("{at}: {}", over.join(", ")));
        }
    }
    Ok(())
}
