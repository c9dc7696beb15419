//! Poses as numbers: a position and a unit quaternion stated as w, x, y, z, with w ≥ 0 (q and
//! −q are the same rotation; one is reported).

/// A unit quaternion as w, x, y, z with w ≥ 0.
pub fn quat_wxyz(q: &nalgebra::UnitQuaternion<f64>) -> [f64; 4] {
    let q = q.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// A rigid pose: position, m, and unit quaternion w, x, y, z (w ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pose {
    /// Position, m.
    pub pos: [f64; 3],
    /// Orientation, w, x, y, z.
    pub quat: [f64; 4],
}

impl Pose {
    /// From a position and a row-major rotation matrix (MuJoCo's `site_xmat` layout).
    pub fn from_pos_mat(pos: [f64; 3], mat: [f64; 9]) -> Pose {
        let m = nalgebra::Matrix3::from_row_slice(&mat);
        let q = nalgebra::UnitQuaternion::from_rotation_matrix(
            &nalgebra::Rotation3::from_matrix_unchecked(m),
        );
        Pose::from_iso(&nalgebra::Isometry3::from_parts(pos.into(), q))
    }

    /// From a position and a quaternion w, x, y, z (normalised here).
    pub fn from_pos_quat(pos: [f64; 3], quat: [f64; 4]) -> Pose {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            quat[0], quat[1], quat[2], quat[3],
        ));
        Pose::from_iso(&nalgebra::Isometry3::from_parts(pos.into(), q))
    }

    /// From an isometry.
    pub fn from_iso(iso: &nalgebra::Isometry3<f64>) -> Pose {
        Pose {
            pos: iso.translation.vector.into(),
            quat: quat_wxyz(&iso.rotation),
        }
    }

    /// As an isometry.
    pub fn to_iso(&self) -> nalgebra::Isometry3<f64> {
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            self.quat[0],
            self.quat[1],
            self.quat[2],
            self.quat[3],
        ));
        nalgebra::Isometry3::from_parts(self.pos.into(), q)
    }

    /// This pose expressed in `frame` (both given in the same parent frame).
    pub fn relative_to(&self, frame: &Pose) -> Pose {
        Pose::from_iso(&(frame.to_iso().inverse() * self.to_iso()))
    }
}
