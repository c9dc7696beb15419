//! A sweep's specification: the TOML file read and checked (study, seeds, a base
//! configuration, grid and zip axes), expanded into variants, each bound to its study, and
//! the batch of their units for the engine.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::super::engine::{Batch, EngineError, Job};
use super::super::{registry, DynStudy, Plan};
use crate::io::layered::{key_lines, ConfigError, Layers, Origin};

/// A sweep's specification, as read from its TOML file.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The study swept.
    pub study: String,
    /// The seeds every variant runs with.
    pub seeds: Vec<u64>,
    /// Start from the quick sizes of `simple reproduce --quick`.
    #[serde(default)]
    pub quick: bool,
    /// Also write every run's own study folder under `runs/`.
    #[serde(default)]
    pub keep_runs: bool,
    /// Configuration keys set for every variant.
    #[serde(default)]
    pub base: toml::Table,
    /// Axes of the Cartesian product: key → values.
    #[serde(default)]
    pub grid: toml::Table,
    /// Paired axes: key → values, all of one length.
    #[serde(default)]
    pub zip: toml::Table,
}

/// Why a sweep could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The batch engine could not run or finish the sweep.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The spec file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The spec.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The spec is not valid TOML or has unknown or mistyped fields.
    #[error("{path}: {message}")]
    Spec {
        /// The spec.
        path: PathBuf,
        /// What is wrong, with its line.
        message: String,
    },
    /// The study is not known.
    #[error("{path}: unknown study {name:?}: expected one of {known}")]
    UnknownStudy {
        /// The spec.
        path: PathBuf,
        /// The name given.
        name: String,
        /// The studies there are.
        known: String,
    },
    /// An axis without values.
    #[error("{origin}: the axis `{key}` has no values")]
    EmptyAxis {
        /// Where it is.
        origin: Origin,
        /// Its key.
        key: String,
    },
    /// An axis that is not a list.
    #[error("{origin}: the axis `{key}` must be a list of values")]
    NotAList {
        /// Where it is.
        origin: Origin,
        /// Its key.
        key: String,
    },
    /// Zipped axes of different lengths.
    #[error(
        "{path}: the [zip] axes must have one length; `{key}` has {len}, the first has {first}"
    )]
    ZipLengths {
        /// The spec.
        path: PathBuf,
        /// The odd axis.
        key: String,
        /// Its length.
        len: usize,
        /// The first axis's length.
        first: usize,
    },
    /// More variants × seeds than [`MAX_RUNS`].
    #[error(
        "{path}: the sweep asks for more than {MAX_RUNS} runs (variants × seeds) or \
         {MAX_UNITS} units of work"
    )]
    TooLarge {
        /// The spec.
        path: PathBuf,
    },
    /// No seed.
    #[error("{path}: give at least one seed")]
    NoSeeds {
        /// The spec.
        path: PathBuf,
    },
    /// Several seeds for a study that draws no random numbers.
    #[error("{path}: {study} draws no random numbers; give seeds = [0]")]
    Seedless {
        /// The spec.
        path: PathBuf,
        /// The study.
        study: String,
    },
    /// A variant's configuration is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// One swept key and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The dotted configuration key.
    pub key: String,
    /// Its values, in order.
    pub values: Vec<toml::Value>,
    /// The line of the axis in the spec.
    line: Option<usize>,
}

/// One point of the grid: a value for every swept key.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// `v000`, `v001`, ...
    pub id: String,
    /// (key, value) for every swept key, in the axes' order.
    pub values: Vec<(String, toml::Value)>,
}

/// A spec, read and expanded: its axes (the zipped ones listed as such) and variants.
pub struct Sweep {
    /// The spec file.
    pub path: PathBuf,
    /// Its text (kept in the plan, so that shards can be merged without the file).
    pub text: String,
    /// The spec.
    pub spec: SweepSpec,
    /// The study.
    pub study: &'static dyn DynStudy,
    /// The grid axes, then the zipped ones.
    pub axes: Vec<Axis>,
    /// How many leading `axes` are grid axes (the rest move together).
    pub grid_axes: usize,
    /// Every variant.
    pub variants: Vec<Variant>,
    lines: BTreeMap<String, usize>,
    /// The study's keys of per-execution time series, which a sweep turns off unless its spec
    /// turns them on (found once, not for every variant).
    time_series_keys: Vec<&'static str>,
}

