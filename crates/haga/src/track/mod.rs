//! Tracking through an image sequence (paper §5.1): a (μ/μ, λ) evolution strategy around the
//! previous state, its candidates evolved with AGA's operators, initialised by HAGA.
//!
//! **State** `x = [yaw, pitch, roll, x_s,1 … x_s,m]` (the global rotation as a heading in
//! degrees, fitness camera frame, see [`crate::optim::pose`]; then the subspace coordinates). **Step matrix** `C` (diagonal, §5.1 step 1): for
//! the subspace coordinates, `coord_step ×` the root-mean-square frame-to-frame change of
//! that coordinate over the training sequence, rescaled from the training frame rate to the
//! sequence's (a coordinate moves 4× as far between 30 Hz frames as between 120 Hz ones);
//! for the global angles, `global_step_deg` per 1/30 s, rescaled likewise. The leading
//! components, which dominate the topology (footnote 2), therefore get the longest axes.
//!
//! **One iteration** (steps 2–6): `λ` standard-normal vectors `z_i` are mapped to candidates
//! `x_t + C·z_i` (step 3) and evolved for `generations` generations with Table 2's operators
//! (step 4: generation `g` applies operator `g mod 5` to every `z_i`; mutations draw fresh
//! N(0, 1) genes; an offspring replaces its parent when it is not worse). The `μ` best
//! vectors seen give the progress vector `⟨z⟩` (Eq. 13) and the next state
//! `x_t + C·⟨z⟩` (Eq. 14). A frame runs `iterations` of these, each centred on the last
//! one's result with `C` scaled by `shrink` (the paper runs one; more iterations with a
//! shrinking `C` let a frame correct larger errors without widening the search).
//!
//! Beyond the paper (all parameters):
//! * **Prediction**: the search is centred on `x_t + momentum·(x_t − x_{t−1})` (0 gives the
//!   paper's random walk).
//! * **Training-pose scan** (`scan_spacing_deg`, default 22°; [`scan_poses`]): each frame
//!   also scores training poses at the predicted heading and searches around the best of
//!   them and the prediction, so a drifted track can jump back. The poses are the training
//!   frames' farthest points (chosen once per subspace) until every training frame lies
//!   within the spacing of one: about 20 for 07_01 or 09_02, about 80 for the two-subject
//!   walking model. Until session 14 it was every 8th training frame (40 poses from 07_01,
//!   about 300 from the two-subject walking model).
//! * **Temporal prior** (`temporal_prior`, default 0.5): candidates — scanned training
//!   poses included — are selected by their cost plus `temporal_prior ×` their mean squared
//!   distance from the prediction in step-length units (a Gaussian dynamics prior in MAP
//!   form; the reported cost stays Eq. 3's). It stops the track from jumping to the pose
//!   with the other leg forward where the legs cross, but also holds on to a poor start,
//!   hence:
//! * **Passes** (`passes`, default 2; [`track_passes`]): after the forward pass, one
//!   backward from its last estimate, where the tracker has locked on; the pass with the
//!   lower summed cost is kept whole (README, Tracking: 4.11° → 3.49° on trials outside
//!   Table 4, with 3 generations per frame instead of 6); on frames where the passes agree
//!   (`fuse_deg`, default 5° of mean joint-angle difference) their states are averaged
//!   (3.49° → 3.42°).
//! * **Independent tracks** (`tracks`, default 2; [`combine_tracks`]): the whole of the
//!   above runs again from its own HAGA initialisation, on its own random stream, and the
//!   track whose kept pass has the lower summed cost is returned. The summed cost over the
//!   sequence tells a track that started in a poor basin from a good one where no single
//!   frame can (README, Tracking: 3.54° → 3.29° over 54 runs on trials outside Table 4, at
//!   twice the evaluations). The further tracks' random streams are seeded from the
//!   caller's RNG before track 0 draws from it ([`track_seeds`]), so the tracks run side by
//!   side on the threads (a track alone keeps a thread busy only while its own candidates
//!   last; two fill the gaps of each other's fork–join steps) and give the same result in
//!   any order or thread count.
//!   Where another track agrees with the returned one on a frame (within `fuse_deg`), the
//!   frame gets the mean of their states (`fuse_tracks`, default on), as the passes are
//!   fused; this changes no choice (README, Tracking: 3.29° → 3.25° over the same runs).
//!   Where the kept passes' summed costs of two tracks lie within `tie_margin` (default 2 %)
//!   of each other, the fitness cannot tell them apart, and the smoother track
//!   ([`roughness`]) is returned instead of the cheaper (session 19: 3.18° → 3.14° over 90
//!   held-out runs, all 7 changed runs better).
//! * **Posture adaptation** for people the subspace has not seen: [`adapt`] (one track).
//! * **Offline smoothing** of a tracked sequence: [`smooth`].
//! * **Best of recombinant and candidates**: the recombinant of Eq. (14) is evaluated and
//!   kept unless the single best candidate has a lower cost.
//! * **Lost track**: a cost above `reinit_factor ×` the median of the last `reinit_window`
//!   frames re-runs HAGA on that frame; the HAGA pose (or its depth twin, whichever is closer
//!   to the previous pose) replaces the tracked one when its cost is lower.
//! * **Turned start** (`turned_start`, default on; [`probe_hypotheses`]): a silhouette
//!   hardly tells a pose from the same pose turned by 180° about the vertical (HAGA's first
//!   frame lands there on some seeds at 45°), but the motion does: tracked on, the turned
//!   hypothesis of a forward walk walks backwards against the training motion's prediction
//!   and its cost rises within a few frames. So the first frame's estimate and the same pose
//!   turned by 180° are both tracked over `probe_frames` frames and the one with the lower
//!   summed cost is kept. The turned hypothesis draws on its own random stream (seeded from
//!   the first frame's cost), so where it loses the track is bit-identical to one without it.
//! * **Twin start** (`twin_start`, default on; [`probe_hypotheses`]): likewise the first
//!   frame's depth twin (the left–right mirrored pose turned to cast the same silhouette,
//!   [`Twins`]) is tracked over the probe frames, on its own stream, and goes on when its
//!   summed cost is the lowest. At 45° HAGA's first frame lands in the twin's basin on a
//!   third of the seeds (07_02: 4 of 12 single tracks, yaw 76–85° off), and the per-frame
//!   flip test rarely leaves it once the track has settled there. Over the probe frames the
//!   summed cost often, not always, prefers the true basin (README, Tracking: 3.63° → 3.40°
//!   over 90 held-out runs, paired: the same tracks with and without the twin start).
//! * **Twin check** (`twin_pass`, default on; [`twin_pass`]): once the tracks are combined,
//!   a pass from the depth twin of the written track's first frame replaces it when it sums
//!   lower by more than `tie_margin` over the whole sequence, where the twin start sees ten
//!   frames (session 24: 07_02 at 45°, seed 3 of Table 4, 8.39° → 2.66°); only where the
//!   twin heads at least [`TWIN_PASS_MIN_YAW_DEG`] away from the track.
//! * **Approach check** (`approach_check`, default on; session 26):
//!   shape contexts discard scale, but with a fixed camera a person walking towards it
//!   grows in the image and one walking away shrinks ([`approach_cue`]: the fitted change of
//!   the silhouette's log scale over the sequence). Seen from the front or the back a track
//!   and its depth twin face opposite ways and their outlines differ only by perspective, so
//!   where the scale changes by at least [`APPROACH_MIN_LOG_SCALE`] the written track must
//!   face the way of travel ([`facing_camera`]). Of the independent tracks, one that does is
//!   chosen if its summed cost is within [`APPROACH_COST_MARGIN`] of the cheapest
//!   ([`combine_tracks`]). In the twin check, a track that does is kept without tracking a
//!   twin that faces the other way; one that does not is replaced by the pass from its twin,
//!   or else from its first frame turned by 180°, that faces the right way at a summed cost
//!   at most [`APPROACH_COST_MARGIN`] higher. With a camera that follows the person (the
//!   project's test sequences) the cue stays below 0.04 and nothing changes.
//! * **Left–right flips**: each frame the depth twin of the estimate ([`Twins`]) is scored
//!   too and taken only when its cost is lower by more than `flip_margin` (relative), so
//!   temporal consistency wins ties, and (with `flip_frames` > 1) only once it has won on
//!   that many consecutive frames; flips are counted.
//! * **Parallelism**: the independent tracks run concurrently, and the candidates of one
//!   generation are evaluated in parallel (rayon); every random number is drawn before, on
//!   the track's own RNG, so results do not depend on the thread count.
//! * **Stopping early**: a candidate's exact cost matters only below a threshold — an
//!   offspring only if it can replace its parent or join the μ best seen so far, a scanned
//!   training pose only if it beats the prediction, the recombinant only if it beats the best
//!   candidate, a depth twin only if it clears the flip margin — so each is scored with that
//!   limit ([`Fitness::cost_subspace_within`]) and its matching stops once it is exceeded.
//!   Costs at or below a limit are bit-identical, so the tracks are exactly those of full
//!   evaluations; only the time changes.

pub mod adapt;
pub mod gaps;
pub mod sides;
pub mod smooth;

pub use adapt::{
    AdaptDofs, AdaptParams, AdaptStep, Adaptation, AdaptedTrack, OffsetFrame, fit_offset,
    track_adapted,
};
pub use gaps::fill_gaps;
pub use sides::consistent_sides;
pub use smooth::smooth_track;

use crate::estimate::{
    Estimate, EstimateError, EstimateParams, HagaSettings, Twins, estimate, pose_space,
};
use crate::fitness::{Fitness, FitnessBuffers};
use crate::kinematics::{joint_error_deg, wrap_deg};
use crate::optim::OptimError;
use crate::optim::pose::{PoseSpace, root_of_heading};
use crate::shape::Observation;
use crate::subspace::MotionSubspace;
use rand::{Rng, RngExt, SeedableRng};
use rayon::prelude::*;

/// Parameters of the [`Tracker`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrackParams {
    /// `μ`: vectors averaged into the progress vector.
    pub mu: usize,
    /// `λ`: candidates per generation.
    pub lambda: usize,
    /// Generations of AGA evolution per iteration (0: the plain (μ/μ, λ)-ES).
    pub generations: usize,
    /// ES iterations per frame, each re-centred on the previous one's result.
    pub iterations: usize,
    /// Step-matrix factor from one iteration to the next.
    pub shrink: f64,
    /// Fraction of candidates drawn with a `wide_factor` times longer step (heavy tails, to
    /// escape a basin the track has drifted into).
    pub wide_fraction: f64,
    /// Step factor of the wide candidates.
    pub wide_factor: f64,
    /// Prediction of the coordinates from the training motion: the change from the nearest
    /// training frame to the one a sequence frame later, times this factor (0: none; then
    /// `momentum` applies to the coordinates too).
    pub motion_prior: f64,
    /// Each frame, also score training poses at the predicted heading and search around the
    /// best of those and the prediction (0: off, the paper). The poses are chosen once per
    /// subspace by farthest-point sampling of the training coordinates ([`scan_poses`])
    /// until every training pose lies within this distance (degrees, the Euclidean norm of
    /// the joint-angle difference) of a scanned one, so they cover the motion at the same
    /// spacing however long or varied the training set is.
    pub scan_spacing_deg: f64,
    /// Scale of the coordinates' step lengths (× their RMS per-frame change).
    pub coord_step: f64,
    /// Step lengths of yaw, pitch and roll in degrees per 1/30 s.
    pub global_step_deg: [f64; 3],
    /// Frame rate of the image sequence (Hz).
    pub frame_rate: f64,
    /// Constant-velocity prediction factor (0: none, the paper).
    pub momentum: f64,
    /// Single-image estimation for the first frame and re-initialisations (default: HAGA,
    /// 3,000 evaluations in 4 parallel restarts; 6,000 in [`TrackParams::paper`]). Its HAGA
    /// keeps [`HagaSettings::ONE_CENTRE`], the settings the tracker was tuned with: session
    /// 20's single-image settings measured +0.07 ± 0.06° on the 90 held-out runs (3.14° →
    /// 3.21°) and 6.69° → 6.65° on subject 35's development walks, no gain.
    pub init: EstimateParams,
    /// Re-initialise when the cost exceeds this factor × the recent median (∞: never).
    pub reinit_factor: f64,
    /// Frames in the recent median.
    pub reinit_window: usize,
    /// Relative cost margin a depth twin must win by to replace the estimate (∞: never).
    pub flip_margin: f64,
    /// Consecutive frames on which the depth twin must win before it replaces the estimate.
    pub flip_frames: usize,
    /// Weight of the temporal prior: candidates are selected by their cost plus this ×
    /// their mean squared distance from the frame's prediction in step-length units
    /// (0: none, the paper).
    pub temporal_prior: f64,
    /// Hypotheses tracked side by side at the start ([`track_passes`]; 1: one).
    pub hypotheses: usize,
    /// Frames over which the hypotheses compete.
    pub probe_frames: usize,
    /// Whether each hypothesis also competes against its first-frame estimate turned by
    /// 180° about the vertical, over the `probe_frames` (beyond the paper; see the module
    /// documentation).
    pub turned_start: bool,
    /// Whether each hypothesis also competes against the depth twin of its first-frame
    /// estimate (the left–right mirrored pose turned to cast the same silhouette), over the
    /// `probe_frames` (beyond the paper; see the module documentation).
    pub twin_start: bool,
    /// Tracking passes over the sequence (beyond the paper; 1 is the paper's single forward
    /// pass). Pass `k ≥ 1` runs in the opposite direction of pass `k − 1`, started from that
    /// pass's last estimate; the pass with the lowest summed cost is kept ([`track_passes`]).
    pub passes: usize,
    /// Fusion of the passes (beyond the paper; [`track_passes`]): on each frame where
    /// another pass's joint angles lie within this mean absolute difference (degrees, Eq. 9)
    /// of the kept pass's, the frame's state is the mean of those passes' states (0: the
    /// kept pass alone).
    pub fuse_deg: f64,
    /// Independent tracks of the whole sequence (beyond the paper; [`track_passes`]): each
    /// from its own HAGA initialisation and random stream, with all its passes; the one whose
    /// kept pass has the lowest summed cost is returned, or the smoothest of those within
    /// [`TrackParams::tie_margin`] of it (1: one track).
    pub tracks: usize,
    /// Fusion across the independent tracks (beyond the paper; [`combine_tracks`]): on each
    /// frame where another track's (fused) joint angles lie within `fuse_deg` of the
    /// returned track's, the frame's state becomes the mean of those tracks' states, as the
    /// passes are fused. It changes no choice of pass or track.
    pub fuse_tracks: bool,
    /// Ties among the independent tracks (beyond the paper; [`combine_tracks`]): the tracks
    /// whose kept pass's summed cost lies within this fraction of the lowest are tied, and
    /// the smoothest of them ([`roughness`]) is returned (0: the cheapest alone).
    pub tie_margin: f64,
    /// The whole-sequence twin check (beyond the paper; [`twin_pass`]): once the tracks are
    /// combined, one more pass tracks the sequence from the depth twin of the returned
    /// track's first frame, and replaces it (with its own further passes) when its summed
    /// cost is lower by more than `tie_margin`.
    pub twin_pass: bool,
    /// The approach check (beyond the paper; [`approach_cue`]): where the silhouette grows or
    /// shrinks over the sequence (a fixed camera, a person walking towards or away from it),
    /// the written track must face the way the person travels, in the choice among the
    /// independent tracks ([`combine_tracks`]) and in the twin check ([`twin_pass`]).
    pub approach_check: bool,
}

