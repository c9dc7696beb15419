//! The sections every study's configuration is made of, with the paper's values as defaults
//! and the unit in every key: `policy` (the GGP, paper §III), `controller` (the safe
//! impedance controller, §IV-C to §IV-E), `execution` (how a session starts and ends),
//! `teacher` (the simulated hand, [`crate::teacher::HandParams`]) and `protocol` (sizes, seed, logging).
//! Each turns into the parameters the lower floors take; the defaults turn into exactly the
//! parameters the studies ran with before they were configurable.

use crate::control::coupling::{PAPER_COUPLING_DISPLACEMENT, PAPER_COUPLING_STIFFNESS};
use crate::control::impedance::Projector;
use crate::control::stiffness::{
    Saturation, PAPER_DISPLACEMENT_ANGULAR, PAPER_DISPLACEMENT_LINEAR, PAPER_STIFFNESS_ANGULAR,
    PAPER_STIFFNESS_LINEAR,
};
use crate::control::{
    BlockLimits, CouplingParams, DampingDesign, ImpedanceParams, JointLimits, NullspaceParams,
    SafetyLimits,
};
use crate::execution::{Clock, SessionParams, GRASP_BELOW_M};
use crate::policy::{GgpParams, Kernel, StateKind};
use crate::robot::panda;

/// The success radius around the reference object position, m (5 cm, our choice: the
/// paper reports the placements, not a radius): the default of `protocol.success_radius_m`.
pub const SUCCESS_RADIUS_M: f64 = 0.05;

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

/// How D follows from K.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingChoice {
    /// The paper's D = 2√K (§IV-C): critical for a unit mass.
    Paper,
    /// Critical (scaled by `damping_ratio`) with respect to the arm's Cartesian inertia.
    InertiaAware,
}

/// Which pair of numbers bounds the controller (eq. 9, 14): they are two forms of one bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitsFrom {
    /// The paper's form: the largest free-motion speed and the largest static force
    /// (`v_max_m_per_s`, `f_max_n`, `w_max_rad_per_s`, `tau_max_nm`); a stiffness above
    /// (F_max / 2 v_max)² is saturated (eq. 14).
    VelocityForce,
    /// The authors' code's form: the attractor distance is saturated at a fixed
    /// `max_displacement_m` / `max_rotation_rad`, whatever the stiffness (so v_max and F_max
    /// follow the stiffness).
    Displacement,
}

