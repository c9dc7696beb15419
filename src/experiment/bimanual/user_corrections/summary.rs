//! The corrections study's figure (teaching time, work, force–time and peak force of each pair
//! by method, against the teacher's force limit), its manifest, and its README row beside the
//! paper's numbers.

use std::path::Path;

use super::report::{method, strength_rows, successes, MethodRow, StrengthRow};
use super::{CorrConfig, Method, MethodOutcome, PairOutcome, PAPER};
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
        panel_size: (380, 250),
        panels: vec![
            panel(outcomes, "teaching time (hands on)", "time (s)", |m| {
                m.effort.engaged_s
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
    let about = serde_json::json!({
        "what": "a proxy of the paper's §V-E user study with simulated teachers: not human data",
        "methods.csv": "one row per teacher × task × method; teaching_time_s: time the hands held the arms, over every round; work_j: ∫|F·v| dt of the hands' force on the end-effectors, both arms, at the 1 kHz cycle; force_time_ns: ∫|F| dt; peak_force_n; touched_path_m: end-effector path while held, both arms; successes of the final policy's executions (the teacher's last check first)",
        "strength.csv": "per teacher (mean over their tasks) against their force limit: Pearson r (t-test p, Fisher-z 95 % interval), Spearman ρ (t approximation p), and the means of the teachers below and at or above the median force limit",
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

/// Pairs in which correcting cost less than re-demonstrating by `f`.
fn cheaper(outcomes: &[&PairOutcome], f: Measure) -> usize {
    outcomes
        .iter()
        .filter(
            |o| match (method(o, Method::Correct), method(o, Method::Redemonstrate)) {
                (Some(c), Some(r)) => f(c) < f(r),
                _ => false,
            },
        )
        .count()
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
    if r.c.n < 3 {
        return format!("{what}: too few teachers ({}) for a correlation", r.c.n);
    }
    if r.c.spearman.is_nan() {
        return format!(
            "{what}: the same for every teacher ({:.2}{unit}), no relation to measure",
            r.weak
        );
    }
    format!(
        "{what}: Spearman ρ = {:.2} (p = {:.3}), Pearson r = {:.2} (95 % [{:.2}, {:.2}]); weaker \
         half {:.2}{unit}, stronger half {:.2}{unit}",
        r.c.spearman,
        r.c.spearman_p,
        r.c.pearson,
        r.c.pearson_ci.0,
        r.c.pearson_ci.1,
        r.weak,
        r.strong
    )
}

fn summary_text(config: &CorrConfig, outcomes: &[PairOutcome], strength: &[StrengthRow]) -> String {
    let all: Vec<&PairOutcome> = outcomes.iter().collect();
    let n = all.len();
    let time: Measure = |m| m.effort.engaged_s;
    let work: Measure = |m| m.effort.work_j;
    let force_time: Measure = |m| m.effort.impulse_ns;
    let mut tasks: Vec<usize> = all.iter().map(|o| o.waypoints).collect();
    tasks.sort_unstable();
    tasks.dedup();
    let of = |k: usize| -> Vec<&PairOutcome> {
        all.iter().copied().filter(|o| o.waypoints == k).collect()
    };
    let by_task = |f: Measure| -> String {
        let parts: Vec<String> = tasks
            .iter()
            .map(|&k| format!("{} of {}", cheaper(&of(k), f), of(k).len()))
            .collect();
        parts.join(", ")
    };
    let means_by_task = |m: Method| -> String {
        let parts: Vec<String> = tasks
            .iter()
            .map(|&k| format!("{:.1}", mean_of(&of(k), m, time)))
            .collect();
        parts.join("/")
    };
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
    let (tc, tr) = mean2(time);
    let (wc, wr) = mean2(work);
    let (fc, fr) = mean2(force_time);
    let (pc, pr) = mean2(|m| m.effort.peak_force_n);
    let (lc, lr) = mean2(|m| m.effort.path_m);
    let (rc, rr) = mean2(|m| m.rounds as f64);
    let off = config.task.offset_m[0].hypot(config.task.offset_m[1]);
    // Why the physical measures can disagree with what the paper's users felt (Q4), said only
    // when they do.
    let why = if 2 * cheaper(&all, work) > n {
        format!(
            " Unlike the paper's users, who found corrections more physically tiring (Q4), the \
             work and force–time measured here favour correcting: a correction steers the plates \
             {off:.2} m along the box for a few seconds against an arm whose pull SIMPLe bounds \
             (eq. 9, 14) and softens away from its demonstration (β, eq. 15), then lets go once \
             the box is up, while a new demonstration drags both arms the whole way; what a \
             person finds tiring beyond work and force (posture, attention, an arm that moves on \
             its own) is not simulated."
        )
    } else {
        String::new()
    };
    format!(
        "PROXY, simulated teachers, not human data. Negative control: the original policy at \
         the moved start failed in {} of {n} pairs (box {control_err:.3} m off its place). \
         Correcting was cheaper than re-demonstrating in hands-on time in {} of {n} pairs ({} \
         with {} waypoints), in work ∫|F·v| dt in {} of {n} ({}), in force–time ∫|F| dt in {} \
         of {n}; means correcting vs re-demonstrating: time {tc:.1} vs {tr:.1} s ({} vs {} s by \
         waypoints), work {wc:.2} vs {wr:.1} J, force–time {fc:.0} vs {fr:.0} N·s, peak force \
         {pc:.1} vs {pr:.1} N, touched path {lc:.2} vs {lr:.2} m, rounds {rc:.2} vs {rr:.2}; the \
         final policies succeeded in {} executions correcting, {} re-demonstrating. Teacher \
         strength (force limit) vs correcting, per teacher: {}; {}; {}; {}; {}.{why}",
        n - controls,
        cheaper(&all, time),
        by_task(time),
        names.join(", "),
        cheaper(&all, work),
        by_task(work),
        cheaper(&all, force_time),
        means_by_task(Method::Correct),
        means_by_task(Method::Redemonstrate),
        rate(Method::Correct),
        rate(Method::Redemonstrate),
        relation(strength, "correction_rounds", "rounds", ""),
        relation(strength, "correction_success_rate", "success", ""),
        relation(strength, "correction_work_j", "work", " J"),
        relation(
            strength,
            "correction_strength_share",
            "peak force as a share of the force limit",
            ""
        ),
        relation(
            strength,
            "correction_over_redemo_work",
            "work correcting / re-demonstrating",
            ""
        ),
    )
}
