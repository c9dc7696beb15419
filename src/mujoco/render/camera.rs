//! Where a picture is taken from ([`Camera`], [`FreeCamera`]) and how finely it is drawn
//! ([`Quality`]).

use crate::mujoco::error::MjError;
use crate::mujoco::model::{CameraId, Model};
use crate::mujoco::sys;

/// Anti-aliasing and shadows: on Mesa's software rasteriser they set the frame rate. The
/// defaults of a model (4× MSAA, 4096² shadow map) render 4–6 times slower than [`Quality::FAST`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quality {
    /// Multisamples of the offscreen buffer (0: no anti-aliasing). OpenGL clamps it to its
    /// maximum.
    pub samples: u32,
    /// Side of the square shadow map, pixels; `None`: no shadows.
    pub shadow_size: Option<u32>,
}

impl Quality {
    /// No anti-aliasing, no shadows: the fastest, for tests and long replays.
    pub const FAST: Quality = Quality {
        samples: 0,
        shadow_size: None,
    };
    /// 4× anti-aliasing and 2048² shadows: for videos meant to be watched.
    pub const GOOD: Quality = Quality {
        samples: 4,
        shadow_size: Some(2048),
    };

    /// What the model's `<visual><quality>` asks for.
    pub fn of_model(model: &Model) -> Quality {
        let q = &model.visual().quality;
        Quality {
            samples: q.offsamples.max(0) as u32,
            shadow_size: (q.shadowsize > 0).then_some(q.shadowsize as u32),
        }
    }
}

/// Where the picture is taken from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// A camera of the model, e.g. `Camera::Fixed(model.camera("front")?)`.
    Fixed(CameraId),
    /// A camera orbiting a point, as in MuJoCo's viewer.
    Free(FreeCamera),
}

/// A free camera: it looks at `lookat` from `distance` away, from the direction given by
/// azimuth (about the world z axis, from +x) and elevation (above the horizontal plane:
/// negative looks down), the conventions of MuJoCo's `mjvCamera`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeCamera {
    /// World frame, m.
    pub lookat: [f64; 3],
    /// m, > 0.
    pub distance: f64,
    /// Degrees; the camera looks along (cos az cos el, sin az cos el, sin el).
    pub azimuth_deg: f64,
    /// Degrees.
    pub elevation_deg: f64,
}

impl FreeCamera {
    /// MuJoCo's default free camera for a model (`mjv_defaultFreeCamera`): it frames the
    /// model's extent from the `<visual><global azimuth elevation>` direction.
    pub fn of_model(model: &Model) -> FreeCamera {
        let mut cam = sys::mjvCamera::default();
        // SAFETY: the model is valid and `cam` is a writable camera record; the function only
        // reads the model's statistics and visual settings.
        unsafe { sys::mjv_defaultFreeCamera(model.as_ptr(), &mut cam) };
        FreeCamera {
            lookat: cam.lookat,
            distance: cam.distance,
            azimuth_deg: cam.azimuth,
            elevation_deg: cam.elevation,
        }
    }

    pub(super) fn check(&self) -> Result<(), MjError> {
        let finite = self.lookat.iter().all(|v| v.is_finite())
            && self.azimuth_deg.is_finite()
            && self.elevation_deg.is_finite();
        if finite && self.distance.is_finite() && self.distance > 0.0 {
            Ok(())
        } else {
            Err(MjError::InvalidInput(format!(
                "free camera needs finite angles and look-at point and a positive distance, \
                 got {self:?}"
            )))
        }
    }
}
