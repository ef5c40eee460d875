//! One left–right labelling for a whole tracked sequence (beyond the paper).
//!
//! A silhouette cannot tell a pose from its depth twin (the left–right mirrored pose, turned
//! to cast the same outline: [`Twins`]), so the tracker keeps the twin in play and takes it
//! when it scores better (the flip test, [`super::TrackParams::flip_margin`]; re-initialisations
//! can land on either too). Each such jump swaps which leg the output calls left partway
//! through the sequence. The frames before and after are each a fair reading of the
//! silhouettes, but the sequence is not: the skeleton's legs trade places in one frame, and no
//! single left–right choice fits both halves (`haga eval`'s `mu_seq_lr_deg` resolves the
//! mirror once per sequence, as a user can, not once per frame).
//!
//! [`consistent_sides`] therefore relabels the finished track. Each frame is output either as
//! tracked or as its depth twin (joints mirrored, global rotation turned; the twin casts the
//! same silhouette, so no frame's fit to its image changes). The labelling minimises the
//! summed frame-to-frame change of the joint angles (the mean absolute difference of Eq. 9)
//! plus `switch_deg` for each change of label, by dynamic programming over the two labels
//! (Viterbi). Mirroring is an isometry of that distance, so the labelling with every label
//! inverted is as good; the one that keeps more frames as tracked is returned. A tracked
//! sequence without jumps moves a few degrees per frame and its mirror is about 10° away,
//! so it is left alone; across a flip the twin of the new frame is the one that continues
//! the motion, and the rest of the sequence is relabelled from there. `switch_deg` keeps the
//! labels from changing where the legs cross (there a pose is close to its own mirror and
//! the two labels cost about the same).
//!
//! Relabelled frames keep their subspace coordinates (the tracker's state, which
//! reconstructs the twin of the output joints) and are marked [`FrameResult::mirrored`], so
//! the CSV output can say so; run it after [`super::smooth_track`], which works on the
//! coordinates.

use super::FrameResult;
use crate::estimate::{Estimate, Twins};
use crate::kinematics::joint_error_deg;

/// The default cost of a change of label, in degrees of mean joint-angle change (see the
/// module documentation).
pub const DEFAULT_SWITCH_DEG: f64 = 2.0;

/// The labelling of [`consistent_sides`] without applying it: `true` for the frames to output
/// as their depth twin. Labels are counted against each frame's current output, so frames
/// already [`FrameResult::mirrored`] are compared as they stand.
pub fn side_labels(twins: &Twins, frames: &[FrameResult], switch_deg: f64) -> Vec<bool> {
    labels_and_twins(twins, frames, switch_deg).0
}

/// [`side_labels`], and every frame's mirrored joints (empty with fewer than two frames),
/// which [`consistent_sides`] then writes without mirroring again.
fn labels_and_twins(
    twins: &Twins,
    frames: &[FrameResult],
    switch_deg: f64,
) -> (Vec<bool>, Vec<Vec<f64>>) {
    let n = frames.len();
    if n < 2 {
        return (vec![false; n], Vec::new());
    }
    let switch = if switch_deg.is_finite() {
        switch_deg.max(0.0)
    } else {
        f64::INFINITY
    };
    let tracked: Vec<&[f64]> = frames
        .iter()
        .map(|f| f.estimate.joints.as_slice())
        .collect();
    let twin: Vec<Vec<f64>> = tracked
        .iter()
        .map(|j| {
            let mut m = vec![0.0; j.len()];
            twins.mirror_joints(j, &mut m);
            m
        })
        .collect();
    let version = |t: usize, s: usize| -> &[f64] {
        if s == 0 {
            tracked[t]
        } else {
            twin[t].as_slice()
        }
    };
    // cost[s]: the best summed change of frames 0..=t ending in label s; back[t][s]: the
    // label of frame t − 1 on that path.
    let mut cost = [0.0, 0.0];
    let mut back = vec![[0usize; 2]; n];
    for (t, from) in back.iter_mut().enumerate().skip(1) {
        let mut next = [f64::INFINITY; 2];
        for (s, slot) in next.iter_mut().enumerate() {
            for (p, &before) in cost.iter().enumerate() {
                let c = before
                    + joint_error_deg(version(t - 1, p), version(t, s))
                    + if p == s { 0.0 } else { switch };
                if c < *slot {
                    *slot = c;
                    from[s] = p;
                }
            }
        }
        cost = next;
    }
    let mut s = usize::from(cost[1] < cost[0]);
    let mut labels = vec![false; n];
    for t in (0..n).rev() {
        labels[t] = s == 1;
        s = back[t][s];
    }
    // The inverted labelling is as good: keep more frames as they are.
    if 2 * labels.iter().filter(|&&m| m).count() > n {
        labels.iter_mut().for_each(|m| *m = !*m);
    }
    (labels, twin)
}

