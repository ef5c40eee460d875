//! The motion subspace (paper §2.2): PCA of the joint angles of one motion type, and k-means
//! key poses in it.
//!
//! * PCA by SVD of the centred joint-DOF matrix `X = [(x₁ − c) … (x_T − c)]` (56 × T for CMU
//!   skeletons; root translation and rotation are not part of it), `X = U D Vᵀ`.
//! * Projection `x_s = U_mᵀ (x − c)` and reconstruction Eq. (1) `x = c + U_m x_s`.
//! * `m` is the smallest dimension whose cumulative variance `Σ_{i≤m} dᵢ² / Σ dᵢ²` reaches ε
//!   (default 0.95, as in the paper), unless fixed by the user (Table 1).
//! * k-means (k = 4 by default, k-means++ seeding, restarts) in the subspace gives the motion's
//!   phases; the training frame nearest each centre is a "key frame" (Fig. 5).
//!
//! Conventions: singular values sorted descending; each basis vector's sign is chosen so that
//! its largest-magnitude component is positive (SVD signs are arbitrary; this makes models
//! reproducible). Angles are degrees. The SVD is nalgebra's.

mod kmeans;
pub(crate) use kmeans::dist2;
mod model;

pub use kmeans::{KMeans, KMeansParams};
pub use model::MODEL_FORMAT_VERSION;

use crate::mocap::{Motion, Skeleton};
use nalgebra::DMatrix;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::PathBuf;

/// Errors of the subspace module.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SubspaceError {
    /// A parameter is out of its range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// Training motions do not share one joint-DOF table.
    #[error("training data does not match: {0}")]
    SkeletonMismatch(String),
    /// Not enough frames to learn from.
    #[error("not enough training frames: {0}")]
    TooFewFrames(String),
    /// A model file could not be read or is malformed.
    #[error("{path}: {message}")]
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// Where training frames came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingSource {
    /// A name for the motion (e.g. the AMC file name).
    pub name: String,
    /// First frame used (1-based, as in the AMC file).
    pub first_frame: usize,
    /// Last frame used (1-based, inclusive).
    pub last_frame: usize,
    /// The motion's frame rate (Hz).
    pub frame_rate: f64,
}

/// One motion to learn from: a skeleton, its motion and a frame range.
#[derive(Debug, Clone)]
pub struct TrainingSet<'a> {
    /// A name for the motion (e.g. the AMC file name).
    pub name: String,
    /// The motion's skeleton.
    pub skeleton: &'a Skeleton,
    /// The motion.
    pub motion: &'a Motion,
    /// Frames to use, 0-based half-open (`0..motion.len()` for all).
    pub frames: Range<usize>,
}

impl<'a> TrainingSet<'a> {
    /// All frames of a motion.
    pub fn whole(name: impl Into<String>, skeleton: &'a Skeleton, motion: &'a Motion) -> Self {
        Self {
            name: name.into(),
            skeleton,
            motion,
            frames: 0..motion.len(),
        }
    }
}

/// A training frame's origin: which set, which 0-based frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameRef {
    /// Index into [`MotionSubspace::sources`].
    pub source: usize,
    /// 0-based frame of that motion.
    pub frame: usize,
}

/// Parameters of [`SubspaceParams::fit`] (builder style; checked by [`SubspaceParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubspaceParams {
    /// Cumulative-variance threshold ε in (0, 1] that chooses `m`.
    pub variance: f64,
    /// A fixed dimension `m` instead of ε.
    pub dim: Option<usize>,
    /// k-means parameters (k = 4 by default).
    pub kmeans: KMeansParams,
}

impl Default for SubspaceParams {
    fn default() -> Self {
        Self {
            variance: 0.95,
            dim: None,
            kmeans: KMeansParams::default(),
        }
    }
}

