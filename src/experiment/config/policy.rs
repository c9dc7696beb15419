//! The `policy` section: the GGP movement primitive (paper §III) and which reading of its
//! uncertainty and time belief it runs.

use super::bounded;
use crate::policy::{GgpParams, Kernel, StateKind};

/// Which reading of the GGP's uncertainty and time belief a policy runs: the four keys
/// `time_cost_capped`/`time_cost_cap`, `sigma_threshold`, `goal_lookahead` and
/// `belief_update` as one named setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Uncertainty {
    /// The authors' code, which ran the paper's robot experiments (SIMPLe at bcd86cb,
    /// `panda.py` `GGP()`): time term clipped at 1, σ_th = 1 − e⁻², one sample of belief per
    /// step, attractor 3 samples ahead ([`GgpParams::authors_code`]).
    AuthorsCode,
    /// The paper's text (§III, §V): σ_th = 1 − e⁻¹, the next sample as goal, t_b ← the goal's
    /// time, with our time-cost cap of 2 ([`GgpParams::paper_text`]).
    PaperText,
    /// The four keys as given.
    Custom,
}

impl Uncertainty {
    /// Its name in a configuration.
    pub fn name(self) -> &'static str {
        match self {
            Uncertainty::AuthorsCode => "authors_code",
            Uncertainty::PaperText => "paper_text",
            Uncertainty::Custom => "custom",
        }
    }

    /// The values of the four keys this setting fixes (None: `custom`, the keys as given).
    pub fn params(self) -> Option<GgpParams> {
        match self {
            Uncertainty::AuthorsCode => Some(GgpParams::authors_code()),
            Uncertainty::PaperText => Some(GgpParams::paper_text()),
            Uncertainty::Custom => None,
        }
    }
}

/// The policy: each arm's GGP over its demonstration (paper §III).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, try_from = "PolicyFields")]
pub struct PolicyConfig {
    /// The state: "pose_time" (SIMPLe), "pose_only" or "time_only".
    pub state: StateKind,
    /// The kernel of both the pose and the time term: "neg-exp" (the paper's) or "sq-exp".
    pub kernel: Kernel,
    /// λ_x, m (paper §V: 0.05 m).
    pub lambda_pose_m: f64,
    /// λ_t, s (paper §V: 0.05 s).
    pub lambda_time_s: f64,
    /// Which reading of the uncertainty and the time belief runs: "authors_code" (the
    /// authors' SIMPLe code at bcd86cb, which produced the paper's robot experiments: the
    /// default of the three dual-arm studies), "paper_text" (the paper's text: the default of
    /// the other studies, whose numbers do not come from that code) or "custom". The first two
    /// fix the next five keys (given any other values there, the configuration is refused:
    /// choose "custom" to set them yourself).
    #[serde(default = "default_uncertainty")]
    pub uncertainty: Uncertainty,
    /// Whether the time part of the cost is capped (both settings: yes; without a cap the
    /// time term dominates wherever the demonstration moves slower than λ_x / λ_t).
    pub time_cost_capped: bool,
    /// The cap on −ln k_t (authors_code: 1, their clip of the time term; paper_text: 2, ours).
    pub time_cost_cap: f64,
    /// σ_th of eq. 15 (authors_code: 1 − e⁻²; paper_text: 1 − e⁻¹, σ at distance λ for the
    /// negative-exponential kernel; with "sq-exp" the same rule gives 1 − e^{−1/2}).
    pub sigma_threshold: f64,
    /// Goal look-ahead, nodes: the attractor is the node this many samples after the
    /// selected one (paper_text: the next sample, 1; authors_code: 3, after the belief).
    #[serde(deserialize_with = "bounded::count::<_, 1000>")]
    pub goal_lookahead: usize,
    /// Policy and recording rate, Hz (the authors' bimanual set-up: 30 Hz).
    pub rate_hz: f64,
    /// How the time belief moves: "goal_time" (paper_text: t_b ← time of the selected goal)
    /// or "one_sample" (authors_code: at most one sample per step while σ is below its
    /// threshold).
    #[serde(default)]
    pub belief_update: crate::policy::BeliefUpdate,
}

fn default_uncertainty() -> Uncertainty {
    Uncertainty::Custom
}

