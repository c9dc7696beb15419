//! [`Perception`]: what a person's corrections act on. A person does not see the scene as the
//! simulation holds it: they look and decide every so often ([`Person::look_s`]), what they
//! see at a look is [`Person::reaction_s`] old, and where they see things is off by their
//! perception error ([`Person::position_sd_m`], [`Person::relative_sd_m`]). The
//! corrections ([`Correction`](super::Correction)) are stepped with these percepts only; the
//! person's hand on the plate (a spring–damper they hold, [`Teacher::wrench`]) follows the arm
//! as it is, as a grip does.
//!
//! The error: one shared offset for everything in view (where they look from), plus each
//! hand's and the object's own, drawn once for the session they watch and kept (a person's
//! constant error of where things stand; the variable error from one look to the next is
//! smaller, and left out, so that a still scene does not flicker). The own parts have the
//! standard deviation `relative_sd_m / √2` per axis, so that the offset between any two seen
//! things is off by `relative_sd_m`; the shared part makes up the rest of `position_sd_m`. A
//! change of an offset (a drift of one hand against the other) is seen without that constant
//! error, but only once it is larger than what the person tells apart
//! ([`Person::tells_apart_m`]): the corrections take their thresholds from the person
//! ([`Correction::fit`](super::Correction::fit)). Velocities, contacts and felt forces are
//! seen late but not off (a person tells that a hand moves, and which way, far more surely
//! than where it is).
//!
//! [`Teacher::wrench`]: super::Teacher::wrench

use std::collections::VecDeque;

use nalgebra::Vector3;

use super::observation::Observation;
use super::person::Person;
use crate::rng::Rng;

/// The person's eyes for the corrections of one session (see the module's text).
#[derive(Debug, Clone)]
pub struct Perception {
    person: Person,
    rng: Rng,
    /// What they saw, newest last, no older than their reaction time needs.
    memory: VecDeque<Observation>,
    /// Observations taken out of the memory, kept to be written over (no allocation per
    /// cycle once the memory is full).
    spare: Vec<Observation>,
    /// When they look next, s of session time.
    next_look_s: f64,
    /// The last percept.
    seen: Observation,
    /// The constant error of each hand (in session order) and then of the object, m.
    error: Vec<Vector3<f64>>,
    /// How many looks they have taken.
    looks: usize,
}

impl Perception {
    /// The eyes of `person`, their errors drawn from `rng`.
    pub fn new(person: Person, rng: Rng) -> Perception {
        Perception {
            person,
            rng,
            memory: VecDeque::new(),
            spare: Vec::new(),
            next_look_s: 0.0,
            seen: Observation::default(),
            error: Vec::new(),
            looks: 0,
        }
    }

    /// The person.
    pub fn person(&self) -> &Person {
        &self.person
    }

    /// How many looks they have taken so far.
    pub fn looks(&self) -> usize {
        self.looks
    }

