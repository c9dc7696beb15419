//! One simulated person, the same whatever they teach with: how fast they aim a movement
//! (Fitts' law), how late they see (reaction time) and how long they take to choose the next
//! step (Hick–Hyman), how far their movements scatter (motor noise), whether they attend to
//! both hands or one at a time, how fast they learn across attempts (the power law of
//! practice), and how small a change of a felt force they notice. [`PersonRanges`] draws one
//! from stated ranges; [`Person::practised`] is the same person after some attempts.
//!
//! The traits are the person's, not the interface's: a study gives the same [`Person`] to
//! every method it compares, and only the interface (a rate device, or their hands on the
//! plates) differs. Where a range comes from the literature, its source is named at the field;
//! where it is ours, it says so.

use crate::rng::Rng;

/// Which hands the person moves at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attention {
    /// Both hands at once.
    Both,
    /// One hand at a time (the paper observed users teleoperating this way, §V-D).
    OneAtATime,
}

impl Attention {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Attention::Both => "both",
            Attention::OneAtATime => "one_at_a_time",
        }
    }
}

/// What one person brings to any teaching method (their first attempt's values: see
/// [`Person::practised`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Person {
    /// Fitts' law intercept a, s: an aimed movement of length D to a target of width W takes
    /// a + b·log2(D/W + 1) (the Shannon form, MacKenzie 1992).
    pub fitts_a_s: f64,
    /// Fitts' law slope b, s/bit.
    pub fitts_b_s_per_bit: f64,
    /// Visual reaction time, s: what they act on is this old (they see the scene this late).
    pub reaction_s: f64,
    /// Hick–Hyman slope, s/bit: before each new step they choose among the hands they will
    /// move, log2(n + 1) bits (Hick 1952, Hyman 1953).
    pub choice_s_per_bit: f64,
    /// Endpoint scatter as a multiple of what Fitts' law assumes (effective width W_e =
    /// 4.133 σ equal to W, MacKenzie 1992): 1 lands within the target about as often as the
    /// law's participants; more is careless, less careful.
    pub scatter: f64,
    /// Both hands at once, or one at a time.
    pub attention: Attention,
    /// One at a time: they change hands after at most this long on one, s.
    pub dwell_s: f64,
    /// Exponent α of the power law of practice (Newell & Rosenbloom 1981): at their N-th
    /// attempt with a method, their movement and choice times are N^−α of the first's.
    pub learning_exponent: f64,
    /// The smallest change of a felt force they notice, as a fraction of the force (the
    /// Weber fraction for force).
    pub force_jnd: f64,
    /// A step counts as reached when they see the hand within this distance of it, m.
    pub tolerance_m: f64,
    /// ... and within this angle of its orientation, rad.
    pub tolerance_rad: f64,
    /// A carried object counts as there when they see its centre within this of where they
    /// want it, m.
    pub object_tolerance_m: f64,
    /// The standard deviation of where they see a hand or an object, per axis, at one look,
    /// m (0: exactly).
    #[serde(default)]
    pub position_sd_m: f64,
    /// The standard deviation of the offset they see between two things in view (the two
    /// hands, a hand and the object), per axis, at one look, m: an error shared by
    /// everything they see (where they look from) cancels in it; where this is more than √2
    /// times `position_sd_m`, nothing is shared and each position's error is this / √2
    /// (0: exactly).
    #[serde(default)]
    pub relative_sd_m: f64,
    /// How often they look and decide, s between decisions (0: every control cycle).
    #[serde(default)]
    pub look_s: f64,
    /// The force they keep to on their own path: past it they slow down, N (None: they keep
    /// their pace, whatever they feel).
    #[serde(default)]
    pub comfort_force_n: Option<f64>,
}

impl Default for Person {
    /// A quick, careful, attentive person who does not learn: a 0.1 s/bit hand (Fitts' 10
    /// bits/s), no delay, Fitts' own scatter, both hands.
    fn default() -> Person {
        Person {
            fitts_a_s: 0.05,
            fitts_b_s_per_bit: 0.1,
            reaction_s: 0.0,
            choice_s_per_bit: 0.0,
            scatter: 1.0,
            attention: Attention::Both,
            dwell_s: 2.0,
            learning_exponent: 0.0,
            force_jnd: 0.07,
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
            object_tolerance_m: 0.03,
            position_sd_m: 0.0,
            relative_sd_m: 0.0,
            look_s: 0.0,
            comfort_force_n: None,
        }
    }
}

