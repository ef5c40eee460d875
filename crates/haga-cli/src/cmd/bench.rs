//! `haga bench`: speed figures printed from the real code paths (single thread).

use super::Context;
use crate::{Outcome, outln};
use anyhow::Result;
use haga::render::silhouette::{ViewParams, sequence_camera, staged_pose};
use haga::render::{OutlineBuffers, OutlineModel, OutlineParams, SilhouetteRenderer};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Arguments of `haga bench`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, clap::Subcommand)]
enum What {
    /// Fitness figures (target: one full evaluation ≤ 50 µs on one core): shape contexts of
    /// 100 points, the 100×100 Eq. (3) cost, and pose → outline → descriptors → cost, on
    /// silhouettes of a walk rendered by the independent renderer (side view, noise 1).
    Fitness {
        /// Skeleton (ASF).
        #[arg(long, default_value = "07.asf")]
        asf: PathBuf,
        /// Motion (AMC): the model is learned from it, silhouettes are rendered from it.
        #[arg(long, default_value = "07_01.amc")]
        amc: PathBuf,
        /// Seconds to measure each figure.
        #[arg(long, default_value_t = 2.0)]
        seconds: f64,
        /// Also write the pairs of 100-point sets (observation, model outline) as JSON for
        /// the OpenCV peer benchmark (`bench/opencv_shape_context.py`).
        #[arg(long, value_name = "FILE")]
        dump_points: Option<PathBuf>,
        /// Number of pairs to dump / cycle through.
        #[arg(long, default_value_t = 40)]
        pairs: usize,
    },
    /// Outlines per second of the fitness body model (target ≥ 20,000 on one core), and the
    /// test renderer's frames per second.
    Outline {
        /// Skeleton (ASF).
        #[arg(long, default_value = "07.asf")]
        asf: PathBuf,
        /// Poses to cycle through (AMC).
        #[arg(long, default_value = "07_01.amc")]
        amc: PathBuf,
        /// Seconds to measure each figure.
        #[arg(long, default_value_t = 3.0)]
        seconds: f64,
        /// Grid cells per rest height.
        #[arg(long, default_value_t = OutlineParams::default().cells)]
        cells: usize,
    },
    /// Tracking speed (target: ≥ 30 tracked frames per second on this 2-core machine with
    /// default settings): a model learned from one motion tracks another, rendered by the
    /// independent renderer at 30 Hz (noise 1), as `haga demo` does; the figures of the
    /// fastest of `--runs` runs, with the HAGA initialisation and the tracked frames apart.
    Track(TrackArgs),
    /// Single-image speed (target: ≤ 100 ms per image with HAGA): HAGA estimates silhouettes
    /// of a walk rendered by the independent renderer (every 16th frame, noise 1), on one
    /// thread and with its offspring scored in pairs on two (`haga estimate`'s default);
    /// the milliseconds per image of the fastest of `--runs` runs of each, interleaved.
    Estimate(EstimateArgs),
}

