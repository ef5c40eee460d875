//! Per-sequence posture adaptation (beyond the paper): track a person the subspace has never
//! seen by estimating a constant joint-space offset `δ` jointly with the per-frame poses.
//!
//! **Why an offset.** Eq. (1) reconstructs every pose as `c + U_m x_s` around the *training*
//! subject's mean pose `c`. Another person walks with another posture (trunk lean, knee
//! flexion, arm carriage), and a constant difference of means is most of the cross-subject
//! error: for subject 35's walks against a subspace of 07_01, the floor of Eq. (1) is
//! 8.8–9.0°, and 2.2–2.3° once `c` is replaced by 35's own mean. The adapted model is
//! `x = c + δ + U_m x_s` ([`MotionSubspace::with_offset`]): the subspace, its training
//! coordinates (key poses, training-pose scan, motion prediction) and the tracker are
//! unchanged; every pose they produce moves by `δ`.
//!
//! **Which DOFs.** `δ` is restricted to the DOFs a silhouette can inform ([`AdaptDofs`]).
//! The default, [`AdaptDofs::Visible`], leaves out the wrists, hands, fingers and thumbs:
//! the body outline of a hand is a few pixels long, so their angles cannot move the cost, and
//! an offset there would follow noise. Those DOFs carry a large part of 35's offset (the hand
//! and thumb `rz` differ by 46–51° from subject 07's), so they bound what any
//! silhouette-driven adaptation can reach (measured in the README).
//!
//! **How it is estimated** (alternation, [`track_adapted`]):
//! 1. Track the adaptation window (the first `window` frames, or all) with `δ` = 0.
//! 2. Fit `δ` to `frames` frames spread evenly over the window with their tracked global
//!    rotations and subspace poses held fixed: minimise the mean Eq. (3) cost of those
//!    frames plus a Gaussian prior `weight · Σ_k (δ_k / prior_deg)²`, by CMA-ES over a box of
//!    `±range_deg` around the current `δ` ([`fit_offset`]). The offset is constant over the
//!    sequence, so per-frame tracking errors average out while a consistent posture
//!    difference accumulates.
//! 3. Re-track the window with the adapted model, warm-started from the last pass's first
//!    frame (the coordinates keep their meaning, so no HAGA initialisation is repeated);
//!    repeat 2–3 `passes` times; the last pass tracks the whole sequence. Each tracking
//!    pass here is a single forward one ([`TrackParams::passes`] is not used): the
//!    alternation is already a multi-pass scheme.
//!
//! All evaluations and time of earlier passes are added to the frames they were spent on, and
//! each fit's to the window's last frame, so frames per second and evaluations per frame stay
//! honest. Every random number comes from the caller's generator.

use super::{FrameResult, TrackParams, Tracker, track_passes};
use crate::estimate::EstimateError;
use crate::fitness::{Fitness, FitnessBuffers, FitnessParams};
use crate::optim::{CmaEs, CmaEsParams, CostFunction, NoObserver, OptimError, Optimizer, Problem};
use crate::shape::Observation;
use crate::subspace::MotionSubspace;
use rand::Rng;
use rayon::prelude::*;

/// The joint DOFs an offset may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdaptDofs {
    /// Every DOF except those of the wrists, hands, fingers and thumbs (default).
    #[default]
    Visible,
    /// Only the `rx` DOFs of the visible bones (flexion in a side view).
    Flexion,
    /// Every joint DOF.
    All,
}

impl AdaptDofs {
    /// Indices into the joint vector of the DOFs named `names` (`lfemur.rx`, …).
    pub fn select(self, names: &[String]) -> Vec<usize> {
        const HIDDEN: [&str; 4] = ["wrist", "hand", "fingers", "thumb"];
        names
            .iter()
            .enumerate()
            .filter(|(_, n)| {
                let bone = n.split('.').next().unwrap_or(n);
                let stem = bone
                    .strip_prefix('l')
                    .or_else(|| bone.strip_prefix('r'))
                    .unwrap_or(bone);
                let visible = !HIDDEN.contains(&stem);
                match self {
                    Self::All => true,
                    Self::Visible => visible,
                    Self::Flexion => visible && n.ends_with(".rx"),
                }
            })
            .map(|(k, _)| k)
            .collect()
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Visible => "visible",
            Self::Flexion => "flexion",
            Self::All => "all",
        }
    }
}