/// A learned motion subspace with its key poses.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionSubspace {
    /// The training skeleton (models are self-contained).
    pub skeleton: Skeleton,
    /// Joint-DOF names, in the order of the vectors below (`lfemur.rx`, …).
    pub dof_names: Vec<String>,
    /// The mean joint vector `c`.
    pub mean: Vec<f64>,
    /// The basis `U_m`, one component (a unit vector over the joint DOFs) per row.
    pub basis: Vec<Vec<f64>>,
    /// All singular values `dᵢ` of the centred matrix, descending.
    pub singular_values: Vec<f64>,
    /// Cumulative variance fractions `Σ_{i≤k} dᵢ² / Σ dᵢ²`, one per singular value.
    pub cumulative_variance: Vec<f64>,
    /// The ε the dimension was chosen with, if it was.
    pub variance_threshold: Option<f64>,
    /// Training coordinates `x_s`, one row per training frame.
    pub coords: Vec<Vec<f64>>,
    /// Per-component minimum of the training coordinates.
    pub coord_min: Vec<f64>,
    /// Per-component maximum.
    pub coord_max: Vec<f64>,
    /// Per-component standard deviation (equal to `dᵢ / √T`).
    pub coord_std: Vec<f64>,
    /// k-means centres in the subspace.
    pub centres: Vec<Vec<f64>>,
    /// Cluster of each training frame.
    pub labels: Vec<usize>,
    /// Index into `coords` of the training frame nearest each centre.
    pub key_frames: Vec<usize>,
    /// Where each training frame came from.
    pub frames: Vec<FrameRef>,
    /// The training motions.
    pub sources: Vec<TrainingSource>,
}

impl SubspaceParams {
    /// Sets ε.
    pub fn variance(mut self, eps: f64) -> Self {
        self.variance = eps;
        self
    }

    /// Fixes `m`.
    pub fn dim(mut self, m: Option<usize>) -> Self {
        self.dim = m;
        self
    }

    /// Sets the number of clusters.
    pub fn clusters(mut self, k: usize) -> Self {
        self.kmeans.k = k;
        self
    }

    /// Checks parameters that do not depend on the data.
    pub fn check(&self) -> Result<(), SubspaceError> {
        if !(self.variance > 0.0 && self.variance <= 1.0) {
            return Err(SubspaceError::InvalidParameter(format!(
                "the variance threshold must lie in (0, 1], got {}",
                self.variance
            )));
        }
        if self.dim == Some(0) {
            return Err(SubspaceError::InvalidParameter(
                "the dimension must be at least 1".into(),
            ));
        }
        if self.kmeans.k == 0 {
            return Err(SubspaceError::InvalidParameter(
                "the number of clusters must be at least 1".into(),
            ));
        }
        Ok(())
    }

