//! Test sequences made from real mocap (no inverse crime): silhouettes of a motion rendered by
//! the independent test renderer ([`crate::render::SilhouetteRenderer`], ellipsoids under
//! perspective, noise levels 0–3), together with the ground truth as the fitness sees it
//! (root rotation in the camera frame, translation zero), for the experiments.
//!
//! Frame `k`'s noise uses its own RNG seeded by [`frame_seed`] from the sequence seed, so a
//! frame's image does not depend on which other frames were rendered.

use crate::kinematics::Kinematics;
use crate::mocap::{Motion, Pose, Skeleton};
use crate::render::silhouette::{Camera, ViewParams, add_noise, sequence_camera, staged_pose};
use crate::render::{RenderError, SilhouetteRenderer, Volumes};
use image::GrayImage;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// A seed for frame `i` derived from a sequence seed.
pub fn frame_seed(seed: u64, i: usize) -> u64 {
    seed ^ (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// A rendered test sequence.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// The silhouettes.
    pub masks: Vec<GrayImage>,
    /// The rendered poses (world frame, as in the AMC file).
    pub truth: Vec<Pose>,
    /// The same poses in the camera frame, comparable with estimates.
    pub truth_camera: Vec<Pose>,
    /// The camera.
    pub camera: Camera,
    /// Frame rate of the sequence (Hz).
    pub frame_rate: f64,
    /// 0-based source frames.
    pub source_frames: Vec<usize>,
}

/// What to render.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceParams {
    /// Source frames (0-based, half-open) before `every`.
    pub frames: Option<std::ops::Range<usize>>,
    /// Every n-th frame (4 turns 120 Hz into 30 Hz).
    pub every: usize,
    /// The camera.
    pub view: ViewParams,
    /// Noise level 0–3.
    pub noise: u8,
    /// Noise seed.
    pub seed: u64,
    /// The test body's proportions (default [`Volumes::default`]).
    pub body: Volumes,
}

impl Default for SequenceParams {
    fn default() -> Self {
        Self {
            frames: None,
            every: 4,
            view: ViewParams::default(),
            noise: 1,
            seed: 1,
            body: Volumes::default(),
        }
    }
}

/// Renders `motion` (see the module documentation).
pub fn render_sequence(
    skeleton: &Skeleton,
    motion: &Motion,
    params: &SequenceParams,
) -> Result<Sequence, RenderError> {
    if params.every == 0 {
        return Err(RenderError::InvalidParameter(
            "every must be at least 1".into(),
        ));
    }
    let range = params.frames.clone().unwrap_or(0..motion.len());
    if range.end > motion.len() || range.is_empty() {
        return Err(RenderError::InvalidParameter(format!(
            "frames {}..{} outside the motion's {} frames",
            range.start + 1,
            range.end,
            motion.len()
        )));
    }
    let source_frames: Vec<usize> = range.step_by(params.every).collect();
    let truth: Vec<Pose> = source_frames
        .iter()
        .map(|&i| motion.frames[i].clone())
        .collect();
    let (camera, _) = sequence_camera(skeleton, &truth, &params.view)?;
    let renderer = SilhouetteRenderer::with_volumes(skeleton, params.body);
    let fk = Kinematics::new(skeleton);
    let mut masks = Vec::with_capacity(truth.len());
    let mut truth_camera = Vec::with_capacity(truth.len());
    for (k, pose) in truth.iter().enumerate() {
        let staged = staged_pose(pose, params.view.follow);
        let mask = renderer.render(&staged, &camera)?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(frame_seed(params.seed, k));
        masks.push(add_noise(&mask, params.noise, &mut rng));
        truth_camera.push(camera.pose_in_view(&staged, &fk));
    }
    Ok(Sequence {
        masks,
        truth,
        truth_camera,
        camera,
        frame_rate: motion.frame_rate / params.every as f64,
        source_frames,
    })
}
