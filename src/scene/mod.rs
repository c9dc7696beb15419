//! Dual-Panda MJCF scenes, generated from one arm description and a few scene parameters.
//!
//! Left and right are the same arm with a different name prefix and base pose: nothing is
//! written twice. The generated files are committed under `models/` (so that
//! `mujoco-simulate models/<scene>.xml` opens them), and a test fails when they drift from
//! this generator. `simple model generate` rewrites them.

mod arm;
pub mod cameras;
pub mod mjcf;
mod params;
mod world;

pub use arm::PLATE_FOAM_THICKNESS;
pub use params::*;