/// A value as a `runs.csv` cell: strings bare, lists of one string as that string, lists
/// joined by `+`, numbers in their shortest exact form.
pub fn cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => a.iter().map(cell).collect::<Vec<_>>().join("+"),
        other => other.to_string(),
    }
}

/// The most runs (variants × seeds) one sweep may ask for (our choice: a week of the
/// dual-arm studies on a large cluster).
pub const MAX_RUNS: usize = 100_000;
/// The most units of work (runs × each run's trials, rollout chunks or checks) one sweep may
/// ask for.
pub const MAX_UNITS: usize = 1_000_000;

impl Sweep {
    /// Reads and checks a spec file: the study, the axes, every variant's configuration.
    /// Nothing is written.
    pub fn read(path: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|source| SweepError::Io {
            path: path.to_owned(),
            source,
        })?;
        Sweep::parse(path, text)
    }

    /// [`Sweep::read`] of a spec's text.
    pub fn parse(path: &Path, text: String) -> Result<Sweep, SweepError> {
        let bad = |message: String| SweepError::Spec {
            path: path.to_owned(),
            message,
        };
        let spec: SweepSpec = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        let doc = toml_edit::Document::parse(text.as_str()).map_err(|e| bad(e.to_string()))?;
        let lines = key_lines(&text, &doc);
        let study = registry::find(&spec.study).ok_or_else(|| SweepError::UnknownStudy {
            path: path.to_owned(),
            name: spec.study.clone(),
            known: registry::names().join(", "),
        })?;
        if spec.seeds.is_empty() {
            return Err(SweepError::NoSeeds {
                path: path.to_owned(),
            });
        }
        if study.seed_key().is_none() && spec.seeds.len() > 1 {
            return Err(SweepError::Seedless {
                path: path.to_owned(),
                study: spec.study.clone(),
            });
        }
        let origin = |section: &str, key: &str| Origin::File {
            path: path.to_owned(),
            line: lines.get(&format!("{section}.{key}")).copied(),
        };
        let axis = |section: &str, key: &str, v: &toml::Value| -> Result<Axis, SweepError> {
            let values = v.as_array().ok_or_else(|| SweepError::NotAList {
                origin: origin(section, key),
                key: key.to_owned(),
            })?;
            if values.is_empty() {
                return Err(SweepError::EmptyAxis {
                    origin: origin(section, key),
                    key: key.to_owned(),
                });
            }
            Ok(Axis {
                key: key.to_owned(),
                values: values.clone(),
                line: lines.get(&format!("{section}.{key}")).copied(),
            })
        };
        let mut axes: Vec<Axis> = spec
            .grid
            .iter()
            .map(|(k, v)| axis("grid", k, v))
            .collect::<Result<_, _>>()?;
        let grid_axes = axes.len();
        let zipped: Vec<Axis> = spec
            .zip
            .iter()
            .map(|(k, v)| axis("zip", k, v))
            .collect::<Result<_, _>>()?;
        if let Some(first) = zipped.first() {
            for z in &zipped {
                if z.values.len() != first.values.len() {
                    return Err(SweepError::ZipLengths {
                        path: path.to_owned(),
                        key: z.key.clone(),
                        len: z.values.len(),
                        first: first.values.len(),
                    });
                }
            }
        }
        axes.extend(zipped);
        // The runs it asks for, counted before they are made.
        let runs = axes[..grid_axes]
            .iter()
            .map(|a| a.values.len())
            .chain(axes.get(grid_axes).map(|a| a.values.len()))
            .chain([spec.seeds.len()])
            .try_fold(1usize, |n, k| n.checked_mul(k))
            .filter(|n| *n <= MAX_RUNS);
        if runs.is_none() {
            return Err(SweepError::TooLarge {
                path: path.to_owned(),
            });
        }
        let variants = expand(&axes, grid_axes);
        let mut sweep = Sweep {
            path: path.to_owned(),
            text,
            spec,
            study,
            axes,
            grid_axes,
            variants,
            lines,
            time_series_keys: Vec::new(),
        };
        // Per-execution time series (and a rollout's path) are off in sweeps unless the spec
        // turns them on: whichever of these keys the study has.
        sweep.time_series_keys = ["protocol.time_series", "time_series"]
            .into_iter()
            .filter(|key| {
                let mut probe = Layers::new();
                probe.value(
                    key,
                    toml::Value::Boolean(false),
                    Origin::Set { arg: String::new() },
                );
                study.bind_with(&sweep.plan(), &probe).is_ok()
            })
            .collect();
        // Every variant's configuration resolves, or nothing runs.
        for v in &sweep.variants {
            for &seed in &sweep.spec.seeds {
                sweep
                    .study
                    .bind_with(&sweep.plan(), &sweep.layers(v, seed))?;
            }
        }
        Ok(sweep)
    }

    /// The preset every variant starts from.
    pub fn plan(&self) -> Plan {
        Plan {
            quick: self.spec.quick,
            seed: 0,
            log_rate_hz: if self.spec.quick { 10.0 } else { 50.0 },
        }
    }

    /// The layers of variant `v` with `seed`: the sweep's defaults (no time series), the
    /// spec's base, the variant's values, the seed.
    pub fn layers(&self, v: &Variant, seed: u64) -> Layers {
        let mut layers = Layers::new();
        let spec_origin = |line: Option<usize>| Origin::File {
            path: self.path.clone(),
            line,
        };
        for key in &self.time_series_keys {
            layers.value(key, toml::Value::Boolean(false), spec_origin(None));
        }
        let base_lines: BTreeMap<String, usize> = self
            .lines
            .iter()
            .filter_map(|(k, l)| k.strip_prefix("base.").map(|k| (k.to_owned(), *l)))
            .collect();
        layers.table(&self.path, self.spec.base.clone(), base_lines);
        for (key, value) in &v.values {
            let line = self
                .axes
                .iter()
                .find(|a| &a.key == key)
                .and_then(|a| a.line);
            layers.value(key, value.clone(), spec_origin(line));
        }
        if let Some(k) = self.study.seed_key() {
            layers.value(
                k,
                toml::Value::Integer(seed as i64),
                spec_origin(self.lines.get("seeds").copied()),
            );
        }
        layers
    }

    /// The label of a run: its variant and seed (the folder of its fragments).
    pub fn label(v: &Variant, seed: u64) -> String {
        format!("{}-s{seed}", v.id)
    }

    /// The batch: one job per variant and seed.
    pub fn batch(&self) -> Result<Batch<'static>, SweepError> {
        let mut jobs = Vec::new();
        let mut units = 0usize;
        for v in &self.variants {
            for &seed in &self.spec.seeds {
                let bound = self.study.bind_with(&self.plan(), &self.layers(v, seed))?;
                units += bound.units().len();
                if units > MAX_UNITS {
                    return Err(SweepError::TooLarge {
                        path: self.path.clone(),
                    });
                }
                jobs.push(Job {
                    label: Sweep::label(v, seed),
                    bound,
                });
            }
        }
        Ok(Batch {
            plan: serde_json::json!({
                "kind": "sweep",
                "spec": self.text,
                "spec_file": self.path.display().to_string(),
            }),
            jobs,
        })
    }
}

/// The variants of the axes: the product of the first `grid_axes`, the rest zipped.
fn expand(axes: &[Axis], grid_axes: usize) -> Vec<Variant> {
    let (grid, zipped) = axes.split_at(grid_axes);
    let mut points: Vec<Vec<(String, toml::Value)>> = vec![Vec::new()];
    for a in grid {
        points = points
            .into_iter()
            .flat_map(|p| {
                a.values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push((a.key.clone(), v.clone()));
                    q
                })
            })
            .collect();
    }
    if let Some(first) = zipped.first() {
        points = points
            .into_iter()
            .flat_map(|p| {
                (0..first.values.len()).map(move |i| {
                    let mut q = p.clone();
                    for z in zipped {
                        q.push((z.key.clone(), z.values[i].clone()));
                    }
                    q
                })
            })
            .collect();
    }
    points
        .into_iter()
        .enumerate()
        .map(|(i, values)| Variant {
            id: format!("v{i:03}"),
            values,
        })
        .collect()
}
