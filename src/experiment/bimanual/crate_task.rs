//! The crate task of §V-A and §V-B: its geometry, how a person judges it (lifted, not slipping,
//! put down upright at the place target, the plates arriving together), and the executions of a
//! trial's final policy with the crate put back by hand each time.

use nalgebra::{UnitQuaternion, Vector3};

use super::error::TaskError;
use super::objects::jitter;
use super::outcome::{ExecutionRecord, RunKind, TrialOutcome};
use super::rounds::{attempt, Attempt};
use crate::execution::SessionParams;
use crate::experiment::config::Protocol;
use crate::mujoco::Model;
use crate::policy::ArmDemo;
use crate::rng::Rng;
use crate::robot::Side;
use crate::scene::CRATE_PLACE_X;
use crate::teacher::{Correction, Criteria, Teacher};

/// How high the crate is lifted, m.
pub const CRATE_LIFT_M: f64 = 0.15;

/// The crate body and its free joint in the crate scenes.
pub const CRATE_BODY: (&str, &str) = ("crate", "crate_free");

/// Where the crate should end: at the place x on the centre line, standing on the table (its
/// centre half its height up), world frame, m.
pub fn crate_target(height_m: f64) -> Vector3<f64> {
    Vector3::new(CRATE_PLACE_X, 0.0, height_m / 2.0)
}

/// How a person judges a crate execution against `target`: both plates needed together
/// (within `step_tolerance_s`), the crate lifted at least half the task's lift.
pub fn crate_criteria(
    target: Vector3<f64>,
    protocol: &Protocol,
    step_tolerance_s: f64,
) -> Criteria {
    Criteria {
        target,
        radius_m: protocol.success_radius_m,
        tilt_max_rad: protocol.success_tilt_deg.to_radians(),
        lift_min_m: 0.5 * CRATE_LIFT_M,
        slip_max_m: protocol.slip_max_m,
        step_tolerance_s: Some(step_tolerance_s),
        arrive_m: 0.01,
    }
}

/// The plate orientation that faces the crate from side `side`: its normal (the flange z axis)
/// along ∓y for the arm on ±y.
pub fn plate_facing(side: Side) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(side.y_sign() * std::f64::consts::FRAC_PI_2, 0.0, 0.0)
}

/// Runs `policy` in a crate scene with the crate put at `crate_pos`, judged by `criteria`.
pub fn run_crate(
    model: &Model,
    params: &SessionParams,
    policy: &[ArmDemo; 2],
    (teacher, corrections): (Teacher, Vec<Box<dyn Correction>>),
    crate_pos: Vector3<f64>,
    criteria: Criteria,
) -> Result<Attempt, TaskError> {
    attempt(
        model,
        params,
        policy,
        teacher,
        corrections,
        (crate_pos, 0.0),
        criteria,
    )
}

/// The executions of a crate trial's final policy: for each, the crate put back by hand at
/// `nominal` ± `jitter_m` (from (seed, `<study>/execution`, trial, j)), one autonomous run, its
/// time series and its record against the target and `reference`.
pub struct CrateExecutions<'a> {
    /// The study's name (names the random stream).
    pub study: &'a str,
    /// The scene.
    pub model: &'a Model,
    /// The session parameters.
    pub params: &'a SessionParams,
    /// The final policy, left and right.
    pub policy: &'a [ArmDemo; 2],
    /// The crate's nominal position.
    pub nominal: Vector3<f64>,
    /// How precisely it is put back, ± m on x and y.
    pub jitter_m: f64,
    /// How a person judges an execution.
    pub criteria: Criteria,
    /// The final correction round's end position (the paper's reference).
    pub reference: Vector3<f64>,
    /// The scene's name (`SceneParams::name`), for trial 0's replay of execution 0.
    pub scene: &'a str,
}

impl CrateExecutions<'_> {
    /// Runs `size.executions` executions into `out`.
    pub fn run(&self, out: &mut TrialOutcome, size: &Protocol) -> Result<(), TaskError> {
        let trial = out.trial.trial;
        let stream = format!("{}/execution", self.study);
        for j in 0..size.executions {
            let mut rng = Rng::for_unit(size.seed, &stream, (trial * 1000 + j) as u64);
            let offset = jitter(&mut rng, self.jitter_m);
            let r = run_crate(
                self.model,
                self.params,
                self.policy,
                (Teacher::idle(), Vec::new()),
                self.nominal + offset,
                self.criteria,
            )?;
            out.execution_log(j, &r.result.log, size.time_series);
            out.safety(&format!("execution_{j}"), &r.result);
            let (name, verdict) = (format!("execution_{j}"), Some(&r.verdict));
            out.keep(&name, RunKind::Execution, self.scene, &r.result, verdict);
            if j == 0 {
                out.replay(
                    "execution_0",
                    "final policy, execution 0",
                    self.scene,
                    &r.result,
                );
            }
            out.executions.push(ExecutionRecord::new(
                (trial, j),
                (offset, 0.0),
                &r.verdict,
                self.reference.into(),
                (self.criteria.radius_m, self.criteria.tilt_max_rad),
            ));
        }
        Ok(())
    }
}
