//! The library's error type: one variant per module's error.

/// Any error of the haga library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing ASF/AMC/BVH.
    #[error(transparent)]
    Mocap(#[from] crate::mocap::MocapError),
    /// Learning, using or loading a motion subspace.
    #[error(transparent)]
    Subspace(#[from] crate::subspace::SubspaceError),
    /// Rendering outlines or silhouettes.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// Observations and shape contexts.
    #[error(transparent)]
    Shape(#[from] crate::shape::ShapeError),
    /// Background subtraction.
    #[error(transparent)]
    Segment(#[from] crate::segment::SegmentError),
    /// The data folder was not found.
    #[error(transparent)]
    Data(#[from] crate::data::DataNotFound),
    /// Other file input/output.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
