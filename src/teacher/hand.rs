//! [`HandParams`]: how a person's hand holds an end-effector (the `teacher` section of a
//! study's configuration; the keys carry their units).

/// How a person's hand holds an end-effector (the `teacher` section of a study's
/// configuration; the keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandParams {
    /// Grip stiffness, N/m: a firm grasp (our choice).
    #[serde(rename = "hand_stiffness_n_per_m")]
    pub stiffness: f64,
    /// Grip damping, N·s/m (our choice).
    #[serde(rename = "hand_damping_ns_per_m")]
    pub damping: f64,
    /// The largest force a person applies comfortably when guiding a robot, N (about 50 N).
    #[serde(rename = "force_max_n")]
    pub force_max: f64,
    /// Rotational grip stiffness, Nm/rad.
    #[serde(rename = "hand_rot_stiffness_nm_per_rad")]
    pub rot_stiffness: f64,
    /// Rotational grip damping, Nm·s/rad.
    #[serde(rename = "hand_rot_damping_nms_per_rad")]
    pub rot_damping: f64,
    /// Bound on the torque the hand applies, Nm.
    #[serde(rename = "torque_max_nm")]
    pub torque_max: f64,
    /// Tremor amplitude per axis, m (physiological tremor is well under a millimetre at the
    /// hand).
    #[serde(rename = "tremor_m")]
    pub tremor_m: f64,
    /// Tremor frequency, Hz (physiological tremor is 8–12 Hz).
    #[serde(rename = "tremor_hz")]
    pub tremor_hz: f64,
    /// Speed along a demonstrated path, m/s.
    #[serde(rename = "speed_m_per_s")]
    pub speed: f64,
    /// Spread of the speed between trials: each trial's teacher moves at a factor drawn
    /// uniformly from [1 − spread, 1 + spread] (people are never equally fast twice; ±10 %,
    /// our choice).
    #[serde(rename = "speed_spread")]
    pub speed_spread: f64,
}

impl Default for HandParams {
    fn default() -> HandParams {
        HandParams {
            stiffness: 3000.0,
            damping: 100.0,
            force_max: 50.0,
            rot_stiffness: 20.0,
            rot_damping: 1.0,
            torque_max: 5.0,
            tremor_m: 0.0005,
            tremor_hz: 9.0,
            speed: 0.15,
            speed_spread: 0.1,
        }
    }
}
