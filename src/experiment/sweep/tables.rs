//! A sweep's tables: `runs.csv` (tidy, long: one row per execution, rollout or check, with
//! its variant, the value of every swept key, the seed and every metric), `variants.csv` (per
//! variant, row label and metric: n, mean, sample standard deviation and the 95 % Student-t
//! interval of the mean; for yes/no metrics the success rate and its Wilson interval), and
//! `README.md` (the headline metrics per variant).

use std::path::Path;

use super::spec::{cell, Sweep, Variant};
use crate::experiment::stats::{mean_std, t_interval_95, wilson_95};
use crate::experiment::{Metric, RunRow};
use crate::io::csv::{decimals_for, table_bytes};
use crate::io::number::fixed;
use crate::io::{write_atomic, IoError};

/// Every run's rows, with its variant and seed.
pub type Runs<'a> = [(&'a Variant, u64, Vec<RunRow>)];

/// The statistics of one metric over some rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Stat {
    /// "mean" for numbers, "rate" for yes/no.
    pub kind: &'static str,
    /// How many rows measured it.
    pub n: usize,
    /// Mean (or rate).
    pub mean: f64,
    /// Sample standard deviation (NaN for a rate).
    pub sd: f64,
    /// The 95 % interval.
    pub ci: Option<(f64, f64)>,
    /// "t" or "wilson".
    pub method: &'static str,
}

/// The statistics of metric `name` over `rows`, or None if no row measured it.
pub fn stat<'a>(rows: impl Iterator<Item = &'a RunRow>, name: &str) -> Option<Stat> {
    let (mut numbers, mut flags) = (Vec::new(), Vec::new());
    for r in rows {
        match r.metrics.iter().find(|(n, _)| *n == name).map(|(_, m)| *m) {
            Some(Metric::Number(v)) => numbers.push(v),
            Some(Metric::Count(c)) => numbers.push(c as f64),
            Some(Metric::Flag(b)) => flags.push(b),
            _ => {}
        }
    }
    if !flags.is_empty() {
        let k = flags.iter().filter(|b| **b).count();
        return Some(Stat {
            kind: "rate",
            n: flags.len(),
            mean: k as f64 / flags.len() as f64,
            sd: f64::NAN,
            ci: wilson_95(k, flags.len()),
            method: "wilson",
        });
    }
    if numbers.is_empty() {
        return None;
    }
    let (mean, sd) = mean_std(&numbers);
    Some(Stat {
        kind: "mean",
        n: numbers.len(),
        mean,
        sd,
        ci: t_interval_95(&numbers),
        method: "t",
    })
}

/// `v` with the decimals of metric `name`'s unit (see [`decimals_for`]); empty if undefined.
fn num(v: f64, name: &str) -> String {
    if v.is_finite() {
        fixed(v, decimals_for(name))
    } else {
        String::new()
    }
}

fn metric_cell(m: &Metric, name: &str) -> String {
    match m {
        Metric::Number(v) => num(*v, name),
        Metric::Count(c) => c.to_string(),
        Metric::Flag(b) => b.to_string(),
        Metric::Missing => String::new(),
    }
}

/// The metric names of a study's rows, in their order.
fn metric_names(runs: &Runs<'_>) -> Vec<&'static str> {
    runs.iter()
        .flat_map(|(_, _, rows)| rows.first())
        .next()
        .map(|r| r.metrics.iter().map(|(n, _)| *n).collect())
        .unwrap_or_default()
}

/// The labels of the rows, in order of first appearance.
fn labels(runs: &Runs<'_>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (_, _, rows) in runs {
        for r in rows {
            if !out.contains(&r.label) {
                out.push(r.label.clone());
            }
        }
    }
    out
}

/// A unit of the sweep that failed: its variant, seed, unit id and why.
pub struct Missing<'a> {
    /// The variant.
    pub variant: &'a Variant,
    /// The seed.
    pub seed: u64,
    /// The unit's id in its study.
    pub unit: String,
    /// `diverged` or `error`.
    pub kind: String,
    /// The error.
    pub error: String,
}

