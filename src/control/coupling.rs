//! The dual-arm coupling spring–damper between the two end-effectors (paper eq. 16–17):
//! F_c^l = K_c (x_r − x_l − Δx_rel^des) + D_c (ẋ_r − ẋ_l), and F_c^r = −F_c^l. Translational
//! only; saturated (eq. 9, 14) and regulated (eq. 15) like the per-arm terms.

use nalgebra::Vector3;

use super::stiffness::{saturate_displacement, BlockLimits, Principal, Saturation};
use crate::robot::ArmState;

/// Coupling parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CouplingParams {
    /// K_c, N/m: 800 at paper time (the authors' SIMPLe code at the paper's time, `execute_dual`).
    pub stiffness: f64,
    /// Its safety limits; the default saturates the relative error at 0.05 m (the authors'
    /// delta_lim), i.e. 40 N at √800·0.05/2 ≈ 0.71 m/s.
    pub limits: BlockLimits,
    /// How the relative error is saturated (the arms' mode).
    pub saturation: Saturation,
    /// Whether K_c is regulated by the arms' uncertainty (eq. 15), as the paper says of the
    /// coupling (§IV-E: "saturated and regulated similarly"). The authors' code does not
    /// regulate it: its K_c is a constant set for `execute_dual`.
    pub regulated: bool,
}

/// The coupling forces of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CouplingForces {
    /// On the left end-effector, N.
    pub left: Vector3<f64>,
    /// On the right end-effector, N (−left).
    pub right: Vector3<f64>,
    /// The spring part K_c e of `left`, N: what the coupling's F_max bounds.
    pub spring: Vector3<f64>,
}

/// Paper-time coupling stiffness, N/m.
pub const PAPER_COUPLING_STIFFNESS: f64 = 800.0;
/// Saturation of the relative position error, m.
pub const PAPER_COUPLING_DISPLACEMENT: f64 = 0.05;

impl Default for CouplingParams {
    fn default() -> CouplingParams {
        CouplingParams::with_stiffness(PAPER_COUPLING_STIFFNESS)
    }
}

impl CouplingParams {
    /// K_c with the limits of the (K_c, 0.05 m) form, so that the relative error is saturated
    /// at 0.05 m whatever K_c is. K_c = 0 disables the coupling.
    pub fn with_stiffness(stiffness: f64) -> CouplingParams {
        CouplingParams {
            stiffness,
            limits: BlockLimits {
                v_max: 0.0,
                f_max: 0.0,
            },
            saturation: Saturation::Norm,
            regulated: true,
        }
        .with_max_error(PAPER_COUPLING_DISPLACEMENT)
    }

    /// These parameters with the relative error saturated at `max_error_m`, m: the limits of
    /// the (K_c, Δx_max) form.
    pub fn with_max_error(self, max_error_m: f64) -> CouplingParams {
        // With K_c = 0 the limits are irrelevant; keep them finite.
        let k_for_limits = if self.stiffness > 0.0 {
            self.stiffness
        } else {
            PAPER_COUPLING_STIFFNESS
        };
        CouplingParams {
            limits: BlockLimits::from_stiffness_and_displacement(k_for_limits, max_error_m),
            ..self
        }
    }
}

/// The coupling forces on the left and the right end-effector, N. `desired_rel` is
/// Δx_rel^des = x_r^des − x_l^des, from the two arms' goals; `beta` regulates K_c (when
/// `params.regulated`).
pub fn coupling_forces(
    left: &ArmState,
    right: &ArmState,
    desired_rel: &Vector3<f64>,
    params: &CouplingParams,
    beta: f64,
) -> CouplingForces {
    let beta = if params.regulated { beta } else { 1.0 };
    let k = Principal::isotropic(params.stiffness)
        .saturated(&params.limits)
        .scaled(beta);
    let (km, dm) = (k.matrix(), k.paper_damping());
    let error = right.pos - left.pos - desired_rel;
    let error = saturate_displacement(&error, &km, &dm, &params.limits, params.saturation);
    let rel_vel = right.twist.fixed_rows::<3>(0) - left.twist.fixed_rows::<3>(0);
    let spring = km * error;
    let left = spring + dm * rel_vel;
    CouplingForces {
        left,
        right: -left,
        spring,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_are_opposite_saturated_and_vanish_at_the_desired_offset() {
        let mut l = ArmState::default();
        let mut r = ArmState::default();
        l.pos = Vector3::new(0.5, -0.2, 0.3);
        r.pos = Vector3::new(0.5, 0.2, 0.3);
        let p = CouplingParams::default();
        let desired = Vector3::new(0.0, 0.4, 0.0);
        let c = coupling_forces(&l, &r, &desired, &p, 1.0);
        assert!(c.left.norm() < 1e-12 && c.right.norm() < 1e-12);
        // 1 cm too far apart: the left arm is pulled towards the right with 8 N.
        r.pos.y += 0.01;
        let c = coupling_forces(&l, &r, &desired, &p, 1.0);
        assert!((c.left - Vector3::new(0.0, 8.0, 0.0)).norm() < 1e-9);
        assert_eq!(c.right, -c.left);
        assert_eq!(c.spring, c.left);
        // Regulated by β = ½ (the paper), or not (the authors' code).
        let half = coupling_forces(&l, &r, &desired, &p, 0.5);
        assert!((half.left.y - 4.0).abs() < 1e-9);
        let fixed = CouplingParams {
            regulated: false,
            ..p
        };
        assert_eq!(coupling_forces(&l, &r, &desired, &fixed, 0.5).left, c.left);
        // 30 cm too far: saturated at 0.05 m, i.e. 40 N.
        r.pos.y += 0.29;
        let c = coupling_forces(&l, &r, &desired, &p, 1.0);
        assert!((c.left.norm() - 40.0).abs() < 1e-9);
        // Disabled.
        let c = coupling_forces(&l, &r, &desired, &CouplingParams::with_stiffness(0.0), 1.0);
        assert_eq!(c.left, Vector3::zeros());
    }
}