impl std::str::FromStr for AdaptDofs {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        [Self::Visible, Self::Flexion, Self::All]
            .into_iter()
            .find(|d| d.name() == s)
            .ok_or_else(|| format!("unknown DOF set {s:?} (visible, flexion, all)"))
    }
}

/// Parameters of the adaptation (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptParams {
    /// Offset updates, each followed by a re-tracking pass.
    pub passes: usize,
    /// Frames of the adaptation passes, from the start (`None`: the whole sequence).
    pub window: Option<usize>,
    /// Frames the offset is fitted on, spread evenly over the window.
    pub frames: usize,
    /// Offset evaluations per update (each scores `frames` frames).
    pub budget: usize,
    /// Half-width in degrees of the box searched around the current offset.
    pub range_deg: f64,
    /// Initial CMA-ES step per DOF in degrees.
    pub step_deg: f64,
    /// Standard deviation in degrees of the offset's Gaussian prior.
    pub prior_deg: f64,
    /// Weight of the prior against the mean Eq. (3) cost.
    pub prior_weight: f64,
    /// The DOFs the offset may move.
    pub dofs: AdaptDofs,
    /// Fit by CMA-ES instead of the coordinate search.
    pub cmaes: bool,
}

impl Default for AdaptParams {
    fn default() -> Self {
        Self {
            passes: 1,
            window: Some(30),
            frames: 12,
            budget: 400,
            range_deg: 25.0,
            step_deg: 2.0,
            prior_deg: 10.0,
            prior_weight: 0.01,
            dofs: AdaptDofs::Visible,
            cmaes: false,
        }
    }
}

impl AdaptParams {
    /// Checks the parameters.
    pub fn check(&self) -> Result<(), OptimError> {
        let bad = |m: &str| Err(OptimError::InvalidParameter(m.to_string()));
        if self.frames == 0 || self.budget == 0 || self.window == Some(0) {
            return bad("adaptation needs ≥ 1 fitting frame, budget and window frame");
        }
        let ok = [
            self.range_deg.is_finite() && self.step_deg > 0.0 && self.step_deg <= self.range_deg,
            self.prior_deg > 0.0 && self.prior_deg.is_finite(),
            self.prior_weight >= 0.0 && self.prior_weight.is_finite(),
        ];
        if ok.contains(&false) {
            return bad(
                "the offset's range, step and prior must be positive and finite (step ≤ range)",
            );
        }
        Ok(())
    }

    /// Frames tracked in all for a sequence of `n` frames (the progress total).
    pub fn work_frames(&self, n: usize) -> usize {
        self.passes * self.window.map_or(n, |w| w.min(n)) + n
    }
}

/// One offset update.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptStep {
    /// Mean Eq. (3) cost of the fitting frames before the update.
    pub cost_before: f64,
    /// The same after it (the prior not included).
    pub cost_after: f64,
    /// Root-mean-square of the offset over the adapted DOFs, degrees.
    pub offset_rms_deg: f64,
    /// Root-mean-square change of the offset in this update, degrees.
    pub change_rms_deg: f64,
    /// Fitness evaluations of the update.
    pub evaluations: usize,
}

/// The adapted offset and how it converged.
#[derive(Debug, Clone, PartialEq)]
pub struct Adaptation {
    /// Indices of the adapted DOFs.
    pub dofs: Vec<usize>,
    /// The offset over all joint DOFs (zero outside `dofs`).
    pub offset: Vec<f64>,
    /// One entry per update.
    pub steps: Vec<AdaptStep>,
}

/// A sequence tracked with adaptation.
#[derive(Debug, Clone)]
pub struct AdaptedTrack {
    /// The last pass's per-frame results (earlier passes' work included).
    pub frames: Vec<FrameResult>,
    /// The offset.
    pub adaptation: Adaptation,
    /// The adapted model (`c + δ`); the results' coordinates refer to it.
    pub subspace: MotionSubspace,
    /// Whether the first pass went on from the first estimate turned by 180°
    /// ([`TrackParams::turned_start`]).
    pub turned: bool,
    /// Whether it went on from the first estimate's depth twin ([`TrackParams::twin_start`]).
    pub twin: bool,
}

