//! The motion subspace on real CMU data: PCA exactness, m selection, k-means determinism,
//! parameter errors, the model file.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::mocap::{Motion, Skeleton};
use haga::subspace::{
    KMeansParams, MotionSubspace, SubspaceError, SubspaceParams, TrainingSet, choose_dim,
};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::OnceLock;

fn load(subject: &str, trial: &str) -> (Skeleton, Motion) {
    let d = common::data();
    let s = Skeleton::from_asf_file(d.join(format!("cmu/{subject}.asf"))).unwrap();
    let m = Motion::from_amc_file(d.join(format!("cmu/{trial}.amc")), &s).unwrap();
    (s, m)
}

fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn walk() -> &'static (Skeleton, Motion, MotionSubspace) {
    static W: OnceLock<(Skeleton, Motion, MotionSubspace)> = OnceLock::new();
    W.get_or_init(|| {
        let (s, m) = load("07", "07_01");
        let sub = SubspaceParams::default()
            .fit(&[TrainingSet::whole("07_01", &s, &m)], &mut rng(1))
            .unwrap();
        (s, m, sub)
    })
}

#[test]
fn walking_matches_the_papers_table_1() {
    let (_, _, sub) = walk();
    // Paper, Table 1, walking: 58.69 79.18 88.67 94.50 96.02.
    let paper = [58.69, 79.18, 88.67, 94.50, 96.02];
    for (i, p) in paper.iter().enumerate() {
        let ours = 100.0 * sub.cumulative_variance[i];
        assert!(
            (ours - p).abs() < 0.02,
            "component {}: {ours:.3} vs {p}",
            i + 1
        );
    }
    assert_eq!(sub.dim(), 5);
    assert_eq!(sub.dofs(), 56);
    assert_eq!(sub.coords.len(), 316);
}

#[test]
fn centring_and_spreads() {
    let (_, m, sub) = walk();
    for k in 0..56 {
        let mean = m.frames.iter().map(|f| f.joints[k]).sum::<f64>() / 316.0;
        assert!((mean - sub.mean[k]).abs() < 1e-9);
    }
    for k in 0..sub.dim() {
        let c = sub.coords.iter().map(|x| x[k]).sum::<f64>() / 316.0;
        assert!(c.abs() < 1e-9, "coordinate {k} has mean {c}");
        // The spread of coordinate k is d_k / √T.
        let expect = sub.singular_values[k] / 316f64.sqrt();
        assert!((sub.coord_std[k] - expect).abs() < 1e-9 * expect.max(1.0));
        assert!(sub.coord_min[k] < 0.0 && sub.coord_max[k] > 0.0);
    }
    // Components are sorted and orthonormal.
    assert!(sub.singular_values.windows(2).all(|w| w[0] >= w[1]));
    for a in 0..sub.dim() {
        for b in 0..sub.dim() {
            let dot: f64 = sub.basis[a]
                .iter()
                .zip(&sub.basis[b])
                .map(|(x, y)| x * y)
                .sum();
            assert!((dot - f64::from(u8::from(a == b))).abs() < 1e-10);
        }
    }
}

#[test]
fn full_rank_reconstruction_is_exact_and_m_reconstruction_is_close() {
    let (s, m) = load("07", "07_01");
    let full = SubspaceParams::default()
        .variance(1.0)
        .fit(&[TrainingSet::whole("07_01", &s, &m)], &mut rng(1))
        .unwrap();
    let (_, _, sub5) = walk();
    let mut err5 = 0.0;
    for f in &m.frames {
        let back = full.reconstruct(&full.project(&f.joints));
        for (a, b) in back.iter().zip(&f.joints) {
            assert!((a - b).abs() < 1e-8);
        }
        let b5 = sub5.reconstruct(&sub5.project(&f.joints));
        err5 += b5
            .iter()
            .zip(&f.joints)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / 56.0;
    }
    // The training sequence's own subspace floor at m = 5 is small.
    let err5 = err5 / m.len() as f64;
    assert!(err5 > 0.1 && err5 < 2.5, "mean abs error at m = 5: {err5}");
}

