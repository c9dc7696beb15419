//! The sections every study's configuration is made of, with the paper's values as defaults
//! and the unit in every key: `policy` (the GGP, paper §III), `controller` (the safe
//! impedance controller, §IV-C to §IV-E), `execution` (how a session starts and ends),
//! `teacher` (the simulated hand, [`crate::teacher::HandParams`]) and `protocol` (sizes, seed, logging).
//! Each turns into the parameters the lower floors take; the defaults turn into exactly the
//! parameters the studies ran with before they were configurable.

pub mod bounded;
mod controller;
mod execution;
mod policy;
mod protocol;
mod session;

pub use controller::{ControllerConfig, DampingChoice, LimitsFrom};
pub use execution::{ClockChoice, ExecutionConfig};
pub use policy::{PolicyConfig, Uncertainty};
pub use protocol::{Protocol, SUCCESS_RADIUS_M};
pub use session::{session_params, taught_session};
