//! The task objects as the experimenter handles them: put down at a pose with a hand's
//! precision (a uniform offset within a few centimetres).

use nalgebra::Vector3;

use crate::execution::Session;
use crate::mujoco::MjError;
use crate::rng::Rng;

/// A uniform offset in the horizontal plane within ± `half` m on x and y.
pub fn jitter(rng: &mut Rng, half: f64) -> Vector3<f64> {
    Vector3::new(
        rng.uniform_in(-half, half),
        rng.uniform_in(-half, half),
        0.0,
    )
}

/// Moves the free body whose free joint is `joint` to `pos` (upright, at rest) and refreshes
/// the arm states.
pub fn place_free_body(
    session: &mut Session,
    joint: &str,
    pos: Vector3<f64>,
) -> Result<(), MjError> {
    let plant = session.plant_mut();
    let model = plant.data.model();
    let j = model.joint(joint)?;
    let (qa, va) = (model.joint_qpos_adr(j), model.joint_dof_adr(j));
    let qpos = plant.data.qpos_mut();
    qpos[qa..qa + 3].copy_from_slice(pos.as_slice());
    qpos[qa + 3..qa + 7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
    plant.data.qvel_mut()[va..va + 6].fill(0.0);
    plant.refresh()
}