/// A frame the offset is fitted to: its observation and its tracked global rotation and
/// joints with the current offset taken out, held fixed during the fit.
#[derive(Debug, Clone)]
pub struct OffsetFrame<'a> {
    /// The observation.
    pub observation: &'a Observation,
    /// Global rotation (root angles, fitness camera frame).
    pub global: [f64; 3],
    /// All joint DOFs without the offset.
    pub joints: Vec<f64>,
}

/// The mean cost of fixed frames as a function of the offset over the unit cube.
struct OffsetCost<'f, 'a> {
    fitness: &'f [Fitness<'a>],
    frames: &'f [OffsetFrame<'a>],
    dofs: &'f [usize],
    centre: &'f [f64],
    params: &'f AdaptParams,
    pool: Vec<(FitnessBuffers, Vec<f64>)>,
}

impl OffsetCost<'_, '_> {
    fn offset(&self, genes: &[f64]) -> Vec<f64> {
        genes
            .iter()
            .zip(self.centre)
            .map(|(g, c)| c + self.params.range_deg * (2.0 * g - 1.0))
            .collect()
    }

    /// Mean cost of the frames at `offset` (values over `dofs`).
    fn mean_cost(&mut self, offset: &[f64]) -> f64 {
        let workers = rayon::current_num_threads().max(1);
        if self.pool.len() < workers {
            self.pool.resize_with(workers, Default::default);
        }
        let chunk = self.frames.len().div_ceil(workers).max(1);
        let mut costs = vec![f64::INFINITY; self.frames.len()];
        let dofs = self.dofs;
        costs
            .par_chunks_mut(chunk)
            .zip(self.frames.par_chunks(chunk))
            .zip(self.fitness.par_chunks(chunk))
            .zip(self.pool.par_iter_mut())
            .for_each(|(((out, frames), fitness), (buf, joints))| {
                for ((c, frame), f) in out.iter_mut().zip(frames).zip(fitness) {
                    joints.clone_from(&frame.joints);
                    for (&k, d) in dofs.iter().zip(offset) {
                        joints[k] += d;
                    }
                    *c = f
                        .cost_joints(frame.global, joints, buf)
                        .unwrap_or(f64::INFINITY);
                }
            });
        costs.iter().sum::<f64>() / costs.len().max(1) as f64
    }
}

impl OffsetCost<'_, '_> {
    /// Mean cost plus the prior at `offset`.
    fn objective(&mut self, offset: &[f64]) -> f64 {
        let p = self.params;
        let prior: f64 = offset.iter().map(|d| (d / p.prior_deg).powi(2)).sum();
        self.mean_cost(offset) + p.prior_weight * prior
    }

    /// Greedy coordinate search from `start`: each DOF in turn tries `±s`, keeping a
    /// change that lowers the objective, for `s` = 4, 2 and 1 × `step_deg`, within
    /// `±range_deg` of the start and the budget. Deterministic. Returns the offset and the
    /// evaluations used.
    fn pattern_search(&mut self, start: &[f64]) -> (Vec<f64>, usize) {
        let p = self.params;
        let mut x = start.to_vec();
        let mut best = self.objective(&x);
        let mut evals = 1;
        'scales: for scale in [4.0, 2.0, 1.0] {
            let s = scale * p.step_deg;
            for k in 0..x.len() {
                for sign in [1.0, -1.0] {
                    if evals >= p.budget {
                        break 'scales;
                    }
                    let v = x[k] + sign * s;
                    if (v - start[k]).abs() > p.range_deg {
                        continue;
                    }
                    let old = std::mem::replace(&mut x[k], v);
                    let c = self.objective(&x);
                    evals += 1;
                    if c < best {
                        best = c;
                        break;
                    }
                    x[k] = old;
                }
            }
        }
        (x, evals)
    }
}

impl CostFunction for OffsetCost<'_, '_> {
    fn dim(&self) -> usize {
        self.dofs.len()
    }

    fn cost(&mut self, genes: &[f64]) -> f64 {
        let offset = self.offset(genes);
        self.objective(&offset)
    }
}