/// The safe Cartesian impedance controller (paper §IV-C to §IV-E) and the coupling
/// (eq. 16–17).
///
/// The defaults are the paper's text (§IV-C, §V). The authors' controller
/// (franka_bimanual_controllers, with the SIMPLe code at the paper's final experiments) ran
/// differently, and every difference is a key here: `saturation = "per_axis"` (each Cartesian
/// component of Δx clamped, "30 N in every linear Cartesian direction"), `limits_from =
/// "displacement"` with `max_displacement_m = 0.05` (their delta_lim at paper time; 0.08 m in
/// their controller from February 2023 on) and `max_rotation_rad = 0.15`,
/// `stiffness_linear_n_per_m = 400` (their bimanual arms), `damping_ratio = 0.77` (their
/// D = 2ζ√K), `nullspace_projector = "kinematic"` (ours too), `coupling_stiffness_n_per_m =
/// 800` and `coupling_regulated = false`. `experiments/configs/authors_controller.toml` sets
/// them all.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, remote = "Self")]
pub struct ControllerConfig {
    /// Nominal translational stiffness, N/m (paper §V: 600; the authors' bimanual code: 400).
    /// With `limits_from = "velocity_force"` it may not exceed eq. 14's cap (F_max / 2 v_max)²
    /// (600 N/m with the paper's bounds): a larger value would silently run at the cap, so it
    /// is refused.
    pub stiffness_linear_n_per_m: f64,
    /// Nominal rotational stiffness, Nm/rad (paper §V: 30; capped as the linear one).
    pub stiffness_angular_nm_per_rad: f64,
    /// Which form of the safety bounds applies.
    pub limits_from: LimitsFrom,
    /// How the attractor's displacement is saturated against them: "norm" (ours: the vector
    /// scaled until both its speed, eq. 9, and its static force, eq. 14, are within bounds),
    /// "per_axis" (the authors' controller: each component clamped), or, unsafe and only for
    /// ablations and tests, "speed_only" (eq. 9 alone, this project's law before the static
    /// bound was added) and "off".
    pub saturation: Saturation,
    /// v_max, m/s: √600 · 0.05 / 2 ≈ 0.61 (the paper's 600 N/m saturated at 0.05 m).
    pub v_max_m_per_s: f64,
    /// F_max, N: 600 · 0.05 = 30.
    pub f_max_n: f64,
    /// ω_max, rad/s: √30 · 0.15 / 2 ≈ 0.41.
    pub w_max_rad_per_s: f64,
    /// τ_max (Cartesian), Nm: 30 · 0.15 = 4.5.
    pub tau_max_nm: f64,
    /// Δx_max, m, for `limits_from = "displacement"` (the authors' delta_lim at paper time:
    /// 0.05 m; 0.08 m from February 2023).
    pub max_displacement_m: f64,
    /// Δθ_max, rad, for `limits_from = "displacement"` (the authors': 0.15 rad).
    pub max_rotation_rad: f64,
    /// How D follows from K: "paper" (D = 2ζ√K, §IV-C) or "inertia_aware" (critical with
    /// respect to the Cartesian inertia, scaled by ζ).
    pub damping: DampingChoice,
    /// The damping ratio ζ of either design (1: the paper's D = 2√K; the authors' controller:
    /// 0.77).
    pub damping_ratio: f64,
    /// Nullspace posture stiffness, Nm/rad (10, as the authors' `home()`).
    pub nullspace_stiffness_nm_per_rad: f64,
    /// Nullspace posture damping, Nm·s/rad (2√10).
    pub nullspace_damping_nms_per_rad: f64,
    /// The posture torque's projector: "kinematic" (I − Jᵀ Jᵀ⁺, the authors' and franka_ros'
    /// controllers; adds no static force at the end-effector) or "dynamically_consistent"
    /// (Khatib's, which this project used before: it pressed a wall 2 N beyond F_max).
    pub nullspace_projector: Projector,
    /// Joint torque limits, Nm (Franka docs: 87 for joints 1–4, 12 for 5–7).
    pub joint_torque_max_nm: [f64; 7],
    /// Joint torque-rate limit, Nm/s (Franka docs: 1000, i.e. 1 Nm per 1 ms cycle).
    pub torque_rate_max_nm_per_s: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupling: bool,
    /// K_c, N/m (the authors' code at paper time: 800).
    pub coupling_stiffness_n_per_m: f64,
    /// The relative error at which the coupling saturates, m (the authors' delta_lim, 0.05).
    pub coupling_max_error_m: f64,
    /// Whether K_c is regulated by the arms' uncertainty as the paper says (§IV-E); the
    /// authors' code keeps it constant (false).
    pub coupling_regulated: bool,
    /// Whether the coupling also acts while a person teaches or corrects (the dual-arm
    /// studies' demonstrations and correction rounds; false: as the authors' system, which
    /// sets the coupling only in `execute_dual`, SIMPLe `dual_panda.py` at bcd86cb). A
    /// configuration without this key (from before it) gets true, as it ran.
    #[serde(default = "default_true")]
    pub coupling_while_taught: bool,
}

fn default_true() -> bool {
    true
}

impl serde::Serialize for ControllerConfig {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ControllerConfig::serialize(self, s)
    }
}

impl<'de> serde::Deserialize<'de> for ControllerConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<ControllerConfig, D::Error> {
        let c = ControllerConfig::deserialize(d)?;
        c.check().map_err(serde::de::Error::custom)?;
        Ok(c)
    }
}

