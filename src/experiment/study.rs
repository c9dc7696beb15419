//! [`Study`]: the one trait every experiment implements (its name, its configuration, its
//! units of work, running one unit into a typed fragment, and finishing: files plus a typed
//! summary), and its type-erased form [`DynStudy`] that the batch engine drives. The engine
//! knows nothing else about a study; adding one is a module and a line in
//! [`super::registry`].

use std::path::Path;
use std::sync::{Arc, OnceLock};

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::plot::FigureError;
use crate::execution::SessionError;
use crate::io::layered::{ConfigError, Layers};
use crate::io::IoError;
use crate::mujoco::MjError;

/// What a run reproduces, with which sizes; each study turns it into its configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// Reduced sizes that finish in a minute or two.
    pub quick: bool,
    /// Seed of every random draw (each unit draws from its own stream).
    pub seed: u64,
    /// Rate of the dual-arm studies' time series, Hz.
    pub log_rate_hz: f64,
}

/// Why a study's unit or its finishing failed.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// MuJoCo failed (an engine error or an unstable simulation).
    #[error(transparent)]
    Engine(#[from] MjError),
    /// A session could not be set up.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A study's own problem (a dual-arm task that could not be done as planned, …), boxed:
    /// the trait names none of its implementations.
    #[error(transparent)]
    Task(StudyFault),
    /// A GGP could not be built.
    #[error(transparent)]
    Ggp(#[from] crate::policy::GgpError),
    /// The full GP baseline could not be fitted.
    #[error(transparent)]
    Gp(#[from] crate::policy::gp::GpError),
    /// A file could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// A video could not be rendered or encoded (no headless OpenGL, no ffmpeg).
    #[error("cannot make the study's video: {0}")]
    Video(#[from] super::movie::MovieError),
    /// A dataset could not be exported.
    #[error(transparent)]
    Export(#[from] super::lerobot::error::ExportError),
    /// A unit's fragment could not be read back.
    #[error("fragment {unit} of {study}: {source}")]
    Fragment {
        /// The study.
        study: &'static str,
        /// The unit's id.
        unit: String,
        /// What serde said.
        #[source]
        source: serde_json::Error,
    },
    /// What all units share could not be prepared (the first error, shared by every unit).
    #[error("{0}")]
    Prepare(Arc<StudyError>),
    /// The run this unit shares with another study's unit failed (its error, shared).
    #[error("{0}")]
    Shared(Arc<StudyError>),
}

/// An error of one study's own kind: it says whether MuJoCo is what failed inside it.
pub trait StudyProblem: std::error::Error + Send + Sync + 'static {
    /// The engine error inside, if the problem is MuJoCo's.
    fn engine(&self) -> Option<&MjError>;
}

/// A study's own error, boxed ([`StudyError::Task`]).
#[derive(Debug)]
pub struct StudyFault(Box<dyn StudyProblem>);

impl StudyFault {
    /// Boxes a study's own error.
    pub fn new(problem: impl StudyProblem) -> StudyFault {
        StudyFault(Box::new(problem))
    }

    /// The engine error inside, if the problem is MuJoCo's.
    pub fn engine(&self) -> Option<&MjError> {
        self.0.engine()
    }
}

impl std::fmt::Display for StudyFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for StudyFault {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl StudyError {
    /// Whether the simulation diverged (MuJoCo reported instability), directly or inside a
    /// session or a study's own error.
    pub fn diverged(&self) -> bool {
        let engine = match self {
            StudyError::Engine(m) => Some(m),
            StudyError::Session(e) => e.engine(),
            StudyError::Task(t) => t.engine(),
            StudyError::Prepare(e) | StudyError::Shared(e) => return e.diverged(),
            _ => None,
        };
        matches!(engine, Some(MjError::Unstable { .. }))
    }
}

/// A line of `results/README.md`: what, ours, the paper's.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    /// What is measured.
    pub what: String,
    /// Our result.
    pub ours: String,
    /// The paper's result, or what it shows.
    pub paper: String,
}

/// A figure linked from `results/README.md`.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureLink {
    /// The section heading.
    pub heading: String,
    /// The image's alternative text.
    pub alt: String,
    /// The PNG, relative to the results folder.
    pub path: String,
}

/// What a finished study tells the results README.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StudySummary {
    /// Its rows of the results table.
    pub rows: Vec<ResultRow>,
    /// Its figures.
    pub figures: Vec<FigureLink>,
}

/// One measurement of a run row: a number (in the unit its name says) or a yes/no.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Metric {
    /// A number.
    Number(f64),
    /// A count (correction rounds, restarts): written as an integer, averaged as a number.
    Count(usize),
    /// A success or failure.
    Flag(bool),
    /// Not measured in this row.
    Missing,
}

