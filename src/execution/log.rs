//! The session's time series, typed until written: one [`LogRow`] per arm and logged instant,
//! in the world frame, kept at the resolution it is recorded with (time 1 ms, positions and
//! gripper 0.1 mm, quaternions 1e-4, stiffness 0.1 N/m, σ, β and time belief 1e-3, force
//! 0.1 N), so that the CSV, the figures and any later reader see the same numbers. The CSV
//! schemas ([`FullRow`] for `trajectory.csv`, [`SeriesRow`] for the studies' per-execution
//! series) write the header with units and the cells from one declaration each.
//!
//! Quaternions are sign-continuous along a log: q and −q are one rotation, and normalising
//! each row to w ≥ 0 flips the sign between rows whenever w crosses 0 (a Panda hand pointing
//! down has w ≈ 0), which a learner reading the columns would see as a jump of about 2. So
//! each arm's first row has w ≥ 0 and every later row is in the hemisphere of the one before
//! (`Logger::continuous`); the attractor's orientation is in the hemisphere of the pose's.

use crate::io::csv::Fixed;
use crate::io::number::fixed;
use crate::robot::Side;

/// What the session was doing when a row was logged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Moving to the demonstrations' start poses before executing.
    Approach,
    /// Executing, teaching or correcting.
    Execute,
}

impl Phase {
    /// The CSV cell.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Approach => "approach",
            Phase::Execute => "execute",
        }
    }
}

/// `v` at the resolution of `decimals` decimals, exactly as [`fixed`] writes it.
pub fn at_resolution(v: f64, decimals: usize) -> f64 {
    if v.is_finite() {
        fixed(v, decimals).parse().unwrap_or(v)
    } else {
        v
    }
}

/// One arm at one logged instant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LogRow {
    /// Simulation time, s.
    pub t_s: f64,
    /// Which arm.
    pub arm: Side,
    /// Tool-centre-point position, m.
    pub pos: [f64; 3],
    /// Tool-centre-point orientation, w, x, y, z: w ≥ 0 on the arm's first row of a run, then
    /// in the hemisphere of its previous row (sign-continuous; see the module doc).
    pub quat: [f64; 4],
    /// The attractor, m.
    pub goal: [f64; 3],
    /// The attractor's orientation, w, x, y, z, in the hemisphere of `quat`; None in logs
    /// written before it was logged.
    #[serde(default)]
    pub goal_quat: Option<[f64; 4]>,
    /// The mean principal translational stiffness in effect, N/m.
    pub k_lin_n_per_m: f64,
    /// The policy's σ, β (eq. 15) and time belief (s); None while taught or without a policy.
    pub sigma: Option<f64>,
    /// Eq. 15's stiffness factor.
    pub beta: Option<f64>,
    /// The time belief, s.
    pub time_belief_s: Option<f64>,
    /// Norm of the external force on the end-effector (the teacher's hand and contacts), N.
    pub f_ext_n: f64,
    /// Gripper opening, m, for an arm with a gripper.
    pub gripper_m: Option<f64>,
    /// The commanded gripper opening, m, for an arm with a gripper (None also in logs written
    /// before it was logged).
    #[serde(default)]
    pub goal_gripper_m: Option<f64>,
    /// What the session was doing.
    pub phase: Phase,
    /// The followed object's position, m, if the session follows one.
    pub object: Option<[f64; 3]>,
}

impl LogRow {
    /// Rounds every quantity to the resolution it is logged with (see the module doc).
    pub fn quantized(mut self) -> LogRow {
        let q = at_resolution;
        self.t_s = q(self.t_s, 3);
        self.pos = self.pos.map(|v| q(v, 4));
        self.quat = self.quat.map(|v| q(v, 4));
        self.goal = self.goal.map(|v| q(v, 4));
        self.goal_quat = self.goal_quat.map(|g| g.map(|v| q(v, 4)));
        self.k_lin_n_per_m = q(self.k_lin_n_per_m, 1);
        self.sigma = self.sigma.map(|v| q(v, 3));
        self.beta = self.beta.map(|v| q(v, 3));
        self.time_belief_s = self.time_belief_s.map(|v| q(v, 3));
        self.f_ext_n = q(self.f_ext_n, 1);
        self.gripper_m = self.gripper_m.map(|v| q(v, 4));
        self.goal_gripper_m = self.goal_gripper_m.map(|v| q(v, 4));
        self.object = self.object.map(|o| o.map(|v| q(v, 4)));
        self
    }

    /// One coordinate of the object, if followed.
    fn object_at(&self, k: usize) -> Option<Fixed> {
        self.object.map(|o| Fixed(o[k], 4))
    }

    /// One coordinate of the attractor's orientation, if logged.
    fn goal_quat_at(&self, k: usize) -> Option<Fixed> {
        self.goal_quat.map(|q| Fixed(q[k], 4))
    }
}

