//! The hand-over's configuration (its `task` section and defaults) and the parameters a trial
//! runs with.

use crate::execution::SessionParams;
use crate::experiment::bimanual::{BoxScene, PutBackAround, TrialConfig};
use crate::experiment::study::Plan;
use crate::teacher::HandParams;

/// The study's own parameters (the `task` section of its configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandoverTask {
    /// Height of the hand above the table when carrying, m.
    pub carry_z_m: f64,
    /// The teacher drags an arm back to the start over this time, s.
    pub drag_s: f64,
    /// ... lifting it this high above where it rests and above the start on the way, m (0.15,
    /// our choice: out of the way of the box being put back. With the authors' GGP a drag
    /// straight back, along the end of the taught path, never takes the arm further than λ_x
    /// from it: σ stays under its threshold, the belief walks back one sample per step, and
    /// the arm did nothing in the next executions, measured; 0: straight back). A
    /// configuration without this key (from before it) gets 0, as it ran.
    #[serde(default)]
    pub drag_clear_m: f64,
    /// How long the teacher keeps holding an arm at the start after dragging it there, s.
    pub drag_hold_s: f64,
    /// An execution has ended when the hands and the box have been at rest this long, s.
    pub rest_s: f64,
    /// An execution that has not ended after this long is abandoned, s.
    pub execution_timeout_s: f64,
}

impl Default for HandoverTask {
    fn default() -> HandoverTask {
        HandoverTask {
            carry_z_m: 0.15,
            drag_s: 3.0,
            drag_clear_m: 0.15,
            drag_hold_s: 1.0,
            rest_s: 3.0,
            execution_timeout_s: 90.0,
        }
    }
}

/// The study's complete configuration.
pub type HandoverConfig = TrialConfig<HandoverTask, BoxScene>;

/// The study's defaults: placing small objects, people move more slowly than when guiding a
/// crate (0.08 m/s, our choice).
pub fn default_config(plan: &Plan) -> HandoverConfig {
    let mut c = HandoverConfig::of_plan(plan);
    c.teacher.speed = 0.08;
    c
}

/// The parameters a trial runs with, resolved from its configuration.
#[derive(Debug, Clone)]
pub struct HandoverParams {
    /// The executions (coupled as configured), the box as the tracked object.
    pub session: SessionParams,
    /// The demonstrations and the correction rounds (uncoupled, each arm its own GGP).
    pub taught: SessionParams,
    /// How the simulated teacher holds the grippers.
    pub hand: HandParams,
    /// Half-width of the uniform jitter of the box's start x and y per trial, m.
    pub object_jitter_m: f64,
    /// Between executions the experimenter puts the box back within ± this, m.
    pub replace_jitter_m: f64,
    /// ... turned within ± this about z, rad.
    pub replace_yaw_rad: f64,
    /// ... around where it was taught or the nominal spot.
    pub replace_around: PutBackAround,
    /// Height of the hand above the table when carrying, m.
    pub carry_z: f64,
    /// The teacher drags an arm back to the start over this time, s.
    pub drag_s: f64,
    /// ... lifting it this high on the way, m.
    pub drag_clear_m: f64,
    /// How long the teacher keeps holding an arm at the start after dragging it, s.
    pub drag_hold_s: f64,
    /// An execution has ended when the hands and the box have been at rest this long, s.
    pub rest_s: f64,
    /// An execution that has not ended after this long is abandoned, s.
    pub execution_timeout_s: f64,
}

impl HandoverParams {
    /// From the study's configuration.
    pub fn of(c: &HandoverConfig) -> HandoverParams {
        HandoverParams {
            session: c.session(BOX_BODY.0),
            taught: c.correction_session(BOX_BODY.0),
            hand: c.teacher,
            object_jitter_m: c.scene.start_jitter_m,
            replace_jitter_m: c.scene.replace_jitter_m,
            replace_yaw_rad: c.scene.replace_yaw_deg.to_radians(),
            replace_around: c.scene.replace_around,
            carry_z: c.task.carry_z_m,
            drag_s: c.task.drag_s,
            drag_clear_m: c.task.drag_clear_m,
            drag_hold_s: c.task.drag_hold_s,
            rest_s: c.task.rest_s,
            execution_timeout_s: c.task.execution_timeout_s,
        }
    }
}

/// The paper's result (§V-C), m.
pub const PAPER_ERROR_M: (f64, f64) = (0.011, 0.008);

/// The box body and its free joint.
pub const BOX_BODY: (&str, &str) = ("box", "box_free");
