//! Offline smoothing of a tracked sequence (beyond the paper).
//!
//! The tracker estimates each frame from the previous one only, so its estimates jitter
//! around the motion by the fitness's per-frame noise. Once a sequence is tracked, a
//! Gaussian smoother over time (σ in frames) removes part of that jitter: each frame's
//! heading and subspace coordinates become the Gaussian-weighted mean of its neighbours'
//! (the weights truncated at 3σ and renormalised at the ends; the yaw averaged as differences
//! wrapped to ±180°), and its joints and root angles are recomputed from them (Eq. 1). The
//! coordinates are averaged rather than the joints because Eq. (1) is linear: the result is
//! the same, and the coordinates stay consistent with the joints.
//!
//! A re-initialisation or a left–right flip starts a new segment: the smoother never
//! averages across such a jump, where a pose and its mirror would be blended. The per-frame
//! cost, evaluations and time stay the tracker's (the cost is that of the estimate before
//! smoothing). Measured gains are in the README.
//!
//! **Default width** ([`default_sigma_frames`]): a kernel that averages over more motion
//! blurs the motion itself, one over less leaves jitter, and a run moves its joints faster
//! than a walk. So the default σ is the time in which the training motion moves its joints
//! by [`SMOOTHING_MOTION_DEG`] on average: 0.050 s for walking learned from 07_01 (1.5 frames
//! at 30 Hz, the width chosen for walking in session 9), 0.035 s for running from 09_02 (1.06
//! frames). On the held-out runs this gave 3.19° against 3.25° for 1.5 frames everywhere
//! (README, Tracking).

use super::FrameResult;
use crate::estimate::Estimate;
use crate::kinematics::{joint_error_deg, wrap_deg};
use crate::subspace::MotionSubspace;

/// The mean joint-angle motion, in degrees, that the default σ spans
/// ([`default_sigma_frames`]).
pub const SMOOTHING_MOTION_DEG: f64 = 2.1;

/// The training motion's speed in the subspace: the mean absolute change of the
/// reconstructed joint angles (Eq. 1; the mean over the DOFs, as Eq. 9 measures errors) per
/// second, over consecutive frames of each training source; `None` without two consecutive
/// frames.
pub fn motion_speed_deg_per_s(subspace: &MotionSubspace) -> Option<f64> {
    let joints: Vec<Vec<f64>> = subspace
        .coords
        .iter()
        .map(|c| subspace.reconstruct(c))
        .collect();
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 1..joints.len() {
        let Some(source) = subspace.sources.get(subspace.frames[i].source) else {
            continue;
        };
        if !subspace.follows(i, i - 1, 1) {
            continue;
        }
        sum += joint_error_deg(&joints[i - 1], &joints[i]) * source.frame_rate;
        n += 1;
    }
    (n > 0 && sum > 0.0).then(|| sum / n as f64)
}

/// The default smoothing σ, in frames of a sequence at `frame_rate` Hz: the time in which
/// the training motion moves its joints by [`SMOOTHING_MOTION_DEG`] on average (see the
/// module documentation). Without a measurable training motion, 0.05 s.
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::mocap::{Motion, Skeleton};
/// use haga::subspace::{SubspaceParams, TrainingSet};
/// use rand::SeedableRng;
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let model = SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &skel, &walk)], &mut rng)?;
/// let sigma = haga::track::smooth::default_sigma_frames(&model, 30.0);
/// assert!((sigma - 1.5).abs() < 0.05);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn default_sigma_frames(subspace: &MotionSubspace, frame_rate: f64) -> f64 {
    let seconds = motion_speed_deg_per_s(subspace).map_or(0.05, |v| SMOOTHING_MOTION_DEG / v);
    seconds * frame_rate
}

/// Smooths tracked `frames` in place with a Gaussian of `sigma` frames (≤ 0 or not finite:
/// unchanged). `subspace` must be the model the frames were tracked with.
pub fn smooth_track(subspace: &MotionSubspace, frames: &mut [FrameResult], sigma: f64) {
    if !(sigma > 0.0 && sigma.is_finite()) || frames.len() < 2 {
        return;
    }
    let r = (3.0 * sigma).ceil() as usize;
    let weight = |k: usize| (-((k * k) as f64) / (2.0 * sigma * sigma)).exp();
    // Segments: a re-initialisation or a flip starts a new one.
    let mut start = 0;
    while start < frames.len() {
        let end = (start + 1..frames.len())
            .find(|&i| frames[i].reinit || frames[i].flipped)
            .unwrap_or(frames.len());
        smooth_segment(subspace, &mut frames[start..end], r, &weight);
        start = end;
    }
}

