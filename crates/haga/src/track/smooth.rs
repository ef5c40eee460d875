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

use super::FrameResult;
use crate::kinematics::wrap_deg;
use crate::optim::pose::root_of_heading;
use crate::subspace::MotionSubspace;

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
        e.heading = heading;
        e.global = root_of_heading(heading);
        e.joints = subspace.reconstruct(&coords);
        e.coords = coords;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Estimate;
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
        }
    }

    fn model() -> MotionSubspace {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        crate::test_support::walking_07_01(&mut rng).2
    }

    #[test]
    fn a_linear_motion_is_kept_inside_and_jitter_shrinks() {
        let sub = model();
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
    fn segments_are_not_blended_across_a_reinitialisation() {
        let sub = model();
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
