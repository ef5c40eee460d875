//! `haga estimate`: the pose in one silhouette image (paper §4).

use super::{Context, write_output};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result};
use haga::estimate::{EstimateParams, OptimizerKind, estimate, estimate_observed};
use haga::mocap::Motion;
use haga::optim::Trace;
use haga::render::overlay::pose_overlay;
use haga::render::{OutlineBuffers, OutlineModel};
use haga::shape::{Observation, ObserveParams};
use haga::subspace::MotionSubspace;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `haga estimate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The silhouette (PNG or JPEG, grey or colour; foreground brighter than --threshold).
    #[arg(value_name = "IMAGE")]
    image: PathBuf,
    /// The model file written by `haga learn`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// The one-frame AMC file to write (all DOFs of the model's skeleton, root translation 0,
    /// root rotation in the camera frame).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Optimizer: haga (the paper's), aga, cmaes, apf or random.
    #[arg(long, default_value = "haga")]
    optimizer: OptimizerKind,
    /// Evaluations of the fitness.
    #[arg(long, default_value_t = 1500)]
    budget: usize,
    /// Independent runs sharing the budget (the best one wins), side by side on the threads
    /// (the JSON's `rounds` is then null).
    #[arg(long, default_value_t = 1)]
    restarts: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Worker threads (default: all cores). Restarts run side by side on them; a single
    /// HAGA or AGA run with two or more scores its offspring two at a time. The result does
    /// not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    #[command(flatten)]
    body: super::FitnessArgs,
    #[command(flatten)]
    haga: super::HagaArgs,
    /// Foreground threshold (0–255).
    #[arg(long, default_value_t = 127)]
    threshold: u8,
    /// Also write an overlay of the estimated outline and skeleton (PNG).
    #[arg(long, value_name = "FILE")]
    overlay: Option<PathBuf>,
    /// Print the result as JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// Loads a model file with its path in the error.
pub fn load_model(path: &Path) -> Result<MotionSubspace> {
    MotionSubspace::load(path).with_context(|| format!("reading the model {}", path.display()))
}

/// Warns on stderr when the image at `path` does not look like a mask (too many pixels
/// neither dark nor bright, [`haga::segment::mid_grey_fraction`]), e.g. a colour frame
/// given without a background to subtract. Silent if it cannot be read: reading it for real
/// reports that.
pub fn warn_unless_mask(path: &Path, hint: &str) {
    let Ok(img) = image::open(path) else {
        return;
    };
    let mid = haga::segment::mid_grey_fraction(&img.to_luma8());
    if mid > haga::segment::MASK_MID_GREY_LIMIT {
        eprintln!(
            "haga: warning: {} does not look like a silhouette mask: {:.0} % of its pixels are \
             neither dark nor bright (a mask is black with the person white){hint}",
            path.display(),
            100.0 * mid
        );
    }
}

/// Reads a silhouette image.
pub fn observe(path: &Path, threshold: u8) -> Result<Observation> {
    Observation::from_file(
        path,
        &ObserveParams {
            threshold,
            ..ObserveParams::default()
        },
    )
    .with_context(|| format!("reading the silhouette {}", path.display()))
}

/// Runs `haga estimate`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    let model = load_model(&ctx.file(&args.model)?)?;
    let image = ctx.file(&args.image)?;
    warn_unless_mask(&image, "");
    let obs = observe(&image, args.threshold)?;
    let mut params = EstimateParams {
        optimizer: args.optimizer,
        budget: args.budget,
        restarts: args.restarts,
        haga: args.haga.settings(),
        paired: true,
        ..EstimateParams::default()
    };
    args.body.apply(&mut params.fitness)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let mut trace = Trace::default();
    let t = std::time::Instant::now();
    // One run reports its rounds; several run side by side (the same result either way).
    let e = super::track::with_threads(args.threads, || {
        Ok(if params.restarts > 1 {
            estimate(&model, &obs, &params, &mut rng)?
        } else {
            estimate_observed(&model, &obs, &params, &mut rng, &mut trace)?
        })
    })?;
    let rounds = (params.restarts <= 1).then_some(trace.rounds.len());
    let ms = t.elapsed().as_secs_f64() * 1e3;
    let pose = e.pose();
    let motion = Motion {
        frames: vec![pose.clone()],
        frame_rate: 30.0,
    };
    write_output(&args.out, motion.to_amc_string(&model.skeleton)?.as_bytes())?;
    if let Some(path) = &args.overlay {
        let outline = OutlineModel::new(&model.skeleton, params.fitness.outline);
        let img = pose_overlay(
            &outline,
            &pose,
            &obs.mask,
            &obs.points,
            &mut OutlineBuffers::default(),
        )?;
        write_output(path, &crate::images::png_bytes(&img)?)?;
    }
    let mut text = String::new();
    if args.json {
        let v = json!({
            "image": image.display().to_string(),
            "optimizer": args.optimizer.name(),
            "cost": e.cost,
            "evaluations": e.evaluations,
            "milliseconds": ms,
            "root_rotation_deg": e.global,
            "heading_deg": {"yaw": e.heading[0], "pitch": e.heading[1], "roll": e.heading[2]},
            "subspace_coordinates": e.coords,
            "rounds": rounds,
            "haga_archive": params.haga.archive,
            "haga_first_round": args.haga.haga_first_round,
            "seed": args.seed,
            "out": args.out.display().to_string(),
        });
        outln!(text, "{}", serde_json::to_string_pretty(&v)?);
    } else {
        outln!(
            text,
            "{}: {} found cost {:.4} in {} evaluations, {:.1} ms",
            image.display(),
            args.optimizer.name(),
            e.cost,
            e.evaluations,
            ms
        );
        outln!(
            text,
            "global rotation: yaw {:.1}°, pitch {:.1}°, roll {:.1}° (AMC root rx ry rz {:.2} {:.2} {:.2}, camera frame)",
            e.heading[0],
            e.heading[1],
            e.heading[2],
            e.global[0],
            e.global[1],
            e.global[2]
        );
        outln!(
            text,
            "wrote {} ({} DOFs)",
            args.out.display(),
            model.skeleton.dofs_per_frame()
        );
        if let Some(p) = &args.overlay {
            outln!(text, "wrote {}", p.display());
        }
    }
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