impl Default for TrackParams {
    fn default() -> Self {
        Self {
            mu: 4,
            lambda: 12,
            generations: 3,
            iterations: 1,
            shrink: 0.6,
            wide_fraction: 0.0,
            wide_factor: 3.0,
            motion_prior: 1.0,
            scan_spacing_deg: 22.0,
            coord_step: 1.0,
            global_step_deg: [3.0, 1.5, 1.5],
            frame_rate: 30.0,
            momentum: 0.5,
            init: EstimateParams {
                budget: 3000,
                restarts: 4,
                haga: HagaSettings::ONE_CENTRE,
                ..EstimateParams::default()
            },
            reinit_factor: 2.0,
            reinit_window: 9,
            flip_margin: 0.05,
            flip_frames: 1,
            temporal_prior: 0.5,
            hypotheses: 1,
            probe_frames: 10,
            turned_start: true,
            twin_start: true,
            passes: 2,
            fuse_deg: 5.0,
            tracks: 2,
            fuse_tracks: true,
            tie_margin: 0.02,
            twin_pass: true,
            approach_check: true,
        }
    }
}

impl TrackParams {
    /// The paper's tracker (§5.1): one forward pass, one (μ/μ, λ) iteration per frame with 6
    /// generations of AGA evolution around the previous state, no prediction, no
    /// training-pose scan, no temporal prior, no re-initialisation and no flip handling.
    /// Initialised by HAGA like the default, but with 6,000 evaluations instead of
    /// 3,000: without the scan and re-initialisation it cannot recover from a poorer start
    /// (Table 4 setting, 3 seeds: 6.70° instead of 6.10° on the same-subject rows with 3,000;
    /// the default tracker lost nothing measurable, 5.34° against 5.41° and 7.18° against
    /// 7.10° over 8 seeds).
    pub fn paper() -> Self {
        Self {
            init: EstimateParams {
                budget: 6000,
                ..Self::default().init
            },
            momentum: 0.0,
            motion_prior: 0.0,
            scan_spacing_deg: 0.0,
            iterations: 1,
            generations: 6,
            temporal_prior: 0.0,
            passes: 1,
            fuse_deg: 0.0,
            turned_start: false,
            twin_start: false,
            tracks: 1,
            fuse_tracks: false,
            twin_pass: false,
            approach_check: false,
            reinit_factor: f64::INFINITY,
            flip_margin: f64::INFINITY,
            ..Self::default()
        }
    }

    /// Frames of a sequence of `n` over which hypotheses compete (0 with one hypothesis and
    /// no turned start).
    pub fn probe_len(&self, n: usize) -> usize {
        if self.hypotheses > 1 || self.turned_start || self.twin_start {
            self.probe_frames.min(n)
        } else {
            0
        }
    }

    /// Checks the parameters.
    pub fn check(&self) -> Result<(), OptimError> {
        let bad = |m: &str| Err(OptimError::InvalidParameter(m.to_string()));
        if self.lambda == 0 || self.mu == 0 || self.mu > self.lambda * (self.generations + 1) {
            return bad("tracking needs 1 ≤ μ ≤ λ·(generations + 1)");
        }
        if !(self.coord_step > 0.0 && self.coord_step.is_finite())
            || self
                .global_step_deg
                .iter()
                .any(|s| !(*s >= 0.0 && s.is_finite()))
        {
            return bad("step lengths must be finite and positive");
        }
        if !(self.frame_rate > 0.0 && self.frame_rate.is_finite()) {
            return bad("the frame rate must be positive");
        }
        if self.iterations == 0 || !(self.shrink > 0.0 && self.shrink <= 1.0) {
            return bad("tracking needs ≥ 1 iteration and 0 < shrink ≤ 1");
        }
        if !(0.0..=1.0).contains(&self.momentum) {
            return bad("momentum must be in [0, 1]");
        }
        if !(self.temporal_prior >= 0.0 && self.temporal_prior.is_finite()) {
            return bad("the temporal prior's weight must be finite and not negative");
        }
        if !(self.scan_spacing_deg >= 0.0 && self.scan_spacing_deg.is_finite()) {
            return bad("the scan's spacing must be finite and not negative (0: off)");
        }
        if self.passes == 0 {
            return bad("tracking needs at least one pass");
        }
        if self.tracks == 0 {
            return bad("tracking needs at least one track");
        }
        if !(self.tie_margin >= 0.0 && self.tie_margin.is_finite()) {
            return bad("the tie margin between tracks must be finite and not negative");
        }
        if self.fuse_deg.is_nan() || self.fuse_deg < 0.0 {
            return bad("the fusion threshold must not be negative");
        }
        if self.reinit_factor.is_nan() || self.reinit_factor <= 1.0 {
            return bad("reinit_factor must exceed 1");
        }
        if self.flip_margin.is_nan() || self.flip_margin < 0.0 {
            return bad("the flip margin must not be negative (∞: never flip)");
        }
        if self.flip_frames == 0 {
            return bad("a flip needs the twin to win on at least one frame (flip_frames ≥ 1)");
        }
        self.init.check()
    }
}

/// Whether the depth twin replaces the estimate now: it has won (`twin_wins`) on `frames`
/// consecutive frames, counted in `streak` (reset by a loss and by the flip itself).
fn flip_now(streak: &mut usize, twin_wins: bool, frames: usize) -> bool {
    if !twin_wins {
        *streak = 0;
        return false;
    }
    *streak += 1;
    if *streak >= frames {
        *streak = 0;
        true
    } else {
        false
    }
}

/// The result for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameResult {
    /// The estimate (cost and evaluations of this frame).
    pub estimate: Estimate,
    /// Milliseconds spent on the frame.
    pub millis: f64,
    /// HAGA re-initialised the track on this frame (always true on the first).
    pub reinit: bool,
    /// The depth twin replaced the estimate on this frame.
    pub flipped: bool,
    /// The output pose (joints, global rotation) is the depth twin of the subspace estimate
    /// (its coordinates): set by [`consistent_sides`] after tracking.
    pub mirrored: bool,
    /// The frame had a silhouette and was tracked; false for a frame without one, whose
    /// estimate [`fill_gaps`] interpolated (no cost, no evaluations).
    pub observed: bool,
}

/// The tracker's state between frames (see the module documentation).
#[derive(Debug, Clone)]
pub struct Tracker<'a> {
    subspace: &'a MotionSubspace,
    params: TrackParams,
    space: PoseSpace,
    step: Vec<f64>,
    twins: Twins,
    state: Option<Vec<f64>>,
    previous: Option<Vec<f64>>,
    recent: Vec<f64>,
    flip_streak: usize,
    pool: std::cell::RefCell<Vec<FitnessBuffers>>,
    frames_ahead: usize,
    prediction: Option<Vec<f64>>,
    reversed: bool,
    /// The training frames scanned each frame ([`scan_poses`]).
    scan: Vec<usize>,
}

/// Tracks a whole sequence of observations: [`track_passes`]'s frames.
pub fn track_sequence<R: Rng + Send + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
    progress: impl Fn(usize) + Sync,
) -> Result<Vec<FrameResult>, EstimateError> {
    Ok(track_passes(subspace, params, observations, rng, progress)?.frames)
}

/// One pass of a multi-pass track ([`track_passes`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PassSummary {
    /// Whether the pass ran backwards in time.
    pub reversed: bool,
    /// The sum of its per-frame costs (Eq. 3).
    pub summed_cost: f64,
    /// Its fitness evaluations.
    pub evaluations: usize,
}

impl PassSummary {
    /// The summary of a pass's frames.
    pub fn of(frames: &[FrameResult], reversed: bool) -> Self {
        Self {
            reversed,
            summed_cost: frames.iter().map(|f| f.estimate.cost).sum(),
            evaluations: frames.iter().map(|f| f.estimate.evaluations).sum(),
        }
    }

    /// `"forward"` or `"backward"`.
    pub fn direction(&self) -> &'static str {
        if self.reversed { "backward" } else { "forward" }
    }
}

/// What [`track_passes`] produced.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiPass {
    /// The kept pass's frames, in time order; each frame's evaluations and time include
    /// every pass's work on it.
    pub frames: Vec<FrameResult>,
    /// Every pass, in the order run.
    pub passes: Vec<PassSummary>,
    /// Index of the kept pass in `passes`.
    pub chosen: usize,
    /// Frames whose state is the mean of the kept pass and the passes that agree with it
    /// there ([`TrackParams::fuse_deg`]).
    pub fused: usize,
    /// Whether pass 0 went on from the first-frame estimate turned by 180°
    /// ([`TrackParams::turned_start`]; [`further_passes`] leaves it false).
    pub turned: bool,
    /// Whether pass 0 went on from the depth twin of the first-frame estimate
    /// ([`TrackParams::twin_start`]; [`further_passes`] leaves it false).
    pub twin: bool,
    /// The summed cost of each independent track's kept pass, in the order run
    /// ([`TrackParams::tracks`]; one entry with a single track).
    pub track_costs: Vec<f64>,
    /// The [`roughness`] of each independent track's kept pass, in the order run.
    pub track_roughness: Vec<f64>,
    /// Index of the returned track in `track_costs`.
    pub chosen_track: usize,
    /// Frames whose state was then averaged with the other tracks that agree with it there
    /// ([`TrackParams::fuse_tracks`]).
    pub track_fused: usize,
    /// The twin check's pass ([`twin_pass`]; `None` when it did not run: off, or a twin
    /// heading within [`TWIN_PASS_MIN_YAW_DEG`] of the track's).
    pub twin_pass: Option<PassSummary>,
    /// Whether the twin check's track replaced the combined tracks: `frames`, `passes`,
    /// `chosen` and `fused` are then its own.
    pub twin_won: bool,
    /// The approach check ([`TrackParams::approach_check`]): `None` where it did not apply
    /// (off, or the silhouette's scale changed by less than [`APPROACH_MIN_LOG_SCALE`]).
    pub approach: Option<ApproachCheck>,
}

/// What the approach check saw ([`combine_tracks`], then [`twin_pass`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachCheck {
    /// The change of the silhouette's log scale over the sequence ([`approach_cue`]):
    /// positive when the person comes nearer.
    pub log_scale_change: f64,
    /// Whether the track it was given (by [`twin_pass`]: the combined tracks; by
    /// [`combine_tracks`]: the chosen one) faced the way the person travels
    /// ([`facing_camera`]).
    pub agreed: bool,
}

impl MultiPass {
    /// The summed cost of the kept pass.
    pub fn kept_cost(&self) -> f64 {
        self.passes
            .get(self.chosen)
            .map_or(f64::INFINITY, |p| p.summed_cost)
    }

    /// The [`roughness`] of the kept frames, as [`further_passes`] recorded it (computed
    /// afresh for a value built without it).
    pub fn kept_roughness(&self) -> f64 {
        self.track_roughness
            .get(self.chosen_track)
            .copied()
            .unwrap_or_else(|| roughness(&self.frames))
    }
}

/// Tracks a whole sequence in `params.passes` passes (beyond the paper).
///
/// Pass 0 runs forward from a HAGA initialisation (with `params.hypotheses > 1`, that many
/// trackers run side by side over the first `params.probe_frames` frames and the one with
/// the lowest summed cost goes on, and with `params.turned_start` each competes with its
/// first estimate turned by 180°: [`probe_hypotheses`]). Each further pass runs the other
/// way, started from the previous pass's last estimate: a tracker that has locked on to the
/// motion by the end of a pass re-tracks the frames where the previous pass had not (its
/// start, after a poor initialisation, or a stretch where it had drifted). The pass with
/// the lowest summed cost over the whole sequence is kept — one choice per sequence, so no
/// frame is spliced from a different basin.
///
/// Then the passes are fused where they agree (`params.fuse_deg`, default 5°): where two
/// passes tracked the same basin their errors are partly independent, so their mean is
/// closer to the truth than either. The per-frame joint-angle difference between a forward
/// and a backward pass is bimodal — mostly 0–4° in the same basin, a second mode at 6–11°
/// where one pass has the other leg forward — and 5° lies in the trough between the modes
/// (README, Tracking). A fused frame's cost is evaluated afresh (one evaluation, counted);
/// its flags stay the kept pass's.
///
/// With `params.tracks > 1` the whole of this runs that many times, concurrently, each
/// further track on its own random stream ([`track_seeds`], drawn from `rng` first), and
/// the track whose kept pass has the lowest summed cost is returned ([`combine_tracks`]).
/// `progress` is called once per frame of every pass of every track (`tracks × passes ×
/// frames` times), possibly from several threads.
pub fn track_passes<R: Rng + Send + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
    progress: impl Fn(usize) + Sync,
) -> Result<MultiPass, EstimateError> {
    params.check()?;
    let seeds = track_seeds(params, rng);
    let (zero, rest) = rayon::join(
        || track_one(subspace, params, observations, rng, &mut |i| progress(i)),
        || {
            seeds
                .par_iter()
                .map(|&seed| {
                    let mut stream = track_stream(seed);
                    track_one(subspace, params, observations, &mut stream, &mut |i| {
                        progress(i)
                    })
                })
                .collect::<Result<Vec<_>, _>>()
        },
    );
    let tracks = std::iter::once(zero).chain(rest?.into_iter().map(Ok));
    let combined = combine_tracks(
        subspace,
        params,
        observations,
        tracks.collect::<Result<_, _>>()?,
    )?;
    if !params.twin_pass {
        return Ok(combined);
    }
    twin_pass(subspace, params, observations, combined, rng, progress)
}