impl From<f64> for Metric {
    fn from(v: f64) -> Metric {
        if v.is_nan() {
            Metric::Missing
        } else {
            Metric::Number(v)
        }
    }
}

impl From<usize> for Metric {
    fn from(v: usize) -> Metric {
        Metric::Count(v)
    }
}

impl From<bool> for Metric {
    fn from(v: bool) -> Metric {
        Metric::Flag(v)
    }
}

impl From<Option<f64>> for Metric {
    fn from(v: Option<f64>) -> Metric {
        v.map_or(Metric::Missing, Metric::from)
    }
}

impl From<Option<bool>> for Metric {
    fn from(v: Option<bool>) -> Metric {
        v.map_or(Metric::Missing, Metric::Flag)
    }
}

/// One row of a sweep's `runs.csv`: one execution (dual-arm), rollout (2-D) or check.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The trial, for studies with trials.
    pub trial: Option<usize>,
    /// The execution, rollout or field within it.
    pub item: Option<usize>,
    /// What the row is of: the policy variant, the check's name.
    pub label: String,
    /// The measurements, name (with unit) and value, the same names in every row of a study.
    pub metrics: Vec<(&'static str, Metric)>,
}

/// One experiment of the paper (or a check of ours), as units of work.
pub trait Study: Sync {
    /// Its complete, exact parameters: written into the manifest, read back from a
    /// configuration file, a manifest or `--set` overrides.
    type Config: Serialize + DeserializeOwned + Clone + Send + Sync;
    /// What every unit shares, built once per process (compiled scenes, GGPs).
    type Context: Send + Sync;
    /// What one unit produces, kept as a JSON fragment until the study is finished.
    type Fragment: Serialize + DeserializeOwned + Send;

    /// The output folder's and the command line's name.
    fn name(&self) -> &'static str;
    /// The configuration a plan asks for (sizes and seed).
    fn config(&self, plan: &Plan) -> Self::Config;
    /// The units' ids, in output order (each names its fragment file).
    fn units(&self, config: &Self::Config) -> Vec<String>;
    /// The relative cost of one unit, so that the long ones start first.
    fn unit_cost(&self) -> u32;
    /// Builds what every unit shares.
    fn prepare(&self, config: &Self::Config) -> Result<Self::Context, StudyError>;
    /// Runs unit `index` of [`Study::units`].
    fn run_unit(
        &self,
        context: &Self::Context,
        config: &Self::Config,
        index: usize,
    ) -> Result<Self::Fragment, StudyError>;
    /// Writes the study's files into `dir` from every unit's fragment, in unit order.
    fn finish(
        &self,
        config: &Self::Config,
        fragments: Vec<Self::Fragment>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError>;
    /// The rows of a sweep's `runs.csv` from every unit's fragment: one per execution,
    /// rollout or check.
    fn runs(&self, config: &Self::Config, fragments: &[Self::Fragment]) -> Vec<RunRow>;
    /// The metrics a sweep plots and tabulates first (names of [`RunRow`] metrics).
    fn headline(&self) -> &'static [&'static str];
    /// The configuration key of the seed, for sweeps over seeds (None: the study draws no
    /// random numbers).
    fn seed_key(&self) -> Option<&'static str> {
        Some("seed")
    }
    /// What unit `index` simulates, as a key, when a unit of another study can simulate the
    /// very same thing (equal keys: the same simulation, down to the last bit): a batch
    /// holding both runs it once ([`Study::run_shared`]) and gives each its fragment
    /// ([`Study::shared_fragment`]). None (the default): the unit is its own.
    fn shared_key(&self, _config: &Self::Config, _index: usize) -> Option<String> {
        None
    }
    /// Runs unit `index` as the simulation every unit with its [`Study::shared_key`] takes its
    /// fragment from, as JSON: a superset of what each keeps (the default: the fragment).
    fn run_shared(
        &self,
        context: &Self::Context,
        config: &Self::Config,
        index: usize,
    ) -> Result<Vec<u8>, StudyError> {
        let fragment = self.run_unit(context, config, index)?;
        Ok(serde_json::to_vec(&fragment).expect("fragments are plain data"))
    }
    /// Unit `index`'s fragment from what [`Study::run_shared`] of a unit with the same key
    /// returned: the same fragment as [`Study::run_unit`] gives (the default: the JSON read).
    fn shared_fragment(
        &self,
        _config: &Self::Config,
        index: usize,
        shared: &[u8],
    ) -> Result<Self::Fragment, StudyError> {
        read_shared(self.name(), index, shared)
    }
}