    /// Learns the subspace from one or more motions of one motion type.
    ///
    /// ```
    /// # let data = haga::data::locate_data(None).unwrap();
    /// use haga::mocap::{Motion, Skeleton};
    /// use haga::subspace::{SubspaceParams, TrainingSet};
    /// use rand::SeedableRng;
    /// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
    /// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
    /// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    /// let sub = SubspaceParams::default()
    ///     .fit(&[TrainingSet::whole("07_01", &skel, &walk)], &mut rng)?;
    /// assert!(sub.cumulative_variance[sub.dim() - 1] >= 0.95);
    /// let xs = sub.project(&walk.frames[0].joints);
    /// let back = sub.reconstruct(&xs); // Eq. (1)
    /// assert_eq!(back.len(), 56);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn fit<R: Rng + ?Sized>(
        &self,
        sets: &[TrainingSet<'_>],
        rng: &mut R,
    ) -> Result<MotionSubspace, SubspaceError> {
        self.check()?;
        let first = sets
            .first()
            .ok_or_else(|| SubspaceError::TooFewFrames("no training motion given".into()))?;
        let names: Vec<String> = first
            .skeleton
            .joint_dofs()
            .into_iter()
            .map(|d| d.name)
            .collect();
        let n = names.len();
        let mut rows: Vec<&[f64]> = Vec::new();
        let mut frames = Vec::new();
        let mut sources = Vec::new();
        for (si, s) in sets.iter().enumerate() {
            let these: Vec<String> = s
                .skeleton
                .joint_dofs()
                .into_iter()
                .map(|d| d.name)
                .collect();
            if these != names {
                return Err(SubspaceError::SkeletonMismatch(format!(
                    "`{}` has a different joint-DOF table than `{}`",
                    s.name, first.name
                )));
            }
            if s.frames.start >= s.frames.end || s.frames.end > s.motion.len() {
                return Err(SubspaceError::InvalidParameter(format!(
                    "frames {}..{} of `{}` (1-based, inclusive) are not within its {} frames",
                    s.frames.start + 1,
                    s.frames.end,
                    s.name,
                    s.motion.len()
                )));
            }
            for f in s.frames.clone() {
                let j = &s.motion.frames[f].joints;
                if j.len() != n {
                    return Err(SubspaceError::SkeletonMismatch(format!(
                        "frame {} of `{}` has {} joint DOFs, expected {n}",
                        f + 1,
                        s.name,
                        j.len()
                    )));
                }
                rows.push(j);
                frames.push(FrameRef {
                    source: si,
                    frame: f,
                });
            }
            sources.push(TrainingSource {
                name: s.name.clone(),
                first_frame: s.frames.start + 1,
                last_frame: s.frames.end,
                frame_rate: s.motion.frame_rate,
            });
        }
        let t = rows.len();
        if t < 2 {
            return Err(SubspaceError::TooFewFrames(format!(
                "{t} frame(s); PCA needs at least 2"
            )));
        }
        self.kmeans.check(t)?;

        // Centre, SVD.
        let mut mean = vec![0.0; n];
        for r in &rows {
            for (m, v) in mean.iter_mut().zip(r.iter()) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= t as f64);
        let x = DMatrix::from_fn(n, t, |i, j| rows[j][i] - mean[i]);
        let svd = x.svd(true, false);
        let u = svd.u.ok_or_else(|| {
            SubspaceError::TooFewFrames("the SVD did not converge on this data".into())
        })?;
        let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
        order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
        let singular_values: Vec<f64> = order.iter().map(|&k| svd.singular_values[k]).collect();
        let total: f64 = singular_values.iter().map(|s| s * s).sum();
        if total <= 0.0 {
            return Err(SubspaceError::TooFewFrames(
                "every training frame is the same pose".into(),
            ));
        }
        let mut acc = 0.0;
        let cumulative_variance: Vec<f64> = singular_values
            .iter()
            .map(|s| {
                acc += s * s;
                acc / total
            })
            .collect();
        let max_dim = singular_values.len().min(n);
        let dim = match self.dim {
            Some(m) if m > max_dim => {
                return Err(SubspaceError::InvalidParameter(format!(
                    "dimension {m} exceeds what the data supports ({max_dim}: {n} DOFs, {t} \
                     frames)"
                )));
            }
            Some(m) => m,
            None => choose_dim(&cumulative_variance, self.variance),
        };
        let basis: Vec<Vec<f64>> = order[..dim]
            .iter()
            .map(|&k| {
                let mut col: Vec<f64> = u.column(k).iter().copied().collect();
                let big = col
                    .iter()
                    .copied()
                    .max_by(|a, b| a.abs().total_cmp(&b.abs()))
                    .unwrap_or(0.0);
                if big < 0.0 {
                    col.iter_mut().for_each(|v| *v = -*v);
                }
                col
            })
            .collect();

        let mut sub = MotionSubspace {
            skeleton: first.skeleton.clone(),
            dof_names: names,
            mean,
            basis,
            singular_values,
            cumulative_variance,
            variance_threshold: self.dim.is_none().then_some(self.variance),
            coords: Vec::new(),
            coord_min: Vec::new(),
            coord_max: Vec::new(),
            coord_std: Vec::new(),
            centres: Vec::new(),
            labels: Vec::new(),
            key_frames: Vec::new(),
            frames,
            sources,
        };
        sub.coords = rows.iter().map(|r| sub.project(r)).collect();
        sub.update_statistics();
        let km = self.kmeans.fit(&sub.coords, rng)?;
        sub.key_frames = key_frames(&sub.coords, &km.centres);
        sub.centres = km.centres;
        sub.labels = km.labels;
        Ok(sub)
    }
}

/// The smallest `m` whose cumulative variance reaches `eps` (a 1e-12 tolerance absorbs
/// rounding, so ε = 1 selects the full rank).
pub fn choose_dim(cumulative_variance: &[f64], eps: f64) -> usize {
    cumulative_variance
        .iter()
        .position(|&c| c >= eps - 1e-12)
        .map_or(cumulative_variance.len(), |i| i + 1)
}