impl Default for ControllerConfig {
    fn default() -> ControllerConfig {
        let limits = SafetyLimits::default();
        let nullspace = NullspaceParams::default();
        ControllerConfig {
            stiffness_linear_n_per_m: PAPER_STIFFNESS_LINEAR,
            stiffness_angular_nm_per_rad: PAPER_STIFFNESS_ANGULAR,
            limits_from: LimitsFrom::VelocityForce,
            saturation: Saturation::Norm,
            v_max_m_per_s: limits.linear.v_max,
            f_max_n: limits.linear.f_max,
            w_max_rad_per_s: limits.angular.v_max,
            tau_max_nm: limits.angular.f_max,
            max_displacement_m: PAPER_DISPLACEMENT_LINEAR,
            max_rotation_rad: PAPER_DISPLACEMENT_ANGULAR,
            damping: DampingChoice::Paper,
            damping_ratio: 1.0,
            nullspace_stiffness_nm_per_rad: nullspace.stiffness,
            nullspace_damping_nms_per_rad: nullspace.damping,
            nullspace_projector: nullspace.projector,
            joint_torque_max_nm: panda::TORQUE_MAX,
            torque_rate_max_nm_per_s: panda::TORQUE_RATE_MAX,
            coupling: false,
            coupling_stiffness_n_per_m: PAPER_COUPLING_STIFFNESS,
            coupling_max_error_m: PAPER_COUPLING_DISPLACEMENT,
            coupling_regulated: true,
            coupling_while_taught: false,
        }
    }
}

impl ControllerConfig {
    /// Refuses a stiffness eq. 14 would silently cap (the law would run at the cap while the
    /// manifest and a sweep's table showed the value asked for).
    pub fn check(&self) -> Result<(), String> {
        if self.limits_from != LimitsFrom::VelocityForce {
            return Ok(());
        }
        let caps = [
            (
                "stiffness_linear_n_per_m",
                self.stiffness_linear_n_per_m,
                "N/m",
                self.v_max_m_per_s,
                self.f_max_n,
                "v_max_m_per_s",
                "f_max_n",
            ),
            (
                "stiffness_angular_nm_per_rad",
                self.stiffness_angular_nm_per_rad,
                "Nm/rad",
                self.w_max_rad_per_s,
                self.tau_max_nm,
                "w_max_rad_per_s",
                "tau_max_nm",
            ),
        ];
        for (key, k, unit, v_max, f_max, v_key, f_key) in caps {
            let cap = BlockLimits { v_max, f_max }.max_stiffness();
            // Round-off of the default bounds (600.0000000000001) is not a request above it.
            if k > cap * (1.0 + 1e-9) {
                return Err(format!(
                    "`{key}` = {k} {unit} is above eq. 14's cap (F_max / 2 v_max)² = {cap:.1} \
                     {unit} for `{f_key}` = {f_max} and `{v_key}` = {v_max}: the law would run \
                     at {cap:.1}. Raise `{f_key}` or lower `{v_key}`, or set limits_from = \
                     \"displacement\" to saturate Δx at max_displacement_m instead"
                ));
            }
        }
        Ok(())
    }

    /// The per-arm law's parameters.
    pub fn impedance(&self) -> ImpedanceParams {
        let limits = match self.limits_from {
            LimitsFrom::VelocityForce => SafetyLimits {
                linear: BlockLimits {
                    v_max: self.v_max_m_per_s,
                    f_max: self.f_max_n,
                },
                angular: BlockLimits {
                    v_max: self.w_max_rad_per_s,
                    f_max: self.tau_max_nm,
                },
            },
            // The speed bound is the one the damping gives at Δx_max (D = 2ζ√K), so that eq. 9
            // gives back exactly Δx_max.
            LimitsFrom::Displacement => SafetyLimits {
                linear: BlockLimits::from_stiffness_displacement_and_ratio(
                    self.stiffness_linear_n_per_m,
                    self.max_displacement_m,
                    self.damping_ratio,
                ),
                angular: BlockLimits::from_stiffness_displacement_and_ratio(
                    self.stiffness_angular_nm_per_rad,
                    self.max_rotation_rad,
                    self.damping_ratio,
                ),
            },
        };
        ImpedanceParams {
            limits,
            saturation: self.saturation,
            damping: match self.damping {
                DampingChoice::Paper => DampingDesign::Paper {
                    zeta: self.damping_ratio,
                },
                DampingChoice::InertiaAware => DampingDesign::InertiaAware {
                    zeta: self.damping_ratio,
                },
            },
            nullspace: NullspaceParams {
                stiffness: self.nullspace_stiffness_nm_per_rad,
                damping: self.nullspace_damping_nms_per_rad,
                projector: self.nullspace_projector,
            },
            joints: JointLimits {
                torque_max: self.joint_torque_max_nm,
                torque_rate_max: self.torque_rate_max_nm_per_s,
                ..JointLimits::default()
            },
        }
    }

