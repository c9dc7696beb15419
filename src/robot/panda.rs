//! The Franka Emika Panda, as numbers: kinematics, limits, dynamics, friction.
//!
//! Sources:
//! - \[D\] Franka docs, `control_parameters.rst` and `control-parameters-joint-panda.csv`:
//!   modified-DH table, joint, velocity and torque limits.
//! - \[G\] Gaz et al., "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of
//!   Feasible Parameters Using Penalty-Based Optimization", RA-L 2019, Tables I, VIII, IX:
//!   link masses, centres of mass, inertias, friction.
//! - \[FR\] franka_ros 0.10.2, `inertial.yaml` and `franka_hand.xacro`: link 0, hand and fingers.
//! - \[M\] MuJoCo Menagerie `franka_emika_panda`: joint damping and armature.
//! - \[TUD\] TU Delft bimanual setup, `end_effector_*.json`: the plate end-effector.

/// One row of the modified (Craig) Denavit–Hartenberg table: the frame of joint i is reached
/// from frame i−1 by Rx(α) · Tx(a) · Tz(d) · Rz(q). All θ offsets are 0. Source: \[D\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MdhRow {
    /// a, m.
    pub a: f64,
    /// d, m.
    pub d: f64,
    /// α, rad.
    pub alpha: f64,
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Rows for joints 1–7 \[D\].
pub const MDH: [MdhRow; 7] = [
    MdhRow {
        a: 0.0,
        d: 0.333,
        alpha: 0.0,
    },
    MdhRow {
        a: 0.0,
        d: 0.0,
        alpha: -HALF_PI,
    },
    MdhRow {
        a: 0.0,
        d: 0.316,
        alpha: HALF_PI,
    },
    MdhRow {
        a: 0.0825,
        d: 0.0,
        alpha: HALF_PI,
    },
    MdhRow {
        a: -0.0825,
        d: 0.384,
        alpha: -HALF_PI,
    },
    MdhRow {
        a: 0.0,
        d: 0.0,
        alpha: HALF_PI,
    },
    MdhRow {
        a: 0.088,
        d: 0.0,
        alpha: HALF_PI,
    },
];

/// The flange frame: a pure translation along z of link 7 \[D\].
pub const FLANGE_D: f64 = 0.107;

/// Joint position limits [min, max], rad \[D\].
pub const JOINT_RANGE: [[f64; 2]; 7] = [
    [-2.8973, 2.8973],
    [-1.7628, 1.7628],
    [-2.8973, 2.8973],
    [-3.0718, -0.0698],
    [-2.8973, 2.8973],
    [-0.0175, 3.7525],
    [-2.8973, 2.8973],
];

/// Joint velocity limits, rad/s \[D\].
pub const JOINT_VELOCITY_MAX: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];

/// Joint torque limits, Nm \[D\].
pub const TORQUE_MAX: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

/// Joint torque-rate limit, Nm/s \[D\] (libfranka subtracts a 1e-3 margin).
pub const TORQUE_RATE_MAX: f64 = 1000.0;

/// Rigid-body parameters of one link, in its MDH frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInertial {
    /// kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: [f64; 3],
    /// Inertia about the centre of mass on the link-frame axes, in MuJoCo `fullinertia` order
    /// (ixx, iyy, izz, ixy, ixz, iyz), kg·m².
    pub inertia: [f64; 6],
}