fn smooth_segment(
    subspace: &MotionSubspace,
    frames: &mut [FrameResult],
    r: usize,
    weight: &dyn Fn(usize) -> f64,
) {
    let n = frames.len();
    let states: Vec<([f64; 3], Vec<f64>)> = frames
        .iter()
        .map(|f| (f.estimate.heading, f.estimate.coords.clone()))
        .collect();
    for (t, frame) in frames.iter_mut().enumerate() {
        let (centre, _) = &states[t];
        let mut heading = [0.0; 3];
        let mut coords = vec![0.0; states[t].1.len()];
        let mut total = 0.0;
        let lo = t.saturating_sub(r);
        for (u, (h, c)) in states.iter().enumerate().take((t + r + 1).min(n)).skip(lo) {
            let w = weight(t.abs_diff(u));
            heading[0] += w * wrap_deg(h[0] - centre[0]);
            heading[1] += w * h[1];
            heading[2] += w * h[2];
            for (a, b) in coords.iter_mut().zip(c) {
                *a += w * b;
            }
            total += w;
        }
        heading[0] = wrap_deg(centre[0] + heading[0] / total);
        heading[1] /= total;
        heading[2] /= total;
        for a in &mut coords {
            *a /= total;
        }
        let e = &mut frame.estimate;
        *e = Estimate::of_state(subspace, heading, coords, e.cost, e.evaluations);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Estimate;
    use crate::optim::pose::root_of_heading;
    use rand::SeedableRng;

    fn frame(sub: &MotionSubspace, yaw: f64, coords: Vec<f64>, reinit: bool) -> FrameResult {
        FrameResult {
            estimate: Estimate {
                global: root_of_heading([yaw, 0.0, 0.0]),
                heading: [yaw, 0.0, 0.0],
                joints: sub.reconstruct(&coords),
                coords,
                cost: 1.0,
                evaluations: 1,
            },
            millis: 0.0,
            reinit,
            flipped: false,
            mirrored: false,
            observed: true,
        }
    }

    #[test]
    fn a_linear_motion_is_kept_inside_and_jitter_shrinks() {
        let sub = crate::test_support::walking_model();
        let m = sub.dim();
        // A straight line in the coordinates (kept exactly away from the ends) plus
        // alternating jitter (shrunk), the yaw crossing ±180°.
        let mut frames: Vec<FrameResult> = (0..21)
            .map(|t| {
                let jitter = if t % 2 == 0 { 1.0 } else { -1.0 };
                let coords = (0..m).map(|k| 0.1 * t as f64 + k as f64).collect();
                let mut f = frame(&sub, 179.0 + 0.2 * t as f64, coords, t == 0);
                f.estimate.coords[0] += jitter;
                f
            })
            .collect();
        smooth_track(&sub, &mut frames, 1.5);
        let f = &frames[10].estimate;
        assert!(
            (f.coords[0] - 1.0).abs() < 0.3,
            "jitter left: {}",
            f.coords[0] - 1.0
        );
        assert!((f.coords[1] - 2.0).abs() < 1e-9);
        assert!((wrap_deg(f.heading[0] - (179.0 + 2.0))).abs() < 1e-9);
        assert_eq!(f.joints, sub.reconstruct(&f.coords));
        assert_eq!(f.cost, 1.0);
    }

    #[test]
    fn the_default_width_spans_the_same_motion_for_a_walk_and_a_run() {
        let walk = crate::test_support::walking_model();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let run = crate::test_support::running_09_02(&mut rng).2;
        let (vw, vr) = (
            motion_speed_deg_per_s(&walk).unwrap(),
            motion_speed_deg_per_s(&run).unwrap(),
        );
        // A run moves its joints faster than a walk, so its kernel is narrower in time.
        assert!(vr > 1.2 * vw, "{vr} against {vw}");
        let (sw, sr) = (
            default_sigma_frames(&walk, 30.0),
            default_sigma_frames(&run, 30.0),
        );
        assert!(sr < sw);
        for (s, v) in [(sw, vw), (sr, vr)] {
            assert!((s / 30.0 * v - SMOOTHING_MOTION_DEG).abs() < 1e-9);
        }
        // The same time at any frame rate.
        assert!((default_sigma_frames(&walk, 120.0) - 4.0 * sw).abs() < 1e-9);
    }

    #[test]
    fn segments_are_not_blended_across_a_reinitialisation() {
        let sub = crate::test_support::walking_model();
        let m = sub.dim();
        let mut frames: Vec<FrameResult> = (0..10)
            .map(|t| {
                let c = if t < 5 { 0.0 } else { 5.0 };
                frame(&sub, 0.0, vec![c; m], t == 0 || t == 5)
            })
            .collect();
        smooth_track(&sub, &mut frames, 2.0);
        let near = |f: &FrameResult, c: f64| (f.estimate.coords[0] - c).abs() < 1e-12;
        assert!(frames[..5].iter().all(|f| near(f, 0.0)));
        assert!(frames[5..].iter().all(|f| near(f, 5.0)));
        let before = frames.clone();
        smooth_track(&sub, &mut frames, 0.0);
        assert_eq!(frames, before);
    }
}
