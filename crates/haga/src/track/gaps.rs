//! Frames without a silhouette (beyond the paper).
//!
//! A real segmentation loses the person now and then: they leave the picture, a light
//! flickers and the whole frame turns foreground, a door hides them. The paper's sequences
//! have no such frames. `haga track` skips a frame whose mask holds no usable silhouette and
//! tracks the others. Across a gap of up to `--max-gap` frames the evolution strategy
//! (§5.1) takes one step where the motion took several, which it follows as a fast motion;
//! after a longer gap the tracker would have to find the motion again from a stale pose, so
//! the rest is tracked as a new segment, from its own initialisation (the measurements are
//! in the README). [`fill_gaps`] then puts an estimate on every skipped frame, so that the
//! outputs keep one frame per input frame (an AMC or BVH frame, a CSV row) and stay aligned
//! with the input's timing.
//!
//! A skipped frame's estimate is a guess, not a measurement, and it is marked as such
//! ([`FrameResult::observed`] false, no cost, no evaluations). It is interpolated between the
//! observed frames on either side: the subspace coordinates linearly, the heading likewise
//! (the yaw as a difference wrapped to ±180°), the joints and root angles recomputed from
//! them (Eq. 1), as [`super::smooth`] does. The heading and coordinates are the tracker's
//! state, so this runs before the smoother and the left–right relabelling, which then treat
//! the filled frames like any other. Where the frame after the gap starts a new segment (a
//! re-initialisation or a flip, where the pose may jump to its mirror), and before the first
//! and after the last observed frame, the nearest observed frame on the gap's earlier side
//! (or its only side) is held instead, so a pose is never blended with its mirror.

use super::FrameResult;
use crate::kinematics::wrap_deg;
use crate::subspace::MotionSubspace;

/// One frame per input frame: the tracked frames where `frames` holds one, and an estimate
/// interpolated (or held) between them where it holds `None` (see the module
/// documentation). `subspace` must be the model the frames were tracked with. `None` if no
/// frame was tracked.
///
/// ```
/// # let data = haga::data::locate_data(None).unwrap();
/// use haga::estimate::Estimate;
/// use haga::mocap::{Motion, Skeleton};
/// use haga::subspace::{SubspaceParams, TrainingSet};
/// use haga::track::{FrameResult, fill_gaps};
/// use rand::SeedableRng;
/// let skel = Skeleton::from_asf_file(data.join("cmu/07.asf"))?;
/// let walk = Motion::from_amc_file(data.join("cmu/07_01.amc"), &skel)?;
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let model = SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &skel, &walk)], &mut rng)?;
/// let frame = |yaw: f64, c: f64| FrameResult {
///     estimate: Estimate {
///         global: haga::optim::pose::root_of_heading([yaw, 0.0, 0.0]),
///         heading: [yaw, 0.0, 0.0],
///         coords: vec![c; model.dim()],
///         joints: model.reconstruct(&vec![c; model.dim()]),
///         cost: 1.0,
///         evaluations: 100,
///     },
///     millis: 1.0,
///     reinit: false,
///     flipped: false,
///     mirrored: false,
///     observed: true,
/// };
/// // The middle frame had no silhouette.
/// let frames = vec![Some(frame(170.0, 0.0)), None, Some(frame(-170.0, 1.0))];
/// let filled = fill_gaps(&model, frames).unwrap();
/// assert!(!filled[1].observed);
/// assert_eq!(filled[1].estimate.evaluations, 0);
/// assert!((filled[1].estimate.heading[0].abs() - 180.0).abs() < 1e-9);
/// assert!((filled[1].estimate.coords[0] - 0.5).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn fill_gaps(
    subspace: &MotionSubspace,
    frames: Vec<Option<FrameResult>>,
) -> Option<Vec<FrameResult>> {
    let observed: Vec<usize> = (0..frames.len()).filter(|&i| frames[i].is_some()).collect();
    if observed.is_empty() {
        return None;
    }
    let mut filled = Vec::with_capacity(frames.len());
    let mut next = 0usize;
    for (i, f) in frames.iter().enumerate() {
        if let Some(f) = f {
            filled.push(f.clone());
            next += 1;
            continue;
        }
        // `observed[next]` is the first observed frame after `i`, if any.
        let after = observed.get(next).and_then(|&j| frames[j].as_ref());
        let before = next
            .checked_sub(1)
            .and_then(|p| observed.get(p))
            .and_then(|&j| frames[j].as_ref());
        let estimate = match (before, after) {
            (Some(a), Some(b)) if !(b.reinit || b.flipped) => {
                let (ia, ib) = (observed[next - 1], observed[next]);
                let t = (i - ia) as f64 / (ib - ia) as f64;
                interpolate(subspace, &a.estimate, &b.estimate, t)
            }
            (Some(a), _) => held(&a.estimate),
            (None, Some(b)) => held(&b.estimate),
            (None, None) => return None,
        };
        filled.push(FrameResult {
            estimate,
            millis: 0.0,
            reinit: false,
            flipped: false,
            mirrored: false,
            observed: false,
        });
    }
    Some(filled)
}