/// The whole-sequence twin check of [`track_passes`] ([`TrackParams::twin_pass`]; beyond
/// the paper), given the combined tracks: one forward pass from the depth twin of their
/// first frame ([`Twins`]: the left–right mirrored pose turned to cast the same
/// silhouette, projected onto the subspace), on `rng` after track 0 has drawn from it.
/// When its summed cost is lower than the kept pass's by more than
/// [`TrackParams::tie_margin`] (within it the fitness cannot tell the two apart, and the
/// track already chosen stays), it becomes pass 0 of a new track
/// ([`further_passes`]: its backward pass and fusion), which replaces the combined one;
/// otherwise the combined track is returned as it was, its frames counting the pass's
/// evaluations and time.
///
/// Why: the twin start ([`probe_hypotheses`]) and the per-frame flip test judge the twin
/// over ten frames or one, where the evidence is a few per cent of the cost and noise can
/// decide; a whole track in the twin's basin loses to the true basin by several per cent of
/// the summed cost (07_02 at 45°, seed 3 of Table 4: both independent tracks in the twin's
/// basin at 745 and 759, the twin pass at 693: 8.39° → 2.66°). The raw twins of the kept
/// frames, without tracking, cost about half as much again as either basin (the mirrored
/// pose's projection onto the subspace is a poorer pose), so they cannot serve as the
/// test; the pass can. It costs one pass of evaluations (about 15 % with two tracks of two
/// passes), two when it wins. `progress` is called once per frame of each pass it runs.
///
/// With [`TrackParams::approach_check`] and a silhouette whose scale changes by at least
/// [`APPROACH_MIN_LOG_SCALE`] over the sequence (see the module documentation) the choice
/// must also face the way the person travels: a combined track that does is returned as it
/// was if its twin faces the other way; one that does not gets the pass from its twin (and,
/// if that one turns back or costs too much, from its first frame turned by 180°), written
/// when it faces the right way at a summed cost below [`APPROACH_COST_MARGIN`] above the
/// track's, the 45° rule below not applying.
///
/// It runs only where the twin's heading lies at least [`TWIN_PASS_MIN_YAW_DEG`] from the
/// track's. Seen from the side, the depth twin walks the same way (mirrored through the image
/// plane) and casts nearly the same outline, so the two basins are one labelling apart,
/// which [`sides`] resolves, and their summed costs differ by noise: on the side views where
/// the pass had won without this rule (two of 24 two-subject runs, one of 90 held-out runs,
/// one at noise 0) every result got worse. At 45° the twin heads about 90° away from the track.
pub fn twin_pass<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    mut combined: MultiPass,
    rng: &mut R,
    mut progress: impl FnMut(usize),
) -> Result<MultiPass, EstimateError> {
    let n = combined.frames.len().min(observations.len());
    let Some(first) = combined.frames.first() else {
        return Ok(combined);
    };
    let mut tracker = Tracker::new(subspace, params.clone())?;
    let x = tracker.twin_state(&Tracker::state_of(&first.estimate));
    // The approach check: with a clear change of scale, the track must face the person's
    // way of travel. Facing it already, a twin that faces the other way cannot win (and
    // is not tracked); facing away, the twin is tracked whatever its heading (and the first
    // frame turned by 180° too, if the twin's pass does not qualify), and a pass that faces
    // the right way wins at a summed cost up to `APPROACH_COST_MARGIN` higher.
    let approach =
        applied_cue(params, &observations[..n]).map(|c| approach_of(&combined.frames, c));
    combined.approach = approach;
    let forced = approach.is_some_and(|a| !a.agreed);
    let twin_faces = x[0].to_radians().cos();
    if approach.is_some_and(|a| a.agreed && twin_faces * a.log_scale_change <= 0.0) {
        return Ok(combined);
    }
    if !forced && wrap_deg(x[0] - first.estimate.heading[0]).abs() < TWIN_PASS_MIN_YAW_DEG {
        return Ok(combined);
    }
    let limit = if forced {
        combined.kept_cost() * (1.0 + APPROACH_COST_MARGIN)
    } else {
        combined.kept_cost() * (1.0 - params.tie_margin)
    };
    // A pass qualifies below the cost limit and, with the approach check, facing the way
    // of travel; each pass's summary is taken once, as it is run.
    let fits = |out: &[FrameResult], summary: &PassSummary| {
        summary.summed_cost < limit
            && approach.is_none_or(|a| faces_travel(out, a.log_scale_change))
    };
    tracker.set_state([x[0], x[1], x[2]], &x[3..]);
    let mut tried = vec![run_pass(
        &mut tracker,
        &observations[..n],
        false,
        rng,
        &mut progress,
    )?];
    let mut summaries = vec![PassSummary::of(&tried[0], false)];
    if forced && !fits(&tried[0], &summaries[0]) {
        // The twin's pass turned back (or cost too much): the track's first frame turned
        // by 180° about the vertical, with the same joint angles, is the other reading that
        // faces the other way.
        let mut turned = Tracker::state_of(&first.estimate);
        turned[0] += 180.0;
        let mut t = Tracker::new(subspace, params.clone())?;
        t.set_state([turned[0], turned[1], turned[2]], &turned[3..]);
        let out = run_pass(&mut t, &observations[..n], false, rng, &mut progress)?;
        summaries.push(PassSummary::of(&out, false));
        tried.push(out);
    }
    // The cheapest pass that qualifies (the twin's on a tie).
    let best = (0..tried.len())
        .filter(|&k| fits(&tried[k], &summaries[k]))
        .min_by(|&a, &b| {
            summaries[a]
                .summed_cost
                .total_cmp(&summaries[b].summed_cost)
        });
    let Some(best) = best else {
        count_work(&mut combined.frames, &tried);
        combined.twin_pass = Some(summaries.swap_remove(0));
        return Ok(combined);
    };
    let out = tried.swap_remove(best);
    let summary = summaries.swap_remove(best);
    count_work(&mut combined.frames, &tried);
    let mut won = further_passes(subspace, params, observations, out, rng, progress)?;
    count_work(&mut won.frames, std::slice::from_ref(&combined.frames));
    Ok(MultiPass {
        frames: won.frames,
        passes: won.passes,
        chosen: won.chosen,
        fused: won.fused,
        track_fused: 0,
        twin_pass: Some(summary),
        twin_won: true,
        approach,
        ..combined
    })
}

/// The least change of the silhouette's log scale over a sequence ([`approach_cue`]) for
/// which the approach check applies: 0.2, a fifth larger or smaller from the first frame to
/// the last. With the camera following the person (as the project's test sequences are
/// filmed), the scale only pulses with the gait and the fitted change stays well below it.
pub const APPROACH_MIN_LOG_SCALE: f64 = 0.2;

/// How much higher the summed cost of a pass that faces the person's way of travel may be
/// than that of a track that faces the other way, for the approach check to write it: 10 %.
/// At 0° the two readings are each other's depth twins, whose outlines differ only through
/// perspective (about 1–3 % of the summed cost on 07_05).
pub const APPROACH_COST_MARGIN: f64 = 0.1;

/// The change of the silhouette's scale over the sequence, as a log ratio: half the slope
/// of a least-squares line through the logarithm of each observation's foreground area,
/// times the frames spanned (`None` for fewer than 2 frames or an empty mask). Positive
/// when the silhouette grows, which with a fixed camera means the person comes nearer.
/// Shape contexts discard scale (Eq. 3 is invariant to it), so this is evidence the fitness
/// never sees.
pub fn approach_cue(observations: &[Observation]) -> Option<f64> {
    let n = observations.len();
    if n < 2 || observations.iter().any(|o| o.area == 0) {
        return None;
    }
    // The frame offsets from their mean sum to 0, so the slope needs no mean of the logs.
    let t_mean = (n - 1) as f64 / 2.0;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (t, o) in observations.iter().enumerate() {
        let dt = t as f64 - t_mean;
        sxy += dt * (o.area as f64).ln();
        sxx += dt * dt;
    }
    Some(0.5 * sxy / sxx * (n - 1) as f64)
}

/// The mean over the frames of the cosine of the heading's yaw: positive when the track
/// mostly faces the camera (yaw 0 faces it, ±90° is a side view).
pub fn facing_camera(frames: &[FrameResult]) -> f64 {
    if frames.is_empty() {
        return 0.0;
    }
    frames
        .iter()
        .map(|f| f.estimate.heading[0].to_radians().cos())
        .sum::<f64>()
        / frames.len() as f64
}

/// Whether `frames` face the way of travel that the approach cue `cue` shows (the sign of
/// [`facing_camera`] that of the cue).
fn faces_travel(frames: &[FrameResult], cue: f64) -> bool {
    facing_camera(frames) * cue > 0.0
}

/// The cue the approach check acts on ([`TrackParams::approach_check`]): `None` where it is
/// off or [`approach_cue`] stays below [`APPROACH_MIN_LOG_SCALE`].
fn applied_cue(params: &TrackParams, observations: &[Observation]) -> Option<f64> {
    if !params.approach_check {
        return None;
    }
    approach_cue(observations).filter(|c| c.abs() >= APPROACH_MIN_LOG_SCALE)
}

/// What the approach check with cue `cue` records for `frames`.
fn approach_of(frames: &[FrameResult], cue: f64) -> ApproachCheck {
    ApproachCheck {
        log_scale_change: cue,
        agreed: faces_travel(frames, cue),
    }
}

/// The least yaw between a track's first frame and its depth twin for which [`twin_pass`]
/// runs (degrees; see there).
pub const TWIN_PASS_MIN_YAW_DEG: f64 = 45.0;

/// The seeds of the random streams of tracks 1 … `params.tracks − 1` ([`track_stream`]),
/// drawn from `rng` before track 0 starts on it, so that every track's draws are fixed
/// whichever order or thread the tracks run in (none with one track: `rng` is then
/// untouched).
pub fn track_seeds<R: Rng + ?Sized>(params: &TrackParams, rng: &mut R) -> Vec<u64> {
    (1..params.tracks.max(1))
        .map(|k| rng.next_u64() ^ TRACK_STREAM ^ k as u64)
        .collect()
}

/// The random stream of a further independent track, from its [`track_seeds`] seed.
pub fn track_stream(seed: u64) -> rand_xoshiro::Xoshiro256PlusPlus {
    rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed)
}

/// Pass 0 of one track: the probe ([`probe_hypotheses`]) and the forward pass from the
/// probe's winner; also whether it went on from the turned start and from the twin start.
fn first_pass<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
    progress: &mut dyn FnMut(usize),
) -> Result<(Vec<FrameResult>, bool, bool), EstimateError> {
    let probe = params.probe_len(observations.len());
    let Probe {
        mut tracker,
        frames: mut first,
        turned,
        twin,
    } = probe_hypotheses(subspace, params, &observations[..probe], rng)?;
    (0..probe).for_each(&mut *progress);
    for (i, obs) in observations.iter().enumerate().skip(probe) {
        first.push(tracker.step(obs, rng)?);
        progress(i);
    }
    Ok((first, turned, twin))
}

/// One whole track of [`track_passes`]: pass 0 and the further passes.
fn track_one<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
    progress: &mut dyn FnMut(usize),
) -> Result<MultiPass, EstimateError> {
    let (first, turned, twin) = first_pass(subspace, params, observations, rng, progress)?;
    let mut multi = further_passes(subspace, params, observations, first, rng, progress)?;
    multi.turned = turned;
    multi.twin = twin;
    Ok(multi)
}

/// Passes 1 … `params.passes − 1` of [`track_passes`], given pass 0's frames (e.g. tracked
/// while the observations were still arriving); `progress` is called once per frame of
/// each further pass.
pub fn further_passes<R: Rng + ?Sized>(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    first: Vec<FrameResult>,
    rng: &mut R,
    mut progress: impl FnMut(usize),
) -> Result<MultiPass, EstimateError> {
    let n = first.len().min(observations.len());
    let mut runs = vec![first];
    for k in 1..params.passes {
        let reversed = k % 2 == 1;
        let prev = &runs[k - 1];
        // A backward pass starts from the last frame, a forward one from the first.
        let start = if reversed { n.checked_sub(1) } else { Some(0) };
        let Some(from) = start.and_then(|i| prev.get(i)) else {
            break;
        };
        let mut tracker = Tracker::new(subspace, params.clone())?;
        tracker.set_state(from.estimate.heading, &from.estimate.coords);
        let out = run_pass(
            &mut tracker,
            &observations[..n],
            reversed,
            rng,
            &mut progress,
        )?;
        runs.push(out);
    }
    let passes: Vec<PassSummary> = runs
        .iter()
        .enumerate()
        .map(|(k, r)| PassSummary::of(r, k % 2 == 1))
        .collect();
    let chosen = (0..runs.len())
        .min_by(|&a, &b| passes[a].summed_cost.total_cmp(&passes[b].summed_cost))
        .unwrap_or(0);
    let mut frames = std::mem::take(&mut runs[chosen]);
    let fused = fuse_agreeing(subspace, params, observations, &runs, &mut frames)?;
    count_work(&mut frames, &runs);
    let kept = passes[chosen].summed_cost;
    let smooth = roughness(&frames);
    Ok(MultiPass {
        frames,
        passes,
        chosen,
        fused,
        turned: false,
        twin: false,
        track_costs: vec![kept],
        track_roughness: vec![smooth],
        chosen_track: 0,
        track_fused: 0,
        twin_pass: None,
        twin_won: false,
        approach: None,
    })
}