/// What a shared run ([`Study::run_shared`]) of unit `index` of `study` wrote, read back.
pub fn read_shared<T: DeserializeOwned>(
    study: &'static str,
    index: usize,
    shared: &[u8],
) -> Result<T, StudyError> {
    serde_json::from_slice(shared).map_err(|source| StudyError::Fragment {
        study,
        unit: format!("unit {index} (a shared run)"),
        source,
    })
}

/// A study bound to a plan, without its types: what the batch engine drives.
pub trait BoundStudy: Sync {
    /// The study's name.
    fn name(&self) -> &'static str;
    /// Its resolved configuration, as JSON (for manifests and sweeps).
    fn config_json(&self) -> serde_json::Value;
    /// The units' ids, in output order.
    fn units(&self) -> &[String];
    /// The relative cost of one unit.
    fn unit_cost(&self) -> u32;
    /// Runs unit `index` and returns its fragment as JSON.
    fn run_unit(&self, index: usize) -> Result<Vec<u8>, StudyError>;
    /// Writes the study's files from the fragments (JSON, in unit order).
    fn finish(&self, fragments: Vec<Vec<u8>>, dir: &Path) -> Result<StudySummary, StudyError>;
    /// A sweep's rows from the fragments (JSON, in unit order).
    fn runs(&self, fragments: &[Vec<u8>]) -> Result<Vec<RunRow>, StudyError>;
    /// The metrics a sweep plots first.
    fn headline(&self) -> &'static [&'static str];
    /// What unit `index` simulates, when another study's unit can simulate the same
    /// ([`Study::shared_key`]).
    fn shared_key(&self, index: usize) -> Option<String>;
    /// Runs unit `index` as the simulation the units with its key share, as JSON.
    fn run_shared(&self, index: usize) -> Result<Vec<u8>, StudyError>;
    /// Unit `index`'s fragment (JSON) from a shared run with its key.
    fn shared_fragment(&self, index: usize, shared: &[u8]) -> Result<Vec<u8>, StudyError>;
}

/// A study as the registry lists it.
pub trait DynStudy: Sync {
    /// The study's name.
    fn name(&self) -> &'static str;
    /// The study bound to `plan`'s configuration.
    fn bind(&self, plan: &Plan) -> Box<dyn BoundStudy + '_>;
    /// The study bound to `plan`'s configuration with `layers` (files, manifests, `--set`)
    /// applied over it.
    fn bind_with(
        &self,
        plan: &Plan,
        layers: &Layers,
    ) -> Result<Box<dyn BoundStudy + '_>, ConfigError>;
    /// `plan`'s configuration with `layers` applied, as TOML (for `--print-config`).
    fn config_toml(&self, plan: &Plan, layers: &Layers) -> Result<String, ConfigError>;
    /// The configuration key of the seed (None: the study draws no random numbers).
    fn seed_key(&self) -> Option<&'static str>;
}

