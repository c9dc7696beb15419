//! Pose errors in the world frame.

use nalgebra::{UnitQuaternion, Vector3};

/// Rotation from `current` to `goal` as an axis-angle vector (axis · angle, rad) in the world
/// frame: the angular part of Δx = x_g − x. It is the log of q_g q⁻¹, taken on the shorter
/// way round: q and −q are the same rotation, so the hemisphere is chosen with w ≥ 0 and the
/// angle is always in [0, π].
pub fn orientation_error(
    goal: &UnitQuaternion<f64>,
    current: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let mut rel = (goal * current.inverse()).into_inner();
    if rel.w < 0.0 {
        rel = -rel;
    }
    UnitQuaternion::new_unchecked(rel).scaled_axis()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_is_the_world_frame_axis_angle_and_ignores_the_quaternion_sign() {
        let current = UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2);
        let turn = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.7));
        let goal = turn * current;
        let e = orientation_error(&goal, &current);
        assert!((e - Vector3::new(0.0, 0.0, 0.7)).norm() < 1e-12);
        // The same goal written with the opposite sign gives the same error.
        let flipped = UnitQuaternion::new_unchecked(-goal.into_inner());
        assert!((orientation_error(&flipped, &current) - e).norm() < 1e-12);
        // A rotation of 350° is reported as −10°, the short way.
        let long = UnitQuaternion::from_scaled_axis(Vector3::new(350f64.to_radians(), 0.0, 0.0));
        let e = orientation_error(&(long * current), &current);
        assert!((e - Vector3::new(-10f64.to_radians(), 0.0, 0.0)).norm() < 1e-9);
    }
}