/// The `policy` section as read, checked into a [`PolicyConfig`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PolicyFields {
    state: StateKind,
    kernel: Kernel,
    lambda_pose_m: f64,
    lambda_time_s: f64,
    #[serde(default = "default_uncertainty")]
    uncertainty: Uncertainty,
    time_cost_capped: bool,
    time_cost_cap: f64,
    sigma_threshold: f64,
    #[serde(deserialize_with = "bounded::count::<_, 1000>")]
    goal_lookahead: usize,
    rate_hz: f64,
    #[serde(default)]
    belief_update: crate::policy::BeliefUpdate,
}

impl TryFrom<PolicyFields> for PolicyConfig {
    type Error = String;

    fn try_from(f: PolicyFields) -> Result<PolicyConfig, String> {
        let mut c = PolicyConfig {
            state: f.state,
            kernel: f.kernel,
            lambda_pose_m: f.lambda_pose_m,
            lambda_time_s: f.lambda_time_s,
            uncertainty: f.uncertainty,
            time_cost_capped: f.time_cost_capped,
            time_cost_cap: f.time_cost_cap,
            sigma_threshold: f.sigma_threshold,
            goal_lookahead: f.goal_lookahead,
            rate_hz: f.rate_hz,
            belief_update: f.belief_update,
        };
        let Some(chosen) = c.uncertainty.params() else {
            return Ok(c);
        };
        // The five keys left as either named setting has them (a configuration that chose
        // the other one, or a study's default) take the chosen one's values; anything else
        // was set on purpose, and would be silently ignored.
        let as_one_of = [Uncertainty::AuthorsCode, Uncertainty::PaperText]
            .iter()
            .filter_map(|u| u.params())
            .any(|g| c.fixed_keys() == fixed_keys(&g));
        if !as_one_of {
            return Err(format!(
                "policy.uncertainty = \"{}\" fixes time_cost_capped, time_cost_cap, \
                 sigma_threshold, goal_lookahead and belief_update; set policy.uncertainty = \
                 \"custom\" to choose them yourself",
                c.uncertainty.name()
            ));
        }
        c.set_fixed_keys(&chosen);
        Ok(c)
    }
}

/// The five keys a named [`Uncertainty`] fixes, as a GGP's parameters hold them.
type FixedKeys = (bool, f64, f64, usize, crate::policy::BeliefUpdate);

fn fixed_keys(g: &GgpParams) -> FixedKeys {
    (
        g.time_cost_cap.is_some(),
        g.time_cost_cap.unwrap_or(2.0),
        g.sigma_threshold
            .unwrap_or_else(|| g.kernel_pose.sigma_threshold()),
        g.lookahead,
        g.belief_update,
    )
}

impl Default for PolicyConfig {
    fn default() -> PolicyConfig {
        PolicyConfig::with_uncertainty(Uncertainty::PaperText)
    }
}

impl PolicyConfig {
    /// The defaults with the named setting `u` (`custom`: the paper_text values, free to
    /// change).
    pub fn with_uncertainty(u: Uncertainty) -> PolicyConfig {
        let g = u.params().unwrap_or_else(GgpParams::paper_text);
        let mut c = PolicyConfig {
            state: g.state,
            kernel: g.kernel_pose,
            lambda_pose_m: g.lambda_pose,
            lambda_time_s: g.lambda_time,
            uncertainty: u,
            time_cost_capped: false,
            time_cost_cap: 0.0,
            sigma_threshold: 0.0,
            goal_lookahead: 0,
            rate_hz: 30.0,
            belief_update: g.belief_update,
        };
        c.set_fixed_keys(&g);
        c
    }

    fn fixed_keys(&self) -> FixedKeys {
        (
            self.time_cost_capped,
            self.time_cost_cap,
            self.sigma_threshold,
            self.goal_lookahead,
            self.belief_update,
        )
    }

    fn set_fixed_keys(&mut self, g: &GgpParams) {
        let (capped, cap, th, lookahead, update) = fixed_keys(g);
        self.time_cost_capped = capped;
        self.time_cost_cap = cap;
        self.sigma_threshold = th;
        self.goal_lookahead = lookahead;
        self.belief_update = update;
    }

    /// The GGP's parameters.
    pub fn ggp(&self) -> GgpParams {
        GgpParams {
            state: self.state,
            kernel_pose: self.kernel,
            kernel_time: self.kernel,
            lambda_pose: self.lambda_pose_m,
            lambda_time: self.lambda_time_s,
            time_cost_cap: self.time_cost_capped.then_some(self.time_cost_cap),
            sigma_threshold: Some(self.sigma_threshold),
            lookahead: self.goal_lookahead,
            belief_update: self.belief_update,
        }
    }
}
