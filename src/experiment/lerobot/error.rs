//! Why an export failed.

use super::episode::EpisodeError;
use crate::experiment::movie::MovieError;
use crate::io::lerobot::LerobotError;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A run cannot be an episode.
    #[error("{run}: {error}")]
    Episode {
        /// The run.
        run: String,
        /// Why.
        error: EpisodeError,
    },
    /// Nothing to export.
    #[error("no runs to export")]
    NoEpisodes,
    /// A camera a run's scene does not have (or a free camera, which has no name).
    #[error("{run}: {error}")]
    Camera {
        /// The run.
        run: String,
        /// Why.
        error: MovieError,
    },
    /// Rendering or encoding a video failed.
    #[error("rendering the videos: {0}")]
    Render(#[from] MovieError),
    /// Writing the dataset failed.
    #[error(transparent)]
    Write(#[from] LerobotError),
    /// A file-system failure.
    #[error(transparent)]
    Io(#[from] crate::io::IoError),
}

impl ExportError {
    /// Whether the input is at fault (exit code 2), not the tool or the machine.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ExportError::Episode { .. } | ExportError::NoEpisodes | ExportError::Camera { .. }
        )
    }
}