/// One pass of `tracker` (its state set) over `observations`, backwards when `reversed`;
/// the frames in time order, `progress` called with each frame's index as it is tracked.
fn run_pass<R: Rng + ?Sized>(
    tracker: &mut Tracker,
    observations: &[Observation],
    reversed: bool,
    rng: &mut R,
    progress: &mut impl FnMut(usize),
) -> Result<Vec<FrameResult>, EstimateError> {
    let n = observations.len();
    tracker.set_reversed(reversed);
    let mut out = Vec::with_capacity(n);
    for step in 0..n {
        let i = if reversed { n - 1 - step } else { step };
        out.push(tracker.step(&observations[i], rng)?);
        progress(i);
    }
    if reversed {
        out.reverse();
        // A jump (re-initialisation, flip) on frame i of a backward pass separates it from
        // frame i + 1; in time order the new segment starts at i + 1, where the smoother
        // looks for the flags.
        let flags: Vec<(bool, bool)> = out.iter().map(|f| (f.reinit, f.flipped)).collect();
        for (i, f) in out.iter_mut().enumerate() {
            (f.reinit, f.flipped) = i.checked_sub(1).map_or((false, false), |j| flags[j]);
        }
    }
    Ok(out)
}

/// The last step of [`track_passes`]: of the independent `tracks` (each a whole
/// [`further_passes`] result, track 0 first), the one whose kept pass has the lowest summed
/// cost is returned, or, among the tracks within [`TrackParams::tie_margin`] of that cost,
/// the smoothest ([`roughness`]; the earlier one on ties) — with the approach check
/// ([`TrackParams::approach_check`], [`approach_cue`]) only among the tracks that face the
/// person's way of travel at a summed cost within [`APPROACH_COST_MARGIN`] of the lowest,
/// if there are any —, fused with the others where they
/// agree ([`TrackParams::fuse_tracks`]), with every track's evaluations and time counted on
/// its frames (tracks that ran concurrently overlap in time, so a frame's milliseconds then
/// add up to more than the wall-clock time). A single track comes back as it is.
pub fn combine_tracks(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    mut tracks: Vec<MultiPass>,
) -> Result<MultiPass, EstimateError> {
    params.check()?;
    if tracks.is_empty() {
        return Err(EstimateError::Optim(OptimError::InvalidParameter(
            "no track to combine".into(),
        )));
    }
    let costs: Vec<f64> = tracks.iter().map(MultiPass::kept_cost).collect();
    let rough: Vec<f64> = tracks.iter().map(MultiPass::kept_roughness).collect();
    // The approach check: where the scale's change shows the way of travel and some tracks
    // face it at a summed cost within `APPROACH_COST_MARGIN` of the lowest, the choice is
    // among those.
    let mut eligible = costs.clone();
    let cue = applied_cue(params, observations);
    if let Some(c) = cue {
        let low = costs.iter().copied().fold(f64::INFINITY, f64::min);
        for (e, t) in eligible.iter_mut().zip(&tracks) {
            if !faces_travel(&t.frames, c) || *e > low * (1.0 + APPROACH_COST_MARGIN) {
                *e = f64::INFINITY;
            }
        }
        if eligible.iter().all(|e| e.is_infinite()) {
            eligible.clone_from(&costs);
        }
    }
    let chosen = tied_choice(&eligible, &rough, params.tie_margin);
    let mut best = tracks.remove(chosen);
    let others: Vec<Vec<FrameResult>> = tracks.into_iter().map(|t| t.frames).collect();
    if params.fuse_tracks {
        best.track_fused =
            fuse_agreeing(subspace, params, observations, &others, &mut best.frames)?;
    }
    count_work(&mut best.frames, &others);
    best.approach = cue.map(|c| approach_of(&best.frames, c));
    best.track_costs = costs;
    best.track_roughness = rough;
    best.chosen_track = chosen;
    Ok(best)
}

/// The index chosen among tracks with summed costs `costs` and roughness `rough`: of those
/// whose cost is within `margin` (a fraction) of the lowest, the smoothest, the earlier one
/// on ties (with `margin` 0, the cheapest).
fn tied_choice(costs: &[f64], rough: &[f64], margin: f64) -> usize {
    let low = costs.iter().copied().fold(f64::INFINITY, f64::min);
    let limit = low * (1.0 + margin);
    let mut chosen: Option<usize> = None;
    for (k, &c) in costs.iter().enumerate() {
        if c.is_nan() || c > limit {
            continue;
        }
        match chosen {
            None => chosen = Some(k),
            Some(j) if margin > 0.0 && rough[k] < rough[j] => chosen = Some(k),
            Some(_) => {}
        }
    }
    chosen.unwrap_or(0)
}

/// How much a track jitters: the mean over its interior frames of the mean absolute
/// difference (degrees, over the joint DOFs, as Eq. 9) between a frame's joint angles and
/// the midpoint of its two neighbours' (0 with fewer than three frames). The motion at
/// 30 Hz is smooth, so this is about 0.6–0.9° for a track that follows it; a track that
/// jumps between basins or swaps the legs for a frame is rougher.
pub fn roughness(frames: &[FrameResult]) -> f64 {
    if frames.len() < 3 {
        return 0.0;
    }
    let mut mid = Vec::new();
    let mut sum = 0.0;
    for w in frames.windows(3) {
        let (a, b) = (&w[0].estimate.joints, &w[2].estimate.joints);
        mid.clear();
        mid.extend(a.iter().zip(b).map(|(x, y)| x + 0.5 * wrap_deg(y - x)));
        sum += joint_error_deg(&mid, &w[1].estimate.joints);
    }
    sum / (frames.len() - 2) as f64
}

/// Replaces each frame of the kept pass `frames` (already taken out of `runs`, where it
/// may have left an empty run) by the mean state of itself and every other pass (or track)
/// whose joint angles lie within `params.fuse_deg` of it on that frame, with its cost
/// evaluated afresh (in parallel over the frames; the evaluation and the time are counted
/// on the frame); returns how many frames were fused.
fn fuse_agreeing(
    subspace: &MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    runs: &[Vec<FrameResult>],
    frames: &mut [FrameResult],
) -> Result<usize, EstimateError> {
    if params.fuse_deg <= 0.0 || runs.iter().all(|r| r.is_empty()) {
        return Ok(0);
    }
    let start = std::time::Instant::now();
    let tracker = Tracker::new(subspace, params.clone())?;
    // The fused states, by frame: the yaw averaged as offsets from the kept pass's, so the
    // mean does not jump across ±180°.
    let fused: Vec<(usize, Vec<f64>)> = frames
        .iter()
        .enumerate()
        .filter_map(|(f, kept)| {
            let base = Tracker::state_of(&kept.estimate);
            let mut sum = base.clone();
            sum[0] = 0.0;
            let mut count = 1usize;
            for other in runs.iter().filter_map(|r| r.get(f)) {
                if joint_error_deg(&kept.estimate.joints, &other.estimate.joints) >= params.fuse_deg
                {
                    continue;
                }
                let x = Tracker::state_of(&other.estimate);
                sum[0] += wrap_deg(x[0] - base[0]);
                for (s, v) in sum[1..].iter_mut().zip(&x[1..]) {
                    *s += v;
                }
                count += 1;
            }
            (count > 1).then(|| {
                let mut x: Vec<f64> = sum.iter().map(|v| v / count as f64).collect();
                x[0] += base[0];
                tracker.clamp(&mut x);
                (f, x)
            })
        })
        .collect();
    let costs: Vec<f64> = fused
        .par_iter()
        .map_init(FitnessBuffers::default, |buf, (f, x)| {
            Fitness::new(subspace, &observations[*f], params.init.fitness)
                .cost_subspace(root_of_heading([x[0], x[1], x[2]]), &x[3..], buf)
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    // The fusion's time, shared evenly by the frames it evaluated. A mean state the outline
    // cannot render (no finite cost) leaves the kept pass's frame as it was.
    let millis = start.elapsed().as_secs_f64() * 1e3 / fused.len().max(1) as f64;
    let mut applied = 0;
    for ((f, x), cost) in fused.iter().zip(costs) {
        let frame = &mut frames[*f];
        frame.millis += millis;
        if cost.is_finite() {
            frame.estimate = tracker.estimate_of(x, cost, frame.estimate.evaluations + 1);
            applied += 1;
        } else {
            frame.estimate.evaluations += 1;
        }
    }
    Ok(applied)
}

/// Runs `params.hypotheses` trackers side by side over `observations` (the probe frames) and
/// returns the one with the lowest summed cost, with its results; every hypothesis's
/// evaluations and time are counted against the frames they were spent on. With
/// `params.turned_start`, each tracker's first-frame estimate turned by 180° about the
/// vertical competes too (see the module documentation). With no probe frames it returns a
/// fresh tracker.
pub fn probe_hypotheses<'a, R: Rng + ?Sized>(
    subspace: &'a MotionSubspace,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
) -> Result<Probe<'a>, EstimateError> {
    let k = if observations.is_empty() {
        1
    } else {
        params.hypotheses.max(1)
    };
    let mut trackers = (0..k)
        .map(|_| Tracker::new(subspace, params.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut results: Vec<Vec<FrameResult>> = vec![Vec::new(); k];
    let Some(first) = observations.first() else {
        return Ok(Probe {
            tracker: trackers.swap_remove(0),
            frames: Vec::new(),
            turned: false,
            twin: false,
        });
    };
    for (t, r) in trackers.iter_mut().zip(results.iter_mut()) {
        r.push(t.step(first, rng)?);
    }
    probe_started(trackers, results, params, observations, rng)
}

/// The rest of [`probe_hypotheses`] once each tracker has tracked the first of
/// `observations` (its result alone in its entry of `results`): the turned hypotheses
/// (with `turned_start`) join, all track the other probe frames, the cheapest is kept.
fn probe_started<'a, R: Rng + ?Sized>(
    mut trackers: Vec<Tracker<'a>>,
    mut results: Vec<Vec<FrameResult>>,
    params: &TrackParams,
    observations: &[Observation],
    rng: &mut R,
) -> Result<Probe<'a>, EstimateError> {
    let k = trackers.len();
    let Some((first, rest)) = observations.split_first() else {
        return Ok(Probe {
            tracker: trackers.swap_remove(0),
            frames: std::mem::take(&mut results[0]),
            turned: false,
            twin: false,
        });
    };
    // The turned hypotheses, then the depth twins, each with its own random stream so that
    // the others' draws are those of a probe without them.
    let mut alternatives = Vec::new();
    if params.turned_start {
        for (t, r) in trackers.iter().zip(&results) {
            let e = &r[0].estimate;
            let mut x = Tracker::state_of(e);
            x[0] += 180.0;
            alternatives.push(alternative_start(t, e, &x, TURNED_STREAM, first)?);
        }
    }
    let turned_count = alternatives.len();
    if params.twin_start {
        for (t, r) in trackers.iter().zip(&results) {
            let e = &r[0].estimate;
            let x = t.twin_state(&Tracker::state_of(e));
            alternatives.push(alternative_start(t, e, &x, TWIN_STREAM, first)?);
        }
    }
    for obs in rest {
        for (t, r) in trackers.iter_mut().zip(results.iter_mut()) {
            r.push(t.step(obs, rng)?);
        }
        for (h, own, r) in &mut alternatives {
            r.push(h.step(obs, own)?);
        }
    }
    for (h, _, r) in alternatives {
        trackers.push(h);
        results.push(r);
    }
    let total = |r: &[FrameResult]| r.iter().map(|f| f.estimate.cost).sum::<f64>();
    let best = (0..results.len())
        .min_by(|&a, &b| total(&results[a]).total_cmp(&total(&results[b])))
        .unwrap_or(0);
    let mut out = std::mem::take(&mut results[best]);
    count_work(&mut out, &results);
    Ok(Probe {
        tracker: trackers.swap_remove(best),
        frames: out,
        turned: best >= k && best < k + turned_count,
        twin: best >= k + turned_count,
    })
}

/// A hypothesis of the probe that starts elsewhere than the tracker `t` whose first-frame
/// estimate is `e`: a copy of `t` set to the state `x`, stepped on the `first` observation
/// on its own random stream (seeded from `e`'s cost and `salt`, so that the other
/// hypotheses' draws are those of a probe without it); its result starts a segment.
fn alternative_start<'a>(
    t: &Tracker<'a>,
    e: &Estimate,
    x: &[f64],
    salt: u64,
    first: &Observation,
) -> Result<
    (
        Tracker<'a>,
        rand_xoshiro::Xoshiro256PlusPlus,
        Vec<FrameResult>,
    ),
    EstimateError,
> {
    let mut own = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(e.cost.to_bits() ^ salt);
    let mut h = t.clone();
    h.set_state([x[0], x[1], x[2]], &x[3..]);
    let mut f = h.step(first, &mut own)?;
    f.reinit = true;
    Ok((h, own, vec![f]))
}

/// What [`probe_hypotheses`] keeps.
#[derive(Debug, Clone)]
pub struct Probe<'a> {
    /// The winning tracker, ready for the frame after the probe frames.
    pub tracker: Tracker<'a>,
    /// Its results on the probe frames (with every hypothesis's work counted).
    pub frames: Vec<FrameResult>,
    /// Whether the winner started from a first-frame estimate turned by 180°.
    pub turned: bool,
    /// Whether the winner started from the depth twin of a first-frame estimate.
    pub twin: bool,
}

/// Mixed into the seed of a turned hypothesis's random stream.
const TURNED_STREAM: u64 = 0x7475_726e_6564;
/// Mixed into the seed of a depth-twin hypothesis's random stream.
const TWIN_STREAM: u64 = 0x7477_696e_7374;
/// Mixed into the seeds of the further independent tracks (ASCII "track").
const TRACK_STREAM: u64 = 0x74_7261_636b;

/// Adds the evaluations and time that the discarded `others` spent on each frame to the kept
/// `frames` (the kept run itself must have been taken out of `others`), so that evaluations
/// per frame and frames per second count all the work.
fn count_work(frames: &mut [FrameResult], others: &[Vec<FrameResult>]) {
    for (f, frame) in frames.iter_mut().enumerate() {
        for other in others.iter().filter_map(|r| r.get(f)) {
            frame.estimate.evaluations += other.estimate.evaluations;
            frame.millis += other.millis;
        }
    }
}

