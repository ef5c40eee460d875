//! `haga demo`: the whole job on the default data — learn walking from 07_01, render 35_01
//! (another subject) at 30 Hz, side view, noise 1, with the independent renderer, track it,
//! evaluate it, and print the error beside its reference rows.

use super::Context;
use super::eval::{Curves, DEFAULT_DOFS, report_json, report_text, write_plots};
use super::track::{
    OverlaySource, smoothing, track_observations, track_params, with_threads, write_overlays,
    write_track_outputs,
};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result};
use haga::metrics::{evaluate, reference_errors};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{SubspaceParams, TrainingSet};
use haga::synthetic::{SequenceParams, render_sequence};
use rand::SeedableRng;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `haga demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "haga-demo")]
    out: PathBuf,
    /// Seed of the noise and the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// The training and test motions.
    #[command(flatten)]
    motions: DemoMotions,
    /// The paper's tracker (see `haga track --paper`).
    #[arg(long)]
    paper: bool,
}

/// The training and test motions of `haga demo` (and `haga bench track`): a subspace is
/// learned from the training motion and the test motion is rendered and tracked.
#[derive(Debug, clap::Args)]
pub struct DemoMotions {
    /// Training motion's skeleton (ASF).
    #[arg(long, default_value = "07.asf")]
    pub train_asf: PathBuf,
    /// Training motion (AMC).
    #[arg(long, default_value = "07_01.amc")]
    pub train_amc: PathBuf,
    /// Test motion's skeleton (ASF).
    #[arg(long, default_value = "35.asf")]
    pub test_asf: PathBuf,
    /// Test motion (AMC).
    #[arg(long, default_value = "35_01.amc")]
    pub test_amc: PathBuf,
}

/// [`DemoMotions`] read from the data folder.
#[derive(Debug)]
pub struct LoadedMotions {
    /// Where the training motion was found.
    pub train_path: PathBuf,
    /// Its skeleton.
    pub train_skel: haga::mocap::Skeleton,
    /// The training motion.
    pub train: haga::mocap::Motion,
    /// Where the test motion was found.
    pub test_path: PathBuf,
    /// Its skeleton.
    pub test_skel: haga::mocap::Skeleton,
    /// The test motion.
    pub test: haga::mocap::Motion,
}

impl DemoMotions {
    /// Reads both motions and their skeletons.
    pub fn load(&self, ctx: &Context) -> Result<LoadedMotions> {
        let (_, train_skel) = ctx.skeleton(&self.train_asf)?;
        let (train_path, train) = ctx.motion(&self.train_amc, &train_skel)?;
        let (_, test_skel) = ctx.skeleton(&self.test_asf)?;
        let (test_path, test) = ctx.motion(&self.test_amc, &test_skel)?;
        Ok(LoadedMotions {
            train_path,
            train_skel,
            train,
            test_path,
            test_skel,
            test,
        })
    }
}

impl LoadedMotions {
    /// The subspace of the whole training motion, named after its file.
    pub fn learn(&self, rng: &mut impl rand::Rng) -> Result<haga::subspace::MotionSubspace> {
        let name = self
            .train_path
            .file_name()
            .map_or("train".into(), |n| n.to_string_lossy().into_owned());
        SubspaceParams::default()
            .fit(
                &[TrainingSet::whole(name, &self.train_skel, &self.train)],
                rng,
            )
            .context("learning the subspace")
    }
}

/// Runs `haga demo`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    let start = std::time::Instant::now();
    let m = args.motions.load(ctx)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut text = String::new();
    // 1. Learn.
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let model = m.learn(&mut rng)?;
    model.save(&args.out.join("model.json"))?;
    outln!(
        text,
        "1. learned a {}-dimensional walking subspace from {} ({} frames): {}/model.json",
        model.dim(),
        m.train_path.display(),
        m.train.len(),
        args.out.display()
    );
    // 2. Render the test sequence.
    let seq = render_sequence(
        &m.test_skel,
        &m.test,
        &SequenceParams {
            seed: args.seed,
            ..SequenceParams::default()
        },
    )?;
    let frames_dir = args.out.join("frames");
    super::render::write_sequence(&frames_dir, &m.test_skel, &seq)?;
    outln!(
        text,
        "2. rendered {} frames of {} at {} Hz (side view, noise 1, independent renderer): {}/",
        seq.masks.len(),
        m.test_path.display(),
        seq.frame_rate,
        frames_dir.display()
    );
    // 3. Track. The model's skeleton is subject 07's; the estimate's joint angles are
    //    compared with subject 35's (the same CMU DOF layout).
    let params = track_params(args.paper, seq.frame_rate, &Default::default());
    let track_dir = args.out.join("track");
    let sigma = smoothing(None, args.paper, seq.frame_rate, &model)?;
    let mut sources: Vec<OverlaySource> = Vec::new();
    let mut tracked = with_threads(args.threads, || {
        track_observations(
            &model,
            params.clone(),
            args.seed,
            seq.masks.len(),
            super::frames::DEFAULT_MAX_GAP,
            |k| {
                Observation::from_mask(&seq.masks[k], &ObserveParams::default())
                    .map(Some)
                    .with_context(|| format!("frame {}", k + 1))
            },
            |k, obs| {
                sources.push(OverlaySource::new(k, obs));
                Ok(())
            },
        )
    })?;
    let relabel = super::track::RelabelArgs::default().switch(args.paper)?;
    super::track::finish_track(&model, &mut tracked, sigma, relabel)?;
    write_overlays(
        &track_dir.join("overlays"),
        &model,
        &params,
        &sources,
        &tracked.run.frames,
    )?;
    write_track_outputs(
        &track_dir,
        &model,
        &tracked,
        seq.frame_rate,
        json!({"seed": args.seed, "paper_mode": args.paper, "smoothing_sigma_frames": sigma, "relabel_switch_deg": relabel}),
    )?;
    let (fps, evals, reinit, flips) = tracked.figures();
    outln!(
        text,
        "3. tracked them at {fps:.1} frames per second ({evals:.0} evaluations per frame, {}, {}; smoothed over σ = {sigma:.2} frames): {}/track.amc, track.bvh, joint_angles.csv, track.csv, overlays/",
        super::counted(reinit, "re-initialisation", "re-initialisations"),
        super::counted(flips, "flip", "flips"),
        track_dir.display()
    );
    // 4. Evaluate.
    let est = tracked.motion(seq.frame_rate);
    let report = evaluate(&m.test_skel, &seq.truth_camera, &est.frames)?;
    let refs = reference_errors(&model, &seq.truth);
    let mut json = report_json(&report, Some(refs));
    if let Some(o) = json.as_object_mut() {
        o.insert("frames_per_second".into(), json!(fps));
        o.insert("seconds_total".into(), json!(start.elapsed().as_secs_f64()));
    }
    super::write_json(&args.out.join("eval.json"), &json)?;
    let curves = Curves::new(
        &m.test_skel,
        &seq.truth_camera,
        &est.frames,
        &report,
        DEFAULT_DOFS,
    )?;
    let plots = write_plots(&args.out.join("plots"), &report, Some(refs), &curves)?;
    outln!(text, "4. evaluation against the mocap truth:");
    for line in report_text(&report, Some(refs)).lines() {
        outln!(text, "   {line}");
    }
    outln!(text, "   {}", curves.text());
    outln!(
        text,
        "   (floor: the error of the truth's own projection onto this one-subject subspace, Eq. 1; \
         mean pose: the error of always answering the model's average posture)"
    );
    outln!(
        text,
        "   {}/eval.json, {} plots in {}/plots",
        args.out.display(),
        plots.len(),
        args.out.display()
    );
    outln!(text, "done in {:.0} s", start.elapsed().as_secs_f64());
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
