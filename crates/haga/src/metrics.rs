//! Error measures against mocap ground truth (paper §4.3.2, Eqs. 9–11), plus the ones a
//! reader needs to interpret them.
//!
//! * `D` (Eq. 9): the mean absolute joint-angle difference over the skeleton's joint DOFs
//!   (56 for CMU; the root's six are excluded), each difference wrapped to ±180°.
//! * `μ_seq`, `σ_seq` (Eqs. 10–11): mean and (population) standard deviation of `D` over the
//!   frames.
//! * Left–right resolution: a silhouette cannot tell a pose from its depth twin, so the
//!   report also gives `μ_seq` of the estimate's left–right mirror; `mu_seq_lr_deg` is the
//!   lower of the two (one choice for the whole sequence, `lr_mirrored` says which).
//! * Global-rotation error: the angle of `R_estᵀ·R_truth` (degrees), meaningful when both
//!   poses are in the same (camera) frame.
//! * MPJPE: mean Euclidean joint-position error in millimetres, both poses on the truth
//!   skeleton with their roots at the origin, each with its own global rotation.
//! * References ([`reference_errors`]): the subspace floor (the truth projected onto the
//!   subspace and reconstructed, Eq. 1) and the model's mean pose.

use crate::kinematics::{JointPositions, Kinematics, wrap_deg};
use crate::mocap::{Mirror, MocapError, Pose, Skeleton};
use crate::subspace::MotionSubspace;
use serde::{Deserialize, Serialize};

/// Errors of the evaluation.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// Different frame counts.
    #[error("the truth has {truth} frames but the estimate {estimate}")]
    FrameCount {
        /// Truth frames.
        truth: usize,
        /// Estimate frames.
        estimate: usize,
    },
    /// No frames.
    #[error("nothing to evaluate: no frames")]
    Empty,
    /// Joint vectors of different lengths.
    #[error("frame {frame}: {got} joint DOFs, expected {expected}")]
    Dofs {
        /// 0-based frame.
        frame: usize,
        /// DOFs found.
        got: usize,
        /// DOFs expected.
        expected: usize,
    },
    /// The skeleton cannot be mirrored.
    #[error(transparent)]
    Mirror(#[from] MocapError),
}

pub use crate::kinematics::joint_error_deg;

/// Mean and population standard deviation (Eqs. 10–11).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt();
    (m, s)
}

/// A sequence's errors (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Frames evaluated.
    pub frames: usize,
    /// `μ_seq` (Eq. 10), degrees.
    pub mu_seq_deg: f64,
    /// `σ_seq` (Eq. 11), degrees.
    pub sigma_seq_deg: f64,
    /// `μ_seq` of the left–right-mirrored estimate.
    pub mu_seq_mirrored_deg: f64,
    /// The lower of the two.
    pub mu_seq_lr_deg: f64,
    /// `σ_seq` of the chosen one.
    pub sigma_seq_lr_deg: f64,
    /// Whether the mirrored estimate was the closer one.
    pub lr_mirrored: bool,
    /// Mean global-rotation error (degrees).
    pub global_rotation_deg: f64,
    /// Mean per-joint position error (mm).
    pub mpjpe_mm: f64,
    /// `D` per frame (Eq. 9), degrees.
    pub per_frame_deg: Vec<f64>,
    /// `D` per frame of the chosen (raw or mirrored) estimate.
    pub per_frame_lr_deg: Vec<f64>,
    /// Mean absolute error per bone (over its DOFs and the frames; Fig. 12), degrees.
    pub per_bone_deg: Vec<(String, f64)>,
    /// Mean absolute error per joint DOF (named as in [`Skeleton::joint_dofs`], e.g.
    /// `ltibia.rx`, knee flexion) over the frames, of the chosen (raw or mirrored) estimate,
    /// degrees. Biomechanics reads single angles, not the mean over 56 of them.
    pub per_dof_deg: Vec<(String, f64)>,
}

impl Report {
    /// The error of the joint DOF named `name` (see [`Report::per_dof_deg`]).
    pub fn dof_error(&self, name: &str) -> Option<f64> {
        self.per_dof_deg
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, e)| *e)
    }
}

/// The estimate as the report compares it: `estimate` itself, or — when `lr_mirrored`
/// ([`Report::lr_mirrored`]) — each frame's joints mirrored left for right (the root is left
/// as it is: only joint angles are compared by Eq. 9). For plotting estimated joint angles
/// beside the truth's.
pub fn chosen_estimate(
    skeleton: &Skeleton,
    estimate: &[Pose],
    lr_mirrored: bool,
) -> Result<Vec<Pose>, MetricsError> {
    if !lr_mirrored {
        return Ok(estimate.to_vec());
    }
    let mirror = Mirror::new(skeleton)?;
    Ok(estimate
        .iter()
        .map(|p| {
            let mut q = p.clone();
            mirror.mirror_joints_into(&p.joints, &mut q.joints);
            q
        })
        .collect())
}