/// One offset update (step 2 of the module documentation): fits the offset over `dofs` to
/// `frames`, starting from `current` (over `dofs`). Returns the new offset over `dofs` and
/// the step.
pub fn fit_offset<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    frames: &[OffsetFrame],
    dofs: &[usize],
    current: &[f64],
    params: &AdaptParams,
    fitness: FitnessParams,
    rng: &mut R,
) -> Result<(Vec<f64>, AdaptStep), EstimateError> {
    params.check()?;
    let fits: Vec<Fitness> = frames
        .iter()
        .map(|f| Fitness::new(subspace, f.observation, fitness))
        .collect();
    let mut f = OffsetCost {
        fitness: &fits,
        frames,
        dofs,
        centre: current,
        params,
        pool: Vec::new(),
    };
    let before = f.mean_cost(current);
    let (offset, evaluations) = if dofs.is_empty() {
        (Vec::new(), 0)
    } else if params.cmaes {
        let mut problem = Problem::new(f, params.budget);
        // The current offset is evaluated first, so the update never makes the objective worse.
        let start = vec![0.5; dofs.len()];
        problem.cost(&start);
        let mut cma = CmaEs {
            params: CmaEsParams {
                sigma: params.step_deg / (2.0 * params.range_deg),
                start: Some(start),
                ..CmaEsParams::default()
            },
        };
        cma.minimize(&mut problem, rng, &mut NoObserver)?;
        let evaluations = problem.evaluations();
        let genes = problem.best().map(|b| b.1.clone()).unwrap_or_default();
        f = problem.into_function();
        (f.offset(&genes), evaluations)
    } else {
        f.pattern_search(current)
    };
    let after = f.mean_cost(&offset);
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
        (s / n.max(1) as f64).sqrt()
    };
    let step = AdaptStep {
        cost_before: before,
        cost_after: after,
        offset_rms_deg: rms(&mut offset.iter().copied()),
        change_rms_deg: rms(&mut offset.iter().zip(current).map(|(a, b)| a - b)),
        evaluations: (evaluations + 2) * frames.len(),
    };
    Ok((offset, step))
}

/// An offset over `dofs` as a vector over all `n` joint DOFs (zero elsewhere).
fn full_offset(n: usize, dofs: &[usize], offset: &[f64]) -> Vec<f64> {
    let mut full = vec![0.0; n];
    for (&k, d) in dofs.iter().zip(offset) {
        full[k] = *d;
    }
    full
}

/// `count` indices spread evenly over `0..n`.
fn spread(n: usize, count: usize) -> Vec<usize> {
    let k = count.min(n).max(1);
    (0..k).map(|j| ((2 * j + 1) * n) / (2 * k)).collect()
}