impl<S: Study> DynStudy for S {
    fn name(&self) -> &'static str {
        Study::name(self)
    }

    fn bind(&self, plan: &Plan) -> Box<dyn BoundStudy + '_> {
        Box::new(Bound::new(self, self.config(plan)))
    }

    fn bind_with(
        &self,
        plan: &Plan,
        layers: &Layers,
    ) -> Result<Box<dyn BoundStudy + '_>, ConfigError> {
        let config = layers.resolve(&self.config(plan))?;
        Ok(Box::new(Bound::new(self, config)))
    }

    fn config_toml(&self, plan: &Plan, layers: &Layers) -> Result<String, ConfigError> {
        Ok(crate::io::layered::to_toml(
            &layers.resolve(&self.config(plan))?,
        ))
    }

    fn seed_key(&self) -> Option<&'static str> {
        Study::seed_key(self)
    }
}

impl<'a, S: Study> Bound<'a, S> {
    fn new(study: &'a S, config: S::Config) -> Bound<'a, S> {
        Bound {
            units: study.units(&config),
            study,
            config,
            context: OnceLock::new(),
        }
    }

    /// What every unit shares, prepared on first use.
    fn context(&self) -> Result<&S::Context, StudyError> {
        self.context
            .get_or_init(|| self.study.prepare(&self.config).map_err(Arc::new))
            .as_ref()
            .map_err(|e| StudyError::Prepare(e.clone()))
    }

    /// The fragments as the study's type.
    fn decode(&self, fragments: &[Vec<u8>]) -> Result<Vec<S::Fragment>, StudyError> {
        fragments
            .iter()
            .zip(&self.units)
            .map(|(bytes, unit)| {
                serde_json::from_slice(bytes).map_err(|source| StudyError::Fragment {
                    study: self.study.name(),
                    unit: unit.clone(),
                    source,
                })
            })
            .collect()
    }
}

/// A study, its configuration and its lazily prepared context.
struct Bound<'a, S: Study> {
    study: &'a S,
    config: S::Config,
    units: Vec<String>,
    context: OnceLock<Result<S::Context, Arc<StudyError>>>,
}

impl<S: Study> BoundStudy for Bound<'_, S> {
    fn name(&self) -> &'static str {
        self.study.name()
    }

    fn config_json(&self) -> serde_json::Value {
        serde_json::to_value(&self.config).unwrap_or(serde_json::Value::Null)
    }

    fn units(&self) -> &[String] {
        &self.units
    }

    fn unit_cost(&self) -> u32 {
        self.study.unit_cost()
    }

    fn run_unit(&self, index: usize) -> Result<Vec<u8>, StudyError> {
        let fragment = self.study.run_unit(self.context()?, &self.config, index)?;
        Ok(serde_json::to_vec(&fragment).expect("fragments are plain data"))
    }

    fn shared_key(&self, index: usize) -> Option<String> {
        self.study.shared_key(&self.config, index)
    }

    fn run_shared(&self, index: usize) -> Result<Vec<u8>, StudyError> {
        self.study.run_shared(self.context()?, &self.config, index)
    }

    fn shared_fragment(&self, index: usize, shared: &[u8]) -> Result<Vec<u8>, StudyError> {
        let fragment = self.study.shared_fragment(&self.config, index, shared)?;
        Ok(serde_json::to_vec(&fragment).expect("fragments are plain data"))
    }

    fn finish(&self, fragments: Vec<Vec<u8>>, dir: &Path) -> Result<StudySummary, StudyError> {
        let typed = self.decode(&fragments)?;
        std::fs::create_dir_all(dir).map_err(|e| IoError::new(dir, e))?;
        self.study.finish(&self.config, typed, dir)
    }

    fn runs(&self, fragments: &[Vec<u8>]) -> Result<Vec<RunRow>, StudyError> {
        Ok(self.study.runs(&self.config, &self.decode(fragments)?))
    }

    fn headline(&self) -> &'static [&'static str] {
        self.study.headline()
    }
}
