//! Where a unit of work spends its wall time: per thread, the seconds spent in a few phases
//! (MuJoCo's own physics, the whole control cycle, the policy, rendering), added up by
//! [`span`] guards and read by the engine around each unit ([`take`]), which writes the
//! split into `run.log`. A guard costs two clock reads (about 50 ns); a 1 ms control cycle
//! holds three (the cycle, `mj_step1`, `mj_step2`), about 0.2 % of its time.

use std::cell::Cell;
use std::time::Instant;

/// A phase of a unit's time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// `mj_step1` and `mj_step2`.
    Physics,
    /// A whole 1 kHz control cycle: the physics above, the arms' states read from MuJoCo
    /// (J, M, qfrc_bias), the law with its coupling and the safety bounds.
    Cycle,
    /// The GGP's queries of the policies (the 30 Hz step of each arm's primitive).
    Policy,
    /// Frames rendered (the videos, the environments' images).
    Render,
}

const PHASES: usize = 4;

/// The seconds a thread spent in each phase since its last [`take`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Spent {
    /// In `mj_step1` and `mj_step2`, s.
    pub physics_s: f64,
    /// In the control cycles, the physics included, s.
    pub cycle_s: f64,
    /// In the policies, s.
    pub policy_s: f64,
    /// Rendering, s.
    pub render_s: f64,
}

impl Spent {
    /// The cycle's time outside MuJoCo: the states, the law and the bounds, s.
    pub fn control_s(&self) -> f64 {
        (self.cycle_s - self.physics_s).max(0.0)
    }

    /// Of `total_s`, what no phase holds (setting up, the teacher, logging, writing), s.
    pub fn rest_s(&self, total_s: f64) -> f64 {
        (total_s - self.cycle_s - self.policy_s - self.render_s).max(0.0)
    }

    /// The sum of two splits.
    pub fn add(&self, o: &Spent) -> Spent {
        Spent {
            physics_s: self.physics_s + o.physics_s,
            cycle_s: self.cycle_s + o.cycle_s,
            policy_s: self.policy_s + o.policy_s,
            render_s: self.render_s + o.render_s,
        }
    }

    /// "physics P s, control C s, policy Q s, render R s, rest S s" of a unit of `total_s`.
    pub fn describe(&self, total_s: f64) -> String {
        format!(
            "physics {:.3} s, control {:.3} s, policy {:.3} s, render {:.3} s, rest {:.3} s",
            self.physics_s,
            self.control_s(),
            self.policy_s,
            self.render_s,
            self.rest_s(total_s)
        )
    }
}

thread_local! {
    static SPENT: Cell<[f64; PHASES]> = const { Cell::new([0.0; PHASES]) };
}

/// Adds the time until it is dropped to its phase.
#[must_use = "the span ends when the guard is dropped"]
pub struct Span {
    phase: Phase,
    start: Instant,
}

impl Drop for Span {
    fn drop(&mut self) {
        let dt = self.start.elapsed().as_secs_f64();
        SPENT.with(|s| {
            let mut v = s.get();
            v[self.phase as usize] += dt;
            s.set(v);
        });
    }
}

/// A guard timing `phase` on this thread until it is dropped.
pub fn span(phase: Phase) -> Span {
    Span {
        phase,
        start: Instant::now(),
    }
}

/// This thread's split since its last call, which starts it afresh.
pub fn take() -> Spent {
    let v = SPENT.with(|s| s.replace([0.0; PHASES]));
    Spent {
        physics_s: v[0],
        cycle_s: v[1],
        policy_s: v[2],
        render_s: v[3],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn busy(d: std::time::Duration) {
        let t = Instant::now();
        while t.elapsed() < d {
            std::hint::black_box(0u64);
        }
    }

    #[test]
    fn spans_add_to_their_phase_nested_ones_to_both_and_take_starts_afresh() {
        let _ = take();
        {
            let _cycle = span(Phase::Cycle);
            let _physics = span(Phase::Physics);
            busy(std::time::Duration::from_millis(20));
        }
        {
            let _p = span(Phase::Policy);
            busy(std::time::Duration::from_millis(10));
        }
        let s = take();
        // Each span holds at least its busy time; the nested physics lies inside the cycle.
        assert!(s.physics_s >= 0.020 && s.cycle_s >= s.physics_s, "{s:?}");
        assert!(s.policy_s >= 0.010 && s.render_s == 0.0, "{s:?}");
        assert!(s.control_s() < 0.005, "{s:?}");
        assert!((s.rest_s(s.cycle_s + s.policy_s + 1.0) - 1.0).abs() < 1e-12);
        // Another thread's spans are its own.
        std::thread::spawn(|| {
            let _r = span(Phase::Render);
            busy(std::time::Duration::from_millis(5));
        })
        .join()
        .unwrap();
        assert_eq!(take(), Spent::default());
    }
}