    /// The coupling, if on.
    pub fn coupling(&self) -> Option<CouplingParams> {
        self.coupling.then(|| self.coupling_params())
    }

    /// The coupling's parameters (whether or not it is on).
    pub fn coupling_params(&self) -> CouplingParams {
        let k = self.coupling_stiffness_n_per_m;
        CouplingParams {
            stiffness: k,
            saturation: self.saturation,
            regulated: self.coupling_regulated,
            ..CouplingParams::with_stiffness(k).with_max_error(self.coupling_max_error_m)
        }
    }
}

/// How a session starts (the approach to the demonstration's start) and ends.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutionConfig {
    /// The arms have reached their start within this distance, m (our choice).
    pub approach_tolerance_m: f64,
    /// The longest approach, s (at most 600).
    #[serde(deserialize_with = "bounded::up_to::<_, 600>")]
    pub approach_timeout_s: f64,
    /// An arm has finished within this distance of its demonstration's end, m.
    pub finish_tolerance_m: f64,
    /// ... and within this angle of its end orientation, rad.
    pub finish_tolerance_rad: f64,
    /// An execution ends at the latest after this many times the demonstration's duration
    /// (at most 100)...
    #[serde(deserialize_with = "bounded::up_to::<_, 100>")]
    pub max_duration_factor: f64,
    /// ... plus this, s (at most 600).
    #[serde(deserialize_with = "bounded::up_to::<_, 600>")]
    pub extra_time_s: f64,
    /// Binary grasp as the authors' gripper interface: a recorded width below
    /// `grasp_below_m` closes the gripper with its force limit; otherwise the recorded width
    /// is the servo's set point.
    pub binary_grasp: bool,
    /// The authors' grasp threshold, m (0.07).
    pub grasp_below_m: f64,
    /// How two arms keep time in an execution: "per_arm" (each arm its GGP and time belief,
    /// Algorithm 1) or "shared" (one time index for both arms, advancing only while both are
    /// within `shared_clock_within_m` of their recorded poses there, the stiffness not
    /// regulated: the authors' `execute_dual`, SIMPLe `dual_panda.py` at bcd86cb, with which
    /// they measured the final executions).
    #[serde(default)]
    pub clock: ClockChoice,
    /// The shared clock advances while both arms are within this of their poses, m (the
    /// authors' `attractor_distance_threshold`, 0.08).
    #[serde(default = "default_shared_within")]
    pub shared_clock_within_m: f64,
    /// Whether the grippers close at a bounded speed, as the Franka Hand does (false: the
    /// position servo alone, which shuts 8 cm in under 0.1 s).
    #[serde(default)]
    pub gripper_speed_limited: bool,
    /// That speed, m/s of opening (0.1: the authors' grasp speed, SIMPLe `panda.py` at
    /// bcd86cb).
    #[serde(default = "default_gripper_speed")]
    pub gripper_speed_m_per_s: f64,
}

/// The `execution.clock` setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockChoice {
    /// Each arm its own time belief.
    #[default]
    PerArm,
    /// One time index for both arms.
    Shared,
}

fn default_shared_within() -> f64 {
    0.08
}

fn default_gripper_speed() -> f64 {
    crate::execution::GRIPPER_SPEED
}

