//! Forward kinematics of Acclaim (ASF/AMC) skeletons, following the CMU convention.
//!
//! For column vectors, with every matrix a rotation in world axes:
//!
//! * each bone has an axis frame `C = euler(axis, axis order)`; for `axis ax ay az XYZ` that is
//!   `C = Rz(az)·Ry(ay)·Rx(ax)` (the first letter's rotation is applied first);
//! * the motion rotation `M` composes the bone's rotation DOFs in its `dof` order, the first
//!   listed applied first: `dof rx ry rz` gives `M = Rz(rz)·Ry(ry)·Rx(rx)` (missing DOFs are 0);
//! * the bone's local rotation is `L = C·M·C⁻¹` (the Acclaim documentation writes `C⁻¹·M·C`
//!   for row vectors), its global rotation `G = G_parent·L`, with the root's
//!   `G_root = C_root·M_root·C_root⁻¹` (`C_root` from `:root orientation`, `M_root` from the root
//!   rotation channels in the root's `order`);
//! * the bone vector at rest is `direction × length` in world axes, and the bone's end is
//!   `start + G·(direction × (length + l) + C·t)` where `t = (tx, ty, tz)` and `l` are the
//!   bone's translation and stretch DOFs (CMU skeletons have neither); its start is its parent's
//!   end, or the root position (`:root position` + root translation) for children of the root.
//!
//! This matches the BVH conversions in `shared/data/cmu-bvh` (see `tests/bvh_oracle.rs`): the
//! BVH local rotation `Rz·Ry·Rx` of a joint equals `C·M·Cᵀ` of the ASF bone starting there.
//! The hot loop writes into a caller-owned [`JointPositions`] and does not allocate once that
//! buffer has its size.

use crate::mocap::{Channel, Pose, Skeleton};
use nalgebra::{Matrix3, Vector3};

/// An angle difference wrapped into [−180°, 180°).
pub fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// Eq. (9): mean absolute wrapped difference (degrees) of two joint vectors (0 for empty
/// ones). Lives here, beside [`wrap_deg`], so that both the tracker and [`crate::metrics`]
/// can use it without the data flow pointing backwards.
pub fn joint_error_deg(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.iter()
        .zip(b)
        .map(|(x, y)| wrap_deg(x - y).abs())
        .sum::<f64>()
        / a.len() as f64
}

/// Rotation by `deg` degrees about axis 0 = x, 1 = y, 2 = z.
pub fn axis_rotation(axis: usize, deg: f64) -> Matrix3<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// Euler rotation: `angles[k]` (degrees) about axis `order[k]`, the first applied first, so
/// order `[0, 1, 2]` (XYZ) gives `Rz·Ry·Rx`.
pub fn euler(order: [usize; 3], angles: [f64; 3]) -> Matrix3<f64> {
    axis_rotation(order[2], angles[2])
        * axis_rotation(order[1], angles[1])
        * axis_rotation(order[0], angles[0])
}

/// Decomposes a rotation into BVH's `Rz(z)·Ry(y)·Rx(x)`, returning `[z, y, x]` in degrees.
pub fn zyx_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let rot = nalgebra::Rotation3::from_matrix_unchecked(*r);
    let (roll, pitch, yaw) = rot.euler_angles(); // r = Rz(yaw)·Ry(pitch)·Rx(roll)
    [yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees()]
}

/// The global rotation from a heading: `R_y(yaw)·R_x(pitch)·R_z(roll)` (degrees), i.e. the
/// body rolled about its forward axis, pitched about its left–right axis, then turned about
/// the vertical. Unlike the ASF root's `R_z·R_y·R_x`, whose gimbal lock sits at a yaw of ±90°
/// (exactly the side view), this is singular only for a body pitched by ±90°.
pub fn heading_rotation(heading: [f64; 3]) -> Matrix3<f64> {
    axis_rotation(1, heading[0]) * axis_rotation(0, heading[1]) * axis_rotation(2, heading[2])
}