#[test]
fn m_selection() {
    let cv = [0.5, 0.8, 0.949_999_999_999_5, 0.95, 0.99, 1.0];
    assert_eq!(choose_dim(&cv, 0.95), 3); // within the 1e-12 tolerance of ε
    assert_eq!(choose_dim(&cv, 0.96), 5);
    assert_eq!(choose_dim(&cv, 0.5), 1);
    assert_eq!(choose_dim(&cv, 1.0), 6);
    let (s, m) = load("09", "09_02");
    let set = [TrainingSet::whole("09_02", &s, &m)];
    for (eps, want) in [(0.9, 3), (0.95, 4), (0.96, 5)] {
        let sub = SubspaceParams::default()
            .variance(eps)
            .fit(&set, &mut rng(1))
            .unwrap();
        assert_eq!(sub.dim(), want, "ε = {eps}");
    }
    let sub = SubspaceParams::default()
        .dim(Some(7))
        .fit(&set, &mut rng(1))
        .unwrap();
    assert_eq!(sub.dim(), 7);
    assert_eq!(sub.variance_threshold, None);
}

#[test]
fn kmeans_is_deterministic_per_seed() {
    let (s, m) = load("07", "07_01");
    let set = [TrainingSet::whole("07_01", &s, &m)];
    let a = SubspaceParams::default().fit(&set, &mut rng(5)).unwrap();
    let b = SubspaceParams::default().fit(&set, &mut rng(5)).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.centres.len(), 4);
    assert_eq!(a.key_frames.len(), 4);
}

/// Whether two labelings are the same partition.
fn same_partition(a: &[usize], b: &[usize]) -> bool {
    let mut map = std::collections::HashMap::new();
    a.iter()
        .zip(b)
        .all(|(x, y)| *map.entry(*x).or_insert(*y) == *y)
        && map.values().collect::<std::collections::HashSet<_>>().len() == map.len()
}

#[test]
fn kmeans_is_stable_under_frame_reordering() {
    let (s, m) = load("07", "07_01");
    // A fixed pseudo-random permutation.
    let n = m.len();
    let mut perm: Vec<usize> = (0..n).collect();
    let mut r = rng(99);
    for i in (1..n).rev() {
        let j = rand::RngExt::random_range(&mut r, 0..=i);
        perm.swap(i, j);
    }
    let shuffled = Motion {
        frames: perm.iter().map(|&i| m.frames[i].clone()).collect(),
        frame_rate: m.frame_rate,
    };
    for seed in 1..=6 {
        let base = SubspaceParams::default()
            .fit(&[TrainingSet::whole("a", &s, &m)], &mut rng(seed))
            .unwrap();
        let sub = SubspaceParams::default()
            .fit(&[TrainingSet::whole("b", &s, &shuffled)], &mut rng(seed))
            .unwrap();
        let mut back = vec![0; n];
        for (k, &i) in perm.iter().enumerate() {
            back[i] = sub.labels[k];
        }
        assert!(
            same_partition(&base.labels, &back),
            "seed {seed}: inertia {} vs {}",
            base.kmeans_inertia(),
            sub.kmeans_inertia()
        );
        assert!((base.kmeans_inertia() - sub.kmeans_inertia()).abs() < 1e-6);
    }
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let (s, m) = load("07", "07_01");
    let set = [TrainingSet::whole("07_01", &s, &m)];
    let inval = |p: SubspaceParams| {
        matches!(
            p.fit(&set, &mut rng(0)),
            Err(SubspaceError::InvalidParameter(_))
        )
    };
    for eps in [0.0, -0.1, 1.01, f64::NAN] {
        assert!(inval(SubspaceParams::default().variance(eps)), "ε = {eps}");
    }
    assert!(inval(SubspaceParams::default().clusters(0)));
    assert!(inval(SubspaceParams::default().clusters(317)));
    assert!(inval(SubspaceParams::default().dim(Some(57))));
    assert!(inval(SubspaceParams::default().dim(Some(0))));
    assert!(inval(SubspaceParams {
        kmeans: KMeansParams {
            restarts: 0,
            ..Default::default()
        },
        ..Default::default()
    }));
    // A frame range outside the motion.
    let bad = [TrainingSet {
        frames: 300..400,
        ..TrainingSet::whole("07_01", &s, &m)
    }];
    assert!(matches!(
        SubspaceParams::default().fit(&bad, &mut rng(0)),
        Err(SubspaceError::InvalidParameter(_))
    ));
    // An AMC of a different skeleton: a skeleton whose DOF table differs.
    let mut other = s.clone();
    let i = other.bone_index("lradius").unwrap();
    other.bones[i].dofs.push(haga::mocap::Channel::Ry);
    let other_motion = Motion {
        frames: m
            .frames
            .iter()
            .map(|f| {
                let mut f = f.clone();
                f.joints.push(0.0);
                f
            })
            .collect(),
        frame_rate: 120.0,
    };
    let mixed = [
        TrainingSet::whole("07_01", &s, &m),
        TrainingSet::whole("other", &other, &other_motion),
    ];
    assert!(matches!(
        SubspaceParams::default().fit(&mixed, &mut rng(0)),
        Err(SubspaceError::SkeletonMismatch(_))
    ));
}

