//! The hand-over's repeated executions in one session: whenever both arms have finished, the
//! experimenter records where the box ended, puts it back, and the teacher drags both arms
//! back to the start (holding the left one until the right arm has placed the box).

use nalgebra::Vector3;

use super::{HandoverParams, BOX_BODY};
use crate::execution::{Flow, Session};
use crate::experiment::bimanual::objects::{jitter, place_free_body};
use crate::rng::Rng;
use crate::teacher::{Action, ActionKind};

/// The hook's state while the task is repeated.
pub(super) struct Repeat {
    pub(super) execution: usize,
    pub(super) started_s: f64,
    /// Both arms finished at this time; the box is recorded a moment later.
    pub(super) settle_from: Option<f64>,
    pub(super) offsets: Vec<Vector3<f64>>,
    pub(super) finals: Vec<Vector3<f64>>,
    /// Session time windows of the executions, s.
    pub(super) windows: Vec<(f64, f64)>,
    pub(super) beta_min: f64,
    pub(super) dragging_until: Option<f64>,
    pub(super) belief_before: Option<f64>,
    pub(super) belief_jump: Option<f64>,
}

impl Repeat {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step(
        &mut self,
        s: &mut Session,
        t: f64,
        n: usize,
        p: &HandoverParams,
        rng: &mut Rng,
        spot: Vector3<f64>,
        starts: [Vector3<f64>; 2],
        reopen: f64,
    ) -> Flow {
        if let Some(until) = self.dragging_until {
            for i in 0..2 {
                if let Some(pl) = s.policy(i) {
                    self.beta_min = self.beta_min.min(pl.last().beta);
                }
            }
            if t >= until {
                self.dragging_until = None;
                if let (Some(b), Some(pl)) = (self.belief_before, s.policy(1)) {
                    self.belief_jump.get_or_insert(b - pl.last().time_belief);
                }
            }
        }
        let done = s.finished(0) && s.finished(1) && s.teacher.end() <= t;
        let timed_out = t - self.started_s > p.execution_timeout_s;
        match self.settle_from {
            None if done || timed_out => self.settle_from = Some(t),
            Some(from) if t - from >= 0.5 => {
                let data = &s.plant().data;
                let pos = data
                    .model()
                    .body(BOX_BODY.0)
                    .map(|b| Vector3::from(data.body_pos(b)))
                    .unwrap_or_default();
                self.finals.push(pos);
                self.windows.push((self.started_s, t));
                self.execution += 1;
                self.settle_from = None;
                if self.execution >= n {
                    return Flow::Stop;
                }
                // Put the box back and drag the arms to the start.
                let off = jitter(rng, p.replace_jitter_m);
                self.offsets.push(off);
                if place_free_body(s, BOX_BODY.1, spot + off).is_err() {
                    return Flow::Stop;
                }
                let drag_end = t + p.drag_s + p.drag_hold_s;
                self.belief_before = s.policy(1).map(|pl| pl.last().time_belief);
                s.teacher.push(Action {
                    arm: 1,
                    start_s: t,
                    end_s: drag_end,
                    kind: ActionKind::DragTo {
                        to: starts[1],
                        travel_s: p.drag_s,
                    },
                });
                // The left arm: dragged to its start and held there until the right one has
                // placed the box (the right needs `reopen` from its start, less the part
                // before it is above the box).
                s.teacher.push(Action {
                    arm: 0,
                    start_s: t,
                    end_s: drag_end + reopen + p.release_after_s,
                    kind: ActionKind::DragTo {
                        to: starts[0],
                        travel_s: p.drag_s,
                    },
                });
                self.dragging_until = Some(drag_end);
                self.started_s = t;
            }
            _ => {}
        }
        Flow::Continue
    }
}
