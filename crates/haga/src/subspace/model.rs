//! The model file: a learned [`MotionSubspace`] as JSON.
//!
//! The skeleton is embedded as ASF text (so a model is self-contained and the skeleton goes
//! through the same validating parser as any ASF file). Every array is checked on loading:
//! lengths against `dim` and the DOF table, labels against the centres, the cumulative
//! variance against the singular values, all numbers finite, and every coordinate range
//! ordered (`coord_min ≤ coord_max`, a finite width, `coord_std ≥ 0`: the searches clamp to
//! these ranges).

use super::{FrameRef, MotionSubspace, SubspaceError, TrainingSource};
use crate::mocap::Skeleton;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The version written to, and required in, `format_version`.
pub const MODEL_FORMAT_VERSION: u32 = 1;

const KIND: &str = "haga-motion-subspace";

#[derive(Serialize, Deserialize)]
struct ModelFile {
    format_version: u32,
    kind: String,
    dim: usize,
    variance_threshold: Option<f64>,
    cumulative_variance: Vec<f64>,
    singular_values: Vec<f64>,
    dof_names: Vec<String>,
    mean: Vec<f64>,
    basis: Vec<Vec<f64>>,
    coord_min: Vec<f64>,
    coord_max: Vec<f64>,
    coord_std: Vec<f64>,
    centres: Vec<Vec<f64>>,
    key_frames: Vec<usize>,
    labels: Vec<usize>,
    coords: Vec<Vec<f64>>,
    frames: Vec<FrameRef>,
    sources: Vec<TrainingSource>,
    skeleton_asf: String,
}

impl MotionSubspace {
    /// The model as JSON text.
    pub fn to_json_string(&self) -> String {
        let file = ModelFile {
            format_version: MODEL_FORMAT_VERSION,
            kind: KIND.into(),
            dim: self.dim(),
            variance_threshold: self.variance_threshold,
            cumulative_variance: self.cumulative_variance.clone(),
            singular_values: self.singular_values.clone(),
            dof_names: self.dof_names.clone(),
            mean: self.mean.clone(),
            basis: self.basis.clone(),
            coord_min: self.coord_min.clone(),
            coord_max: self.coord_max.clone(),
            coord_std: self.coord_std.clone(),
            centres: self.centres.clone(),
            key_frames: self.key_frames.clone(),
            labels: self.labels.clone(),
            coords: self.coords.clone(),
            frames: self.frames.clone(),
            sources: self.sources.clone(),
            skeleton_asf: self.skeleton.to_asf_string(),
        };
        // Serialising plain data into a String cannot fail.
        serde_json::to_string_pretty(&file).unwrap_or_default()
    }

