//! `haga experiment`: the paper's experiments on sequences rendered from real mocap by the
//! independent test renderer.
//!
//! * `static` (§4.3, Table 3, Fig. 8): every optimizer on single images at equal budgets.
//! * `table4` (§5.2, Table 4): tracking of same-subject and other-subject sequences.

use super::estimate::load_model;
use super::track::{
    adaptation_json, check_tracks_with_adapt, track_adapted_observations, track_observations,
    track_params, with_threads,
};
use super::{Context, write_output};
use crate::plot::{Figure, colour, labelled_line, legend, pe, png_and_svg};
use crate::{Outcome, outln};
use anyhow::{Context as _, Result, bail};
use haga::estimate::{EstimateParams, OptimizerKind, Twins, estimate_observed};
use haga::fitness::{Fitness, FitnessBuffers};
use haga::kinematics::wrap_deg;
use haga::metrics::{evaluate, joint_error_deg, mean_std, reference_errors};
use haga::mocap::{Motion, Skeleton};
use haga::optim::Trace;
use haga::optim::pose::heading_of_root;
use haga::render::silhouette::ViewParams;
use haga::shape::{Observation, ObserveParams};
use haga::subspace::{MotionSubspace, SubspaceParams, TrainingSet};
use haga::synthetic::{SequenceParams, frame_seed, render_sequence};
use plotters::coord::Shift;
use plotters::prelude::*;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use serde_json::json;
use std::path::{Path, PathBuf};

/// Arguments of `haga experiment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    which: Which,
}

#[derive(Debug, clap::Subcommand)]
enum Which {
    /// Single-image estimation with every optimizer at equal budgets (Table 3, Fig. 8).
    Static(StaticArgs),
    /// Tracking of the paper's Table 4 setting, same subject and another subject.
    Table4(Table4Args),
}

/// Arguments of `haga experiment static`.
#[derive(Debug, clap::Args)]
pub struct StaticArgs {
    /// The model file written by `haga learn`.
    #[arg(long, value_name = "FILE")]
    model: PathBuf,
    /// The test subject's skeleton (ASF).
    #[arg(long, value_name = "FILE")]
    asf: PathBuf,
    /// The test motion (AMC).
    #[arg(long, value_name = "FILE")]
    amc: PathBuf,
    /// Use every N-th frame of the motion.
    #[arg(long, default_value_t = 8)]
    every: usize,
    /// Camera azimuths relative to the walking direction (degrees, comma-separated).
    #[arg(long, default_value = "0,45,90")]
    views: String,
    /// Noise level 0–3.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(0..=3))]
    noise: u8,
    /// Evaluations per image, the same for every optimizer.
    #[arg(long, default_value_t = 1500)]
    budget: usize,
    /// Search seeds per image.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Optimizers (comma-separated).
    #[arg(long, default_value = "haga,aga,cmaes,apf,random")]
    optimizers: String,
    /// Worker threads running images in parallel (default 1, so the milliseconds per image
    /// are single-core latencies).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Run the images one after the other instead, each on --threads threads (at least 2)
    /// that score HAGA's and AGA's offspring two at a time: the milliseconds per image are
    /// then what `haga estimate` takes on this many cores. The estimates are the same.
    #[arg(long)]
    paired: bool,
    /// Half-range of the searched pitch and roll (degrees).
    #[arg(long, default_value_t = 30.0)]
    tilt: f64,
    /// Matching cost: paper (Eq. 3), symmetric or assignment.
    #[arg(long, default_value = "paper")]
    cost: haga::shape::CostKind,
    #[command(flatten)]
    body: super::FitnessArgs,
    #[command(flatten)]
    haga: super::HagaArgs,
    /// Output folder: static.md, static.json, images.csv, table3.md, fig8.png/svg.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

/// Arguments of `haga experiment table4`.
#[derive(Debug, clap::Args)]
pub struct Table4Args {
    /// Output folder: table4.md, table4.json.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Tracking seeds per sequence and view.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// Camera azimuths relative to the walking direction (degrees, comma-separated).
    #[arg(long, default_value = "90,45")]
    views: String,
    /// Noise level 0–3.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(0..=3))]
    noise: u8,
    /// Use every N-th frame (4: 120 Hz → 30 Hz).
    #[arg(long, default_value_t = 4)]
    every: usize,
    /// Only these test sequences (comma-separated AMC names, e.g. 07_02,35_01).
    #[arg(long)]
    only: Option<String>,
    /// The paper's tracker (see `haga track --paper`).
    #[arg(long)]
    paper: bool,
    /// Training trials: `paper` (07_01 and 09_02, as in the paper), `all-trials` (every
    /// walk of subject 07 and every run of subject 09) or `multi-subject` (as `all-trials`,
    /// plus the forward-walking stretches of subject 09's 09_12 for walking); with the last
    /// two only the other-subject rows are run.
    #[arg(long, default_value = "paper", value_parser = ["paper", "all-trials", "multi-subject"])]
    models: String,
    /// Track with posture adaptation (see `haga track --adapt`, default settings); the rows
    /// then also give the fitted offset's RMS and its error against the sequence's true
    /// offset (truth mean pose − model mean over the adapted DOFs).
    #[arg(long)]
    adapt: bool,
    /// Offline smoothing σ in frames (see `haga track --smooth`; default: per model, the
    /// time in which its training motion moves its joints by 2.1° on average; off with
    /// `--paper`).
    #[arg(long)]
    smooth: Option<f64>,
    #[command(flatten)]
    relabel: super::track::RelabelArgs,
    #[command(flatten)]
    search: super::track::SearchArgs,
    #[command(flatten)]
    body: super::FitnessArgs,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// The true posture offset of a test sequence over `dofs`: its mean pose (left–right
/// mirrored when `mirrored`, matching the left–right resolved error) minus the model's mean.
fn true_offset(
    model: &MotionSubspace,
    skel: &Skeleton,
    truth: &[haga::mocap::Pose],
    dofs: &[usize],
    mirrored: bool,
) -> Result<Vec<f64>> {
    let mut mean = vec![0.0; model.dofs()];
    for t in truth {
        for (m, j) in mean.iter_mut().zip(&t.joints) {
            *m += j / truth.len().max(1) as f64;
        }
    }
    if mirrored {
        let mut m = mean.clone();
        haga::mocap::Mirror::new(skel)?.mirror_joints_into(&mean, &mut m);
        mean = m;
    }
    Ok(dofs.iter().map(|&k| mean[k] - model.mean[k]).collect())
}

/// What each entry of a Table 4 row's `per_seed` arrays in `table4.json` holds, in order.
const PER_SEED_COLUMNS: [&str; 12] = [
    "mu_seq_lr_deg",
    "mu_seq_deg",
    "sigma_seq_lr_deg",
    "mpjpe_mm",
    "frames_per_second",
    "evaluations_per_frame",
    "reinitialisations",
    "flips",
    "turned_start",
    "twin_start",
    "relabelled_frames",
    "twin_won",
];

/// Runs `haga experiment`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    match args.which {
        Which::Static(a) => run_static(ctx, a),
        Which::Table4(a) => run_table4(ctx, a),
    }
}

