//! The study's files and README row: `user_teleop.csv` (one row per operator × method, with
//! the operator's abilities), `attempts.csv` (every teaching attempt), the figure (teaching
//! time by method per operator, failed methods marked), and the paired t-test on teaching time.

use std::path::Path;

use super::outcome::{AttemptRecord, Method, MethodOutcome, OperatorOutcome};
use super::settings::UserTeleopConfig;
use super::ttest::{paired_t_test, PairedT};
use crate::experiment::bimanual::tests_table::{self, TestRow};
use crate::experiment::plot::{Figure, Layer, Panel, BLACK, BLUE, RED};
use crate::experiment::stats::t_quantile;
use crate::experiment::study::{FigureLink, StudyError, StudySummary};
use crate::io::csv::{self, Fixed};

/// Each method's teaching time as the t-test takes it, per operator (teleoperation, then
/// kinesthetic): a method that never succeeded gets the longest successful time of that method
/// (of both methods if none succeeded; None if nothing succeeded at all).
pub fn test_times(outcomes: &[OperatorOutcome]) -> Option<[Vec<f64>; 2]> {
    let method = |o: &OperatorOutcome, m: Method| o.methods.iter().find(|x| x.method == m).cloned();
    let longest = |m: Option<Method>| {
        outcomes
            .iter()
            .flat_map(|o| o.methods.iter())
            .filter(|x| m.is_none_or(|m| x.method == m))
            .filter_map(MethodOutcome::teaching_time_s)
            .fold(None, |acc: Option<f64>, t| {
                Some(acc.map_or(t, |a| a.max(t)))
            })
    };
    let mut out = [Vec::new(), Vec::new()];
    for (k, m) in [Method::Teleoperation, Method::Kinesthetic]
        .iter()
        .enumerate()
    {
        let fill = longest(Some(*m)).or_else(|| longest(None))?;
        for o in outcomes {
            let t = method(o, *m).and_then(|x| x.teaching_time_s());
            out[k].push(t.unwrap_or(fill));
        }
    }
    Some(out)
}

/// One row of `user_teleop.csv`.
struct Row<'a> {
    o: &'a OperatorOutcome,
    m: &'a MethodOutcome,
    prior: f64,
    test_time_s: Option<f64>,
}

crate::csv_record!(Row<'_> as r {
    "operator" => r.o.operator,
    "method" => r.m.method.name(),
    "order" => r.m.order,
    "attention" => r.o.person.attention.name(),
    "fitts_a_s" => Fixed(r.o.person.fitts_a_s, 4),
    "fitts_b_s_per_bit" => Fixed(r.o.person.fitts_b_s_per_bit, 4),
    "reaction_s" => Fixed(r.o.person.reaction_s, 3),
    "choice_s_per_bit" => Fixed(r.o.person.choice_s_per_bit, 3),
    "scatter" => Fixed(r.o.person.scatter, 3),
    "dwell_s" => Fixed(r.o.person.dwell_s, 3),
    "learning_exponent" => Fixed(r.o.person.learning_exponent, 3),
    "force_jnd" => Fixed(r.o.person.force_jnd, 3),
    "prior_practice_attempts" => Fixed(r.prior, 1),
    "attempts" => r.m.attempts.len(),
    "restarts" => r.m.restarts(),
    "taught" => r.m.taught(),
    "teaching_time_s" => r.m.teaching_time_s().map(|t| Fixed(t, 3)),
    "teaching_time_for_test_s" => r.test_time_s.map(|t| Fixed(t, 3)),
    "failure_cause" => if r.m.taught() { "none" } else { r.m.last_failure().map_or("none", |c| c.name()) },
    "restart_causes" => r.m.attempts.iter().filter_map(|a| a.failure.map(|c| c.name())).collect::<Vec<_>>().join("+"),
    "movements" => r.m.attempts.iter().map(|a| a.movements).sum::<usize>(),
    "peak_hand_force_n" => Fixed(r.m.attempts.iter().map(|a| a.peak_force_n).fold(0.0, f64::max), 2),
    "hand_work_j" => Fixed(r.m.attempts.iter().map(|a| a.work_j).sum::<f64>(), 3),
    "executions" => r.m.executions.len(),
    "policy_successes" => r.m.executions.iter().filter(|e| e.0).count(),
    "policy_error_mean_m" => (!r.m.executions.is_empty()).then(|| Fixed(r.m.executions.iter().map(|e| e.1).sum::<f64>() / r.m.executions.len() as f64, 4)),
    "policy_failures" => r.m.executions.iter().map(|e| if e.2.is_empty() { "none" } else { e.2.as_str() }).collect::<Vec<_>>().join(";"),
});

/// One row of `attempts.csv`.
struct AttemptRow<'a> {
    operator: usize,
    method: Method,
    index: usize,
    a: &'a AttemptRecord,
}