    /// Takes in the scene as it is now (`obs`, every control cycle); at a look, returns what
    /// the person sees: the scene `reaction_s` ago (the oldest remembered instant that is at
    /// least that old, or the first one), with their perception error on every position and
    /// the time of the look. None between looks.
    pub fn look(&mut self, obs: &Observation) -> Option<&Observation> {
        let mut slot = self.spare.pop().unwrap_or_default();
        slot.copy_from(obs);
        self.memory.push_back(slot);
        let horizon = obs.t_s - self.person.reaction_s;
        while self.memory.len() > 1 && self.memory[1].t_s <= horizon + 1e-12 {
            if let Some(old) = self.memory.pop_front() {
                self.spare.push(old);
            }
        }
        if obs.t_s + 1e-12 < self.next_look_s {
            return None;
        }
        // The next look: a look period after this one (every cycle when it is 0).
        self.next_look_s = obs.t_s + self.person.look_s;
        self.looks += 1;
        self.seen.copy_from(&self.memory[0]);
        self.seen.t_s = obs.t_s;
        let items = self.seen.hands.len() + 1;
        if self.error.len() != items {
            // The first look: their errors for this session.
            let own = self.person.relative_sd_m / std::f64::consts::SQRT_2;
            let shared = (self.person.position_sd_m.powi(2) - own * own)
                .max(0.0)
                .sqrt();
            let rng = &mut self.rng;
            let mut draw = |sd: f64| Vector3::from_fn(|_, _| sd * rng.normal());
            let common = draw(shared);
            self.error = (0..items).map(|_| common + draw(own)).collect();
        }
        for (h, e) in self.seen.hands.iter_mut().zip(&self.error) {
            h.pos += e;
        }
        if let (Some(o), Some(e)) = (&mut self.seen.object, self.error.last()) {
            o.pos += e;
        }
        Some(&self.seen)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teacher::observation::two_hands_at;

    fn person(reaction_s: f64, look_s: f64, position_sd_m: f64, relative_sd_m: f64) -> Person {
        Person {
            reaction_s,
            look_s,
            position_sd_m,
            relative_sd_m,
            ..Person::default()
        }
    }

    #[test]
    fn a_look_shows_the_scene_a_reaction_time_ago_at_the_look_rate() {
        let mut eyes = Perception::new(person(0.2, 0.25, 0.0, 0.0), Rng::for_unit(1, "eyes", 0));
        let mut seen = Vec::new();
        // The left hand moves up at 0.1 m/s; stepped at 1 kHz for 1 s.
        for k in 0..=1000 {
            let t = k as f64 * 1e-3;
            let z = Vector3::new(0.0, 0.0, 0.1 * t);
            let obs = two_hands_at(t, z, Vector3::zeros(), Vector3::zeros());
            if let Some(s) = eyes.look(&obs) {
                seen.push((s.t_s, s.hands[0].pos.z));
            }
        }
        // Looks at 0, 0.25, 0.5, 0.75 and 1.0 s; each shows the hand 0.2 s before (none
        // before the start).
        assert_eq!(seen.len(), 5, "{seen:?}");
        for (t, z) in seen {
            let expected = 0.1 * (t - 0.2).max(0.0);
            assert!(
                (z - expected).abs() < 1e-9,
                "at {t} s saw {z}, not {expected}"
            );
        }
    }

    #[test]
    fn the_offset_between_the_hands_has_the_relative_error_each_position_the_absolute_both_kept() {
        let (abs, rel) = (0.008, 0.004);
        let (l, r) = (Vector3::new(0.0, -0.2, 0.1), Vector3::new(0.0, 0.2, 0.1));
        let n = 20_000;
        let (mut sum_pos, mut sum_rel) = (0.0, 0.0);
        for k in 0..n {
            // One session each: the error is drawn at its first look and then kept.
            let rng = Rng::for_unit(2, "eyes", k);
            let mut eyes = Perception::new(person(0.0, 0.0, abs, rel), rng);
            let obs = two_hands_at(0.0, l, r, Vector3::zeros());
            let first = eyes.look(&obs).expect("a look every cycle").clone();
            let later = two_hands_at(0.5, l, r, Vector3::zeros());
            let again = eyes.look(&later).expect("a look every cycle");
            assert_eq!(
                first.hands, again.hands,
                "the error is kept through the session"
            );
            sum_pos += (first.hands[0].pos.x - l.x).powi(2);
            sum_rel += ((first.hands[0].pos - first.hands[1].pos).x - (l - r).x).powi(2);
        }
        let (sd_pos, sd_rel) = ((sum_pos / n as f64).sqrt(), (sum_rel / n as f64).sqrt());
        // Standard error of an SD from n samples: SD / √(2n), 0.5 % here; 3 % allowed.
        assert!((sd_pos / abs - 1.0).abs() < 0.03, "position SD {sd_pos}");
        assert!((sd_rel / rel - 1.0).abs() < 0.03, "relative SD {sd_rel}");
    }
}
