//! Movement primitives: kernels, the Graph Gaussian Process (GGP), the full-GP baseline, and
//! demonstrations with their file formats.

pub mod demo;
pub mod ggp;
pub mod gp;
pub mod kdtree;
pub mod kernel;
pub mod letters;
pub mod npz;
pub mod recording;

pub use demo::{DemoError, Demonstration};
pub use ggp::{BeliefUpdate, Ggp, GgpError, GgpParams, Selection, StateKind};
pub use kernel::Kernel;
pub use recording::{ArmDemo, Recording};
