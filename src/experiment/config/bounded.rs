//! Deserialisers that refuse sizes no run needs before anything is allocated for them (a
//! billion trials would otherwise ask for gigabytes of unit names, or a day-long execution
//! hang a batch): the caps are our choice, far above the paper's sizes.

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

/// A count from 1 to `MAX` (a study of no trial writes tables of nothing).
pub fn count_from_one<'de, D: Deserializer<'de>, const MAX: usize>(
    d: D,
) -> Result<usize, D::Error> {
    let v = count::<D, MAX>(d)?;
    if v == 0 {
        return Err(D::Error::custom("0: give at least 1"));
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
