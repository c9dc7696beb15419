//! The window the studio shows when the scene cannot be used: the error, until the window is
//! closed (then exit code 2).

use crate::app::CliError;
use crate::mujoco::render::{Camera, Font, FreeCamera, Quality, Renderer};
use crate::mujoco::window::{Action, Key, Modifiers, Window, WindowEvent};
use crate::mujoco::{Data, Model};

/// Shows `message` in the window (and on stderr) until the window is closed; exit code 2.
pub(super) fn error_screen(window: &Window, message: String) -> Result<String, CliError> {
    eprintln!("studio: error: {message}");
    let empty = Model::from_xml_str("<mujoco/>").map_err(CliError::failure)?;
    let mut data = Data::new(&empty).map_err(CliError::failure)?;
    data.forward().map_err(CliError::failure)?;
    let (w, h) = window.framebuffer_size();
    let mut renderer = Renderer::with_quality(window, &empty, w.max(1), h.max(1), Quality::FAST)
        .map_err(CliError::failure)?;
    let camera = Camera::Free(FreeCamera::of_model(&empty));
    let lines = wrap(&format!("error: {message}"), 100);
    while !window.should_close() {
        for (_, e) in window.events() {
            if let WindowEvent::Key(Key::Q, _, Action::Press, m) = e {
                if m.contains(Modifiers::Control) {
                    window.close();
                }
            }
        }
        let (w, h) = window.framebuffer_size();
        if w > 0 && h > 0 {
            let mut pass = renderer
                .draw_window(&data, &camera, None, w, h)
                .map_err(CliError::failure)?;
            // The pass borrows the renderer until its last use; the buffers are swapped after.
            let line = pass.text_height(Font::Normal) as i32;
            for (k, l) in lines.iter().enumerate() {
                pass.text(
                    Font::Normal,
                    l,
                    20,
                    20 + k as i32 * (line + 4),
                    [1.0, 0.4, 0.35],
                )
                .map_err(CliError::failure)?;
            }
            pass.text(
                Font::Normal,
                "close the window (or Ctrl + Q) to quit",
                20,
                40 + lines.len() as i32 * (line + 4),
                [1.0, 1.0, 1.0],
            )
            .map_err(CliError::failure)?;
            window.swap_buffers();
        }
        std::thread::sleep(std::time::Duration::from_millis(30));
    }
    Err(CliError::bad_input(StudioError { message }))
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_owned());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// A studio session that could not start (its message was shown in the window).
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct StudioError {
    /// What went wrong.
    pub message: String,
}