/// A difference a person tells from none at one look is this many standard deviations of
/// their seen offset (2: one look shows it the right way round 98 % of the time, Φ(2); our
/// choice of criterion).
pub const TELLS_APART_SD: f64 = 2.0;

/// The ratio of the effective target width to the endpoints' standard deviation that Fitts'
/// law takes (W_e = 4.133 σ: 96 % of endpoints within the width, MacKenzie 1992).
pub const FITTS_WIDTH_PER_SD: f64 = 4.133;

impl Person {
    /// The same person at their attempt number `attempt` (1: the first) with a method they
    /// had already practised `prior` attempts: movement and choice times scaled by
    /// (prior + attempt)^−α (the power law of practice). Reaction time (a nervous system's
    /// latency) and scatter (set by the speed–accuracy trade-off) are kept.
    pub fn practised(&self, prior: f64, attempt: usize) -> Person {
        let n = (prior + attempt.max(1) as f64).max(1.0);
        let f = n.powf(-self.learning_exponent);
        Person {
            fitts_a_s: self.fitts_a_s * f,
            fitts_b_s_per_bit: self.fitts_b_s_per_bit * f,
            choice_s_per_bit: self.choice_s_per_bit * f,
            ..*self
        }
    }

    /// Fitts' movement time for a distance `d` to a target of half-width `tol` (the same
    /// units), s.
    pub fn movement_time(&self, d: f64, tol: f64) -> f64 {
        let w = 2.0 * tol.max(1e-9);
        self.fitts_a_s + self.fitts_b_s_per_bit * (d.max(0.0) / w + 1.0).log2()
    }

    /// The standard deviation of a movement's endpoint on each axis when aiming at a target
    /// of half-width `tol`: W_e / 4.133 with W_e = scatter × 2 tol.
    pub fn endpoint_sd(&self, tol: f64) -> f64 {
        self.scatter * 2.0 * tol / FITTS_WIDTH_PER_SD
    }

    /// The time to choose the next step when `hands` hands are to move, s (Hick–Hyman).
    pub fn choice_time(&self, hands: usize) -> f64 {
        self.choice_s_per_bit * ((hands + 1) as f64).log2()
    }

    /// The smallest difference of two distances (or of an offset from none) they tell apart
    /// at one look, m: [`TELLS_APART_SD`] standard deviations of their relative error; at
    /// least `floor_m`, what the task itself lets pass.
    pub fn tells_apart_m(&self, floor_m: f64) -> f64 {
        (TELLS_APART_SD * self.relative_sd_m).max(floor_m)
    }

    /// How fast they go on along their own path when their hand needs `force_n` to keep it
    /// there: 1 up to their comfort force, then slower, linearly down to
    /// [`SLOWEST_PACE`] at [`PACE_STOP_RATIO`] times it (our choice of shape: a person eases
    /// off as the arm resists, and never stops altogether while they mean to go on).
    pub fn pace(&self, force_n: f64) -> f64 {
        match self.comfort_force_n {
            Some(c) if force_n > c => {
                let over = (force_n - c) / (c * (PACE_STOP_RATIO - 1.0)).max(1e-9);
                (1.0 - over).max(SLOWEST_PACE)
            }
            _ => 1.0,
        }
    }
}

/// The slowest pace a person keeps while the arm resists, as a fraction of their own (our
/// choice).
pub const SLOWEST_PACE: f64 = 0.1;

/// At this multiple of their comfort force they go at [`SLOWEST_PACE`] (our choice).
pub const PACE_STOP_RATIO: f64 = 1.5;

