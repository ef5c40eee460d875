//! `haga track`: joint angles through a folder of silhouette images (paper §5).

use super::estimate::load_model;
use super::frames::{FrameArgs, FrameReader, ends_segment, frame_ranges};
use super::{Context, write_output};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result, bail};
use haga::mocap::Motion;
use haga::mocap::bvh::{BvhOptions, to_bvh_string};
use haga::render::overlay::pose_overlay;
use haga::render::{OutlineBuffers, OutlineModel};
use haga::subspace::MotionSubspace;
use haga::track::{
    AdaptDofs, AdaptParams, Adaptation, FrameResult, MultiPass, PassSummary, TrackParams,
    probe_hypotheses,
};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `haga track`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model file written by `haga learn`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// Folder of silhouette images (PNG/JPEG, taken in file-name order), e.g. from
    /// `haga render`.
    #[arg(long, value_name = "DIR")]
    frames: PathBuf,
    /// Output folder: track.amc, track.bvh, joint_angles.csv, track.csv, summary.json,
    /// overlays/.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Frame rate of the images in Hz (default: frame_rate_hz of DIR/render.json, else 30).
    #[arg(long)]
    fps: Option<f64>,
    #[command(flatten)]
    input: FrameArgs,
    /// Skip the overlay images.
    #[arg(long)]
    no_overlays: bool,
    #[command(flatten)]
    search: SearchArgs,
    /// The paper's tracker: no prediction from the training motion, no training-pose scan,
    /// no momentum.
    #[arg(long)]
    paper: bool,
    /// Competing trackers, each from its own HAGA initialisation; the one with the lowest
    /// summed cost over the first `--probe-frames` frames goes on (1: a single tracker).
    #[arg(long, default_value_t = 1)]
    hypotheses: usize,
    /// Frames over which the `--hypotheses` (and the turned start, `--turned-start`) compete.
    #[arg(long, default_value_t = 10)]
    probe_frames: usize,
    /// Offline smoothing: Gaussian σ in frames over the tracked headings and coordinates,
    /// never across a re-initialisation or flip (default: the time in which the model's
    /// training motion moves its joints by 2.1° on average, 1.5 frames at 30 Hz for walking
    /// from 07_01 and 1.06 for running from 09_02; 0 or `--paper`: off).
    #[arg(long)]
    smooth: Option<f64>,
    #[command(flatten)]
    relabel: RelabelArgs,
    #[command(flatten)]
    body: super::FitnessArgs,
    /// Per-sequence posture adaptation (beyond the paper): fit a constant joint-angle offset
    /// to the first `--adapt-window` frames' tracked poses, then track the whole sequence
    /// with the adapted model. The offset goes into summary.json.
    #[arg(long)]
    adapt: bool,
    /// Offset updates, each followed by re-tracking.
    #[arg(long, default_value_t = 1, requires = "adapt")]
    adapt_passes: usize,
    /// Frames of the adaptation passes, from the start (0: the whole sequence).
    #[arg(long, default_value_t = 30, requires = "adapt")]
    adapt_window: usize,
    /// DOFs the offset may move: visible (all but wrists, hands, fingers, thumbs), flexion
    /// (their rx DOFs) or all.
    #[arg(long, default_value = "visible", requires = "adapt")]
    adapt_dofs: AdaptDofs,
    /// Colour input: segment every frame against a background first (see `haga segment`).
    /// `--frames` may then also be a video file.
    #[command(flatten)]
    background: super::segment::BackgroundArgs,
}

/// The image files of a folder, sorted by name.
pub fn frame_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading the frame folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        bail!("{}: no PNG or JPEG images", dir.display());
    }
    Ok(files)
}

