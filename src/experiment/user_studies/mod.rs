//! Studies of people rather than of the dual-arm tasks: the paper's two user studies, each a
//! [`Study`](super::study::Study) over simulated operators that shares the dual-arm pieces
//! ([`super::bimanual`]: the crate task, its scenes, the teaching and the correction rounds) by
//! import.
//!
//! * [`teleop`]: kinesthetic teaching against teleoperation of a bimanual pick-and-stack (§V-D).
//! * [`corrections`]: corrections against new demonstrations (§V-E).

pub mod corrections;
pub mod teleop;