#[test]
fn several_motions_and_frame_ranges() {
    let (s, a) = load("07", "07_01");
    let (_, b) = load("07", "07_02");
    let sets = [
        TrainingSet {
            frames: 0..100,
            ..TrainingSet::whole("07_01", &s, &a)
        },
        TrainingSet::whole("07_02", &s, &b),
    ];
    let sub = SubspaceParams::default().fit(&sets, &mut rng(1)).unwrap();
    assert_eq!(sub.coords.len(), 100 + 329);
    assert_eq!(sub.sources[0].last_frame, 100);
    assert_eq!(sub.frame_label(100), "07_02 frame 1");
    // Subject 35 walks with another skeleton but the same DOF table: allowed.
    let (s35, m35) = load("35", "35_01");
    let multi = [
        TrainingSet::whole("07_01", &s, &a),
        TrainingSet::whole("35_01", &s35, &m35),
    ];
    assert!(SubspaceParams::default().fit(&multi, &mut rng(1)).is_ok());
}

#[test]
fn model_file_round_trips_and_rejects_bad_files() {
    let (_, _, sub) = walk();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("walk.json");
    sub.save(&p).unwrap();
    let back = MotionSubspace::load(&p).unwrap();
    assert!(&back == sub, "the model changed in a save/load round trip");

    let text = std::fs::read_to_string(&p).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "format_version",
        "dim",
        "cumulative_variance",
        "mean",
        "basis",
        "centres",
        "labels",
        "skeleton_asf",
    ] {
        assert!(v.get(key).is_some(), "model lacks `{key}`");
    }
    let bad = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut w = v.clone();
        edit(&mut w);
        let q = dir.path().join("bad.json");
        std::fs::write(&q, serde_json::to_string(&w).unwrap()).unwrap();
        let e = MotionSubspace::load(&q).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("bad.json"), "{msg}");
        msg
    };
    assert!(bad(&|w| w["format_version"] = 99.into()).contains("format_version 99"));
    assert!(bad(&|w| w["dim"] = 6.into()).contains("basis"));
    assert!(bad(&|w| w["mean"].as_array_mut().unwrap().truncate(10)).contains("mean"));
    assert!(bad(&|w| w["labels"][0] = 9.into()).contains("labels"));
    assert!(bad(&|w| w["skeleton_asf"] = "garbage".into()).contains("skeleton"));
    // A coordinate range upside down, or wider than any float: the searches clamp to it.
    let lo = v["coord_max"][1].as_f64().unwrap() + 1.0;
    assert!(bad(&|w| w["coord_min"][1] = lo.into()).contains("coord_min ≤ coord_max"));
    assert!(
        bad(&|w| {
            w["coord_min"][0] = (-1e308).into();
            w["coord_max"][0] = 1e308.into();
        })
        .contains("finite width")
    );
    assert!(bad(&|w| w["coord_std"][2] = (-1.0).into()).contains("coord_std ≥ 0"));
    assert!(
        bad(&|w| {
            w.as_object_mut().unwrap().remove("centres");
        })
        .contains("centres")
    );
    v["basis"][0][0] = serde_json::Value::String("x".into());
    let q = dir.path().join("bad2.json");
    std::fs::write(&q, serde_json::to_string(&v).unwrap()).unwrap();
    assert!(MotionSubspace::load(&q).is_err());
    std::fs::write(&q, "not json").unwrap();
    assert!(
        MotionSubspace::load(&q)
            .unwrap_err()
            .to_string()
            .contains("not JSON")
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Project ∘ reconstruct is the identity on the subspace (Eq. 1 and its inverse).
    #[test]
    fn project_reconstruct_round_trip(xs in proptest::collection::vec(-300.0f64..300.0, 5)) {
        let (_, _, sub) = walk();
        let x = sub.reconstruct(&xs);
        let back = sub.project(&x);
        for (a, b) in back.iter().zip(&xs) {
            prop_assert!((a - b).abs() < 1e-9);
        }
        // And reconstruct ∘ project is idempotent on arbitrary poses.
        let y = sub.reconstruct(&sub.project(&x));
        for (a, b) in y.iter().zip(&x) {
            prop_assert!((a - b).abs() < 1e-9);
        }
    }
}

