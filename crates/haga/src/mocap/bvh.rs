//! BVH (Biovision Hierarchy) writer for ASF/AMC skeletons and motions.
//!
//! Conventions, chosen so that Blender's importer (default settings: forward −Z, up Y) shows the
//! motion upright and to scale:
//!
//! * **Axes**: Y up, as in CMU data (no axis change is made).
//! * **Units**: centimetres. CMU ASF files declare `length 0.45`, meaning one ASF unit is
//!   1/0.45 inch, so one unit is `2.54 / 0.45 ≈ 5.644` cm ([`BvhOptions::centimetres`]).
//! * **Joints**: one BVH joint per ASF bone, named after it and placed at the bone's *start*;
//!   the root is `root`. A joint's OFFSET is its parent bone's rest vector (direction × length),
//!   children of the root have OFFSET 0, leaf bones end in an `End Site` at their own end.
//! * **Channels**: the root has `Xposition Yposition Zposition Zrotation Yrotation Xrotation`
//!   (position = `:root position` + root translation, in cm, root OFFSET 0), every other joint
//!   `Zrotation Yrotation Xrotation`, so a joint's local rotation is `Rz·Ry·Rx` (degrees). The
//!   value written is the Euler decomposition of the ASF local rotation `C·M·Cᵀ` (see
//!   [`crate::kinematics`]), so BVH forward kinematics reproduces the ASF/AMC joint positions.
//!   Bones without DOFs get zero rotation channels too, which every importer accepts.
//! * **Frame time**: `1 / frame_rate` (CMU: 120 Hz). No T-pose frame is added.
//!
//! Translation and stretch DOFs (`tx`, `l`, … — CMU skeletons have none) cannot be expressed
//! with rotation channels and are rejected.

use super::amc::Motion;
use super::error::{MocapError, MocapErrorKind};
use super::skeleton::{Channel, Skeleton};
use crate::kinematics::{Kinematics, zyx_angles};
use std::fmt::Write as _;

/// Options of the BVH writer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhOptions {
    /// Output length units per ASF unit.
    pub scale: f64,
    /// Frames per second; `None` takes the motion's own rate.
    pub frame_rate: Option<f64>,
}

impl BvhOptions {
    /// Centimetres, by the CMU unit convention of `skeleton` (1 unit = 1/`length` inch).
    pub fn centimetres(skeleton: &Skeleton) -> Self {
        Self {
            scale: skeleton.units.metres_per_unit() * 100.0,
            frame_rate: None,
        }
    }
}

/// Writes `motion` of `skeleton` as BVH text.
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::mocap::{Motion, Skeleton, bvh::{BvhOptions, to_bvh_string}};
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let text = to_bvh_string(&skel, &walk, BvhOptions::centimetres(&skel))?;
/// assert!(text.starts_with("HIERARCHY"));
/// # Ok::<(), haga::mocap::MocapError>(())
/// ```
pub fn to_bvh_string(
    skeleton: &Skeleton,
    motion: &Motion,
    options: BvhOptions,
) -> Result<String, MocapError> {
    motion.check_against(skeleton)?;
    for b in &skeleton.bones {
        if b.dofs.iter().any(|c| !c.is_angle()) {
            return Err(MocapError::whole(MocapErrorKind::SkeletonMismatch(
                format!(
                    "bone `{}` has translation or stretch DOFs, which BVH rotation channels cannot \
                 express",
                    b.name
                ),
            )));
        }
    }
    if skeleton.root.order.contains(&Channel::L) {
        return Err(MocapError::whole(MocapErrorKind::SkeletonMismatch(
            "root has a stretch DOF".into(),
        )));
    }
    let s = options.scale;
    let mut out = String::with_capacity(4096 + motion.len() * 1200);
    out.push_str("HIERARCHY\nROOT root\n{\n\tOFFSET 0.000000 0.000000 0.000000\n");
    out.push_str("\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n");
    let mut write_order = Vec::new();
    for &c in &skeleton.root_children {
        write_joint(skeleton, c, 1, s, &mut out, &mut write_order);
    }
    out.push_str("}\nMOTION\n");
    let fps = options.frame_rate.unwrap_or(motion.frame_rate);
    let _ = writeln!(out, "Frames: {}", motion.len());
    let _ = writeln!(out, "Frame Time: {:.8}", 1.0 / fps);
    let fk = Kinematics::new(skeleton);
    for pose in &motion.frames {
        let p: Vec<f64> = (0..3)
            .map(|k| (skeleton.root.position[k] + pose.root_translation[k]) * s)
            .collect();
        let r = zyx_angles(&fk.root_rotation(pose));
        let _ = write!(
            out,
            "{:.6} {:.6} {:.6} {:.6} {:.6} {:.6}",
            p[0], p[1], p[2], r[0], r[1], r[2]
        );
        for &b in &write_order {
            let a = zyx_angles(&fk.local_rotation(b, &pose.joints));
            let _ = write!(out, " {:.6} {:.6} {:.6}", a[0], a[1], a[2]);
        }
        out.push('\n');
    }
    Ok(out)
}

fn write_joint(
    skeleton: &Skeleton,
    b: usize,
    depth: usize,
    scale: f64,
    out: &mut String,
    order: &mut Vec<usize>,
) {
    let bone = &skeleton.bones[b];
    let ind = "\t".repeat(depth);
    let offset = match bone.parent {
        Some(p) => rest_vector(skeleton, p, scale),
        None => [0.0; 3],
    };
    let _ = writeln!(out, "{ind}JOINT {}", bone.name);
    let _ = writeln!(out, "{ind}{{");
    let _ = writeln!(
        out,
        "{ind}\tOFFSET {:.6} {:.6} {:.6}",
        offset[0], offset[1], offset[2]
    );
    let _ = writeln!(out, "{ind}\tCHANNELS 3 Zrotation Yrotation Xrotation");
    order.push(b);
    if bone.children.is_empty() {
        let e = rest_vector(skeleton, b, scale);
        let _ = writeln!(out, "{ind}\tEnd Site");
        let _ = writeln!(out, "{ind}\t{{");
        let _ = writeln!(out, "{ind}\t\tOFFSET {:.6} {:.6} {:.6}", e[0], e[1], e[2]);
        let _ = writeln!(out, "{ind}\t}}");
    }
    for &c in &bone.children {
        write_joint(skeleton, c, depth + 1, scale, out, order);
    }
    let _ = writeln!(out, "{ind}}}");
}

fn rest_vector(skeleton: &Skeleton, b: usize, scale: f64) -> [f64; 3] {
    let bone = &skeleton.bones[b];
    bone.direction.map(|d| d * bone.length * scale)
}