impl Default for ExecutionConfig {
    fn default() -> ExecutionConfig {
        let s = SessionParams::default();
        ExecutionConfig {
            approach_tolerance_m: s.approach_tolerance_m,
            approach_timeout_s: s.approach_timeout_s,
            finish_tolerance_m: s.finish_tolerance_m,
            finish_tolerance_rad: s.finish_tolerance_rad,
            max_duration_factor: s.max_duration_factor,
            extra_time_s: s.extra_time_s,
            binary_grasp: s.grasp_below_m.is_some(),
            grasp_below_m: s.grasp_below_m.unwrap_or(GRASP_BELOW_M),
            clock: ClockChoice::PerArm,
            shared_clock_within_m: default_shared_within(),
            gripper_speed_limited: s.gripper_speed_m_per_s.is_some(),
            gripper_speed_m_per_s: s
                .gripper_speed_m_per_s
                .unwrap_or(crate::execution::GRIPPER_SPEED),
        }
    }
}

/// The sizes, seed and logging of a study with trials.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// Trials, each with its own teaching and corrections (paper §V: 5; at most 1000).
    #[serde(deserialize_with = "bounded::count::<_, 1000>")]
    pub trials: usize,
    /// Executions of each trial's final policy (paper §V: 5; at most 1000).
    #[serde(deserialize_with = "bounded::count::<_, 1000>")]
    pub executions: usize,
    /// Seed: trial k draws its teacher and object poses from (seed, k).
    pub seed: u64,
    /// An execution succeeds when the object ends within this distance of the task's target,
    /// m (5 cm, our choice: the paper reports placements, not a radius).
    pub success_radius_m: f64,
    /// ... and tilted less than this from upright, degrees (10°, our choice).
    #[serde(default = "default_tilt")]
    pub success_tilt_deg: f64,
    /// ... and slipped less than this in the grasp, m (1 cm, our choice).
    #[serde(default = "default_slip")]
    pub slip_max_m: f64,
    /// Most correction rounds per trial; reaching it with the policy still failing is a
    /// failed trial (5, our choice; 0 runs the uncorrected policy: a negative control).
    #[serde(
        default = "default_rounds",
        deserialize_with = "bounded::count::<_, 100>"
    )]
    pub max_rounds: usize,
    /// Rate of the logged time series, Hz (the control loop runs at 1 kHz).
    pub log_rate_hz: f64,
    /// Whether each execution's time series is written (off in sweeps, to keep them small).
    pub time_series: bool,
    /// Whether every session of every trial (demonstrations, corrections, executions) is kept
    /// as a run folder, trial_K/runs/NAME/, for `simple render` and `simple export lerobot`
    /// (off: only trial 0's three runs of the video, to keep results/ small).
    #[serde(default)]
    pub keep_every_run: bool,
}

impl Default for Protocol {
    fn default() -> Protocol {
        Protocol {
            trials: 5,
            executions: 5,
            seed: 0,
            success_radius_m: SUCCESS_RADIUS_M,
            success_tilt_deg: default_tilt(),
            slip_max_m: default_slip(),
            max_rounds: default_rounds(),
            log_rate_hz: 50.0,
            time_series: true,
            keep_every_run: false,
        }
    }
}

fn default_tilt() -> f64 {
    10.0
}

fn default_slip() -> f64 {
    0.01
}

fn default_rounds() -> usize {
    5
}

