//! One run's execution phase resampled at a dataset's integer frame rate: frame k is the
//! simulation time t_k = t_first + k / fps, k = 0 … ⌊(t_last − t_first)·fps⌋, of the run's
//! execution rows (the approach to the start pose is not part of the taught or executed
//! motion). Continuous quantities are interpolated linearly between the two logged rows
//! around t_k (positions, forces, stiffness, gripper openings, joint angles), quaternions
//! by the normalised blend on the short arc; what the policy decides (σ, β, the time belief,
//! whether it drives the arm, the commanded gripper) is taken from the last row at or before
//! t_k. A run logged more slowly than the frame rate is refused: interpolating a 10 Hz log to
//! 30 fps would invent two frames in three.
//!
//! Every quaternion of an episode is sign-continuous: frame 0 as logged, then each in the
//! hemisphere of the frame before; the attractor's in the hemisphere of the arm's pose.

use crate::execution::log::{same_hemisphere, LogRow, Phase};
use crate::execution::replay::QposTrack;
use crate::execution::QposFrame;
use crate::mujoco::{JointType, Model};
use crate::robot::Side;

/// Why a run cannot be an episode (bad input).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EpisodeError {
    /// An arm has no rows in the execution phase.
    #[error("the log has no {0} arm rows in the execution phase")]
    NoArm(Side),
    /// Fewer than two rows: no rate, no motion.
    #[error("the execution phase has fewer than two logged instants")]
    TooShort,
    /// The log's rate (its slowest interval) is below the frame rate.
    #[error(
        "logged at {log_rate_hz:.1} Hz, below the export's {fps} fps: rerun with --log-rate \
         {fps} or more (--log-rate 1000 logs every control step; for a study, --set \
         protocol.log_rate_hz={fps}), or export with --fps {floor}"
    )]
    BelowFps {
        /// The log's rate, Hz (from its slowest interval).
        log_rate_hz: f64,
        /// The frame rate asked for.
        fps: u32,
        /// The largest frame rate the log allows.
        floor: u32,
    },
    /// Logged times do not increase.
    #[error("time does not increase at t = {0} s")]
    Time(f64),
    /// The scene lacks an arm's joint.
    #[error("the scene has no joint {0}")]
    NoJoint(String),
}

/// One arm at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmFrame {
    /// Tool-centre-point position (world, m) and orientation (w, x, y, z).
    pub pos: [f64; 3],
    /// See `pos`.
    pub quat: [f64; 4],
    /// The attractor (world, m) and its orientation, if logged.
    pub goal: [f64; 3],
    /// See `goal`.
    pub goal_quat: Option<[f64; 4]>,
    /// Gripper opening and commanded opening, m (None: no gripper, or not logged).
    pub gripper_m: Option<f64>,
    /// See `gripper_m`.
    pub goal_gripper_m: Option<f64>,
    /// Mean principal translational stiffness, N/m.
    pub k_lin_n_per_m: f64,
    /// The policy's σ, β and time belief (s), if a policy drives the arm.
    pub sigma: Option<f64>,
    /// See `sigma`.
    pub beta: Option<f64>,
    /// See `sigma`.
    pub time_belief_s: Option<f64>,
    /// Norm of the external force on the end-effector, N.
    pub f_ext_n: f64,
    /// The arm's seven joint angles, rad.
    pub joints: [f64; 7],
}

/// A run's execution phase at the frame rate.
#[derive(Debug, Clone, PartialEq)]
pub struct Resampled {
    /// Simulation time of each frame, s.
    pub times: Vec<f64>,
    /// Per frame, left then right.
    pub arms: Vec<[ArmFrame; 2]>,
    /// Per frame, the followed object's position (m) and orientation (w, x, y, z), if the
    /// run follows one.
    pub object: Option<Vec<[f64; 7]>>,
    /// The log's rate, Hz (median interval).
    pub log_rate_hz: f64,
}

fn lerp(a: f64, b: f64, w: f64) -> f64 {
    a + w * (b - a)
}

fn lerp3(a: [f64; 3], b: [f64; 3], w: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| lerp(a[i], b[i], w))
}

/// The normalised blend of `a` and `b` (or −b, whichever is nearer) at weight `w`.
pub fn nlerp(a: [f64; 4], b: [f64; 4], w: f64) -> [f64; 4] {
    let b = same_hemisphere(b, &a);
    let q = [0, 1, 2, 3].map(|i| lerp(a[i], b[i], w));
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if n > 1e-12 {
        q.map(|v| v / n)
    } else {
        a
    }
}

/// Logged instants this close to a frame's time are at it (the log's times are kept to
/// 1 ms, frame times are sums of floats).
const TIME_EPS_S: f64 = 1e-6;

/// The rows around `t`: the last at or before it, the next, and the blend weight.
fn around(rows: &[&LogRow], t: f64) -> (LogRow, LogRow, f64) {
    let k = rows.partition_point(|r| r.t_s <= t + TIME_EPS_S).max(1);
    let a = *rows[k - 1];
    let b = *rows.get(k).copied().unwrap_or(rows[k - 1]);
    let span = b.t_s - a.t_s;
    let w = if span > 0.0 {
        ((t - a.t_s) / span).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a, b, w)
}

/// The qpos addresses of an arm's seven joints.
fn joint_addresses(model: &Model, side: Side) -> Result<[usize; 7], EpisodeError> {
    let mut out = [0; 7];
    for (j, slot) in out.iter_mut().enumerate() {
        let name = format!("{}joint{}", side.prefix(), j + 1);
        let id = model
            .joint(&name)
            .map_err(|_| EpisodeError::NoJoint(name))?;
        *slot = model.joint_qpos_adr(id);
    }
    Ok(out)
}