/// The ranges a population's persons are drawn from, uniformly and each from a seeded stream
/// (the `people` section of a study's configuration).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PersonRanges {
    /// Fitts' intercept a, s (0–0.1, our choice: a small intercept, the reaction time being
    /// modelled on its own).
    pub fitts_a_s: [f64; 2],
    /// Fitts' slope b, s/bit (0.08–0.16: index of performance 6–12 bits/s around the
    /// 10 bits/s of Fitts' 1954 tapping task; MacKenzie 1992 reviews the range).
    pub fitts_b_s_per_bit: [f64; 2],
    /// Visual reaction time, s (0.18–0.30: simple visual reaction times of adults, Welford
    /// 1980, "Reaction Times", are about 0.2 s, longer with age and inattention).
    pub reaction_s: [f64; 2],
    /// Hick–Hyman slope, s/bit (0.1–0.2: Hick 1952 and Hyman 1953 measured about 0.15 s per
    /// bit of choice).
    pub choice_s_per_bit: [f64; 2],
    /// Endpoint scatter as a multiple of Fitts' (0.8–1.6, our choice: from a little more
    /// careful than the law's participants to half again as sloppy).
    pub scatter: [f64; 2],
    /// Probability that a person attends to one hand at a time (0.5, our choice: the paper
    /// says its users "tend to" teleoperate one arm at a time, §V-D).
    pub one_at_a_time_probability: f64,
    /// One at a time: longest stay on one hand, s (1–4, our choice).
    pub dwell_s: [f64; 2],
    /// Power-law-of-practice exponent α (0.2–0.5: Newell & Rosenbloom 1981 fit the law
    /// across perceptual-motor and cognitive tasks; the range is our choice within theirs).
    pub learning_exponent: [f64; 2],
    /// Weber fraction for a felt force (0.05–0.10: just-noticeable differences of force of
    /// 5–10 %, Jones 1989; Pang, Tan & Durlach 1991).
    pub force_jnd: [f64; 2],
    /// A step counts as reached within this of it, m (1 cm, our choice: by eye, beside the
    /// robot).
    pub tolerance_m: f64,
    /// ... and this angle, rad (0.1, our choice).
    pub tolerance_rad: f64,
    /// A carried object counts as there within this, m (3 cm: by eye, on a 30 × 40 cm box).
    pub object_tolerance_m: f64,
    /// Where they see a hand or an object, SD per axis at one look, m (0.003–0.008: the
    /// variable error of localising a seen target at arm's length is a few millimetres
    /// across the line of sight and larger along it, van Beers, Sittig & Denier van der Gon
    /// 1999, J. Neurophysiol. 81:1355; the range is our choice within it).
    #[serde(default = "default_position_sd")]
    pub position_sd_m: [f64; 2],
    /// The offset they see between two things in view, SD per axis at one look, m
    /// (0.002–0.006: for plates 0.3–0.4 m apart, 0.5–2 % of their separation; judgements of
    /// the relative position of widely separated features follow Weber's law with fractions
    /// of about that size, Burbeck 1987, Vision Res. 27:417; the range is our choice).
    #[serde(default = "default_relative_sd")]
    pub relative_sd_m: [f64; 2],
    /// Time between their decisions, s (0.2–0.4: manual tracking proceeds by discrete
    /// corrections about two to three times a second, Craik 1947, Br. J. Psychol. 38:56; the
    /// psychological refractory period, Welford 1952, keeps a second decision at least
    /// 0.2–0.3 s after a first; the range is our choice).
    #[serde(default = "default_look")]
    pub look_s: [f64; 2],
    /// The force they keep to on their own path before they slow down, N (15–30: our
    /// choice, below the 50 N a hand applies at most, `teacher.force_max_n`; people guiding
    /// an arm by hand ease off as it resists rather than push to their limit).
    #[serde(default = "default_comfort")]
    pub comfort_force_n: [f64; 2],
    /// The person of earlier versions, as a control: they see exactly, at once and every
    /// control cycle, and keep their pace whatever they feel (false: the person drawn
    /// from the ranges above).
    #[serde(default)]
    pub ideal: bool,
}

fn default_position_sd() -> [f64; 2] {
    [0.003, 0.008]
}

fn default_relative_sd() -> [f64; 2] {
    [0.002, 0.006]
}

fn default_look() -> [f64; 2] {
    [0.2, 0.4]
}

fn default_comfort() -> [f64; 2] {
    [15.0, 30.0]
}

impl Default for PersonRanges {
    fn default() -> PersonRanges {
        PersonRanges {
            fitts_a_s: [0.0, 0.1],
            fitts_b_s_per_bit: [0.08, 0.16],
            reaction_s: [0.18, 0.30],
            choice_s_per_bit: [0.1, 0.2],
            scatter: [0.8, 1.6],
            one_at_a_time_probability: 0.5,
            dwell_s: [1.0, 4.0],
            learning_exponent: [0.2, 0.5],
            force_jnd: [0.05, 0.10],
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
            object_tolerance_m: 0.03,
            position_sd_m: default_position_sd(),
            relative_sd_m: default_relative_sd(),
            look_s: default_look(),
            comfort_force_n: default_comfort(),
            ideal: false,
        }
    }
}