/// Links 0 (the base, \[FR\]) to 7 (\[G\] Tables VIII/IX). Total 16.69 kg.
pub const LINKS: [LinkInertial; 8] = [
    LinkInertial {
        mass: 0.629769,
        com: [-0.041018, -0.00014, 0.049974],
        inertia: [0.00315, 0.00388, 0.004285, 8.2904e-7, 0.00015, 8.2299e-6],
    },
    LinkInertial {
        mass: 4.970684,
        // [G] marks c1z "don't care": it lies on the joint-1 axis' line of action.
        com: [0.003875, 0.002081, -0.04762],
        inertia: [0.70337, 0.70661, 0.009117, -1.39e-4, 6.772e-3, 0.019169],
    },
    LinkInertial {
        mass: 0.646926,
        com: [-0.003141, -0.02872, 0.003495],
        inertia: [0.007962, 0.02811, 0.025995, -3.925e-3, 0.010254, 7.04e-4],
    },
    LinkInertial {
        mass: 3.228604,
        com: [0.027518, 0.039252, -0.066502],
        inertia: [0.037242, 0.036155, 0.01083, -4.761e-3, -0.011396, -0.012805],
    },
    LinkInertial {
        mass: 3.587895,
        com: [-0.05317, 0.104419, 0.027454],
        inertia: [0.025853, 0.019552, 0.028323, 7.796e-3, -1.332e-3, 8.641e-3],
    },
    LinkInertial {
        mass: 1.225946,
        com: [-0.011953, 0.041065, -0.038437],
        inertia: [0.035549, 0.029474, 0.008627, -2.117e-3, -4.037e-3, 2.29e-4],
    },
    LinkInertial {
        mass: 1.666555,
        com: [0.060149, -0.014117, -0.010517],
        inertia: [0.001964, 0.004354, 0.005433, 1.09e-4, -1.158e-3, 3.41e-4],
    },
    LinkInertial {
        mass: 0.735522,
        com: [0.010517, -0.004252, 0.061597],
        inertia: [0.012516, 0.010027, 0.004815, -4.28e-4, -1.196e-3, -7.41e-4],
    },
];

/// Viscous joint damping, Nm·s/rad \[M\].
pub const JOINT_DAMPING: f64 = 1.0;

/// Reflected rotor inertia added to each joint, kg·m² \[M\].
pub const JOINT_ARMATURE: f64 = 0.1;

/// Coulomb friction per joint, Nm: the saturation level of the identified sigmoid friction
/// model of \[G\] Table I (τ_f saturates near 0.25–0.30, 0.39–0.49, 0.25–0.39, 0.58–0.70,
/// 0.37–0.47, 0.12–0.18, 0.28–0.29 Nm), as the Franka documentation \[D\] suggests for simulation.
pub const JOINT_FRICTION_LOSS: [f64; 7] = [0.3, 0.45, 0.3, 0.65, 0.4, 0.15, 0.3];

/// The TU Delft plate end-effector \[TUD\]: mass, centre of mass and inertia.
pub const PLATE: LinkInertial = LinkInertial {
    mass: 0.382,
    com: [0.0, 0.0, 0.018],
    inertia: [0.001, 0.001, 0.001, 0.0, 0.0, 0.0],
};

/// Flange to plate surface: a pure translation along the flange z axis, m \[TUD\].
pub const PLATE_OFFSET: f64 = 0.05;

/// The Franka Hand body \[FR\]: mass, centre of mass, inertia (in the hand frame).
pub const HAND: LinkInertial = LinkInertial {
    mass: 0.73,
    com: [-0.01, 0.0, 0.03],
    inertia: [0.001, 0.0025, 0.0017, 0.0, 0.0, 0.0],
};

/// One finger of the Franka Hand \[FR\].
pub const FINGER: LinkInertial = LinkInertial {
    mass: 0.015,
    com: [0.0, 0.0, 0.0],
    inertia: [2.375e-6, 2.375e-6, 7.5e-7, 0.0, 0.0, 0.0],
};

/// The hand is mounted on the flange rotated by −π/4 about z [FR `franka_robot.xacro`].
pub const HAND_YAW: f64 = -std::f64::consts::FRAC_PI_4;

/// Hand frame to tool centre point along z, m [FR `franka_hand.xacro`].
pub const HAND_TCP_OFFSET: f64 = 0.1034;

/// Hand frame to the finger joints along z, m \[M\].
pub const FINGER_BASE_OFFSET: f64 = 0.0584;

/// Largest opening between the fingers, m (0.04 m per finger) \[M\].
pub const GRIPPER_MAX_OPENING: f64 = 0.08;

/// The "ready" configuration of libfranka's examples and franka_ros, rad.
pub const Q_READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