/// The frame rate recorded by `haga render` in `DIR/render.json`, if any.
fn recorded_rate(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("render.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("frame_rate_hz")?.as_f64().filter(|r| *r > 0.0)
}

/// The tracker's search settings that the commands running it may override.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct SearchArgs {
    /// Candidates per generation (λ).
    #[arg(long)]
    pub lambda: Option<usize>,
    /// Vectors averaged into the progress vector (μ).
    #[arg(long)]
    pub mu: Option<usize>,
    /// AGA generations per frame.
    #[arg(long)]
    pub generations: Option<usize>,
    /// Evaluations of the initialisation (and re-initialisations).
    #[arg(long)]
    pub init_budget: Option<usize>,
    /// Optimizer of the initialisation and re-initialisations: haga (the paper's, default),
    /// aga, cmaes, apf or random, at the same budget (`--init-budget`) and restarts; for
    /// comparing initialisations, since every other step of the tracker stays the same.
    #[arg(long, value_name = "OPTIMIZER")]
    pub init_optimizer: Option<haga::estimate::OptimizerKind>,
    /// Weight of the temporal prior: candidates are selected by their cost plus this × their
    /// mean squared distance from the frame's prediction in step lengths (0: off; default
    /// 0.5, `--paper` 0).
    #[arg(long)]
    pub temporal_prior: Option<f64>,
    /// Tracking passes: each further pass runs the other way through the sequence from the
    /// previous pass's last estimate, and the pass with the lowest summed cost is kept
    /// (default 2, `--paper` 1).
    #[arg(long)]
    pub passes: Option<usize>,
    /// Fuse the passes where they agree: a frame where another pass's joint angles lie
    /// within this mean absolute difference (degrees) of the kept pass's gets the mean of
    /// their states (0: the kept pass alone; default 5).
    #[arg(long, value_name = "DEG")]
    pub fuse_deg: Option<f64>,
    /// The first frame's estimate competes over the probe frames with the same pose turned
    /// by 180° about the vertical, which a silhouette hardly tells apart but the motion does
    /// (default on, `--paper` off).
    #[arg(long, value_name = "on|off", hide_possible_values = true, value_parser = clap::builder::BoolishValueParser::new())]
    pub turned_start: Option<bool>,
    /// The first frame's estimate also competes over the probe frames with its depth twin
    /// (the left–right mirrored pose turned to cast the same silhouette), which a 45° view
    /// hardly tells apart from a silhouette but the motion over the probe frames can
    /// (default on, `--paper` off).
    #[arg(long, value_name = "on|off", hide_possible_values = true, value_parser = clap::builder::BoolishValueParser::new())]
    pub twin_start: Option<bool>,
    /// Independent tracks of the whole sequence, each from its own HAGA initialisation with
    /// all its passes; the one whose kept pass has the lowest summed cost is written, or the
    /// smoothest of those within `--tie-margin` of it (default 2, `--paper` 1; each further
    /// track costs as much again; not with `--adapt`).
    #[arg(long, value_name = "N")]
    pub tracks: Option<usize>,
    /// Fuse the independent tracks where they agree, as the passes are (within
    /// `--fuse-deg`): a frame gets the mean of the written track's state and every other
    /// track's that agrees with it (default on, `--paper` off).
    #[arg(long, value_name = "on|off", hide_possible_values = true, value_parser = clap::builder::BoolishValueParser::new())]
    pub fuse_tracks: Option<bool>,
    /// Independent tracks whose kept passes' summed costs lie within this fraction of the
    /// lowest are tied, and the smoothest of them (the least frame-to-frame jitter of the
    /// joint angles) is written instead of the cheapest (default 0.02; 0: the cheapest).
    #[arg(long, value_name = "FRACTION")]
    pub tie_margin: Option<f64>,
    /// Once the tracks are combined, one more pass tracks the sequence from the depth twin
    /// of the written track's first frame, and replaces it (with a backward pass of its own)
    /// when its summed cost is lower by more than `--tie-margin`: the whole sequence judges
    /// the twin, where the twin start sees ten frames. It runs only where the twin heads at
    /// least 45° away from the track, not in side views (default on, `--paper` off; one
    /// pass more where it runs, two when it wins).
    #[arg(long, value_name = "on|off", hide_possible_values = true, value_parser = clap::builder::BoolishValueParser::new())]
    pub twin_pass: Option<bool>,
    /// Where the silhouette grows or shrinks by more than a fifth over the sequence (a fixed
    /// camera, a person walking towards or away from it), the written track must face the
    /// way the person travels: of the independent tracks, one that does is written if its
    /// summed cost is within 10 % of the cheapest; with the twin check, a track facing the
    /// other way is replaced by the pass from its twin (or its turned first frame) that
    /// faces the right way at a summed cost up to 10 % higher (default on, `--paper` off;
    /// no effect with a camera that follows the person).
    #[arg(long, value_name = "on|off", hide_possible_values = true, value_parser = clap::builder::BoolishValueParser::new())]
    pub approach_check: Option<bool>,
    /// Training poses are scored at the predicted heading every frame, so that a drifted
    /// track can jump back: the model's training frames' farthest points, until every
    /// training pose lies within this many degrees (Euclidean norm of the joint-angle
    /// difference) of a scanned one; about 20 poses for one trial, more for varied training
    /// sets (0: off; default 22, `--paper` 0).
    #[arg(long, value_name = "DEG")]
    pub scan_spacing: Option<f64>,
    /// Each frame the estimate's depth twin (legs swapped, turned to cast the same
    /// silhouette) replaces it when its cost is lower by more than this fraction (default
    /// 0.05; `inf`: never, as with `--paper`).
    #[arg(long, value_name = "FRACTION")]
    pub flip_margin: Option<f64>,
    /// Consecutive frames on which the depth twin must win (by `--flip-margin`) before it
    /// replaces the estimate (default 1).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub flip_frames: Option<u32>,
}

/// `--tracks N > 1` asked for together with `--adapt` (adaptation runs one track) is an error.
pub fn check_tracks_with_adapt(search: &SearchArgs, adapt: bool) -> Result<()> {
    if let Some(tracks) = search.tracks.filter(|&t| adapt && t > 1) {
        bail!("--tracks {tracks} is not available with --adapt (adaptation runs one track)");
    }
    Ok(())
}

/// A flip margin for the JSON outputs: the number, or `"inf"` (never flip), which JSON
/// numbers cannot hold.
pub fn margin_json(m: f64) -> serde_json::Value {
    if m.is_finite() {
        json!(m)
    } else {
        json!("inf")
    }
}

/// Tracker parameters from the defaults, `--paper` and explicit overrides.
pub fn track_params(paper: bool, fps: f64, search: &SearchArgs) -> TrackParams {
    let mut p = if paper {
        TrackParams::paper()
    } else {
        TrackParams::default()
    };
    p.frame_rate = fps;
    p.lambda = search.lambda.unwrap_or(p.lambda);
    p.mu = search.mu.unwrap_or(p.mu);
    p.generations = search.generations.unwrap_or(p.generations);
    p.init.budget = search.init_budget.unwrap_or(p.init.budget);
    p.init.optimizer = search.init_optimizer.unwrap_or(p.init.optimizer);
    p.temporal_prior = search.temporal_prior.unwrap_or(p.temporal_prior);
    p.passes = search.passes.unwrap_or(p.passes);
    p.fuse_deg = search.fuse_deg.unwrap_or(p.fuse_deg);
    p.turned_start = search.turned_start.unwrap_or(p.turned_start);
    p.twin_start = search.twin_start.unwrap_or(p.twin_start);
    p.tracks = search.tracks.unwrap_or(p.tracks);
    p.fuse_tracks = search.fuse_tracks.unwrap_or(p.fuse_tracks);
    p.tie_margin = search.tie_margin.unwrap_or(p.tie_margin);
    p.twin_pass = search.twin_pass.unwrap_or(p.twin_pass);
    p.approach_check = search.approach_check.unwrap_or(p.approach_check);
    p.scan_spacing_deg = search.scan_spacing.unwrap_or(p.scan_spacing_deg);
    p.flip_margin = search.flip_margin.unwrap_or(p.flip_margin);
    p.flip_frames = search.flip_frames.map_or(p.flip_frames, |k| k as usize);
    p
}

