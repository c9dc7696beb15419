//! SIMPLe (Safe Interactive Movement Primitives Learning) for single- and dual-arm Panda robots,
//! simulated in MuJoCo 2.2.2.
//!
//! The crate is built in floors; a module imports only from floors below its own:
//!
//! 1. [`mujoco`] (the only `unsafe`), [`io`] (atomic writes, CSV records, JSON, manifests),
//!    [`rng`];
//! 2. [`robot`] (which arm, the Panda's published data, handles, per-step state, the plant),
//!    [`scene`] (the MJCF generator);
//! 3. [`policy`] (GGP with the time-belief step, GP, demonstrations, recordings) and
//!    [`control`] (the impedance law, saturation, regulation, coupling, limits): pure;
//! 4. [`teacher`]: the simulated person;
//! 5. [`execution`]: the 1 kHz cycle, Algorithm 1, typed logs;
//! 6. [`experiment`]: one module per study behind one trait, and the batch engine;
//! 7. [`app`] (and the binaries): argument parsing, validation and dispatch.
//!
//! Only [`mujoco`] may use `unsafe`; the lint below enforces that for every other module.
#![deny(unsafe_code)]
#![warn(missing_docs)]

#[allow(unsafe_code)]
pub mod mujoco;

pub mod app;
pub mod control;
pub mod execution;
pub mod experiment;
pub mod io;
pub mod policy;
pub mod rng;
pub mod robot;
pub mod scene;
pub mod teacher;