/// The session parameters of these sections, following `object` (a body name) if given.
pub fn session_params(
    policy: &PolicyConfig,
    controller: &ControllerConfig,
    execution: &ExecutionConfig,
    log_rate_hz: f64,
    object: Option<&str>,
) -> SessionParams {
    SessionParams {
        rate_hz: policy.rate_hz,
        log_rate_hz,
        ggp: policy.ggp(),
        impedance: controller.impedance(),
        stiffness_linear: controller.stiffness_linear_n_per_m,
        stiffness_angular: controller.stiffness_angular_nm_per_rad,
        coupling: controller.coupling(),
        approach_tolerance_m: execution.approach_tolerance_m,
        approach_timeout_s: execution.approach_timeout_s,
        finish_tolerance_m: execution.finish_tolerance_m,
        finish_tolerance_rad: execution.finish_tolerance_rad,
        max_duration_factor: execution.max_duration_factor,
        extra_time_s: execution.extra_time_s,
        grasp_below_m: execution.binary_grasp.then_some(execution.grasp_below_m),
        object: object.map(str::to_owned),
        clock: match execution.clock {
            ClockChoice::PerArm => Clock::PerArm,
            ClockChoice::Shared => Clock::Shared {
                within_m: execution.shared_clock_within_m,
            },
        },
        gripper_speed_m_per_s: execution
            .gripper_speed_limited
            .then_some(execution.gripper_speed_m_per_s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_parameters_the_studies_ran_with() {
        let s = session_params(
            &PolicyConfig::default(),
            &ControllerConfig::default(),
            &ExecutionConfig::default(),
            50.0,
            None,
        );
        let d = SessionParams::default();
        assert_eq!(s.impedance, d.impedance);
        assert_eq!(s.rate_hz, d.rate_hz);
        assert_eq!(
            (s.stiffness_linear, s.stiffness_angular),
            (d.stiffness_linear, d.stiffness_angular)
        );
        assert_eq!(s.grasp_below_m, d.grasp_below_m);
        assert_eq!(s.coupling, None);
        let g = PolicyConfig::default().ggp();
        assert_eq!(
            (
                g.state,
                g.lambda_pose,
                g.lambda_time,
                g.time_cost_cap,
                g.lookahead
            ),
            (
                d.ggp.state,
                d.ggp.lambda_pose,
                d.ggp.lambda_time,
                d.ggp.time_cost_cap,
                d.ggp.lookahead
            )
        );
        // σ_th set explicitly is the kernel's own.
        assert_eq!(g.sigma_threshold, Some(Kernel::NegExp.sigma_threshold()));
        let coupled = ControllerConfig {
            coupling: true,
            ..ControllerConfig::default()
        };
        assert_eq!(coupled.coupling(), Some(CouplingParams::default()));
    }

    #[test]
    fn the_displacement_form_keeps_delta_x_whatever_the_stiffness() {
        let c = ControllerConfig {
            limits_from: LimitsFrom::Displacement,
            stiffness_linear_n_per_m: 400.0,
            ..ControllerConfig::default()
        };
        let (k, dx) = c.impedance().limits.linear.to_stiffness_and_displacement();
        assert!(
            (k - 400.0).abs() < 1e-9 && (dx - 0.05).abs() < 1e-12,
            "{k} {dx}"
        );
        // The paper's form with the paper's numbers is the same bound at 600 N/m.
        let p = ControllerConfig::default().impedance().limits.linear;
        let (k, dx) = p.to_stiffness_and_displacement();
        assert!(
            (k - 600.0).abs() < 1e-9 && (dx - 0.05).abs() < 1e-12,
            "{k} {dx}"
        );
    }
}

/// Deserialisers that refuse sizes no run needs before anything is allocated for them (a
/// billion trials would otherwise ask for gigabytes of unit names, or a day-long execution
/// hang a batch): the caps are our choice, far above the paper's sizes.
pub mod bounded {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    /// A count of at most `MAX`.
    pub fn count<'de, D: Deserializer<'de>, const MAX: usize>(d: D) -> Result<usize, D::Error> {
        let v = usize::deserialize(d)?;
        if v > MAX {
            return Err(D::Error::custom(format!(
                "{v} is more than this tool runs (at most {MAX})"
            )));
        }
        Ok(v)
    }

    /// A finite, non-negative number of at most `MAX` (seconds, or a factor).
    pub fn up_to<'de, D: Deserializer<'de>, const MAX: u32>(d: D) -> Result<f64, D::Error> {
        let v = f64::deserialize(d)?;
        if !(v.is_finite() && (0.0..=f64::from(MAX)).contains(&v)) {
            return Err(D::Error::custom(format!(
                "{v:e} is not a number from 0 to {MAX}"
            )));
        }
        Ok(v)
    }
}