/// The left–right relabelling of a finished track (`haga::track::sides`).
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct RelabelArgs {
    /// Left–right relabelling after tracking: each frame is written as tracked or as its
    /// depth twin (legs swapped, turned to cast the same silhouette), so that the whole
    /// sequence takes one left–right reading; this is the cost of each change of label, in
    /// degrees of mean joint-angle change (default 2; off with `--paper`).
    #[arg(long)]
    pub relabel_switch: Option<f64>,
    /// Write every frame as tracked (no left–right relabelling).
    #[arg(long)]
    pub no_relabel: bool,
}

impl RelabelArgs {
    /// The relabelling's switch cost, or `None` when it is off.
    pub fn switch(&self, paper: bool) -> Result<Option<f64>> {
        match self.relabel_switch {
            Some(s) if !(s.is_finite() && s >= 0.0) => {
                bail!("--relabel-switch must be a number of degrees ≥ 0, got {s}")
            }
            _ if self.no_relabel => Ok(None),
            Some(s) => Ok(Some(s)),
            None if paper => Ok(None),
            None => Ok(Some(haga::track::sides::DEFAULT_SWITCH_DEG)),
        }
    }
}

/// Finishes a track: smooths it over `sigma` frames, then relabels it for one left–right
/// reading when `relabel` gives a switch cost (`haga::track::sides`).
pub fn finish_track(
    model: &MotionSubspace,
    tracked: &mut Tracked,
    sigma: f64,
    relabel: Option<f64>,
) -> Result<()> {
    haga::track::smooth_track(model, &mut tracked.run.frames, sigma);
    if let Some(switch) = relabel {
        let twins = haga::estimate::Twins::new(&model.skeleton)
            .context("the model's skeleton has no left–right pairs to relabel")?;
        tracked.relabelled = haga::track::consistent_sides(&twins, &mut tracked.run.frames, switch);
    }
    Ok(())
}

/// One frame's CSV row (the cost empty on a frame without a silhouette).
fn csv_row(frame: usize, r: &FrameResult) -> String {
    let e = &r.estimate;
    let coords: Vec<String> = e.coords.iter().map(|c| format!("{c:.6}")).collect();
    let cost = if r.observed {
        format!("{:.6}", e.cost)
    } else {
        String::new()
    };
    format!(
        "{},{},{},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{}\n",
        frame,
        cost,
        e.evaluations,
        r.millis,
        e.heading[0],
        e.heading[1],
        e.heading[2],
        e.global[0],
        e.global[1],
        e.global[2],
        coords.join(","),
        u8::from(r.reinit),
        u8::from(r.flipped),
        u8::from(r.mirrored),
        u8::from(r.observed)
    )
}

/// What a tracked sequence produced.
#[derive(Debug)]
pub struct Tracked {
    /// The tracker's result: the frames (smoothed and relabelled by [`finish_track`]), the
    /// passes and tracks run and which were kept (one pass for posture adaptation).
    pub run: MultiPass,
    /// Wall-clock seconds of the tracking (observations included).
    pub seconds: f64,
    /// Frames written as their depth twin by the left–right relabelling ([`finish_track`]).
    pub relabelled: usize,
    /// The segments tracked on their own, where gaps without a silhouette split the sequence
    /// ([`track_observations`]); empty for one segment.
    pub segments: Vec<Segment>,
}

impl Tracked {
    /// The estimates as a motion.
    pub fn motion(&self, frame_rate: f64) -> Motion {
        Motion {
            frames: self.run.frames.iter().map(|r| r.estimate.pose()).collect(),
            frame_rate,
        }
    }

    /// Frames per second, evaluations per frame, re-initialisations (after the first frame),
    /// flips, all of the tracked frames (those with a silhouette).
    pub fn figures(&self) -> (f64, f64, usize, usize) {
        let tracked: Vec<&FrameResult> = self.run.frames.iter().filter(|r| r.observed).collect();
        let n = tracked.len().max(1) as f64;
        let evals: usize = tracked.iter().map(|r| r.estimate.evaluations).sum();
        let reinit = tracked.iter().skip(1).filter(|r| r.reinit).count();
        let flips = tracked.iter().filter(|r| r.flipped).count();
        (n / self.seconds.max(1e-9), evals as f64 / n, reinit, flips)
    }
}

