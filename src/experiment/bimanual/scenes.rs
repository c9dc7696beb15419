//! The scenes of the dual-arm studies as configured: the crate scenes ([`CrateScene`]) and the
//! hand-over's box scene ([`BoxScene`]), each turned into the `SceneParams` of its presets.

use crate::scene::{CrateSpec, SceneParams};

/// The crate scenes (crate_async; crate_sync, whose corrections and executions have the crate
/// on a support).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrateScene {
    /// The crate.
    #[serde(rename = "crate")]
    pub crate_box: CrateSpec,
    /// Sliding friction of the plates' pads (1.5, our choice: a high-grip foam).
    pub pad_friction: f64,
    /// Time constant of the foam's contact, s (MuJoCo solref; 0.2, measured to compress by
    /// about 3 cm under a 50 N squeeze, tests/crate_grasp.rs).
    pub foam_time_constant_s: f64,
    /// Height of the support the crate stands on in crate_sync's corrections and
    /// executions, m (0.12, our choice).
    pub support_height_m: f64,
    /// The crate is put down within ± this of its nominal position on x and y, m (1 cm).
    #[serde(deserialize_with = "crate::experiment::config::bounded::up_to::<_, 1>")]
    pub start_jitter_m: f64,
    /// MuJoCo's noslip iterations (the contact fix: 0 lets a held crate creep down the soft
    /// foam at about 1 mm/s whatever the squeeze, so that 10 s of carrying alone breaks the
    /// 1 cm slip limit; [`NOSLIP_ITERATIONS`] holds it, tests/crate_grasp.rs). A
    /// configuration without this key (a manifest from before it) gets 0, as it ran.
    #[serde(default)]
    pub noslip_iterations: u32,
}

/// The noslip iterations of the dual-arm studies' scenes: 5, the least that brought a held
/// crate's creep to zero in a rig of two pads squeezing it (issue 22), and the value of the
/// committed scenes (`scene::NOSLIP_ITERATIONS`).
pub const NOSLIP_ITERATIONS: u32 = crate::scene::NOSLIP_ITERATIONS;

impl Default for CrateScene {
    fn default() -> CrateScene {
        let d = SceneParams::crate_scene();
        CrateScene {
            crate_box: CrateSpec::default(),
            pad_friction: d.pad_friction,
            foam_time_constant_s: d.foam_solref[0],
            support_height_m: crate::scene::CRATE_SUPPORT_HEIGHT,
            start_jitter_m: 0.01,
            noslip_iterations: d.noslip_iterations,
        }
    }
}

impl CrateScene {
    /// The scene with the crate on the table.
    pub fn low(&self) -> SceneParams {
        self.soften(SceneParams::crate_scene_with(&self.crate_box))
    }

    /// The scene with the crate on its support.
    pub fn high(&self) -> SceneParams {
        self.soften(SceneParams::crate_high_with(
            &self.crate_box,
            self.support_height_m,
        ))
    }

    fn soften(&self, mut p: SceneParams) -> SceneParams {
        p.pad_friction = self.pad_friction;
        p.foam_solref[0] = self.foam_time_constant_s;
        p.noslip_iterations = self.noslip_iterations;
        p
    }
}

/// Around what the hand-over's box is put back between executions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PutBackAround {
    /// Where the box stood when the right arm was taught.
    #[default]
    Taught,
    /// The scene's nominal spot.
    Nominal,
}

/// The hand-over box.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxScene {
    /// Mass, kg (0.1).
    pub box_mass_kg: f64,
    /// Sliding friction (1.0).
    pub box_friction: f64,
    /// The box starts within ± this of its spot on x and y, m (1 cm).
    #[serde(deserialize_with = "crate::experiment::config::bounded::up_to::<_, 1>")]
    pub start_jitter_m: f64,
    /// The experimenter puts the box back for each execution within ± this of where it stood
    /// when the right arm was taught, on x and y, m (5 mm: inside an outline they traced on the
    /// table around the box when it was taught, 5 mm wider than the box on each side as the
    /// scene's place markers are; our choice of how a person uses such a mark. It was ± 2 cm
    /// around the nominal spot, which with a 3 cm box in a 2 cm-long finger pad put half the
    /// grasps off the pads, issue 22).
    pub replace_jitter_m: f64,
    /// ... turned within ± this about z, degrees (3°: its edges lined up with the outline's
    /// by eye; our choice).
    pub replace_yaw_deg: f64,
    /// Around what the box is put back: `"taught"`, where it stood when the right arm was
    /// taught (ours), or `"nominal"`, the scene's spot, as before issue 22 (the control of the
    /// put-back maps: a person who does not mark where the box stood).
    #[serde(default)]
    pub replace_around: PutBackAround,
    /// MuJoCo's noslip iterations (the contact fix, as the crate scenes'; a configuration
    /// without this key, from before it, gets 0, as it ran).
    #[serde(default)]
    pub noslip_iterations: u32,
}

impl Default for BoxScene {
    fn default() -> BoxScene {
        BoxScene {
            box_mass_kg: 0.1,
            box_friction: 1.0,
            start_jitter_m: 0.01,
            replace_jitter_m: 0.005,
            replace_yaw_deg: 3.0,
            replace_around: PutBackAround::Taught,
            noslip_iterations: SceneParams::handover().noslip_iterations,
        }
    }
}

impl BoxScene {
    /// The hand-over scene with this box.
    pub fn scene(&self) -> SceneParams {
        let mut p = SceneParams::handover();
        if let Some(b) = p.objects.first_mut() {
            b.mass = self.box_mass_kg;
            b.friction = self.box_friction;
        }
        p.noslip_iterations = self.noslip_iterations;
        p
    }
}
