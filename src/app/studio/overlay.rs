//! What the studio draws over the scene: the mode, time, real-time factor and recording state
//! at the top left; each arm's stiffness, σ and external force as bars, with its time belief
//! and gripper, along the bottom; the latest messages; the key help (F1).

use super::sim::ArmView;
use crate::experiment::movie::{draw_arm_gauges, ArmGauges};
use crate::mujoco::render::{Font, Pass, Rect, RenderError};

/// The key help: (keys, what they do).
pub const HELP: [(&str, &str); 22] = [
    ("F1", "show or hide this help"),
    (
        "T",
        "teach: the arms in teaching mode (gravity compensation only)",
    ),
    ("Y", "teleoperate the selected arm with the keyboard"),
    ("E", "execute the learned policies (again: stop)"),
    ("H", "hold: every arm stiff where it is"),
    (
        "R",
        "start / stop recording (30 Hz); a stopped recording teaches the arms that moved",
    ),
    ("S", "save the recording (our CSV, or the authors' .npz)"),
    (
        "double-click",
        "select a hand (or any body); on nothing: deselect",
    ),
    (
        "Ctrl + right drag",
        "pull the selection (Shift: in the horizontal plane)",
    ),
    ("Ctrl + left drag", "turn the selection"),
    ("B", "both hands: a pull moves the other hand too"),
    ("Tab", "select the other arm's hand"),
    (
        "arrows, PgUp/PgDn",
        "teleoperation: move the attractor (x, y, z)",
    ),
    ("Shift + those", "teleoperation: turn the attractor"),
    ("G", "open / close the selected arm's gripper"),
    ("C", "coupling of the arms (eq. 16-17) for executions"),
    ("P", "pause / resume the simulation"),
    ("left drag", "orbit the camera (Shift: other axis)"),
    ("right drag", "pan the camera"),
    ("wheel", "zoom"),
    ("Esc", "deselect"),
    ("Ctrl + Q", "quit"),
];

/// Everything the overlay shows besides the arms.
pub struct Status<'a> {
    /// The mode's name.
    pub mode: &'a str,
    /// Simulation time, s.
    pub time_s: f64,
    /// Simulated seconds per wall-clock second over the last interval.
    pub real_time_factor: f64,
    /// Frames drawn per second.
    pub fps: f64,
    /// Samples of the recording in progress.
    pub recording: Option<usize>,
    /// What is selected.
    pub selected: String,
    /// Both-hands mode.
    pub both_hands: bool,
    /// Coupling for executions.
    pub coupled: bool,
    /// Paused.
    pub paused: bool,
    /// The latest messages (newest last); errors start with "error".
    pub messages: &'a [String],
    /// Whether the key help is shown.
    pub help: bool,
}

const PANEL: [f32; 4] = [0.0, 0.0, 0.0, 0.55];
const WHITE: [f32; 3] = [1.0, 1.0, 1.0];
const RED: [f32; 3] = [1.0, 0.35, 0.3];