/// The qpos address of the free joint of the body the log follows: the free joint whose
/// position at the first frame is the logged object's (within 1 mm), if any.
fn object_address(model: &Model, frame: &QposFrame, logged: [f64; 3]) -> Option<usize> {
    (0..model.njnt())
        .filter_map(|j| model.joint_at(j).ok())
        .filter(|&id| model.joint_type(id) == JointType::Free)
        .map(|id| model.joint_qpos_adr(id))
        .find(|&adr| {
            let p = &frame.qpos[adr..adr + 3];
            (0..3).all(|i| (p[i] - logged[i]).abs() < 1e-3)
        })
}

/// Resamples a run's execution phase at `fps`.
pub fn resample(
    model: &Model,
    log: &[LogRow],
    frames: &[QposFrame],
    fps: u32,
) -> Result<Resampled, EpisodeError> {
    let rows: Vec<Vec<&LogRow>> = Side::BOTH
        .iter()
        .map(|&s| {
            log.iter()
                .filter(|r| r.arm == s && r.phase == Phase::Execute)
                .collect()
        })
        .collect();
    for (side, r) in Side::BOTH.iter().zip(&rows) {
        if r.is_empty() {
            return Err(EpisodeError::NoArm(*side));
        }
        if let Some(w) = r.windows(2).find(|w| w[1].t_s <= w[0].t_s) {
            return Err(EpisodeError::Time(w[1].t_s));
        }
    }
    let left = &rows[0];
    if left.len() < 2 {
        return Err(EpisodeError::TooShort);
    }
    let mut dts: Vec<f64> = left.windows(2).map(|w| w[1].t_s - w[0].t_s).collect();
    dts.sort_by(f64::total_cmp);
    let log_rate_hz = 1.0 / dts[dts.len() / 2];
    // Every interval, not only the typical one, must be at most a frame: no frame is ever
    // more than one log interval from a logged row (this also bounds the frames by the rows).
    let slowest = rows
        .iter()
        .flat_map(|r| r.windows(2).map(|w| w[1].t_s - w[0].t_s))
        .fold(0.0f64, f64::max);
    if slowest > (1.0 + 1e-9) / f64::from(fps) + TIME_EPS_S {
        let rate = 1.0 / slowest;
        return Err(EpisodeError::BelowFps {
            log_rate_hz: rate,
            fps,
            floor: (rate + 1e-9).floor().max(1.0) as u32,
        });
    }
    let t_first = rows[0][0].t_s.max(rows[1][0].t_s);
    let t_last = rows[0][rows[0].len() - 1]
        .t_s
        .min(rows[1][rows[1].len() - 1].t_s);
    if t_last <= t_first {
        return Err(EpisodeError::TooShort);
    }
    let n = ((t_last - t_first) * f64::from(fps) + TIME_EPS_S).floor() as usize + 1;
    let joints = [
        joint_addresses(model, Side::Left)?,
        joint_addresses(model, Side::Right)?,
    ];
    let track = QposTrack::new(model, frames.to_vec());
    let object_adr = left[0]
        .object
        .zip(frames.first())
        .and_then(|(o, f)| object_address(model, f, o));
    let mut qpos = vec![0.0; model.nq()];
    let mut out = Resampled {
        times: Vec::with_capacity(n),
        arms: Vec::with_capacity(n),
        object: object_adr.map(|_| Vec::with_capacity(n)),
        log_rate_hz,
    };
    for k in 0..n {
        let t = t_first + k as f64 / f64::from(fps);
        track.at(t, &mut qpos);
        let arm = |i: usize| {
            let (a, b, w) = around(&rows[i], t);
            ArmFrame {
                pos: lerp3(a.pos, b.pos, w),
                quat: nlerp(a.quat, b.quat, w),
                goal: lerp3(a.goal, b.goal, w),
                goal_quat: a.goal_quat.zip(b.goal_quat).map(|(x, y)| nlerp(x, y, w)),
                gripper_m: a.gripper_m.zip(b.gripper_m).map(|(x, y)| lerp(x, y, w)),
                goal_gripper_m: a.goal_gripper_m,
                k_lin_n_per_m: lerp(a.k_lin_n_per_m, b.k_lin_n_per_m, w),
                sigma: a.sigma,
                beta: a.beta,
                time_belief_s: a.time_belief_s,
                f_ext_n: lerp(a.f_ext_n, b.f_ext_n, w),
                joints: joints[i].map(|adr| qpos[adr]),
            }
        };
        let mut pair = [arm(0), arm(1)];
        // Sign continuity: each arm's pose in the hemisphere of its previous frame, the
        // attractor in the pose's.
        for (i, f) in pair.iter_mut().enumerate() {
            if let Some(prev) = out.arms.last() {
                f.quat = same_hemisphere(f.quat, &prev[i].quat);
            }
            f.goal_quat = f.goal_quat.map(|g| same_hemisphere(g, &f.quat));
        }
        if let (Some(adr), Some(objects)) = (object_adr, out.object.as_mut()) {
            let mut o = [0.0; 7];
            o.copy_from_slice(&qpos[adr..adr + 7]);
            let q = [o[3], o[4], o[5], o[6]];
            let q = match objects.last() {
                Some(p) => same_hemisphere(q, &[p[3], p[4], p[5], p[6]]),
                None => q,
            };
            o[3..7].copy_from_slice(&q);
            objects.push(o);
        }
        out.times.push(t);
        out.arms.push(pair);
    }
    Ok(out)
}