/// The inverse of [`heading_rotation`]: `[yaw, pitch, roll]` in degrees.
pub fn heading_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let pitch = (-r[(1, 2)]).clamp(-1.0, 1.0).asin();
    let roll = r[(1, 0)].atan2(r[(1, 1)]);
    let yaw = r[(0, 2)].atan2(r[(2, 2)]);
    [yaw.to_degrees(), pitch.to_degrees(), roll.to_degrees()]
}

/// The root rotation angles `[rx, ry, rz]` of a CMU root (order XYZ, axis 0 0 0, i.e.
/// `R_z·R_y·R_x`) for a rotation matrix.
pub fn root_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let [z, y, x] = zyx_angles(r);
    [x, y, z]
}

#[derive(Debug, Clone)]
struct BoneFk {
    parent: Option<usize>,
    c: Matrix3<f64>,
    ct: Matrix3<f64>,
    rest: Vector3<f64>,
    direction: Vector3<f64>,
    offset: usize,
    dofs: Vec<Channel>,
}

/// Precomputed forward kinematics of one skeleton.
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::{kinematics::{JointPositions, Kinematics}, mocap::{Motion, Skeleton}};
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let fk = Kinematics::new(&skel);
/// let mut joints = JointPositions::default();
/// fk.forward(&walk.frames[0], &mut joints);
/// let head = skel.bone_index("head").unwrap();
/// assert!(joints.bone_end[head].y > joints.root.y); // Y is up
/// # Ok::<(), haga::mocap::MocapError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Kinematics {
    bones: Vec<BoneFk>,
    order: Vec<usize>,
    root_c: Matrix3<f64>,
    root_ct: Matrix3<f64>,
    root_position: Vector3<f64>,
    root_rotation_order: Vec<usize>,
}

/// Output of [`Kinematics::forward`]: 3D positions (ASF units, world axes, Y up) and global
/// rotations, indexed by bone.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointPositions {
    /// The root position.
    pub root: Vector3<f64>,
    /// The root's global rotation.
    pub root_rotation: Matrix3<f64>,
    /// Where each bone starts (the joint with its parent).
    pub bone_start: Vec<Vector3<f64>>,
    /// Where each bone ends.
    pub bone_end: Vec<Vector3<f64>>,
    /// Each bone's global rotation `G`.
    pub global: Vec<Matrix3<f64>>,
}

impl Kinematics {
    /// Precomputes axis frames and rest vectors.
    pub fn new(skeleton: &Skeleton) -> Self {
        let offsets = skeleton.joint_offsets();
        let bones = skeleton
            .bones
            .iter()
            .zip(offsets)
            .map(|(b, offset)| {
                let c = euler(b.axis_order.0, b.axis);
                let direction = Vector3::from(b.direction);
                BoneFk {
                    parent: b.parent,
                    c,
                    ct: c.transpose(),
                    rest: direction * b.length,
                    direction,
                    offset,
                    dofs: b.dofs.clone(),
                }
            })
            .collect();
        let root_c = euler(skeleton.root.axis.0, skeleton.root.orientation);
        Self {
            bones,
            order: skeleton.topological_order.clone(),
            root_c,
            root_ct: root_c.transpose(),
            root_position: Vector3::from(skeleton.root.position),
            root_rotation_order: skeleton
                .root
                .order
                .iter()
                .filter_map(|c| c.rotation_axis())
                .collect(),
        }
    }

    /// Number of bones.
    pub fn bone_count(&self) -> usize {
        self.bones.len()
    }

    /// The root's global rotation for a pose (`C_root·M_root·C_rootᵀ`).
    pub fn root_rotation(&self, pose: &Pose) -> Matrix3<f64> {
        let mut m = Matrix3::identity();
        for &a in &self.root_rotation_order {
            m = axis_rotation(a, pose.root_rotation[a]) * m;
        }
        self.root_c * m * self.root_ct
    }

