//! Left–right mirroring of poses.
//!
//! Reflecting the world in the body's sagittal plane (x ↦ −x for CMU skeletons, whose left
//! limbs lie at +x at rest) maps a rotation `R` to `S·R·S` with `S = diag(−1, 1, 1)`, and
//! `S·Rx(a)·S = Rx(a)`, `S·Ry(a)·S = Ry(−a)`, `S·Rz(a)·S = Rz(−a)`. CMU axis frames are
//! mirror images (`lhumerus axis 180 −30 −90` ↔ `rhumerus axis 180 30 90`, so
//! `C_r = S·C_l·S`), hence the mirrored pose swaps each `l…` bone with its `r…` counterpart,
//! keeps `rx` and negates `ry` and `rz` (and `tx`); bones on the midline (spine, neck, head)
//! keep their place with the same sign changes. For the root this mirrors yaw and roll and the
//! x translation.
//!
//! Seen from the mirrored viewpoint, a pose and its mirror give mirror-image silhouettes: a
//! monocular silhouette cannot tell them apart, so every estimate has this twin.

use super::{Channel, MocapError, MocapErrorKind, Pose, Skeleton};

/// A precomputed left–right mirror for one skeleton.
#[derive(Debug, Clone)]
pub struct Mirror {
    /// For each joint DOF: where its mirrored value goes and the sign.
    joints: Vec<(usize, f64)>,
}

fn sign(c: Channel) -> f64 {
    match c {
        Channel::Rx | Channel::Ty | Channel::Tz | Channel::L => 1.0,
        Channel::Ry | Channel::Rz | Channel::Tx => -1.0,
    }
}

/// The counterpart of a bone name (`lfemur` ↔ `rfemur`), if the skeleton has one.
fn counterpart(skeleton: &Skeleton, name: &str) -> Option<usize> {
    let swapped = if let Some(rest) = name.strip_prefix('l') {
        format!("r{rest}")
    } else if let Some(rest) = name.strip_prefix('r') {
        format!("l{rest}")
    } else {
        return None;
    };
    skeleton.bone_index(&swapped)
}

impl Mirror {
    /// Builds the mirror map; fails if a bone and its counterpart have different DOFs.
    pub fn new(skeleton: &Skeleton) -> Result<Self, MocapError> {
        let offsets = skeleton.joint_offsets();
        let mut joints = vec![(0, 1.0); skeleton.joint_dof_count()];
        for (b, bone) in skeleton.bones.iter().enumerate() {
            let target = counterpart(skeleton, &bone.name).unwrap_or(b);
            let other = &skeleton.bones[target];
            if other.dofs != bone.dofs {
                return Err(MocapError::whole(MocapErrorKind::SkeletonMismatch(
                    format!(
                        "cannot mirror: `{}` and `{}` have different DOFs",
                        bone.name, other.name
                    ),
                )));
            }
            for (k, &c) in bone.dofs.iter().enumerate() {
                joints[offsets[b] + k] = (offsets[target] + k, sign(c));
            }
        }
        Ok(Self { joints })
    }

    /// Mirrors a joint-DOF vector into `out` (same length).
    pub fn mirror_joints_into(&self, joints: &[f64], out: &mut [f64]) {
        for (&(to, s), &v) in self.joints.iter().zip(joints) {
            out[to] = s * v;
        }
    }

    /// The mirrored pose (joints swapped left–right, root yaw, roll and x translation negated).
    pub fn mirror_pose(&self, pose: &Pose) -> Pose {
        let mut joints = vec![0.0; pose.joints.len()];
        self.mirror_joints_into(&pose.joints, &mut joints);
        let [tx, ty, tz] = pose.root_translation;
        let [rx, ry, rz] = pose.root_rotation;
        Pose {
            root_translation: [-tx, ty, tz],
            root_rotation: [rx, -ry, -rz],
            joints,
        }
    }
}

/// A left–right symmetric copy of a skeleton: each right bone takes the mirrored direction,
/// length and axis of its left counterpart, and midline bones are put in the mirror plane.
/// On such a skeleton [`Mirror::mirror_pose`] gives exactly mirrored joint positions.
pub fn symmetrized(skeleton: &Skeleton) -> Skeleton {
    let mut s = skeleton.clone();
    for b in 0..s.bones.len() {
        if counterpart(&s, &s.bones[b].name).is_none() {
            s.bones[b].direction[0] = 0.0;
            s.bones[b].axis[1] = 0.0;
            s.bones[b].axis[2] = 0.0;
        }
        let right = s.bones[b]
            .name
            .strip_prefix('l')
            .and_then(|rest| s.bone_index(&format!("r{rest}")));
        if let Some(r) = right {
            let l = s.bones[b].clone();
            s.bones[r].direction = [-l.direction[0], l.direction[1], l.direction[2]];
            s.bones[r].length = l.length;
            s.bones[r].axis = [l.axis[0], -l.axis[1], -l.axis[2]];
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{JointPositions, Kinematics};

    fn skel() -> Skeleton {
        let d = crate::data::locate_data(None).unwrap();
        Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap()
    }

    #[test]
    fn mirror_is_an_involution() {
        let s = skel();
        let m = Mirror::new(&s).unwrap();
        let mut p = Pose::zero(&s);
        for (i, v) in p.joints.iter_mut().enumerate() {
            *v = (i as f64 * 7.3) % 50.0 - 25.0;
        }
        p.root_rotation = [10.0, 20.0, 30.0];
        p.root_translation = [1.0, 2.0, 3.0];
        assert_eq!(m.mirror_pose(&m.mirror_pose(&p)), p);
    }

    #[test]
    fn mirrored_pose_has_mirrored_joint_positions_on_a_symmetric_skeleton() {
        let s = symmetrized(&skel());
        let m = Mirror::new(&s).unwrap();
        let fk = Kinematics::new(&s);
        let mut p = Pose::zero(&s);
        for (i, v) in p.joints.iter_mut().enumerate() {
            *v = (i as f64 * 13.7) % 60.0 - 30.0;
        }
        p.root_rotation = [5.0, 40.0, -12.0];
        p.root_translation = [3.0, 16.0, -2.0];
        let (mut a, mut b) = (JointPositions::default(), JointPositions::default());
        fk.forward(&p, &mut a);
        fk.forward(&m.mirror_pose(&p), &mut b);
        for (i, bone) in s.bones.iter().enumerate() {
            let j = counterpart(&s, &bone.name).unwrap_or(i);
            let e = a.bone_end[i];
            let f = b.bone_end[j];
            assert!(
                (e.x + f.x).abs() < 1e-9 && (e.y - f.y).abs() < 1e-9 && (e.z - f.z).abs() < 1e-9,
                "{}: {e:?} vs {f:?}",
                bone.name
            );
        }
    }
}
