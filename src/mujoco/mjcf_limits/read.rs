//! Reading a model file (the model, or one of its includes) within what is left of the byte
//! budget, as UTF-8 text.

use std::path::Path;

use super::error::{IoCause, LimitError};
use super::MAX_MODEL_BYTES;

/// Reads a model file for [`check`](super::check), refusing one that is not a regular file,
/// is larger than `budget` (checked before reading) or is not UTF-8.
pub(crate) fn read_model_file(path: &Path, budget: u64) -> Result<String, LimitError> {
    let unreadable = |e: std::io::Error| LimitError::Read {
        path: path.to_owned(),
        error: IoCause::from(e),
    };
    let meta = std::fs::metadata(path).map_err(unreadable)?;
    if !meta.is_file() {
        return Err(LimitError::NotAFile {
            path: path.to_owned(),
        });
    }
    if meta.len() > budget {
        return Err(LimitError::FileTooLarge {
            path: path.to_owned(),
            bytes: meta.len(),
            cap: MAX_MODEL_BYTES,
        });
    }
    let bytes = std::fs::read(path).map_err(unreadable)?;
    if bytes.len() as u64 > budget {
        return Err(LimitError::Grew {
            path: path.to_owned(),
        });
    }
    String::from_utf8(bytes).map_err(|e| LimitError::NotUtf8 {
        path: path.to_owned(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
}