    /// The local rotation `L = C·M·Cᵀ` of bone `b` for a joint-DOF vector.
    pub fn local_rotation(&self, b: usize, joints: &[f64]) -> Matrix3<f64> {
        let bone = &self.bones[b];
        let mut m = Matrix3::identity();
        for (k, &ch) in bone.dofs.iter().enumerate() {
            if let Some(a) = ch.rotation_axis() {
                m = axis_rotation(a, joints[bone.offset + k]) * m;
            }
        }
        bone.c * m * bone.ct
    }

    /// Forward kinematics of `pose` into `out` (resized on first use, then reused).
    ///
    /// `pose.joints` must have the skeleton's joint-DOF count (as every parsed [`Pose`] does);
    /// missing trailing values are read as 0.
    pub fn forward(&self, pose: &Pose, out: &mut JointPositions) {
        let n = self.bones.len();
        out.bone_start.resize(n, Vector3::zeros());
        out.bone_end.resize(n, Vector3::zeros());
        out.global.resize(n, Matrix3::identity());
        out.root = self.root_position + Vector3::from(pose.root_translation);
        out.root_rotation = self.root_rotation(pose);
        for &b in &self.order {
            let bone = &self.bones[b];
            let (parent_rot, start) = match bone.parent {
                Some(p) => (out.global[p], out.bone_end[p]),
                None => (out.root_rotation, out.root),
            };
            let mut m = Matrix3::identity();
            let mut t = Vector3::zeros();
            let mut stretch = 0.0;
            for (k, &ch) in bone.dofs.iter().enumerate() {
                let v = pose.joints.get(bone.offset + k).copied().unwrap_or(0.0);
                if let Some(a) = ch.rotation_axis() {
                    m = axis_rotation(a, v) * m;
                } else if let Some(a) = ch.translation_axis() {
                    t[a] = v;
                } else {
                    stretch = v;
                }
            }
            let g = parent_rot * bone.c * m * bone.ct;
            let mut v = bone.rest;
            if stretch != 0.0 {
                v += bone.direction * stretch;
            }
            if t != Vector3::zeros() {
                v += bone.c * t;
            }
            out.global[b] = g;
            out.bone_start[b] = start;
            out.bone_end[b] = start + g * v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heading_round_trips_and_matches_root_angles() {
        for h in [
            [90.0, 10.0, -5.0],
            [-84.0, -25.0, 20.0],
            [170.0, 3.0, 29.0],
            [0.0, 0.0, 0.0],
        ] {
            let r = heading_rotation(h);
            let back = heading_angles(&r);
            for (a, b) in back.iter().zip(&h) {
                assert!((a - b).abs() < 1e-9, "{back:?} vs {h:?}");
            }
            let g = root_angles(&r);
            let again = euler([0, 1, 2], g);
            assert!((again - r).norm() < 1e-9);
        }
    }

    #[test]
    fn euler_xyz_is_rz_ry_rx() {
        let r = euler([0, 1, 2], [10.0, 20.0, 30.0]);
        let expect = axis_rotation(2, 30.0) * axis_rotation(1, 20.0) * axis_rotation(0, 10.0);
        assert!((r - expect).norm() < 1e-12);
    }

    #[test]
    fn zyx_decomposition_round_trips() {
        let r = euler([0, 1, 2], [-35.0, 50.0, 120.0]);
        let [z, y, x] = zyx_angles(&r);
        let back = axis_rotation(2, z) * axis_rotation(1, y) * axis_rotation(0, x);
        assert!((r - back).norm() < 1e-9);
    }

    #[test]
    fn rotation_about_z_turns_x_into_y() {
        let v = axis_rotation(2, 90.0) * Vector3::x();
        assert!((v - Vector3::y()).norm() < 1e-12);
    }
}