/// Writes runs.csv, variants.csv and README.md into `out`, and `missing_units.csv` when some
/// units failed (their variants' statistics are then over the seeds that finished).
pub fn write(
    sweep: &Sweep,
    runs: &Runs<'_>,
    missing: &[Missing<'_>],
    headline: &[&'static str],
    out: &Path,
) -> Result<(), IoError> {
    let path = out.join("missing_units.csv");
    if missing.is_empty() {
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(IoError::new(&path, e))
            }
            _ => {}
        }
    } else {
        let mut header: Vec<String> = vec!["variant".into()];
        header.extend(sweep.axes.iter().map(|a| a.key.clone()));
        header.extend(["seed", "unit", "kind", "error"].map(String::from));
        let rows: Vec<Vec<String>> = missing
            .iter()
            .map(|m| {
                let mut row = vec![m.variant.id.clone()];
                row.extend(m.variant.values.iter().map(|(_, x)| cell(x)));
                row.extend([
                    m.seed.to_string(),
                    m.unit.clone(),
                    m.kind.clone(),
                    m.error.clone(),
                ]);
                row
            })
            .collect();
        write_atomic(&path, &table_bytes(&header, &rows))?;
    }
    let keys: Vec<String> = sweep.axes.iter().map(|a| a.key.clone()).collect();
    let metrics = metric_names(runs);

    let mut header: Vec<String> = vec!["variant".into()];
    header.extend(keys.iter().cloned());
    header.extend(["seed", "trial", "item", "label"].map(String::from));
    header.extend(metrics.iter().map(|m| m.to_string()));
    let mut rows = Vec::new();
    for (v, seed, run_rows) in runs {
        for r in run_rows {
            let mut row = vec![v.id.clone()];
            row.extend(v.values.iter().map(|(_, x)| cell(x)));
            row.push(seed.to_string());
            row.push(r.trial.map_or(String::new(), |t| t.to_string()));
            row.push(r.item.map_or(String::new(), |t| t.to_string()));
            row.push(r.label.clone());
            for m in &metrics {
                row.push(
                    r.metrics
                        .iter()
                        .find(|(n, _)| n == m)
                        .map_or(String::new(), |(_, x)| metric_cell(x, m)),
                );
            }
            rows.push(row);
        }
    }
    write_atomic(&out.join("runs.csv"), &table_bytes(&header, &rows))?;

    let labels = labels(runs);
    let (header, rows) = stat_table(sweep, runs, &keys, &metrics, &labels, None);
    write_atomic(&out.join("variants.csv"), &table_bytes(&header, &rows))?;
    // With several seeds, the same per variant and seed (a seed's own result beside the
    // pooled one).
    let path = out.join("seeds.csv");
    if sweep.spec.seeds.len() > 1 {
        let (header, rows) = stat_table(
            sweep,
            runs,
            &keys,
            &metrics,
            &labels,
            Some(&sweep.spec.seeds),
        );
        write_atomic(&path, &table_bytes(&header, &rows))?;
    } else {
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(IoError::new(&path, e))
            }
            _ => {}
        }
    }

    write_atomic(
        &out.join("README.md"),
        readme(sweep, runs, missing, headline, &labels).as_bytes(),
    )
}