impl PersonRanges {
    /// A person drawn from `rng`, in a fixed order (so that adding a trait at the end keeps
    /// the earlier ones).
    pub fn draw(&self, rng: &mut Rng) -> Person {
        let mut u = |r: [f64; 2]| rng.uniform_in(r[0], r[1]);
        let fitts_a_s = u(self.fitts_a_s);
        let fitts_b_s_per_bit = u(self.fitts_b_s_per_bit);
        let reaction_s = u(self.reaction_s);
        let choice_s_per_bit = u(self.choice_s_per_bit);
        let scatter = u(self.scatter);
        let dwell_s = u(self.dwell_s);
        let learning_exponent = u(self.learning_exponent);
        let force_jnd = u(self.force_jnd);
        let attention = if rng.uniform() < self.one_at_a_time_probability {
            Attention::OneAtATime
        } else {
            Attention::Both
        };
        // Drawn after the earlier traits, so that those stay what they were.
        let mut u = |r: [f64; 2]| rng.uniform_in(r[0], r[1]);
        let (position_sd_m, relative_sd_m) = (u(self.position_sd_m), u(self.relative_sd_m));
        let (look_s, comfort) = (u(self.look_s), u(self.comfort_force_n));
        let ideal = self.ideal;
        Person {
            fitts_a_s,
            fitts_b_s_per_bit,
            reaction_s,
            choice_s_per_bit,
            scatter,
            attention,
            dwell_s,
            learning_exponent,
            force_jnd,
            tolerance_m: self.tolerance_m,
            tolerance_rad: self.tolerance_rad,
            object_tolerance_m: self.object_tolerance_m,
            position_sd_m: if ideal { 0.0 } else { position_sd_m },
            relative_sd_m: if ideal { 0.0 } else { relative_sd_m },
            look_s: if ideal { 0.0 } else { look_s },
            comfort_force_n: (!ideal).then_some(comfort),
        }
    }

    /// The person a study's trial or teacher gets: drawn from `rng` (always, so that what is
    /// drawn after does not depend on it), None with `ideal` (the ideal observer).
    pub fn draw_person(&self, rng: &mut Rng) -> Option<Person> {
        let person = self.draw(rng);
        (!self.ideal).then_some(person)
    }

    /// Whether the ranges are valid: each [lo, hi] finite, non-negative and in order, and a
    /// positive comfort force.
    pub fn check(&self) -> Result<(), String> {
        let ranges = [
            ("position_sd_m", self.position_sd_m),
            ("relative_sd_m", self.relative_sd_m),
            ("look_s", self.look_s),
            ("comfort_force_n", self.comfort_force_n),
            ("reaction_s", self.reaction_s),
        ];
        for (name, [lo, hi]) in ranges {
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
                return Err(format!(
                    "`people.{name}` must be [lo, hi] with 0 <= lo <= hi, not [{lo}, {hi}]"
                ));
            }
        }
        if self.comfort_force_n[0] <= 0.0 {
            return Err("`people.comfort_force_n` must be positive".to_owned());
        }
        Ok(())
    }
}

/// Reads a `people` section and checks its ranges ([`PersonRanges::check`]): a bad range is
/// the configuration's error, named with its field, before any person is drawn. For
/// `#[serde(deserialize_with = ...)]`.
pub fn checked_ranges<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PersonRanges, D::Error> {
    let ranges = <PersonRanges as serde::Deserialize>::deserialize(d)?;
    ranges.check().map_err(serde::de::Error::custom)?;
    Ok(ranges)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitts_time_grows_by_b_per_doubling_and_practice_follows_the_power_law() {
        let p = Person {
            learning_exponent: 0.5,
            ..Person::default()
        };
        // D/W + 1 from 4 to 8: one bit more, b more time.
        let (t1, t2) = (p.movement_time(0.06, 0.01), p.movement_time(0.14, 0.01));
        assert!((t2 - t1 - p.fitts_b_s_per_bit).abs() < 1e-12);
        // The fourth attempt: 4^−0.5 = half the movement time, the same reaction time.
        let q = p.practised(0.0, 4);
        assert!((q.movement_time(0.14, 0.01) - 0.5 * t2).abs() < 1e-12);
        assert_eq!(q.reaction_s, p.reaction_s);
        // 96 % within the width in one dimension: 2.066 σ on each side.
        assert!((2.0 * 0.01 / p.endpoint_sd(0.01) - FITTS_WIDTH_PER_SD).abs() < 1e-12);
    }
}