/// `a`'s pose without its cost and evaluations.
fn held(a: &crate::estimate::Estimate) -> crate::estimate::Estimate {
    crate::estimate::Estimate {
        cost: f64::NAN,
        evaluations: 0,
        ..a.clone()
    }
}

/// The pose a fraction `t` of the way from `a` to `b` (heading and coordinates).
fn interpolate(
    subspace: &MotionSubspace,
    a: &crate::estimate::Estimate,
    b: &crate::estimate::Estimate,
    t: f64,
) -> crate::estimate::Estimate {
    let (ha, hb) = (a.heading, b.heading);
    let heading = [
        wrap_deg(ha[0] + t * wrap_deg(hb[0] - ha[0])),
        ha[1] + t * (hb[1] - ha[1]),
        ha[2] + t * (hb[2] - ha[2]),
    ];
    let coords: Vec<f64> = a
        .coords
        .iter()
        .zip(&b.coords)
        .map(|(x, y)| x + t * (y - x))
        .collect();
    crate::estimate::Estimate::of_state(subspace, heading, coords, f64::NAN, 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::Estimate;
    use crate::optim::pose::root_of_heading;

    fn frame(sub: &MotionSubspace, yaw: f64, c: f64, reinit: bool) -> FrameResult {
        let coords = vec![c; sub.dim()];
        let heading = [yaw, 4.0, -2.0];
        FrameResult {
            estimate: Estimate {
                global: root_of_heading(heading),
                heading,
                joints: sub.reconstruct(&coords),
                coords,
                cost: 2.0,
                evaluations: 50,
            },
            millis: 3.0,
            reinit,
            flipped: false,
            mirrored: false,
            observed: true,
        }
    }

    #[test]
    fn gaps_are_interpolated_inside_and_held_at_the_ends_and_across_a_jump() {
        let sub = crate::test_support::walking_model();
        let frames = vec![
            None,
            Some(frame(&sub, 10.0, 0.0, true)),
            None,
            None,
            Some(frame(&sub, 40.0, 3.0, false)),
            None,
            Some(frame(&sub, -90.0, 9.0, true)),
            None,
        ];
        let kept: Vec<FrameResult> = frames.iter().flatten().cloned().collect();
        let filled = fill_gaps(&sub, frames).unwrap();
        assert_eq!(filled.len(), 8);
        // Observed frames are unchanged.
        for (i, k) in [(1, 0), (4, 1), (6, 2)] {
            assert_eq!(filled[i], kept[k]);
        }
        let observed: Vec<bool> = filled.iter().map(|f| f.observed).collect();
        assert_eq!(
            observed,
            [false, true, false, false, true, false, true, false]
        );
        for f in filled.iter().filter(|f| !f.observed) {
            let e = &f.estimate;
            assert!(e.cost.is_nan() && e.evaluations == 0 && f.millis == 0.0);
            assert!(!(f.reinit || f.flipped || f.mirrored));
            // The output pose is the state's (Eq. 1).
            assert_eq!(e.joints, sub.reconstruct(&e.coords));
            assert_eq!(e.global, root_of_heading(e.heading));
        }
        let e = |i: usize| &filled[i].estimate;
        // Interpolated a third and two thirds of the way.
        assert!((e(2).heading[0] - 20.0).abs() < 1e-9);
        assert!((e(3).coords[0] - 2.0).abs() < 1e-12);
        assert!((e(3).heading[1] - 4.0).abs() < 1e-12);
        // Held: before the first observed frame, across the re-initialisation at frame 6,
        // after the last.
        assert_eq!(e(0).coords, e(1).coords);
        assert_eq!(e(5).heading, e(4).heading);
        assert_eq!(e(7).coords, e(6).coords);
    }

    #[test]
    fn nothing_observed_gives_none_and_no_gap_changes_nothing() {
        let sub = crate::test_support::walking_model();
        assert!(fill_gaps(&sub, vec![None, None]).is_none());
        assert!(fill_gaps(&sub, Vec::new()).is_none());
        let frames: Vec<FrameResult> = (0..4)
            .map(|k| frame(&sub, k as f64, k as f64, k == 0))
            .collect();
        let filled = fill_gaps(&sub, frames.iter().cloned().map(Some).collect()).unwrap();
        assert_eq!(filled, frames);
    }
}