/// An observation of 07_01's frame 40 (side view), once.
fn side_view() -> &'static haga::shape::Observation {
    use haga::render::silhouette::{SilhouetteRenderer, ViewParams, sequence_camera, staged_pose};
    static O: OnceLock<haga::shape::Observation> = OnceLock::new();
    O.get_or_init(|| {
        let (s, m, _) = walk();
        let (cam, _) = sequence_camera(s, &m.frames, &ViewParams::default()).unwrap();
        let mask = SilhouetteRenderer::new(s)
            .render(&staged_pose(&m.frames[40], true), &cam)
            .unwrap();
        haga::shape::Observation::from_mask(&mask, &Default::default()).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// A model file with numbers replaced (out of range, huge, negative, indices past the
    /// end) or array entries dropped either fails to load with an error, or loads and then
    /// estimates and tracks without panicking (session 17: an upside-down coordinate range
    /// used to load and panic the tracker).
    #[test]
    fn edited_model_files_load_with_errors_or_run(
        edits in proptest::collection::vec((0usize..12, 0usize..400, 0usize..64, 0usize..10), 1..3)
    ) {
        const KEYS: [&str; 12] = [
            "coord_min", "coord_max", "coord_std", "mean", "basis", "centres", "coords",
            "singular_values", "cumulative_variance", "labels", "key_frames", "dim",
        ];
        const VALUES: [f64; 10] = [0.0, -1.0, 1e308, -1e308, 1e-320, 1e6, -1e6, 316.0, 3.0, 0.5];
        let (_, _, sub) = walk();
        let mut v: serde_json::Value = serde_json::from_str(&sub.to_json_string()).unwrap();
        for &(key, i, j, val) in &edits {
            let x = VALUES[val];
            let slot = &mut v[KEYS[key]];
            let target = match slot {
                serde_json::Value::Array(a) if !a.is_empty() => {
                    let n = a.len();
                    match &mut a[i % n] {
                        serde_json::Value::Array(row) if !row.is_empty() => {
                            if j == 0 {
                                row.pop();
                                continue;
                            }
                            let m = row.len();
                            &mut row[j % m]
                        }
                        other => other,
                    }
                }
                other => other,
            };
            *target = serde_json::json!(x);
        }
        let Ok(edited) = MotionSubspace::from_json_str(&v.to_string()) else {
            return Ok(());
        };
        let obs = side_view();
        let params = haga::estimate::EstimateParams { budget: 60, ..Default::default() };
        let _ = haga::estimate::estimate(&edited, obs, &params, &mut rng(2));
        let mut tp = haga::track::TrackParams::default();
        tp.init.budget = 60;
        tp.init.restarts = 1;
        tp.tracks = 1;
        if let Ok(mut tracker) = haga::track::Tracker::new(&edited, tp) {
            let mut r = rng(3);
            for _ in 0..2 {
                let _ = tracker.step(obs, &mut r);
            }
        }
    }
}
