//! Forward kinematics checked against the independent BVH conversions in
//! `shared/data/cmu-bvh` (cgspeed's "MotionBuilder-friendly" release), parsed by `bvh_anim`
//! and posed by the small generic BVH FK in `common`.
//!
//! Conventions found (see `shared/data/cmu-bvh/README.md`): BVH frame k+1 is AMC frame k (frame
//! 1 is an added T-pose); OFFSETs are raw ASF units; a BVH joint sits at the start of the ASF
//! bone of the same role. The conversion drops the thorax, lwrist and rwrist bone vectors, so
//! the neck, shoulders and arms differ by design: the hips, legs, feet, toes and lower spine
//! must agree to 0.5 % of body height, and with those three lengths zeroed every joint must.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::kinematics::{JointPositions, Kinematics};
use haga::mocap::{Motion, Skeleton};

/// BVH joint → ASF bone that starts there (the joints the conversion keeps as in the ASF).
const KEPT: &[(&str, &str)] = &[
    ("LeftUpLeg", "lfemur"),
    ("LeftLeg", "ltibia"),
    ("LeftFoot", "lfoot"),
    ("LeftToeBase", "ltoes"),
    ("RightUpLeg", "rfemur"),
    ("RightLeg", "rtibia"),
    ("RightFoot", "rfoot"),
    ("RightToeBase", "rtoes"),
    ("Spine", "upperback"),
    ("Spine1", "thorax"),
];

/// Every BVH joint → ASF bone starting there.
const ALL: &[(&str, &str)] = &[
    ("LHipJoint", "lhipjoint"),
    ("LeftUpLeg", "lfemur"),
    ("LeftLeg", "ltibia"),
    ("LeftFoot", "lfoot"),
    ("LeftToeBase", "ltoes"),
    ("RHipJoint", "rhipjoint"),
    ("RightUpLeg", "rfemur"),
    ("RightLeg", "rtibia"),
    ("RightFoot", "rfoot"),
    ("RightToeBase", "rtoes"),
    ("LowerBack", "lowerback"),
    ("Spine", "upperback"),
    ("Spine1", "thorax"),
    ("Neck", "lowerneck"),
    ("Neck1", "upperneck"),
    ("Head", "head"),
    ("LeftShoulder", "lclavicle"),
    ("LeftArm", "lhumerus"),
    ("LeftForeArm", "lradius"),
    ("LeftHand", "lwrist"),
    ("LeftFingerBase", "lhand"),
    ("LeftHandIndex1", "lfingers"),
    ("LThumb", "lthumb"),
    ("RightShoulder", "rclavicle"),
    ("RightArm", "rhumerus"),
    ("RightForeArm", "rradius"),
    ("RightHand", "rwrist"),
    ("RightFingerBase", "rhand"),
    ("RightHandIndex1", "rfingers"),
    ("RThumb", "rthumb"),
];

/// Largest joint distance over all frames and pairs: (distance, frame, BVH joint).
fn compare(
    skel: &Skeleton,
    motion: &Motion,
    bvh: &common::BvhFk,
    pairs: &[(&str, &str)],
) -> (f64, usize, String) {
    let fk = Kinematics::new(skel);
    let mut out = JointPositions::default();
    let mut worst = (0.0, 0, String::new());
    for (k, pose) in motion.frames.iter().enumerate() {
        fk.forward(pose, &mut out);
        let b = bvh.positions(k + 1);
        let hips = bvh.index("Hips").unwrap();
        let d = (b[hips] - out.root).norm();
        if d > worst.0 {
            worst = (d, k, "Hips".into());
        }
        for (bj, asf) in pairs {
            let bi = bvh
                .index(bj)
                .unwrap_or_else(|| panic!("BVH joint {bj} missing"));
            let ai = skel.bone_index(asf).unwrap();
            let d = (b[bi] - out.bone_start[ai]).norm();
            if d > worst.0 {
                worst = (d, k, (*bj).to_string());
            }
        }
    }
    worst
}

fn trial(bvh_path: &std::path::Path) -> (Skeleton, Motion, common::BvhFk) {
    let stem = bvh_path.file_stem().unwrap().to_string_lossy().into_owned();
    let subject = stem.split('_').next().unwrap().to_string();
    let data = common::data();
    let skel = Skeleton::from_asf_file(data.join(format!("cmu/{subject}.asf"))).unwrap();
    let motion = Motion::from_amc_file(data.join(format!("cmu/{stem}.amc")), &skel).unwrap();
    let bvh = common::BvhFk::parse(&std::fs::read(bvh_path).unwrap());
    assert_eq!(bvh.frame_count(), motion.len() + 1, "{stem}: T-pose frame");
    (skel, motion, bvh)
}

#[test]
fn kept_joints_match_every_bvh_within_half_a_percent_of_height() {
    let bvhs = common::files("cmu-bvh", "bvh");
    assert_eq!(bvhs.len(), 3, "expected the three oracle files");
    for path in bvhs {
        let (skel, motion, bvh) = trial(&path);
        let height = skel.rest_height();
        let (d, frame, joint) = compare(&skel, &motion, &bvh, KEPT);
        let rel = d / height;
        eprintln!(
            "{}: worst {d:.2e} units = {:.4} % of height {height:.2} (frame {}, {joint})",
            path.display(),
            rel * 100.0,
            frame + 1
        );
        assert!(rel < 0.005, "{}: {joint} off by {rel}", path.display());
    }
}

#[test]
fn every_joint_matches_once_the_dropped_bone_vectors_are_zeroed() {
    for path in common::files("cmu-bvh", "bvh") {
        let (mut skel, motion, bvh) = trial(&path);
        for name in ["thorax", "lwrist", "rwrist"] {
            let i = skel.bone_index(name).unwrap();
            skel.bones[i].length = 0.0;
        }
        let (d, frame, joint) = compare(&skel, &motion, &bvh, ALL);
        eprintln!(
            "{}: all joints, worst {d:.2e} units (frame {}, {joint})",
            path.display(),
            frame + 1
        );
        // The BVH holds 4-decimal values parsed as f32: 1e-3 units is ~0.06 mm.
        assert!(d < 1e-3, "{}: {joint} off by {d}", path.display());
    }
}

#[test]
fn full_skeleton_differs_where_the_conversion_restructured_it() {
    // The oracle must be able to fail: with full ASF lengths the arms are displaced.
    let path = &common::files("cmu-bvh", "bvh")[0];
    let (skel, motion, bvh) = trial(path);
    let (d, _, _) = compare(&skel, &motion, &bvh, ALL);
    assert!(d > 1.0, "expected the thorax length to show, got {d}");
}