/// Tracks a sequence with posture adaptation (see the module documentation). `progress` is
/// called once per frame tracked, [`AdaptParams::work_frames`] times in all.
pub fn track_adapted<R: Rng + Send + ?Sized>(
    subspace: &MotionSubspace,
    track: &TrackParams,
    adapt: &AdaptParams,
    observations: &[Observation],
    rng: &mut R,
    progress: impl Fn(usize) + Sync,
) -> Result<AdaptedTrack, EstimateError> {
    adapt.check()?;
    let dofs = adapt.dofs.select(&subspace.dof_names);
    let n = observations.len();
    let window = adapt.window.map_or(n, |w| w.min(n));
    let done = std::sync::atomic::AtomicUsize::new(0);
    let tick = |_: usize| progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
    let mut offset = vec![0.0; dofs.len()];
    let mut steps = Vec::new();
    let mut model = subspace.clone();
    let last = if adapt.passes == 0 { n } else { window };
    // Single passes and one track, no twin check: the alternation re-tracks the sequence
    // itself.
    let single = TrackParams {
        passes: 1,
        tracks: 1,
        twin_pass: false,
        ..track.clone()
    };
    let first = track_passes(&model, &single, &observations[..last], rng, tick)?;
    let (turned, twin) = (first.turned, first.twin);
    let mut frames = first.frames;
    for pass in 0..adapt.passes {
        let start = std::time::Instant::now();
        let picked = spread(frames.len(), adapt.frames);
        let fit_frames: Vec<OffsetFrame> = picked
            .iter()
            .map(|&i| {
                let e = &frames[i].estimate;
                let mut joints = e.joints.clone();
                for (&k, d) in dofs.iter().zip(&offset) {
                    joints[k] -= d;
                }
                OffsetFrame {
                    observation: &observations[i],
                    global: e.global,
                    joints,
                }
            })
            .collect();
        let (next, step) = fit_offset(
            subspace,
            &fit_frames,
            &dofs,
            &offset,
            adapt,
            track.init.fitness,
            rng,
        )?;
        offset = next;
        model = subspace.with_offset(&full_offset(subspace.dofs(), &dofs, &offset));
        let fit_evals = step.evaluations;
        steps.push(step);
        let fit_ms = start.elapsed().as_secs_f64() * 1e3;
        // Re-track, warm-started from the last pass's first frame.
        let span = if pass + 1 == adapt.passes { n } else { window };
        let mut tracker = Tracker::new(&model, track.clone())?;
        let first = &frames[0].estimate;
        tracker.set_state(first.heading, &first.coords);
        let mut next = Vec::with_capacity(span);
        for (i, o) in observations[..span].iter().enumerate() {
            next.push(tracker.step(o, rng)?);
            tick(i);
        }
        for (i, old) in frames.iter().enumerate() {
            next[i].estimate.evaluations += old.estimate.evaluations;
            next[i].millis += old.millis;
            next[i].reinit |= old.reinit && i == 0;
        }
        if let Some(f) = next.get_mut(frames.len().saturating_sub(1)) {
            f.estimate.evaluations += fit_evals;
            f.millis += fit_ms;
        }
        frames = next;
    }
    let full = full_offset(subspace.dofs(), &dofs, &offset);
    Ok(AdaptedTrack {
        frames,
        adaptation: Adaptation {
            dofs,
            offset: full,
            steps,
        },
        subspace: model,
        turned,
        twin,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mocap::{Motion, Skeleton};
    use crate::shape::ObserveParams;
    use crate::synthetic::{SequenceParams, render_sequence};
    use rand::SeedableRng;

    fn walking() -> (Skeleton, Motion, MotionSubspace) {
        crate::test_support::walking_07_01(&mut rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1))
    }

    fn observe(masks: &[image::GrayImage]) -> Vec<Observation> {
        masks
            .iter()
            .map(|k| Observation::from_mask(k, &ObserveParams::default()).unwrap())
            .collect()
    }

    #[test]
    fn an_offset_moves_every_reconstructed_pose_by_itself() {
        let (_, _, sub) = walking();
        let delta: Vec<f64> = (0..sub.dofs()).map(|k| k as f64 * 0.1 - 2.0).collect();
        let adapted = sub.with_offset(&delta);
        let xs = &sub.coords[40];
        for ((a, b), d) in adapted
            .reconstruct(xs)
            .iter()
            .zip(sub.reconstruct(xs))
            .zip(&delta)
        {
            assert!((a - b - d).abs() < 1e-12);
        }
        assert_eq!(adapted.project(&adapted.reconstruct(xs)).len(), xs.len());
    }

    #[test]
    fn the_fit_recovers_a_known_trunk_and_knee_offset() {
        // Silhouettes of subspace poses with a known posture offset added, rendered by the
        // independent renderer; the fit sees the offset-free poses and must move towards
        // the offset.
        let (s, _, sub) = walking();
        let names = ["lowerback.rx", "ltibia.rx", "rtibia.rx"];
        let dofs: Vec<usize> = names
            .iter()
            .map(|n| sub.dof_names.iter().position(|d| d == n).unwrap())
            .collect();
        let truth = [12.0, 15.0, 15.0];
        let base: Vec<Vec<f64>> = (0..8)
            .map(|i| sub.reconstruct(&sub.coords[i * 37]))
            .collect();
        let frames = base
            .iter()
            .map(|b| {
                let mut p = crate::mocap::Pose::zero(&s);
                p.joints = b.clone();
                for (&k, t) in dofs.iter().zip(&truth) {
                    p.joints[k] += t;
                }
                p
            })
            .collect();
        let motion = Motion {
            frames,
            frame_rate: 30.0,
        };
        let seq = render_sequence(
            &s,
            &motion,
            &SequenceParams {
                every: 1,
                ..Default::default()
            },
        )
        .unwrap();
        let obs = observe(&seq.masks);
        let fit_frames: Vec<OffsetFrame> = seq
            .truth_camera
            .iter()
            .zip(&base)
            .zip(&obs)
            .map(|((t, b), o)| OffsetFrame {
                observation: o,
                global: t.root_rotation,
                joints: b.clone(),
            })
            .collect();
        let params = AdaptParams {
            prior_weight: 0.0,
            ..AdaptParams::default()
        };
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (fit, step) = fit_offset(
            &sub,
            &fit_frames,
            &dofs,
            &[0.0; 3],
            &params,
            FitnessParams::default(),
            &mut rng,
        )
        .unwrap();
        assert!(step.cost_after < step.cost_before, "{step:?}");
        let err = |f: &[f64]| {
            f.iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        assert!(
            err(&fit) < 0.5 * err(&[0.0; 3]),
            "fitted {fit:?}, true {truth:?}"
        );
    }

    #[test]
    fn adapted_tracking_returns_every_frame_counts_all_work_and_repeats() {
        let (_, _, sub) = walking();
        let d = crate::data::locate_data(None).unwrap();
        let s35 = Skeleton::from_asf_file(d.join("cmu/35.asf")).unwrap();
        let m35 = Motion::from_amc_file(d.join("cmu/35_01.amc"), &s35).unwrap();
        let seq = render_sequence(
            &s35,
            &m35,
            &SequenceParams {
                frames: Some(0..40),
                ..Default::default()
            },
        )
        .unwrap();
        let obs = observe(&seq.masks);
        let mut tp = TrackParams::default();
        tp.init.budget = 300;
        tp.init.restarts = 1;
        let ap = AdaptParams {
            window: Some(6),
            frames: 3,
            budget: 40,
            ..AdaptParams::default()
        };
        let run = || {
            let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
            let calls = std::sync::atomic::AtomicUsize::new(0);
            let r = track_adapted(&sub, &tp, &ap, &obs, &mut rng, |_| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            })
            .unwrap();
            (r, calls.into_inner())
        };
        let (a, calls) = run();
        assert_eq!(a.frames.len(), 10);
        assert_eq!(calls, ap.work_frames(10));
        assert_eq!(calls, 16);
        let step = &a.adaptation.steps[0];
        let prior: f64 = a
            .adaptation
            .offset
            .iter()
            .map(|d| (d / ap.prior_deg).powi(2))
            .sum();
        assert!(step.cost_after + ap.prior_weight * prior <= step.cost_before + 1e-12);
        for (k, d) in a.adaptation.offset.iter().enumerate() {
            assert!(d.abs() <= ap.range_deg + 1e-9);
            if !a.adaptation.dofs.contains(&k) {
                assert_eq!(*d, 0.0);
            }
        }
        // The first frame carries the first pass's HAGA initialisation too.
        assert!(a.frames[0].estimate.evaluations > 300);
        assert!(a.frames[0].reinit);
        let (b, _) = run();
        assert_eq!(a.adaptation, b.adaptation);
        let estimates = |r: &AdaptedTrack| {
            r.frames
                .iter()
                .map(|f| f.estimate.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(estimates(&a), estimates(&b));
    }

    #[test]
    fn dof_sets_leave_out_the_hands() {
        let names: Vec<String> = [
            "lfemur.rx",
            "lfemur.ry",
            "rhand.rz",
            "lwrist.ry",
            "rthumb.rx",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        assert_eq!(AdaptDofs::Visible.select(&names), vec![0, 1]);
        assert_eq!(AdaptDofs::Flexion.select(&names), vec![0]);
        assert_eq!(AdaptDofs::All.select(&names).len(), 5);
        assert_eq!("flexion".parse::<AdaptDofs>(), Ok(AdaptDofs::Flexion));
        assert!("hands".parse::<AdaptDofs>().is_err());
    }

    #[test]
    fn spread_picks_distinct_frames_across_the_window() {
        assert_eq!(spread(12, 4), vec![1, 4, 7, 10]);
        assert_eq!(spread(3, 12), vec![0, 1, 2]);
        assert_eq!(spread(1, 1), vec![0]);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        assert!(AdaptParams::default().check().is_ok());
        let p = AdaptParams {
            frames: 0,
            ..AdaptParams::default()
        };
        assert!(p.check().is_err());
        let p = AdaptParams {
            prior_deg: 0.0,
            ..AdaptParams::default()
        };
        assert!(p.check().is_err());
        let p = AdaptParams {
            step_deg: 30.0,
            ..AdaptParams::default()
        };
        assert!(p.check().is_err());
    }
}