/// The statistics table: per variant (and per seed, given `seeds`), label and metric, its
/// n, mean, sd and 95 % interval.
fn stat_table(
    sweep: &Sweep,
    runs: &Runs<'_>,
    keys: &[String],
    metrics: &[&'static str],
    labels: &[String],
    seeds: Option<&[u64]>,
) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header: Vec<String> = vec!["variant".into()];
    header.extend(keys.iter().cloned());
    if seeds.is_some() {
        header.push("seed".into());
    }
    header.extend(
        [
            "label",
            "metric",
            "kind",
            "n",
            "mean",
            "sd",
            "ci95_low",
            "ci95_high",
            "ci_method",
        ]
        .map(String::from),
    );
    let groups: Vec<Option<u64>> = match seeds {
        Some(list) => list.iter().map(|&s| Some(s)).collect(),
        None => vec![None],
    };
    let mut rows = Vec::new();
    for v in &sweep.variants {
        for &seed in &groups {
            for label in labels {
                let of = || {
                    runs.iter()
                        .filter(|(w, s, _)| w.id == v.id && seed.is_none_or(|k| k == *s))
                        .flat_map(|(_, _, r)| r)
                        .filter(|r| &r.label == label)
                };
                for m in metrics {
                    let Some(st) = stat(of(), m) else { continue };
                    let mut row = vec![v.id.clone()];
                    row.extend(v.values.iter().map(|(_, x)| cell(x)));
                    if let Some(k) = seed {
                        row.push(k.to_string());
                    }
                    row.extend([
                        label.clone(),
                        m.to_string(),
                        st.kind.to_owned(),
                        st.n.to_string(),
                        num(st.mean, m),
                        num(st.sd, m),
                        st.ci.map_or(String::new(), |c| num(c.0, m)),
                        st.ci.map_or(String::new(), |c| num(c.1, m)),
                        st.method.to_owned(),
                    ]);
                    rows.push(row);
                }
            }
        }
    }
    (header, rows)
}

/// The sweep's README: what was swept, and per variant the headline metrics with their 95 %
/// intervals.
fn readme(
    sweep: &Sweep,
    runs: &Runs<'_>,
    missing: &[Missing<'_>],
    headline: &[&'static str],
    labels: &[String],
) -> String {
    let mut out = format!(
        "# Sweep of {}\n\nSpec `{}`: {} variants × {} seeds ({}). Per-row data in `runs.csv`, \
         per-variant statistics in `variants.csv` (means with 95 % Student-t intervals, rates \
         with 95 % Wilson intervals), the exact configuration of every run in `manifest.json`.\n\n",
        sweep.spec.study,
        sweep
            .path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        sweep.variants.len(),
        sweep.spec.seeds.len(),
        sweep
            .spec
            .seeds
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut header = vec!["variant".to_owned()];
    header.extend(sweep.axes.iter().map(|a| format!("`{}`", a.key)));
    if labels.len() > 1 {
        header.push("label".into());
    }
    header.extend(headline.iter().map(|h| format!("`{h}`")));
    out.push_str(&format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    ));
    for v in &sweep.variants {
        for label in labels {
            let of = || {
                runs.iter()
                    .filter(|(w, _, _)| w.id == v.id)
                    .flat_map(|(_, _, r)| r)
                    .filter(|r| &r.label == label)
            };
            if of().next().is_none() {
                continue;
            }
            let mut row = vec![v.id.clone()];
            row.extend(v.values.iter().map(|(_, x)| cell(x)));
            if labels.len() > 1 {
                row.push(label.clone());
            }
            for h in headline {
                row.push(match stat(of(), h) {
                    Some(s) => match s.ci {
                        Some((lo, hi)) => format!("{:.4} [{:.4}, {:.4}]", s.mean, lo, hi),
                        None => format!("{:.4}", s.mean),
                    },
                    None => "—".to_owned(),
                });
            }
            out.push_str(&format!("| {} |\n", row.join(" | ")));
        }
        if !runs.iter().any(|(w, _, _)| w.id == v.id) {
            let mut row = vec![v.id.clone()];
            row.extend(v.values.iter().map(|(_, x)| cell(x)));
            if labels.len() > 1 {
                row.push(String::new());
            }
            row.extend(headline.iter().map(|_| "failed".to_owned()));
            out.push_str(&format!("| {} |\n", row.join(" | ")));
        }
    }
    if !missing.is_empty() {
        out.push_str(&format!(
            "\n**Incomplete**: {} units failed and are left out of the statistics above (listed \
             with their errors in `missing_units.csv`; `--resume` reruns only them):\n\n",
            missing.len()
        ));
        for m in missing {
            out.push_str(&format!(
                "- {} seed {} unit {}: {}\n",
                m.variant.id, m.seed, m.unit, m.kind
            ));
        }
    }
    out
}
