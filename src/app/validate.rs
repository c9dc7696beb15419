//! The shared validators of the command line: each turns one flag's text into a typed value
//! or an [`ArgError`] that names the flag's problem. clap calls them as value parsers, so a
//! bad value exits 2 before any work starts.

use std::path::PathBuf;

use crate::robot::{Side, UnknownSide};

/// A bad argument or a bad combination of arguments.
#[derive(Debug, thiserror::Error)]
pub enum ArgError {
    /// Not a number, or not in the flag's range.
    #[error("{value:?}: expected {expected}")]
    Number {
        /// What was given.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
    /// Not an arm.
    #[error(transparent)]
    Side(#[from] UnknownSide),
    /// `ARM=FILE` without the `=`.
    #[error("{0:?}: expected ARM=FILE, e.g. right=demo.csv")]
    DemoSpec(String),
    /// A `--push`/`--hold` that is not `ARM:START:END[:FX,FY,FZ]`.
    #[error("{0:?}: expected ARM:START:END[:FX,FY,FZ] with 0 ≤ START < END (s) and a force in N")]
    ActionSpec(String),
    /// Joint angles that are not seven finite numbers.
    #[error("--q {0:?}: expected seven finite joint angles in rad, comma-separated")]
    Joints(String),
    /// A joint angle outside its range.
    #[error("q{joint} = {value} rad is outside the joint range [{lo}, {hi}]")]
    JointRange {
        /// 1–7.
        joint: usize,
        /// The angle.
        value: f64,
        /// The range, rad.
        lo: f64,
        /// See `lo`.
        hi: f64,
    },
    /// No `--demo` given.
    #[error("give at least one --demo ARM=FILE")]
    NoDemo,
    /// Two `--demo` for one arm.
    #[error("--demo {side} given twice")]
    DemoTwice {
        /// The arm.
        side: Side,
    },
    /// A `--demo` file without the arm it is given for.
    #[error("{path}: no {side} arm in it")]
    DemoArm {
        /// The file.
        path: PathBuf,
        /// The arm.
        side: Side,
    },
    /// A `--push` without its force.
    #[error("--push {0}: needs a force FX,FY,FZ in N")]
    PushOffset(String),
    /// A folder that cannot be written.
    #[error("cannot write into {dir}: {source}")]
    NotWritable {
        /// The folder.
        dir: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A bad `--shard`.
    #[error(transparent)]
    Shard(#[from] crate::experiment::engine::BadShard),
}

fn number(s: &str, expected: &'static str, ok: impl Fn(f64) -> bool) -> Result<f64, ArgError> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite() && ok(*v))
        .ok_or_else(|| ArgError::Number {
            value: s.to_owned(),
            expected,
        })
}

/// A rate in (0, 1000] Hz (the control loop runs at 1 kHz).
pub fn rate_hz(s: &str) -> Result<f64, ArgError> {
    number(s, "a rate in (0, 1000] Hz", |v| v > 0.0 && v <= 1000.0)
}

/// A finite number > 0.
pub fn positive(s: &str) -> Result<f64, ArgError> {
    number(s, "a finite number > 0", |v| v > 0.0)
}

/// A finite number ≥ 0.
pub fn non_negative(s: &str) -> Result<f64, ArgError> {
    number(s, "a finite number ≥ 0", |v| v >= 0.0)
}

/// Any finite number.
pub fn finite(s: &str) -> Result<f64, ArgError> {
    number(s, "a finite number", |_| true)
}

/// `left` or `right`.
pub fn side(s: &str) -> Result<Side, ArgError> {
    Ok(s.parse()?)
}

/// A shard K/N.
pub fn shard(s: &str) -> Result<crate::experiment::engine::Shard, ArgError> {
    Ok(s.parse()?)
}

/// Seven finite joint angles, rad, comma-separated.
pub fn joint_angles(s: &str) -> Result<[f64; 7], ArgError> {
    let values: Option<Vec<f64>> = s
        .split(',')
        .map(|v| v.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    values
        .and_then(|v| <[f64; 7]>::try_from(v.as_slice()).ok())
        .ok_or_else(|| ArgError::Joints(s.to_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validators_accept_their_range_and_name_the_rest() {
        assert_eq!(rate_hz("30").unwrap(), 30.0);
        for bad in ["0", "-3", "1001", "nan", "inf", "x"] {
            let e = rate_hz(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("(0, 1000] Hz"), "{e}");
        }
        assert!(non_negative("0").is_ok() && non_negative("-0.1").is_err());
        assert!(positive("0").is_err() && positive("1e-9").is_ok());
        assert_eq!(side("left").unwrap(), Side::Left);
        assert!(side("middle")
            .unwrap_err()
            .to_string()
            .contains("left or right"));
        assert_eq!(joint_angles("0,1,2,3,4,5,6").unwrap()[6], 6.0);
        assert!(joint_angles("0,1,2").is_err() && joint_angles("0,1,2,3,4,5,nan").is_err());
    }
}