/// Angle (degrees) between two rotations.
fn rotation_angle(a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    (((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0))
        .acos()
        .to_degrees()
}

/// Evaluates `estimate` against `truth` (both poses of `skeleton`).
pub fn evaluate(
    skeleton: &Skeleton,
    truth: &[Pose],
    estimate: &[Pose],
) -> Result<Report, MetricsError> {
    if truth.len() != estimate.len() {
        return Err(MetricsError::FrameCount {
            truth: truth.len(),
            estimate: estimate.len(),
        });
    }
    if truth.is_empty() {
        return Err(MetricsError::Empty);
    }
    let dofs = skeleton.joint_dof_count();
    for (f, (t, e)) in truth.iter().zip(estimate).enumerate() {
        for p in [t, e] {
            if p.joints.len() != dofs {
                return Err(MetricsError::Dofs {
                    frame: f,
                    got: p.joints.len(),
                    expected: dofs,
                });
            }
        }
    }
    let mirror = Mirror::new(skeleton)?;
    let fk = Kinematics::new(skeleton);
    let mut mirrored = vec![0.0; dofs];
    let (mut raw, mut mir) = (Vec::new(), Vec::new());
    let mut per_dof_raw = vec![0.0; dofs];
    let mut per_dof_mir = vec![0.0; dofs];
    let (mut rot, mut mpjpe) = (0.0, 0.0);
    let (mut pa, mut pb) = (JointPositions::default(), JointPositions::default());
    let mm = skeleton.units.metres_per_unit() * 1000.0;
    for (t, e) in truth.iter().zip(estimate) {
        raw.push(joint_error_deg(&e.joints, &t.joints));
        mirror.mirror_joints_into(&e.joints, &mut mirrored);
        mir.push(joint_error_deg(&mirrored, &t.joints));
        for k in 0..dofs {
            per_dof_raw[k] += wrap_deg(e.joints[k] - t.joints[k]).abs();
            per_dof_mir[k] += wrap_deg(mirrored[k] - t.joints[k]).abs();
        }
        rot += rotation_angle(&fk.root_rotation(e), &fk.root_rotation(t));
        let at_origin = |p: &Pose| Pose {
            root_translation: [0.0; 3],
            ..p.clone()
        };
        fk.forward(&at_origin(t), &mut pa);
        fk.forward(&at_origin(e), &mut pb);
        let d: f64 = pa
            .bone_end
            .iter()
            .zip(&pb.bone_end)
            .map(|(a, b)| (a - b).norm())
            .sum::<f64>()
            / pa.bone_end.len().max(1) as f64;
        mpjpe += d * mm;
    }
    let n = truth.len() as f64;
    let (mu, sigma) = mean_std(&raw);
    let (mu_m, sigma_m) = mean_std(&mir);
    let lr_mirrored = mu_m < mu;
    let per_dof = if lr_mirrored {
        &per_dof_mir
    } else {
        &per_dof_raw
    };
    let mut per_bone: Vec<(String, f64, usize)> = Vec::new();
    let entries = skeleton.joint_dofs();
    for (k, entry) in entries.iter().enumerate() {
        let name = entry
            .bone
            .map_or_else(|| entry.name.clone(), |b| skeleton.bones[b].name.clone());
        match per_bone.iter_mut().find(|(b, _, _)| *b == name) {
            Some(x) => {
                x.1 += per_dof[k];
                x.2 += 1;
            }
            None => per_bone.push((name, per_dof[k], 1)),
        }
    }
    Ok(Report {
        frames: truth.len(),
        mu_seq_deg: mu,
        sigma_seq_deg: sigma,
        mu_seq_mirrored_deg: mu_m,
        mu_seq_lr_deg: mu.min(mu_m),
        sigma_seq_lr_deg: if lr_mirrored { sigma_m } else { sigma },
        lr_mirrored,
        global_rotation_deg: rot / n,
        mpjpe_mm: mpjpe / n,
        per_frame_lr_deg: if lr_mirrored { mir } else { raw.clone() },
        per_frame_deg: raw,
        per_bone_deg: per_bone
            .into_iter()
            .map(|(b, s, c)| (b, s / (c as f64 * n)))
            .collect(),
        per_dof_deg: entries
            .into_iter()
            .zip(per_dof)
            .map(|(e, s)| (e.name, s / n))
            .collect(),
    })
}

/// The reference rows for a subspace: `(floor, mean pose)` as `μ_seq` in degrees.
pub fn reference_errors(subspace: &MotionSubspace, truth: &[Pose]) -> (f64, f64) {
    let floor: Vec<f64> = truth
        .iter()
        .map(|t| {
            joint_error_deg(
                &subspace.reconstruct(&subspace.project(&t.joints)),
                &t.joints,
            )
        })
        .collect();
    let mean: Vec<f64> = truth
        .iter()
        .map(|t| joint_error_deg(&subspace.mean, &t.joints))
        .collect();
    (mean_std(&floor).0, mean_std(&mean).0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn data() -> (Skeleton, Vec<Pose>) {
        let d = crate::data::locate_data(None).unwrap();
        let s = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
        let m = crate::mocap::Motion::from_amc_file(d.join("cmu/07_02.amc"), &s).unwrap();
        (s, m.frames.into_iter().step_by(20).collect())
    }

    #[test]
    fn perfect_estimate_has_zero_error_and_mirror_is_detected() {
        let (s, truth) = data();
        let r = evaluate(&s, &truth, &truth).unwrap();
        assert_eq!(r.mu_seq_deg, 0.0);
        assert!(r.mpjpe_mm < 1e-9 && r.global_rotation_deg < 1e-4);
        assert!(!r.lr_mirrored);
        let mirror = Mirror::new(&s).unwrap();
        let est: Vec<Pose> = truth.iter().map(|p| mirror.mirror_pose(p)).collect();
        let r = evaluate(&s, &truth, &est).unwrap();
        assert!(r.lr_mirrored && r.mu_seq_lr_deg < 1e-9 && r.mu_seq_deg > 1.0);
        assert_eq!(
            r.per_bone_deg.len(),
            s.bones.iter().filter(|b| !b.dofs.is_empty()).count()
        );
    }

    #[test]
    fn a_known_offset_gives_that_error() {
        let (s, truth) = data();
        let est: Vec<Pose> = truth
            .iter()
            .map(|p| {
                let mut q = p.clone();
                q.joints.iter_mut().for_each(|j| *j += 3.0);
                q
            })
            .collect();
        let r = evaluate(&s, &truth, &est).unwrap();
        assert!((r.mu_seq_deg - 3.0).abs() < 1e-9 && r.sigma_seq_deg < 1e-9);
        assert!(r.mpjpe_mm > 1.0);
        assert!(matches!(
            evaluate(&s, &truth, &est[1..]),
            Err(MetricsError::FrameCount { .. })
        ));
    }

    #[test]
    fn per_dof_errors_name_the_dof_that_is_off_and_follow_the_mirror_choice() {
        let (s, truth) = data();
        let knee = s
            .joint_dofs()
            .iter()
            .position(|e| e.name == "ltibia.rx")
            .unwrap();
        let est: Vec<Pose> = truth
            .iter()
            .map(|p| {
                let mut q = p.clone();
                q.joints[knee] += 6.0;
                q
            })
            .collect();
        let r = evaluate(&s, &truth, &est).unwrap();
        assert!(!r.lr_mirrored);
        assert_eq!(r.per_dof_deg.len(), s.joint_dof_count());
        assert!((r.dof_error("ltibia.rx").unwrap() - 6.0).abs() < 1e-9);
        assert_eq!(r.dof_error("rtibia.rx"), Some(0.0));
        assert_eq!(r.dof_error("no.such"), None);
        // Mean over the DOFs is μ_seq (Eq. 9 averaged over the frames).
        let mean: f64 = r.per_dof_deg.iter().map(|d| d.1).sum::<f64>() / r.per_dof_deg.len() as f64;
        assert!((mean - r.mu_seq_deg).abs() < 1e-9);
        // The same estimate mirrored (the offset now on the right knee): the report picks
        // its mirror, which puts the offset back on the left knee.
        let mirror = Mirror::new(&s).unwrap();
        let est_m: Vec<Pose> = est.iter().map(|p| mirror.mirror_pose(p)).collect();
        let r = evaluate(&s, &truth, &est_m).unwrap();
        assert!(r.lr_mirrored);
        assert!((r.dof_error("ltibia.rx").unwrap() - 6.0).abs() < 1e-9);
        let chosen = chosen_estimate(&s, &est_m, r.lr_mirrored).unwrap();
        for (c, e) in chosen.iter().zip(&est) {
            assert!((c.joints[knee] - e.joints[knee]).abs() < 1e-9);
        }
        assert_eq!(chosen_estimate(&s, &est, false).unwrap(), est);
    }

    proptest! {
        #[test]
        fn wrapped_error_is_symmetric_and_bounded(a in -720.0f64..720.0, b in -720.0f64..720.0) {
            let e = joint_error_deg(&[a], &[b]);
            prop_assert!((e - joint_error_deg(&[b], &[a])).abs() < 1e-9);
            prop_assert!((0.0..=180.0).contains(&e));
        }
    }
}
