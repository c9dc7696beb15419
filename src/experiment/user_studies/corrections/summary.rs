//! The corrections study's figure (teaching time, work, force–time and peak force of each pair
//! by method, against the teacher's force limit), its manifest, and its README row beside the
//! paper's numbers.

use std::path::Path;

use super::config::CorrConfig;
use super::outcome::{Method, MethodOutcome, PairOutcome, PAPER};
use super::report::{at_limit, method, strength_rows, successes, MethodRow, StrengthRow};
use super::tests_rows::{comparison_rows, correlation_rows, pairs, MEASURES};
use crate::experiment::bimanual::tests_table::{self, TestRow};
use crate::experiment::plot::{Figure, Layer, Panel, BLUE, RED};
use crate::experiment::stats;
use crate::experiment::study::{FigureLink, ResultRow, StudyError, StudySummary};

/// A measure of a method's outcome, for the figure and the means.
type Measure = fn(&MethodOutcome) -> f64;

fn panel(outcomes: &[PairOutcome], title: &str, y: &str, f: Measure) -> Panel {
    let pts = |m: Method| -> Vec<(f64, f64)> {
        outcomes
            .iter()
            .filter_map(|o| method(o, m).map(|x| (o.abilities.force_max_n, f(x))))
            .collect()
    };
    let (c, r) = (pts(Method::Correct), pts(Method::Redemonstrate));
    let top = c.iter().chain(&r).map(|p| p.1).fold(0.0f64, f64::max) * 1.15;
    let (lo, hi) = c
        .iter()
        .map(|p| p.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    Panel {
        title: title.to_owned(),
        x_label: "teacher's force limit (N)".to_owned(),
        y_label: y.to_owned(),
        x_range: if lo < hi {
            (lo - 2.0, hi + 2.0)
        } else {
            (lo - 5.0, lo + 5.0)
        },
        y_range: (0.0, top.max(1e-3)),
        layers: vec![
            Layer::Points {
                points: c,
                color: RED,
                size: 3,
                label: Some("correct".to_owned()),
            },
            Layer::Points {
                points: r,
                color: BLUE,
                size: 3,
                label: Some("re-demonstrate".to_owned()),
            },
        ],
    }
}

/// The figure: per pair (three per teacher), by method, against the teacher's force limit.
fn figure(outcomes: &[PairOutcome]) -> Figure {
    Figure {
        columns: 2,
        panel_size: (380, 230),
        panels: vec![
            panel(outcomes, "hands-on time", "time (s)", |m| {
                m.effort.engaged_s
            }),
            panel(outcomes, "first touch to the task's end", "time (s)", |m| {
                m.span_s
            }),
            panel(
                outcomes,
                "work of the hands, ∫|F·v| dt",
                "work (J)",
                |m| m.effort.work_j,
            ),
            panel(
                outcomes,
                "force-time, ∫|F| dt",
                "force-time (N·s)",
                |m| m.effort.impulse_ns,
            ),
            panel(outcomes, "peak force of the hands", "force (N)", |m| {
                m.effort.peak_force_n
            }),
        ],
    }
}

/// Writes the study's files and returns its README row and figure.
pub fn finish(
    config: &CorrConfig,
    outcomes: &[PairOutcome],
    dir: &Path,
) -> Result<StudySummary, StudyError> {
    let rows: Vec<MethodRow> = outcomes
        .iter()
        .flat_map(|o| {
            o.methods.iter().map(move |m| MethodRow {
                teacher: o.teacher,
                waypoints: o.waypoints,
                abilities: o.abilities,
                control: (
                    o.control_success,
                    o.control_error_m,
                    o.control_failures.clone(),
                ),
                outcome: m.clone(),
            })
        })
        .collect();
    crate::io::csv::write(&dir.join("methods.csv"), &rows)?;
    let strength = strength_rows(outcomes);
    crate::io::csv::write(&dir.join("strength.csv"), &strength)?;
    let safety: Vec<_> = outcomes
        .iter()
        .flat_map(|o| o.safety.iter().cloned())
        .collect();
    crate::experiment::safety::write(dir, &safety)?;
    figure(outcomes).write(dir, "user_corrections")?;
    let all: Vec<&PairOutcome> = outcomes.iter().collect();
    let mut tests: Vec<TestRow> = MEASURES
        .iter()
        .flat_map(|m| comparison_rows(&all, m))
        .collect();
    tests.extend(strength.iter().flat_map(correlation_rows));
    tests_table::write(dir, &tests)?;
    let about = serde_json::json!({
        "what": "a proxy of the paper's §V-E user study with simulated teachers: not human data",
        "methods.csv": "one row per teacher × task × method, over every round of the method; hands_on_time_s: time the hands held the arms; touch_to_task_end_s: per round from the person's first touch to the task's end (the last moment a plate moved faster than 1 cm/s), the same span for both methods; work_j: ∫|F·v| dt of the hands' force on the end-effectors, both arms, at the 1 kHz cycle; force_time_ns: ∫|F| dt; peak_force_n and whether it is the hand's force limit; touched_path_m: end-effector path while held, both arms; successes of the final policy's executions (the teacher's last check first)",
        "strength.csv": "per teacher (mean over their tasks) against their force limit, for measures of correcting that are not computed from the limit: Pearson r (t-test p, Fisher-z 95 % interval), Spearman ρ (t approximation p), and the means of the teachers below and at or above the median force limit; the peak force only over teachers whose peaks stayed below their limit (teachers_excluded_at_limit)",
        "tests.csv": "per measure, re-demonstrating − correcting by pair: paired t-test (Cohen's d_z, t interval of the mean difference) and sign test (share of pairs correcting cheaper, Wilson interval); then the force-limit correlations; p one-sided for the hypothesis named in one_sided_hypothesis; empty cells where undefined",
    });
    crate::io::write_manifest_about(dir, "user_corrections", config, Some(about))?;
    Ok(StudySummary {
        rows: vec![ResultRow {
            what: "user_corrections (paper §V-E; a proxy with simulated teachers, not human data)"
                .to_owned(),
            ours: summary_text(config, outcomes, &strength),
            paper: PAPER.to_owned(),
        }],
        figures: vec![FigureLink {
            heading: "user_corrections (paper §V-E): correcting vs re-demonstrating, 12 simulated \
                      teachers × 3 tasks"
                .to_owned(),
            alt: "user_corrections".to_owned(),
            path: "user_corrections/user_corrections.png".to_owned(),
        }],
    })
}

fn mean_of(outcomes: &[&PairOutcome], m: Method, f: Measure) -> f64 {
    let v: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| method(o, m))
        .map(f)
        .collect();
    stats::mean_std(&v).0
}