fn parse_views(s: &str) -> Result<Vec<f64>> {
    let v: Result<Vec<f64>> = s
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| {
            t.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("--views: `{t}` is not an angle in degrees"))
        })
        .collect();
    let v = v?;
    if v.is_empty() {
        bail!("--views: give at least one angle");
    }
    Ok(v)
}

/// A test sequence at azimuth `yaw` (default camera otherwise; noise seed 1, so every
/// optimizer and tracking seed sees the same images).
fn render_view(
    skel: &Skeleton,
    motion: &Motion,
    every: usize,
    yaw: f64,
    noise: u8,
) -> Result<haga::synthetic::Sequence> {
    Ok(render_sequence(
        skel,
        motion,
        &SequenceParams {
            every,
            view: ViewParams {
                yaw_deg: yaw,
                ..ViewParams::default()
            },
            noise,
            seed: 1,
            frames: None,
            ..SequenceParams::default()
        },
    )?)
}

/// `mean ± std` text.
fn pm(v: &[f64], digits: usize) -> String {
    let (m, s) = mean_std(v);
    format!("{m:.digits$} ± {s:.digits$}")
}

/// One estimate's figures.
#[derive(Debug, Clone, Copy)]
struct ImageResult {
    cost: f64,
    truth_cost: f64,
    raw: f64,
    lr: f64,
    yaw: f64,
    flipped: bool,
    ms: f64,
    evaluations: usize,
}