/// The training frames whose poses the tracker scans each frame
/// ([`TrackParams::scan_spacing_deg`]), by farthest-point sampling of the training
/// coordinates, in the order chosen: the first is the frame nearest the mean pose (the
/// origin of the coordinates), each next one the frame farthest from all chosen so far
/// (ties to the earlier frame), until every training frame lies within `spacing_deg` of a
/// chosen one. Distances are Euclidean in the coordinates, which is the distance of the
/// reconstructed joint vectors in degrees, since `U_m` is orthonormal. A spacing of 0 (or
/// not a positive number) gives no poses: the scan is off.
///
/// Why not every n-th frame, as before session 14: a training trial repeats its gait cycle
/// (07_01 holds about 2.4 cycles), so evenly spaced frames score nearly the same poses
/// several times, and a model learned from many trials scanned hundreds of poses per
/// frame (every 8th frame: 800–1,600 evaluations per frame with the two-subject models).
/// Farthest points cover the motion once, at a spacing that does not depend on the
/// training set's length. The default 22° gives 07_01 and 09_02 about 20 poses each, and
/// the two-subject models of `experiment table4 --models multi-subject` about 80 and 40.
///
/// ```
/// # use haga::mocap::{Motion, Skeleton};
/// # use haga::subspace::{SubspaceParams, TrainingSet};
/// # use rand::SeedableRng;
/// # let d = haga::data::locate_data(None)?;
/// # let s = Skeleton::from_asf_file(d.join("cmu/07.asf"))?;
/// # let m = Motion::from_amc_file(d.join("cmu/07_01.amc"), &s)?;
/// # let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
/// let sub = SubspaceParams::default().fit(&[TrainingSet::whole("07_01", &s, &m)], &mut rng)?;
/// let coarse = haga::track::scan_poses(&sub, 40.0);
/// let fine = haga::track::scan_poses(&sub, 20.0);
/// assert!(!coarse.is_empty() && coarse.len() < fine.len());
/// assert_eq!(fine[..coarse.len()], coarse[..]); // the same order, stopped later
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn scan_poses(subspace: &MotionSubspace, spacing_deg: f64) -> Vec<usize> {
    let coords = &subspace.coords;
    if coords.is_empty() || spacing_deg.is_nan() || spacing_deg <= 0.0 {
        return Vec::new();
    }
    let dist2 = crate::subspace::dist2;
    let origin = vec![0.0; subspace.dim()];
    let first = (0..coords.len())
        .min_by(|&a, &b| dist2(&coords[a], &origin).total_cmp(&dist2(&coords[b], &origin)))
        .unwrap_or(0);
    let mut chosen = vec![first];
    // Each frame's squared distance to the nearest chosen frame.
    let mut nearest: Vec<f64> = coords.iter().map(|c| dist2(c, &coords[first])).collect();
    let limit = spacing_deg * spacing_deg;
    loop {
        let mut next = 0;
        for (i, d) in nearest.iter().enumerate() {
            if *d > nearest[next] {
                next = i;
            }
        }
        // Also ends on NaN coordinates.
        if nearest[next].is_nan() || nearest[next] <= limit {
            return chosen;
        }
        chosen.push(next);
        for (d, c) in nearest.iter_mut().zip(coords) {
            *d = d.min(dist2(c, &coords[next]));
        }
    }
}

/// Root-mean-square frame-to-frame change of each coordinate over consecutive training
/// frames, and the training frame rate.
fn coordinate_speed(subspace: &MotionSubspace) -> (Vec<f64>, f64) {
    let m = subspace.dim();
    let mut sum = vec![0.0; m];
    let mut n = 0usize;
    for i in 1..subspace.coords.len() {
        if subspace.follows(i, i - 1, 1) {
            for (k, s) in sum.iter_mut().enumerate() {
                let d = subspace.coords[i][k] - subspace.coords[i - 1][k];
                *s += d * d;
            }
            n += 1;
        }
    }
    let rate = subspace
        .sources
        .first()
        .map_or(crate::mocap::CMU_FRAME_RATE, |s| s.frame_rate);
    if n == 0 {
        // No consecutive frames: fall back to a tenth of each coordinate's spread.
        return (subspace.coord_std.iter().map(|s| 0.1 * s).collect(), rate);
    }
    (sum.iter().map(|s| (s / n as f64).sqrt()).collect(), rate)
}

use crate::optim::standard_normal as normal;

/// Table 2's operator `op` on a standard-normal vector; mutations draw fresh N(0, 1) genes.
fn evolve<R: Rng + ?Sized>(op: usize, z: &mut [f64], rng: &mut R) {
    let n = z.len();
    match op {
        0..=2 => crate::optim::apply_operator(op, z, crate::optim::Mutation::Uniform, rng),
        3 => {
            let k = rng.random_range(0..n);
            z[k] = normal(rng);
        }
        _ => {
            let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
            for g in &mut z[a.min(b)..=a.max(b)] {
                *g = normal(rng);
            }
        }
    }
}

impl<'a> Tracker<'a> {
    /// A tracker in `subspace`.
    pub fn new(subspace: &'a MotionSubspace, params: TrackParams) -> Result<Self, EstimateError> {
        params.check()?;
        let (speed, rate) = coordinate_speed(subspace);
        let ratio = rate / params.frame_rate;
        let g = 30.0 / params.frame_rate;
        let mut step: Vec<f64> = params.global_step_deg.iter().map(|s| s * g).collect();
        step.extend(speed.iter().map(|v| params.coord_step * v * ratio));
        let scan = scan_poses(subspace, params.scan_spacing_deg);
        Ok(Self {
            subspace,
            space: pose_space(subspace, &params.init),
            twins: Twins::new(&subspace.skeleton)?,
            params,
            step,
            state: None,
            previous: None,
            recent: Vec::new(),
            flip_streak: 0,
            pool: std::cell::RefCell::new(Vec::new()),
            frames_ahead: (ratio.round() as usize).max(1),
            prediction: None,
            reversed: false,
            scan,
        })
    }

    /// Declares that the frames arrive in reverse time order (a backward pass): the
    /// training-motion prediction then steps the training sequence backwards.
    pub fn set_reversed(&mut self, reversed: bool) {
        self.reversed = reversed;
    }

    /// Sets the state (e.g. a manual initialisation): heading `[yaw, pitch, roll]` and
    /// subspace coordinates; the velocity is forgotten.
    pub fn set_state(&mut self, heading: [f64; 3], coords: &[f64]) {
        let mut x = heading.to_vec();
        x.extend_from_slice(coords);
        x.resize(3 + self.subspace.dim(), 0.0);
        self.clamp(&mut x);
        self.state = Some(x);
        self.previous = None;
        self.flip_streak = 0;
    }

    /// The diagonal of the step matrix `C`.
    pub fn step_lengths(&self) -> &[f64] {
        &self.step
    }

    /// Keeps a state inside the search space (yaw wrapped to (−180°, 180°]).
    fn clamp(&self, x: &mut [f64]) {
        x[0] = 180.0 - (180.0 - x[0]).rem_euclid(360.0);
        x[1] = x[1].clamp(-self.space.pitch_deg, self.space.pitch_deg);
        x[2] = x[2].clamp(-self.space.roll_deg, self.space.roll_deg);
        for (k, v) in x[3..].iter_mut().enumerate() {
            *v = v.clamp(self.space.xs_lo[k], self.space.xs_hi[k]);
        }
    }

    fn state_of(e: &Estimate) -> Vec<f64> {
        let mut x = e.heading.to_vec();
        x.extend_from_slice(&e.coords);
        x
    }

    fn estimate_of(&self, x: &[f64], cost: f64, evaluations: usize) -> Estimate {
        Estimate::of_state(
            self.subspace,
            [x[0], x[1], x[2]],
            x[3..].to_vec(),
            cost,
            evaluations,
        )
    }

    /// The depth twin of a state, projected back onto the subspace.
    fn twin_state(&self, x: &[f64]) -> Vec<f64> {
        let joints = self.subspace.reconstruct(&x[3..]);
        let mut mirrored = vec![0.0; joints.len()];
        self.twins.mirror_joints(&joints, &mut mirrored);
        let mut t = self.twins.twin_heading([x[0], x[1], x[2]]).to_vec();
        t.extend(self.subspace.project(&mirrored));
        self.clamp(&mut t);
        t
    }

    /// Exact costs of states, in parallel ([`Tracker::costs_within`] without limits).
    fn costs(&self, fitness: &Fitness, states: &[Vec<f64>]) -> Vec<f64> {
        self.costs_within(fitness, states, &vec![f64::INFINITY; states.len()])
    }

    /// [`Tracker::costs`], where state `i` only needs its exact cost if that is at most
    /// `limits[i]`: above it the matching stops early and returns a value above the limit
    /// ([`Fitness::cost_subspace_within`]). Every caller passes limits beyond which a state
    /// can change nothing, so results equal those of exact costs.
    ///
    /// Each state is its own task (early stopping makes their times uneven, so fixed chunks
    /// would leave a core idle); a task borrows one of the long-lived buffers (fresh buffers
    /// per evaluation would cost more than the evaluation) from a shared free list and
    /// returns it.
    fn costs_within(&self, fitness: &Fitness, states: &[Vec<f64>], limits: &[f64]) -> Vec<f64> {
        let mut pool = self.pool.borrow_mut();
        let workers = rayon::current_num_threads().max(1);
        if pool.len() < workers {
            pool.resize_with(workers, FitnessBuffers::default);
        }
        let score = |x: &[f64], limit: f64, buf: &mut FitnessBuffers| {
            fitness
                .cost_subspace_within(root_of_heading([x[0], x[1], x[2]]), &x[3..], limit, buf)
                .unwrap_or(f64::INFINITY)
        };
        if states.len() == 1 {
            let buf = &mut pool[0];
            return vec![score(&states[0], limits[0], buf)];
        }
        let free = std::sync::Mutex::new(std::mem::take(&mut *pool));
        let out = states
            .par_iter()
            .zip(limits)
            .with_max_len(1)
            .map(|(x, &limit)| {
                let mut buf = free
                    .lock()
                    .ok()
                    .and_then(|mut f| f.pop())
                    .unwrap_or_default();
                let c = score(x, limit, &mut buf);
                if let Ok(mut f) = free.lock() {
                    f.push(buf);
                }
                c
            })
            .collect();
        *pool = free.into_inner().unwrap_or_else(|e| e.into_inner());
        out
    }

    /// The cost limit beyond which a state with temporal-prior penalty `penalty` cannot
    /// reach a selection value of `threshold` (cost + penalty); a small margin keeps
    /// rounding from ever deciding a comparison differently from the exact cost.
    fn limit_for(threshold: f64, penalty: f64) -> f64 {
        threshold - penalty + 1e-9 * (1.0 + threshold.abs())
    }

    /// The temporal prior's penalty of a state: `temporal_prior ×` the mean squared
    /// distance from this frame's prediction in step-length units (0 without a prediction).
    fn penalty(&self, x: &[f64]) -> f64 {
        let w = self.params.temporal_prior;
        match (&self.prediction, w > 0.0) {
            (Some(pred), true) => {
                let s: f64 = x
                    .iter()
                    .zip(pred)
                    .zip(&self.step)
                    .enumerate()
                    .map(|(k, ((a, b), st))| {
                        let d = if k == 0 { wrap_deg(a - b) } else { a - b };
                        (d / st.max(1e-9)).powi(2)
                    })
                    .sum();
                w * s / x.len().max(1) as f64
            }
            _ => 0.0,
        }
    }

    /// The training motion's change of the coordinates over one sequence frame, from the
    /// training frame nearest to `coords` (distances in units of each coordinate's spread).
    fn training_step(&self, coords: &[f64]) -> Option<Vec<f64>> {
        let sub = self.subspace;
        let r = self.frames_ahead;
        let mut best: Option<(f64, usize)> = None;
        for (i, c) in sub.coords.iter().enumerate() {
            // Forward in time: the frame r later; reversed: r earlier.
            let j = if self.reversed {
                match i.checked_sub(r) {
                    Some(j) => j,
                    None => continue,
                }
            } else {
                i + r
            };
            if !sub.follows(i.max(j), i.min(j), r) {
                continue;
            }
            let d: f64 = c
                .iter()
                .zip(coords)
                .zip(&sub.coord_std)
                .map(|((a, b), s)| ((a - b) / s.max(1e-9)).powi(2))
                .sum();
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        }
        let (_, i) = best?;
        let j = if self.reversed { i - r } else { i + r };
        Some(
            sub.coords[j]
                .iter()
                .zip(&sub.coords[i])
                .map(|(a, b)| a - b)
                .collect(),
        )
    }

    /// Squared joint-space distance of two states' poses.
    fn joint_distance(&self, a: &[f64], b: &[f64]) -> f64 {
        let (ja, jb) = (
            self.subspace.reconstruct(&a[3..]),
            self.subspace.reconstruct(&b[3..]),
        );
        let dg: f64 = (0..3)
            .map(|k| {
                let d = wrap_deg(a[k] - b[k]);
                d * d
            })
            .sum();
        dg + ja
            .iter()
            .zip(&jb)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
    }

    /// Runs HAGA on a frame; returns the state (the HAGA pose or its twin, whichever is
    /// closer to `near`), its cost and the evaluations used.
    fn initialise<R: Rng + ?Sized>(
        &self,
        fitness: &Fitness,
        observation: &Observation,
        near: Option<&[f64]>,
        rng: &mut R,
    ) -> Result<(Vec<f64>, f64, usize), EstimateError> {
        let e = estimate(self.subspace, observation, &self.params.init, rng)?;
        let x = Self::state_of(&e);
        let Some(near) = near else {
            return Ok((x, e.cost, e.evaluations));
        };
        let t = self.twin_state(&x);
        if self.joint_distance(&t, near) < self.joint_distance(&x, near) {
            let c = self.costs(fitness, std::slice::from_ref(&t))[0];
            Ok((t, c, e.evaluations + 1))
        } else {
            Ok((x, e.cost, e.evaluations))
        }
    }

