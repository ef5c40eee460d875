//! The landscape check of issue 5: does the fitness rank the right training pose first?
//!
//! For silhouettes of a training motion rendered by the independent renderer, every training
//! pose (with the true global rotation) is scored; the frame with the lowest cost should be
//! the true frame, or its left–right twin (the training frame closest to the true pose's
//! mirror: a side view cannot tell the legs apart), within a tolerance.

use crate::fitness::{Fitness, FitnessBuffers, FitnessParams};
use crate::kinematics::Kinematics;
use crate::mocap::{Mirror, Motion, Skeleton};
use crate::render::SilhouetteRenderer;
use crate::render::silhouette::{ViewParams, add_noise, sequence_camera, staged_pose};
use crate::shape::{Observation, ObserveParams};
use crate::subspace::MotionSubspace;
use rand::SeedableRng;

/// The outcome for one noise level.
///
/// Walking repeats: 07_01 holds more than two gait cycles, so the same phase occurs about
/// 130 frames apart and the best match may be the true phase in *another* cycle. Besides the
/// index criteria (within `tolerance` frames of the true frame, or of its twin) the report
/// therefore gives cycle-aware criteria: the repetitions of frame f are the frames at least
/// as close to it (mean absolute joint-angle difference) as its own neighbours within
/// `tolerance` frames; the pick passes if it lies within `tolerance` frames of a repetition
/// (of the truth, or — twin-tolerant — of the twin, repetitions of the twin measured against
/// the truth's mirror).
#[derive(Debug, Clone, PartialEq)]
pub struct LandscapeReport {
    /// Frames tested.
    pub frames: usize,
    /// Fraction whose best training pose is within `tolerance` frames of the truth.
    pub strict: f64,
    /// Fraction within `tolerance` frames of the truth or of its left–right twin.
    pub twin_tolerant: f64,
    /// Fraction within `tolerance` frames of a repetition of the true frame.
    pub strict_pose: f64,
    /// Fraction within `tolerance` frames of a repetition of the true frame or of its twin.
    pub twin_tolerant_pose: f64,
    /// Mean absolute joint-angle difference (degrees) between the best pose and the truth,
    /// averaged over the tested frames.
    pub mean_pick_deg: f64,
    /// The largest such difference.
    pub worst_pick_deg: f64,
    /// Per tested frame: (true frame, best frame, twin frame), 0-based.
    pub picks: Vec<(usize, usize, usize)>,
}

/// Settings of the check.
#[derive(Debug, Clone, PartialEq)]
pub struct LandscapeParams {
    /// The camera (default: side view).
    pub view: ViewParams,
    /// Noise level 0–3 of the rendered silhouettes.
    pub noise: u8,
    /// Seed of the noise.
    pub seed: u64,
    /// Test every `every`-th frame.
    pub every: usize,
    /// Frames a pick may be off by.
    pub tolerance: usize,
    /// The fitness (default: the paper's Eq. 3).
    pub fitness: FitnessParams,
}

impl Default for LandscapeParams {
    /// Side view, noise 0, seed 1, every 8th frame, 4 frames' tolerance, the paper's cost.
    fn default() -> Self {
        Self {
            view: ViewParams::default(),
            noise: 0,
            seed: 1,
            every: 8,
            tolerance: 4,
            fitness: FitnessParams::default(),
        }
    }
}

/// Runs the check on `motion` (the subspace's training motion).
pub fn landscape(
    skeleton: &Skeleton,
    motion: &Motion,
    subspace: &MotionSubspace,
    params: &LandscapeParams,
) -> crate::Result<LandscapeReport> {
    let LandscapeParams {
        view,
        noise,
        seed,
        every,
        tolerance,
        fitness,
    } = params.clone();
    let view = &view;
    let fk = Kinematics::new(skeleton);
    let mirror = Mirror::new(skeleton)?;
    let renderer = SilhouetteRenderer::new(skeleton);
    let (cam, _) = sequence_camera(skeleton, &motion.frames, view)?;
    let mut picks = Vec::new();
    let (mut strict, mut twin_ok, mut strict_pose, mut twin_pose) = (0usize, 0, 0, 0);
    let (mut sum_pick, mut worst_pick) = (0.0f64, 0.0f64);
    let mut buf = FitnessBuffers::default();
    let mut mirrored = vec![0.0; skeleton.joint_dof_count()];
    for f in (0..motion.len()).step_by(every.max(1)) {
        let pose = staged_pose(&motion.frames[f], view.follow);
        let mask = renderer.render(&pose, &cam)?;
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed ^ f as u64);
        let mask = add_noise(&mask, noise, &mut rng);
        // The observation described as the fitness describes its outlines.
        let observe = ObserveParams {
            points: fitness.outline.points,
            context: fitness.context,
            ..ObserveParams::default()
        };
        let obs = Observation::from_mask(&mask, &observe)?;
        let fit = Fitness::new(subspace, &obs, fitness);
        let global = cam.pose_in_view(&pose, &fk).root_rotation;
        let mut best = (f64::INFINITY, 0);
        for (u, cand) in motion.frames.iter().enumerate() {
            let c = fit.cost_joints(global, &cand.joints, &mut buf)?;
            if c < best.0 {
                best = (c, u);
            }
        }
        mirror.mirror_joints_into(&motion.frames[f].joints, &mut mirrored);
        let twin = (0..motion.len())
            .min_by(|&a, &b| {
                let d = |u: usize| -> f64 {
                    motion.frames[u]
                        .joints
                        .iter()
                        .zip(&mirrored)
                        .map(|(x, y)| (x - y) * (x - y))
                        .sum()
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(f);
        let near = |a: usize, b: usize| a.abs_diff(b) <= tolerance;
        strict += usize::from(near(best.1, f));
        twin_ok += usize::from(near(best.1, f) || near(best.1, twin));
        let dist = |a: &[f64], b: &[f64]| -> f64 {
            a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len().max(1) as f64
        };
        let spread = |c: usize, target: &[f64]| -> f64 {
            let lo = c.saturating_sub(tolerance);
            let hi = (c + tolerance).min(motion.len() - 1);
            (lo..=hi)
                .map(|k| dist(&motion.frames[k].joints, target))
                .fold(0.0, f64::max)
        };
        let truth = &motion.frames[f].joints;
        let near_repetition = |centre: usize, target: &[f64]| -> bool {
            let limit = spread(centre, target);
            (0..motion.len())
                .any(|k| near(best.1, k) && dist(&motion.frames[k].joints, target) <= limit)
        };
        let ok_pose = near_repetition(f, truth);
        let ok_twin = near_repetition(twin, &mirrored);
        let dpick = dist(&motion.frames[best.1].joints, truth)
            .min(dist(&motion.frames[best.1].joints, &mirrored));
        sum_pick += dpick;
        worst_pick = worst_pick.max(dpick);
        strict_pose += usize::from(ok_pose);
        twin_pose += usize::from(ok_pose || ok_twin);
        picks.push((f, best.1, twin));
    }
    let n = picks.len().max(1) as f64;
    Ok(LandscapeReport {
        frames: picks.len(),
        strict: strict as f64 / n,
        twin_tolerant: twin_ok as f64 / n,
        strict_pose: strict_pose as f64 / n,
        twin_tolerant_pose: twin_pose as f64 / n,
        mean_pick_deg: sum_pick / n,
        worst_pick_deg: worst_pick,
        picks,
    })
}