    /// Writes the model file atomically.
    pub fn save(&self, path: &Path) -> Result<(), SubspaceError> {
        let mut text = self.to_json_string();
        text.push('\n');
        crate::io::write_atomic(path, text.as_bytes()).map_err(|e| SubspaceError::Model {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
    }

    /// Reads and validates a model file.
    pub fn load(path: &Path) -> Result<Self, SubspaceError> {
        let err = |message: String| SubspaceError::Model {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        Self::from_json_str(&text).map_err(|e| match e {
            SubspaceError::Model { message, .. } => err(message),
            other => err(other.to_string()),
        })
    }

    /// Parses and validates model JSON.
    pub fn from_json_str(text: &str) -> Result<Self, SubspaceError> {
        let bad = |message: String| SubspaceError::Model {
            path: "<model>".into(),
            message,
        };
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
        match v.get("format_version").and_then(|x| x.as_u64()) {
            Some(x) if x == u64::from(MODEL_FORMAT_VERSION) => {}
            Some(x) => {
                return Err(bad(format!(
                    "format_version {x} is not supported (this haga reads \
                     {MODEL_FORMAT_VERSION})"
                )));
            }
            None => return Err(bad("no format_version: not a haga model file".into())),
        }
        let f: ModelFile =
            serde_json::from_value(v).map_err(|e| bad(format!("malformed model: {e}")))?;
        if f.kind != KIND {
            return Err(bad(format!("kind is `{}`, expected `{KIND}`", f.kind)));
        }
        let skeleton = Skeleton::from_asf_str(&f.skeleton_asf)
            .map_err(|e| bad(format!("embedded skeleton: {e}")))?;
        let names: Vec<String> = skeleton.joint_dofs().into_iter().map(|d| d.name).collect();
        if names != f.dof_names {
            return Err(bad("dof_names do not match the embedded skeleton".into()));
        }
        let n = names.len();
        let m = f.dim;
        let t = f.coords.len();
        let k = f.centres.len();
        let checks: [(bool, String); 15] = [
            (m >= 1, "dim must be at least 1".into()),
            (
                f.mean.len() == n,
                format!("mean has {} values, expected {n}", f.mean.len()),
            ),
            (
                f.basis.len() == m,
                format!("basis has {} rows, dim is {m}", f.basis.len()),
            ),
            (
                f.basis.iter().all(|r| r.len() == n),
                format!("every basis row needs {n} values"),
            ),
            (
                f.singular_values.len() >= m,
                "fewer singular values than dimensions".into(),
            ),
            (
                f.cumulative_variance.len() == f.singular_values.len(),
                "cumulative_variance and singular_values differ in length".into(),
            ),
            (
                f.cumulative_variance
                    .windows(2)
                    .all(|w| w[0] <= w[1] + 1e-12)
                    && f.cumulative_variance
                        .iter()
                        .all(|&c| (0.0..=1.0 + 1e-9).contains(&c)),
                "cumulative_variance must be non-decreasing fractions".into(),
            ),
            (
                [&f.coord_min, &f.coord_max, &f.coord_std]
                    .iter()
                    .all(|v| v.len() == m),
                format!("coordinate ranges and spreads need {m} values"),
            ),
            (
                f.coords.iter().all(|r| r.len() == m),
                format!("every coordinate row needs {m}"),
            ),
            (
                k >= 1 && f.centres.iter().all(|c| c.len() == m),
                "bad centres".into(),
            ),
            (
                f.labels.len() == t && f.labels.iter().all(|&l| l < k),
                "labels must give one cluster < k per training frame".into(),
            ),
            (
                f.key_frames.len() == k && f.key_frames.iter().all(|&i| i < t),
                "key_frames must give one training frame per centre".into(),
            ),
            (
                f.frames.len() == t && f.frames.iter().all(|r| r.source < f.sources.len()),
                "frames must give one source per training frame".into(),
            ),
            (all_finite(&f), "every number must be finite".into()),
            (
                f.coord_min
                    .iter()
                    .zip(&f.coord_max)
                    .all(|(&lo, &hi)| lo <= hi && (hi - lo).is_finite())
                    && f.coord_std.iter().all(|&s| s >= 0.0),
                "every coordinate range needs coord_min ≤ coord_max (a finite width) and a \
                 spread coord_std ≥ 0"
                    .into(),
            ),
        ];
        if let Some((_, msg)) = checks.into_iter().find(|(ok, _)| !ok) {
            return Err(bad(msg));
        }
        Ok(MotionSubspace {
            skeleton,
            dof_names: f.dof_names,
            mean: f.mean,
            basis: f.basis,
            singular_values: f.singular_values,
            cumulative_variance: f.cumulative_variance,
            variance_threshold: f.variance_threshold,
            coords: f.coords,
            coord_min: f.coord_min,
            coord_max: f.coord_max,
            coord_std: f.coord_std,
            centres: f.centres,
            labels: f.labels,
            key_frames: f.key_frames,
            frames: f.frames,
            sources: f.sources,
        })
    }
}

fn all_finite(f: &ModelFile) -> bool {
    let flat = |v: &Vec<Vec<f64>>| v.iter().flatten().all(|x| x.is_finite());
    let one = |v: &Vec<f64>| v.iter().all(|x| x.is_finite());
    one(&f.mean)
        && one(&f.singular_values)
        && one(&f.cumulative_variance)
        && one(&f.coord_min)
        && one(&f.coord_max)
        && one(&f.coord_std)
        && flat(&f.basis)
        && flat(&f.coords)
        && flat(&f.centres)
}
