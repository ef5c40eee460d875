//! Landscape sanity on real data (issue 5): side view, noise 0, silhouettes of 07_01 frames
//! by the independent renderer; the lowest-cost training pose with the true global rotation
//! must lie within 4 frames of the truth or of its left–right twin in ≥ 90 % of frames —
//! measured as poses, since the walk repeats its gait cycle (see `LandscapeReport`).

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

use haga::mocap::{Motion, Skeleton};
use haga::shape::landscape::{LandscapeParams, landscape};
use haga::subspace::{SubspaceParams, TrainingSet};
use rand::SeedableRng;

#[test]
fn best_training_pose_is_the_true_frame_or_its_twin() {
    let d = common::data();
    let skel = Skeleton::from_asf_file(d.join("cmu/07.asf")).unwrap();
    let walk = Motion::from_amc_file(d.join("cmu/07_01.amc"), &skel).unwrap();
    let sub = SubspaceParams::default()
        .fit(
            &[TrainingSet::whole("07_01", &skel, &walk)],
            &mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1),
        )
        .unwrap();
    let r = landscape(&skel, &walk, &sub, &LandscapeParams::default()).unwrap();
    eprintln!(
        "noise 0: {} frames; by frame index: strict {:.1} %, twin-tolerant {:.1} %; \
         cycle-aware: strict {:.1} %, twin-tolerant {:.1} %; best pose off by {:.2}° on \
         average, {:.2}° at worst",
        r.frames,
        100.0 * r.strict,
        100.0 * r.twin_tolerant,
        100.0 * r.strict_pose,
        100.0 * r.twin_tolerant_pose,
        r.mean_pick_deg,
        r.worst_pick_deg
    );
    assert_eq!(r.frames, 40);
    // Measured (session 18, the calibrated body thickness of `render::body`): index 67.5 %,
    // cycle-aware 90.0 % strict and twin-tolerant, the bar; with the table's radii
    // (`part_scale` 1) 85 %. Most index misses pick the same gait phase one cycle away (the
    // walk repeats every ~130 frames), whose pose differs from the truth by no more than
    // the cycles differ from each other.
    assert!(r.twin_tolerant_pose >= 0.9, "{:?}", r.picks);
    assert!(
        r.worst_pick_deg < 3.5,
        "worst pick {:.2}°",
        r.worst_pick_deg
    );
    assert!(r.mean_pick_deg < 1.5, "mean pick {:.2}°", r.mean_pick_deg);
}