/// Tracks `count` frames whose observations `next_observation` produces one by one, in
/// order, with a progress bar; `None` marks a frame without a usable silhouette, which is
/// skipped and then filled in ([`spread_over_frames`]). A run of more than `max_gap` such
/// frames ends a segment: the frames after it are tracked afresh, from a new initialisation,
/// as their own sequence (a tracker that took the gap as one step would have to find the
/// motion again from a pose the gap has made stale). `each` sees every observation once, in
/// order, with its frame's index. With several passes ([`TrackParams::passes`]) a segment's
/// observations are kept for the passes after the first. An error if no frame has a
/// silhouette.
pub fn track_observations(
    model: &MotionSubspace,
    params: TrackParams,
    seed: u64,
    count: usize,
    max_gap: usize,
    next_observation: impl FnMut(usize) -> Result<Option<haga::shape::Observation>> + Send,
    mut each: impl FnMut(usize, &haga::shape::Observation) -> Result<()>,
) -> Result<Tracked> {
    let per_frame = params.passes.max(1) * params.tracks.max(1) + usize::from(params.twin_pass);
    let bar = crate::progress::bar((count * per_frame) as u64, "tracking");
    let start = std::time::Instant::now();
    let mut source = FrameSource {
        next: next_observation,
        cursor: 0,
        count,
        skipped: 0,
    };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut segments: Vec<Segment> = Vec::new();
    let mut observed: Vec<usize> = Vec::with_capacity(count);
    let mut frames: Vec<FrameResult> = Vec::with_capacity(count);
    let mut pending = source.next_usable()?;
    while let Some(first) = pending {
        let seg = track_segment(
            model,
            &params,
            rng,
            &mut source,
            first,
            max_gap,
            &bar,
            per_frame,
            &mut each,
        )?;
        let SegmentRun {
            observed: seen,
            mut run,
            stream,
            leftover,
        } = seg;
        (rng, pending) = (stream, leftover);
        // The frames go into the sequence's; the segment keeps the rest of its run.
        frames.append(&mut run.frames);
        segments.push(Segment {
            first: seen.first().copied().unwrap_or(0),
            last: seen.last().copied().unwrap_or(0),
            run,
        });
        observed.extend(seen);
    }
    bar.finish_and_clear();
    let Some(mut run) = merged_runs(&segments) else {
        bail!("none of the {count} frames has a silhouette to track");
    };
    run.frames = frames;
    let mut tracked = Tracked {
        run,
        seconds: start.elapsed().as_secs_f64(),
        relabelled: 0,
        segments: if segments.len() > 1 {
            segments
        } else {
            Vec::new()
        },
    };
    spread_over_frames(model, &mut tracked, &observed, count)?;
    Ok(tracked)
}

/// A sequence's observations as they arrive, the frames without a silhouette skipped.
struct FrameSource<F> {
    /// The observation of frame `k`, or `None` without a usable silhouette.
    next: F,
    /// The next frame to read.
    cursor: usize,
    /// The frames in the sequence.
    count: usize,
    /// Frames skipped since the progress bar last counted them.
    skipped: usize,
}

impl<F: FnMut(usize) -> Result<Option<haga::shape::Observation>>> FrameSource<F> {
    /// The next frame with a silhouette, and its index.
    fn next_usable(&mut self) -> Result<Option<(usize, haga::shape::Observation)>> {
        while self.cursor < self.count {
            let k = self.cursor;
            self.cursor += 1;
            if let Some(obs) = (self.next)(k)? {
                return Ok(Some((k, obs)));
            }
            self.skipped += 1;
        }
        Ok(None)
    }
}

/// One segment of [`track_observations`] as tracked.
struct SegmentRun {
    /// Its frames' indices in the sequence.
    observed: Vec<usize>,
    /// Its track.
    run: MultiPass,
    /// Track 0's random stream at the end, for the next segment.
    stream: Xoshiro256PlusPlus,
    /// The first observation after the gap that ended the segment.
    leftover: Option<(usize, haga::shape::Observation)>,
}