fn run_static(ctx: &Context, a: StaticArgs) -> Result<Outcome> {
    let model = load_model(&ctx.file(&a.model)?)?;
    let (_, skel) = ctx.skeleton(&a.asf)?;
    let (amc_path, motion) = ctx.motion(&a.amc, &skel)?;
    if a.every == 0 || a.seeds == 0 || a.threads == 0 {
        bail!("--every, --seeds and --threads must be at least 1");
    }
    if model.dofs() != skel.joint_dof_count() {
        bail!("the model and {} have different DOFs", a.asf.display());
    }
    let views = parse_views(&a.views)?;
    let optimizers: Vec<OptimizerKind> = a
        .optimizers
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<OptimizerKind>()
                .map_err(anyhow::Error::msg)
        })
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let twins = Twins::new(&skel)?;
    // Render every view once; observations are prepared once per image.
    let mut images = Vec::new(); // (view index, frame index, observation)
    let mut truths = Vec::new();
    for (vi, &yaw) in views.iter().enumerate() {
        let seq = render_view(&skel, &motion, a.every, yaw, a.noise)?;
        for (k, m) in seq.masks.iter().enumerate() {
            let obs = Observation::from_mask(m, &ObserveParams::default())
                .with_context(|| format!("view {yaw}°, frame {}", k + 1))?;
            images.push((vi, k, obs));
        }
        truths.push(seq);
    }
    let jobs: Vec<(usize, OptimizerKind, u64)> = (0..images.len())
        .flat_map(|i| {
            optimizers
                .iter()
                .flat_map(move |&o| (1..=a.seeds).map(move |s| (i, o, s)))
        })
        .collect();
    // The fitness of each image's truth (projected onto the subspace), once per image.
    let mut fitness = haga::fitness::FitnessParams {
        cost: a.cost,
        ..Default::default()
    };
    a.body.apply(&mut fitness)?;
    let mut buf = FitnessBuffers::default();
    let truth_costs: Vec<f64> = images
        .iter()
        .map(|(vi, k, obs)| {
            let truth = &truths[*vi].truth_camera[*k];
            Fitness::new(&model, obs, fitness)
                .cost_subspace(truth.root_rotation, &model.project(&truth.joints), &mut buf)
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    let bar = crate::progress::bar(jobs.len() as u64, "estimating");
    let run_job =
        |&(i, opt, seed): &(usize, OptimizerKind, u64)| -> Result<(ImageResult, Trace, Vec<f64>)> {
            let (vi, k, obs) = &images[i];
            let truth = &truths[*vi].truth_camera[*k];
            let params = EstimateParams {
                optimizer: opt,
                budget: a.budget,
                pitch_deg: a.tilt,
                roll_deg: a.tilt,
                fitness,
                haga: a.haga.settings(),
                paired: a.paired,
                ..EstimateParams::default()
            };
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(frame_seed(seed, i));
            let mut trace = Trace::default();
            let t = std::time::Instant::now();
            let e = estimate_observed(&model, obs, &params, &mut rng, &mut trace)?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            let raw = joint_error_deg(&e.joints, &truth.joints);
            let mut mirrored = vec![0.0; e.joints.len()];
            twins.mirror_joints(&e.joints, &mut mirrored);
            let mir = joint_error_deg(&mirrored, &truth.joints);
            let true_yaw = heading_of_root(truth.root_rotation)[0];
            let truth_cost = truth_costs[i];
            bar.inc(1);
            Ok((
                ImageResult {
                    cost: e.cost,
                    truth_cost,
                    raw,
                    lr: raw.min(mir),
                    yaw: wrap_deg(e.heading[0] - true_yaw).abs(),
                    flipped: mir < raw,
                    ms,
                    evaluations: e.evaluations,
                },
                trace,
                e.joints,
            ))
        };
    let results: Vec<(ImageResult, Trace, Vec<f64>)> = if a.paired {
        with_threads(Some(a.threads.max(2)), || {
            jobs.iter().map(run_job).collect::<Result<Vec<_>>>()
        })?
    } else {
        with_threads(Some(a.threads), || {
            jobs.par_iter().map(run_job).collect::<Result<Vec<_>>>()
        })?
    };
    bar.finish_and_clear();
    // Per-image CSV.
    let mut csv = String::from(
        "view_deg,frame,optimizer,seed,cost,truth_cost,raw_deg,lr_deg,yaw_error_deg,flipped,milliseconds,evaluations\n",
    );
    for ((i, o, s), (r, _, _)) in jobs.iter().zip(&results) {
        let (vi, k, _) = &images[*i];
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.3},{},{:.2},{}\n",
            views[*vi],
            truths[*vi].source_frames[*k] + 1,
            o.name(),
            s,
            r.cost,
            r.truth_cost,
            r.raw,
            r.lr,
            r.yaw,
            u8::from(r.flipped),
            r.ms,
            r.evaluations
        ));
    }
    write_output(&a.out.join("images.csv"), csv.as_bytes())?;
    // Reference rows over all images.
    let all_truth: Vec<_> = images
        .iter()
        .map(|(vi, k, _)| truths[*vi].truth_camera[*k].clone())
        .collect();
    let (floor, mean_pose) = reference_errors(&model, &all_truth);
    // The table: per view and optimizer, per-seed means, then mean ± std over seeds.
    let mut md = String::new();
    outln!(
        md,
        "Single-image estimation: {} (every {} frames), noise {}, budget {} evaluations, {} seeds, {}; HAGA with N = {} and its first round from {}.",
        amc_path.display(),
        a.every,
        a.noise,
        a.budget,
        a.seeds,
        if a.paired {
            format!(
                "images one at a time, each on {} threads scoring HAGA's and AGA's offspring in pairs",
                a.threads.max(2)
            )
        } else {
            format!("{} thread(s) running images in parallel", a.threads)
        },
        a.haga.haga_archive,
        if a.haga.settings().each_centre {
            "every k-means centre"
        } else {
            "one random k-means centre"
        }
    );
    outln!(
        md,
        "Reference rows over the same images: subspace floor {floor:.2}°, mean pose {mean_pose:.2}°. The last column is the share of images on which the optimizer found a cost no higher than that of the truth projected onto the subspace (with the true global rotation): where it is high, the error is the fitness's, not the search's.\n"
    );
    outln!(
        md,
        "| view | optimizer | evaluations | error raw (°) | error L/R-resolved (°) | yaw error (°) | L/R flips (%) | ms per image | cost ≤ truth's (%) |"
    );
    outln!(md, "|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    let mut view_sets: Vec<(String, Vec<usize>)> = views
        .iter()
        .enumerate()
        .map(|(vi, v)| (format!("{v}°"), vec![vi]))
        .collect();
    if views.len() > 1 {
        view_sets.push(("all".into(), (0..views.len()).collect()));
    }
    for (label, vis) in &view_sets {
        for &opt in &optimizers {
            let mut per_seed: Vec<[f64; 6]> = Vec::new();
            let mut evals = 0usize;
            let mut count = 0usize;
            for seed in 1..=a.seeds {
                let sel: Vec<&ImageResult> = jobs
                    .iter()
                    .zip(&results)
                    .filter(|((i, o, s), _)| *o == opt && *s == seed && vis.contains(&images[*i].0))
                    .map(|(_, r)| &r.0)
                    .collect();
                let n = sel.len().max(1) as f64;
                evals += sel.iter().map(|r| r.evaluations).sum::<usize>();
                count += sel.len();
                per_seed.push([
                    sel.iter().map(|r| r.raw).sum::<f64>() / n,
                    sel.iter().map(|r| r.lr).sum::<f64>() / n,
                    sel.iter().map(|r| r.yaw).sum::<f64>() / n,
                    100.0 * sel.iter().filter(|r| r.flipped).count() as f64 / n,
                    sel.iter().map(|r| r.ms).sum::<f64>() / n,
                    100.0 * sel.iter().filter(|r| r.cost <= r.truth_cost).count() as f64 / n,
                ]);
            }
            let col = |j: usize| per_seed.iter().map(|r| r[j]).collect::<Vec<f64>>();
            outln!(
                md,
                "| {label} | {} | {:.0} | {} | {} | {} | {} | {} | {} |",
                opt.name(),
                evals as f64 / count.max(1) as f64,
                pm(&col(0), 2),
                pm(&col(1), 2),
                pm(&col(2), 1),
                pm(&col(3), 0),
                pm(&col(4), 0),
                pm(&col(5), 0)
            );
            rows.push(json!({
                "view": label,
                "optimizer": opt.name(),
                "evaluations": evals as f64 / count.max(1) as f64,
                "raw_deg": mean_std(&col(0)),
                "lr_deg": mean_std(&col(1)),
                "yaw_error_deg": mean_std(&col(2)),
                "flips_percent": mean_std(&col(3)),
                "ms_per_image": mean_std(&col(4)),
                "found_cost_at_most_truth_percent": mean_std(&col(5)),
            }));
        }
    }
    write_output(&a.out.join("static.md"), md.as_bytes())?;
    super::write_json(
        &a.out.join("static.json"),
        &json!({
            "amc": amc_path.display().to_string(),
            "every": a.every, "noise": a.noise, "budget": a.budget, "seeds": a.seeds,
            "threads": if a.paired { a.threads.max(2) } else { a.threads },
            "paired": a.paired, "views": views,
            "haga_archive": a.haga.haga_archive,
            "haga_first_round": a.haga.haga_first_round,
            "floor_deg": floor, "mean_pose_deg": mean_pose, "rows": rows,
        }),
    )?;
    // Table 3-style example: the middle image of the last view, HAGA (or the first
    // optimizer), seed 1.
    let opt0 = optimizers[0];
    let vi = views.len() - 1;
    let k = truths[vi].truth_camera.len() / 2;
    let idx = images
        .iter()
        .position(|(v, kk, _)| *v == vi && *kk == k)
        .context("no example image")?;
    let j = jobs
        .iter()
        .position(|&(i, o, s)| i == idx && o == opt0 && s == 1)
        .context("no example job")?;
    let truth = &truths[vi].truth_camera[k];
    let est = &results[j].2;
    let mut t3 = String::new();
    outln!(
        t3,
        "Example frame (Table 3 style): frame {} of {}, view {}°, {} seed 1{}.\n",
        truths[vi].source_frames[k] + 1,
        amc_path.display(),
        views[vi],
        opt0.name(),
        if results[j].0.flipped {
            "; the left–right mirrored estimate is shown (it is the closer one)"
        } else {
            ""
        }
    );
    let mut shown = est.clone();
    if results[j].0.flipped {
        twins.mirror_joints(est, &mut shown);
    }
    outln!(t3, "| joint DOF | truth (°) | estimate (°) | error (°) |");
    outln!(t3, "|---|---|---|---|");
    for name in [
        "lowerback.rx",
        "lfemur.rx",
        "lfemur.rz",
        "ltibia.rx",
        "rfemur.rx",
        "rfemur.rz",
        "rtibia.rx",
        "lhumerus.rx",
        "lradius.rx",
        "rhumerus.rx",
        "rradius.rx",
        "head.rx",
    ] {
        if let Some(d) = model.dof_names.iter().position(|n| n == name) {
            outln!(
                t3,
                "| {name} | {:.1} | {:.1} | {:.1} |",
                truth.joints[d],
                shown[d],
                wrap_deg(shown[d] - truth.joints[d]).abs()
            );
        }
    }
    write_output(&a.out.join("table3.md"), t3.as_bytes())?;
    // Fig. 8: per-component spread across HAGA rounds on the example image.
    let mut written = Vec::new();
    if let Some(jh) = jobs
        .iter()
        .position(|&(i, o, s)| i == idx && o == OptimizerKind::Haga && s == 1)
    {
        written = png_and_svg(
            &a.out.join("fig8"),
            (1000, 600),
            &SpreadFigure(&results[jh].1, model.dim()),
        )?;
    }
    let mut text = md.clone();
    outln!(text, "\n{t3}");
    for f in ["static.md", "static.json", "images.csv", "table3.md"] {
        outln!(text, "wrote {}", a.out.join(f).display());
    }
    for f in written {
        outln!(text, "wrote {}", f.display());
    }
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}

