//! The study's README row: what was measured, whichever way it came out: each method's
//! successes, restarts and their causes, the distribution of teaching times over the
//! participants, the paired t-test, and the learned policies' executions.

use super::outcome::{Method, MethodOutcome, OperatorOutcome};
use super::settings::UserTeleopConfig;
use super::ttest::PairedT;
use crate::experiment::stats::{mean_std, t_quantile};
use crate::experiment::study::ResultRow;

/// Minimum, median and maximum of `v` (sorted here), s.
fn spread(v: &[f64]) -> Option<(f64, f64, f64)> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    (n > 0).then(|| (s[0], 0.5 * (s[(n - 1) / 2] + s[n / 2]), s[n - 1]))
}

/// One method's sentence.
fn summary(xs: &[&MethodOutcome], m: Method, n: usize) -> String {
    let taught = xs.iter().filter(|x| x.taught()).count();
    let times: Vec<f64> = xs.iter().filter_map(|x| x.teaching_time_s()).collect();
    let (mean, sd) = mean_std(&times);
    let ok: usize = xs
        .iter()
        .map(|x| x.executions.iter().filter(|e| e.0).count())
        .sum();
    let execs: usize = xs.iter().map(|x| x.executions.len()).sum();
    let restarts: usize = xs.iter().map(|x| x.restarts()).sum();
    let mut causes: Vec<&str> = xs
        .iter()
        .flat_map(|x| {
            x.attempts
                .iter()
                .filter_map(|a| a.failure.map(|c| c.name()))
        })
        .collect();
    causes.sort_unstable();
    let mut counted: Vec<String> = Vec::new();
    for c in &causes {
        if !counted.iter().any(|s| s.ends_with(c)) {
            let k = causes.iter().filter(|x| *x == c).count();
            counted.push(format!("{k} {c}"));
        }
    }
    let failed: Vec<&str> = xs
        .iter()
        .filter(|x| !x.taught())
        .filter_map(|x| x.last_failure().map(|c| c.name()))
        .collect();
    let failed = if failed.is_empty() {
        String::new()
    } else {
        format!(" (never taught: {})", failed.join(", "))
    };
    let restarts = if counted.is_empty() {
        "no restart".to_owned()
    } else {
        format!("{restarts} restarts ({})", counted.join(", "))
    };
    let dist = spread(&times).map_or(String::new(), |(lo, med, hi)| {
        format!(", median {med:.1} s, range {lo:.1}–{hi:.1} s")
    });
    format!(
        "{}: {taught} of {n} taught it{failed}, {restarts}; teaching time {mean:.1} ± {sd:.1} s \
         over those{dist}; the learned policies succeeded in {ok} of {execs} executions",
        m.name()
    )
}

/// The README row.
pub fn row(
    config: &UserTeleopConfig,
    outcomes: &[OperatorOutcome],
    test: Option<PairedT>,
) -> ResultRow {
    let n = outcomes.len();
    let of = |m: Method| -> Vec<&MethodOutcome> {
        outcomes
            .iter()
            .filter_map(|o| o.methods.iter().find(|x| x.method == m))
            .collect()
    };
    let one_at_a_time = outcomes
        .iter()
        .filter(|o| o.person.attention == crate::teacher::operator::Attention::OneAtATime)
        .count();
    let faster = test.is_some_and(|t| t.mean_diff > 0.0 && t.p_one_sided < 0.05);
    let test_text = match test {
        Some(t) => {
            let half = t_quantile(0.975, t.df) * t.sd_diff / (t.n as f64).sqrt();
            format!(
                "paired t-test on teaching time (teleoperation − kinesthetic, a method never \
                 taught set to the longest successful time): mean difference {:.1} s (95 % \
                 [{:.1}, {:.1}]), t({}) = {:.2}, one-sided p (kinesthetic faster) = {:.4}, \
                 two-sided p = {:.4}, d_z = {:.2} (tests.csv)",
                t.mean_diff,
                t.mean_diff - half,
                t.mean_diff + half,
                t.df,
                t.t,
                t.p_one_sided,
                t.p_two_sided,
                t.mean_diff / t.sd_diff
            )
        }
        None => "paired t-test: not defined (fewer than two operators or no variation)".to_owned(),
    };
    let verdict = if faster {
        "Kinesthetic teaching was faster: the same person's aimed movements drag the plates at \
         what their hand and the arm's inertia and friction allow, while the mice move an \
         attractor at most 0.1 m/s, and without force feedback a one-hand-at-a-time operator \
         does not feel the box dragging the other plate."
    } else {
        "Kinesthetic teaching was NOT significantly faster here (one-sided p ≥ 0.05 or a \
         negative difference): see the per-participant times in user_teleop.csv."
    };
    let mice = config.interfaces.mice;
    ResultRow {
        what: "user_teleop (§V-D, teleoperation vs kinesthetic teaching)".to_owned(),
        ours: format!(
            "PROXY with {n} simulated participants, not human data: one person each (Fitts' law \
             movement times, reaction and choice times, scatter, attention, power law of \
             practice; {one_at_a_time} attend to one hand at a time), the same for both methods, \
             on the same session clock, safety reflex and judge; only the input differs (two \
             6-D mice at {:.2} m/s and {:.1} rad/s, or the hands on the plates with a {:.0} N \
             grip and force feedback); up to {} restarts per method: {}; {}; {test_text}. \
             {verdict}",
            mice.speed_max_m_per_s,
            mice.rate_max_rad_per_s,
            config.teacher.force_max,
            config.protocol.max_restarts,
            summary(&of(Method::Teleoperation), Method::Teleoperation, n),
            summary(&of(Method::Kinesthetic), Method::Kinesthetic, n),
        ),
        paper: "7 users: 3 of 7 failed teleoperation (self-collision or joint limit; users \
                teleoperated one arm at a time); kinesthetic teaching significantly faster \
                (paired t-test, p < 0.05); NASA-TLX: teleoperation more demanding (not \
                simulated)"
            .to_owned(),
    }
}