/// Turns `e` into its depth twin, given its mirrored `joints`: the global rotation and the
/// heading turned, the coordinates kept.
fn turn(twins: &Twins, e: &mut Estimate, joints: Vec<f64>) {
    e.joints = joints;
    e.global = twins.twin_global(e.global);
    e.heading = twins.twin_heading(e.heading);
}

/// Relabels `frames` in place so that the whole sequence takes one left–right reading (see
/// the module documentation); returns how many frames changed. `twins` must be of the
/// skeleton the frames were tracked with.
pub fn consistent_sides(twins: &Twins, frames: &mut [FrameResult], switch_deg: f64) -> usize {
    let (labels, twin) = labels_and_twins(twins, frames, switch_deg);
    let mut changed = 0;
    for ((f, &m), joints) in frames.iter_mut().zip(&labels).zip(twin) {
        if m {
            turn(twins, &mut f.estimate, joints);
            f.mirrored = !f.mirrored;
            changed += 1;
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::pose::root_of_heading;
    use crate::subspace::MotionSubspace;

    /// Every 4th training frame of 07_01 (30 Hz) as a track seen from the side, reconstructed
    /// from its subspace coordinates; from `flip_at` on, each frame is its depth twin, as
    /// after the tracker's flip test took the twin there.
    fn track(sub: &MotionSubspace, twins: &Twins, n: usize, flip_at: usize) -> Vec<FrameResult> {
        (0..n)
            .map(|k| {
                let coords = sub.coords[4 * k].clone();
                let heading = [-90.0 + 5.0 * (k as f64 * 0.3).sin(), 2.0, -1.0];
                let mut e = Estimate {
                    global: root_of_heading(heading),
                    heading,
                    joints: sub.reconstruct(&coords),
                    coords,
                    cost: 1.0,
                    evaluations: 1,
                };
                if k >= flip_at {
                    let mut m = vec![0.0; e.joints.len()];
                    twins.mirror_joints(&e.joints, &mut m);
                    turn(twins, &mut e, m);
                }
                FrameResult {
                    estimate: e,
                    millis: 0.0,
                    reinit: k == 0,
                    flipped: k == flip_at,
                    mirrored: false,
                    observed: true,
                }
            })
            .collect()
    }

    #[test]
    fn a_flip_partway_is_undone_and_the_sequence_takes_one_reading() {
        let sub = crate::test_support::walking_model();
        let twins = Twins::new(&sub.skeleton).unwrap();
        let clean = track(&sub, &twins, 60, usize::MAX);
        let mut frames = track(&sub, &twins, 60, 40);
        // Before: one frame-to-frame jump as large as the mirror's distance.
        let jump = |f: &[FrameResult], k: usize| {
            joint_error_deg(&f[k - 1].estimate.joints, &f[k].estimate.joints)
        };
        assert!(
            jump(&frames, 40) > 4.0 * jump(&frames, 39),
            "the fixture flips"
        );
        let changed = consistent_sides(&twins, &mut frames, DEFAULT_SWITCH_DEG);
        // The shorter stretch is relabelled, back to the frames as they were.
        assert_eq!(changed, 20);
        for (k, (f, c)) in frames.iter().zip(&clean).enumerate() {
            assert_eq!(f.mirrored, k >= 40, "frame {k}");
            assert_eq!(f.estimate.joints, c.estimate.joints, "frame {k}");
            for (a, b) in f.estimate.global.iter().zip(&c.estimate.global) {
                assert!((a - b).abs() < 1e-9, "frame {k}: {a} vs {b}");
            }
            // The coordinates stay the tracker's.
            assert_eq!(f.estimate.coords, c.estimate.coords);
        }
        // Relabelling again changes nothing.
        assert_eq!(consistent_sides(&twins, &mut frames, DEFAULT_SWITCH_DEG), 0);
    }

    #[test]
    fn a_track_without_jumps_is_left_alone_and_a_flipped_start_is_undone() {
        let sub = crate::test_support::walking_model();
        let twins = Twins::new(&sub.skeleton).unwrap();
        let mut frames = track(&sub, &twins, 60, usize::MAX);
        assert!(
            side_labels(&twins, &frames, DEFAULT_SWITCH_DEG)
                .iter()
                .all(|m| !m)
        );
        assert_eq!(consistent_sides(&twins, &mut frames, 0.0), 0);
        // A flip after 10 frames: the first 10 are the shorter stretch and get relabelled.
        let frames = track(&sub, &twins, 60, 10);
        let labels = side_labels(&twins, &frames, DEFAULT_SWITCH_DEG);
        assert_eq!(labels, (0..60).map(|k| k < 10).collect::<Vec<_>>());
        // A switch cost above the flip's jump keeps every frame as tracked.
        let labels = side_labels(&twins, &frames, f64::INFINITY);
        assert!(labels.iter().all(|m| !m));
    }
}
