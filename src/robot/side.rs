//! [`Side`]: which of the two arms.

/// The two arms, named from the viewpoint of a person facing the robots: right is +y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The arm on −y.
    Left,
    /// The arm on +y.
    Right,
}

impl Side {
    /// Both arms, in session order (left 0, right 1).
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The prefix of every name belonging to this arm.
    pub fn prefix(self) -> &'static str {
        match self {
            Side::Left => "left_",
            Side::Right => "right_",
        }
    }

    /// The side of y the arm is mounted on.
    pub fn y_sign(self) -> f64 {
        match self {
            Side::Left => -1.0,
            Side::Right => 1.0,
        }
    }

    /// "left" or "right", as in file names, CSV cells and the command line.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// Position in [`Side::BOTH`]: the arm's index in a dual-arm session (left 0, right 1).
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
}

/// A name that is not an arm's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown arm {0:?}: expected left or right")]
pub struct UnknownSide(pub String);

impl std::str::FromStr for Side {
    type Err = UnknownSide;
    fn from_str(s: &str) -> Result<Side, UnknownSide> {
        match s {
            "left" => Ok(Side::Left),
            "right" => Ok(Side::Right),
            other => Err(UnknownSide(other.to_owned())),
        }
    }
}

impl std::fmt::Display for Side {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
