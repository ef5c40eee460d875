//! Rendering: the fitness's body outline, the independent test renderer, overlays.
//!
//! Two body models, on purpose (no "inverse crime"):
//!
//! * [`outline`] — the model *inside* the fitness function: 2D convolution curves of the
//!   projected skeleton (paper §2.1, Fig. 2c), in perspective from an assumed distance
//!   (orthographic on request), resampled to 100 points;
//! * [`silhouette`] — the *independent* renderer that makes the observed test images: 3D
//!   ellipsoids (tapered limbs, torso, head) under a perspective pinhole camera, rasterised to a
//!   binary mask, with optional seeded noise that mimics background subtraction (§4.3.4).
//!
//! The outline model is never used to make test images.

pub mod body;
pub mod outline;
pub mod overlay;
pub mod silhouette;

pub use outline::{OutlineBuffers, OutlineModel, OutlineParams};
pub use silhouette::{Camera, SilhouetteRenderer, Volumes};

/// Errors of the render module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// A pose produced non-finite joint positions.
    #[error("the pose gives non-finite joint positions")]
    NonFinitePose,
    /// The outline came out empty (a degenerate pose or parameters).
    #[error("the body outline is empty")]
    EmptyOutline,
    /// A parameter is out of range.
    #[error("invalid render parameter: {0}")]
    InvalidParameter(String),
    /// Writing an image failed.
    #[error("{path}: {message}")]
    Image {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}