/// One strength row as text: its correlation, or why there is none.
fn relation(s: &[StrengthRow], q: &str, what: &str, unit: &str) -> String {
    let Some(r) = s.iter().find(|r| r.quantity == q) else {
        return String::new();
    };
    let left = if r.excluded > 0 {
        format!(
            ", {} teachers left out whose peaks were their limit",
            r.excluded
        )
    } else {
        String::new()
    };
    if r.c.n < 3 {
        return format!(
            "{what}: too few teachers ({}) for a correlation{left}",
            r.c.n
        );
    }
    if r.c.spearman.is_nan() {
        return format!(
            "{what}: the same for every teacher ({:.2}{unit}), no relation to measure",
            r.weak
        );
    }
    format!(
        "{what}: Spearman ρ = {:.2} (p = {:.3}), Pearson r = {:.2} (95 % [{:.2}, {:.2}]), n = \
         {}{left}; weaker half {:.2}{unit}, stronger half {:.2}{unit}",
        r.c.spearman,
        r.c.spearman_p,
        r.c.pearson,
        r.c.pearson_ci.0,
        r.c.pearson_ci.1,
        r.c.n,
        r.weak,
        r.strong
    )
}

/// "k of n" pairs in which correcting cost less than re-demonstrating by `f`, and the same by
/// task.
fn cheaper_text(all: &[&PairOutcome], tasks: &[usize], f: Measure) -> String {
    let count = |o: &[&PairOutcome]| {
        let p = pairs(o, f);
        let k = p.iter().filter(|(c, r)| c < r).count();
        format!("{k} of {}", p.len())
    };
    let by: Vec<String> = tasks
        .iter()
        .map(|&k| {
            let of: Vec<&PairOutcome> = all.iter().copied().filter(|o| o.waypoints == k).collect();
            count(&of)
        })
        .collect();
    format!("{} ({})", count(all), by.join(", "))
}

