//! Shape contexts and matching costs (paper §3, Eqs. 3–4).
//!
//! * [`observe`]: a silhouette mask → the largest connected component → its boundary contours
//!   (outer and holes, imageproc's border follower) → `r` points evenly spaced along the total
//!   boundary length (the query shape `S_query`).
//! * [`context`]: log-polar shape-context histograms (12 angular × 5 radial bins, Belongie et
//!   al. 2002) in a padded, SIMD-friendly layout.
//! * [`cost`]: χ² distances and the matching costs: the paper's Eq. (3) (each query point to
//!   its best candidate, the default), the symmetric version and the one-to-one assignment
//!   cost (Hungarian, as in Belongie).
//!
//! Shape contexts and the matching costs are hand-written: no maintained Rust crate offers
//! them (OpenCV's extractor is the peer benchmark, see `bench/`).
//!
//! # Vector instructions
//!
//! The descriptor and Eq. (3) loops are plain Rust over lanes of 8 floats that the compiler
//! vectorises. A default x86-64 build may only assume SSE2 (4 floats per instruction), so
//! [`ShapeContextParams::compute`], [`cost::paper_cost_within`] and the fitness outline
//! ([`crate::render::OutlineModel::outline`], after forward kinematics) run their bodies through
//! [`pulp::Arch::dispatch`]: it detects AVX2/FMA once at run time and calls a copy of the
//! body compiled for them (8 floats per instruction), or the baseline copy on older CPUs.
//! Only code inlined into that copy gets the wider instructions, hence the
//! `#[inline(always)]` bodies and χ²/L1 helpers. pulp is used because calling code built
//! for instructions the build does not assume needs `unsafe` after the feature check, and
//! the workspace forbids `unsafe`. Both copies give bit-identical results (unit-tested):
//! Rust neither contracts `a·b + c` into a fused multiply–add nor reorders float sums on its
//! own, so the wider vectors perform the same operations in the same order.

pub mod context;
pub mod cost;
pub mod landscape;
pub mod observe;

pub use context::{Descriptors, ShapeContextParams};
pub use cost::{CostKind, chi2, matching_cost, matching_cost_within};
pub use observe::{Observation, ObserveParams};

/// The vector instructions the dispatched loops run with on this CPU (see "Vector
/// instructions" above), for benchmark reports.
///
/// ```
/// let isa = haga::shape::vector_instructions();
/// assert!(!isa.is_empty());
/// ```
pub fn vector_instructions() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if let pulp::Arch::V3(_) = pulp::Arch::new() {
        return "AVX2/FMA (chosen at run time)";
    }
    "baseline (the CPU lacks AVX2/FMA, or this is not x86-64)"
}

/// Errors of the shape module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeError {
    /// The image could not be read.
    #[error("{path}: {message}")]
    Image {
        /// The image file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// No foreground pixel.
    #[error("the mask has no foreground (no pixel above the threshold {0})")]
    EmptyMask(u8),
    /// Every pixel is foreground: there is no boundary to describe.
    #[error("the mask is all foreground: no silhouette boundary")]
    FullMask,
    /// Too few points for shape contexts.
    #[error("need at least 2 points for shape contexts, got {0}")]
    TooFewPoints(usize),
    /// A parameter is out of range.
    #[error("invalid shape parameter: {0}")]
    InvalidParameter(String),
}