    /// One (μ/μ, λ) iteration around `centre` (whose cost is `centre_cost`, ∞ if unknown)
    /// with the step matrix scaled by `scale`: steps 2–6 of §5.1. Returns the new state, its
    /// cost and the evaluations used.
    fn es_iteration<R: Rng + ?Sized>(
        &self,
        fitness: &Fitness,
        centre: &[f64],
        centre_cost: f64,
        scale: f64,
        rng: &mut R,
    ) -> (Vec<f64>, f64, usize) {
        let p = &self.params;
        let n = centre.len();
        let to_state = |z: &[f64]| {
            let mut x: Vec<f64> = centre
                .iter()
                .zip(&self.step)
                .zip(z)
                .map(|((c, s), z)| c + scale * s * z)
                .collect();
            self.clamp(&mut x);
            x
        };
        // Steps 2–3: λ standard-normal vectors; the centre itself is candidate 0 (evaluated
        // only when its cost is unknown).
        let mut zs: Vec<Vec<f64>> = (0..p.lambda)
            .map(|i| {
                if i == 0 {
                    vec![0.0; n]
                } else {
                    let w = if rng.random::<f64>() < p.wide_fraction {
                        p.wide_factor
                    } else {
                        1.0
                    };
                    (0..n).map(|_| w * normal(rng)).collect()
                }
            })
            .collect();
        let known = centre_cost.is_finite();
        // Selection uses the cost plus the temporal prior; the pure cost is reported.
        let states: Vec<Vec<f64>> = zs.iter().map(|z| to_state(z)).collect();
        let mut costs = self.costs(fitness, &states[usize::from(known)..]);
        if known {
            costs.insert(0, centre_cost);
        }
        let mut costs: Vec<(f64, f64)> = costs
            .into_iter()
            .zip(&states)
            .map(|(c, x)| (c + self.penalty(x), c))
            .collect();
        let mut evals = zs.len() - usize::from(known);
        let mut seen: Vec<((f64, f64), Vec<f64>)> =
            costs.iter().copied().zip(zs.iter().cloned()).collect();
        // Step 4: AGA evolution of the z vectors.
        let mut sel: Vec<f64> = Vec::with_capacity(seen.len() + p.generations * zs.len());
        for g in 0..p.generations {
            let children: Vec<Vec<f64>> = zs
                .iter()
                .map(|z| {
                    let mut c = z.clone();
                    evolve(g % 5, &mut c, rng);
                    c
                })
                .collect();
            let states: Vec<Vec<f64>> = children.iter().map(|z| to_state(z)).collect();
            let penalties: Vec<f64> = states.iter().map(|x| self.penalty(x)).collect();
            // A child matters only if it can replace its parent or join the μ best seen so
            // far (steps 5–6): its exact cost is needed only below that threshold.
            sel.clear();
            sel.extend(seen.iter().map(|s| s.0.0));
            let mu_best = if sel.len() >= p.mu {
                *sel.select_nth_unstable_by(p.mu - 1, f64::total_cmp).1
            } else {
                f64::INFINITY
            };
            let limits: Vec<f64> = costs
                .iter()
                .zip(&penalties)
                .map(|(parent, &pen)| Self::limit_for(parent.0.max(mu_best), pen))
                .collect();
            let cc = self.costs_within(fitness, &states, &limits);
            evals += children.len();
            for (i, ((child, c), pen)) in children.into_iter().zip(cc).zip(penalties).enumerate() {
                let c = (c + pen, c);
                seen.push((c, child.clone()));
                if c.0 <= costs[i].0 {
                    costs[i] = c;
                    zs[i] = child;
                }
            }
        }
        // Steps 5–6: the μ best vectors give the progress vector (Eqs. 13–14).
        seen.sort_by(|a, b| a.0.0.total_cmp(&b.0.0));
        let mut progress = vec![0.0; n];
        for (_, z) in seen.iter().take(p.mu) {
            for (a, b) in progress.iter_mut().zip(z) {
                *a += b / p.mu as f64;
            }
        }
        let recombinant = to_state(&progress);
        let pen = self.penalty(&recombinant);
        let limit = Self::limit_for(seen[0].0.0, pen);
        let rc = self.costs_within(fitness, std::slice::from_ref(&recombinant), &[limit])[0];
        evals += 1;
        if rc + pen <= seen[0].0.0 {
            (recombinant, rc, evals)
        } else {
            (to_state(&seen[0].1), seen[0].0.1, evals)
        }
    }