/// Fig. 8: the spread (Eq. 7) of every gene across HAGA's rounds.
struct SpreadFigure<'a>(&'a Trace, usize);

impl Figure for SpreadFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let rounds: Vec<&(usize, usize, f64, Vec<f64>)> = self
            .0
            .rounds
            .iter()
            .filter(|r| r.3.iter().any(|s| *s > 0.0))
            .collect();
        root.fill(&WHITE).map_err(pe)?;
        let top = rounds
            .iter()
            .flat_map(|r| r.3.iter().copied())
            .fold(1e-3f64, f64::max)
            * 1.1;
        let last = rounds.iter().map(|r| r.0).max().unwrap_or(1).max(2);
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Per-gene spread of the N best chromosomes across HAGA rounds (Fig. 8)",
                ("sans-serif", 22),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(1..last, 0.0..top)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc("round")
            .y_desc("standard deviation (gene units)")
            .draw()
            .map_err(pe)?;
        let n = rounds.first().map_or(0, |r| r.3.len());
        for g in 0..n {
            let label = match g {
                0 => "yaw".to_string(),
                1 => "pitch".to_string(),
                2 => "roll".to_string(),
                k => format!("x_s,{}", k - 2),
            };
            let c = colour(g);
            labelled_line(
                &mut chart,
                rounds.iter().map(|r| (r.0, r.3[g])),
                c,
                2,
                label,
            )?;
        }
        let _ = self.1;
        legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    }
}

