//! The hand-over's repeated executions in one session, autonomous but for what the paper
//! describes between them: when the robot has come to rest (both hands and the box still,
//! nothing touching it, for `rest_s`), the person judges where the box ended, the experimenter
//! puts it back by hand, and the teacher drags both arms back to where they stood at the start
//! of the session (as seen then, not from the policy).

use nalgebra::Vector3;

use super::params::HandoverParams;
use crate::execution::{Flow, SessionResult, World};
use crate::experiment::bimanual::objects::jitter;
use crate::rng::Rng;
use crate::teacher::{Action, ActionKind, Criteria, Observation, TaskJudge, Teacher, Verdict};

/// Where the experimenter puts the box down: offset from its spot (m) and turn about z (rad).
pub(super) fn put_down(rng: &mut Rng, p: &HandoverParams) -> (Vector3<f64>, f64) {
    let off = jitter(rng, p.replace_jitter_m);
    let yaw = rng.uniform_in(-p.replace_yaw_rad, p.replace_yaw_rad);
    (off, yaw)
}

/// The hook's state while the task is repeated.
pub(super) struct Repeat<'p> {
    criteria: Criteria,
    executions: usize,
    p: &'p HandoverParams,
    spot: Vector3<f64>,
    judge: TaskJudge,
    started_s: f64,
    rest_since: Option<f64>,
    /// Where the hands were when the session started (the drag targets).
    starts: Option<[Vector3<f64>; 2]>,
    /// Per execution: how the box was put down.
    pub(super) offsets: Vec<(Vector3<f64>, f64)>,
    /// Per execution: the person's judgement.
    pub(super) verdicts: Vec<Verdict>,
    /// Session time windows of the executions, s.
    pub(super) windows: Vec<(f64, f64)>,
    /// Session time windows of the drags back to the start, s.
    pub(super) drags: Vec<(f64, f64)>,
}

impl<'p> Repeat<'p> {
    /// `executions` executions judged by `criteria`, the box put back around `spot`; the
    /// first was put down at `first`.
    pub(super) fn new(
        criteria: Criteria,
        executions: usize,
        p: &'p HandoverParams,
        spot: Vector3<f64>,
        first: (Vector3<f64>, f64),
    ) -> Repeat<'p> {
        Repeat {
            criteria,
            executions,
            p,
            spot,
            judge: TaskJudge::new(criteria, 2),
            started_s: 0.0,
            rest_since: None,
            starts: None,
            offsets: vec![first],
            verdicts: Vec::new(),
            windows: Vec::new(),
            drags: Vec::new(),
        }
    }

    /// Called after every control step.
    pub(super) fn step(
        &mut self,
        obs: &Observation,
        teacher: &mut Teacher,
        world: &mut World,
        rng: &mut Rng,
    ) -> Flow {
        let t = obs.t_s;
        let starts = *self
            .starts
            .get_or_insert([obs.hands[0].pos, obs.hands[1].pos]);
        self.judge.observe(obs);
        let dragging = teacher.end() > t;
        let still = !dragging
            && obs.hands_at_rest(0.01)
            && obs.object.is_some_and(|o| o.vel.norm() < 0.01)
            && !obs.touching.iter().any(|&c| c);
        self.rest_since = if still {
            Some(self.rest_since.unwrap_or(t))
        } else {
            None
        };
        let rested = self.rest_since.is_some_and(|s| t - s >= self.p.rest_s);
        if !rested && t - self.started_s < self.p.execution_timeout_s {
            return Flow::Continue;
        }
        self.verdicts.push(self.judge.verdict());
        self.windows.push((self.started_s, t));
        if self.verdicts.len() >= self.executions {
            return Flow::Stop;
        }
        // The box put back by hand, the arms dragged back to where they started.
        let (off, yaw) = put_down(rng, self.p);
        self.offsets.push((off, yaw));
        world.place_object(self.spot + off, yaw);
        // With a shared clock the person runs the execution again (a no-op for each arm's own
        // GGP, which re-localises as the arms are dragged back).
        world.restart_execution();
        let end = t + self.p.drag_s + self.p.drag_hold_s;
        // Up off where it rests, across above the start, and down onto it: out of the way of
        // the box being put back, and away from the path the arm was taught (§V-C: the person
        // drags "with a larger force", "into a region of space with a lower correlation").
        let up = Vector3::new(0.0, 0.0, self.p.drag_clear_m);
        for (arm, to) in starts.into_iter().enumerate() {
            let from = obs.hands[arm].pos;
            teacher.push(Action {
                arm,
                start_s: t,
                end_s: end,
                kind: ActionKind::DragTo {
                    to,
                    via: if self.p.drag_clear_m > 0.0 {
                        vec![from + up, to + up]
                    } else {
                        Vec::new()
                    },
                    travel_s: self.p.drag_s,
                },
            });
        }
        self.drags.push((t, end));
        self.judge = TaskJudge::new(self.criteria, 2);
        self.started_s = t;
        self.rest_since = None;
        Flow::Continue
    }
}

/// The smallest stiffness factor β of either arm while it was dragged, and how far the right
/// arm's time belief moved back over the first drag, s (from the session's policy records,
/// after the run: the teacher never sees them).
pub(super) fn drag_effects(
    result: &SessionResult,
    drags: &[(f64, f64)],
) -> (Option<f64>, Option<f64>) {
    let inside = |t: f64| drags.iter().any(|&(a, b)| t >= a && t <= b);
    let beta_min = result
        .betas
        .iter()
        .flatten()
        .filter(|(t, _)| inside(*t))
        .map(|&(_, b)| b)
        .fold(None, |m: Option<f64>, b| Some(m.map_or(b, |m| m.min(b))));
    let jump = drags.first().and_then(|&(a, b)| {
        let beliefs = result.time_beliefs.get(1)?;
        let before = beliefs.iter().rev().find(|(t, _)| *t <= a)?.1;
        let after = beliefs.iter().find(|(t, _)| *t >= b)?.1;
        Some(before - after)
    });
    (beta_min, jump)
}
