//! SIMPLe (Safe Interactive Movement Primitives Learning) for single- and dual-arm Panda robots,
//! simulated in MuJoCo 2.2.2.
//!
//! Only [`mujoco`] may use `unsafe`; the lint below enforces that for every other module.
#![deny(unsafe_code)]

#[allow(unsafe_code)]
pub mod mujoco;

pub mod app;
pub mod control;
mod error;
pub mod execution;
pub mod experiment;
pub mod io;
pub mod policy;
pub mod robot;
pub mod scene;
pub mod teacher;
pub mod video;

pub use error::Error;