/// For each centre, the index of the nearest point.
fn key_frames(coords: &[Vec<f64>], centres: &[Vec<f64>]) -> Vec<usize> {
    centres
        .iter()
        .map(|c| {
            (0..coords.len())
                .min_by(|&a, &b| {
                    let da: f64 = coords[a].iter().zip(c).map(|(x, y)| (x - y).powi(2)).sum();
                    let db: f64 = coords[b].iter().zip(c).map(|(x, y)| (x - y).powi(2)).sum();
                    da.total_cmp(&db)
                })
                .unwrap_or(0)
        })
        .collect()
}

impl MotionSubspace {
    /// The subspace dimension `m`.
    pub fn dim(&self) -> usize {
        self.basis.len()
    }

    /// Whether training frame `later` comes `r` source frames after training frame
    /// `earlier` of the same training motion (false for indices out of range).
    pub fn follows(&self, later: usize, earlier: usize, r: usize) -> bool {
        match (self.frames.get(later), self.frames.get(earlier)) {
            (Some(a), Some(b)) => a.source == b.source && a.frame == b.frame + r,
            _ => false,
        }
    }

    /// Number of joint DOFs (56 for CMU).
    pub fn dofs(&self) -> usize {
        self.mean.len()
    }

    /// `x_s = U_mᵀ (x − c)`.
    pub fn project(&self, joints: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.dim()];
        self.project_into(joints, &mut out);
        out
    }

    /// [`Self::project`] into a caller-owned buffer of length `m`.
    pub fn project_into(&self, joints: &[f64], out: &mut [f64]) {
        for (o, u) in out.iter_mut().zip(&self.basis) {
            *o = u
                .iter()
                .zip(joints.iter().zip(&self.mean))
                .map(|(u, (x, c))| u * (x - c))
                .sum();
        }
    }

    /// Eq. (1): `x = c + U_m x_s`.
    pub fn reconstruct(&self, xs: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.dofs()];
        self.reconstruct_into(xs, &mut out);
        out
    }

    /// [`Self::reconstruct`] into a caller-owned buffer of length `dofs()` (no allocation).
    pub fn reconstruct_into(&self, xs: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.mean);
        for (&a, u) in xs.iter().zip(&self.basis) {
            for (o, &v) in out.iter_mut().zip(u) {
                *o += a * v;
            }
        }
    }

    /// Recomputes coordinate ranges and spreads from `coords`.
    fn update_statistics(&mut self) {
        let m = self.dim();
        let t = self.coords.len().max(1) as f64;
        self.coord_min = (0..m)
            .map(|k| {
                self.coords
                    .iter()
                    .map(|c| c[k])
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        self.coord_max = (0..m)
            .map(|k| {
                self.coords
                    .iter()
                    .map(|c| c[k])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect();
        self.coord_std = (0..m)
            .map(|k| {
                let mean = self.coords.iter().map(|c| c[k]).sum::<f64>() / t;
                (self
                    .coords
                    .iter()
                    .map(|c| (c[k] - mean).powi(2))
                    .sum::<f64>()
                    / t)
                    .sqrt()
            })
            .collect();
    }

    /// The model with its mean pose moved by `offset` (one value per joint DOF): Eq. (1)
    /// becomes `x = c + δ + U_m x_s`. Basis, training coordinates and key poses are kept, so
    /// every pose the model produces moves by `δ` (the posture adaptation of
    /// [`crate::track::adapt`]). `offset` shorter than the DOFs moves only the first ones.
    pub fn with_offset(&self, offset: &[f64]) -> Self {
        let mut m = self.clone();
        for (c, d) in m.mean.iter_mut().zip(offset) {
            *c += d;
        }
        m
    }

    /// Sum of squared distances of the training coordinates to their cluster centres.
    pub fn kmeans_inertia(&self) -> f64 {
        self.coords
            .iter()
            .zip(&self.labels)
            .map(|(x, &l)| {
                x.iter()
                    .zip(&self.centres[l])
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>()
            })
            .sum()
    }

    /// The 1-based AMC frame number and source name of training frame `i`.
    pub fn frame_label(&self, i: usize) -> String {
        let f = self.frames[i];
        format!("{} frame {}", self.sources[f.source].name, f.frame + 1)
    }
}
