//! Every CMU file parses; AMC and ASF round trips; BVH export is read back by an independent
//! parser and reproduces the ASF/AMC joint positions; FK invariants.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::kinematics::{JointPositions, Kinematics};
use haga::mocap::bvh::{BvhOptions, to_bvh_string};
use haga::mocap::{Motion, Skeleton};
use proptest::prelude::*;

fn skeleton_of(amc: &std::path::Path) -> Skeleton {
    let stem = amc.file_stem().unwrap().to_string_lossy().into_owned();
    let subject = stem.split('_').next().unwrap();
    Skeleton::from_asf_file(common::data().join(format!("cmu/{subject}.asf"))).unwrap()
}

#[test]
fn every_asf_parses_as_a_30_bone_cmu_skeleton() {
    let asfs = common::files("cmu", "asf");
    assert_eq!(asfs.len(), 3);
    for p in asfs {
        let s = Skeleton::from_asf_file(&p).unwrap();
        assert_eq!(s.bones.len(), 30, "{}", p.display());
        assert_eq!(s.joint_dof_count(), 56);
        assert_eq!(s.dofs_per_frame(), 62);
        assert_eq!(s.units.length, 0.45);
        assert_eq!(s.topological_order.len(), 30);
        assert_eq!(s.root_children.len(), 3);
        let lfemur = &s.bones[s.bone_index("lfemur").unwrap()];
        assert_eq!(lfemur.dofs.len(), 3);
        assert_eq!(lfemur.limits.len(), 3);
        assert_eq!(lfemur.axis_order.as_string(), "XYZ");
        let names: Vec<String> = s.joint_dofs().into_iter().map(|d| d.name).collect();
        assert!(names.contains(&"lfemur.rx".to_string()));
        assert!(names.contains(&"rclavicle.rz".to_string()));
    }
}

#[test]
fn every_amc_parses_with_the_frame_counts_of_the_data_readme() {
    let expected = [
        ("07_01", 316),
        ("07_02", 329),
        ("07_04", 449),
        ("07_05", 517),
        ("09_01", 148),
        ("09_02", 130),
        ("09_03", 128),
        ("09_04", 137),
        ("09_05", 143),
        ("09_12", 1918),
        ("35_01", 358),
        ("35_02", 406),
        ("35_03", 427),
        ("35_04", 433),
        ("35_17", 167),
        ("35_18", 175),
    ];
    let amcs = common::files("cmu", "amc");
    assert_eq!(amcs.len(), expected.len());
    for p in amcs {
        let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
        let skel = skeleton_of(&p);
        let m = Motion::from_amc_file(&p, &skel).unwrap();
        let want = expected.iter().find(|(n, _)| *n == stem).unwrap().1;
        assert_eq!(m.len(), want, "{stem}");
    }
}

#[test]
fn first_frame_values_land_in_the_right_slots() {
    let data = common::data();
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap();
    let m = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap();
    let p = &m.frames[0];
    assert_eq!(p.root_translation, [8.87208, 15.7511, -31.7081]);
    assert_eq!(p.root_rotation, [5.5217, 4.9122, 3.70117]);
    let table = skel.joint_dofs();
    let at = |name: &str| p.joints[table.iter().position(|d| d.name == name).unwrap()];
    assert_eq!(at("lfemur.rx"), 24.5842);
    assert_eq!(at("lfemur.rz"), -22.1071);
    assert_eq!(at("rradius.rx"), 18.5852);
    assert_eq!(at("lthumb.rz"), 1.07601);
}

#[test]
fn amc_parse_write_parse_is_identical_on_every_file() {
    for p in common::files("cmu", "amc") {
        let skel = skeleton_of(&p);
        let a = Motion::from_amc_file(&p, &skel).unwrap();
        let text = a.to_amc_string(&skel).unwrap();
        let b = Motion::from_amc_str(&text, &skel).unwrap();
        assert_eq!(a, b, "{}", p.display());
    }
}

#[test]
fn asf_write_parse_is_identical() {
    for p in common::files("cmu", "asf") {
        let a = Skeleton::from_asf_file(&p).unwrap();
        let b = Skeleton::from_asf_str(&a.to_asf_string()).unwrap();
        assert_eq!(a, b, "{}", p.display());
    }
}