crate::csv_record!(AttemptRow<'_> as r {
    "operator" => r.operator,
    "method" => r.method.name(),
    "attempt" => r.index,
    "duration_s" => Fixed(r.a.duration_s, 3),
    "failure_cause" => r.a.failure.map_or("none", |c| c.name()),
    "movements" => r.a.movements,
    "peak_hand_force_n" => Fixed(r.a.peak_force_n, 2),
    "hand_work_j" => Fixed(r.a.work_j, 3),
});

/// The paired t-test as a row of `tests.csv`: teleoperation − kinesthetic teaching time,
/// Cohen's d_z (mean difference over the differences' SD) and the t interval of the mean
/// difference.
pub fn test_row(test: Option<PairedT>, n: usize) -> TestRow {
    let ci = test.map(|t| {
        let half = t_quantile(0.975, t.df) * t.sd_diff / (t.n as f64).sqrt();
        (t.mean_diff - half, t.mean_diff + half)
    });
    TestRow {
        test: "paired_t_teaching_time".to_owned(),
        one_sided: "teleoperation - kinesthetic > 0 (kinesthetic faster)".to_owned(),
        statistic_name: "t",
        statistic: test.map(|t| t.t),
        df: test.map(|t| t.df),
        p_one_sided: test.map(|t| t.p_one_sided),
        p_two_sided: test.map(|t| t.p_two_sided),
        effect_name: "cohen_dz",
        effect: test.map(|t| t.mean_diff / t.sd_diff),
        ci_of: "mean_difference",
        ci_unit: "s",
        ci,
        n,
    }
}

/// Writes the files and returns the README row and figure.
pub fn write(
    config: &UserTeleopConfig,
    outcomes: &[OperatorOutcome],
    dir: &Path,
) -> Result<StudySummary, StudyError> {
    let times = test_times(outcomes);
    let mut rows = Vec::new();
    let mut attempts = Vec::new();
    for (k, o) in outcomes.iter().enumerate() {
        for m in &o.methods {
            let col = usize::from(m.method == Method::Kinesthetic);
            rows.push(Row {
                o,
                m,
                prior: config.practice.of(m.method),
                test_time_s: times.as_ref().map(|t| t[col][k]),
            });
            for (index, a) in m.attempts.iter().enumerate() {
                attempts.push(AttemptRow {
                    operator: o.operator,
                    method: m.method,
                    index,
                    a,
                });
            }
        }
    }
    crate::io::write_manifest(dir, "user_teleop", config)?;
    csv::write(&dir.join("user_teleop.csv"), &rows)?;
    csv::write(&dir.join("attempts.csv"), &attempts)?;
    let safety: Vec<_> = outcomes
        .iter()
        .flat_map(|o| o.safety.iter().cloned())
        .collect();
    crate::experiment::safety::write(dir, &safety)?;
    figure(outcomes, times.as_ref()).write(dir, "user_teleop")?;
    let test = times.as_ref().and_then(|t| paired_t_test(&t[0], &t[1]));
    tests_table::write(dir, &[test_row(test, outcomes.len())])?;
    Ok(StudySummary {
        rows: vec![super::readme::row(config, outcomes, test)],
        figures: vec![FigureLink {
            heading: "user_teleop (paper §V-D): teaching time by method, simulated operators"
                .to_owned(),
            alt: "user_teleop".to_owned(),
            path: "user_teleop/user_teleop.png".to_owned(),
        }],
    })
}

/// The figure: per operator, each method's teaching time; a method that failed is drawn at
/// the time the t-test gives it, in black.
fn figure(outcomes: &[OperatorOutcome], times: Option<&[Vec<f64>; 2]>) -> Figure {
    let mut layers = Vec::new();
    let mut top: f64 = 1.0;
    let mut failed = Vec::new();
    for (col, (m, color)) in [(Method::Teleoperation, RED), (Method::Kinesthetic, BLUE)]
        .into_iter()
        .enumerate()
    {
        let dx = if col == 0 { -0.12 } else { 0.12 };
        let mut ok = Vec::new();
        for (k, o) in outcomes.iter().enumerate() {
            let Some(x) = o.methods.iter().find(|x| x.method == m) else {
                continue;
            };
            let pos = o.operator as f64 + dx;
            match x.teaching_time_s() {
                Some(t) => ok.push((pos, t)),
                None => {
                    if let Some(t) = times.map(|t| t[col][k]) {
                        failed.push((pos, t));
                    }
                }
            }
        }
        top = ok.iter().chain(&failed).map(|p| p.1).fold(top, f64::max);
        layers.push(Layer::Points {
            points: ok,
            color,
            size: 5,
            label: Some(m.name().to_owned()),
        });
    }
    layers.push(Layer::Points {
        points: failed,
        color: BLACK,
        size: 4,
        label: Some("failed (at the longest successful time)".to_owned()),
    });
    let n = outcomes.len().max(1) as f64;
    Figure {
        columns: 1,
        panel_size: (560, 320),
        panels: vec![Panel {
            title: "teaching time, restarts included (simulated operators)".to_owned(),
            x_label: "operator".to_owned(),
            y_label: "teaching time (s)".to_owned(),
            x_range: (-0.5, n - 0.5),
            y_range: (0.0, top * 1.1),
            layers,
        }],
    }
}