/// `q` or −q, whichever is in the hemisphere of `reference` (q · reference ≥ 0).
pub fn same_hemisphere(q: [f64; 4], reference: &[f64; 4]) -> [f64; 4] {
    let dot: f64 = (0..4).map(|k| q[k] * reference[k]).sum();
    if dot < 0.0 {
        q.map(|v| -v)
    } else {
        q
    }
}

/// A row of `trajectory.csv`: everything logged. The object columns are empty when the
/// session follows no object, so every trajectory has the same columns.
pub struct FullRow<'a>(pub &'a LogRow);

crate::csv_record!(FullRow<'_> as r {
    "t_s" => Fixed(r.0.t_s, 3),
    "arm" => r.0.arm.name(),
    "x_m" => Fixed(r.0.pos[0], 4),
    "y_m" => Fixed(r.0.pos[1], 4),
    "z_m" => Fixed(r.0.pos[2], 4),
    "qw" => Fixed(r.0.quat[0], 4),
    "qx" => Fixed(r.0.quat[1], 4),
    "qy" => Fixed(r.0.quat[2], 4),
    "qz" => Fixed(r.0.quat[3], 4),
    "goal_x_m" => Fixed(r.0.goal[0], 4),
    "goal_y_m" => Fixed(r.0.goal[1], 4),
    "goal_z_m" => Fixed(r.0.goal[2], 4),
    "goal_qw" => r.0.goal_quat_at(0),
    "goal_qx" => r.0.goal_quat_at(1),
    "goal_qy" => r.0.goal_quat_at(2),
    "goal_qz" => r.0.goal_quat_at(3),
    "k_lin_n_per_m" => Fixed(r.0.k_lin_n_per_m, 1),
    "sigma" => r.0.sigma.map(|v| Fixed(v, 3)),
    "beta" => r.0.beta.map(|v| Fixed(v, 3)),
    "time_belief_s" => r.0.time_belief_s.map(|v| Fixed(v, 3)),
    "f_ext_n" => Fixed(r.0.f_ext_n, 1),
    "gripper_m" => r.0.gripper_m.map(|v| Fixed(v, 4)),
    "goal_gripper_m" => r.0.goal_gripper_m.map(|v| Fixed(v, 4)),
    "phase" => r.0.phase.name(),
    "object_x_m" => r.0.object_at(0),
    "object_y_m" => r.0.object_at(1),
    "object_z_m" => r.0.object_at(2),
});

/// The columns of [`FullRow`] that older `trajectory.csv` files lack (read as missing).
pub const FULL_ROW_ADDED: &[&str] = &["goal_qw", "goal_qx", "goal_qy", "goal_qz", "goal_gripper_m"];

/// A row of a study's per-execution series: the pose without its orientation, the attractor,
/// stiffness, β, time belief, force, gripper, phase and the object.
pub struct SeriesRow<'a>(pub &'a LogRow);

crate::csv_record!(SeriesRow<'_> as r {
    "t_s" => Fixed(r.0.t_s, 3),
    "arm" => r.0.arm.name(),
    "x_m" => Fixed(r.0.pos[0], 4),
    "y_m" => Fixed(r.0.pos[1], 4),
    "z_m" => Fixed(r.0.pos[2], 4),
    "goal_x_m" => Fixed(r.0.goal[0], 4),
    "goal_y_m" => Fixed(r.0.goal[1], 4),
    "goal_z_m" => Fixed(r.0.goal[2], 4),
    "k_lin_n_per_m" => Fixed(r.0.k_lin_n_per_m, 1),
    "beta" => r.0.beta.map(|v| Fixed(v, 3)),
    "time_belief_s" => r.0.time_belief_s.map(|v| Fixed(v, 3)),
    "f_ext_n" => Fixed(r.0.f_ext_n, 1),
    "gripper_m" => r.0.gripper_m.map(|v| Fixed(v, 4)),
    "phase" => r.0.phase.name(),
    "object_x_m" => r.0.object_at(0),
    "object_y_m" => r.0.object_at(1),
    "object_z_m" => r.0.object_at(2),
});

/// The CSV of `rows` as `trajectory.csv`.
pub fn trajectory_csv(rows: &[LogRow]) -> Vec<u8> {
    let view: Vec<FullRow> = rows.iter().map(FullRow).collect();
    crate::io::csv::to_bytes(&view)
}

/// The CSV of the execution phase of `rows` as a study's series.
pub fn series_csv(rows: &[LogRow]) -> Vec<u8> {
    let view: Vec<SeriesRow> = rows
        .iter()
        .filter(|r| r.phase != Phase::Approach)
        .map(SeriesRow)
        .collect();
    crate::io::csv::to_bytes(&view)
}