#[test]
fn radians_amc_reads_as_the_same_degrees() {
    let data = common::data();
    let skel = Skeleton::from_asf_file(data.join("cmu/09.asf")).unwrap();
    let m = Motion::from_amc_file(data.join("cmu/09_02.amc"), &skel).unwrap();
    // Re-write the first frames in radians by hand.
    let mut text = String::from(":FULLY-SPECIFIED\n:RADIANS\n");
    for (i, p) in m.frames.iter().take(3).enumerate() {
        text.push_str(&format!("{}\nroot", i + 1));
        for v in p.root_translation {
            text.push_str(&format!(" {v}"));
        }
        for v in p.root_rotation {
            text.push_str(&format!(" {}", v.to_radians()));
        }
        text.push('\n');
        let offs = skel.joint_offsets();
        for (b, bone) in skel.bones.iter().enumerate() {
            if bone.dofs.is_empty() {
                continue;
            }
            text.push_str(&bone.name);
            for k in 0..bone.dofs.len() {
                text.push_str(&format!(" {}", p.joints[offs[b] + k].to_radians()));
            }
            text.push('\n');
        }
    }
    let r = Motion::from_amc_str(&text, &skel).unwrap();
    for (a, b) in r.frames.iter().zip(&m.frames) {
        for (x, y) in a.joints.iter().zip(&b.joints) {
            assert!((x - y).abs() < 1e-9);
        }
    }
}

#[test]
fn exported_bvh_reproduces_asf_amc_joint_positions() {
    let data = common::data();
    for (subject, trial) in [("07", "07_01"), ("09", "09_02"), ("35", "35_17")] {
        let skel = Skeleton::from_asf_file(data.join(format!("cmu/{subject}.asf"))).unwrap();
        let motion = Motion::from_amc_file(data.join(format!("cmu/{trial}.amc")), &skel).unwrap();
        let opts = BvhOptions::centimetres(&skel);
        assert!((opts.scale - 2.54 / 0.45).abs() < 1e-12);
        let text = to_bvh_string(&skel, &motion, opts).unwrap();
        let bvh = common::BvhFk::parse(text.as_bytes());
        assert_eq!(bvh.frame_count(), motion.len());
        let fk = Kinematics::new(&skel);
        let mut out = JointPositions::default();
        let mut worst: f64 = 0.0;
        for (k, pose) in motion.frames.iter().enumerate() {
            fk.forward(pose, &mut out);
            let b = bvh.positions(k);
            for (i, bone) in skel.bones.iter().enumerate() {
                let j = bvh.index(&bone.name).unwrap();
                worst = worst.max((b[j] / opts.scale - out.bone_start[i]).norm());
            }
            worst = worst.max((b[bvh.index("root").unwrap()] / opts.scale - out.root).norm());
        }
        // 6 decimals in cm, parsed as f32 (~1e-5 relative at 100 cm).
        assert!(worst < 2e-3, "{trial}: worst {worst} units");
    }
}

fn cmu07() -> (Skeleton, Motion) {
    let data = common::data();
    let skel = Skeleton::from_asf_file(data.join("cmu/07.asf")).unwrap();
    let m = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel).unwrap();
    (skel, m)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// FK is rigid: every bone keeps its ASF length whatever the joint angles.
    #[test]
    fn bone_lengths_are_preserved_under_fk(
        angles in proptest::collection::vec(-180.0f64..180.0, 56),
        root in proptest::array::uniform3(-180.0f64..180.0),
        t in proptest::array::uniform3(-100.0f64..100.0),
    ) {
        let (skel, m) = cmu07();
        let mut pose = m.frames[0].clone();
        pose.joints = angles;
        pose.root_rotation = root;
        pose.root_translation = t;
        let fk = Kinematics::new(&skel);
        let mut out = JointPositions::default();
        fk.forward(&pose, &mut out);
        for (i, b) in skel.bones.iter().enumerate() {
            let len = (out.bone_end[i] - out.bone_start[i]).norm();
            let rest = nalgebra::Vector3::from(b.direction).norm() * b.length;
            prop_assert!((len - rest).abs() < 1e-9);
        }
    }

    /// Root translation moves every joint by exactly that vector.
    #[test]
    fn root_translation_translates_everything(t in proptest::array::uniform3(-50.0f64..50.0)) {
        let (skel, m) = cmu07();
        let fk = Kinematics::new(&skel);
        let (mut a, mut b) = (JointPositions::default(), JointPositions::default());
        let mut pose = m.frames[10].clone();
        fk.forward(&pose, &mut a);
        for (p, d) in pose.root_translation.iter_mut().zip(t) { *p += d; }
        fk.forward(&pose, &mut b);
        for i in 0..skel.bones.len() {
            let d = b.bone_end[i] - a.bone_end[i] - nalgebra::Vector3::from(t);
            prop_assert!(d.norm() < 1e-9);
        }
    }
}
