//! # haga
//!
//! 3D human motion (joint angles of a CMU-style skeleton) from silhouettes in monocular,
//! uncalibrated images, after Zhao & Liu 2008, "Generative tracking of 3D human motion by
//! hierarchical annealed genetic algorithm" (Pattern Recognition 41).
//!
//! Modules in data-flow order (dependencies point one way only):
//! [`mocap`] (ASF/AMC/BVH I/O) → [`kinematics`] (forward kinematics) → [`subspace`] (PCA,
//! k-means, model file) → [`render`] (fitness outline, independent test renderer,
//! overlays) → [`shape`] (observations, shape contexts, χ² costs) → [`fitness`] (Eqs. 3–4)
//! → [`optim`] (AGA, HAGA, CMA-ES, annealed particle filter, random search behind one trait)
//! → [`estimate`] (one image) → [`track`] (the (μ/μ, λ)-ES tracker) → [`metrics`]
//! (Eqs. 9–11, MPJPE, reference rows). [`synthetic`] renders test sequences from mocap with
//! the independent renderer; [`segment`] turns colour frames into silhouettes before
//! [`shape`].
#![deny(missing_docs)]

pub mod data;
mod error;
pub mod estimate;
pub mod fitness;
pub mod io;
pub mod kinematics;
pub mod metrics;
pub mod mocap;
pub mod optim;
pub mod render;
pub mod segment;
pub mod shape;
pub mod subspace;
pub mod synthetic;
pub mod track;

#[cfg(test)]
mod test_support;

pub use error::{Error, Result};