fn summary_text(config: &CorrConfig, outcomes: &[PairOutcome], strength: &[StrengthRow]) -> String {
    let all: Vec<&PairOutcome> = outcomes.iter().collect();
    let n = all.len();
    let mut tasks: Vec<usize> = all.iter().map(|o| o.waypoints).collect();
    tasks.sort_unstable();
    tasks.dedup();
    let names: Vec<String> = tasks.iter().map(|k| k.to_string()).collect();
    let controls = all.iter().filter(|o| o.control_success).count();
    let control_err = stats::mean_std(&all.iter().map(|o| o.control_error_m).collect::<Vec<_>>()).0;
    let rate = |m: Method| {
        let (k, t) = all
            .iter()
            .filter_map(|o| method(o, m))
            .fold((0, 0), |(k, t), x| {
                (k + successes(x), t + x.executions.len())
            });
        format!("{k} of {t}")
    };
    let mean2 = |f: Measure| {
        (
            mean_of(&all, Method::Correct, f),
            mean_of(&all, Method::Redemonstrate, f),
        )
    };
    let hands: Measure = |m| m.effort.engaged_s;
    let span: Measure = |m| m.span_s;
    let work: Measure = |m| m.effort.work_j;
    let force_time: Measure = |m| m.effort.impulse_ns;
    let (tc, tr) = mean2(hands);
    let (sc, sr) = mean2(span);
    let (wc, wr) = mean2(work);
    let (fc, fr) = mean2(force_time);
    let (pc, pr) = mean2(|m| m.effort.peak_force_n);
    let (lc, lr) = mean2(|m| m.effort.path_m);
    let (rc, rr) = mean2(|m| m.rounds as f64);
    let limited = |m: Method| {
        all.iter()
            .filter(|o| {
                method(o, m)
                    .is_some_and(|x| at_limit(x.effort.peak_force_n, o.abilities.force_max_n))
            })
            .count()
    };
    let off = config.task.offset_m[0].hypot(config.task.offset_m[1]);
    let majority = |f: Measure| {
        let p = pairs(&all, f);
        2 * p.iter().filter(|(c, r)| c < r).count() > p.len()
    };
    // What the measures say, whichever way they come out.
    let verdict = |what: &str, f: Measure| {
        if majority(f) {
            format!("correcting was cheaper in {what} in most pairs")
        } else {
            format!("correcting was NOT cheaper in {what} in most pairs")
        }
    };
    let why = if majority(work) {
        format!(
            " Unlike the paper's users, who found corrections more physically tiring (Q4), work \
             and force–time favour correcting here: a correction steers the plates {off:.2} m \
             along the box for a few seconds against an arm whose pull SIMPLe bounds (eq. 9, 14) \
             and softens away from its demonstration (β, eq. 15), then lets go once the box is \
             up, while a new demonstration drags both arms, with their joints' friction, the whole \
             way; what a person finds tiring beyond work and force (posture, attention, an arm \
             that moves on its own) is not simulated."
        )
    } else {
        " As the paper's users found (Q4), correcting did not save physical work here.".to_owned()
    };
    let span_why = if majority(span) {
        String::new()
    } else {
        " Counted from the first touch to the task's end, a correction lasts as long as the \
         robot's execution the person corrects and watches to its end, which is about as long \
         as demonstrating the task again: the saving in hands-on time is not a saving in the \
         person's time on the task."
            .to_owned()
    };
    format!(
        "PROXY, simulated teachers, not human data. Negative control: the original policy at \
         the moved start ({off:.2} m) failed in {} of {n} pairs (box {control_err:.3} m off its \
         place). {}; {}; {}. Correcting cheaper than re-demonstrating, pairs (by {} waypoints): \
         hands-on time {}; first touch to the task's end {}; work ∫|F·v| dt {}; force–time \
         ∫|F| dt {}. Means correcting vs re-demonstrating: hands-on {tc:.1} vs {tr:.1} s, first \
         touch to task end {sc:.1} vs {sr:.1} s, work {wc:.2} vs {wr:.2} J, force–time {fc:.0} \
         vs {fr:.0} N·s, peak force {pc:.1} vs {pr:.1} N (at the hand's limit in {} and {} of \
         {n} pairs), touched path {lc:.2} vs {lr:.2} m, rounds {rc:.2} vs {rr:.2}; the final \
         policies succeeded in {} executions correcting, {} re-demonstrating (paired t and sign \
         tests in tests.csv; the three pairs of a teacher are not independent). Teacher \
         strength (force limit) vs correcting, per teacher: {}; {}; {}; {}; {}.{why}{span_why}",
        n - controls,
        verdict("hands-on time", hands),
        verdict("time from first touch to the task's end", span),
        verdict("work", work),
        names.join(", "),
        cheaper_text(&all, &tasks, hands),
        cheaper_text(&all, &tasks, span),
        cheaper_text(&all, &tasks, work),
        cheaper_text(&all, &tasks, force_time),
        limited(Method::Correct),
        limited(Method::Redemonstrate),
        rate(Method::Correct),
        rate(Method::Redemonstrate),
        relation(strength, "correction_rounds", "rounds", ""),
        relation(
            strength,
            "correction_hands_on_time_s",
            "hands-on time",
            " s"
        ),
        relation(
            strength,
            "correction_touch_to_task_end_s",
            "time on the task",
            " s"
        ),
        relation(strength, "correction_work_j", "work", " J"),
        relation(
            strength,
            "correction_peak_force_below_limit_n",
            "peak force",
            " N"
        ),
    )
}
