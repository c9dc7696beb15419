//! `simple studio SCENE`: a live viewer (a GLFW window) in which a person teaches, corrects
//! and executes as in Algorithm 1: kinesthetic teaching with the mouse (the arms in teaching
//! mode; double-click a hand, Ctrl + right drag pulls it with MuJoCo's perturbation spring,
//! optionally both hands together), recording at 30 Hz while toggled and saving to our CSV or
//! the authors' `.npz`; executing the learned policies, where dragging an arm is an
//! interactive correction that becomes the new demonstration when the run ends; keyboard
//! teleoperation of the selected arm's attractor. The simulation is paced to real time
//! (1 kHz control), and the real-time factor reached is shown and printed.
//!
//! Everything the studio does is also printed on stderr as `studio: ...` lines (selection,
//! pulls with the spring's reference, recordings, saves, the real-time factor), so that a
//! script driving the window (tests/studio.rs, with xdotool) can follow it. A file that does
//! not load is a message in the window and on stderr, never a crash.
//!
//! One job per file: `start` parses the flags and opens the studio, `app` runs its loop
//! (pacing, drawing), `events` turns the person's input into actions, `input` is the mouse's
//! state machine, `sim` the simulation of the arms, `overlay` what is drawn over the scene, and
//! `error_screen` the window shown when the scene cannot be used.

mod app;
mod error_screen;
mod events;
mod input;
mod overlay;
mod sim;
mod start;

pub use error_screen::StudioError;
pub use start::{studio, StudioArgs};

/// The window's title (what a script looks the window up by).
pub const TITLE: &str = "simple studio";
