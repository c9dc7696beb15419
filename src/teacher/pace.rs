//! The teacher as one person's hand ([`Teacher::with_person`]): their eyes for the
//! corrections, and their pace, which eases off past their comfort force ([`Person::pace`]).

use super::{ActionKind, Perception, Person, Teacher, UNTIL_RELEASED};
use crate::rng::Rng;

impl Teacher {
    /// This teacher as `person`'s hand: their corrections see through their eyes (the errors
    /// of which are drawn from a stream seeded from `rng`), and their paths slow down past
    /// their comfort force.
    pub fn with_person(mut self, person: Person, rng: &mut Rng) -> Teacher {
        let eyes = Rng::for_unit(rng.next_u64(), "teacher/eyes", 0);
        self.eyes = Some(Perception::new(person, eyes));
        self.person = Some(person);
        self
    }

    /// The person whose hand this is, if any.
    pub fn person(&self) -> Option<&Person> {
        self.person.as_ref()
    }

    /// Takes the person's eyes out of the teacher, for the caller that steps the corrections
    /// with what they see (None: the teacher has no person, and the corrections see the
    /// scene as it is, every cycle).
    pub fn take_eyes(&mut self) -> Option<Perception> {
        self.eyes.take()
    }

    /// When the last demonstration of the script ends, as planned and as far as the person
    /// has slowed down so far, s (None: the script has none).
    pub fn demonstration_end(&self) -> Option<f64> {
        self.script
            .iter()
            .filter(|a| matches!(a.kind, ActionKind::Demonstrate { .. }))
            .map(|a| a.end_s)
            .reduce(f64::max)
    }

    /// Moves the person's plan on to time `t`: if their paths needed more than their comfort
    /// force in the last step, everything they had planned (the paths, the gripper button, a
    /// squeeze) slips by the time they lost (`dt · (1 − pace)`); what they do in reaction to
    /// what they see (a hold, a press) is not planned and does not slip.
    pub(super) fn keep_pace(&mut self, t: f64) {
        let Some(person) = self.person else {
            return;
        };
        let last = match self.pace_t {
            Some(last) if t > last => last,
            Some(_) => return,
            None => {
                self.pace_t = Some(t);
                return;
            }
        };
        self.pace_t = Some(t);
        self.path_force_n = [self.path_force_n[1], 0.0];
        let slip = (t - last) * (1.0 - person.pace(self.path_force_n[0]));
        if slip <= 0.0 {
            return;
        }
        for (a, behind) in self.script.iter_mut().zip(&mut self.behind_s) {
            let path = matches!(
                a.kind,
                ActionKind::Demonstrate { .. } | ActionKind::DragTo { .. }
            );
            let planned = path
                || matches!(
                    a.kind,
                    ActionKind::Gripper { .. } | ActionKind::Squeeze { .. }
                );
            if !planned || a.end_s >= UNTIL_RELEASED {
                continue;
            }
            if a.start_s > last {
                a.start_s += slip;
                a.end_s += slip;
            } else if last < a.end_s {
                a.end_s += slip;
                if path {
                    *behind += slip;
                }
            }
        }
    }
}