/// Arguments of `haga bench estimate`.
#[derive(Debug, clap::Args)]
struct EstimateArgs {
    /// Skeleton of both motions (ASF).
    #[arg(long, default_value = "07.asf")]
    asf: PathBuf,
    /// Training motion (AMC).
    #[arg(long, default_value = "07_01.amc")]
    train: PathBuf,
    /// Test motion (AMC), rendered every `--every` frames.
    #[arg(long, default_value = "07_02.amc")]
    test: PathBuf,
    /// Use every N-th frame of the test motion.
    #[arg(long, default_value_t = 16)]
    every: usize,
    /// Camera azimuth relative to the subject's heading (90 = side view).
    #[arg(long, default_value_t = 90.0)]
    view: f64,
    /// Evaluations per image.
    #[arg(long, default_value_t = 1500)]
    budget: usize,
    /// Runs of each mode; the fastest is reported.
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Seed of the model, the noise and the searches.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Arguments of `haga bench track`.
#[derive(Debug, clap::Args)]
struct TrackArgs {
    /// The training and test motions (as in `haga demo`).
    #[command(flatten)]
    motions: super::demo::DemoMotions,
    /// Camera azimuth relative to the subject's heading (90 = side view).
    #[arg(long, default_value_t = 90.0)]
    view: f64,
    /// Track only the first N frames (at 30 Hz) of the test motion.
    #[arg(long, value_name = "N")]
    frames: Option<usize>,
    /// Runs; the fastest is reported (all must give the same track).
    #[arg(long, default_value_t = 3)]
    runs: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of the model, the noise and the tracker.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The paper's tracker (`TrackParams::paper()`).
    #[arg(long)]
    paper: bool,
}

/// Rounds each figure is split into; the fastest round is reported.
const ROUNDS: usize = 8;

/// Runs `f` repeatedly for about `secs`, in [`ROUNDS`] rounds, and returns the (calls,
/// elapsed) of the round with the least time per call: other work on a shared machine only
/// ever adds time, so the fastest round is the least disturbed one.
fn time_for(secs: f64, mut f: impl FnMut(usize)) -> (usize, Duration) {
    let budget = Duration::from_secs_f64(secs.max(0.1) / ROUNDS as f64);
    let mut n = 0;
    let mut best: Option<(usize, Duration)> = None;
    for _ in 0..ROUNDS {
        let start = Instant::now();
        let first = n;
        while start.elapsed() < budget {
            for _ in 0..16 {
                f(n);
                n += 1;
            }
        }
        let round = (n - first, start.elapsed());
        let faster = best.is_none_or(|(bn, bt)| {
            (round.1.as_secs_f64() / round.0 as f64) < (bt.as_secs_f64() / bn as f64)
        });
        if faster {
            best = Some(round);
        }
    }
    best.unwrap_or((1, Duration::ZERO))
}

/// Runs `haga bench`.
pub fn run(ctx: &Context, args: Args) -> Result<Outcome> {
    match args.what {
        What::Fitness {
            asf,
            amc,
            seconds,
            dump_points,
            pairs,
        } => fitness(
            ctx,
            &asf,
            &amc,
            seconds,
            dump_points.as_deref(),
            pairs.max(1),
        ),
        What::Track(a) => track(ctx, &a),
        What::Estimate(a) => estimate(ctx, &a),
        What::Outline {
            asf,
            amc,
            seconds,
            cells,
        } => {
            let (_, skel) = ctx.skeleton(&asf)?;
            let (_, motion) = ctx.motion(&amc, &skel)?;
            let params = OutlineParams {
                cells,
                ..Default::default()
            };
            let model = OutlineModel::new(&skel, params);
            let mut buf = OutlineBuffers::default();
            // The grid and kernel figures, once per frame (outside the timed rounds, which
            // repeat frames a varying number of times).
            let (mut evals, mut grid, mut failures) = (0usize, 0usize, 0usize);
            for p in &motion.frames {
                match model.outline(p, &mut buf) {
                    Ok(_) => {
                        evals += buf.evaluations;
                        let (nx, ny, _, _) = buf.field();
                        grid += nx * ny;
                    }
                    Err(_) => failures += 1,
                }
            }
            let outlined = (motion.len() - failures).max(1) as f64;
            let (n, t) = time_for(seconds, |i| {
                let _ = model.outline(&motion.frames[i % motion.len()], &mut buf);
            });
            let per = t.as_secs_f64() / n as f64;
            let renderer = SilhouetteRenderer::new(&skel);
            let (cam, _) = sequence_camera(&skel, &motion.frames, &ViewParams::default())?;
            let (rn, rt) = time_for(seconds.min(2.0), |i| {
                let _ = renderer.render(&staged_pose(&motion.frames[i % motion.len()], true), &cam);
            });
            let mut out = String::new();
            outln!(
                out,
                "fitness body outline ({} poses of {}, {} points, {} cells per height, one thread, fastest of 8 rounds)",
                motion.len(),
                amc.display(),
                params.points,
                cells
            );
            outln!(out, "  outlines per second   {:.0}", 1.0 / per);
            outln!(out, "  time per outline      {:.1} µs", per * 1e6);
            outln!(out, "  grid nodes (mean)     {:.0}", grid as f64 / outlined);
            outln!(
                out,
                "  kernel evaluations    {:.0} per outline",
                evals as f64 / outlined
            );
            outln!(out, "  failed outlines       {failures}");
            outln!(
                out,
                "  vector instructions   {}",
                haga::shape::vector_instructions()
            );
            outln!(
                out,
                "  target                ≥ 20000 per second: {}",
                if 1.0 / per >= 20_000.0 {
                    "met"
                } else {
                    "NOT met"
                }
            );
            outln!(
                out,
                "independent test renderer ({}x{})",
                cam.width,
                cam.height
            );
            outln!(
                out,
                "  frames per second     {:.0}",
                rn as f64 / rt.as_secs_f64()
            );
            super::print_stdout(&out)?;
            Ok(Outcome::Ok)
        }
    }
}

fn fitness(
    ctx: &Context,
    asf: &std::path::Path,
    amc: &std::path::Path,
    seconds: f64,
    dump: Option<&std::path::Path>,
    pairs: usize,
) -> Result<Outcome> {
    use haga::fitness::{Fitness, FitnessBuffers, FitnessParams};
    use haga::kinematics::Kinematics;
    use haga::render::silhouette::add_noise;
    use haga::shape::{CostKind, Descriptors, Observation, ObserveParams, matching_cost};
    use haga::subspace::{SubspaceParams, TrainingSet};
    use rand::SeedableRng;
    let (_, skel) = ctx.skeleton(asf)?;
    let (_, motion) = ctx.motion(amc, &skel)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
    let sub =
        SubspaceParams::default().fit(&[TrainingSet::whole("train", &skel, &motion)], &mut rng)?;
    let renderer = SilhouetteRenderer::new(&skel);
    let (cam, _) = sequence_camera(&skel, &motion.frames, &ViewParams::default())?;
    let fk = Kinematics::new(&skel);
    let step = (motion.len() / pairs).max(1);
    let mut obs = Vec::new();
    let mut globals = Vec::new();
    for f in (0..motion.len()).step_by(step).take(pairs) {
        let pose = staged_pose(&motion.frames[f], true);
        let mask = add_noise(&renderer.render(&pose, &cam)?, 1, &mut rng);
        obs.push(Observation::from_mask(&mask, &ObserveParams::default())?);
        globals.push(cam.pose_in_view(&pose, &fk).root_rotation);
    }
    // Model outlines of a nearby training pose (the typical case inside a search).
    let model = OutlineModel::new(&skel, OutlineParams::default());
    let mut ob = OutlineBuffers::default();
    let mut model_points = Vec::new();
    for (k, g) in globals.iter().enumerate() {
        let mut p = motion.frames[(k * step + 3) % motion.len()].clone();
        p.root_rotation = *g;
        model_points.push(model.outline(&p, &mut ob)?.to_vec());
    }
    let params = haga::shape::ShapeContextParams::default();
    let mut d = Descriptors::default();
    let (n1, t1) = time_for(seconds, |i| {
        let _ = params.compute(&model_points[i % model_points.len()], &mut d);
    });
    let descs: Vec<Descriptors> = model_points
        .iter()
        .map(|p| {
            let mut d = Descriptors::default();
            params.compute(p, &mut d).map(|_| d)
        })
        .collect::<Result<_, _>>()?;
    let mut sink = 0.0;
    let (n2, t2) = time_for(seconds, |i| {
        let k = i % descs.len();
        sink += matching_cost(&obs[k].descriptors, &descs[k], CostKind::Paper);
    });
    let (n2b, t2b) = time_for(seconds.min(1.0), |i| {
        let k = i % descs.len();
        sink += haga::shape::cost::cost_matrix(&obs[k].descriptors, &descs[k]).len() as f64;
    });
    let fits: Vec<Fitness> = obs
        .iter()
        .map(|o| Fitness::new(&sub, o, FitnessParams::default()))
        .collect();
    let mut fb = FitnessBuffers::default();
    let mut failures = 0;
    let (n3, t3) = time_for(seconds, |i| {
        let k = i % fits.len();
        let xs = &sub.coords[(k * step + 3) % sub.coords.len()];
        match fits[k].cost_subspace(globals[k], xs, &mut fb) {
            Ok(c) => sink += c,
            Err(_) => failures += 1,
        }
    });
    let us = |n: usize, t: Duration| t.as_secs_f64() * 1e6 / n as f64;
    let mut out = String::new();
    outln!(
        out,
        "fitness ({} silhouettes of {}, side view, noise 1, one thread, fastest of 8 rounds)",
        obs.len(),
        amc.display()
    );
    outln!(
        out,
        "  vector instructions               {}",
        haga::shape::vector_instructions()
    );
    outln!(
        out,
        "  shape contexts, 100 points     {:8.1} µs",
        us(n1, t1)
    );
    outln!(
        out,
        "  Eq. (3) cost, 100 x 100        {:8.1} µs",
        us(n2, t2)
    );
    outln!(
        out,
        "  full χ² matrix, 100 x 100      {:8.1} µs (no pruning, for comparison)",
        us(n2b, t2b)
    );
    outln!(
        out,
        "  full evaluation                {:8.1} µs  (pose → outline → descriptors → cost)",
        us(n3, t3)
    );
    outln!(
        out,
        "  evaluations per second         {:8.0}",
        1e6 / us(n3, t3)
    );
    outln!(out, "  failed evaluations             {failures}");
    outln!(
        out,
        "  target ≤ 50 µs per evaluation: {}",
        if us(n3, t3) <= 50.0 { "met" } else { "NOT met" }
    );
    if let Some(path) = dump {
        let pairs_json: Vec<_> = obs
            .iter()
            .zip(&model_points)
            .map(|(o, m)| serde_json::json!({ "query": o.points, "candidate": m }))
            .collect();
        let text = serde_json::to_string(&serde_json::json!({
            "description": "pairs of 100-point sets: query = silhouette boundary (pixels), candidate = model outline (ASF units)",
            "haga_us_per_cost": us(n2, t2),
            "haga_us_per_descriptor_pair": 2.0 * us(n1, t1),
            "pairs": pairs_json,
        }))?;
        super::write_output(path, text.as_bytes())?;
        outln!(out, "wrote {} ({} pairs)", path.display(), obs.len());
    }
    if sink.is_nan() {
        outln!(out, "(a cost was NaN)");
    }
    super::print_stdout(&out)?;
    Ok(Outcome::Ok)
}

/// `haga bench track`.
fn track(ctx: &Context, a: &TrackArgs) -> Result<Outcome> {
    use anyhow::Context as _;
    use haga::shape::{Observation, ObserveParams};
    use haga::synthetic::{SequenceParams, render_sequence};
    use rand::SeedableRng;
    let (seed, threads, runs, paper) = (a.seed, a.threads, a.runs.max(1), a.paper);
    let m = a.motions.load(ctx)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
    let model = m.learn(&mut rng)?;
    let seq = render_sequence(
        &m.test_skel,
        &m.test,
        &SequenceParams {
            seed,
            frames: a
                .frames
                .map(|f| 0..f.saturating_mul(SequenceParams::default().every)),
            view: ViewParams {
                yaw_deg: a.view,
                ..ViewParams::default()
            },
            ..SequenceParams::default()
        },
    )?;
    let n = seq.masks.len();
    let params = super::track::track_params(paper, seq.frame_rate, &Default::default());
    // (wall seconds, observation seconds, frames) per run.
    let mut best: Option<(f64, f64, Vec<haga::track::FrameResult>)> = None;
    let mut reference: Option<Vec<haga::track::FrameResult>> = None;
    let mut identical = true;
    for _ in 0..runs {
        let mut observing = Duration::ZERO;
        let tracked = super::track::with_threads(threads, || {
            super::track::track_observations(
                &model,
                params.clone(),
                seed,
                n,
                super::frames::DEFAULT_MAX_GAP,
                |k| {
                    let t = Instant::now();
                    let o = Observation::from_mask(&seq.masks[k], &ObserveParams::default())
                        .map(Some)
                        .with_context(|| format!("frame {}", k + 1));
                    observing += t.elapsed();
                    o
                },
                |_, _| Ok(()),
            )
        })?;
        match &reference {
            None => reference = Some(tracked.run.frames.clone()),
            Some(r) => {
                identical &= r
                    .iter()
                    .zip(&tracked.run.frames)
                    .all(|(a, b)| a.estimate.coords == b.estimate.coords);
            }
        }
        if best.as_ref().is_none_or(|b| tracked.seconds < b.0) {
            best = Some((tracked.seconds, observing.as_secs_f64(), tracked.run.frames));
        }
    }
    let Some((seconds, observing, frames)) = best else {
        anyhow::bail!("no run");
    };
    let (first, rest) = frames.split_first().context("no frames")?;
    let rest_ms: f64 = rest.iter().map(|r| r.millis).sum();
    let rest_evals: usize = rest.iter().map(|r| r.estimate.evaluations).sum();
    let per_frame = rest_ms / rest.len().max(1) as f64;
    let fps = n as f64 / seconds;
    let mut out = String::new();
    outln!(
        out,
        "tracking ({n} frames of {} at {} Hz, view {}°, noise 1, model from {}; {} tracker; {} threads; fastest of {runs} runs)",
        a.motions.test_amc.display(),
        seq.frame_rate,
        a.view,
        a.motions.train_amc.display(),
        if paper { "paper" } else { "default" },
        threads.unwrap_or_else(rayon::current_num_threads)
    );
    let line = |out: &mut String, label: &str, value: String| {
        outln!(out, "  {label:<40} {value}");
    };
    line(
        &mut out,
        "initialisation (frame 1)",
        format!(
            "{:.0} ms ({} evaluations)",
            first.millis, first.estimate.evaluations
        ),
    );
    line(
        &mut out,
        "tracked frames (time summed over tracks)",
        format!(
            "{per_frame:.1} ms per frame ({:.0} evaluations per frame, {:.0} µs per evaluation)",
            rest_evals as f64 / rest.len().max(1) as f64,
            rest_ms * 1e3 / rest_evals.max(1) as f64
        ),
    );
    line(
        &mut out,
        "observations (mask → shape contexts)",
        format!("{:.1} ms per frame", observing * 1e3 / n as f64),
    );
    line(
        &mut out,
        "frames per second, tracked, summed time",
        format!("{:.1}", 1e3 / per_frame.max(1e-9)),
    );
    line(
        &mut out,
        "frames per second, whole sequence",
        format!("{fps:.1} ({seconds:.2} s)"),
    );
    line(
        &mut out,
        "vector instructions",
        haga::shape::vector_instructions().into(),
    );
    line(
        &mut out,
        "runs gave the same track",
        (if identical { "yes" } else { "NO" }).into(),
    );
    line(
        &mut out,
        "target ≥ 30 frames per second (whole)",
        (if fps >= 30.0 { "met" } else { "NOT met" }).into(),
    );
    super::print_stdout(&out)?;
    Ok(if identical {
        Outcome::Ok
    } else {
        Outcome::CheckFailed
    })
}

fn estimate(ctx: &Context, a: &EstimateArgs) -> Result<Outcome> {
    use anyhow::bail;
    use haga::estimate::{EstimateParams, estimate};
    use haga::synthetic::{SequenceParams, render_sequence};
    use rand::SeedableRng;
    if a.every == 0 || a.budget == 0 {
        bail!("--every and --budget must be at least 1");
    }
    let motions = super::demo::DemoMotions {
        train_asf: a.asf.clone(),
        train_amc: a.train.clone(),
        test_asf: a.asf.clone(),
        test_amc: a.test.clone(),
    }
    .load(ctx)?;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(a.seed);
    let model = motions.learn(&mut rng)?;
    let seq = render_sequence(
        &motions.test_skel,
        &motions.test,
        &SequenceParams {
            every: a.every,
            seed: a.seed,
            view: ViewParams {
                yaw_deg: a.view,
                ..ViewParams::default()
            },
            ..SequenceParams::default()
        },
    )?;
    let obs = super::observe_masks(&seq.masks, "")?;
    // One pass over the images in a pool of `threads`: (mean ms per image, costs).
    let pass = |threads: usize| -> Result<(f64, Vec<u64>)> {
        let params = EstimateParams {
            budget: a.budget,
            paired: true,
            ..EstimateParams::default()
        };
        super::track::with_threads(Some(threads), || {
            let mut ms = 0.0;
            let mut costs = Vec::with_capacity(obs.len());
            for (k, o) in obs.iter().enumerate() {
                let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(
                    a.seed.wrapping_mul(1_000_003).wrapping_add(k as u64),
                );
                let t = Instant::now();
                let e = estimate(&model, o, &params, &mut rng)?;
                ms += t.elapsed().as_secs_f64() * 1e3;
                costs.push(e.cost.to_bits());
            }
            Ok((ms / obs.len().max(1) as f64, costs))
        })
    };
    let (mut single, mut paired) = (f64::INFINITY, f64::INFINITY);
    let mut identical = true;
    for _ in 0..a.runs.max(1) {
        let (ms1, c1) = pass(1)?;
        let (ms2, c2) = pass(2)?;
        identical &= c1 == c2;
        single = single.min(ms1);
        paired = paired.min(ms2);
    }
    let mut out = String::new();
    outln!(
        out,
        "single-image estimation ({} images of {}, every {} frames, view {}°, noise 1, model from {}; HAGA, {} evaluations; fastest of {} runs)",
        obs.len(),
        a.test.display(),
        a.every,
        a.view,
        a.train.display(),
        a.budget,
        a.runs.max(1)
    );
    let line = |out: &mut String, label: &str, value: String| {
        outln!(out, "  {label:<40} {value}");
    };
    line(&mut out, "one thread", format!("{single:.1} ms per image"));
    line(
        &mut out,
        "two threads, offspring in pairs",
        format!("{paired:.1} ms per image ({:.2}×)", single / paired),
    );
    line(
        &mut out,
        "both gave the same estimates",
        (if identical { "yes" } else { "NO" }).into(),
    );
    line(
        &mut out,
        "target ≤ 100 ms per image (two threads)",
        (if a.budget != EstimateParams::default().budget {
            "not checked (the target is for the default --budget)"
        } else if paired <= 100.0 {
            "met"
        } else {
            "NOT met"
        })
        .into(),
    );
    super::print_stdout(&out)?;
    Ok(if identical {
        Outcome::Ok
    } else {
        Outcome::CheckFailed
    })
}