/// Draws the overlay.
pub fn draw(
    pass: &mut Pass<'_, '_>,
    status: &Status<'_>,
    arms: &[ArmView],
    k_max: f64,
) -> Result<(), RenderError> {
    let (w, h) = (pass.width(), pass.height());
    let line = pass.text_height(Font::Normal).max(8);
    let pad = (line / 6).max(2);
    let rec = match status.recording {
        Some(n) => format!("RECORDING  {n} samples"),
        None => "not recording (R)".to_owned(),
    };
    let lines = [
        format!(
            "mode: {}{}",
            status.mode,
            if status.paused { "  (paused)" } else { "" }
        ),
        format!(
            "t = {:.2} s   real time x {:.2}   {:.0} frames/s",
            status.time_s, status.real_time_factor, status.fps
        ),
        rec,
        format!(
            "selected: {}   both hands: {}   coupling: {}",
            status.selected,
            if status.both_hands { "on" } else { "off" },
            if status.coupled { "on" } else { "off" }
        ),
        "F1: keys".to_owned(),
    ];
    let width = lines
        .iter()
        .map(|l| pass.text_width(Font::Normal, l))
        .max()
        .unwrap_or(0)
        + 2 * pad;
    pass.rect(
        Rect {
            x: 0,
            y: 0,
            width,
            height: lines.len() as u32 * (line + pad) + pad,
        },
        PANEL,
    )?;
    for (k, l) in lines.iter().enumerate() {
        let colour = if k == 2 && status.recording.is_some() {
            RED
        } else {
            WHITE
        };
        let font = if k == 0 { Font::Shadow } else { Font::Normal };
        pass.text(
            font,
            l,
            pad as i32,
            (pad + k as u32 * (line + pad)) as i32,
            colour,
        )?;
    }

    // The arms along the bottom, the left arm on the left.
    let panel_w = (w / 4).max(160).min(w / 2);
    let mut top = h;
    for (i, a) in arms.iter().enumerate() {
        let mut extra = vec![match a.time_belief_s {
            Some(t) => format!("time belief {t:.2} s"),
            None => "time belief -".to_owned(),
        }];
        if let Some(g) = a.gripper_m {
            extra.push(format!("gripper {:.3} m", g));
        }
        let g = ArmGauges {
            label: format!(
                "{} arm{}",
                a.side.name(),
                if a.has_demo { " (demonstration)" } else { "" }
            ),
            k_lin_n_per_m: a.k_lin_n_per_m,
            k_max_n_per_m: k_max,
            sigma: a.sigma,
            f_ext_n: a.f_ext_n,
            extra,
        };
        let height = (4 + g.extra.len() as u32) * (line + pad) + pad;
        let x = if i == 0 { 0 } else { (w - panel_w) as i32 };
        let y = h.saturating_sub(height) as i32;
        draw_arm_gauges(pass, x, y, panel_w, &g)?;
        top = top.min(y.max(0) as u32);
    }

    // The latest messages, above the arms' panels, centred.
    for (k, m) in status.messages.iter().rev().take(3).enumerate() {
        let tw = pass.text_width(Font::Normal, m).min(w);
        let y = top as i32 - ((k as u32 + 1) * (line + pad)) as i32 - pad as i32;
        let x = (w.saturating_sub(tw) / 2) as i32;
        pass.rect(
            Rect {
                x: x - pad as i32,
                y: y - (pad / 2) as i32,
                width: tw + 2 * pad,
                height: line + pad,
            },
            PANEL,
        )?;
        let colour = if m.starts_with("error") { RED } else { WHITE };
        pass.text(Font::Normal, m, x, y, colour)?;
    }

    if status.help {
        // Two columns in a panel at the top right (MuJoCo's own text panel takes at most
        // 499 characters, less than this help).
        let key_w = HELP
            .iter()
            .map(|(k, _)| pass.text_width(Font::Normal, k))
            .max()
            .unwrap_or(0);
        let what_w = HELP
            .iter()
            .map(|(_, v)| pass.text_width(Font::Normal, v))
            .max()
            .unwrap_or(0);
        let panel_w = (key_w + what_w + 5 * pad).min(w);
        let x0 = w.saturating_sub(panel_w) as i32;
        pass.rect(
            Rect {
                x: x0,
                y: 0,
                width: panel_w,
                height: HELP.len() as u32 * (line + pad) + 2 * pad,
            },
            [0.0, 0.0, 0.0, 0.75],
        )?;
        for (k, (key, what)) in HELP.iter().enumerate() {
            let y = (pad + k as u32 * (line + pad)) as i32;
            pass.text(Font::Normal, key, x0 + 2 * pad as i32, y, [1.0, 0.85, 0.4])?;
            pass.text(Font::Normal, what, x0 + (key_w + 4 * pad) as i32, y, WHITE)?;
        }
    }
    Ok(())
}