/// The Table 4 test sequences: (group, motion type, ASF, AMC).
const TABLE4: [(&str, &str, &str, &str); 8] = [
    ("same subject", "walking", "07.asf", "07_02.amc"),
    ("same subject", "walking", "07.asf", "07_04.amc"),
    ("same subject", "running", "09.asf", "09_03.amc"),
    ("same subject", "running", "09.asf", "09_04.amc"),
    ("another subject", "walking", "35.asf", "35_01.amc"),
    ("another subject", "walking", "35.asf", "35_02.amc"),
    ("another subject", "running", "35.asf", "35_17.amc"),
    ("another subject", "running", "35.asf", "35_18.amc"),
];

/// A subspace learned from the given trials of one subject (seed 1).
/// One training trial: skeleton, motion and, optionally, a 1-based inclusive frame range.
type Trial = (&'static str, &'static str, Option<(usize, usize)>);

/// Learns one subspace from several trials (each with its own skeleton).
fn learn(ctx: &Context, trials: &[Trial]) -> Result<MotionSubspace> {
    let mut loaded = Vec::new();
    for &(asf, amc, _) in trials {
        let (_, s) = ctx.skeleton(Path::new(asf))?;
        let (_, m) = ctx.motion(Path::new(amc), &s)?;
        loaded.push((s, m));
    }
    let mut sets = Vec::new();
    for ((s, m), &(_, amc, range)) in loaded.iter().zip(trials) {
        let mut set = TrainingSet::whole(amc, s, m);
        if let Some((a, b)) = range {
            if a == 0 || b < a || b > m.len() {
                bail!("{amc}: frames {a}..{b} outside 1..{}", m.len());
            }
            set.frames = a - 1..b;
        }
        sets.push(set);
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    Ok(SubspaceParams::default().fit(&sets, &mut rng)?)
}

/// Names of trials for the table's caption.
fn trial_names(trials: &[Trial]) -> String {
    trials
        .iter()
        .map(|(_, amc, r)| match r {
            Some((a, b)) => format!("{amc} (frames {a}–{b})"),
            None => (*amc).to_string(),
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

/// Each trial's name (with its frame range), for the JSON.
fn trial_list(trials: &[Trial]) -> Vec<String> {
    trials
        .iter()
        .map(|t| trial_names(std::slice::from_ref(t)))
        .collect()
}

/// The training trials of `haga experiment table4 --models`: the paper's single sequences,
/// every trial of the training subjects, or those plus another subject's walking.
const WALK_PAPER: &[Trial] = &[("07.asf", "07_01.amc", None)];
const RUN_PAPER: &[Trial] = &[("09.asf", "09_02.amc", None)];
const WALK_ALL: &[Trial] = &[
    ("07.asf", "07_01.amc", None),
    ("07.asf", "07_02.amc", None),
    ("07.asf", "07_04.amc", None),
    ("07.asf", "07_05.amc", None),
];
/// Subject 07's walks and the two forward-walking stretches of 09_12 ("navigate"): frames
/// 1–300 and 1401–1850, where the root moves along its own heading (judged from the root
/// trajectory: the walking direction stays within about 30° of the root's yaw, against
/// ≈ 180° in the backward stretch 631–841 and ≈ 90° in the sideways one 961–1201).
const WALK_MULTI: &[Trial] = &[
    ("07.asf", "07_01.amc", None),
    ("07.asf", "07_02.amc", None),
    ("07.asf", "07_04.amc", None),
    ("07.asf", "07_05.amc", None),
    ("09.asf", "09_12.amc", Some((1, 300))),
    ("09.asf", "09_12.amc", Some((1401, 1850))),
];
const RUN_ALL: &[Trial] = &[
    ("09.asf", "09_01.amc", None),
    ("09.asf", "09_02.amc", None),
    ("09.asf", "09_03.amc", None),
    ("09.asf", "09_04.amc", None),
    ("09.asf", "09_05.amc", None),
];

fn run_table4(ctx: &Context, a: Table4Args) -> Result<Outcome> {
    if a.seeds == 0 || a.every == 0 {
        bail!("--seeds and --every must be at least 1");
    }
    let views = parse_views(&a.views)?;
    let rate = haga::mocap::CMU_FRAME_RATE / a.every as f64;
    let multi = a.models != "paper";
    let (walk_trials, run_trials) = match a.models.as_str() {
        "all-trials" => (WALK_ALL, RUN_ALL),
        "multi-subject" => (WALK_MULTI, RUN_ALL),
        _ => (WALK_PAPER, RUN_PAPER),
    };
    let walk = learn(ctx, walk_trials)?;
    let run = learn(ctx, run_trials)?;
    let sigma_walk = super::track::smoothing(a.smooth, a.paper, rate, &walk)?;
    let sigma_run = super::track::smoothing(a.smooth, a.paper, rate, &run)?;
    let relabel = a.relabel.switch(a.paper)?;
    check_tracks_with_adapt(&a.search, a.adapt)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let only: Option<Vec<String>> = a.only.as_ref().map(|s| {
        s.split(',')
            .map(|t| t.trim().trim_end_matches(".amc").to_string())
            .collect()
    });
    // The tracker settings in effect (defaults, `--paper` and overrides).
    let mut eff = track_params(a.paper, 30.0, &a.search);
    a.body.apply(&mut eff.init.fitness)?;
    let passes = if a.adapt { 1 } else { eff.passes };
    let tracks = if a.adapt { 1 } else { eff.tracks };
    let fuse = if passes > 1 { eff.fuse_deg } else { 0.0 };
    let scanned = [&walk, &run].map(|m| haga::track::scan_poses(m, eff.scan_spacing_deg).len());
    let mut md = String::new();
    outln!(
        md,
        "Tracking (Table 4 setting): every {} frames ({} Hz), noise {}, {} seeds per row, {} tracker{} (initialised by `{}` with {} evaluations; {} pass{}{}, temporal prior {}{}){}, smoothed over σ = {:.2} / {:.2} frames (walking / running); walking model from {} (m = {}, {} training poses scanned), running model from {} (m = {}, {} scanned).{}\n",
        a.every,
        haga::mocap::CMU_FRAME_RATE / a.every as f64,
        a.noise,
        a.seeds,
        if a.paper {
            "the paper's"
        } else {
            "the default"
        },
        if a.adapt {
            " with posture adaptation"
        } else {
            ""
        },
        eff.init.optimizer.name(),
        eff.init.budget,
        passes,
        if passes == 1 { "" } else { "es" },
        if fuse > 0.0 {
            format!(" fused where they agree within {fuse}°")
        } else {
            String::new()
        },
        eff.temporal_prior,
        if tracks > 1 {
            format!(
                ", best of {tracks} independent tracks by summed cost{}{}",
                if eff.tie_margin > 0.0 {
                    format!(" (the smoother within {:.0} %)", 100.0 * eff.tie_margin)
                } else {
                    String::new()
                },
                if eff.fuse_tracks && fuse > 0.0 {
                    ", fused where they agree"
                } else {
                    ""
                }
            )
        } else {
            String::new()
        },
        if eff.twin_pass && !a.adapt {
            ", then the twin check (a pass from the written track's depth twin, kept when its summed cost is lower by more than the tie margin)"
        } else {
            ""
        },
        sigma_walk,
        sigma_run,
        trial_names(walk_trials),
        walk.dim(),
        scanned[0],
        trial_names(run_trials),
        run.dim(),
        scanned[1],
        if multi {
            " Same-subject rows are left out: their test trials are training trials here."
        } else {
            ""
        }
    );
    outln!(
        md,
        "| group | sequence | view | frames | μ_seq L/R (°) | μ_seq raw (°) | σ_seq (°) | MPJPE (mm) | frames/s | evals/frame | reinit | flips | turned | twin | twin pass | floor (°) | mean pose (°) |{}",
        if a.adapt {
            " δ RMS (°) | δ error (°) | true δ RMS (°) | fit cost before → after |"
        } else {
            ""
        }
    );
    outln!(
        md,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|{}",
        if a.adapt { "---|---|---|---|" } else { "" }
    );
    let mut rows = Vec::new();
    for (group, kind, asf, amc) in TABLE4 {
        let stem = amc.trim_end_matches(".amc");
        if only.as_ref().is_some_and(|o| !o.iter().any(|x| x == stem))
            || (multi && group == "same subject")
        {
            continue;
        }
        let (model, sigma) = if kind == "walking" {
            (&walk, sigma_walk)
        } else {
            (&run, sigma_run)
        };
        let (_, skel): (PathBuf, Skeleton) = ctx.skeleton(Path::new(asf))?;
        let (_, motion): (PathBuf, Motion) = ctx.motion(Path::new(amc), &skel)?;
        for &yaw in &views {
            let seq = render_view(&skel, &motion, a.every, yaw, a.noise)?;
            let obs = super::observe_masks(&seq.masks, &format!("{amc} view {yaw}° "))?;
            let (floor, mean_pose) = reference_errors(model, &seq.truth);
            let mut per: Vec<[f64; PER_SEED_COLUMNS.len()]> = Vec::new();
            let mut adaptations: Vec<haga::track::Adaptation> = Vec::new();
            // Per seed: δ RMS, δ error, true δ RMS, fit cost before, after.
            let mut offsets: Vec<[f64; 5]> = Vec::new();
            for seed in 1..=a.seeds {
                let mut params = track_params(a.paper, seq.frame_rate, &a.search);
                a.body.apply(&mut params.init.fitness)?;
                params.check()?;
                let (mut tracked, used) = if a.adapt {
                    let (tracked, adaptation, adapted) = with_threads(a.threads, || {
                        track_adapted_observations(
                            model,
                            &params,
                            &haga::track::AdaptParams::default(),
                            seed,
                            &obs,
                        )
                    })?;
                    adaptations.push(adaptation);
                    (tracked, adapted)
                } else {
                    let tracked = with_threads(a.threads, || {
                        track_observations(
                            model,
                            params,
                            seed,
                            obs.len(),
                            super::frames::DEFAULT_MAX_GAP,
                            |k| Ok(Some(obs[k].clone())),
                            |_, _| Ok(()),
                        )
                    })?;
                    (tracked, model.clone())
                };
                super::track::finish_track(&used, &mut tracked, sigma, relabel)?;
                let est = tracked.motion(seq.frame_rate);
                let r = evaluate(&skel, &seq.truth_camera, &est.frames)?;
                let (fps, evals, reinit, flips) = tracked.figures();
                if let Some(ad) = adaptations.last().filter(|_| a.adapt) {
                    let truth = true_offset(model, &skel, &seq.truth, &ad.dofs, r.lr_mirrored)?;
                    let n = ad.dofs.len().max(1) as f64;
                    let rms = |v: &mut dyn Iterator<Item = f64>| {
                        (v.map(|x| x * x).sum::<f64>() / n).sqrt()
                    };
                    let fitted: Vec<f64> = ad.dofs.iter().map(|&k| ad.offset[k]).collect();
                    let (before, after) = ad
                        .steps
                        .first()
                        .zip(ad.steps.last())
                        .map_or((f64::NAN, f64::NAN), |(f, l)| (f.cost_before, l.cost_after));
                    offsets.push([
                        rms(&mut fitted.iter().copied()),
                        rms(&mut fitted.iter().zip(&truth).map(|(f, t)| f - t)),
                        rms(&mut truth.iter().copied()),
                        before,
                        after,
                    ]);
                }
                per.push([
                    r.mu_seq_lr_deg,
                    r.mu_seq_deg,
                    r.sigma_seq_lr_deg,
                    r.mpjpe_mm,
                    fps,
                    evals,
                    reinit as f64,
                    flips as f64,
                    f64::from(u8::from(tracked.run.turned)),
                    f64::from(u8::from(tracked.run.twin)),
                    tracked.relabelled as f64,
                    f64::from(u8::from(tracked.run.twin_won)),
                ]);
                eprintln!(
                    "{stem} view {yaw}° seed {seed}: μ_seq {:.2}° L/R, {:.2}° raw, {fps:.1} frames/s",
                    r.mu_seq_lr_deg, r.mu_seq_deg
                );
            }
            let col = |j: usize| per.iter().map(|r| r[j]).collect::<Vec<f64>>();
            let turned_starts = col(8).iter().sum::<f64>();
            let twin_starts = col(9).iter().sum::<f64>();
            let twin_passes = col(11).iter().sum::<f64>();
            let mean = |j: usize| mean_std(&col(j)).0;
            let ocol = |j: usize| offsets.iter().map(|r| r[j]).collect::<Vec<f64>>();
            let omean = |j: usize| mean_std(&ocol(j)).0;
            let adapt_cells = if a.adapt {
                format!(
                    " {:.2} | {:.2} | {:.2} | {:.3} → {:.3} |",
                    omean(0),
                    omean(1),
                    omean(2),
                    omean(3),
                    omean(4)
                )
            } else {
                String::new()
            };
            outln!(
                md,
                "| {group} | {stem} ({kind}) | {yaw}° | {} | {} | {} | {:.2} | {:.0} | {:.1} | {:.0} | {:.1} | {:.1} | {}/{} | {}/{} | {}/{} | {floor:.2} | {mean_pose:.2} |{adapt_cells}",
                obs.len(),
                pm(&col(0), 2),
                pm(&col(1), 2),
                mean(2),
                mean(3),
                mean(4),
                mean(5),
                mean(6),
                mean(7),
                turned_starts,
                per.len(),
                twin_starts,
                per.len(),
                twin_passes,
                per.len()
            );
            rows.push(json!({
                "group": group, "sequence": stem, "motion": kind, "view_deg": yaw,
                "frames": obs.len(),
                "mu_seq_lr_deg": mean_std(&col(0)), "mu_seq_deg": mean_std(&col(1)),
                "sigma_seq_lr_deg": mean(2), "mpjpe_mm": mean(3), "frames_per_second": mean(4),
                "evaluations_per_frame": mean(5), "reinitialisations": mean(6), "flips": mean(7),
                "turned_starts": turned_starts, "twin_starts": twin_starts, "twin_passes_won": twin_passes,
                "relabelled_frames": mean(10),
                "floor_deg": floor, "mean_pose_deg": mean_pose,
                "per_seed": per.iter().map(|r| r.to_vec()).collect::<Vec<_>>(),
                "per_seed_columns": PER_SEED_COLUMNS,
                "adaptation": (a.adapt).then(|| json!({
                    "offset_rms_deg": mean_std(&ocol(0)), "offset_error_rms_deg": mean_std(&ocol(1)),
                    "true_offset_rms_deg": omean(2), "fit_cost_before": omean(3), "fit_cost_after": omean(4),
                    "per_seed": adaptations.iter().map(|ad| adaptation_json(model, ad)).collect::<Vec<_>>(),
                })),
            }));
        }
    }
    if rows.is_empty() {
        bail!("--only matched none of the Table 4 sequences");
    }
    write_output(&a.out.join("table4.md"), md.as_bytes())?;
    super::write_json(
        &a.out.join("table4.json"),
        &json!({
            "every": a.every, "noise": a.noise, "seeds": a.seeds, "views": views,
            "paper_mode": a.paper, "adapt": a.adapt, "temporal_prior": eff.temporal_prior,
            "passes": passes, "fuse_deg": fuse, "camera_distance": a.body.camera_distance, "body_part_scale": eff.init.fitness.outline.part_scale,
            "turned_start": eff.turned_start, "twin_start": eff.twin_start, "tracks": tracks, "fuse_tracks": eff.fuse_tracks, "tie_margin": eff.tie_margin, "twin_pass": eff.twin_pass && !a.adapt,
            "smoothing_sigma_frames": {"walking": sigma_walk, "running": sigma_run}, "relabel_switch_deg": relabel, "init_budget": eff.init.budget, "init_optimizer": eff.init.optimizer.name(),
            "lambda": eff.lambda, "mu": eff.mu, "generations": eff.generations, "scan_spacing_deg": eff.scan_spacing_deg, "flip_margin": super::track::margin_json(eff.flip_margin), "flip_frames": eff.flip_frames, "scan_poses": {"walking": scanned[0], "running": scanned[1]}, "models": a.models, "walk_trials": trial_list(walk_trials),
            "run_trials": trial_list(run_trials), "threads": rayon::current_num_threads(), "rows": rows,
        }),
    )?;
    let mut text = md;
    outln!(text, "wrote {}", a.out.join("table4.md").display());
    outln!(text, "wrote {}", a.out.join("table4.json").display());
    super::print_stdout(&text)?;
    Ok(Outcome::Ok)
}