    /// Tracks one more frame.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        observation: &Observation,
        rng: &mut R,
    ) -> Result<FrameResult, EstimateError> {
        let start = std::time::Instant::now();
        let fitness = Fitness::new(self.subspace, observation, self.params.init.fitness);
        let p = &self.params;
        let Some(state) = self.state.clone() else {
            let (x, cost, evals) = self.initialise(&fitness, observation, None, rng)?;
            return Ok(self.finish(x, cost, evals, start, true, false));
        };
        // Prediction.
        let mut centre = state.clone();
        if let Some(prev) = &self.previous {
            for (k, c) in centre.iter_mut().enumerate() {
                let mut d = state[k] - prev[k];
                if k == 0 {
                    d = wrap_deg(d);
                }
                if k < 3 || p.motion_prior == 0.0 {
                    *c += p.momentum * d;
                }
            }
        }
        if p.motion_prior > 0.0
            && let Some(delta) = self.training_step(&state[3..])
        {
            for (c, d) in centre[3..].iter_mut().zip(delta) {
                *c += p.motion_prior * d;
            }
        }
        self.clamp(&mut centre);
        self.prediction = Some(centre.clone());
        let (mut cost, mut evals) = (f64::INFINITY, 0);
        if !self.scan.is_empty() {
            // Training poses at the predicted heading, to recover from a drifted track.
            // The centre first: a training pose matters only if it beats the centre.
            let mut states = vec![centre.clone()];
            for &i in &self.scan {
                let mut x = centre[..3].to_vec();
                x.extend_from_slice(&self.subspace.coords[i]);
                states.push(x);
            }
            let penalties: Vec<f64> = states.iter().map(|x| self.penalty(x)).collect();
            let mut c = self.costs(&fitness, &states[..1]);
            let centre_sel = c[0] + penalties[0];
            let limits: Vec<f64> = penalties[1..]
                .iter()
                .map(|&pen| Self::limit_for(centre_sel, pen))
                .collect();
            c.extend(self.costs_within(&fitness, &states[1..], &limits));
            evals += states.len();
            let (i, _) = c
                .iter()
                .zip(&penalties)
                .map(|(c, pen)| c + pen)
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map_or((0, f64::INFINITY), |(i, c)| (i, c));
            let best = c.get(i).copied().unwrap_or(f64::INFINITY);
            centre = states.swap_remove(i);
            cost = best;
        }
        let mut x = centre;
        let mut scale = 1.0;
        for _ in 0..p.iterations {
            let (nx, nc, ne) = self.es_iteration(&fitness, &x, cost, scale, rng);
            x = nx;
            cost = nc;
            evals += ne;
            scale *= p.shrink;
        }
        // Lost track?
        let mut reinit = false;
        if self.recent.len() >= 3 && p.reinit_factor.is_finite() {
            let mut r = self.recent.clone();
            r.sort_by(f64::total_cmp);
            let median = r[r.len() / 2];
            if cost > p.reinit_factor * median {
                let (hx, hc, he) = self.initialise(&fitness, observation, Some(&state), rng)?;
                evals += he;
                reinit = true;
                if hc < cost {
                    x = hx;
                    cost = hc;
                }
            }
        }
        // Left–right flip?
        let mut flipped = false;
        if p.flip_margin.is_finite() {
            let t = self.twin_state(&x);
            let threshold = cost * (1.0 - p.flip_margin);
            let limit = Self::limit_for(threshold, 0.0);
            let tc = self.costs_within(&fitness, std::slice::from_ref(&t), &[limit])[0];
            evals += 1;
            if flip_now(&mut self.flip_streak, tc < threshold, p.flip_frames) {
                x = t;
                cost = tc;
                flipped = true;
            }
        }
        Ok(self.finish(x, cost, evals, start, reinit, flipped))
    }

    fn finish(
        &mut self,
        x: Vec<f64>,
        cost: f64,
        evaluations: usize,
        start: std::time::Instant,
        reinit: bool,
        flipped: bool,
    ) -> FrameResult {
        let estimate = self.estimate_of(&x, cost, evaluations);
        // After a jump (re-initialisation, flip) the velocity is unknown.
        self.previous = if reinit || flipped {
            None
        } else {
            self.state.take()
        };
        self.state = Some(x);
        if cost.is_finite() {
            self.recent.push(cost);
            let w = self.params.reinit_window.max(1);
            if self.recent.len() > w {
                self.recent.remove(0);
            }
        }
        FrameResult {
            estimate,
            millis: start.elapsed().as_secs_f64() * 1e3,
            reinit,
            flipped,
            mirrored: false,
            observed: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn evolve_keeps_length_and_changes_something() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(2);
        for op in 0..5 {
            let z0: Vec<f64> = (0..8).map(|i| i as f64).collect();
            let mut changed = false;
            for _ in 0..20 {
                let mut z = z0.clone();
                evolve(op, &mut z, &mut rng);
                assert_eq!(z.len(), 8);
                changed |= z != z0;
            }
            assert!(changed, "operator {op} never changed the vector");
        }
    }

    /// The 07_01 walking subspace and the observations of `frames` of 07_01 (every 4th frame,
    /// side view, noise 1).
    fn walk_observations(
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        frames: std::ops::Range<usize>,
    ) -> (MotionSubspace, Vec<Observation>) {
        let (sub, obs, _) = walk_sequence(rng, frames);
        (sub, obs)
    }

    /// [`walk_observations`] with the rendered sequence (for its truth).
    fn walk_sequence(
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        frames: std::ops::Range<usize>,
    ) -> (MotionSubspace, Vec<Observation>, crate::synthetic::Sequence) {
        walk_sequence_at(rng, frames, Default::default())
    }

    fn walk_sequence_at(
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        frames: std::ops::Range<usize>,
        view: crate::render::silhouette::ViewParams,
    ) -> (MotionSubspace, Vec<Observation>, crate::synthetic::Sequence) {
        let (s, m, sub) = crate::test_support::walking_07_01(rng);
        let params = crate::synthetic::SequenceParams {
            frames: Some(frames),
            view,
            ..Default::default()
        };
        let seq = crate::synthetic::render_sequence(&s, &m, &params).unwrap();
        let obs = seq
            .masks
            .iter()
            .map(|k| Observation::from_mask(k, &crate::shape::ObserveParams::default()).unwrap())
            .collect();
        (sub, obs, seq)
    }

    /// [`walk_sequence_at`] at a 45° view, with the tracker state of the true first pose
    /// (its heading and its projection onto the subspace).
    fn walk_at_45_with_true_start(
        rng: &mut rand_xoshiro::Xoshiro256PlusPlus,
        frames: std::ops::Range<usize>,
    ) -> (MotionSubspace, Vec<Observation>, Vec<f64>) {
        let view = crate::render::silhouette::ViewParams {
            yaw_deg: 45.0,
            ..Default::default()
        };
        let (sub, obs, seq) = walk_sequence_at(rng, frames, view);
        let truth = &seq.truth_camera[0];
        let mut x = crate::optim::pose::heading_of_root(truth.root_rotation).to_vec();
        x.extend(sub.project(&truth.joints));
        (sub, obs, x)
    }

    /// The default tracker with a small initialisation (200 evaluations, one restart) and
    /// one track (the independent tracks have their own test).
    fn quick_params() -> TrackParams {
        let mut p = TrackParams::default();
        p.init.budget = 200;
        p.init.restarts = 1;
        p.tracks = 1;
        p
    }

    #[test]
    fn competing_hypotheses_return_every_frame_and_count_all_work() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (sub, obs) = walk_observations(&mut rng, 0..16);
        let mut p = quick_params();
        p.passes = 1;
        // The turned start has its own test (below).
        p.turned_start = false;
        let single = track_sequence(&sub, &p, &obs, &mut rng, |_| {}).unwrap();
        p.hypotheses = 3;
        p.probe_frames = 2;
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let multi = track_sequence(&sub, &p, &obs, &mut rng, |_| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        let calls = calls.into_inner();
        assert_eq!((single.len(), multi.len(), calls), (4, 4, 4));
        // The first frame's evaluations include all three initialisations.
        assert_eq!(
            multi[0].estimate.evaluations,
            3 * single[0].estimate.evaluations
        );
        assert!(multi.iter().all(|f| f.estimate.cost.is_finite()));
    }

    #[test]
    fn the_twin_pass_replaces_a_track_only_when_it_sums_lower_by_the_tie_margin() {
        // At 45°, one pass from the true first pose and one from its depth twin, each with
        // its backward pass, stand for combined tracks in either basin. The twin check must
        // return the track it was given (its own work counted on the frames) unless its pass
        // sums lower by more than the tie margin, and then return a cheaper track.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (sub, obs, x) = walk_at_45_with_true_start(&mut rng, 0..24);
        let p = TrackParams {
            twin_pass: true,
            ..quick_params()
        };
        let twin = Tracker::new(&sub, p.clone()).unwrap().twin_state(&x);
        let mut won = 0;
        for start in [&x, &twin] {
            let mut r = rng.clone();
            // Tracked without flips or the training-pose scan, so that a start in the twin's
            // basin stays there.
            let stay = TrackParams {
                flip_margin: f64::INFINITY,
                scan_spacing_deg: 0.0,
                ..p.clone()
            };
            let mut t = Tracker::new(&sub, stay.clone()).unwrap();
            t.set_state([start[0], start[1], start[2]], &start[3..]);
            let first: Vec<FrameResult> = obs.iter().map(|o| t.step(o, &mut r).unwrap()).collect();
            let combined = further_passes(&sub, &stay, &obs, first, &mut r, |_| {}).unwrap();
            assert!(combined.twin_pass.is_none() && !combined.twin_won);
            let calls = std::sync::atomic::AtomicUsize::new(0);
            let checked = twin_pass(&sub, &p, &obs, combined.clone(), &mut r, |_| {
                calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            })
            .unwrap();
            let pass = checked.twin_pass.clone().expect("the twin pass ran");
            let evals = |m: &MultiPass| {
                m.frames
                    .iter()
                    .map(|f| f.estimate.evaluations)
                    .sum::<usize>()
            };
            let calls = calls.into_inner();
            if checked.twin_won {
                won += 1;
                assert!(pass.summed_cost < combined.kept_cost() * (1.0 - p.tie_margin));
                assert!(checked.kept_cost() <= pass.summed_cost);
                assert_eq!(calls, obs.len() * p.passes);
                assert!(evals(&checked) > evals(&combined) + pass.evaluations);
            } else {
                assert!(pass.summed_cost >= combined.kept_cost() * (1.0 - p.tie_margin));
                assert_eq!(calls, obs.len());
                let same = checked
                    .frames
                    .iter()
                    .zip(&combined.frames)
                    .all(|(a, b)| a.estimate.coords == b.estimate.coords);
                assert!(same, "a losing twin pass changed the track");
                assert_eq!(evals(&checked), evals(&combined) + pass.evaluations);
            }
        }
        // From the twin's basin, the pass from its twin (the true basin) sums lower.
        assert!(won >= 1, "the twin pass never won");
        assert!(!TrackParams::paper().twin_pass);
    }

    #[test]
    fn the_approach_cue_is_the_log_change_of_the_silhouettes_scale() {
        // Ellipses (a person-like 1 : 3 outline) whose size changes by a constant factor per
        // frame: the cue is the log ratio of the last frame's scale to the first's.
        let masks = |n: usize, ratio: f64| -> Vec<Observation> {
            (0..n)
                .map(|t| {
                    let k = ratio.powf(t as f64 / (n - 1) as f64);
                    let (a, b) = (12.0 * k, 36.0 * k);
                    let img = image::GrayImage::from_fn(200, 240, |x, y| {
                        let (dx, dy) = ((f64::from(x) - 100.0) / a, (f64::from(y) - 120.0) / b);
                        image::Luma([if dx * dx + dy * dy <= 1.0 { 255 } else { 0 }])
                    });
                    Observation::from_mask(&img, &crate::shape::ObserveParams::default()).unwrap()
                })
                .collect()
        };
        for ratio in [2.0f64, 1.25, 1.0, 0.6] {
            let cue = approach_cue(&masks(12, ratio)).unwrap();
            assert!((cue - ratio.ln()).abs() < 0.02, "ratio {ratio}: cue {cue}");
        }
        assert_eq!(approach_cue(&masks(2, 1.0)[..1]), None);
        // A silhouette that only pulses (as with a camera that follows the person) does not
        // reach the threshold.
        let pulsing: Vec<Observation> = (0..30)
            .map(|t| {
                let k = 1.0 + 0.15 * (t as f64 * 0.9).sin();
                let img = image::GrayImage::from_fn(200, 240, |x, y| {
                    let (dx, dy) = (
                        (f64::from(x) - 100.0) / (12.0 * k),
                        (f64::from(y) - 120.0) / 36.0,
                    );
                    image::Luma([if dx * dx + dy * dy <= 1.0 { 255 } else { 0 }])
                });
                Observation::from_mask(&img, &crate::shape::ObserveParams::default()).unwrap()
            })
            .collect();
        assert!(approach_cue(&pulsing).unwrap().abs() < APPROACH_MIN_LOG_SCALE / 4.0);
    }

    #[test]
    fn the_approach_check_writes_the_reading_that_faces_the_way_of_travel() {
        // A fixed camera in front of the person (view 0°): the silhouette grows as they come
        // nearer. Tracks started from the true first pose and from its depth twin (facing
        // away, the same outline up to perspective), each kept in its basin, stand for
        // combined tracks facing either way. With a tie margin of 50 % the cost alone never
        // lets the twin pass win, so only the approach check can: it must replace the track
        // facing away by its twin's pass, which faces the camera, and must not even run the
        // pass for the track facing the camera.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let view = crate::render::silhouette::ViewParams {
            yaw_deg: 0.0,
            follow: false,
            ..Default::default()
        };
        let (sub, obs, seq) = walk_sequence_at(&mut rng, 0..160, view);
        let cue = approach_cue(&obs).unwrap();
        assert!(cue > APPROACH_MIN_LOG_SCALE, "cue {cue}");
        let truth = &seq.truth_camera[0];
        let mut x = crate::optim::pose::heading_of_root(truth.root_rotation).to_vec();
        x.extend(sub.project(&truth.joints));
        let p = TrackParams {
            tie_margin: 0.5,
            ..quick_params()
        };
        let off = TrackParams {
            approach_check: false,
            ..p.clone()
        };
        let twin = Tracker::new(&sub, p.clone()).unwrap().twin_state(&x);
        let stay = TrackParams {
            flip_margin: f64::INFINITY,
            scan_spacing_deg: 0.0,
            ..p.clone()
        };
        let mut both = Vec::new();
        for (start, faces) in [(&twin, -1.0), (&x, 1.0)] {
            let mut t = Tracker::new(&sub, stay.clone()).unwrap();
            t.set_state([start[0], start[1], start[2]], &start[3..]);
            let first: Vec<FrameResult> =
                obs.iter().map(|o| t.step(o, &mut rng).unwrap()).collect();
            let combined = further_passes(&sub, &stay, &obs, first, &mut rng, |_| {}).unwrap();
            assert!(
                facing_camera(&combined.frames) * faces > 0.0,
                "a start changed sides"
            );
            let checked =
                twin_pass(&sub, &p, &obs, combined.clone(), &mut rng.clone(), |_| {}).unwrap();
            let a = checked.approach.expect("the approach check applied");
            assert!((a.log_scale_change - cue).abs() < 1e-12);
            assert_eq!(a.agreed, faces > 0.0);
            if a.agreed {
                assert!(checked.twin_pass.is_none() && !checked.twin_won);
            } else {
                assert!(
                    checked.twin_won,
                    "the pass facing the camera was not written"
                );
                assert!(facing_camera(&checked.frames) > 0.0);
                assert!(checked.kept_cost() < combined.kept_cost() * (1.0 + APPROACH_COST_MARGIN));
            }
            // Off, nothing is recorded, the pass runs (the twin heads 180° away) and the
            // cost alone decides.
            let plain = twin_pass(&sub, &off, &obs, combined.clone(), &mut rng, |_| {}).unwrap();
            assert!(plain.approach.is_none() && !plain.twin_won);
            assert!(plain.twin_pass.is_some());
            both.push(combined);
        }
        // As independent tracks, the one facing away made 5 % cheaper and chosen by cost alone
        // (tie margin 0): with the check the one facing the camera is chosen instead (it costs
        // at most 10 % more), without it the cheaper.
        let toward = both[1].kept_cost();
        let away = &mut both[0];
        let k = away.chosen;
        away.passes[k].summed_cost = 0.95 * toward;
        let cheapest = TrackParams {
            tie_margin: 0.0,
            ..p.clone()
        };
        let with = combine_tracks(&sub, &cheapest, &obs, both.clone()).unwrap();
        assert_eq!(with.chosen_track, 1);
        assert!(facing_camera(&with.frames) > 0.0);
        let without = TrackParams {
            approach_check: false,
            ..cheapest
        };
        assert_eq!(
            combine_tracks(&sub, &without, &obs, both)
                .unwrap()
                .chosen_track,
            0
        );
        assert!(!TrackParams::paper().approach_check);
    }

    #[test]
    fn the_twin_start_keeps_the_cheaper_of_a_start_and_its_depth_twin() {
        // At 45°, start at the depth twin of the true first pose, so that the twin
        // hypothesis starts at (the subspace's nearest pose to) the truth. Which basin sums
        // lower over the probe is the fitness's call (on these frames of the training walk
        // it is the start's); the mechanism must keep the cheaper, leave a probe it loses
        // bit-identical to one without it, and count its work.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (sub, obs, x) = walk_at_45_with_true_start(&mut rng, 0..40);
        let with = TrackParams {
            turned_start: false,
            twin_start: true,
            ..quick_params()
        };
        let without = TrackParams {
            twin_start: false,
            ..with.clone()
        };
        let total = |p: &Probe| p.frames.iter().map(|f| f.estimate.cost).sum::<f64>();
        let run = |params: &TrackParams, start: &[f64]| {
            let mut r = rng.clone();
            let mut t = Tracker::new(&sub, params.clone()).unwrap();
            t.set_state([start[0], start[1], start[2]], &start[3..]);
            let first = t.step(&obs[0], &mut r).unwrap();
            let own = first.estimate.evaluations;
            let p = probe_started(vec![t], vec![vec![first]], params, &obs[..10], &mut r).unwrap();
            (p, own)
        };
        let probe_twin = Tracker::new(&sub, with.clone()).unwrap().twin_state(&x);
        let off = wrap_deg(probe_twin[0] - x[0]).abs();
        assert!(off > 45.0, "the twin is only {off:.1}° off in yaw");
        for start in [&probe_twin, &x] {
            let (a, own) = run(&without, start);
            let (b, _) = run(&with, start);
            assert!(!a.twin && !b.turned);
            assert!(total(&b) <= total(&a));
            let same = a
                .frames
                .iter()
                .zip(&b.frames)
                .all(|(p, q)| p.estimate.coords == q.estimate.coords);
            assert_eq!(same, !b.twin, "the twin went on: {}", b.twin);
            // Both hypotheses' work is on the first frame; the kept one starts a segment.
            assert!(b.frames[0].estimate.evaluations > own);
            assert!(b.frames[0].estimate.evaluations > a.frames[0].estimate.evaluations);
        }
        assert!(!TrackParams::paper().twin_start);
    }

    #[test]
    fn a_flip_waits_for_flip_frames_consecutive_wins_of_the_twin() {
        let decide = |k: usize, wins: &[bool]| {
            let mut streak = 0;
            wins.iter()
                .map(|&w| flip_now(&mut streak, w, k))
                .collect::<Vec<_>>()
        };
        let wins = [true, false, true, true, true, false, true, true];
        assert_eq!(decide(1, &wins), wins);
        assert_eq!(
            decide(2, &wins),
            [false, false, false, true, false, false, false, true]
        );
        assert_eq!(
            decide(3, &wins),
            [false, false, false, false, true, false, false, false]
        );
        let p = TrackParams {
            flip_frames: 0,
            ..TrackParams::default()
        };
        assert!(p.check().is_err());
    }

    #[test]
    fn a_start_turned_away_from_the_truth_loses_to_its_turned_twin() {
        // Start at the true first pose turned by 180° about the vertical: the turned
        // hypothesis is then the truth, walks with the training motion and must win.
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
        let (sub, obs, seq) = walk_sequence(&mut rng, 0..32);
        let truth = &seq.truth_camera[0];
        let h = crate::optim::pose::heading_of_root(truth.root_rotation);
        let mut t = Tracker::new(&sub, quick_params()).unwrap();
        t.set_state([h[0] + 180.0, h[1], h[2]], &sub.project(&truth.joints));
        let first = t.step(&obs[0], &mut rng).unwrap();
        let own = first.estimate.evaluations;
        let params = TrackParams {
            turned_start: true,
            twin_start: false,
            ..quick_params()
        };
        let probe = probe_started(vec![t], vec![vec![first]], &params, &obs, &mut rng).unwrap();
        assert!(probe.turned && !probe.twin);
        assert_eq!(probe.frames.len(), obs.len());
        let yaw_error = wrap_deg(probe.frames[0].estimate.heading[0] - h[0]).abs();
        assert!(
            yaw_error < 20.0,
            "kept first yaw {yaw_error:.1}° from the truth"
        );
        // The first frame counts both hypotheses' work; the kept one starts a segment.
        assert!(probe.frames[0].estimate.evaluations > own);
        assert!(probe.frames[0].reinit);
    }

    #[test]
    fn passes_alternate_keep_the_cheapest_and_count_all_work() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let (sub, obs) = walk_observations(&mut rng, 0..24);
        let mut p = quick_params();
        p.passes = 3;
        // Unfused, the frames are the kept pass's (fusion: the next test).
        p.fuse_deg = 0.0;
        let calls: Vec<std::sync::atomic::AtomicUsize> =
            obs.iter().map(|_| Default::default()).collect();
        let multi = track_passes(&sub, &p, &obs, &mut rng, |i| {
            calls[i].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        let calls: Vec<usize> = calls.into_iter().map(|c| c.into_inner()).collect();
        assert_eq!(multi.frames.len(), obs.len());
        assert!(
            calls.iter().all(|&c| c == 3),
            "progress per frame: {calls:?}"
        );
        let dirs: Vec<bool> = multi.passes.iter().map(|q| q.reversed).collect();
        assert_eq!(dirs, [false, true, false]);
        // The kept pass has the lowest summed cost, and its frames carry it.
        let kept = &multi.passes[multi.chosen];
        assert!(
            multi
                .passes
                .iter()
                .all(|q| kept.summed_cost <= q.summed_cost)
        );
        let sum: f64 = multi.frames.iter().map(|f| f.estimate.cost).sum();
        assert!((sum - kept.summed_cost).abs() < 1e-9);
        // Every pass's evaluations are counted on the frames.
        let evals: usize = multi.frames.iter().map(|f| f.estimate.evaluations).sum();
        let total: usize = multi.passes.iter().map(|q| q.evaluations).sum();
        assert_eq!(evals, total);
        // One pass is the plain forward track.
        p.passes = 1;
        let mut r1 = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let mut r2 = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let one = track_passes(&sub, &p, &obs, &mut r1, |_| {}).unwrap();
        let mut tracker = Tracker::new(&sub, p.clone()).unwrap();
        let stepped: Vec<FrameResult> = obs
            .iter()
            .map(|o| tracker.step(o, &mut r2).unwrap())
            .collect();
        assert_eq!(one.passes.len(), 1);
        for (a, b) in one.frames.iter().zip(&stepped) {
            assert_eq!(a.estimate.coords, b.estimate.coords);
        }
    }

    #[test]
    fn fusion_averages_agreeing_passes_and_counts_its_evaluations() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let (sub, obs) = walk_observations(&mut rng, 0..24);
        let p = quick_params();
        let run = |fuse_deg: f64| {
            let p = TrackParams {
                fuse_deg,
                ..p.clone()
            };
            seeded_track(&sub, &obs, &p, 5)
        };
        let plain = run(0.0);
        let fused = run(p.fuse_deg);
        assert_eq!(plain.fused, 0);
        assert_eq!(plain.passes, fused.passes);
        assert_eq!(plain.chosen, fused.chosen);
        assert!(fused.fused > 0, "no frame fused");
        assert_eq!(
            fused_frames(&sub, &obs, &p, &plain.frames, &fused.frames),
            fused.fused
        );
    }

    /// [`track_passes`] on a generator seeded with `seed`.
    fn seeded_track(
        sub: &MotionSubspace,
        obs: &[Observation],
        p: &TrackParams,
        seed: u64,
    ) -> MultiPass {
        let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        track_passes(sub, p, obs, &mut r, |_| {}).unwrap()
    }

    /// Checks the frames of a fused track against the same track unfused, and returns how
    /// many changed. A changed frame costs one fresh evaluation, counted; its cost is its
    /// state's own; its joints are the midpoint of two vectors that lie within `fuse_deg` of
    /// each other (two passes or two tracks; reconstruction is affine); its flags are kept.
    fn fused_frames(
        sub: &MotionSubspace,
        obs: &[Observation],
        p: &TrackParams,
        plain: &[FrameResult],
        fused: &[FrameResult],
    ) -> usize {
        let mut buf = FitnessBuffers::default();
        let mut changed = 0;
        for ((a, b), o) in plain.iter().zip(fused).zip(obs) {
            if a.estimate == b.estimate {
                continue;
            }
            changed += 1;
            assert_eq!(b.estimate.evaluations, a.estimate.evaluations + 1);
            let fit = Fitness::new(sub, o, p.init.fitness);
            let c = fit
                .cost_subspace(b.estimate.global, &b.estimate.coords, &mut buf)
                .unwrap();
            assert!(
                (c - b.estimate.cost).abs() < 1e-9,
                "{c} against {}",
                b.estimate.cost
            );
            let d = joint_error_deg(&a.estimate.joints, &b.estimate.joints);
            assert!(
                d < p.fuse_deg / 2.0 + 1e-9,
                "fused pose {d}° from the kept one"
            );
            assert_eq!((a.reinit, a.flipped), (b.reinit, b.flipped));
        }
        changed
    }

    #[test]
    fn agreeing_tracks_are_fused_without_changing_any_choice() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let (sub, obs) = walk_observations(&mut rng, 0..24);
        let mut p = quick_params();
        p.turned_start = false;
        p.tracks = 2;
        p.fuse_tracks = true;
        let plain = seeded_track(
            &sub,
            &obs,
            &TrackParams {
                fuse_tracks: false,
                ..p.clone()
            },
            5,
        );
        let fused = seeded_track(&sub, &obs, &p, 5);
        assert_eq!(plain.track_fused, 0);
        // The same passes and tracks, the same choices: only the written frames move.
        assert_eq!(plain.passes, fused.passes);
        assert_eq!(
            (plain.chosen, plain.fused, plain.chosen_track),
            (fused.chosen, fused.fused, fused.chosen_track)
        );
        assert_eq!(plain.track_costs, fused.track_costs);
        assert!(fused.track_fused > 0, "no frame fused across the tracks");
        assert_eq!(
            fused_frames(&sub, &obs, &p, &plain.frames, &fused.frames),
            fused.track_fused
        );
        assert!(!TrackParams::paper().fuse_tracks);
    }

    #[test]
    fn independent_tracks_keep_the_cheapest_and_count_all_work() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(4);
        let (sub, obs) = walk_observations(&mut rng, 0..24);
        let mut p = quick_params();
        p.turned_start = false;
        p.tie_margin = 0.0;
        // One track: the same as before the option existed, and the RNG is left where the
        // track left it.
        let (mut r1, mut r2) = (rng.clone(), rng.clone());
        let one = track_passes(&sub, &p, &obs, &mut r1, |_| {}).unwrap();
        assert_eq!((one.track_costs.len(), one.chosen_track), (1, 0));
        assert_eq!(one.track_costs[0], one.kept_cost());
        p.tracks = 3;
        let calls = std::sync::atomic::AtomicUsize::new(0);
        let three = track_passes(&sub, &p, &obs, &mut r2, |_| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(calls.into_inner(), 3 * p.passes * obs.len());
        assert_eq!(three.track_costs.len(), 3);
        // Each track is a single track on its own stream, bit for bit: track 0 on the
        // caller's RNG once the others' seeds are drawn from it, the others on theirs.
        let mut r0 = rng.clone();
        let seeds = track_seeds(&p, &mut r0);
        assert_eq!(seeds.len(), 2);
        let single = TrackParams {
            tracks: 1,
            ..p.clone()
        };
        let zero = track_passes(&sub, &single, &obs, &mut r0, |_| {}).unwrap();
        assert_eq!(three.track_costs[0].to_bits(), zero.kept_cost().to_bits());
        for (k, &seed) in seeds.iter().enumerate() {
            let own = track_passes(&sub, &single, &obs, &mut track_stream(seed), |_| {}).unwrap();
            assert_eq!(
                three.track_costs[k + 1].to_bits(),
                own.kept_cost().to_bits()
            );
        }
        // The returned one is the cheapest.
        let best = three
            .track_costs
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert_eq!(three.kept_cost().to_bits(), best.to_bits());
        assert_eq!(
            three.track_costs[three.chosen_track].to_bits(),
            best.to_bits()
        );
        assert_eq!(three.frames.len(), obs.len());
        // Every track's work is counted: more than any single track's.
        let evals: usize = three.frames.iter().map(|f| f.estimate.evaluations).sum();
        let own: usize = three.passes.iter().map(|q| q.evaluations).sum();
        let single: usize = one.frames.iter().map(|f| f.estimate.evaluations).sum();
        assert!(
            evals > own && evals > 2 * single,
            "{evals} vs {own}, {single}"
        );
        // Deterministic.
        let mut r3 = rng.clone();
        let again = track_passes(&sub, &p, &obs, &mut r3, |_| {}).unwrap();
        assert_eq!(again.track_costs, three.track_costs);
        // On one thread the tracks run one after the other, with the same result.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let mut r4 = rng.clone();
        let serial = pool.install(|| track_passes(&sub, &p, &obs, &mut r4, |_| {}).unwrap());
        assert_eq!(serial.track_costs, three.track_costs);
        let coords = |m: &MultiPass| -> Vec<Vec<f64>> {
            m.frames.iter().map(|f| f.estimate.coords.clone()).collect()
        };
        assert_eq!(coords(&serial), coords(&three));
        // Every track tied (a margin of 100 %): the smoothest is written, from the same
        // tracks.
        p.tie_margin = 1.0;
        let mut r5 = rng.clone();
        let tied = track_passes(&sub, &p, &obs, &mut r5, |_| {}).unwrap();
        assert_eq!(tied.track_costs, three.track_costs);
        assert_eq!(tied.track_roughness.len(), 3);
        let smoothest = (0..3)
            .min_by(|&a, &b| tied.track_roughness[a].total_cmp(&tied.track_roughness[b]))
            .unwrap();
        assert_eq!(tied.chosen_track, smoothest);
    }

    #[test]
    fn roughness_is_zero_on_a_steady_motion_and_the_jitter_on_a_zigzag() {
        let frame = |v: f64| FrameResult {
            estimate: Estimate {
                global: [0.0; 3],
                heading: [0.0; 3],
                coords: Vec::new(),
                joints: vec![v, -2.0 * v, 179.0 + v],
                cost: 0.0,
                evaluations: 0,
            },
            millis: 0.0,
            reinit: false,
            flipped: false,
            mirrored: false,
            observed: true,
        };
        // A steady 0.5° per frame, wrapping across ±180° in the third DOF: no jitter.
        let ramp: Vec<FrameResult> = (0..6).map(|k| frame(0.5 * k as f64)).collect();
        assert!(roughness(&ramp) < 1e-12, "{}", roughness(&ramp));
        // ±1° about a constant: each interior frame lies 2°, 4° and 2° (across ±180°) from
        // the midpoint of its neighbours in the three DOFs.
        let zigzag: Vec<FrameResult> = (0..6)
            .map(|k| frame(if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let expected = (2.0 + 4.0 + 2.0) / 3.0;
        assert!(
            (roughness(&zigzag) - expected).abs() < 1e-12,
            "{}",
            roughness(&zigzag)
        );
        assert_eq!(roughness(&ramp[..2]), 0.0);
    }

    #[test]
    fn tied_tracks_go_to_the_smoothest_and_a_zero_margin_to_the_cheapest() {
        let costs = [100.0, 101.5, 120.0];
        let rough = [0.9, 0.6, 0.1];
        assert_eq!(tied_choice(&costs, &rough, 0.0), 0);
        assert_eq!(tied_choice(&costs, &rough, 0.01), 0);
        assert_eq!(tied_choice(&costs, &rough, 0.02), 1);
        assert_eq!(tied_choice(&costs, &rough, 0.5), 2);
        // Equal costs: the earlier without a margin, the smoother with one.
        assert_eq!(tied_choice(&[5.0, 5.0], &[1.0, 0.0], 0.0), 0);
        assert_eq!(tied_choice(&[5.0, 5.0], &[1.0, 0.0], 0.02), 1);
        // Equal roughness: the earlier.
        assert_eq!(tied_choice(&[5.0, 5.0], &[1.0, 1.0], 0.02), 0);
        assert!(
            TrackParams {
                tie_margin: -0.1,
                ..TrackParams::default()
            }
            .check()
            .is_err()
        );
        assert!(
            TrackParams {
                tie_margin: f64::INFINITY,
                ..TrackParams::default()
            }
            .check()
            .is_err()
        );
    }

    #[test]
    fn scan_poses_cover_the_motion_at_their_spacing_better_than_evenly_spaced_frames() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (s, m, sub) = crate::test_support::walking_07_01(&mut rng);
        let dist = |a: &[f64], b: &[f64]| crate::subspace::dist2(a, b).sqrt();
        // The covering radius: the largest distance of a training frame from the nearest
        // scanned one (the worst pose the scan can offer a drifted track).
        let radius = |set: &[usize]| {
            sub.coords
                .iter()
                .map(|c| {
                    set.iter()
                        .map(|&i| dist(c, &sub.coords[i]))
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        };
        let spacing = TrackParams::default().scan_spacing_deg;
        let chosen = scan_poses(&sub, spacing);
        let k = chosen.len();
        assert!((10..=40).contains(&k), "{k} poses");
        let mut distinct = chosen.clone();
        distinct.sort_unstable();
        distinct.dedup();
        assert_eq!(distinct.len(), k);
        assert!(radius(&chosen) <= spacing);
        assert!(
            radius(&chosen[..k - 1]) > spacing,
            "one pose fewer would do"
        );
        // As many frames evenly spaced in time cover the motion worse.
        let n = sub.coords.len();
        let even: Vec<usize> = (0..n).step_by(n.div_ceil(k)).collect();
        assert!(even.len() <= k);
        assert!(
            radius(&even) > spacing,
            "evenly spaced {:.1}",
            radius(&even)
        );
        assert!(scan_poses(&sub, 0.0).is_empty());
        assert_eq!(scan_poses(&sub, 1e-9).len(), n);
        // The same trial twice: the same poses are scanned (compared as joint vectors,
        // since the components' signs may differ between the two fits).
        let twice = crate::subspace::SubspaceParams::default()
            .fit(
                &[
                    crate::subspace::TrainingSet::whole("a", &s, &m),
                    crate::subspace::TrainingSet::whole("b", &s, &m),
                ],
                &mut rng,
            )
            .unwrap();
        let poses = |sub: &MotionSubspace, set: Vec<usize>| -> Vec<Vec<f64>> {
            set.into_iter()
                .map(|i| sub.reconstruct(&sub.coords[i]))
                .collect()
        };
        let (once, doubled) = (
            poses(&sub, chosen),
            poses(&twice, scan_poses(&twice, spacing)),
        );
        assert_eq!(once.len(), doubled.len());
        for (a, b) in once.iter().zip(&doubled) {
            assert!(crate::kinematics::joint_error_deg(a, b) < 1e-6);
        }
    }

    #[test]
    fn reversed_prediction_steps_the_training_motion_backwards() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
        let (_, _, sub) = crate::test_support::walking_07_01(&mut rng);
        let mut t = Tracker::new(&sub, TrackParams::default()).unwrap();
        let r = t.frames_ahead;
        let i = sub.coords.len() / 2;
        let here = sub.coords[i].clone();
        let ahead = t.training_step(&here).unwrap();
        t.set_reversed(true);
        let back = t.training_step(&here).unwrap();
        for k in 0..sub.dim() {
            assert!((ahead[k] - (sub.coords[i + r][k] - here[k])).abs() < 1e-12);
            assert!((back[k] - (sub.coords[i - r][k] - here[k])).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let p = TrackParams {
            mu: 0,
            ..TrackParams::default()
        };
        assert!(p.check().is_err());
        let p = TrackParams {
            momentum: 2.0,
            ..TrackParams::default()
        };
        assert!(p.check().is_err());
        for w in [-1.0, f64::NAN, f64::INFINITY] {
            let p = TrackParams {
                temporal_prior: w,
                ..TrackParams::default()
            };
            assert!(p.check().is_err(), "temporal prior {w} accepted");
        }
        let p = TrackParams {
            passes: 0,
            ..TrackParams::default()
        };
        assert!(p.check().is_err());
        let p = TrackParams {
            tracks: 0,
            ..TrackParams::default()
        };
        assert!(p.check().is_err());
        for (m, ok) in [
            (-0.1, false),
            (f64::NAN, false),
            (0.0, true),
            (f64::INFINITY, true),
        ] {
            let p = TrackParams {
                flip_margin: m,
                ..TrackParams::default()
            };
            assert_eq!(p.check().is_ok(), ok, "flip margin {m}");
        }
        for d in [-1.0, f64::NAN] {
            let p = TrackParams {
                fuse_deg: d,
                ..TrackParams::default()
            };
            assert!(p.check().is_err(), "fusion threshold {d} accepted");
        }
        // The initialisation's search bounds: a negative half-range used to reach a clamp
        // with its ends swapped (a panic).
        for (pitch, margin) in [(-1.0, 0.1), (f64::NAN, 0.1), (30.0, -0.5)] {
            let mut p = TrackParams::default();
            p.init.pitch_deg = pitch;
            p.init.margin = margin;
            assert!(
                p.check().is_err(),
                "pitch {pitch}, margin {margin} accepted"
            );
        }
        assert!(TrackParams::default().check().is_ok());
    }
}
