//! The files an asset element names (meshes, skins, height fields, textures): each must be a
//! regular file within the size cap, and a PNG's header within the pixel cap.

use std::path::{Path, PathBuf};

use super::elements::Elem;
use super::error::{LimitError, Place};
use super::{MAX_ASSET_BYTES, MAX_GRID_SAMPLES};

/// Checks the files an asset element names (`file`, and a texture's `fileright`, ...): each
/// found one must be a regular file of at most [`MAX_ASSET_BYTES`], and a PNG's header must
/// declare at most [`MAX_GRID_SAMPLES`] pixels (it is decoded whole). Files that are not found
/// are left to MuJoCo.
pub(super) fn check_assets(
    e: &Elem,
    dir: &Path,
    asset_dir: Option<&str>,
    at: &dyn Fn(&Elem) -> Place,
) -> Result<(), LimitError> {
    for (key, value) in &e.attrs {
        if !key.starts_with("file") {
            continue;
        }
        let name = Path::new(value);
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(d) = asset_dir {
            candidates.push(dir.join(d).join(name));
        }
        candidates.push(dir.join(name));
        for path in candidates {
            let Ok(meta) = std::fs::metadata(&path) else {
                continue;
            };
            if !meta.is_file() {
                return Err(LimitError::AssetNotAFile { at: at(e), path });
            }
            if meta.len() > MAX_ASSET_BYTES {
                return Err(LimitError::AssetTooLarge {
                    at: at(e),
                    path,
                    bytes: meta.len(),
                    cap: MAX_ASSET_BYTES,
                });
            }
            let is_png = path
                .extension()
                .is_some_and(|x| x.eq_ignore_ascii_case("png"));
            if is_png {
                if let Some((w, h)) = png_size(&path) {
                    let pixels = u64::from(w) * u64::from(h);
                    if pixels > MAX_GRID_SAMPLES {
                        return Err(LimitError::ImageTooLarge {
                            at: at(e),
                            path,
                            width: w,
                            height: h,
                            cap: MAX_GRID_SAMPLES,
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// Width and height from a PNG's IHDR chunk (bytes 16–23, big-endian), if it has one.
fn png_size(path: &Path) -> Option<(u32, u32)> {
    use std::io::Read;
    let mut head = [0u8; 24];
    std::fs::File::open(path).ok()?.read_exact(&mut head).ok()?;
    if &head[..8] != b"\x89PNG\r\n\x1a\n" || &head[12..16] != b"IHDR" {
        return None;
    }
    let w = u32::from_be_bytes(head[16..20].try_into().ok()?);
    let h = u32::from_be_bytes(head[20..24].try_into().ok()?);
    Some((w, h))
}