/// Tracks the frames from `first` on, up to the end or a gap of more than `max_gap` frames
/// without a silhouette, with every track and pass of `params` (track 0 on `rng`, as the
/// library's `track_passes` does).
#[allow(clippy::too_many_arguments)]
fn track_segment<F>(
    model: &MotionSubspace,
    params: &TrackParams,
    mut rng: Xoshiro256PlusPlus,
    source: &mut FrameSource<F>,
    first: (usize, haga::shape::Observation),
    max_gap: usize,
    bar: &indicatif::ProgressBar,
    per_frame: usize,
    each: &mut dyn FnMut(usize, &haga::shape::Observation) -> Result<()>,
) -> Result<SegmentRun>
where
    F: FnMut(usize) -> Result<Option<haga::shape::Observation>> + Send,
{
    use rayon::prelude::*;
    let tracks = params.tracks.max(1);
    let keep_all = params.passes.max(1) * tracks > 1 || params.twin_pass;
    // Every independent track on its own random stream (track 0 on the seed's), all drawn
    // up front: the tracks then step through the frames side by side, in parallel, and give
    // exactly what the library's `track_passes` gives.
    let seeds = haga::track::track_seeds(params, &mut rng);
    let mut streams: Vec<Xoshiro256PlusPlus> = std::iter::once(rng)
        .chain(seeds.into_iter().map(haga::track::track_stream))
        .collect();
    let mut kept: Vec<haga::shape::Observation> = Vec::new();
    let mut keep = |obs: haga::shape::Observation| {
        if keep_all {
            kept.push(obs);
        }
    };
    let beyond_gap = |k: usize, last: Option<usize>| ends_segment(k, last, max_gap);
    // Competing hypotheses need the probe frames up front.
    let probe = params.probe_len(source.count - first.0);
    let mut pending = Some(first);
    let (mut observed, mut firsts, mut last) = (Vec::new(), Vec::new(), None);
    while firsts.len() < probe {
        let Some((k, obs)) = pending.take() else {
            break;
        };
        if beyond_gap(k, last) {
            pending = Some((k, obs));
            break;
        }
        (last, pending) = (Some(k), source.next_usable()?);
        observed.push(k);
        firsts.push(obs);
    }
    let probes = streams
        .par_iter_mut()
        .map(|stream| probe_hypotheses(model, params, &firsts, stream))
        .collect::<Result<Vec<_>, _>>()
        .context("tracking the first frames")?;
    let mut trackers = Vec::with_capacity(tracks);
    let mut frames: Vec<Vec<FrameResult>> = Vec::with_capacity(tracks);
    let mut starts = Vec::with_capacity(tracks);
    for p in probes {
        trackers.push(p.tracker);
        frames.push(p.frames);
        starts.push((p.turned, p.twin));
    }
    for (&k, obs) in observed.iter().zip(firsts) {
        each(k, &obs)?;
        keep(obs);
        bar.inc(tracks as u64);
    }
    // The next frame's observation is prepared while this one is tracked (in order, so a
    // stateful source such as a running background model sees the frames one by one).
    let leftover = loop {
        let Some((k, obs)) = pending.take() else {
            break None;
        };
        if beyond_gap(k, last) {
            break Some((k, obs));
        }
        let (r, next) = rayon::join(
            || {
                trackers
                    .par_iter_mut()
                    .zip(streams.par_iter_mut())
                    .map(|(t, stream)| t.step(&obs, stream))
                    .collect::<Result<Vec<_>, _>>()
            },
            || source.next_usable(),
        );
        let r = r.with_context(|| format!("tracking frame {}", k + 1))?;
        (last, pending) = (Some(k), next?);
        each(k, &obs)?;
        keep(obs);
        observed.push(k);
        for (f, r) in frames.iter_mut().zip(r) {
            f.push(r);
        }
        bar.inc(tracks as u64);
    };
    // The skipped frames' share of the bar.
    bar.inc((std::mem::take(&mut source.skipped) * per_frame) as u64);
    let runs = frames
        .into_par_iter()
        .zip(streams.par_iter_mut())
        .zip(starts)
        .map(|((first, stream), (turned, twin))| {
            haga::track::further_passes(model, params, &kept, first, stream, |_| bar.inc(1)).map(
                |mut m| {
                    m.turned = turned;
                    m.twin = twin;
                    m
                },
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .context("tracking the further passes")?;
    let mut multi = haga::track::combine_tracks(model, params, &kept, runs)
        .context("combining the independent tracks")?;
    if params.twin_pass {
        // On track 0's stream, as `track_passes` does; the bar grows by a pass when the twin
        // wins and gets its own further passes.
        multi = haga::track::twin_pass(model, params, &kept, multi, &mut streams[0], |_| {
            if bar.length().is_some_and(|l| bar.position() >= l) {
                bar.inc_length(kept.len() as u64);
            }
            bar.inc(1);
        })
        .context("tracking the depth twin's pass")?;
    }
    Ok(SegmentRun {
        observed,
        run: multi,
        stream: streams.swap_remove(0),
        leftover,
    })
}

/// A part of a sequence tracked on its own, between gaps of more than `--max-gap` frames
/// without a silhouette ([`track_observations`]).
#[derive(Debug)]
pub struct Segment {
    /// Its first and last frame (indices in the sequence, from 0).
    pub first: usize,
    /// See `first`.
    pub last: usize,
    /// Its track without the frames (which went into the sequence's).
    pub run: MultiPass,
}

/// The segments' runs (without frames) as one, `None` for no segment: each pass's and each track's summed costs and
/// evaluations, and the fused frames, summed over the segments; which pass and track were
/// kept, the starts, the twin check and the approach check are the first segment's (the
/// summary lists every segment's).
fn merged_runs(segments: &[Segment]) -> Option<MultiPass> {
    let (head, rest) = segments.split_first()?;
    let mut run = head.run.clone();
    for seg in rest {
        let r = &seg.run;
        for (p, q) in run.passes.iter_mut().zip(&r.passes) {
            p.summed_cost += q.summed_cost;
            p.evaluations += q.evaluations;
        }
        for (c, d) in run.track_costs.iter_mut().zip(&r.track_costs) {
            *c += d;
        }
        run.fused += r.fused;
        run.track_fused += r.track_fused;
    }
    Some(run)
}

/// Puts the tracked frames, one per index in `observed` (increasing), at those indices of a
/// sequence of `count` frames and fills the others in ([`haga::track::fill_gaps`]).
pub fn spread_over_frames(
    model: &MotionSubspace,
    tracked: &mut Tracked,
    observed: &[usize],
    count: usize,
) -> Result<()> {
    if observed.len() == count {
        return Ok(());
    }
    let mut slots: Vec<Option<FrameResult>> = vec![None; count];
    for (&k, f) in observed.iter().zip(tracked.run.frames.drain(..)) {
        if let Some(slot) = slots.get_mut(k) {
            *slot = Some(f);
        }
    }
    tracked.run.frames = haga::track::fill_gaps(model, slots)
        .with_context(|| format!("none of the {count} frames has a silhouette to track"))?;
    Ok(())
}

/// Adaptation parameters from the `--adapt-*` options.
pub fn adapt_params(passes: usize, window: usize, dofs: AdaptDofs) -> Result<AdaptParams> {
    let p = AdaptParams {
        passes,
        window: (window > 0).then_some(window),
        dofs,
        ..AdaptParams::default()
    };
    p.check()?;
    Ok(p)
}

/// Tracks observations with posture adaptation ([`haga::track::track_adapted`]), with a
/// progress bar over every pass; returns the results, the offset and the adapted model.
pub fn track_adapted_observations(
    model: &MotionSubspace,
    params: &TrackParams,
    adapt: &AdaptParams,
    seed: u64,
    observations: &[haga::shape::Observation],
) -> Result<(Tracked, Adaptation, MotionSubspace)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let work = adapt.work_frames(observations.len());
    let bar = crate::progress::bar(work as u64, "tracking with adaptation");
    let start = std::time::Instant::now();
    let r =
        haga::track::track_adapted(model, params, adapt, observations, &mut rng, |_| bar.inc(1))
            .context("tracking with adaptation")?;
    bar.finish_and_clear();
    let tracked = Tracked {
        run: MultiPass {
            passes: vec![PassSummary::of(&r.frames, false)],
            frames: r.frames,
            chosen: 0,
            fused: 0,
            turned: r.turned,
            twin: r.twin,
            track_costs: Vec::new(),
            track_roughness: Vec::new(),
            chosen_track: 0,
            track_fused: 0,
            twin_pass: None,
            twin_won: false,
            approach: None,
        },
        seconds: start.elapsed().as_secs_f64(),
        relabelled: 0,
        segments: Vec::new(),
    };
    Ok((tracked, r.adaptation, r.subspace))
}

/// The adaptation as JSON: the offset per adapted DOF and one entry per update.
pub fn adaptation_json(model: &MotionSubspace, a: &Adaptation) -> serde_json::Value {
    let offset: serde_json::Map<String, serde_json::Value> = a
        .dofs
        .iter()
        .map(|&k| (model.dof_names[k].clone(), json!(a.offset[k])))
        .collect();
    json!({
        "offset_deg": offset,
        "updates": a.steps.iter().map(|s| json!({
            "cost_before": s.cost_before, "cost_after": s.cost_after,
            "offset_rms_deg": s.offset_rms_deg, "change_rms_deg": s.change_rms_deg,
            "evaluations": s.evaluations,
        })).collect::<Vec<_>>(),
    })
}

/// Writes track.amc, track.bvh, joint_angles.csv, track.csv and summary.json into `out`.
pub fn write_track_outputs(
    out: &Path,
    model: &MotionSubspace,
    tracked: &Tracked,
    frame_rate: f64,
    extra: serde_json::Value,
) -> Result<()> {
    let motion = tracked.motion(frame_rate);
    write_output(
        &out.join("track.amc"),
        motion.to_amc_string(&model.skeleton)?.as_bytes(),
    )?;
    let mut opts = BvhOptions::centimetres(&model.skeleton);
    opts.frame_rate = Some(frame_rate);
    write_output(
        &out.join("track.bvh"),
        to_bvh_string(&model.skeleton, &motion, opts)?.as_bytes(),
    )?;
    write_output(
        &out.join("joint_angles.csv"),
        haga::mocap::csv::to_csv_string(&model.skeleton, &motion)?.as_bytes(),
    )?;
    let m = model.dim();
    let mut csv = String::from(
        "frame,cost,evaluations,milliseconds,yaw_deg,pitch_deg,roll_deg,root_rx_deg,root_ry_deg,root_rz_deg",
    );
    for k in 1..=m {
        csv.push_str(&format!(",x{k}"));
    }
    csv.push_str(",reinit,flipped,mirrored,observed\n");
    for (i, r) in tracked.run.frames.iter().enumerate() {
        csv.push_str(&csv_row(i + 1, r));
    }
    write_output(&out.join("track.csv"), csv.as_bytes())?;
    let (fps, evals, reinit, flips) = tracked.figures();
    let mut summary = json!({
        "frames": tracked.run.frames.len(),
        "tracked_frames": tracked.run.frames.iter().filter(|f| f.observed).count(),
        "frames_per_second": fps,
        "evaluations_per_frame": evals,
        "reinitialisations": reinit,
        "flips": flips,
        "seconds": tracked.seconds,
        "frame_rate_hz": frame_rate,
        "threads": rayon::current_num_threads(),
        "relabelled_frames": tracked.relabelled,
    });
    if let Some(s) = summary.as_object_mut() {
        s.extend(run_json(&tracked.run));
        if !tracked.segments.is_empty() {
            let segments: Vec<serde_json::Value> = tracked
                .segments
                .iter()
                .map(|seg| {
                    let mut m = run_json(&seg.run);
                    m.insert("first_frame".into(), json!(seg.first + 1));
                    m.insert("last_frame".into(), json!(seg.last + 1));
                    serde_json::Value::Object(m)
                })
                .collect();
            s.insert("segments".into(), json!(segments));
        }
    }
    if let (Some(s), Some(e)) = (summary.as_object_mut(), extra.as_object()) {
        for (k, v) in e {
            s.insert(k.clone(), v.clone());
        }
    }
    super::write_json(&out.join("summary.json"), &summary)?;
    Ok(())
}

/// What a track's passes and tracks were, and which were kept, as summary.json keys.
fn run_json(run: &MultiPass) -> serde_json::Map<String, serde_json::Value> {
    let v = json!({
        "passes": run.passes.iter().map(|p| json!({
            "direction": p.direction(),
            "summed_cost": p.summed_cost, "evaluations": p.evaluations,
        })).collect::<Vec<_>>(),
        "chosen_pass": run.chosen,
        "fused_frames": run.fused,
        "turned_start": run.turned,
        "twin_start": run.twin,
        "tracks": run.track_costs.len().max(1),
        "track_costs": run.track_costs,
        "track_roughness_deg": run.track_roughness,
        "chosen_track": run.chosen_track,
        "track_fused_frames": run.track_fused,
        "twin_pass": run.twin_pass.as_ref().map(|p| json!({
            "summed_cost": p.summed_cost, "evaluations": p.evaluations,
        })),
        "twin_won": run.twin_won,
        "approach_check": run.approach.map(|a| json!({
            "log_scale_change": a.log_scale_change, "agreed": a.agreed,
        })),
    });
    match v {
        serde_json::Value::Object(m) => m,
        _ => serde_json::Map::new(),
    }
}

/// What an overlay needs of an observation, kept until the final poses are known.
#[derive(Debug, Clone)]
pub struct OverlaySource {
    /// The frame's index in the sequence.
    frame: usize,
    mask: image::GrayImage,
    points: Vec<[f64; 2]>,
}

impl OverlaySource {
    /// Frame `frame`'s observation.
    pub fn new(frame: usize, o: &haga::shape::Observation) -> Self {
        Self {
            frame,
            mask: o.mask.clone(),
            points: o.points.clone(),
        }
    }
}

/// Writes `dir/frame_{k:05}.png` for every frame with a source (the frames without a
/// silhouette have none): the estimate's outline and skeleton over the mask.
pub fn write_overlays(
    dir: &Path,
    model: &MotionSubspace,
    params: &TrackParams,
    sources: &[OverlaySource],
    frames: &[FrameResult],
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let outline = OutlineModel::new(&model.skeleton, params.init.fitness.outline);
    let mut buf = OutlineBuffers::default();
    for src in sources {
        let Some(r) = frames.get(src.frame) else {
            continue;
        };
        let img = pose_overlay(
            &outline,
            &r.estimate.pose(),
            &src.mask,
            &src.points,
            &mut buf,
        )?;
        write_output(
            &dir.join(format!("frame_{:05}.png", src.frame + 1)),
            &crate::images::png_bytes(&img)?,
        )?;
    }
    Ok(())
}

/// The smoothing σ in frames of `--smooth` for a sequence at `frame_rate` Hz tracked with
/// `model` (default: the time in which the model's training motion moves its joints by
/// 2.1° on average, `haga::track::smooth::default_sigma_frames`; off in paper mode).
pub fn smoothing(
    smooth: Option<f64>,
    paper: bool,
    frame_rate: f64,
    model: &MotionSubspace,
) -> Result<f64> {
    match smooth {
        Some(s) if s.is_finite() && s >= 0.0 => Ok(s),
        Some(s) => bail!("--smooth must be a number of frames ≥ 0, got {s}"),
        None if paper => Ok(0.0),
        None => Ok(haga::track::smooth::default_sigma_frames(model, frame_rate)),
    }
}

/// Builds the thread pool of `--threads` (the global one when absent).
pub fn with_threads<T>(threads: Option<usize>, f: impl FnOnce() -> Result<T> + Send) -> Result<T>
where
    T: Send,
{
    match threads {
        None => f(),
        Some(0) => bail!("--threads must be at least 1"),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .context("starting the worker threads")?
            .install(f),
    }
}

/// Runs `haga track`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    let model = load_model(&ctx.file(&args.model)?)?;
    let scratch = tempfile::tempdir().context("creating a scratch folder")?;
    let mut reader =
        FrameReader::open(&args.frames, &args.background, &args.input, scratch.path())?;
    let count = reader.files.len();
    let fps = match args.fps {
        Some(f) if f.is_finite() && f > 0.0 => f,
        Some(f) => bail!("--fps must be positive, got {f}"),
        None => recorded_rate(&args.frames).unwrap_or(30.0),
    };
    let mut params = track_params(args.paper, fps, &args.search);
    if args.hypotheses == 0 || (args.hypotheses > 1 && args.probe_frames == 0) {
        bail!("--hypotheses must be at least 1, and --probe-frames at least 1 with several");
    }
    params.hypotheses = args.hypotheses;
    params.probe_frames = args.probe_frames;
    args.body.apply(&mut params.init.fitness)?;
    params.check()?;
    check_tracks_with_adapt(&args.search, args.adapt)?;
    let sigma = smoothing(args.smooth, args.paper, fps, &model)?;
    let relabel = args.relabel.switch(args.paper)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let overlays = args.out.join("overlays");
    let want_overlays = !args.no_overlays;
    let mut sources: Vec<OverlaySource> = Vec::new();
    // Tracked frames whose silhouette reaches the image's edge (numbers from 1).
    let mut at_edge: Vec<usize> = Vec::new();
    let mut extra = json!({
        "model": args.model.display().to_string(),
        "frames_dir": args.frames.display().to_string(),
        "seed": args.seed,
        "paper_mode": args.paper,
        "smoothing_sigma_frames": sigma,
        "relabel_switch_deg": relabel,
        "camera_distance_body_heights": params.init.fitness.outline.distance,
        "body_part_scale": params.init.fitness.outline.part_scale,
        "init_optimizer": params.init.optimizer.name(),
        "init_budget": params.init.budget,
        "scan_spacing_deg": params.scan_spacing_deg,
        "flip_margin": margin_json(params.flip_margin),
        "flip_frames": params.flip_frames,
        "tie_margin": params.tie_margin,
        "scan_poses": haga::track::scan_poses(&model, params.scan_spacing_deg).len(),
    });
    let (mut tracked, used_model) = if args.adapt {
        let adapt = adapt_params(args.adapt_passes, args.adapt_window, args.adapt_dofs)?;
        let read = (0..count)
            .map(|k| reader.read(k))
            .collect::<Result<Vec<_>>>()?;
        let observed: Vec<usize> = (0..read.len()).filter(|&k| read[k].is_some()).collect();
        let observations: Vec<haga::shape::Observation> = read.into_iter().flatten().collect();
        at_edge.extend(
            observed
                .iter()
                .zip(&observations)
                .filter(|(_, o)| o.touches_border)
                .map(|(&k, _)| k + 1),
        );
        if observations.is_empty() {
            bail!(
                "none of the {count} frames has a silhouette to track: {}",
                reader.report()
            );
        }
        let (mut tracked, adaptation, adapted) = with_threads(args.threads, || {
            track_adapted_observations(&model, &params, &adapt, args.seed, &observations)
        })?;
        spread_over_frames(&adapted, &mut tracked, &observed, count)?;
        if want_overlays {
            sources = observed
                .iter()
                .zip(&observations)
                .map(|(&k, o)| OverlaySource::new(k, o))
                .collect();
        }
        if let Some(e) = extra.as_object_mut() {
            e.insert("adaptation".into(), adaptation_json(&adapted, &adaptation));
        }
        (tracked, adapted)
    } else {
        let tracked = with_threads(args.threads, || {
            track_observations(
                &model,
                params.clone(),
                args.seed,
                count,
                args.input.max_gap,
                |k| reader.read(k),
                |k, obs| {
                    if obs.touches_border {
                        at_edge.push(k + 1);
                    }
                    if want_overlays {
                        sources.push(OverlaySource::new(k, obs));
                    }
                    Ok(())
                },
            )
        });
        match tracked {
            Ok(t) => (t, model.clone()),
            Err(e) if reader.skipped.len() == count => {
                return Err(e.context(format!("every frame was skipped: {}", reader.report())));
            }
            Err(e) => return Err(e),
        }
    };
    if let Some(e) = extra.as_object_mut() {
        e.extend(reader.json());
        e.insert("tracked_at_edge".into(), json!(at_edge));
    }
    finish_track(&used_model, &mut tracked, sigma, relabel)?;
    if want_overlays {
        write_overlays(
            &overlays,
            &used_model,
            &params,
            &sources,
            &tracked.run.frames,
        )?;
    }
    write_track_outputs(&args.out, &model, &tracked, fps, extra)?;
    let (fps_done, evals, reinit, flips) = tracked.figures();
    let n_tracked = tracked.run.frames.iter().filter(|f| f.observed).count();
    let mut text = String::new();
    outln!(
        text,
        "tracked {}: {:.1} frames per second, {:.0} evaluations per frame, {}, {}",
        if n_tracked == tracked.run.frames.len() {
            super::counted(n_tracked, "frame", "frames")
        } else {
            format!("{n_tracked} of {} frames", tracked.run.frames.len())
        },
        fps_done,
        evals,
        super::counted(reinit, "re-initialisation", "re-initialisations"),
        super::counted(flips, "flip", "flips")
    );
    if !reader.skipped.is_empty() {
        outln!(
            text,
            "{} without a usable silhouette, not tracked but interpolated (observed 0 in track.csv, unobserved_frames in summary.json): {}",
            super::counted(reader.skipped.len(), "frame", "frames"),
            reader.report()
        );
    }
    if !at_edge.is_empty() {
        outln!(
            text,
            "{} tracked with a silhouette reaching the image's edge (the person may be cut off; tracked_at_edge in summary.json; --edge-frames skip would skip them): {}",
            super::counted(at_edge.len(), "frame", "frames"),
            frame_ranges(&at_edge)
        );
    }
    if !tracked.segments.is_empty() {
        let parts: Vec<String> = tracked
            .segments
            .iter()
            .map(|seg| format!("{}–{}", seg.first + 1, seg.last + 1))
            .collect();
        outln!(
            text,
            "gaps of more than --max-gap {} frames split the sequence into {} segments, each tracked from its own initialisation: frames {} (segments in summary.json)",
            args.input.max_gap,
            parts.len(),
            parts.join(", ")
        );
    }
    if relabel.is_some() {
        outln!(
            text,
            "left–right relabelling: {} written as their depth twin for one left–right reading (relabelled_frames in summary.json)",
            super::counted(tracked.relabelled, "frame", "frames")
        );
    }
    if tracked.run.passes.len() > 1 {
        let sums: Vec<String> = tracked
            .run
            .passes
            .iter()
            .map(|p| format!("{} {:.1}", p.direction(), p.summed_cost))
            .collect();
        let kept = tracked
            .run
            .passes
            .get(tracked.run.chosen)
            .map_or("forward", PassSummary::direction);
        outln!(
            text,
            "passes{} (summed cost): {}; kept the {kept} pass (chosen_pass {} in summary.json), fused with an agreeing pass on {} of {} frames",
            if tracked.run.twin_won {
                " of the twin check's track"
            } else {
                ""
            },
            sums.join(", "),
            tracked.run.chosen,
            tracked.run.fused,
            n_tracked
        );
    }
    if tracked.run.track_costs.len() > 1 {
        let costs: Vec<String> = tracked
            .run
            .track_costs
            .iter()
            .zip(&tracked.run.track_roughness)
            .map(|(c, r)| format!("{c:.1} (roughness {r:.2}°)"))
            .collect();
        outln!(
            text,
            "independent tracks (summed cost of the kept pass): {}; {} track {} (chosen_track {} in summary.json), fused with an agreeing track on {} of {} frames",
            costs.join(", "),
            if tracked.run.twin_won {
                "the twin check replaced"
            } else {
                "wrote"
            },
            tracked.run.chosen_track + 1,
            tracked.run.chosen_track,
            tracked.run.track_fused,
            n_tracked
        );
    }
    if tracked.run.turned {
        outln!(
            text,
            "the first frame's estimate turned by 180° tracked the first {} better, and went on (turned_start in summary.json)",
            super::counted(
                params.probe_len(tracked.run.frames.len()),
                "frame",
                "frames"
            )
        );
    }
    if tracked.run.twin {
        outln!(
            text,
            "the first frame's depth twin tracked the first {} better, and went on (twin_start in summary.json)",
            super::counted(
                params.probe_len(tracked.run.frames.len()),
                "frame",
                "frames"
            )
        );
    }
    if let Some(p) = &tracked.run.twin_pass {
        outln!(
            text,
            "twin check: a pass from the depth twin of the first frame summed {:.1}; {} (twin_won in summary.json)",
            p.summed_cost,
            if tracked.run.twin_won {
                "lower than the tracks, so its track was written"
            } else {
                "no lower than the tracks, which were kept"
            }
        );
    }
    outln!(
        text,
        "wrote {}/track.amc, track.bvh, joint_angles.csv, track.csv, summary.json{}",
        args.out.display(),
        if want_overlays { ", overlays/" } else { "" }
    );
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
